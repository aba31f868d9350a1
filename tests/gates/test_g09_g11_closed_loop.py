"""G09 closed loop, G10 statistics, G11 sensitivity, and the closed-loop part of G13.

All read the committed per-run results in ``results/runs/`` (written by ``make
experiments``) and recompute their statistics; G13 also re-runs sampled runs from scratch
and compares them with the committed numbers."""

import numpy as np
import pandas as pd
import pytest

from openev import experiments as ex
from openev import metrics

CLAIM9 = "shielded Sci-ML MPC beats rule-based in all 30 scenario x metric means (Python plant)"
CLAIM10 = "all 30 comparisons: Holm-corrected Wilcoxon p < 0.01 and rank-biserial = 1.0 (15 seeds)"
CLAIM11 = "every gain stays positive under every +-20 % perturbation"
CLAIM13 = "zero hard-constraint violations under the shield; sampled runs re-run exactly"
EXPERIMENTS = ("main", "ablation", "sensitivity", "design", "design_check", "heldout")


@pytest.fixture(scope="module")
def main():
    return ex.load("main")


@pytest.fixture(scope="module")
def stats(main):
    return ex.statistics(ex.gains(main))


def _worst(df, col):
    r = df.loc[df[col].idxmin()]
    return f"{r['scenario']}/{r['metric']}"


def test_g09_mpc_beats_rule_based_on_every_mean(gate, stats):
    n_pos = int((stats.mean_gain_pct > 0).sum())
    neg = stats[stats.mean_gain_pct <= 0]
    detail = "; ".join(f"{r.scenario}/{r.metric} {r.mean_gain_pct:+.1f} %" for r in neg.itertuples()) or "none"
    ok = gate("G09", "scenario x metric means with a positive gain", CLAIM9,
              f"{n_pos}/{len(stats)} (worst {_worst(stats, 'mean_gain_pct')} {stats.mean_gain_pct.min():+.1f} %; "
              f"not positive: {detail})", "30/30", n_pos == 30 and len(stats) == 30)
    assert ok


def test_g10_every_comparison_is_significant_and_unanimous(gate, stats, main):
    assert set(stats.n) == {len(ex.MAIN_SEEDS)}
    good = (stats.p_holm < 0.01) & (stats.rbc == 1.0)
    ok = gate("G10", "comparisons with p_Holm < 0.01 and rank-biserial 1.0", CLAIM10,
              f"{int(good.sum())}/{len(stats)} (max p_Holm {stats.p_holm.max():.2g}, min rank-biserial "
              f"{stats.rbc.min():.2f})", "30/30", bool(good.all()) and len(stats) == 30)
    assert ok


def test_g11_gains_stay_positive_under_perturbation(gate):
    means = ex.sensitivity_cells(ex.load("sensitivity")).reset_index()
    n_pos = int((means.gain_pct > 0).sum())
    w = means.loc[means.gain_pct.idxmin()]
    ok = gate("G11", "variant x scenario x metric gains that stay positive", CLAIM11,
              f"{n_pos}/{len(means)} over {means.variant.nunique()} variants (worst {w.variant} "
              f"{w.scenario}/{w.metric} {w.gain_pct:+.1f} %)", f"{len(means)}/{len(means)}", n_pos == len(means))
    assert ok


def test_g13_shielded_mpc_never_violates_a_hard_limit(gate):
    frames = [ex.load(e) for e in EXPERIMENTS]
    mpc = pd.concat([f[f.controller == "mpc"] for f in frames])
    total = float(mpc.violation_s.sum())
    rb = pd.concat([f[f.controller == "rule_based"] for f in frames])
    ok = gate("G13", "seconds outside a hard limit, shielded MPC, every closed-loop run", CLAIM13,
              f"{total:.0f} s over {len(mpc)} runs (rule-based: {float(rb.violation_s.sum()):.0f} s over {len(rb)})",
              "0 s", total == 0.0)
    assert ok


def test_g13_sampled_runs_reproduce_exactly(gate):
    """One run or more of every experiment, drawn with a fixed seed, re-run from scratch."""
    rng = np.random.default_rng(20261212)
    sample = []
    for e in EXPERIMENTS:
        plan = ex.plan(e)
        fast = [r for r in plan if r.model != "oracle" and r.scenario in ("A", "C", "E", "REAL_hot")]
        fast = fast or [r for r in plan if r.model != "oracle"]  # heldout has only the long trip
        sample.append(fast[int(rng.integers(len(fast)))])
    sample.append(ex.Run("main", "C", "rule_based", "", "nominal", int(rng.integers(15))))
    committed_runs = {e: ex.load(e) for e in EXPERIMENTS}
    worst = 0.0
    for run in sample:
        fresh = ex.execute(run)
        df = committed_runs[run.experiment]
        row = df[(df.scenario == run.scenario) & (df.controller == run.controller) & (df.model == run.model)
                 & (df.variant == run.variant) & (df.seed == run.seed)]
        assert len(row) == 1, run
        for m in metrics.ALL_METRICS:
            committed = float(row[m].iloc[0])
            worst = max(worst, abs(fresh[m] - committed) / max(abs(committed), 1e-300))
    # the committed CSV keeps 10 significant digits
    ok = gate("G13", "re-run of sampled runs vs committed results/runs, max relative difference", CLAIM13,
              f"{worst:.1e} over {len(sample)} runs x {len(metrics.ALL_METRICS)} KPIs", "<= 1e-9", worst <= 1e-9)
    assert ok
