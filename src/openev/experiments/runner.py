"""Running the experiments: cached, parallel, lock-step batches of closed-loop episodes.

:func:`execute` runs one :class:`~openev.experiments.plan.Run` and returns its KPIs;
:func:`run_all` runs a list on local processes (joblib) or a Dask cluster, skipping every run
whose result is already in the cache (:mod:`.cache`); the workers return results and this
process writes the cache.  Entries are written atomically (a temporary file renamed into
place): an interrupted sweep resumes where it stopped and never leaves a partial entry.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import sys
import tempfile
import threading
import time
from dataclasses import asdict
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from .. import control, episode, fmu, metrics, models, paths, scenarios
from ..params import PlantParams
from . import baseline, freeze
from .cache import atomic_write, cache_dir, cached, input_digests, run_inputs, store
from .plan import (
    CONTROLLERS,
    DESIGN_STEPS,
    EVALUATION,
    FMU_EXPERIMENT,
    PARETO_SEEDS,
    Run,
    controller_variant,
    mpc_variant,
    plan,
    split_variant,
    variant_params,
)

RUNS_DIR = paths.RUNS


@lru_cache(maxsize=1)
def _models():
    return models.load_all(PlantParams())  # the controllers are designed on the nominal set


def make_controller(run: Run):
    """The controller of a run: the rule-based baseline (its production default, or tuned as frozen
    by ``make design``), or the CEM-MPC over the run's prediction model and design step (a
    ``mpc:comfort*f`` variant scales its comfort weights; ``mpc:estimated`` hands it an extended
    Kalman filter's estimate from noisy sensors instead of the true state)."""
    if run.controller == "rule_based":
        return control.RuleBased(baseline.config_of(run.variant))
    if run.controller == "rule_based_tuned":
        return control.RuleBased(baseline.config_of(run.variant, freeze.tuned_config()))
    if run.controller == "mpc":
        models = _models()
        if run.model not in models:
            raise ValueError(f"unknown prediction model {run.model!r}; choose one of {list(models)}")
        step = split_variant(run.variant)[0]
        cfg = control.MPCConfig() if step is None else DESIGN_STEPS[step]
        kind, factor = mpc_variant(run.variant) if run.variant.startswith("mpc:") else ("", 1.0)
        if kind == "comfort":
            w = cfg.weights
            cfg = dataclasses.replace(cfg, weights=dataclasses.replace(w, pmv=w.pmv * factor, pmv_viol=w.pmv_viol * factor))
        mpc = control.CEMMPC(models[run.model], cfg)
        return control.StateEstimated(mpc, models["nominal"]) if kind == "estimated" else mpc
    raise ValueError(f"unknown controller {run.controller!r}; choose one of {list(CONTROLLERS)}")


def execute(run: Run, trajectory_dir: Path | None = None) -> dict:
    """Run one episode; returns the run's fields, its KPIs and the shield's activity."""
    return execute_batch([run], trajectory_dir)[0]


def _run_batch(runs: list[Run]) -> list[tuple[dict, pd.DataFrame]]:
    """Runs of one scenario in lock-step: each run's result row and its 1 s frame."""
    if len({r.scenario for r in runs}) != 1:
        raise ValueError("execute_batch: the runs must share one scenario")
    if len({r.experiment == FMU_EXPERIMENT for r in runs}) != 1:
        raise ValueError("execute_batch: the runs must share one plant (the FMU or the Python plant)")
    sc = scenarios.get(runs[0].scenario)
    pp = [variant_params(r.variant) for r in runs]
    ctrls = [make_controller(r) for r in runs]
    # the benchmark's preview for the controllers that plan on one (a rule-based controller reads none)
    fcs = [control.Forecaster(horizon=control.MPCConfig().horizon, persistence=r.variant == "mpc:persistence")
           if getattr(c, "forecast_horizon", None) is not None else None for r, c in zip(runs, ctrls)]
    # the fmu experiment closes the loop on the independent C plant (one FMU instance per run)
    plants = [fmu.FMUPlant(p) for p, _ in pp] if runs[0].experiment == FMU_EXPERIMENT else None
    try:
        done = episode.run_episodes(sc, ctrls, [r.seed for r in runs], plant_models=plants, params=[p for p, _ in pp],
                                    controller_params=[c for _, c in pp], forecasters=fcs)
    finally:
        for pl in plants or ():
            pl.close()
    out = []
    for run, (frame, kpi), (_, cp) in zip(runs, done, pp):
        shield = frame["ctrl_shield"].fillna(0).to_numpy() if "ctrl_shield" in frame else np.zeros(len(frame))
        j = control.trajectory_cost(frame, sc.trip(run.seed), cp)  # the objective both designs are judged by
        out.append((asdict(run) | kpi | {"shield_pct": float(100.0 * np.mean(shield > 0)), "objective_J": j,
                                         "key": run.key()}, frame))
    return out


def execute_batch(runs: list[Run], trajectory_dir: Path | None = None) -> list[dict]:
    """Runs of one scenario in lock-step (:func:`openev.episode.run_episodes`).

    MPC runs of one :func:`batches` group decide together (one batched rollout and cost per
    CEM iteration); every run's result is bit-identical to its own :func:`execute`.
    """
    out = []
    for result, frame in _run_batch(runs):
        out.append(result)
        if trajectory_dir is not None:
            atomic_write(Path(trajectory_dir) / f"{result['key']}.csv.gz", frame, kind="csv")
    return out


def keeps_frame(run: Run) -> bool:
    """Whether the run engine keeps a run's 1 s frame in the cache (``.cache/trajectories/<key>.npz``): the
    frames something reads, the main runs on the seeds of the mechanism table (:mod:`openev.mechanism`).
    Every other frame is dropped in the worker (a frame is ~1 MB; its KPIs are what the cache keeps)."""
    return run.experiment == "main" and run.seed in PARETO_SEEDS


MAX_BATCH = 16  # MPC runs decided together (larger batches gain little and balance the workers worse)
# ... and at most this many simulated member-seconds per batch, so that a batch (the grain at which
# results reach the cache, and so what an interrupt can lose) takes under a minute: a family's 15
# evaluation trips decide together (16 of the 68-min trip D would be 65,000 s).  15 members cost
# 20 % less per member than 8 (a main C batch: 1.95 against 2.43 s per run, notebook-free timing)
MAX_BATCH_MEMBER_S = 70_000.0


def batches(runs: list[Run], size: int = MAX_BATCH) -> list[list[Run]]:
    """Split runs into :func:`execute_batch` tasks, the longest first.

    MPC runs sharing an experiment, a scenario, a prediction model and an MPC design form a group (seeds and
    parameter variants may differ), cut into near-equal chunks of at most ``size`` runs and
    :data:`MAX_BATCH_MEMBER_S` simulated seconds; every rule-based run is a task of its own (it
    costs a few per cent of an MPC run).  A run's result does not depend on its batch.
    """
    groups: dict[tuple, list[Run]] = {}
    tasks = []
    for r in runs:
        if r.controller == "mpc":
            groups.setdefault((r.experiment, r.scenario, r.model, controller_variant(r.variant)), []).append(r)
        else:
            tasks.append([r])
    for (_, scenario, _, _), g in groups.items():
        cap = max(1, min(size, int(MAX_BATCH_MEMBER_S // _duration(scenario))))
        k = -(-len(g) // cap)
        cuts = np.cumsum([0] + [len(g) // k + (i < len(g) % k) for i in range(k)])
        tasks += [g[a:b] for a, b in zip(cuts[:-1], cuts[1:])]
    cost = lambda t: len(t) * (20.0 if t[0].controller == "mpc" else 1.0) * _duration(t[0].scenario)  # noqa: E731
    return sorted(tasks, key=cost, reverse=True)


def cache_dir_has(run: Run) -> bool:
    """Whether ``run`` has a cache entry file (quick: not validated)."""
    return (cache_dir() / f"{run.key()}.json").is_file()


@lru_cache(maxsize=None)
def _duration(scenario: str) -> float:
    """Simulated seconds of the scenario's longest trip among seeds 0-15 (a family's trips differ)."""
    sc = scenarios.get(scenario)
    return max(sc.trip(seed).duration_s for seed in range(16)) + 1.0


_WATCHDOG: list = []


def _end_with_parent(parent_pid: int, poll_s: float = 2.0) -> None:
    """In a worker process: end it when the sweep's process ``parent_pid`` dies (a killed sweep must
    not leave workers computing and writing for minutes).  Nothing happens in that process itself."""
    if _WATCHDOG or os.getpid() == parent_pid:
        return
    ppid = os.getppid()

    def gone() -> bool:
        if os.getppid() != ppid:  # reparented: the process that started this one has died
            return True
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            pass
        return False

    def watch():
        while True:
            time.sleep(poll_s)
            if gone():
                os._exit(1)

    t = threading.Thread(target=watch, name="openev-parent-watchdog", daemon=True)
    t.start()
    _WATCHDOG.append(t)


def task_inputs() -> dict[str, str]:
    """What a worker's results depend on besides the runs themselves: the sha256 of the code the runs
    execute, the data manifest, the lock, the trained models, the FMU's sources and the frozen design
    (:func:`openev.experiments.cache.input_digests`).  The client sends its own with every task."""
    f = freeze.FREEZE_PATH
    return input_digests() | {"design_freeze": hashlib.sha256(f.read_bytes()).hexdigest() if f.is_file() else "missing"}


class WorkerMismatch(RuntimeError):
    """A worker's code or inputs differ from the client's: its results would be another computation's."""


def _check_worker(expected: dict[str, str]) -> None:
    mine = task_inputs()
    differ = sorted(k for k in expected if mine.get(k) != expected[k])
    if differ:
        import socket

        detail = ", ".join(f"{k} {str(mine.get(k))[:12]} (client {expected[k][:12]})" for k in differ)
        raise WorkerMismatch(f"worker {socket.gethostname()} (pid {os.getpid()}) refuses the task: its {detail} "
                             "differ from the client's; install the client's commit, environment.lock, data and "
                             "results/models on every worker")


def _execute_task(runs: list[Run], parent_pid: int | None = None,
                  expected: dict[str, str] | None = None) -> list[tuple[dict, pd.DataFrame]]:
    """Worker task of every backend: run a batch with one BLAS/OpenMP thread and *return* the
    results and frames (the client writes the cache, so workers need no shared filesystem).
    ``parent_pid`` is the sweep's process on a local backend (the worker ends when it dies);
    ``expected`` the client's :func:`task_inputs`: a worker whose own differ refuses the task
    (:class:`WorkerMismatch`, naming what differs) instead of returning another computation's results."""
    from threadpoolctl import threadpool_limits

    if expected is not None:
        _check_worker(expected)
    if parent_pid is not None:
        _end_with_parent(parent_pid)
    with threadpool_limits(limits=1):
        return [(res, frame if keeps_frame(run) else None) for run, (res, frame) in zip(runs, _run_batch(runs))]


def _store_batch(done: list[tuple[dict, pd.DataFrame]], root: Path) -> list[dict]:
    """In the client: write each run's frame and cache entry; return the result rows."""
    out = []
    for result, frame in done:
        run = Run(**{k: result[k] for k in Run.__dataclass_fields__})
        if frame is not None:
            atomic_write(Path(root) / "trajectories" / f"{result['key']}.npz", frame, kind="frame")
        store(run, result, root)
        out.append(result)
    return out


def resolve_jobs(jobs=None) -> int:
    """The number of parallel workers: ``jobs`` if given, else ``$JOBS``, else all cores (one rule everywhere).

    Raises
    ------
    ValueError
        when the value is not a positive integer (``JOBS=0``, ``-1``, ``abc``).
    """
    raw = jobs if jobs is not None else os.environ.get("JOBS")
    if raw is None or (isinstance(raw, str) and raw.strip() == ""):
        return os.cpu_count() or 1
    try:
        n = int(raw)
    except (TypeError, ValueError):
        n = 0
    if n < 1 or str(raw).strip() not in (str(n), f"+{n}"):
        raise ValueError(f"JOBS must be a positive integer (the number of parallel workers), got {raw!r}; "
                         "unset it to use every core")
    return n


BACKENDS = ("loky", "dask")  # local processes (joblib) or a Dask cluster (distributed)


def _local_results(todo: list[Run], jobs: int):
    """Batch results from local worker processes (joblib's loky), as they finish."""
    from joblib import Parallel, delayed, parallel_config

    with parallel_config(backend="loky", inner_max_num_threads=1):
        expected = task_inputs()
        yield from Parallel(n_jobs=jobs, return_as="generator_unordered")(
            delayed(_execute_task)(t, os.getpid(), expected) for t in batches(todo))


def _dask_results(todo: list[Run], jobs: int, scheduler: str | None, workers: list):
    """Batch results from a Dask cluster at ``scheduler`` (a ``LocalCluster`` of ``jobs`` single-threaded
    workers when None), as they finish.  Workers import ``openev`` from their own environment."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as e:  # pragma: no cover - the lock installs it
        raise RuntimeError("the dask backend needs dask and distributed (the 'cluster' extra of the lock)") from e
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster if cluster is not None else scheduler)
    try:
        workers[0] = len(client.scheduler_info().get("workers", {}))
        expected = task_inputs()
        futures = [client.submit(_execute_task, t, None, expected, pure=False) for t in batches(todo)]
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_all(runs: list[Run], jobs: int | None = None, progress: bool = True, backend: str = "loky",
            scheduler: str | None = None) -> pd.DataFrame:
    """Execute the runs not yet cached (in parallel, in :func:`batches`) and return every run's result row.

    Parameters
    ----------
    runs : list of Run
    jobs : int, optional
        Local workers (:func:`resolve_jobs`); with ``backend="dask"`` and no ``scheduler``, the size
        of the local cluster.
    progress : bool
        A progress bar on stderr.
    backend : {'loky', 'dask'}
        Where the runs execute: local processes, or the Dask cluster at ``scheduler``.  Either way
        the workers return results and this process writes the cache, so a cluster needs no
        shared filesystem, and the results are byte-identical to ``jobs=1``.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); only with ``backend="dask"``.

    On Ctrl-C the finished runs stay cached; the message says how many and how to resume.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if scheduler is not None and backend != "dask":
        raise ValueError("a scheduler address needs backend='dask'")
    jobs = resolve_jobs(jobs)
    n_workers = [jobs]  # what did the work (a Dask cluster reports its own count)
    t0 = time.perf_counter()
    results = {r: cached(r, metrics.ALL_METRICS) for r in runs}
    todo = [r for r, v in results.items() if v is None]
    if todo:
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), initial=len(runs) - len(todo), desc=f"{runs[0].experiment} runs",
                       unit="run", dynamic_ncols=True)
        root = paths.cache()
        gen = _local_results(todo, jobs) if backend == "loky" else _dask_results(todo, jobs, scheduler, n_workers)
        try:
            for done in gen:
                for r in _store_batch(done, root):
                    results[Run(**{k: r[k] for k in Run.__dataclass_fields__})] = r
                if bar is not None:
                    bar.update(len(done))
        except KeyboardInterrupt:
            if bar is not None:
                bar.close()
            done = sum(cache_dir_has(r) for r in runs)
            print(f"\ninterrupted: {done} of {len(runs)} {runs[0].experiment} runs are cached in {cache_dir()}; "
                  "run the same command again to resume", file=sys.stderr)
            raise SystemExit(130) from None
        if bar is not None:
            bar.close()
    if progress and runs:
        print(f"{runs[0].experiment}: {len(todo)} runs executed, {len(runs) - len(todo)} taken from the cache, "
              f"in {time.perf_counter() - t0:.1f} s (backend {backend}, {n_workers[0]} workers)", file=sys.stderr)
    rows = [results[r] for r in runs]
    return pd.DataFrame(rows)


def tidy(df: pd.DataFrame) -> pd.DataFrame:
    """Long format: one row per run and metric (what ``results/runs/*.csv`` hold)."""
    ids = list(Run.__dataclass_fields__)
    value_cols = list(metrics.ALL_METRICS) + ["shield_pct", "objective_J"]
    long = df[ids + value_cols].melt(id_vars=ids, var_name="metric", value_name="value")
    return long.sort_values(ids + ["metric"], kind="stable").reset_index(drop=True)


def _write_if_changed(path: Path, text: str) -> Path:
    if path.is_file() and path.read_text() == text:
        return path  # unchanged: keep the mtime, so make does not rerun what depends on it
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    os.close(fd)
    Path(tmp).write_text(text)
    os.replace(tmp, path)
    return path


def provenance_path(experiment: str) -> Path:
    """``results/runs/<experiment>.inputs.json``: what the committed CSV of an experiment was produced from."""
    return RUNS_DIR / f"{experiment}.inputs.json"


def provenance(experiment: str, csv_text: str) -> dict:
    """The inputs record of an experiment's CSV: the sha256 of each input its runs depend on
    (:func:`openev.experiments.cache.run_inputs`), of each scenario's definition, and of the CSV itself."""
    if experiment == baseline.EXPERIMENT:  # adaptive: its runs are the ones the search evaluated (the CSV's)
        long = pd.read_csv(io.StringIO(csv_text), keep_default_na=False, dtype={"model": str})
        ids = list(Run.__dataclass_fields__)
        runs = [Run(**r) for r in long[ids].drop_duplicates().to_dict("records")]
    else:
        runs = plan(experiment)
    inputs = run_inputs(fmu=experiment == FMU_EXPERIMENT)
    if experiment in EVALUATION:  # run on the frozen design
        inputs = inputs | {"design_freeze": hashlib.sha256(freeze.FREEZE_PATH.read_bytes()).hexdigest()
                           if freeze.FREEZE_PATH.is_file() else "missing"}
    return {"experiment": experiment, "runs": len(runs), "inputs": inputs,
            "scenarios": {s: scenarios.definition_digest(s) for s in sorted({r.scenario for r in runs})},
            "csv_sha256": hashlib.sha256(csv_text.encode()).hexdigest()}


def provenance_problems(experiment: str) -> list[str]:
    """Why the committed ``results/runs/<experiment>.csv`` may not be this code's result on these inputs.

    Empty when its inputs record exists, names the current inputs, and hashes the CSV as committed.
    """
    csv_path, rec_path = RUNS_DIR / f"{experiment}.csv", provenance_path(experiment)
    if not csv_path.is_file():
        return [f"{csv_path.name} is missing"]
    if not rec_path.is_file():
        return [f"{rec_path.name} is missing (the CSV was not written by the run engine)"]
    rec = json.loads(rec_path.read_text())
    now = provenance(experiment, csv_path.read_text())
    out = []
    if rec.get("csv_sha256") != now["csv_sha256"]:
        out.append(f"{csv_path.name} differs from the file its runs produced (sha256 "
                   f"{now['csv_sha256'][:12]}, recorded {str(rec.get('csv_sha256'))[:12]}): edited by hand?")
    for group in ("inputs", "scenarios"):
        for name in sorted(set(now[group]) | set(rec.get(group, {}))):
            if rec.get(group, {}).get(name) != now[group].get(name):
                out.append(f"{group[:-1]} {name!r} changed since {csv_path.name} was produced: run `make reproduce`"
                           + (" and `make design`" if experiment.startswith("design") else ""))
    if rec.get("runs") != now["runs"]:
        out.append(f"{csv_path.name} holds {rec.get('runs')} runs, the plan {now['runs']}")
    return out


def write(experiment: str, df: pd.DataFrame) -> Path:
    """Write ``results/runs/<experiment>.csv`` (tidy) and its inputs record; an unchanged file keeps its mtime."""
    RUNS_DIR.mkdir(parents=True, exist_ok=True)
    path = RUNS_DIR / f"{experiment}.csv"
    text = tidy(df).to_csv(index=False, lineterminator="\n", float_format="%.10g")
    _write_if_changed(path, text)
    _write_if_changed(provenance_path(experiment), json.dumps(provenance(experiment, text), indent=1, sort_keys=True) + "\n")
    return path


def load(experiment: str) -> pd.DataFrame:
    """Wide table (one row per run) of a committed experiment."""
    path = RUNS_DIR / f"{experiment}.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `make reproduce` (or `openev reproduce`)")
    long = pd.read_csv(path, keep_default_na=False, dtype={"model": str})
    ids = list(Run.__dataclass_fields__)
    wide = long.pivot_table(index=ids, columns="metric", values="value", aggfunc="first").reset_index()
    wide.columns.name = None
    return wide


def reproduce(experiments=EVALUATION,
              jobs: int | None = None, backend: str = "loky", scheduler: str | None = None) -> dict[str, Path]:
    """Run (or take from the cache) every experiment and write ``results/runs/<name>.csv``
    (``backend``/``scheduler``: see :func:`run_all`)."""
    out = {}
    frozen = freeze.problems() if set(experiments) & set(EVALUATION) else []
    if frozen:
        raise RuntimeError("the evaluation runs on the frozen design, and it changed: " + "; ".join(frozen)
                           + " (run `make design` first)")
    for e in experiments:
        if e == baseline.EXPERIMENT:  # adaptive: the coordinate search decides which runs come next
            seen = []

            def run(rs):
                seen.append(run_all(rs, jobs, backend=backend, scheduler=scheduler))
                return seen[-1]

            tuned, _ = baseline.search(run, list(scenarios.SCENARIOS))
            ids = list(Run.__dataclass_fields__)
            out[e] = write(e, pd.concat(seen).drop_duplicates(subset=ids, ignore_index=True))
            print(f"the tuned baseline, frozen in {freeze.write(tuned)}: {baseline.variant_of(tuned)}", flush=True)
            continue
        out[e] = write(e, run_all(plan(e), jobs, backend=backend, scheduler=scheduler))
    return out
