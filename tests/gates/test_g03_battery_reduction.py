"""G03 battery reduction: the N-node battery reference is converged; the two-state model
matches the converged reference within 0.10 degC RMSE on every scenario's battery load."""

import numpy as np
import pandas as pd
import pytest

from openev import control, episode, paths, scenarios
from openev.experiments import cases
from openev.params import PlantParams
from openev.validation import battery_reference as rb

CLAIM = "N-node battery reference converged; two-state vs converged reference RMSE <= 0.10 degC"
TOL_RMSE_K = 0.10
P = PlantParams()


@pytest.fixture(scope="module")
def loads():
    return {k: cases.battery_load(sc, 0, P) for k, sc in scenarios.SCENARIOS.items()}


def test_reference_is_converged_in_space_and_time(gate, loads):
    worst = {}
    for k, (inp, t0) in loads.items():
        rows = rb.convergence(inp, t0, P, meshes=(16, 32, 64))
        worst[k] = max(max(r["dT_batt_max_K"], r["dT_core_max_K"]) for r in rows)
    w = max(worst.values())
    ok = gate("G03", "N 16->32->64 and dt 1->0.25 s change T_batt, T_core by", CLAIM,
              f"max {w:.2e} K over 6 scenarios", f"< {rb.TOL_CONVERGED_K} K", w < rb.TOL_CONVERGED_K)
    assert ok, worst


def test_two_state_matches_converged_reference(gate, loads, printed):
    res = {k: rb.compare(inp, t0, P, n_nodes=64) for k, (inp, t0) in loads.items()}
    # what the paper prints (notebook 03's table and values) is what the gate measures, row by row
    tab = pd.read_csv(paths.TABLES / "tab04_battery_reference.csv")
    assert len(tab) == len(res), f"tab04_battery_reference.csv has {len(tab)} rows for {len(res)} scenarios"
    for (k, r), row in zip(res.items(), tab.itertuples()):
        for col in ("rmse_t_batt_K", "rmse_gradient_K"):
            assert getattr(row, col) == pytest.approx(r[col], rel=1e-9), f"tab04 {row.scenario} {col} is stale"
    printed("battery_reference", "BattRefRmseMax", max(r["rmse_t_batt_K"] for r in res.values()))
    printed("battery_reference", "BattRefGradRmseMax", max(r["rmse_gradient_K"] for r in res.values()))
    worst_k = max(res, key=lambda k: res[k]["rmse_t_batt_K"])
    w = res[worst_k]["rmse_t_batt_K"]
    g = max(r["rmse_gradient_K"] for r in res.values())
    ok = gate("G03", "two-state vs 64-layer reference, T_batt RMSE", CLAIM,
              f"worst {w:.4f} K ({worst_k}); gradient RMSE <= {g:.3f} K", f"<= {TOL_RMSE_K} K", w <= TOL_RMSE_K)
    assert ok, res


def test_two_state_replay_equals_the_plant():
    """The stand-alone two-state battery is the plant's battery, bit for bit."""
    sc = scenarios.get("E")
    frame, _ = episode.run_episode(sc, control.ConstantController(cases.BATTERY_U), seed=1)
    inp = {k: v[:-1] for k, v in rb.battery_inputs(frame, P).items()}
    two = rb.simulate_two_state(inp, frame.t_core_K.iloc[0], P)
    np.testing.assert_allclose(two[:, 0], frame.t_core_K, rtol=0, atol=1e-9)
    np.testing.assert_allclose(two[:, 1], frame.t_surf_K, rtol=0, atol=1e-9)


def test_reference_steady_state_matches_slab_theory():
    """Uniform generation in a slab: at steady state the mean core excess over the surface is
    Q / G_cs (internal 3kA/L and contact in series), and the surface excess over ambient Q / hA."""
    n = 15000
    inp = {"i_A": np.full(n, 30.0), "t_amb_K": np.full(n, 298.15), "u_pump": np.zeros(n),
           "q_req_W": np.zeros(n), "cooling": np.ones(n, bool), "p_pump_W": np.zeros(n)}
    ref = rb.simulate_n_node(inp, 298.15, P, 64, dt_s=20.0)  # 300 000 s, ~14 time constants
    layers, surf = ref[-1, :-1], ref[-1, -1]
    from openev.physics import battery

    q = 30.0**2 * float(battery.r0(layers, P.battery).mean())
    assert layers.mean() - surf == pytest.approx(q / P.battery.g_cs_W_K, rel=2e-3)
    assert surf - 298.15 == pytest.approx(q / P.battery.ha_W_K, rel=2e-3)
    assert np.all(np.diff(layers) < 0)  # hottest at the mid-plane
