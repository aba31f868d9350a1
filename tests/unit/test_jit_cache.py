"""Compiled code is cached by the package's source digest, for every function, not only the first ones."""

import os
import subprocess
import sys
from pathlib import Path

from openev import paths


def test_every_compiled_function_is_cached_under_the_source_digest(tmp_path):
    """numba re-reads its configuration on every compilation: the cache folder must survive that, or the
    functions decorated after the first compilation are cached beside their sources (keyed by their own
    file, stale after an edit of a kernel they call).  A fresh process with its own cache root compiles a
    plant step and a Sci-ML-style rollout; every cache file lands in the digest's folder."""
    env = dict(os.environ, OPENEV_CACHE=str(tmp_path / "cache"), PYTHONDONTWRITEBYTECODE="1")
    env.pop("NUMBA_CACHE_DIR", None)
    code = ("from openev.cli import pin_numba_cache; folder = pin_numba_cache();"
            "import numpy as np; from openev import models, plant; from openev.params import PlantParams;"
            "p = PlantParams(); x = np.array([[0.8, 300, 300, 300, 300, 600, 300, 0.01] + [0.0] * (plant.N_X - 8)]);"
            "plant.step(x, np.full((1, 5), 0.5), np.array([[0, 300, 0, 1, 290, 0, 0, 1, 0.01, 101325]]), p);"
            "d = np.tile([0, 300, 0, 1, 290, 0, 0, 1, 0.01, 101325], (1, 3, 1));"
            "models.Nominal(p).rollout(x, np.full((1, 3, 5), 0.5), d);"
            "print(folder)")
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=paths.ROOT)
    assert res.returncode == 0, res.stderr[-2000:]
    folder = res.stdout.strip().splitlines()[-1]
    assert folder.startswith(str(tmp_path / "cache" / "numba"))
    cached = {f.name.split("-")[0] for f in Path(folder).rglob("*.nbi")}
    assert {"plant._step_rows", "physical._rollout_rows"} <= cached, sorted(cached)
