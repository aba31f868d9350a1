"""Each physical model against a hand-calculated case."""

import numpy as np
import pytest

from openev.params import BatteryParams, HeatPumpParams, VehicleParams
from openev.physics import battery, heatpump, roadload

V = VehicleParams()
B = BatteryParams()
H = HeatPumpParams()


def test_road_load_cruise_by_hand():
    # 20 m/s, level, steady: F = m g Crr + 1/2 rho Cd A v^2
    f = 1331 * 9.80665 * 0.0085 + 0.5 * 1.2 * 0.29 * 2.38 * 20**2
    assert roadload.wheel_power(20.0, 0.0, 0.0, V) == pytest.approx(f * 20)
    assert roadload.traction_power(20.0, 0.0, 0.0, V) == pytest.approx(f * 20 / 0.90)


def test_road_load_braking_regenerates_within_limit():
    f = 1331 * 9.80665 * 0.0085 + 0.5 * 1.2 * 0.29 * 2.38 * 10**2 - 1331 * 1.0
    assert roadload.traction_power(10.0, -1.0, 0.0, V) == pytest.approx(0.70 * f * 10)
    assert roadload.traction_power(30.0, -3.0, 0.0, V) == pytest.approx(-50e3)  # regen limit
    assert roadload.traction_power(0.0, 0.0, 0.0, V) == 0.0  # no rolling resistance at rest


def test_road_load_grade_and_power_limit():
    up = roadload.wheel_power(10.0, 0.0, 0.05, V)
    flat = roadload.wheel_power(10.0, 0.0, 0.0, V)
    th = np.arctan(0.05)
    assert up - flat == pytest.approx(1331 * 9.80665 * (np.sin(th) + 0.0085 * (np.cos(th) - 1)) * 10)
    assert roadload.traction_power(35.0, 3.0, 0.0, V) == pytest.approx(125e3)


def test_ocv_and_resistance_by_hand():
    assert battery.ocv(0.5, B) == pytest.approx(96 * (3.527 + 0.3205))
    assert battery.r0(298.15, B) == pytest.approx(0.10)
    assert battery.r0(273.15, B) == pytest.approx(0.10 * np.exp(25e3 / 8.314462618 * (1 / 273.15 - 1 / 298.15)))
    assert battery.r0(273.15, B) / battery.r0(298.15, B) == pytest.approx(2.52, abs=0.01)


@pytest.mark.parametrize("p_load", [-40e3, -1.0, 0.0, 1.0, 20e3, 80e3])
def test_current_solves_thevenin_exactly(p_load):
    v, r = 370.0, 0.1
    i = battery.current(p_load, v, r)
    assert v * i - r * i * i == pytest.approx(p_load, abs=1e-9 * max(1.0, abs(p_load)))
    assert np.sign(i) == np.sign(p_load)
    # first order it is the paper's I = P / V_oc
    if abs(p_load) < 2:
        assert i == pytest.approx(p_load / v, rel=1e-5)


def test_cold_pack_is_derated_and_current_stays_real():
    v = battery.ocv(0.9, B)
    r = battery.r0(248.15, B)  # -25 degC
    p_max = battery.deliverable_power(v, r, B)
    i_cap = min(400.0, 0.45 * v / r)
    assert p_max == pytest.approx(v * i_cap - r * i_cap**2)
    assert np.isfinite(battery.current(p_max, v, r))
    assert battery.current(p_max, v, r) == pytest.approx(i_cap, rel=1e-6)


def test_aging_severity():
    assert battery.aging_severity(298.15, 0.0, B) == pytest.approx(1.0)
    assert battery.aging_severity(298.15, 2.0, B) == pytest.approx(1.6)
    # Arrhenius: +10 K at Ea = 31.5 kJ/mol is about x1.5
    assert battery.aging_severity(308.15, 0.0, B) == pytest.approx(np.exp(31.5e3 / 8.314462618 * (1 / 298.15 - 1 / 308.15)))


def test_cop_curves():
    assert heatpump.cop_cooling(298.15, H) == pytest.approx(3.0)
    assert heatpump.cop_cooling(308.15, H) == pytest.approx(2.2)
    assert heatpump.cop_cooling(400.0, H) == pytest.approx(1.2)  # floor
    assert heatpump.cop_heating(H.cop_heat_t_half_K, H) == pytest.approx(2.0)
    assert heatpump.cop_heating(200.0, H) == pytest.approx(1.0, abs=1e-3)  # resistive floor
    t = np.linspace(233.15, 288.15, 50)
    assert np.all(np.diff(heatpump.cop_heating(t, H)) > 0) and heatpump.cop_heating(t, H).min() >= 1.0
    assert heatpump.cop(300.0, H) == pytest.approx(heatpump.cop_cooling(300.0, H))
    assert heatpump.cop(270.0, H) == pytest.approx(heatpump.cop_heating(270.0, H))


def test_saturation_bounds():
    req = np.array([0.0, 100.0, 1000.0, 5000.0, 1000.0])
    qmax = np.array([1000.0, 1000.0, 1000.0, 1000.0, 0.0])
    q = heatpump.saturate(req, qmax)
    assert np.all(q <= req + 1e-12) and np.all(q <= qmax + 1e-12) and q[-1] == 0.0
    assert q[1] == pytest.approx(100.0, rel=4e-3)  # far from the limit: the request
    assert q[3] == pytest.approx(1000.0, rel=1e-3)  # far past it: the limit
    assert heatpump.saturate(500.0, -10.0) == 0.0
