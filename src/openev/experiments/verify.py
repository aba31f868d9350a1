"""Re-running committed runs and comparing them with what ``results/runs`` holds.

Gate G13 re-runs a sample drawn afresh on every invocation; ``openev verify`` does the same from
the command line (a reviewer can repeat a draw by its seed, or give a larger budget), and the
forced-kernel test (``tests/integration/test_same_bits.py``) runs it in a process whose numpy,
C library and numba are made to pick other kernels: the committed results must come out bit for bit.
"""

from __future__ import annotations

import numpy as np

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
