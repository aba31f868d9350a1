"""Thermal comfort: PMV/PPD (ISO 7730) and the occupant's radiant and air-speed inputs.

PMV/PPD follow ISO 7730:2005 (iso7730), clause 4 and the program of its Annex D: the clothing
surface temperature from the fixed-point iteration of Annex D (the same damped iteration, start
and 0.00015 tolerance on t_cl/100), then the heat balance.  The kernel is a compiled scalar
function (numba) vectorised for arrays: an MPC decision evaluates it on every sample of every
horizon step, where pythermalcomfort's (tartarini2020) input validation and ``**0.25`` cost more
than the balance itself.  A test keeps it equal to pythermalcomfort's ``pmv_ppd_iso``
(ISO 7730-2005 model) to 1e-9 over the whole input range the plant visits.  Celsius appears
only here, at the edge where the standard uses it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .. import elementary as em
from ..params import ComfortParams
from ..units import ZERO_C_K
from .kernel import asfloat, kernel

PMV_SCALE = 3.0  # the seven-point thermal sensation scale ends at +-3


MET_W_M2 = 58.15  # 1 met (iso7730)
CLO_M2K_W = 0.155  # 1 clo (iso7730)
ANNEX_D_TOL = 0.00015  # Annex D's stopping tolerance on t_cl / 100
ANNEX_D_MAX_ITER = 150


@numba.njit(cache=True)
def pmv_scalar(ta, tr, var, rh, met, clo):
    """PMV (ISO 7730:2005) of air at ``ta`` [degC], mean radiant ``tr`` [degC], relative air speed
    ``var`` [m/s], ``rh`` [%], activity ``met`` [met] and clothing ``clo`` [clo] (no external work).

    Returns NaN if Annex D's iteration has not converged after 150 steps."""
    pa = rh * 10.0 * em._exp(16.6536 - 4030.183 / (ta + 235.0))  # water vapour pressure [Pa]
    icl = CLO_M2K_W * clo
    m = met * MET_W_M2
    mw = m  # no external work
    fcl = 1.0 + 1.29 * icl if icl <= 0.078 else 1.05 + 0.645 * icl
    hcf = 12.1 * math.sqrt(var)
    taa, tra = ta + 273.0, tr + 273.0  # the standard's program uses 273
    tcla = taa + (35.5 - ta) / (3.5 * (6.45 * icl + 0.1))
    p1 = icl * fcl
    p2, p3, p4 = 3.96 * p1, 100.0 * p1, p1 * taa
    tr4 = (tra / 100.0) ** 2
    tr4 = tr4 * tr4
    p5 = 308.7 - 0.028 * mw + p2 * tr4
    xn, xf = tcla / 100.0, tcla / 50.0
    hc = hcf
    n = 0
    while abs(xn - xf) > ANNEX_D_TOL:
        xf = 0.5 * (xf + xn)
        hcn = 2.38 * math.sqrt(math.sqrt(abs(100.0 * xf - taa)))
        hc = max(hcn, hcf)
        xf2 = xf * xf
        xn = (p5 + p4 * hc - p2 * xf2 * xf2) / (100.0 + p3 * hc)
        n += 1
        if n > ANNEX_D_MAX_ITER:
            return math.nan
    tcl = 100.0 * xn - 273.0
    xn2 = xn * xn
    loss = (3.05e-3 * (5733.0 - 6.99 * mw - pa)                 # diffusion through the skin
            + (0.42 * (mw - MET_W_M2) if mw > MET_W_M2 else 0.0)  # sweating
            + 1.7e-5 * m * (5867.0 - pa)                       # latent respiration
            + 0.0014 * m * (34.0 - ta)                          # dry respiration
            + 3.96 * fcl * (xn2 * xn2 - tr4)                    # radiation
            + fcl * hc * (tcl - ta))                            # convection
    return (0.303 * em._exp(-0.036 * m) + 0.028) * (mw - loss)


@numba.njit(cache=True)
def ppd_scalar(pmv):
    """PPD [%] of a PMV (ISO 7730:2005, eq. 5)."""
    p2 = pmv * pmv
    return 100.0 - 95.0 * em._exp(-0.03353 * (p2 * p2) - 0.2179 * p2)


@numba.vectorize(["float64(float64, float64, float64, float64, float64, float64)"], cache=True)
def _pmv(ta, tr, var, rh, met, clo):
    return pmv_scalar(ta, tr, var, rh, met, clo)


@numba.vectorize(["float64(float64)"], cache=True)
def _ppd(pmv):
    return ppd_scalar(pmv)


def pmv_ppd(t_air_K, t_rad_K, air_speed_m_s, rh_pct, met, clo):
    """PMV and PPD [%] per ISO 7730:2005 (:func:`pmv_scalar`), broadcast over arrays of any shape.

    The standard's validity range is not enforced here: the plant visits hot-soak and
    cold-start cabins far outside it.  Callers that aggregate PMV clip it to the scale's
    ends (+-3, see :func:`pmv_clipped`); PPD saturates at 100 % by itself.
    """
    pmv = _pmv(np.asarray(t_air_K, dtype=float) - ZERO_C_K, np.asarray(t_rad_K, dtype=float) - ZERO_C_K,
               air_speed_m_s, rh_pct, met, clo)
    pmv = np.atleast_1d(pmv)
    return pmv, _ppd(pmv)


def pmv_clipped(pmv):
    """PMV limited to the sensation scale [-3, 3] (beyond it the index has no meaning)."""
    return np.clip(pmv, -PMV_SCALE, PMV_SCALE)


@kernel
def cabin_comfort_inputs(t_trim_K, t_env_K, u_blow, p: ComfortParams):
    """Mean radiant temperature [K] and air speed [m/s] at the occupant from the cabin state.

    The occupant's radiant view is ``trim_view_factor`` on the interior (seats, dashboard,
    panels) and the rest on the inner faces of the envelope (glazing, roof lining); the air
    speed rises linearly with the blower command.
    """
    t_rad = p.trim_view_factor * asfloat(t_trim_K) + (1.0 - p.trim_view_factor) * asfloat(t_env_K)
    v = p.air_speed_min_m_s + p.air_speed_blow_m_s * asfloat(u_blow)
    return t_rad, v


NEUTRAL_BRACKET_C = (5.0, 40.0)  # the air temperatures a PMV-neutral target is sought in [degC]


@numba.njit(cache=True)
def neutral_air_scalar(dtr0, k_amb, t_amb, var, rh, met, clo):
    """The air temperature [degC] at which PMV is zero when the mean radiant temperature is
    ``t_air + dtr0 + k_amb (t_amb - t_air)`` (an automatic climate control's estimate of it from its
    sun and ambient sensors), by bisection on :data:`NEUTRAL_BRACKET_C` to 1e-6 K; the bracket's
    end if PMV keeps one sign across it."""
    lo, hi = NEUTRAL_BRACKET_C
    f_lo = pmv_scalar(lo, lo + dtr0 + k_amb * (t_amb - lo), var, rh, met, clo)
    f_hi = pmv_scalar(hi, hi + dtr0 + k_amb * (t_amb - hi), var, rh, met, clo)
    if f_lo >= 0.0:
        return lo
    if f_hi <= 0.0:
        return hi
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        if pmv_scalar(mid, mid + dtr0 + k_amb * (t_amb - mid), var, rh, met, clo) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def neutral_air_K(dt_rad0_K, k_amb, t_amb_K, air_speed_m_s, rh_pct, met, clo) -> float:
    """:func:`neutral_air_scalar` in kelvin: the PMV-neutral cabin-air target of a comfort-equivalent
    set-point, with the radiant estimate ``t_rad = t_air + dt_rad0_K + k_amb (t_amb_K - t_air)``."""
    return ZERO_C_K + neutral_air_scalar(float(dt_rad0_K), float(k_amb), float(t_amb_K) - ZERO_C_K,
                                         float(air_speed_m_s), float(rh_pct), float(met), float(clo))
