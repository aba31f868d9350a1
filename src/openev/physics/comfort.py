"""Thermal comfort: PMV/PPD (ISO 7730) and the occupant's radiant and air-speed inputs.

PMV/PPD are computed by pythermalcomfort (tartarini2020), vectorised, ISO 7730:2005
edition.  Celsius appears only here, at the edge where the standard uses it.
"""

from __future__ import annotations

import numpy as np

from ..params import ComfortParams
from ..units import ZERO_C_K

PMV_SCALE = 3.0  # the seven-point thermal sensation scale ends at +-3


def pmv_ppd(t_air_K, t_rad_K, air_speed_m_s, rh_pct, met, clo):
    """PMV and PPD [%] per ISO 7730:2005, vectorised (pythermalcomfort).

    The standard's validity range is not enforced here: the plant visits hot-soak and
    cold-start cabins far outside it.  Callers that aggregate PMV clip it to the scale's
    ends (+-3, see :func:`pmv_clipped`); PPD saturates at 100 % by itself.
    """
    from pythermalcomfort.models import pmv_ppd_iso

    ta = np.atleast_1d(np.asarray(t_air_K, dtype=float)) - ZERO_C_K
    shape = ta.shape
    b = lambda v: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()  # noqa: E731
    r = pmv_ppd_iso(tdb=ta.ravel(), tr=b(np.asarray(t_rad_K, float) - ZERO_C_K), vr=b(air_speed_m_s),
                    rh=b(rh_pct), met=b(met), clo=b(clo), model="7730-2005",
                    limit_inputs=False, round_output=False)
    return np.asarray(r.pmv, dtype=float).reshape(shape), np.asarray(r.ppd, dtype=float).reshape(shape)


def pmv_clipped(pmv):
    """PMV limited to the sensation scale [-3, 3] (beyond it the index has no meaning)."""
    return np.clip(pmv, -PMV_SCALE, PMV_SCALE)


def cabin_comfort_inputs(t_trim_K, t_env_K, u_blow, p: ComfortParams):
    """Mean radiant temperature [K] and air speed [m/s] at the occupant from the cabin state.

    The occupant's radiant view is ``trim_view_factor`` on the interior (seats, dashboard,
    panels) and the rest on the inner faces of the envelope (glazing, roof lining); the air
    speed rises linearly with the blower command.
    """
    t_rad = p.trim_view_factor * np.asarray(t_trim_K, float) + (1.0 - p.trim_view_factor) * np.asarray(t_env_K, float)
    v = p.air_speed_min_m_s + p.air_speed_blow_m_s * np.asarray(u_blow, float)
    return t_rad, v
