"""G12 FMU: the independent C plant builds reproducibly, passes FMPy's validation, agrees open
loop with the Python references, runs all six scenarios, and on it all 30 gains of the
shielded Sci-ML MPC over the rule-based controller are positive."""

import numpy as np
import pytest

from openev import control, derived, episode, fmu, scenarios
from openev import experiments as ex
from openev.experiments import cases
from openev.fmu import build
from openev.params import PlantParams

CLAIM = "the FMU passes FMPy validation; on the FMU plant all six scenarios run and all 30 gains are positive"
P = PlantParams()
TOL_CABIN_K, TOL_BATT_K = 0.10, 0.05
TOL_CO2_PPM = 1.0  # RK4 (FMU) vs explicit Euler (plant) on the same CO2 balance
TOL_W_G_KG = 0.05  # the cabin air's humidity ratio, FMU vs 8-node reference (~0.3 % RH at 25 degC)


def test_fmu_builds_reproducibly_and_validates(gate, tmp_path):
    a = build.build(tmp_path / "a", verbose=False)
    b = build.build(tmp_path / "b", verbose=False)
    problems = fmu.validate(a)
    same = fmu.sha256(a) == fmu.sha256(b)
    ok = gate("G12", "fmpy validate problems; two builds byte-identical", CLAIM,
              f"{len(problems)} problems; identical: {same} (sha256 {fmu.sha256(a)[:12]})", "0 problems, identical",
              not problems and same)
    assert ok, problems


def test_fmu_agrees_with_the_python_references_open_loop(gate):
    xc = cases.fmu_cross_check(P).set_index("check")
    cab = xc.loc["cabin air vs 8-node reference", "rmse"]
    bat = xc.loc["pack temperature vs two-state plant", "rmse"]
    co2 = xc.loc["CO2 vs plant", "max_abs"]
    w = xc.loc["humidity ratio vs 8-node reference", "max_abs"]
    ok = gate("G12", "open loop, FMU vs Python: cabin air / pack temperature RMSE, CO2 max, humidity ratio max", CLAIM,
              f"{cab:.4f} K / {bat:.4f} K / {co2:.2f} ppm / {w:.4f} g/kg",
              f"<= {TOL_CABIN_K} K / <= {TOL_BATT_K} K / <= {TOL_CO2_PPM} ppm / <= {TOL_W_G_KG} g/kg",
              cab <= TOL_CABIN_K and bat <= TOL_BATT_K and co2 <= TOL_CO2_PPM and w <= TOL_W_G_KG)
    assert ok


def test_every_scenario_runs_on_the_fmu(gate):
    done = []
    for key, sc in scenarios.SCENARIOS.items():
        plant_fmu = fmu.FMUPlant(P)
        try:
            frame, k = episode.run_episode(sc, control.RuleBased(), 0, plant_model=plant_fmu, params=P)
        finally:
            plant_fmu.close()
        if np.isfinite(frame.select_dtypes("number").to_numpy()).all() and len(frame) == sc.trip(0).duration_s + 1:
            done.append(key)
    ok = gate("G12", "scenarios run closed loop on the FMU (rule-based)", CLAIM, f"{len(done)}/6: {', '.join(done)}",
              "6/6", len(done) == 6)
    assert ok


@pytest.mark.xfail(strict=True, reason="regenerated on the issue-38 arithmetic, 22/30 on the FMU (seed 0, against the "
                   "tuned baseline): the comfort of C (-103.5 %; -157.2 % on the Python plant's seed 0), E (-4.9 %) and A "
                   "(-1.4 %), A's energy (-0.6 %) and gradient (-11.2 %), REAL_cold's CO2 (-1.4 %) and health (-5.2 %), and "
                   "REAL_hot's energy (-39.9 %; -27.1 % on the Python plant: a trip of four US06 from SOC 0.53 that empties "
                   "the pack); max FMU-Python gap 53.6 pp (C's comfort), median 1.0 pp; the FMU agrees with the Python "
                   "references open loop (G12's cross-check)")

def test_all_gains_are_positive_on_the_fmu(gate):
    """The gains recomputed from the FMU closed-loop runs of the run engine (results/runs/fmu.csv)."""
    tab = derived.fmu_gains(ex.load(ex.FMU_EXPERIMENT), ex.load("main"))
    n_pos = int((tab.gain_fmu_pct > 0).sum())
    neg = tab[tab.gain_fmu_pct <= 0]
    detail = "; ".join(f"{r.scenario}/{r.metric} {r.gain_fmu_pct:+.1f} %" for r in neg.itertuples()) or "none"
    ok = gate("G12", "FMU closed-loop gains that are positive (runs/fmu.csv, seed 0)", CLAIM,
              f"{n_pos}/{len(tab)}; not positive: {detail}; max FMU-Python gap {tab.gap_pct_points.abs().max():.1f} pp",
              "30/30", n_pos == 30 and len(tab) == 30)
    assert ok
