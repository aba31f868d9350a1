"""Re-running committed runs and comparing them with what ``results/runs`` holds.

Gate G13 re-runs a sample drawn afresh on every invocation; ``openev verify`` does the same from
the command line (a reviewer can repeat a draw by its seed, or give a larger budget), and the
forced-kernel test (``tests/integration/test_same_bits.py``) runs it in a process whose numpy,
C library and numba are made to pick other kernels: the committed results must come out bit for bit.
"""

from __future__ import annotations

import numpy as np

from .. import metrics
from . import runner
from .plan import CONTROLLERS, EXPERIMENTS, plan

# estimated cost of a run per simulated second, measured on 2 cores (MPC: Sci-ML, one run at a time)
COST_S_PER_SIMULATED_S = {"rule_based": 0.9e-3, "rule_based_tuned": 0.9e-3, "mpc": 2.5e-3}
TOLERANCE = 1e-9  # relative: the committed CSVs keep 10 significant digits


def draw_sample(seed: int, budget_s: float = 120.0) -> list:
    """Runs to re-run: one of each controller of every experiment, then more at random while the budget lasts.

    The estimated cost of a run is its simulated duration times :data:`COST_S_PER_SIMULATED_S`.
    """
    rng = np.random.default_rng(seed)
    cost = lambda r: COST_S_PER_SIMULATED_S[r.controller] * runner._duration(r.scenario)  # noqa: E731
    # the oracle's runs are the slowest, the state-estimated ones are not decided in lock-step
    pool = [r for e in EXPERIMENTS for r in plan(e) if r.model != "oracle" and r.variant != "mpc:estimated"]
    order = [pool[i] for i in rng.permutation(len(pool))]
    sample, spent = [], 0.0
    for e in EXPERIMENTS:
        for c in CONTROLLERS:
            first = next((r for r in order if r.experiment == e and r.controller == c), None)
            if first is not None:
                sample.append(first)
                spent += cost(first)
    for r in order:
        if spent >= budget_s:
            break
        if r not in sample and spent + cost(r) <= budget_s:
            sample.append(r)
            spent += cost(r)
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
