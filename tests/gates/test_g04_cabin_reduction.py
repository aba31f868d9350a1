"""G04 cabin reduction: the plant's three-node cabin reproduces the converged 8-node reference
cabin within 0.70 degC RMSE on the hot-soak and pull-down cases, >= 80 % below a one-node cabin
identified the same way, and its parameters are the reduction of the reference."""

import pandas as pd
import pytest

from openev import paths
from openev.params import PlantParams, table
from openev.validation import cabin_reference as rc

CLAIM = "three-node plant cabin vs converged 8-node cabin RMSE <= 0.70 degC and >= 80 % below one-node"
TOL_RMSE_K, MIN_GAIN, TOL_CONV_K = 0.70, 0.80, 0.01
P = PlantParams()


@pytest.fixture(scope="module")
def cases():
    return rc.cases(P)


@pytest.fixture(scope="module")
def one_node(cases):
    return rc.identify_one_node([c for c in cases if c.key in rc.ID_CASES], P)


FIT = 1e-6  # values behind a least-squares fit (the one-node cabin): far below the printed digits, above LAPACK's noise


@pytest.fixture(scope="module")
def convergence(cases):
    return {c.key: rc.convergence(c, P) for c in cases}


def test_reference_is_converged_in_time(gate, convergence):
    w = max(convergence.values())
    ok = gate("G04", "halving the HVAC and exterior hold of the 8-node reference changes T_air by", CLAIM,
              f"max {w:.2e} K (soak and pull-downs)", f"< {TOL_CONV_K} K", w < TOL_CONV_K)
    assert ok


def test_plant_cabin_matches_reference_and_beats_one_node(gate, cases, one_node, convergence, printed):
    res = [rc.compare(c, P, one_node) for c in cases]
    _check_printed(res, one_node, convergence, printed)
    worst = max(res, key=lambda r: r["rmse_plant_K"])
    gain = min(1 - r["rmse_plant_K"] / r["rmse_one_node_K"] for r in res)
    detail = ", ".join(f"{r['case']} {r['rmse_plant_K']:.2f}/{r['rmse_one_node_K']:.2f}" for r in res)
    ok1 = gate("G04", "three-node vs 8-node T_air RMSE, worst case", CLAIM,
               f"{worst['rmse_plant_K']:.3f} K ({worst['case']}); three/one-node K: {detail}",
               f"<= {TOL_RMSE_K} K", worst["rmse_plant_K"] <= TOL_RMSE_K)
    ok2 = gate("G04", "RMSE reduction three-node vs identified one-node, worst case", CLAIM,
               f"{100 * gain:.1f} %", f">= {100 * MIN_GAIN:.0f} %", gain >= MIN_GAIN)
    held_out = [r for r in res if not r["identification"]]
    assert held_out, "at least one case must be held out of the identification"
    assert ok1 and ok2, res


def test_plant_cabin_parameters_are_the_reduction(gate, cases):
    ident = rc.identify_plant_cabin([c for c in cases if c.key in rc.ID_CASES], P)
    dev = {k: abs(v / getattr(P.cabin, k) - 1) for k, v in ident["values"].items()}
    inside = all(ident["lower"][k] <= v <= ident["upper"][k] for k, v in ident["values"].items())
    sources = table().set_index("name").loc[list(rc.ID_FIELDS), "source"]
    w = max(dev.values())
    ok = gate("G04", "re-identified three-node parameters vs the plant defaults", CLAIM,
              f"max deviation {100 * w:.2f} % ({max(dev, key=dev.get)}), all inside bounds: {inside}",
              "<= 1 % (rounding)", w <= 0.01 and inside)
    assert ok, ident
    assert (sources == "reduced").all()
    caps = rc.capacities(P.reference)  # the capacities are the reference's sums, not identified
    assert all(getattr(P.cabin, k) == pytest.approx(v, rel=1e-12) for k, v in caps.items()), caps


def _check_printed(res, one_node, convergence, printed):
    """What the paper prints from the cabin reduction (notebook 04: value macros and ``tab05``) is what G04 measures."""
    by = {r["case"]: r for r in res}
    gains = [100 * (1 - r["rmse_plant_K"] / r["rmse_one_node_K"]) for r in res]
    for macro, value, rel in (
            ("CabinPlantRmseWorst", max(r["rmse_plant_K"] for r in res), 1e-9),
            ("CabinPlantRmseHeldOut", by["pulldown_E"]["rmse_plant_K"], 1e-9),
            ("CabinPlantRmseSoak", by["soak"]["rmse_plant_K"], 1e-9),
            ("CabinFrontRearMax", max(r["front_rear_max_K"] for r in res), 1e-9),
            ("CabinConvergence", max(convergence.values()), 1e-9),
            ("CabinOneNodeRmseBest", min(r["rmse_one_node_K"] for r in res), FIT),
            ("CabinReductionPctMin", min(gains), FIT),
            ("CabinOneNodeC", one_node["c_J_K"] / 1e3, FIT), ("CabinOneNodeUA", one_node["ua_W_K"], FIT),
            ("CabinOneNodeBodySun", 100 * one_node["f_body"], FIT)):
        printed("cabin_reference", macro, value, rel)
    tab = pd.read_csv(paths.TABLES / "tab05_cabin_reference.csv")
    assert list(tab.case) == [r["label"] for r in res], "tab05_cabin_reference.csv lists other cases than G04 runs"
    for row, r, g in zip(tab.itertuples(), res, gains):
        for col, value, rel in (("rmse_plant_K", r["rmse_plant_K"], 1e-9), ("front_rear_max_K", r["front_rear_max_K"], 1e-9),
                                ("convergence_K", convergence[r["case"]], 1e-9), ("rmse_one_node_K", r["rmse_one_node_K"], FIT),
                                ("reduction_pct", g, FIT)):
            assert abs(getattr(row, col) - value) <= rel * abs(value), (
                f"tab05_cabin_reference.csv prints {col} = {getattr(row, col)!r} for {r['case']} but G04 measures {value!r}: "
                "notebook 04's output is stale or was edited")
