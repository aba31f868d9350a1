"""Road load: drive-cycle speed to traction power at the battery terminals.

The chain, one function per step::

    speed samples v_k          --segment_kinematics-->  segment-mean speed, acceleration
    resistive + inertial force --wheel_power-------->   P_wheel (negative when braking)
    gear, motor/inverter map   --traction_power----->   P_trac at the battery (regen < 0)

The discretisation is the one vehicle simulators use: over the segment from sample ``k`` to
``k + 1`` the vehicle moves at the mean speed ``(v_k + v_k+1) / 2`` with the constant
acceleration ``v_k+1 - v_k`` (per second), so the inertial work of a segment is exactly
``m_eff (v_k+1^2 - v_k^2) / 2`` and a cycle that starts and ends at rest carries no net
kinetic-energy term (:func:`inertial_power_W`).  The battery's own charge-acceptance limit
(which depends on the pack's temperature and SOC) is applied in the plant
(:func:`openev.physics.battery.charge_power_limit_W`); braking the drivetrain does not
recover goes to the friction brakes.

References
----------
gillespie1992: T. D. Gillespie, Fundamentals of Vehicle Dynamics, SAE, 1992 (Ch. 2 and 4: road
loads, equivalent mass of the rotating parts).
fastsim2015: A. Brooker et al., "FASTSim: A Model to Estimate Vehicle Efficiency, Cost and
Performance", SAE 2015-01-0973 (motor/inverter efficiency against output-power fraction).
"""

from __future__ import annotations

import numpy as np

from .. import elementary as em
from ..params import VehicleParams
from ..units import J_PER_KWH

#: Motor + inverter efficiency against the shaft power's fraction of the peak motor power:
#: FASTSim's large-motor baseline curve (fastsim2015; fractions 0, 0.02, ..., 1) raised by
#: FASTSim's own "modern" shift to a 0.95 peak.  The same curve serves motoring and generating.
MOTOR_EFF_POWER_FRACTION = (0.00, 0.02, 0.04, 0.06, 0.08, 0.10, 0.20, 0.40, 0.60, 0.80, 1.00)
MOTOR_EFF = (0.84, 0.86, 0.88, 0.90, 0.91, 0.92, 0.94, 0.95, 0.95, 0.94, 0.93)


def segment_kinematics(speed_m_s, dt_s: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Mean speed and acceleration of each segment of a sampled speed trace.

    Parameters
    ----------
    speed_m_s : array_like, shape (n,)
        Speed samples every ``dt_s`` [m/s].
    dt_s : float
        Sample interval [s].

    Returns
    -------
    v_mean, accel : numpy.ndarray, shape (n,)
        Row ``k`` is the segment from sample ``k`` to ``k + 1``: mean speed
        :math:`(v_k + v_{k+1})/2` and acceleration :math:`(v_{k+1} - v_k)/\\Delta t`; the last row
        (no next sample) holds the last speed.
    """
    v = np.asarray(speed_m_s, dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"speed_m_s must be a non-empty 1-D trace, got shape {v.shape}")
    if (v < 0.0).any() or not np.isfinite(v).all():
        raise ValueError("speed_m_s must be finite and non-negative")
    nxt = np.append(v[1:], v[-1])
    return 0.5 * (v + nxt), (nxt - v) / dt_s


def equivalent_mass_kg(p: VehicleParams) -> float:
    """Mass the inertial force acts on [kg]: test mass plus the rotating parts' equivalent mass."""
    return p.mass_kg + p.rotating_mass_kg


def inertial_power_W(v_mean_m_s, accel_m_s2, p: VehicleParams):
    r"""Power that changes the kinetic energy of the vehicle and its rotating parts [W].

    .. math:: P_{inertia} = m_{eff}\,a\,\bar v, \qquad m_{eff} = m + m_{rot}

    With :func:`segment_kinematics` this is :math:`m_{eff}(v_{k+1}^2 - v_k^2)/(2\Delta t)`: it
    telescopes, so over a trace from rest to rest it sums to zero (to rounding).
    """
    return equivalent_mass_kg(p) * np.asarray(accel_m_s2, dtype=float) * np.asarray(v_mean_m_s, dtype=float)


def resistive_power_W(v_mean_m_s, grade, p: VehicleParams):
    r"""Power against rolling resistance, grade and aerodynamic drag [W].

    .. math:: P_{res} = \left(m g C_{rr}\cos\theta + m g \sin\theta + \tfrac12 \rho C_d A \bar v^2\right)\bar v,
              \qquad \theta = \arctan(\text{grade})

    Rolling resistance acts only while moving.
    """
    v = np.asarray(v_mean_m_s, dtype=float)
    theta = em.arctan(np.asarray(grade, dtype=float))
    f_roll = np.where(v > 0.0, p.mass_kg * p.g_m_s2 * p.c_rr * em.cos(theta), 0.0)
    f = f_roll + p.mass_kg * p.g_m_s2 * em.sin(theta) + 0.5 * p.rho_air_kg_m3 * p.c_drag * p.frontal_area_m2 * v * v
    return f * v


def wheel_power(v_mean_m_s, accel_m_s2, grade, p: VehicleParams):
    """Power at the wheels to follow the trace [W] (negative when braking): resistive + inertial."""
    return resistive_power_W(v_mean_m_s, grade, p) + inertial_power_W(v_mean_m_s, accel_m_s2, p)


def motor_efficiency(p_shaft_W, p: VehicleParams):
    """Motor + inverter efficiency at a shaft power (either sign) [1], from :data:`MOTOR_EFF`."""
    frac = np.minimum(np.abs(np.asarray(p_shaft_W, dtype=float)) / p.p_trac_max_W, 1.0)
    return np.interp(frac, MOTOR_EFF_POWER_FRACTION, MOTOR_EFF)


def regen_share(v_mean_m_s, p: VehicleParams):
    """Share of the braking power the electric drive takes [1]: ``regen_share_max``, faded out
    linearly below ``v_regen_full_m_s`` (the motor blends out before standstill)."""
    v = np.asarray(v_mean_m_s, dtype=float)
    return p.regen_share_max * np.minimum(v / p.v_regen_full_m_s, 1.0)


def traction_power(v_mean_m_s, accel_m_s2, grade, p: VehicleParams):
    r"""Battery-side traction power [W]: positive when driving, negative when regenerating.

    Notes
    -----
    .. math:: P_{trac} = \begin{cases}
              \min\!\left(\dfrac{P_{wheel}}{\eta_{gear}\,\eta_{mc}},\ P_{trac,max}\right) & P_{wheel} \ge 0\\[1ex]
              \max\!\left(s(\bar v)\,P_{wheel}\,\eta_{gear}\,\eta_{mc},\ -P_{regen,max}\right) & P_{wheel} < 0
              \end{cases}

    with :math:`\eta_{mc}` the motor/inverter map (:func:`motor_efficiency`) and :math:`s` the
    drive's share of the braking (:func:`regen_share`).  Braking the drive does not take, and
    regeneration above the motor's generating limit, goes to the friction brakes; the battery's
    charge-acceptance limit is applied by the plant.
    """
    pw = np.asarray(wheel_power(v_mean_m_s, accel_m_s2, grade, p), dtype=float)
    shaft_drive = np.maximum(pw, 0.0) / p.eta_gear
    drive = np.minimum(shaft_drive / motor_efficiency(shaft_drive, p), p.p_trac_max_W)
    shaft_regen = regen_share(v_mean_m_s, p) * np.minimum(pw, 0.0) * p.eta_gear
    regen = np.maximum(shaft_regen * motor_efficiency(shaft_regen, p), -p.p_regen_max_W)
    return np.where(pw >= 0.0, drive, regen)


def trace_traction_power(speed_m_s, grade, p: VehicleParams, dt_s: float = 1.0) -> np.ndarray:
    """Battery-side traction power of every segment of a sampled speed trace [W] (row ``k``: ``k`` to ``k + 1``)."""
    v_mean, accel = segment_kinematics(speed_m_s, dt_s)
    return traction_power(v_mean, accel, np.broadcast_to(np.asarray(grade, dtype=float), v_mean.shape), p)


def cycle_energy(speed_m_s, grade, p: VehicleParams, dt_s: float = 1.0) -> dict[str, float]:
    """Energy figures of one trace: tractive energy at the wheels and traction energy at the battery.

    Returns
    -------
    dict
        ``distance_km``; ``e_wheel_pos_kWh`` (positive tractive energy, the sum of the wheel power
        where it is positive) and ``e_wheel_net_kWh``; ``e_inertia_net_kWh`` (the kinetic-energy term,
        zero to rounding from rest to rest); ``e_batt_kWh`` (battery-side traction energy, before
        the pack's charge-acceptance limit) and ``wh_per_km`` (its ratio to the distance).
    """
    v_mean, accel = segment_kinematics(speed_m_s, dt_s)
    g = np.broadcast_to(np.asarray(grade, dtype=float), v_mean.shape)
    pw = wheel_power(v_mean, accel, g, p)
    pb = traction_power(v_mean, accel, g, p)
    dist_km = float(np.sum(v_mean) * dt_s / 1e3)
    e_batt = float(np.sum(pb) * dt_s / J_PER_KWH)
    return {"distance_km": dist_km,
            "e_wheel_pos_kWh": float(np.sum(np.maximum(pw, 0.0)) * dt_s / J_PER_KWH),
            "e_wheel_net_kWh": float(np.sum(pw) * dt_s / J_PER_KWH),
            "e_inertia_net_kWh": float(np.sum(inertial_power_W(v_mean, accel, p)) * dt_s / J_PER_KWH),
            "e_batt_kWh": e_batt, "wh_per_km": 1e3 * e_batt / dist_km if dist_km > 0 else float("nan")}
