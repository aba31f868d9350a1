"""The run cache: content keys and atomic writes (``$OPENEV_CACHE/runs``)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

from .. import paths

PACKAGE = paths.ROOT / "src" / "openev"
# besides the package's sources, what a run's result depends on: the verified inputs and the
# exact package versions
KEY_FILES = (paths.MANIFEST, paths.ROOT / "environment.lock")


@lru_cache(maxsize=1)
def code_version() -> str:
    """sha256 over every source file of the package, the data manifest, the lock and the trained weights' manifest.

    Any edit of the library reruns what it can affect (and, conservatively, what it cannot:
    no module list is kept by hand).
    """
    h = hashlib.sha256()
    for f in sorted(PACKAGE.rglob("*.py")):
        h.update(f.relative_to(PACKAGE).as_posix().encode())
        h.update(f.read_bytes())
    for f in (*KEY_FILES, paths.MODELS / "MANIFEST.json"):
        if f.is_file():
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def atomic_write(path: Path, obj, kind: str = "json") -> None:
    """Write ``obj`` (JSON, or a frame as gzipped CSV) to a temporary file and rename it into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        if kind == "json":
            Path(tmp).write_text(json.dumps(obj, sort_keys=True))
        else:
            obj.to_csv(tmp, index=False, compression="gzip", float_format="%.9g")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def cache_dir() -> Path:
    """Folder of the cached run results."""
    return paths.cache() / "runs"


class CacheWarning(UserWarning):
    """A cache entry was found unusable (it is recomputed, never used)."""


def _digest(result: dict) -> str:
    return hashlib.sha256(json.dumps(result, sort_keys=True).encode()).hexdigest()


def store(run, result: dict, root: Path | None = None) -> Path:
    """Write the cache entry of ``run``: its identity, its key, the result and the result's sha256."""
    path = Path(root or paths.cache()) / "runs" / f"{run.key()}.json"
    atomic_write(path, {"run": dataclasses.asdict(run), "key": run.key(), "result": result,
                        "sha256": _digest(result)})
    return path


def entry_problem(entry, run, metrics: tuple[str, ...]) -> str | None:
    """Why a decoded cache entry cannot be the result of ``run`` (``None`` when it can)."""
    if not isinstance(entry, dict) or set(entry) != {"run", "key", "result", "sha256"}:
        return "is not a cache entry (fields run, key, result, sha256)"
    if entry["run"] != dataclasses.asdict(run) or entry["key"] != run.key():
        return f"belongs to another run ({entry['run']!r})"
    res = entry["result"]
    if not isinstance(res, dict) or entry["sha256"] != _digest(res):
        return "does not match its checksum (edited or corrupted)"
    missing = [m for m in metrics if m not in res]
    if missing:
        return f"lacks the KPIs {missing}"
    bad = [m for m in metrics if not isinstance(res[m], (int, float)) or not math.isfinite(res[m])]
    if bad:
        return f"has non-finite or non-numeric KPIs {bad}"
    if any(res.get(k) != v for k, v in entry["run"].items()):
        return "its result's run fields differ from its identity"
    return None


def cached(run, metrics: tuple[str, ...] = ()) -> dict | None:
    """The cached result of ``run`` (a :class:`openev.experiments.plan.Run`), or ``None``.

    An entry that cannot be decoded, belongs to another run, fails its checksum, lacks one
    of ``metrics`` or holds a non-finite value is reported (:class:`CacheWarning`, naming the
    file) and treated as missing: the run is recomputed and the entry overwritten.
    """
    f = cache_dir() / f"{run.key()}.json"
    if not f.is_file():
        return None
    try:
        entry = json.loads(f.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        problem = f"cannot be decoded ({type(exc).__name__}: {exc})"
    else:
        problem = entry_problem(entry, run, metrics)
    if problem is not None:
        warnings.warn(f"run cache entry {f} {problem}; recomputing it", CacheWarning, stacklevel=2)
        return None
    return entry["result"]
