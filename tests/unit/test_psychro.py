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
