"""``make bench``: throughput and latency of the hot paths on this machine.

Prints a table and writes ``results/bench.csv`` (machine-specific figures, not compared
by any gate).  Run with ``python -m openev.bench [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pandas as pd

from . import comfort, paths, plant
from .params import PlantParams


def _time(fn, min_time_s: float = 0.5, min_reps: int = 5) -> float:
    """Median seconds per call over repeated calls lasting at least ``min_time_s``."""
    fn()  # warm-up (numba compilation, caches)
    times = []
    t_end = time.perf_counter() + min_time_s
    while len(times) < min_reps or time.perf_counter() < t_end:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def plant_step_throughput(batches=(1, 256, 4096), min_time_s: float = 0.5) -> list[dict]:
    """State-steps per second of :func:`openev.plant.step` (+ PMV/PPD of the new state)."""
    p = PlantParams()
    rows = []
    for b in batches:
        rng = np.random.default_rng(0)
        x = np.column_stack([rng.uniform(0.2, 0.9, b), rng.uniform(280, 320, (b, 2)),
                             rng.uniform(285, 330, (b, 2)), rng.uniform(420, 2000, b)])
        u = rng.uniform(0, 1, (b, 5))
        d = np.column_stack([rng.uniform(-20e3, 60e3, b), rng.uniform(263, 315, b),
                             rng.uniform(0, 1000, b), rng.integers(1, 5, b).astype(float)])

        def step():
            return plant.step(x, u, d, p, check=False)

        def step_pmv():
            x1 = plant.step(x, u, d, p, check=False)
            t_rad, v = comfort.cabin_comfort_inputs(x1[:, 3], x1[:, 4], u[:, 1], p.comfort)
            return comfort.pmv_ppd(x1[:, 3], t_rad, v, 40.0, 1.2, 0.5)

        for label, fn in (("plant step", step), ("plant step + PMV", step_pmv)):
            s = _time(fn, min_time_s)
            rows.append({"benchmark": label, "batch": b, "seconds_per_call": s,
                         "state_steps_per_s": b / s})
    return rows


def prediction_throughput(batches=(64, 1024), min_time_s: float = 0.5) -> list[dict]:
    """One-control-step predictions per second of each prediction model (committed weights)."""
    from . import surrogate_train

    p = PlantParams()
    try:
        models = surrogate_train.load_all(p)
    except FileNotFoundError as e:
        print(f"skipping prediction models: {e}")
        return []
    rows = []
    for b in batches:
        ds = surrogate_train.generate("id", b, 1, seed=0, params=p)
        x, u, d, _ = ds.pairs()
        for name, m in models.items():
            s = _time(lambda: m.predict(x, u, d), min_time_s)
            rows.append({"benchmark": f"predict {name}", "batch": b, "seconds_per_call": s,
                         "state_steps_per_s": b / s})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="shorter timing loops")
    args = ap.parse_args(argv)
    t_min = 0.2 if args.quick else 1.0
    rows = plant_step_throughput(min_time_s=t_min) + prediction_throughput(min_time_s=t_min)
    df = pd.DataFrame(rows)
    df["machine"] = f"{platform.processor() or platform.machine()} x{os.cpu_count()}"
    paths.RESULTS.mkdir(exist_ok=True)
    df.to_csv(paths.RESULTS / "bench.csv", index=False, float_format="%.6g", lineterminator="\n")
    with pd.option_context("display.float_format", "{:.4g}".format, "display.width", 200):
        print(df.drop(columns="machine").to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
