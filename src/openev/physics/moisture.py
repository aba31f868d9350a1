"""Cabin moisture: the water balance of the cabin air, the evaporator's dehumidification and fogging.

One function per relation (floats or arrays; humidity ratios ``w`` in kg water per kg dry air)::

    w_mix  = f w_amb + (1 - f) w                                   mixed_humidity()
    Q = m (1 - BF) [c_p (T_mix - T_adp) + h_fg max(w_mix - w_s(T_adp), 0)]
                                                                   coil_apparatus_K()
    w_sup  = BF w_mix + (1 - BF) w_s(T_coil)   if w_mix > w_s(T_coil), else w_mix
                                                                   coil_leaving_humidity()
    m_cond = m_blow (w_mix - w_sup)                                condensate_kg_s()
    m_a dw/dt = n g_occ + m_blow (w_sup - w) + m_inf (w_amb - w)   moisture_rate_kg_s()
    the same balance's Euler recursion in closed form                humidity_after_euler_steps()
    Q_lat  = m_cond h_fg                                           latent_heat_W()
    fog margin = T_glass,in - T_dp(w)                              fog_margin_K()

The water balance closes by construction: what the occupants release and the outside air brings
in equals what the exhaust takes out, what the coil condenses and what the cabin air stores
(:func:`water_balance_residual_kg_s`).  The coil follows the bypass-factor model: a share ``BF``
of the air passes the coil untouched, the rest leaves saturated at the coil's surface
temperature when that is below the mixed air's dew point (ashrae2021, ch. 1 and the air-side
coil analysis of the HVAC Systems volume).

References
----------
ashrae2021: ASHRAE Handbook - Fundamentals (2021), ch. 1 (psychrometrics) and ch. 18 (occupants'
latent heat gains, table 1).
"""

from __future__ import annotations

import numba

from .. import elementary as em
from . import psychro
from .kernel import asfloat, kernel, where


@kernel
def mixed_humidity(w_cab, w_amb, f_fresh):
    """Humidity ratio of the air entering the coil: the outside share ``f_fresh`` mixed with return air."""
    return f_fresh * asfloat(w_amb) + (1.0 - f_fresh) * asfloat(w_cab)


COIL_NEWTON = 6  # Newton steps of coil_apparatus_K (its duty residual is below 1e-8 W after 6 over the plant's range)


@numba.vectorize(["float64(float64, float64, float64, float64, float64, float64, float64, int64)"], cache=True)
def _coil_apparatus(q, t_mix, w_mix, m_blow, p, bypass, cp, iterations):
    a = m_blow * cp * (1.0 - bypass)
    if not (a > 0.0):
        return t_mix
    q = max(q, 0.0)
    t_dry = t_mix - q / a
    if not (w_mix > psychro.saturation_humidity_ratio_scalar(t_dry, p)[0]):
        return t_dry
    b = a * psychro.H_VAPORISATION_J_KG / cp
    t = t_mix  # right of the root: h(T_mix) = b (w_mix - w_s(T_mix)) - Q <= 0 for unsaturated air
    for _ in range(iterations):
        w_s, slope = psychro.saturation_humidity_ratio_scalar(t, p)
        t = t + (a * (t_mix - t) + b * (w_mix - w_s) - q) / (a + b * slope)
    return t


@kernel
def coil_apparatus_K(q_coil_W, t_mix_K, w_mix, m_blow_kg_s, p_Pa, bypass, cp_air_J_kgK, iterations: int = COIL_NEWTON):
    r"""The coil's apparatus dew point [K]: the surface temperature at which it removes ``q_coil_W``
    (sensible and latent, >= 0) from ``m_blow_kg_s`` of air entering at ``(t_mix_K, w_mix)``.

    Bypass-factor model: a share ``BF`` of the air passes untouched, the rest leaves at the
    apparatus state, saturated there if that is below the entering dew point::

        Q = m (1 - BF) [c_p (T_mix - T_adp) + h_fg max(w_mix - w_s(T_adp), 0)]

    A dry coil gives ``T_adp = T_mix - Q / (m c_p (1 - BF))``; where that is below the entering dew
    point the coil is wet and the smooth balance (without the max, concave and decreasing in
    ``T_adp``) is solved by Newton from the entering air temperature, right of the root for
    unsaturated air, from where the iterates fall monotonically onto it.  With no air flow (or
    no duty) the apparatus is at the entering air.  Compiled: the scalar kernel ``_coil_apparatus``
    on every element (a dry coil skips the Newton steps).
    """
    return _coil_apparatus(q_coil_W, t_mix_K, w_mix, m_blow_kg_s, p_Pa, bypass, cp_air_J_kgK, iterations)


@kernel
def coil_leaving_humidity(w_in, t_coil_K, p_Pa, bypass):
    """Humidity ratio leaving a coil whose surface is at ``t_coil_K`` (bypass-factor model).

    Air wetter than saturation at the coil surface is dried towards it; drier air passes unchanged
    (a dry coil only cools)."""
    w_in = asfloat(w_in)
    w_s = psychro.humidity_ratio(psychro.saturation_pressure_Pa(t_coil_K), p_Pa)
    return where(w_in > w_s, bypass * w_in + (1.0 - bypass) * w_s, w_in)


@kernel
def condensate_kg_s(m_blow_kg_s, w_mix, w_sup):
    """Water the coil condenses [kg/s]."""
    return asfloat(m_blow_kg_s) * (asfloat(w_mix) - asfloat(w_sup))


@kernel
def latent_heat_W(m_cond_kg_s):
    """Heat the coil removes by condensing water [W] (part of the heat pump's cooling duty)."""
    return asfloat(m_cond_kg_s) * psychro.H_VAPORISATION_J_KG


@kernel
def moisture_rate_kg_s(w_cab, w_amb, w_sup, m_blow_kg_s, m_inf_kg_s, g_occ_kg_s):
    """Net water into the cabin air [kg/s]: the occupants, the supply air replacing cabin air, infiltration."""
    w_cab = asfloat(w_cab)
    return g_occ_kg_s + m_blow_kg_s * (w_sup - w_cab) + m_inf_kg_s * (asfloat(w_amb) - w_cab)


@kernel
def humidity_after_euler_steps(w, w_amb, m_out_kg_s, source_kg_s, n_steps: int, dt_s: float, m_air_kg):
    r"""Humidity ratio after ``n_steps`` explicit-Euler steps of :func:`moisture_rate_kg_s` under held
    flows: ``m_a w' = S + m_out (w_amb - w)`` with ``S`` the occupants' water less the condensate.

    The recursion is linear, so ``n`` steps are :math:`w_n = w_\infty + a^n (w_0 - w_\infty)`, with
    :math:`a = 1 - \Delta t\, m_{out}/m_a` and :math:`w_\infty = w_{amb} + S/m_{out}` (exact to
    round-off; with no outside air ``w_n = w_0 + n \Delta t S / m_a``).
    """
    m_out = asfloat(m_out_kg_s)
    w, w_amb, src = asfloat(w), asfloat(w_amb), asfloat(source_kg_s)
    flow = m_out > 0.0
    safe = where(flow, m_out, 1.0)
    w_inf = w_amb + src / safe
    a = 1.0 - dt_s * safe / m_air_kg
    return where(flow, w_inf + em.ipow(a, n_steps) * (w - w_inf), w + n_steps * dt_s * src / m_air_kg)


@kernel
def water_balance_residual_kg_s(w_cab, w_amb, f_fresh, w_sup, m_blow_kg_s, m_inf_kg_s, g_occ_kg_s):
    """In minus out minus stored [kg/s] of the cabin's water, counted at the vehicle's boundary (zero when closed)."""
    w_mix = mixed_humidity(w_cab, w_amb, f_fresh)
    m_out = f_fresh * m_blow_kg_s + m_inf_kg_s  # the exhaust equals the outside air taken in
    water_in = g_occ_kg_s + m_out * asfloat(w_amb)
    water_out = m_out * asfloat(w_cab) + condensate_kg_s(m_blow_kg_s, w_mix, w_sup)
    return water_in - water_out - moisture_rate_kg_s(w_cab, w_amb, w_sup, m_blow_kg_s, m_inf_kg_s, g_occ_kg_s)


@kernel
def fog_margin_K(t_glass_in_K, w_cab, p_Pa):
    """Inner glazing temperature above the cabin air's dew point [K]; negative: the glass fogs."""
    return asfloat(t_glass_in_K) - psychro.dew_point_K(psychro.vapour_pressure_Pa(w_cab, p_Pa))
