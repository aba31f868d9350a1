"""Psychrometrics against the tabulated values of ASHRAE Fundamentals (2021), ch. 1, table 3."""

import numpy as np
import pytest

from openev.physics import psychro as ps

# (t [degC], saturation pressure [kPa]) over ice below 0 degC, over liquid water above (ashrae2021, table 3)
TABLE3 = [(-20.0, 0.10326), (-10.0, 0.25990), (0.01, 0.61165), (20.0, 2.3389), (25.0, 3.1693), (40.0, 7.3851),
          (60.0, 19.946)]


@pytest.mark.parametrize("t_C, p_kPa", TABLE3)
def test_saturation_pressure_matches_the_table(t_C, p_kPa):
    assert ps.saturation_pressure_Pa(t_C + 273.15) / 1e3 == pytest.approx(p_kPa, rel=5e-4)


def test_humidity_ratio_dew_point_and_relative_humidity_invert_each_other():
    t = np.linspace(250.0, 330.0, 41)
    p_w = ps.saturation_pressure_Pa(t)
    np.testing.assert_allclose(ps.dew_point_K(p_w), t, rtol=0, atol=1e-9)  # the dew point of saturated air is itself
    w = ps.humidity_ratio(p_w, 101325.0)
    np.testing.assert_allclose(ps.vapour_pressure_Pa(w, 101325.0), p_w, rtol=1e-12)
    np.testing.assert_allclose(ps.relative_humidity_pct(t, w, 101325.0), 100.0, rtol=1e-12)
    # saturated air at 20 degC and sea level (table 2: 0.014758 with the real-gas enhancement factor; ideal here)
    assert ps.humidity_ratio(ps.saturation_pressure_Pa(293.15), 101325.0) == pytest.approx(0.014758, rel=6e-3)


def test_enthalpy_of_moist_air():
    assert ps.enthalpy_J_kg(273.15, 0.0) == 0.0
    # ashrae2021 eq. 30 at 20 degC and W = 0.01: 1.006 x 20 + 0.01 (2501 + 1.86 x 20) kJ/kg
    assert ps.enthalpy_J_kg(293.15, 0.01) == pytest.approx(1e3 * (1.006 * 20 + 0.01 * (2501 + 1.86 * 20)), rel=1e-12)


def test_water_balance_closes_and_the_coil_dries_only_wet_air():
    from openev.physics import moisture as mo

    rng = np.random.default_rng(0)
    n = 1000
    w_cab, w_amb = rng.uniform(0.002, 0.025, n), rng.uniform(0.001, 0.03, n)
    f, m_blow, m_inf, g = rng.uniform(0, 1, n), rng.uniform(0, 0.15, n), 0.004, rng.uniform(0, 8e-5, n)
    t_coil = rng.uniform(275.0, 290.0, n)
    w_mix = mo.mixed_humidity(w_cab, w_amb, f)
    w_sup = mo.coil_leaving_humidity(w_mix, t_coil, 101325.0, 0.15)
    res = mo.water_balance_residual_kg_s(w_cab, w_amb, f, w_sup, m_blow, m_inf, g)
    assert np.abs(res).max() <= 1e-15
    assert (w_sup <= w_mix).all() and (mo.condensate_kg_s(m_blow, w_mix, w_sup) >= 0).all()
    dry = w_mix < ps.humidity_ratio(ps.saturation_pressure_Pa(t_coil), 101325.0)
    assert dry.any() and (~dry).any()
    np.testing.assert_array_equal(w_sup[dry], w_mix[dry])  # a dry coil only cools
    # winter: 20 degC cabin air at 50 % against 5 degC glass fogs; against 15 degC glass it does not
    w = ps.humidity_ratio(0.5 * ps.saturation_pressure_Pa(293.15), 101325.0)
    assert mo.fog_margin_K(278.15, w, 101325.0) < 0 < mo.fog_margin_K(288.15, w, 101325.0)
    t_dp = ps.dew_point_K(0.5 * ps.saturation_pressure_Pa(293.15))
    assert mo.fog_margin_K(293.15, w, 101325.0) == pytest.approx(293.15 - t_dp, abs=1e-9)
    assert 282.0 < t_dp < 283.0  # 20 degC at 50 %: dew point 9.3 degC (ashrae2021 chart)


def test_windshield_sits_between_cabin_and_outside_and_the_clear_night_cools_it():
    from openev.params import BodyParams, CabinParams
    from openev.physics import cabin

    bp, h_v = BodyParams(), CabinParams().h_forced_W_m2K_per_m_s
    t = cabin.glazing_inner_K(293.15, 273.15, 273.15, 0.0, 8.0, h_v, bp)
    assert 273.15 < t < 293.15
    # its balance is zero and a sky 20 K colder than the air cools it further, driving faster too
    area = next(s.area_m2 for s in cabin.body.surfaces(bp) if s.name == "Windshield")
    views = cabin.body.exterior_areas(bp, ("Windshield",))
    net = 8.0 * (293.15 - t) + cabin.exterior_heat_W(t, 273.15, 273.15, 0.0, 1.0, views["a_sky_m2"] / area,
                                                     views["a_gnd_m2"] / area, h_v, bp)
    assert abs(net) < 1e-8  # W/m2
    assert cabin.glazing_inner_K(293.15, 273.15, 253.15, 0.0, 8.0, h_v, bp) < t
    assert cabin.glazing_inner_K(293.15, 273.15, 273.15, 25.0, 8.0, h_v, bp) < t
