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

from . import models, paths, plant
from .models import training
from .params import PlantParams
from .physics import comfort
from .vocabulary import CONTROL_DT_S, N_U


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


def _load_models(p: PlantParams, what: str) -> dict:
    """The committed prediction models, or ``{}`` (with a message) when they are not trained yet."""
    try:
        return models.load_all(p)
    except FileNotFoundError as e:
        print(f"skipping {what}: {e}")
        return {}


def prediction_throughput(batches=(64, 1024), min_time_s: float = 0.5) -> list[dict]:
    """One-control-step predictions per second of each prediction model (committed weights)."""
    p = PlantParams()
    loaded = _load_models(p, "prediction models")
    if not loaded:
        return []
    rows = []
    for b in batches:
        ds = training.generate("id", b, 1, seed=0, params=p)
        x, u, d, _ = ds.pairs()
        for name, m in loaded.items():
            s = _time(lambda: m.predict(x, u, d), min_time_s)
            rows.append({"benchmark": f"predict {name}", "batch": b, "seconds_per_call": s,
                         "state_steps_per_s": b / s})
    return rows


def rollout_cost(batch: int = 64, horizon: int = 30, min_time_s: float = 0.5) -> list[dict]:
    """The MPC's inner loop: one horizon rollout of ``batch`` plans per model, as the MPC calls
    it (:func:`openev.models.rollout`, fused where the model has its own ``rollout``) and
    stepping ``predict`` one step at a time, for comparison."""
    p = PlantParams()
    loaded = _load_models(p, "rollouts")
    if not loaded:
        return []
    ds = training.generate("id", batch, 1, seed=0, params=p)
    x0, _, d0, _ = ds.pairs()
    rng = np.random.default_rng(0)
    u_seq = rng.uniform(0.0, 1.0, (batch, horizon, N_U))
    d_seq = np.repeat(d0[:, None], horizon, axis=1)

    def stepwise(m):
        x = x0
        for k in range(horizon):
            x = m.predict(x, u_seq[:, k], d_seq[:, k])
        return x

    rows = []
    for name, m in loaded.items():
        variants = [("as the MPC calls it", lambda m=m: models.rollout(m, x0, u_seq, d_seq))]
        if hasattr(m, "rollout"):
            variants.append(("stepping predict", lambda m=m: stepwise(m)))
        for how, fn in variants:
            s = _time(fn, min_time_s)
            rows.append({"benchmark": f"rollout {name}", "batch": batch, "seconds_per_call": s,
                         "state_steps_per_s": batch * horizon / s, "config": f"H={horizon}, {how}"})
    return rows


class _Timed:
    """Wraps a controller and records the wall time of every ``act``."""

    def __init__(self, ctrl):
        self.ctrl, self.times = ctrl, []
        self.name = ctrl.name

    def reset(self, scenario, seed):
        self.ctrl.reset(scenario, seed)

    def act(self, obs, forecast):
        t0 = time.perf_counter()
        u = self.ctrl.act(obs, forecast)
        self.times.append(time.perf_counter() - t0)
        return u


def mpc_decision_times(scenario_key: str = "E", cycles=("us06",), names=None) -> list[dict]:
    """Decision time per control step of the shielded CEM-MPC with each prediction model.

    Runs the paper's MPC configuration closed loop over ``cycles`` of scenario
    ``scenario_key`` (US06 at 42 degC: 60 decisions) and reports the median and p99 of the
    time ``act`` takes, and their ratio to the 10 s control step (BOPTEST's time ratio).
    """
    import dataclasses

    from . import control, episode, scenarios

    loaded = _load_models(PlantParams(), "MPC timing")
    if not loaded:
        return []
    sc = dataclasses.replace(scenarios.get(scenario_key), cycles=tuple(cycles))
    cfg = control.MPCConfig()
    rows = []
    for name in names or list(loaded):
        ctrl = _Timed(control.CEMMPC(loaded[name], cfg))
        episode.run_episode(sc, ctrl, 0, forecaster=control.Forecaster(horizon=cfg.horizon))
        t = np.array(ctrl.times[1:])  # the first decision runs more iterations (cold start)
        rows.append({"benchmark": f"MPC decision {name}", "batch": cfg.samples,
                     "seconds_per_call": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
                     "time_ratio": float(np.median(t)) / CONTROL_DT_S,
                     "config": f"H={cfg.horizon} N={cfg.samples} elites={cfg.elites} iters={cfg.iterations}"})
    return rows


def mpc_lockstep_times(n_members: int = 15, scenario_key: str = "E", cycles=("us06",)) -> list[dict]:
    """Decision time of ``n_members`` Sci-ML MPCs deciding in lock-step (how the experiments run).

    :func:`openev.episode.run_episodes` over ``n_members`` seeds of the same short scenario
    as :func:`mpc_decision_times`; one batched decision is timed, and reported per member.
    """
    import dataclasses

    from . import control, episode, scenarios

    loaded = _load_models(PlantParams(), "MPC timing")
    if not loaded:
        return []
    model = loaded["sciml"]
    times = []

    class _Timed(control.CEMMPC):
        @staticmethod
        def act_batch(mpcs, observations, forecasts):
            t0 = time.perf_counter()
            out = control.CEMMPC.act_batch(mpcs, observations, forecasts)
            times.append(time.perf_counter() - t0)
            return out

    sc = dataclasses.replace(scenarios.get(scenario_key), cycles=tuple(cycles))
    cfg = control.MPCConfig()
    seeds = list(range(n_members))
    episode.run_episodes(sc, [_Timed(model, cfg) for _ in seeds], seeds,
                         forecasters=[control.Forecaster(horizon=cfg.horizon) for _ in seeds])
    t = np.array(times[1:]) / n_members
    return [{"benchmark": f"MPC decision sciml, {n_members} in lock-step (per member)", "batch": cfg.samples * n_members,
             "seconds_per_call": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
             "time_ratio": float(np.median(t)) / CONTROL_DT_S,
             "config": f"H={cfg.horizon} N={cfg.samples} elites={cfg.elites} iters={cfg.iterations}"}]


def fmu_step_cost(n_steps: int = 2000) -> list[dict]:
    """Wall time per 1 s plant step through :class:`openev.fmu.FMUPlant` and the Python plant."""
    from .fmu.plant import FMUPlant
    from .plant import PythonPlant

    x0 = np.array([0.8, 303.0, 303.0, 318.0, 325.0, 800.0])
    u = np.array([0.8, 0.7, 0.5, 0.3, 0.3])
    d = np.tile([10e3, 308.15, 800.0, 2.0], (n_steps, 1))
    rows = []
    try:
        plants = [("FMU plant step (FMPy)", FMUPlant(PlantParams())), ("Python plant step (episode)", PythonPlant())]
    except FileNotFoundError as e:
        print(f"skipping the FMU: {e}")
        plants = [("Python plant step (episode)", PythonPlant())]
    for label, pl in plants:
        pl.reset(x0)
        pl.advance(u, d[:10])
        t0 = time.perf_counter()
        pl.advance(u, d)
        s = (time.perf_counter() - t0) / n_steps
        rows.append({"benchmark": label, "batch": 1, "seconds_per_call": s, "state_steps_per_s": 1.0 / s})
        if hasattr(pl, "close"):
            pl.close()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="shorter timing loops")
    args = ap.parse_args(argv)
    t_min = 0.2 if args.quick else 1.0
    rows = plant_step_throughput(min_time_s=t_min) + prediction_throughput(min_time_s=t_min)
    rows += rollout_cost(min_time_s=t_min)
    rows += fmu_step_cost()
    rows += mpc_decision_times(names=["sciml", "nominal"] if args.quick else None)
    rows += mpc_lockstep_times(n_members=4 if args.quick else 15)
    df = pd.DataFrame(rows)
    df["machine"] = f"{platform.processor() or platform.machine()} x{os.cpu_count()}"
    paths.RESULTS.mkdir(exist_ok=True)
    df.to_csv(paths.RESULTS / "bench.csv", index=False, float_format="%.6g", lineterminator="\n")
    with pd.option_context("display.float_format", "{:.4g}".format, "display.width", 200):
        print(df.drop(columns="machine").to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
