"""Re-running committed runs and comparing them with what ``results/runs`` holds.

Gate G13 re-runs a sample drawn afresh on every invocation; ``openev verify`` does the same from
the command line (a reviewer can repeat a draw by its seed, or give a larger budget), and the
forced-kernel test (``tests/integration/test_same_bits.py``) runs it in a process whose numpy,
C library and numba are made to pick other kernels: the committed results must come out bit for bit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import metrics
from . import baseline, runner
from .plan import CONTROLLERS, EXPERIMENTS, Run, plan

# estimated cost of a run per simulated second, measured on 2 cores (MPC: Sci-ML, one run at a time; the
# oracle's MPC predicts with the plant's ten 1 s steps, the estimated-state MPC adds its EKF)
COST_S_PER_SIMULATED_S = {"rule_based": 0.9e-3, "rule_based_tuned": 0.9e-3, "mpc": 2.5e-3}
COST_FACTOR = {"oracle": 3.0, "mpc:estimated": 1.5}
TOLERANCE = 1e-9  # relative: the committed CSVs keep 10 significant digits
POOL_EXPERIMENTS = (*EXPERIMENTS, baseline.EXPERIMENT)  # every committed run file


def pool() -> list:
    """Every committed run: each experiment's plan, and the baseline's tuning runs as its file holds them
    (its search is adaptive, so the file is the list of what it ran)."""
    runs = [r for e in EXPERIMENTS for r in plan(e)]
    bd = runner.load(baseline.EXPERIMENT)
    runs += [Run(r.experiment, r.scenario, r.controller, r.model, r.variant, int(r.seed)) for r in bd.itertuples()]
    return runs


def cost_s(run) -> float:
    """Estimated seconds to re-run ``run`` (:data:`COST_S_PER_SIMULATED_S`, :data:`COST_FACTOR`)."""
    factor = COST_FACTOR.get(run.model, 1.0) * COST_FACTOR.get(run.variant, 1.0)
    return factor * COST_S_PER_SIMULATED_S[run.controller] * runner._duration(run.scenario)


def draw_sample(seed: int, budget_s: float = 120.0) -> list:
    """Runs to re-run: one of each controller of every committed run file (the baseline's tuning included),
    then more at random from every committed run (the oracle's and the estimated-state MPC's included)
    while the budget lasts.

    The estimated cost of a run is :func:`cost_s`.
    """
    rng = np.random.default_rng(seed)
    everything = pool()
    order = [everything[i] for i in rng.permutation(len(everything))]
    sample, spent = [], 0.0
    for e in POOL_EXPERIMENTS:
        for c in CONTROLLERS:
            first = next((r for r in order if r.experiment == e and r.controller == c), None)
            if first is not None:
                sample.append(first)
                spent += cost_s(first)
    chosen = set(sample)
    for r in order:
        if spent >= budget_s:
            break
        if r not in chosen and spent + cost_s(r) <= budget_s:
            sample.append(r)
            chosen.add(r)
            spent += cost_s(r)
    return sample


def rerun(sample: list, progress=None) -> tuple[float, str]:
    """Re-run every run of ``sample`` from scratch; returns the worst relative difference over every KPI
    against the committed ``results/runs/<experiment>.csv`` and where it is (``""`` if none)."""
    committed = {e: runner.load(e) for e in {r.experiment for r in sample}}
    worst, where = 0.0, ""
    for i, run in enumerate(sample):
        fresh = runner.execute(run)
        df = committed[run.experiment]
        row = df[(df.scenario == run.scenario) & (df.controller == run.controller) & (df.model == run.model)
                 & (df.variant == run.variant) & (df.seed == run.seed)]
        if len(row) != 1:
            raise LookupError(f"{run}: {len(row)} committed rows in results/runs/{run.experiment}.csv (expected one)")
        name = f"{run.experiment}/{run.scenario}/{run.controller}/{run.model}/{run.variant}/seed {run.seed}"
        for m in metrics.ALL_METRICS:
            c = float(row[m].iloc[0])
            rel = abs(fresh[m] - c) / max(abs(c), 1e-300) if fresh[m] != c else 0.0
            if rel > worst:
                worst, where = rel, f"{name} {m}"
        if progress is not None:
            progress(i + 1, len(sample), run)
    return worst, where


KEYS = ("experiment", "scenario", "controller", "model", "variant", "seed")


def differences(fresh: pd.DataFrame, committed: pd.DataFrame) -> pd.DataFrame:
    """Per run of ``fresh`` (one row per run, :data:`KEYS` and KPI columns) its committed row's KPIs and the
    largest relative difference over :data:`openev.metrics.ALL_METRICS`, with the KPI where it is; a fresh run
    without a committed row is reported with ``worst_rel`` infinite."""
    keys = list(KEYS)
    f = fresh.assign(seed=fresh.seed.astype(int), model=fresh.model.fillna("").astype(str))
    c = committed.assign(seed=committed.seed.astype(int), model=committed.model.fillna("").astype(str))
    m = f[keys + list(metrics.ALL_METRICS)].merge(c[keys + list(metrics.ALL_METRICS)], on=keys, how="left",
                                                  suffixes=("", "_committed"), indicator=True)
    rows = []
    for r in m.to_dict("records"):
        worst, where = (np.inf, "no committed row") if r["_merge"] != "both" else (0.0, "")
        if r["_merge"] == "both":
            for k in metrics.ALL_METRICS:
                a, b = float(r[k]), float(r[f"{k}_committed"])
                rel = 0.0 if a == b else abs(a - b) / max(abs(b), 1e-300)
                if rel > worst:
                    worst, where = rel, k
        rows.append({**{k: r[k] for k in keys}, "worst_rel": worst, "metric": where})
    return pd.DataFrame(rows, columns=[*keys, "worst_rel", "metric"])


def verify_all(runs: list | None = None, jobs=None, backend: str = "loky", scheduler: str | None = None,
               progress: bool = True) -> pd.DataFrame:
    """Re-run every committed run (or ``runs``) from scratch and compare each with ``results/runs``.

    The runs execute through the run engine (:func:`openev.experiments.runner.run_all`: local processes or a
    Dask cluster, byte-identical either way) against an empty run cache in a temporary folder, so nothing is
    taken from ``.cache``; returns :func:`differences` for every run (``make verify``; :func:`cost_s` estimates
    the time)."""
    import os
    import tempfile

    runs = pool() if runs is None else list(runs)
    out = []
    previous = os.environ.get("OPENEV_CACHE")
    with tempfile.TemporaryDirectory(prefix="openev-verify-") as tmp:
        os.environ["OPENEV_CACHE"] = tmp
        try:
            for e in dict.fromkeys(r.experiment for r in runs):
                todo = [r for r in runs if r.experiment == e]
                fresh = runner.run_all(todo, jobs=jobs, progress=progress, backend=backend, scheduler=scheduler)
                out.append(differences(fresh.assign(experiment=e), runner.load(e).assign(experiment=e)))
        finally:
            if previous is None:
                os.environ.pop("OPENEV_CACHE", None)
            else:
                os.environ["OPENEV_CACHE"] = previous
    return pd.concat(out, ignore_index=True) if out else differences(pd.DataFrame(columns=[*KEYS, *metrics.ALL_METRICS]),
                                                                        pd.DataFrame(columns=[*KEYS, *metrics.ALL_METRICS]))
