"""The run cache: content keys and atomic writes (``$OPENEV_CACHE/runs``)."""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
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


def cached(run) -> dict | None:
    """The cached result of ``run`` (a :class:`openev.experiments.plan.Run`), or ``None``."""
    f = cache_dir() / f"{run.key()}.json"
    if not f.is_file():
        return None
    try:
        return json.loads(f.read_text())
    except json.JSONDecodeError:  # cannot happen with atomic writes; treat as missing
        return None
