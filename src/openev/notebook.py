"""Execute a jupytext percent-format notebook headlessly (what ``make reproduce`` does).

The executed ``.ipynb`` (with outputs) is kept in the cache for inspection, never
committed: the notebook's declared outputs under ``results/`` are what counts.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from . import paths


def run(path: str | Path, timeout_s: int = 3600) -> Path:
    """Execute a jupytext percent-format notebook from the repository root; the executed copy (with its
    outputs, also on failure) goes to ``$OPENEV_CACHE/notebooks/<name>.ipynb``, whose path is returned."""
    import jupytext
    import nbclient
    import nbformat

    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"notebook {path} does not exist")
    os.environ.setdefault("MPLBACKEND", "Agg")
    nb = jupytext.read(path)
    client = nbclient.NotebookClient(nb, timeout=timeout_s, kernel_name="python3",
                                     resources={"metadata": {"path": str(paths.ROOT)}})
    t0 = time.perf_counter()
    try:
        client.execute()
    finally:
        out = paths.cache() / "notebooks" / (path.stem + ".ipynb")
        out.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, out)
    print(f"  executed {path.relative_to(paths.ROOT)} in {time.perf_counter() - t0:.1f} s -> {out}")
    return out
