import numpy as np
import pytest

from openev import plant
from openev.params import PlantParams
from openev.physics import body, cabin, exterior, moisture

P = PlantParams()
X = np.array([0.8, 305.0, 303.0, 318.0, 325.0, 900.0, 330.0, 0.012])
# ..., t_sky, q_glaz, q_body, v_air, w_amb, p_amb
D = np.array([15e3, 308.15, 800.0, 2.0, 290.0, 300.0, 1800.0, 12.0, 0.014, 101325.0])


def test_cabin_and_co2_derivative_by_hand_with_hvac_off():
    u = np.zeros(5)
    x1 = plant.step(X, u, D, P)[0]
    c, bp = P.cabin, P.body
    m = c.m_inf_kg_s
    q_tr, q_abs = 300.0, bp.alpha_body * 1800.0
    d_air = (2 * c.q_occ_W + (1 - c.beta_trim) * q_tr + m * c.cp_air_J_kgK * (308.15 - 318.0)
             + c.h_at_W_K * (325.0 - 318.0) + c.h_ae_W_K * (330.0 - 318.0)) / c.c_air_J_K
    d_trim = (c.beta_trim * q_tr + c.h_at_W_K * (318.0 - 325.0) + c.h_ie_W_K * (330.0 - 325.0)) / c.c_trim_J_K
    a = body.exterior_areas(bp)
    h_out = bp.h_natural_W_m2K43 * abs(330.0 - 308.15) ** (1 / 3) + c.h_forced_W_m2K_per_m_s * 12.0
    lw = bp.emissivity * exterior.SIGMA_W_M2K4 * (a["a_sky_m2"] * (290.0**4 - 330.0**4)
                                                   + a["a_gnd_m2"] * (308.15**4 - 330.0**4))
    d_env = (q_abs + c.h_ae_W_K * (318.0 - 330.0) + c.h_ie_W_K * (325.0 - 330.0)
             + a["a_ext_m2"] * h_out * (308.15 - 330.0) + lw) / c.c_env_J_K
    d_co2 = (2 * P.air.co2_gen_m3_s * 1e6 - m / c.rho_air_kg_m3 * (900.0 - P.air.co2_amb_ppm)) / c.volume_m3
    assert x1[3] - X[3] == pytest.approx(d_air)
    assert x1[4] - X[4] == pytest.approx(d_trim)
    assert x1[5] - X[5] == pytest.approx(d_co2)
    assert x1[6] - X[6] == pytest.approx(d_env)
    assert lw < 0 and d_env < 0  # a hot shell under a cold sky loses heat


def test_battery_derivative_by_hand():
    u = np.array([0.0, 0.0, 0.5, 0.0, 0.0])
    x1, f = plant.step(X, u, D, P, with_flows=True)
    b = P.battery
    p_pump = P.heat_pump.p_pump_max_W * 0.125
    p_load = 15e3 + P.vehicle.p_aux_W + p_pump
    v = b.n_series * (b.ocv_0_V + b.ocv_slope_V * 0.8)
    r = b.r0_ref_ohm * np.exp(b.r0_ea_J_mol / 8.314462618 * (1 / 305.0 - 1 / b.t_ref_K))
    i = (v - np.sqrt(v * v - 4 * r * p_load)) / (2 * r)
    g = b.g_cs_W_K + 0.5 * b.g_cs_pump_W_K
    assert f["i_A"][0] == pytest.approx(i)
    assert x1[0, 0] - 0.8 == pytest.approx(-i / (3600 * 60.0))
    assert x1[0, 1] - 305.0 == pytest.approx((i * i * r - g * 2.0) / b.c_core_J_K)
    assert x1[0, 2] - 303.0 == pytest.approx((g * 2.0 + p_pump - b.ha_W_K * (303.0 - 308.15)) / b.c_surf_J_K)


def test_capacity_split_moves_cooling_between_cabin_and_battery():
    u = np.array([[1.0, 1.0, 1.0, 0.0, s] for s in (0.0, 0.5, 1.0)])
    _, f = plant.step(np.tile(X, (3, 1)), u, np.tile(D, (3, 1)), P, with_flows=True)
    assert f["q_cab_hvac_W"][0] < f["q_cab_hvac_W"][1] < f["q_cab_hvac_W"][2] == 0.0
    assert f["q_batt_hvac_W"][0] == 0.0 > f["q_batt_hvac_W"][1] > f["q_batt_hvac_W"][2]
    assert np.all(f["p_comp_W"] == P.heat_pump.p_comp_max_W)  # one compressor, same power


def test_heating_mode_below_switch():
    d = np.array([5e3, 263.15, 0.0, 1.0, 250.0, 0.0, 0.0, 10.0, 0.0015, 101325.0])
    x = np.array([0.8, 263.15, 263.15, 263.15, 263.15, 420.0, 263.15, 0.0015])
    _, f = plant.step(x, np.array([1.0, 1.0, 1.0, 0.0, 0.3]), d, P, with_flows=True)
    assert f["cooling"][0] == 0.0 and f["q_cab_hvac_W"][0] > 0 and f["q_batt_hvac_W"][0] > 0
    assert f["p_comp_W"][0] == P.heat_pump.p_heat_max_W


def test_batch_equals_rows():
    rng = np.random.default_rng(1)
    xs = X + rng.normal(0, [0.05, 3, 3, 5, 5, 200, 5, 0.001], (64, 8))
    us = rng.uniform(0, 1, (64, 5))
    ds = np.abs(D + rng.normal(0, [5e3, 5, 100, 0, 5, 50, 200, 3, 0.001, 1e3], (64, 10)))
    batch = plant.step(xs, us, ds, P)
    rows = np.vstack([plant.step(xs[i], us[i], ds[i], P) for i in range(64)])
    np.testing.assert_array_equal(batch, rows)


def test_compiled_step_is_its_source_run_by_numpy():
    """The compiled plant (numba, row by row) and the same source run by numpy on whole columns
    agree to round-off on states and on every flow, in cooling and heating, wet and dry coils,
    and over a whole held block (:class:`openev.plant.PythonPlant`)."""
    rng = np.random.default_rng(2)
    xs = X + rng.normal(0, [0.05, 3, 3, 5, 5, 200, 5, 0.003], (256, 8))
    xs[:, 7] = np.clip(xs[:, 7], 0.001, 0.03)
    us = rng.uniform(0, 1, (256, 5))
    ds = np.abs(D + rng.normal(0, [20e3, 12, 150, 0, 10, 150, 600, 8, 0.004, 2e3], (256, 10)))
    ds[:, 2] = np.minimum(ds[:, 2], 1200.0)
    assert (ds[:, 1] < P.heat_pump.t_mode_switch_K).any() and (ds[:, 1] >= P.heat_pump.t_mode_switch_K).any()
    fast, f_fast = plant.step(xs, us, ds, P, with_flows=True)
    slow, f_slow = plant.step(xs, us, ds, P, with_flows=True, compiled=False)
    np.testing.assert_allclose(fast, slow, rtol=1e-13, atol=1e-300)
    assert (f_fast["m_cond_kg_s"] > 0).any() and (f_fast["m_cond_kg_s"] == 0).any()  # wet and dry coils
    for k in plant.FLOW_NAMES:
        np.testing.assert_allclose(f_fast[k], f_slow[k], rtol=1e-12, atol=1e-9, err_msg=k)
    held = plant.PythonPlant(P)
    held.reset(xs[0])
    block, rec = held.advance(us[0], np.repeat(ds[:1], 10, axis=0))
    x = xs[:1]
    for k in range(10):
        x, f = plant.step(x, us[:1], ds[:1], P, with_flows=True, compiled=False)
        np.testing.assert_allclose(block[k], x[0], rtol=1e-13)
        assert rec["q_lat_W"][k] == pytest.approx(f["q_lat_W"][0], rel=1e-12, abs=1e-9)


def test_compiled_fog_margin_is_its_numpy_composition():
    """The compiled fog margin equals the same film, glazing and dew-point functions run by numpy."""
    rng = np.random.default_rng(5)
    xw = np.array([0.8, 285.0, 283.0, 288.0, 287.0, 900.0, 275.0, 0.006])
    xw = xw + rng.normal(0, [0.05, 3, 3, 6, 5, 200, 6, 0.002], (200, 8))
    xw[:, 7] = np.clip(xw[:, 7], 0.001, 0.02)
    uw = rng.uniform(0, 1, (200, 5))
    dw = np.abs(np.array([15e3, 268.15, 100.0, 2.0, 255.0, 30.0, 100.0, 12.0, 0.002, 101325.0])
                + rng.normal(0, [5e3, 15, 50, 0, 10, 20, 50, 8, 0.001, 1e3], (200, 10)))
    margin = plant.fog_margin_K(xw, uw, dw, P)
    assert (margin < 0).any() and (margin > 0).any()
    _, f = plant.step(xw, uw, dw, P, with_flows=True, compiled=False)
    cab = P.cabin
    h_in = cabin.glass_film_W_m2K(uw[:, 1], cab)
    t_sup = plant.supply_air_K(xw, uw, f, dw, P)
    t_film = (cab.h_glass_in_W_m2K * xw[:, 3] + cab.h_glass_defrost_W_m2K * uw[:, 1] * t_sup) / h_in
    t_glass = cabin.glazing_inner_K(t_film, dw[:, 1], dw[:, 4], dw[:, 7], h_in, P.reference.cab_h_forced_W_m2K_per_m_s, P.body)
    np.testing.assert_allclose(margin, moisture.fog_margin_K(t_glass, xw[:, 7], dw[:, 9]), rtol=0, atol=1e-8)


@pytest.mark.parametrize("bad_u, match", [
    ([1.2, 0, 0, 0, 0], "u_comp.*outside"), ([0, 0, 0, -0.1, 0], "f_fresh.*outside"),
    ([0, np.nan, 0, 0, 0], "u_blow.*NaN"), ([0, 0, 0, 0, np.inf], "s_batt.*NaN"),
])
def test_bad_commands_raise(bad_u, match):
    with pytest.raises(ValueError, match=match):
        plant.step(X, np.array(bad_u, float), D, P)


def test_bad_states_and_shapes_raise():
    with pytest.raises(ValueError, match="t_air_K.*NaN"):
        plant.step(np.where(np.arange(8) == 3, np.nan, X), np.zeros(5), D, P)
    with pytest.raises(ValueError, match="shape"):
        plant.step(X[:6], np.zeros(5), D, P)
    with pytest.raises(ValueError, match="kelvin"):
        plant.step(np.array([0.5, 25.0, 25.0, 25.0, 25.0, 420.0, 25.0, 0.01]), np.zeros(5), D, P)
    with pytest.raises(ValueError, match="kelvin"):  # a sky temperature in Celsius
        plant.step(X, np.zeros(5), np.where(np.arange(10) == 4, -10.0, D), P)
    with pytest.raises(ValueError, match="non-negative"):
        plant.step(X, np.zeros(5), np.where(np.arange(10) == 6, -1.0, D), P)
    with pytest.raises(ValueError, match="non-negative"):  # a humidity ratio below zero
        plant.step(X, np.zeros(5), np.where(np.arange(10) == 8, -1e-3, D), P)
    with pytest.raises(ValueError, match="p_amb_Pa.*outside"):  # a pressure in kPa
        plant.step(X, np.zeros(5), np.where(np.arange(10) == 9, 101.3, D), P)


def test_parked_hot_soak_reaches_its_steady_state():
    # HVAC off, constant sun and sky: the cabin settles where the envelope's exterior takes what the sun brings
    x = np.array([[0.8, 308.15, 308.15, 308.15, 308.15, 420.0, 308.15, 0.01]])
    d = np.array([[0.0, 308.15, 850.0, 0.0, 295.0, 350.0, 2000.0, 2.0, 0.01, 101325.0]])
    for _ in range(4000):  # 80 000 s at 20 s steps (stable: the air node's time constant is ~150 s)
        x = plant.step(x, np.zeros((1, 5)), d, P, dt_s=20.0, check=False)
    c, bp = P.cabin, P.body
    g_inf = c.m_inf_kg_s * c.cp_air_J_kgK
    t_air, t_trim, t_env = x[0, 3], x[0, 4], x[0, 6]
    q_ext = float(np.asarray(plant.flows(x, np.zeros((1, 5)), d, P)["q_env_W"])[0])
    # steady: every node's balance is zero, and all the sun leaves through the exterior and the leaks
    assert (c.beta_trim * 350.0 + c.h_at_W_K * (t_air - t_trim) + c.h_ie_W_K * (t_env - t_trim)
            == pytest.approx(0.0, abs=1e-6))
    assert (bp.alpha_body * 2000.0 + c.h_ae_W_K * (t_air - t_env) + c.h_ie_W_K * (t_trim - t_env) + q_ext
            == pytest.approx(0.0, abs=1e-6))
    assert 350.0 + bp.alpha_body * 2000.0 + q_ext + g_inf * (308.15 - t_air) == pytest.approx(0.0, abs=1e-6)
    assert min(t_env, t_trim, t_air) > 308.15 and t_trim > t_air  # sun-heated shell and seats above the air


def test_observe_capacity_weighted():
    y = plant.observe(X, P)
    b = P.battery
    assert y[1] == pytest.approx((b.c_core_J_K * 305.0 + b.c_surf_J_K * 303.0) / (b.c_core_J_K + b.c_surf_J_K))
    assert (y[0], y[2], y[3]) == (X[0], X[3], X[5])


def test_the_admissible_box_accepts_exactly_what_the_detailed_checks_accept():
    """validate's fast path (one box per array) and its detailed checks (_explain) agree on inputs drawn
    across and beyond every bound, one column off at a time, NaN and infinity included."""
    from openev.plant import _D_HI, _D_LO, _X_HI, _X_LO, _explain

    rng = np.random.default_rng(4)
    x0 = (_X_LO + _X_HI) / 2
    d0 = (_D_LO + _D_HI) / 2
    u0 = np.full(5, 0.5)
    cases = []
    for base, lo, hi, which in ((x0, _X_LO, _X_HI, 0), (u0, np.zeros(5), np.ones(5), 1), (d0, _D_LO, _D_HI, 2)):
        for j in range(len(base)):
            span = hi[j] - lo[j]
            for v in (lo[j], hi[j], lo[j] - 1e-9 * span, hi[j] + 1e-9 * span, np.nan, np.inf, -np.inf,
                      *rng.uniform(lo[j] - 0.2 * span, hi[j] + 0.2 * span, 4), 100.0, 149.0, -1.0):
                arrs = [x0.copy(), u0.copy(), d0.copy()]
                arrs[which][j] = v
                cases.append(arrs)
    n_bad = 0
    for x, u, d in cases:
        try:
            _explain(x[None], u[None], d[None])
            detailed_ok = True  # pragma: no cover - _explain always raises
        except AssertionError:
            detailed_ok = True  # no check failed
        except ValueError:
            detailed_ok = False
        try:
            plant.validate(x, u, d)
            fast_ok = True
        except ValueError:
            fast_ok = False
        assert fast_ok == detailed_ok, (x, u, d)
        n_bad += not fast_ok
    assert 0 < n_bad < len(cases)  # both outcomes occur
