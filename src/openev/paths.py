"""Where things live.  The only module that knows the layout of the repository.

Environment variables
---------------------
``OPENEV_EXTERNAL_DATA``
    Folder holding the inputs that no package registry has (the EPA SC03 cycle, the
    BMW i3 trips).  Default: ``../shared/data`` beside the repository root.
``OPENEV_CACHE``
    Folder for downloads, trajectories and the run cache.  Default: ``.cache/`` in the
    repository root.  Never committed.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "data"
MANIFEST = DATA / "MANIFEST.csv"
RESULTS = ROOT / "results"
TABLES = RESULTS / "tables"
FIGURES = RESULTS / "figures"
VALUES = RESULTS / "values"
RUNS = RESULTS / "runs"
MODELS = RESULTS / "models"
PAPER = ROOT / "paper"


def external_data() -> Path:
    """Folder of the external (non-registry) inputs, from ``OPENEV_EXTERNAL_DATA``."""
    env = os.environ.get("OPENEV_EXTERNAL_DATA")
    return Path(env).expanduser().resolve() if env else (ROOT.parent / "shared" / "data")


def cache() -> Path:
    """Cache folder (downloads, trajectories, run cache), from ``OPENEV_CACHE``."""
    env = os.environ.get("OPENEV_CACHE")
    path = Path(env).expanduser().resolve() if env else ROOT / ".cache"
    path.mkdir(parents=True, exist_ok=True)
    return path
