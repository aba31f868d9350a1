"""G09 closed loop, G10 statistics, G11 sensitivity, and the closed-loop part of G13.

All read the committed per-run results in ``results/runs/`` (written by ``make
experiments``) and recompute their statistics; G13 also checks that the committed runs come
from the current inputs, re-derives every table and macro that follows from them, and
re-runs a freshly drawn sample from scratch against the committed numbers."""

import os
import secrets

import pandas as pd
import pytest

from openev import derived
from openev import experiments as ex
from openev.experiments import verify

CLAIM9 = "shielded Sci-ML MPC beats the tuned rule-based baseline in all 30 scenario x metric means (Python plant)"
CLAIM10 = "all 30 comparisons: Holm-corrected Wilcoxon p < 0.01 and rank-biserial = 1.0 (15 seeds)"
CLAIM11 = "every gain stays positive under every +-20 % perturbation"
CLAIM13 = "zero hard-constraint violations under the shield; sampled runs re-run exactly"


@pytest.fixture(scope="module")
def main():
    return ex.load("main")


@pytest.fixture(scope="module")
def stats(main):
    return ex.statistics(ex.gains(main))


def _worst(df, col):
    r = df.loc[df[col].idxmin()]
    return f"{r['scenario']}/{r['metric']}"


@pytest.mark.xfail(strict=True, reason="on the issue-23 protocol, regenerated on the issue-38 arithmetic (the same bits on "
                   "any CPU; Box-Muller noise draws, so every seed drew new noise), 28/30: C's comfort -64.9 % (PMV RMS 0.513 "
                   "vs 0.352 for 1.18 vs 1.96 kWh: after the pull-down the MPC holds 25.5 degC at compressor 0.36 where the "
                   "tuned baseline's PMV-neutral target holds 24.0 degC at 0.73) and A's comfort -2.3 % (2.244 vs 2.202), "
                   "where both controllers pull a soaked cabin down at full blower and the MPC eases the compressor (0.90 "
                   "vs 1.00) for 8 % less energy (1.18 vs 1.28 kWh); against the production default also 28/30 (A's comfort "
                   "-1.4 %, REAL_cold's energy -12.5 %)")

def test_g09_mpc_beats_rule_based_on_every_mean(gate, stats):
    n_pos = int((stats.mean_gain_pct > 0).sum())
    neg = stats[stats.mean_gain_pct <= 0]
    detail = "; ".join(f"{r.scenario}/{r.metric} {r.mean_gain_pct:+.1f} %" for r in neg.itertuples()) or "none"
    ok = gate("G09", "scenario x metric means with a positive gain", CLAIM9,
              f"{n_pos}/{len(stats)} (worst {_worst(stats, 'mean_gain_pct')} {stats.mean_gain_pct.min():+.1f} %; "
              f"not positive: {detail})", "30/30", n_pos == 30 and len(stats) == 30)
    assert ok


@pytest.mark.xfail(strict=True, reason="regenerated on the issue-38 arithmetic, 14/30 (max p_Holm 0.84, min rank-biserial "
                   "-1.00): with trips that differ, 14 cells are not unanimous over the 15 trips (among them A's energy "
                   "+4.7 % and E's energy +0.9 %, p_Holm 0.84) and the two comfort cells that go against the MPC (A and C, "
                   "unanimously)")

def test_g10_every_comparison_is_significant_and_unanimous(gate, stats, main):
    assert set(stats.n) == {len(ex.MAIN_SEEDS)}
    good = (stats.p_holm < 0.01) & (stats.rbc == 1.0)
    ok = gate("G10", "comparisons with p_Holm < 0.01 and rank-biserial 1.0", CLAIM10,
              f"{int(good.sum())}/{len(stats)} (max p_Holm {stats.p_holm.max():.2g}, min rank-biserial "
              f"{stats.rbc.min():.2f})", "30/30", bool(good.all()) and len(stats) == 30)
    assert ok


@pytest.mark.xfail(strict=True, reason="regenerated on the issue-38 arithmetic (fresh seeds 300-301, the tuned baseline), "
                   "572/660 over 22 variants (worst heat_pump.cop_cool_ref*0.8 A/grad_mean_K -117.5 %): of the 88 exceptions "
                   "64 are comfort cells, 18 gradient and 6 energy (A 40, C 22, D 17, E 8, REAL_hot 1); CO2 and health stay "
                   "positive under every variant")

def test_g11_gains_stay_positive_under_perturbation(gate):
    means = ex.sensitivity_cells(ex.load("sensitivity")).reset_index()
    n_pos = int((means.gain_pct > 0).sum())
    w = means.loc[means.gain_pct.idxmin()]
    ok = gate("G11", "variant x scenario x metric gains that stay positive", CLAIM11,
              f"{n_pos}/{len(means)} over {means.variant.nunique()} variants (worst {w.variant} "
              f"{w.scenario}/{w.metric} {w.gain_pct:+.1f} %)", f"{len(means)}/{len(means)}", n_pos == len(means))
    assert ok


@pytest.mark.xfail(strict=True, reason="regenerated on the issue-38 arithmetic, 1159 s over the MPC runs: 681 s in four "
                   "early design steps on one hot development trip (E seed 102, the pack over its limit: plain 310 s, "
                   "bounds 146 s, pump floor 153 s, steps 72 s; the production default leaves that trip's pack over its "
                   "limit for 602 s, and E seeds 101 and 104 for 249 and 308 s), 470 s of the cabin outside its limits "
                   "after the pull-down in one cold trip of the Koopman-model MPC (ablation, REAL_cold seed 2) and 8 s of a "
                   "fogged windshield in one held-out trip of the paper's MPC (HO_long_mixed seed 11: the shield's "
                   "cooling-mode defog cools the glass below the cabin's dew point)")

def test_g13_shielded_mpc_never_violates_a_hard_limit(gate):
    frames = [ex.load(e) for e in ex.EXPERIMENTS]
    mpc = pd.concat([f[f.controller == "mpc"] for f in frames])
    total = float(mpc.violation_s.sum())
    rb = pd.concat([f[f.controller.isin(ex.RULE_BASED)] for f in frames])
    ok = gate("G13", "seconds outside a hard limit, shielded MPC, every closed-loop run", CLAIM13,
              f"{total:.0f} s over {len(mpc)} runs (rule-based: {float(rb.violation_s.sum()):.0f} s over {len(rb)})",
              "0 s", total == 0.0)
    assert ok


RERUN_BUDGET_S = float(os.environ.get("OPENEV_RERUN_BUDGET_S", "120"))


def sample_seed() -> int:
    """The seed of the re-run draw: ``$OPENEV_RERUN_SEED`` if set, else a fresh one for every invocation."""
    return int(os.environ.get("OPENEV_RERUN_SEED", secrets.randbelow(2**31)))


def test_g13_sampled_runs_reproduce_exactly(gate):
    """A sample drawn afresh on every invocation (every experiment, both controllers), re-run from scratch.

    The draw's seed is printed; ``OPENEV_RERUN_SEED=<seed>`` repeats a draw and
    ``OPENEV_RERUN_BUDGET_S`` sets the estimated time budget (default 120 s).
    """
    seed = sample_seed()
    print(f"G13 re-run sample: OPENEV_RERUN_SEED={seed}")
    sample = verify.draw_sample(seed, RERUN_BUDGET_S)
    worst, where = verify.rerun(sample)
    n_exp = len({r.experiment for r in sample})
    n_mpc = sum(r.controller == "mpc" for r in sample)
    # the committed CSV keeps 10 significant digits
    passed = worst <= verify.TOLERANCE and n_exp == len(verify.POOL_EXPERIMENTS)
    print(f"G13 re-run sample: seed {seed}, {len(sample)} runs ({n_mpc} MPC, {len(sample) - n_mpc} rule-based; "
          f"{n_exp} experiments), max relative difference {worst:.1e}" + (f" ({where})" if worst > verify.TOLERANCE else ""))
    # the committed gate table stays the same from draw to draw: the draw's details go to the log above
    ok = gate("G13", "re-run of a sample drawn afresh (every experiment, both controllers) vs committed results/runs",
              CLAIM13, "every sampled run within 1e-9 relative on every KPI" if passed else
              f"{worst:.1e} ({where}), draw seed {seed}", "<= 1e-9", passed)
    assert ok, f"seed {seed}: worst {worst:.1e} at {where}"


def test_g13_committed_runs_come_from_the_current_inputs(gate):
    """Each results/runs/<experiment>.csv was written by the run engine from today's code, data, lock, models and scenarios."""
    problems = {e: ex.provenance_problems(e) for e in (*ex.EXPERIMENTS, "baseline_design")}
    bad = {e: p for e, p in problems.items() if p}
    detail = "; ".join(f"{e}: {p[0]}" + (f" (+{len(p) - 1} more)" if len(p) > 1 else "") for e, p in bad.items())
    ok = gate("G13", "committed run files produced by the current inputs (code, data manifest, lock, models, scenarios)",
              CLAIM13, f"{len(problems) - len(bad)}/{len(problems)} experiments" + (f"; {detail}" if bad else ""),
              "all", not bad)
    assert ok, detail


def test_g13_tables_and_macros_rederive_from_the_runs(gate):
    """Every table and value macro that follows from the runs alone, re-derived and compared byte for byte."""
    diffs, n = derived.check()
    ok = gate("G13", "tables and value macros re-derived from the committed runs, files that differ", CLAIM13,
              f"{len(diffs)} of {n}" + (f": {diffs[0]}" if diffs else ""), "0", not diffs)
    assert ok, "\n".join(diffs)
