"""Road load: drive-cycle speed to traction power at the battery terminals."""

from __future__ import annotations

import numpy as np

from ..params import VehicleParams


def wheel_power(speed_m_s, accel_m_s2, grade, p: VehicleParams):
    r"""Power at the wheels to follow a speed trace [W] (negative when braking).

    Notes
    -----
    .. math:: F = m g C_{rr}\cos\theta + m g\sin\theta + \tfrac12\rho C_d A v^2 + m a,
              \qquad P_{wheel} = F v

    with :math:`\theta = \arctan(\text{grade})`.  Rolling resistance acts only while moving.

    References
    ----------
    gillespie1992 (Ch. 4, road loads).
    """
    v = np.asarray(speed_m_s, dtype=float)
    a = np.asarray(accel_m_s2, dtype=float)
    theta = np.arctan(np.asarray(grade, dtype=float))
    moving = v > 0.0
    f_roll = np.where(moving, p.mass_kg * p.g_m_s2 * p.c_rr * np.cos(theta), 0.0)
    f = (f_roll + p.mass_kg * p.g_m_s2 * np.sin(theta)
         + 0.5 * p.rho_air_kg_m3 * p.c_drag * p.frontal_area_m2 * v * v + p.mass_kg * a)
    return f * v


def traction_power(speed_m_s, accel_m_s2, grade, p: VehicleParams):
    r"""Battery-side traction power [W]: positive when driving, negative when regenerating.

    Notes
    -----
    .. math:: P_{trac} = \begin{cases} \min(P_{wheel}/\eta_{drive},\ P_{trac,max}) & P_{wheel} \ge 0\\
              \max(\eta_{regen} P_{wheel},\ -P_{regen,max}) & P_{wheel} < 0 \end{cases}

    Braking power beyond the regeneration limit goes to the friction brakes.
    """
    pw = wheel_power(speed_m_s, accel_m_s2, grade, p)
    drive = np.minimum(pw / p.eta_drive, p.p_trac_max_W)
    regen = np.maximum(pw * p.eta_regen, -p.p_regen_max_W)
    return np.where(pw >= 0.0, drive, regen)
