"""Moist air: saturation pressure, humidity ratio, dew point, enthalpy (ASHRAE Fundamentals, ch. 1).

One function per relation (temperatures in kelvin, pressures in Pa).  The saturation relations are
scalar kernels compiled by numba, vectorised for floats and arrays of any shape
(``saturation_pressure_Pa``, ``saturation_humidity_ratio``, ``dew_point_K``) and called as they are
by the compiled coil; the others are numpy expressions::

    ln p_ws = C1/T + C2 + C3 T + C4 T^2 + C5 T^3 + C6 T^4 + C7 ln T     (ice, T < 273.15 K)
    ln p_ws = C8/T + C9 + C10 T + C11 T^2 + C12 T^3 + C13 ln T           (liquid water)
                                                          ln_saturation_pressure() (scalar)
    d ln p_ws / dT                                          ln_saturation_pressure_slope() (scalar)
    p_ws, d p_ws / dT               saturation_pressure_Pa(), saturation_pressure_slope_Pa_K()
    W_s = 0.621945 p_ws / (p - p_ws), and dW_s/dT     saturation_humidity_ratio_scalar() (scalar)
    W   = 0.621945 p_w / (p - p_w)                            humidity_ratio_scalar() (scalar)
    p_w = p W / (0.621945 + W)                                         vapour_pressure_Pa()
    T_dp: p_ws(T_dp) = p_w                                         dew_point_scalar() (scalar)
    h   = 1006 t + W (2.501e6 + 1860 t),  t in degC                    enthalpy_J_kg()

References
----------
ashrae2021: ASHRAE Handbook - Fundamentals (2021), chapter 1 "Psychrometrics": the Hyland-Wexler
saturation pressure over ice and over liquid water (eqs. 5 and 6), the humidity ratio (eq. 20),
the moist-air enthalpy (eq. 30) and the tabulated thermodynamic properties (table 2).
"""

from __future__ import annotations

import numba

from .. import elementary as em
from ..units import ZERO_C_K
from .kernel import asfloat, kernel

EPS_WATER_AIR = 0.621945  # ratio of the molar masses of water vapour and dry air (ashrae2021)
# Hyland-Wexler coefficients (ashrae2021, eqs. 5 and 6), p_ws in Pa, T in K
_ICE = (-5.6745359e3, 6.3925247, -9.6778430e-3, 6.2215701e-7, 2.0747825e-9, -9.4840240e-13, 4.1635019)
_WATER = (-5.8002206e3, 1.3914993, -4.8640239e-2, 4.1764768e-5, -1.4452093e-8, 6.5459673)
CP_DRY_AIR_J_KGK = 1006.0  # ashrae2021, eq. 30
CP_VAPOUR_J_KGK = 1860.0
H_VAPORISATION_J_KG = 2.501e6  # at 0 degC


# The saturation relations are scalar kernels compiled by numba (one home per equation, used by
# the vectorised functions below and by the compiled coil of openev.physics.moisture): the hot
# paths call them on every prediction substep.
@numba.njit(cache=True)
def ln_saturation_pressure(t):
    """ln p_ws [ln Pa] at ``t`` [K] (scalar): Hyland-Wexler over ice below the triple point, over liquid water above."""
    if t < ZERO_C_K:
        c1, c2, c3, c4, c5, c6, c7 = _ICE
        return c1 / t + c2 + c3 * t + c4 * t ** 2 + c5 * t ** 3 + c6 * t ** 4 + c7 * em._log(t)
    c8, c9, c10, c11, c12, c13 = _WATER
    return c8 / t + c9 + c10 * t + c11 * t ** 2 + c12 * t ** 3 + c13 * em._log(t)


@numba.njit(cache=True)
def ln_saturation_pressure_slope(t):
    """d ln p_ws / dT [1/K] at ``t`` [K] (scalar, analytic)."""
    if t < ZERO_C_K:
        c1, c2, c3, c4, c5, c6, c7 = _ICE
        return -c1 / t ** 2 + c3 + 2 * c4 * t + 3 * c5 * t ** 2 + 4 * c6 * t ** 3 + c7 / t
    c8, c9, c10, c11, c12, c13 = _WATER
    return -c8 / t ** 2 + c10 + 2 * c11 * t + 3 * c12 * t ** 2 + c13 / t


@numba.njit(cache=True)
def humidity_ratio_scalar(p_w, p):
    """Humidity ratio [kg water / kg dry air] of air at total pressure ``p`` with vapour pressure ``p_w`` (scalar)."""
    return EPS_WATER_AIR * p_w / (p - p_w)


@numba.njit(cache=True)
def saturation_humidity_ratio_scalar(t, p):
    """(W_s, dW_s/dT) of saturated air at ``t`` [K] and total pressure ``p`` [Pa] (scalar)."""
    p_ws = em._exp(ln_saturation_pressure(t))
    return (humidity_ratio_scalar(p_ws, p),
            EPS_WATER_AIR * p * p_ws * ln_saturation_pressure_slope(t) / (p - p_ws) ** 2)


@numba.njit(cache=True)
def dew_point_scalar(p_w, iterations):
    """Dew (or frost) point [K] of vapour pressure ``p_w`` [Pa] (scalar): Newton on ln p_ws from 280 K
    (monotonic and nearly linear in 1/T, so a handful of steps converge to machine precision)."""
    target = em._log(p_w)
    t = 280.0
    for _ in range(iterations):
        step = (ln_saturation_pressure(t) - target) / ln_saturation_pressure_slope(t)
        t = t - step
        if abs(step) < 1e-12:
            break
    return t


@numba.vectorize(["float64(float64)"], cache=True)
def saturation_pressure_Pa(t_K):
    """Saturation pressure of water vapour [Pa]: over ice below the triple point, over liquid water above."""
    return em._exp(ln_saturation_pressure(t_K))


@numba.vectorize(["float64(float64)"], cache=True)
def saturation_pressure_slope_Pa_K(t_K):
    """Derivative of :func:`saturation_pressure_Pa` with respect to temperature [Pa/K] (analytic)."""
    return em._exp(ln_saturation_pressure(t_K)) * ln_saturation_pressure_slope(t_K)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def _saturation_w(t_K, p_Pa):
    return saturation_humidity_ratio_scalar(t_K, p_Pa)[0]


@numba.vectorize(["float64(float64, float64)"], cache=True)
def _saturation_w_slope(t_K, p_Pa):
    return saturation_humidity_ratio_scalar(t_K, p_Pa)[1]


@kernel
def saturation_humidity_ratio(t_K, p_Pa):
    """Humidity ratio of saturated air at ``t_K`` [kg/kg] and its slope with temperature [kg/(kg K)]."""
    return _saturation_w(t_K, p_Pa), _saturation_w_slope(t_K, p_Pa)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def humidity_ratio(p_w_Pa, p_Pa):
    """Humidity ratio [kg water / kg dry air] of air at total pressure ``p_Pa`` with vapour pressure ``p_w_Pa``."""
    return humidity_ratio_scalar(p_w_Pa, p_Pa)


@kernel
def vapour_pressure_Pa(w, p_Pa):
    """Partial pressure of water vapour [Pa] at humidity ratio ``w`` and total pressure ``p_Pa``."""
    w = asfloat(w)
    return asfloat(p_Pa) * w / (EPS_WATER_AIR + w)


@numba.vectorize(["float64(float64, int64)"], cache=True)
def _dew_point(p_w_Pa, iterations):
    return dew_point_scalar(p_w_Pa, iterations)


@kernel
def dew_point_K(p_w_Pa, iterations: int = 30):
    """Dew (or frost) point [K] of vapour pressure ``p_w_Pa`` (:func:`dew_point_scalar` on every element)."""
    return _dew_point(p_w_Pa, iterations)


@kernel
def relative_humidity_pct(t_K, w, p_Pa):
    """Relative humidity [%] of air at ``t_K`` with humidity ratio ``w``."""
    return 100.0 * vapour_pressure_Pa(w, p_Pa) / saturation_pressure_Pa(t_K)


@kernel
def enthalpy_J_kg(t_K, w):
    """Specific enthalpy of moist air [J per kg of dry air], zero for dry air at 0 degC."""
    t = asfloat(t_K) - ZERO_C_K
    return CP_DRY_AIR_J_KGK * t + asfloat(w) * (H_VAPORISATION_J_KG + CP_VAPOUR_J_KGK * t)
