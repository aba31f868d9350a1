"""G04 cabin reduction: the plant's three-node cabin reproduces the converged 8-node reference
cabin within 0.70 degC RMSE on the hot-soak and pull-down cases, >= 80 % below a one-node cabin
identified the same way, and its parameters are the reduction of the reference."""

import pytest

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


def test_reference_is_converged_in_time(gate, cases):
    w = max(rc.convergence(c, P) for c in cases)
    ok = gate("G04", "halving the HVAC and exterior hold of the 8-node reference changes T_air by", CLAIM,
              f"max {w:.2e} K (soak and pull-downs)", f"< {TOL_CONV_K} K", w < TOL_CONV_K)
    assert ok


def test_plant_cabin_matches_reference_and_beats_one_node(gate, cases, one_node):
    res = [rc.compare(c, P, one_node) for c in cases]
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
