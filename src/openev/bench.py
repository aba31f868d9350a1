"""``make bench``: throughput and latency of the hot paths on this machine.

Prints a table and writes ``results/bench.csv`` (machine-specific figures, not compared
by any gate).  Run with ``python -m openev.bench [--quick]``.

Every timed figure has the minimum, median and maximum wall time of its repetitions and of their
CPU time (process time: all threads), and its ratio to two reference kernels timed at
the start and at the end of the same run (a numpy copy of 64 MiB, memory-bound; a 512 x 512
float64 matrix product, compute-bound), so that a figure can be compared across runs of a
machine whose speed varies: ``per_copy`` and ``per_dgemm`` are the figure's median in units
of the references' median.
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


def _stats(wall, cpu) -> dict:
    wall, cpu = np.asarray(wall, dtype=float), np.asarray(cpu, dtype=float)
    return {"seconds_per_call": float(np.median(wall)), "wall_min_s": float(wall.min()),
            "wall_max_s": float(wall.max()), "cpu_median_s": float(np.median(cpu)), "cpu_min_s": float(cpu.min()),
            "cpu_max_s": float(cpu.max()), "reps": int(len(wall))}


def _time(fn, min_time_s: float = 0.5, min_reps: int = 5) -> dict:
    """Wall and CPU (process) seconds per call, min / median / max, over calls lasting at least ``min_time_s``."""
    fn()  # warm-up (numba compilation, caches)
    wall, cpu = [], []
    t_end = time.perf_counter() + min_time_s
    while len(wall) < min_reps or time.perf_counter() < t_end:
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return _stats(wall, cpu)


def reference_kernels(min_time_s: float = 0.5) -> list[dict]:
    """The two reference kernels: a 64 MiB numpy copy and a 512 x 512 float64 matrix product."""
    a = np.ones(8 * 2 ** 20)  # 64 MiB
    out = np.empty_like(a)
    m = np.random.default_rng(0).standard_normal((512, 512))
    copy = _time(lambda: np.copyto(out, a), min_time_s)
    dgemm = _time(lambda: m @ m, min_time_s)
    return [{"benchmark": "reference: numpy copy 64 MiB", "batch": 1, **copy,
             "state_steps_per_s": np.nan, "config": f"{2 * a.nbytes / copy['seconds_per_call'] / 1e9:.1f} GB/s moved"},
            {"benchmark": "reference: dgemm 512x512", "batch": 1, **dgemm, "state_steps_per_s": np.nan,
             "config": f"{2 * 512 ** 3 / dgemm['seconds_per_call'] / 1e9:.1f} GFLOP/s"}]


def plant_step_throughput(batches=(1, 256, 4096), min_time_s: float = 0.5) -> list[dict]:
    """State-steps per second of :func:`openev.plant.step` (+ PMV/PPD of the new state)."""
    p = PlantParams()
    rows = []
    for b in batches:
        rng = np.random.default_rng(0)
        x = np.column_stack([rng.uniform(0.2, 0.9, b), rng.uniform(280, 320, (b, 2)),
                             rng.uniform(285, 330, (b, 2)), rng.uniform(420, 2000, b), rng.uniform(260, 340, b),
                             rng.uniform(0.002, 0.015, b)])
        u = rng.uniform(0, 1, (b, 5))
        t_amb = rng.uniform(263, 315, b)
        d = np.column_stack([rng.uniform(-20e3, 60e3, b), t_amb, rng.uniform(0, 1000, b),
                             rng.integers(1, 5, b).astype(float), t_amb - rng.uniform(0, 30, b),
                             rng.uniform(0, 1200, b), rng.uniform(0, 6000, b), rng.uniform(0, 35, b),
                             rng.uniform(0.001, 0.015, b), rng.uniform(8e4, 1.02e5, b)])

        def step():
            return plant.step(x, u, d, p, check=False)

        def step_pmv():
            x1 = plant.step(x, u, d, p, check=False)
            t_rad, v = comfort.cabin_comfort_inputs(x1[:, 4], x1[:, 6], u[:, 1], p.comfort)
            return comfort.pmv_ppd(x1[:, 3], t_rad, v, plant.relative_humidity_pct(x1, d), 1.2, 0.5)

        for label, fn in (("plant step", step), ("plant step + PMV", step_pmv)):
            t = _time(fn, min_time_s)
            rows.append({"benchmark": label, "batch": b, **t, "state_steps_per_s": b / t["seconds_per_call"]})
    return rows


def pmv_throughput(batches=(1, 960, 4096), min_time_s: float = 0.5) -> list[dict]:
    """Evaluations per second of the benchmark's PMV/PPD kernel and of pythermalcomfort's
    ``pmv_ppd_iso`` (the reference it is tested equal to) on the same cabin states."""
    from pythermalcomfort.models import pmv_ppd_iso

    rows = []
    for b in batches:
        rng = np.random.default_rng(0)
        t_air = rng.uniform(283, 313, b)
        t_rad, v, rh = t_air + rng.uniform(-5, 5, b), rng.uniform(0.1, 1.0, b), rng.uniform(20, 80, b)
        met, clo = np.full(b, 1.2), np.full(b, 0.5)

        def own():
            return comfort.pmv_ppd(t_air, t_rad, v, rh, met, clo)

        def reference():
            return pmv_ppd_iso(tdb=t_air - 273.15, tr=t_rad - 273.15, vr=v, rh=rh, met=met, clo=clo,
                               model="7730-2005", limit_inputs=False, round_output=False)

        for label, fn in (("PMV/PPD (openev kernel)", own), ("PMV/PPD (pythermalcomfort pmv_ppd_iso)", reference)):
            t = _time(fn, min_time_s)
            rows.append({"benchmark": label, "batch": b, **t, "state_steps_per_s": b / t["seconds_per_call"]})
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
            t = _time(lambda: m.predict(x, u, d), min_time_s)
            rows.append({"benchmark": f"predict {name}", "batch": b, **t, "state_steps_per_s": b / t["seconds_per_call"]})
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
            t = _time(fn, min_time_s)
            rows.append({"benchmark": f"rollout {name}", "batch": batch, **t,
                         "state_steps_per_s": batch * horizon / t["seconds_per_call"], "config": f"H={horizon}, {how}"})
    return rows


class _Timed:
    """Wraps a controller and records the wall time of every ``act``."""

    def __init__(self, ctrl):
        self.ctrl, self.times, self.cpu = ctrl, [], []
        self.name = ctrl.name

    def reset(self, scenario, seed):
        self.ctrl.reset(scenario, seed)

    def act(self, obs, forecast):
        c0, t0 = time.process_time(), time.perf_counter()
        u = self.ctrl.act(obs, forecast)
        self.times.append(time.perf_counter() - t0)
        self.cpu.append(time.process_time() - c0)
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
        rows.append({"benchmark": f"MPC decision {name}", "batch": cfg.samples, **_stats(t, ctrl.cpu[1:]),
                     "p99_s": float(np.percentile(t, 99)),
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
    times, cpu = [], []

    class _Timed(control.CEMMPC):
        @staticmethod
        def act_batch(mpcs, observations, forecasts):
            c0, t0 = time.process_time(), time.perf_counter()
            out = control.CEMMPC.act_batch(mpcs, observations, forecasts)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            return out

    sc = dataclasses.replace(scenarios.get(scenario_key), cycles=tuple(cycles))
    cfg = control.MPCConfig()
    seeds = list(range(n_members))
    episode.run_episodes(sc, [_Timed(model, cfg) for _ in seeds], seeds,
                         forecasters=[control.Forecaster(horizon=cfg.horizon) for _ in seeds])
    t = np.array(times[1:]) / n_members
    return [{"benchmark": f"MPC decision sciml, {n_members} in lock-step (per member)", "batch": cfg.samples * n_members,
             **_stats(t, np.array(cpu[1:]) / n_members), "p99_s": float(np.percentile(t, 99)),
             "time_ratio": float(np.median(t)) / CONTROL_DT_S,
             "config": f"H={cfg.horizon} N={cfg.samples} elites={cfg.elites} iters={cfg.iterations}"}]


def rule_based_trip_times(keys=("A", "C", "D", "REAL_cold"), seeds=range(5)) -> list[dict]:
    """CPU and wall time of one whole rule-based run as the run engine executes it (disturbances, the
    closed loop, the frame, the KPIs and the objective), the production default on each family's trips
    (a warm-up run of each first: numba compilation and the weather's caches)."""
    from .experiments import runner
    from .experiments.plan import Run

    rows = []
    for key in keys:
        runner.execute(Run("bench", key, "rule_based", "", "nominal", 100))
        wall, cpu, dur = [], [], []
        for s in seeds:
            run = Run("bench", key, "rule_based", "", "nominal", int(s))
            c0, t0 = time.process_time(), time.perf_counter()
            runner.execute(run)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            dur.append(runner.scenarios.get(key).trip(int(s)).duration_s)
        rows.append({"benchmark": f"rule-based trip {key}", "batch": 1, **_stats(wall, cpu),
                     "state_steps_per_s": float(np.sum(dur) / np.sum(cpu)),
                     "config": f"runner.execute, seeds {min(seeds)}-{max(seeds)}, {np.mean(dur):.0f} s trips on average"})
    return rows


def fmu_step_cost(n_steps: int = 400, reps: int = 5) -> list[dict]:
    """Wall and CPU time per 1 s plant step through :class:`openev.fmu.FMUPlant` and the Python plant
    (``reps`` blocks of ``n_steps`` steps)."""
    from .fmu.plant import FMUPlant
    from .plant import PythonPlant

    x0 = np.array([0.8, 303.0, 303.0, 318.0, 325.0, 800.0, 330.0, 0.012])
    u = np.array([0.8, 0.7, 0.5, 0.3, 0.3])
    # traction, ambient, sun, occupants, a sky 12 K below the air, sun through the glazing and on the body, 15 m/s,
    # humid air (dew point 21 degC) at sea level: the evaporator condenses
    d = np.tile([10e3, 308.15, 800.0, 2.0, 296.15, 400.0, 3000.0, 15.0, 0.016, 101325.0], (n_steps, 1))
    rows = []
    plants = [("FMU plant step (FMPy)", FMUPlant(PlantParams())), ("Python plant step (episode)", PythonPlant())]
    for label, pl in plants:
        wall, cpu = [], []
        for _ in range(reps):
            pl.reset(x0)
            pl.advance(u, d[:10])
            c0, t0 = time.process_time(), time.perf_counter()
            pl.advance(u, d)
            wall.append((time.perf_counter() - t0) / n_steps)
            cpu.append((time.process_time() - c0) / n_steps)
        t = _stats(wall, cpu)
        rows.append({"benchmark": label, "batch": 1, **t, "state_steps_per_s": 1.0 / t["seconds_per_call"]})
        if hasattr(pl, "close"):
            pl.close()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="shorter timing loops")
    args = ap.parse_args(argv)
    t_min = 0.2 if args.quick else 1.0
    ref_before = reference_kernels(t_min)
    rows = plant_step_throughput(min_time_s=t_min) + prediction_throughput(min_time_s=t_min)
    rows += rollout_cost(min_time_s=t_min)
    rows += fmu_step_cost()
    rows += pmv_throughput()
    rows += mpc_decision_times(names=["sciml", "nominal"] if args.quick else None)
    rows += mpc_lockstep_times(n_members=4 if args.quick else 15)
    rows += rule_based_trip_times(seeds=range(2) if args.quick else range(5))
    ref_after = reference_kernels(t_min)
    ref = {r["benchmark"]: float(np.median([r["seconds_per_call"], a["seconds_per_call"]]))
           for r, a in zip(ref_before, ref_after)}
    for r, a in zip(ref_before, ref_after):  # the references as rows: their spread over the run, start to end
        rows.append(r | {"wall_min_s": min(r["wall_min_s"], a["wall_min_s"]),
                         "wall_max_s": max(r["wall_max_s"], a["wall_max_s"]), "seconds_per_call": ref[r["benchmark"]],
                         "cpu_min_s": min(r["cpu_min_s"], a["cpu_min_s"]), "cpu_max_s": max(r["cpu_max_s"], a["cpu_max_s"]),
                         "config": f"{r['config']} at the start, {a['config']} at the end"})
    df = pd.DataFrame(rows)
    df["per_copy"] = df.seconds_per_call / ref["reference: numpy copy 64 MiB"]
    df["per_dgemm"] = df.seconds_per_call / ref["reference: dgemm 512x512"]
    df["machine"] = f"{platform.processor() or platform.machine()} x{os.cpu_count()}"
    paths.RESULTS.mkdir(exist_ok=True)
    df.to_csv(paths.RESULTS / "bench.csv", index=False, float_format="%.6g", lineterminator="\n")
    with pd.option_context("display.float_format", "{:.4g}".format, "display.width", 200):
        print(df.drop(columns="machine").to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
