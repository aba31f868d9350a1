"""Each physical model against a hand-calculated case."""

import dataclasses

import numpy as np
import pytest

from openev import data
from openev.params import BatteryParams, HeatPumpParams, VehicleParams
from openev.physics import battery, heatpump, roadload

V = VehicleParams()
B = BatteryParams()
H = HeatPumpParams()


def test_road_load_cruise_by_hand():
    # 20 m/s, level, steady: F = m g Crr + 1/2 rho Cd A v^2; shaft = wheel / eta_gear; battery = shaft / eta_mc
    f = 1331 * 9.80665 * 0.0085 + 0.5 * 1.2 * 0.29 * 2.38 * 20**2
    assert roadload.wheel_power(20.0, 0.0, 0.0, V) == pytest.approx(f * 20)
    shaft = f * 20 / 0.97
    eta = np.interp(shaft / 125e3, roadload.MOTOR_EFF_POWER_FRACTION, roadload.MOTOR_EFF)
    assert 0.88 < eta < 0.89  # 5.7 kW shaft: 4.6 % of peak, between the map's 0.04 and 0.06 points
    assert roadload.traction_power(20.0, 0.0, 0.0, V) == pytest.approx(shaft / eta)


def test_road_load_inertia_includes_rotating_mass():
    assert roadload.wheel_power(10.0, 1.0, 0.0, V) - roadload.wheel_power(10.0, 0.0, 0.0, V) \
        == pytest.approx((1331 + 40) * 1.0 * 10.0)


def test_road_load_braking_regenerates_within_limit():
    pw = roadload.wheel_power(10.0, -1.0, 0.0, V)
    shaft = 0.90 * pw * 0.97
    eta = np.interp(-shaft / 125e3, roadload.MOTOR_EFF_POWER_FRACTION, roadload.MOTOR_EFF)
    assert roadload.traction_power(10.0, -1.0, 0.0, V) == pytest.approx(eta * shaft)
    assert roadload.traction_power(30.0, -3.0, 0.0, V) == pytest.approx(-50e3)  # the motor's generating limit
    assert roadload.regen_share(1.4, V) == pytest.approx(0.45)  # half-way down the fade-out below 2.8 m/s
    assert roadload.regen_share(5.0, V) == pytest.approx(0.90)
    assert roadload.regen_share(1.4, dataclasses.replace(V, v_regen_full_m_s=1.4)) == pytest.approx(0.90)
    assert roadload.traction_power(0.0, 0.0, 0.0, V) == 0.0  # no rolling resistance at rest


def test_road_load_grade_and_power_limit():
    up = roadload.wheel_power(10.0, 0.0, 0.05, V)
    flat = roadload.wheel_power(10.0, 0.0, 0.0, V)
    th = np.arctan(0.05)
    assert up - flat == pytest.approx(1331 * 9.80665 * (np.sin(th) + 0.0085 * (np.cos(th) - 1)) * 10)
    assert roadload.traction_power(35.0, 3.0, 0.0, V) == pytest.approx(125e3)


@pytest.mark.parametrize("cycle", ["udds", "hwfet", "us06", "sc03"])
def test_cycle_from_rest_to_rest_has_no_net_kinetic_energy_term(cycle):
    v = data.load_cycle(cycle)["speed_m_s"].to_numpy()
    assert v[0] == 0.0 and v[-1] == 0.0
    v_mean, accel = roadload.segment_kinematics(v)
    inertial = roadload.inertial_power_W(v_mean, accel, V)
    scale = np.sum(np.abs(inertial))
    assert abs(np.sum(inertial)) <= 1e-12 * scale  # telescopes: m_eff (v_end^2 - v_0^2) / 2 = 0
    # the segment's inertial work is exactly the change of the kinetic energy of its ends
    np.testing.assert_allclose(inertial[:-1], 0.5 * (1331 + 40) * (v[1:] ** 2 - v[:-1] ** 2), rtol=1e-12, atol=1e-9)
    # a backward difference at the end speed (the old discretisation) does not telescope
    backward = (1331 + 40) * np.diff(v, prepend=0.0) * v
    assert np.sum(backward) > 0.5 * (1331 + 40) * np.sum(np.diff(v) ** 2) * (1 - 1e-12)


def test_segment_kinematics_rejects_bad_traces():
    with pytest.raises(ValueError, match="non-negative"):
        roadload.segment_kinematics([0.0, -1.0, 0.0])
    with pytest.raises(ValueError, match="1-D"):
        roadload.segment_kinematics([])


def test_charge_current_limit_ramps_with_temperature_and_tapers_with_soc():
    assert battery.charge_current_limit(298.15, 0.5, B) == pytest.approx(140.0)
    assert battery.charge_current_limit(B.t_chg_zero_K - 1.0, 0.5, B) == 0.0
    mid = 0.5 * (B.t_chg_zero_K + B.t_chg_full_K)
    assert battery.charge_current_limit(mid, 0.5, B) == pytest.approx(70.0)
    assert battery.charge_current_limit(298.15, 0.95, B) == pytest.approx(70.0)  # half-way up the SOC taper
    assert battery.charge_current_limit(298.15, 1.0, B) == 0.0


def test_pack_clips_regeneration_to_the_charge_limit():
    cold = battery.pack_current(0.6, 268.15, -40e3, B)  # -5 degC: below the ramp, nothing accepted
    assert cold.p_load_W == 0.0 and cold.i_A == 0.0
    warm = battery.pack_current(0.6, 298.15, -80e3, B)
    assert warm.i_A == pytest.approx(-140.0)  # the current sits at the limit
    v, r = battery.ocv(0.6, B), battery.r0(298.15, B)
    assert warm.p_load_W == pytest.approx(-(v * 140.0 + r * 140.0**2))
    small = battery.pack_current(0.6, 298.15, -5e3, B)  # inside the limit: unchanged
    assert small.p_load_W == -5e3


def test_aging_has_a_cold_plating_branch_only_under_charge():
    t_ref = B.t_ref_K
    assert battery.aging_severity(t_ref, 0.0, B) == pytest.approx(1.0)
    # discharge only: SEI branch, slower when cold
    assert battery.aging_severity(263.15, 1.0, B) < battery.aging_severity(t_ref, 1.0, B)
    # charge: plating makes the cold worse than the reference, the warm side is SEI-dominated
    assert battery.aging_severity(263.15, -1.0, B) > 5 * battery.aging_severity(t_ref, -1.0, B)
    # Waldmann's crossover: under 1C cycling (half charge, half discharge) the two branches are equal at T_ref
    sei = battery.aging_severity(t_ref, 1.0, B)
    plating = 0.5 * (battery.aging_severity(t_ref, -1.0, B) - sei)
    assert plating == pytest.approx(sei)
    # cycling severity has its minimum near 25 degC
    t = np.linspace(263.15, 318.15, 221)
    cyc = 0.5 * (battery.aging_severity(t, 1.0, B) + battery.aging_severity(t, -1.0, B))
    assert abs(t[np.argmin(cyc)] - t_ref) < 8.0


def test_ocv_and_resistance_by_hand():
    assert battery.ocv(0.5, B) == pytest.approx(96 * (3.527 + 0.3205))
    assert battery.r0(298.15, B) == pytest.approx(0.0747)
    assert battery.r0(273.15, B) == pytest.approx(0.0747 * np.exp(43.4e3 / 8.314462618 * (1 / 273.15 - 1 / 298.15)))
    assert battery.r0(273.15, B) / battery.r0(298.15, B) == pytest.approx(4.96, abs=0.01)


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
