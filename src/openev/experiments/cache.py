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

import numpy as np
import pandas as pd

from .. import paths

PACKAGE = paths.ROOT / "src" / "openev"
# besides the package's sources, what a run's result depends on: the verified inputs and the
# exact package versions
KEY_FILES = (paths.MANIFEST, paths.ROOT / "environment.lock")
# the independent C plant that the ``fmu`` experiment steps (its build recipe is package source)
FMU_SOURCES = (paths.ROOT / "fmu" / "src", paths.ROOT / "fmu" / "include")


# the runs execute what these modules import, transitively (see :func:`run_code_files`)
RUN_ROOTS = ("openev.experiments",)


def _module_file(name: str) -> Path | None:
    """Source file of the openev module ``name`` (a package's ``__init__.py``), or None if there is none."""
    parts = name.split(".")[1:]
    if not parts:
        return PACKAGE / "__init__.py"
    rel = Path(*parts)
    for f in (PACKAGE / rel / "__init__.py", PACKAGE / rel.with_suffix(".py")):
        if f.is_file():
            return f
    return None


def _module_name(f: Path) -> str:
    parts = f.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(("openev",) + (parts[:-1] if parts[-1] == "__init__" else parts))


def _imports(f: Path) -> set[str]:
    """The openev modules a source file imports (module level and inside functions; relative or absolute)."""
    import ast

    me = _module_name(f).split(".")
    package = me if f.name == "__init__.py" else me[:-1]
    out = set()
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "openev"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + (node.module.split(".") if node.module else []))
            elif (node.module or "").split(".")[0] == "openev":
                mod = node.module
            else:
                continue
            out.add(mod)
            out |= {f"{mod}.{a.name}" for a in node.names if _module_file(f"{mod}.{a.name}") is not None}
    # importing a.b.c executes a/__init__ and a/b/__init__ too
    return {".".join(m.split(".")[:i]) for m in out for i in range(1, len(m.split(".")) + 1)}


@lru_cache(maxsize=1)
def run_code_files() -> tuple[Path, ...]:
    """Every package source file a run can execute: the import closure of :data:`RUN_ROOTS`.

    Computed from the sources (an AST scan, function-level imports included), never kept by
    hand; what the runs cannot execute (the report writers, the derivations, the validation
    against EnergyPlus and the BMW logs, the CLI) is not part of a run's key.
    """
    seen, todo = set(), list(RUN_ROOTS)
    while todo:
        name = todo.pop()
        f = _module_file(name)
        if f is None or f in seen:
            continue
        seen.add(f)
        todo += sorted(_imports(f))
    return tuple(sorted(seen))


def _sha256_files(files) -> str:
    h = hashlib.sha256()
    for f in files:
        f = Path(f)
        h.update(f.relative_to(paths.ROOT).as_posix().encode() if f.is_relative_to(paths.ROOT) else f.name.encode())
        h.update(f.read_bytes() if f.is_file() else b"<missing>")
    return h.hexdigest()


@lru_cache(maxsize=1)
def input_digests() -> dict[str, str]:
    """sha256 of each input a run's result depends on, by name.

    ``code`` every package source file the runs can execute (:func:`run_code_files`: an edit
    of any of them reruns what it can affect and, conservatively, what it cannot);
    ``data_manifest`` the sha256 list of every external input (``data/MANIFEST.csv``);
    ``environment_lock`` the exact package versions; ``models`` the trained weights' manifest;
    ``fmu_source`` the C plant (used by the ``fmu`` experiment only).  The scenario definitions
    are part of ``code``; each run's key adds its own scenario's definition
    (:meth:`openev.experiments.plan.Run.key`).
    """
    return {"code": _sha256_files(run_code_files()),
            "data_manifest": _sha256_files([KEY_FILES[0]]),
            "environment_lock": _sha256_files([KEY_FILES[1]]),
            "models": _sha256_files([paths.MODELS / "MANIFEST.json"]),
            "fmu_source": _sha256_files(sorted(f for d in FMU_SOURCES for f in d.rglob("*") if f.is_file()))}


def run_inputs(fmu: bool = False) -> dict[str, str]:
    """The :func:`input_digests` a run depends on: all but ``fmu_source`` unless it steps the FMU."""
    return {k: v for k, v in input_digests().items() if fmu or k != "fmu_source"}


@lru_cache(maxsize=2)
def code_version(fmu: bool = False) -> str:
    """One sha256 over :func:`run_inputs` (the part of a run's cache key that is not the run itself)."""
    return hashlib.sha256(json.dumps(run_inputs(fmu), sort_keys=True).encode()).hexdigest()


def atomic_write(path: Path, obj, kind: str = "json") -> None:
    """Write ``obj`` to a temporary file and rename it into place: ``kind`` "json", "frame" (a frame in
    numpy's ``.npz``, every column bit-exact, :func:`read_frame`) or "csv" (a frame as gzipped CSV, for people)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        if kind == "json":
            Path(tmp).write_text(json.dumps(obj, sort_keys=True))
        elif kind == "frame":
            with open(tmp, "wb") as fh:
                np.savez(fh, **{c: obj[c].to_numpy() for c in obj.columns})
        else:
            obj.to_csv(tmp, index=False, compression="gzip", float_format="%.9g")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read_frame(path: Path) -> pd.DataFrame:
    """A frame written by :func:`atomic_write` with ``kind="frame"``, its columns in their order."""
    with np.load(path) as f:
        return pd.DataFrame({c: f[c] for c in f.files})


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
