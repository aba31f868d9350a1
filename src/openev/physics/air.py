"""Cabin air quality: the CO2 mass balance and the ventilation-health proxy.

=======================================  ==============================================
:func:`co2_generation_ppm_m3_s`          occupants' CO2 release (in ppm m^3/s)
:func:`co2_rate_ppm_s`                   :math:`V \\dot C = nG - (\\dot m_f/\\rho)(C - C_{amb})`
:func:`co2_after_euler_steps`            the same balance's explicit-Euler recursion in closed form
:func:`rebreathed_fraction`              Rudnick--Milton :math:`f = (C - C_{amb})/C_a`
:func:`infection_probability`            Wells--Riley dose of one susceptible occupant
=======================================  ==============================================

References
----------
persily2017: A. Persily, L. de Jonge, "Carbon dioxide generation rates for building
occupants", Indoor Air 27 (2017) 868-879, doi:10.1111/ina.12383.
rudnick2003: S. N. Rudnick, D. K. Milton, "Risk of indoor airborne infection transmission
estimated from carbon dioxide concentration", Indoor Air 13 (2003) 237-245,
doi:10.1034/j.1600-0668.2003.00189.x.
riley1978: E. C. Riley, G. Murphy, R. L. Riley, "Airborne spread of measles in a suburban
elementary school", Am. J. Epidemiol. 107 (1978) 421-432.
"""

from __future__ import annotations

import numpy as np

from .. import elementary as em
from ..params import AirQualityParams, CabinParams
from .kernel import asfloat, kernel

PPM = 1e6  # ppm per unit volume fraction


@kernel
def co2_generation_ppm_m3_s(n_occ, p: AirQualityParams):
    """CO2 released by the occupants [ppm m^3/s] (volume flow of CO2 in ppm of a cubic metre)."""
    return n_occ * p.co2_gen_m3_s * PPM


@kernel
def co2_rate_ppm_s(co2_ppm, m_fresh_kg_s, gen_ppm_m3_s, cab: CabinParams, p: AirQualityParams):
    r"""Rate of change of the cabin CO2 [ppm/s].

    Parameters
    ----------
    co2_ppm : array_like
        Cabin CO2 [ppm].
    m_fresh_kg_s : array_like
        Outside air entering (and cabin air leaving) [kg/s].
    gen_ppm_m3_s : array_like
        :func:`co2_generation_ppm_m3_s`.
    cab : CabinParams
        ``volume_m3`` and ``rho_air_kg_m3``.
    p : AirQualityParams
        ``co2_amb_ppm``.

    Notes
    -----
    .. math:: V\,\dot C = n G - \frac{\dot m_f}{\rho}(C - C_{amb})
    """
    return (gen_ppm_m3_s - m_fresh_kg_s / cab.rho_air_kg_m3 * (co2_ppm - p.co2_amb_ppm)) / cab.volume_m3


@kernel
def co2_after_euler_steps(co2_ppm, m_fresh_kg_s, n_occ, n_steps: int, dt_s: float, cab: CabinParams,
                          p: AirQualityParams):
    r"""CO2 [ppm] after ``n_steps`` explicit-Euler steps of :func:`co2_rate_ppm_s` under held inputs.

    The recursion :math:`e_{k+1} = a\,e_k + \Delta t\,g/V` of the excess over the steady
    state is linear, so ``n`` steps are :math:`C_n = C_{amb} + e_\infty + a^n (C_0 - C_{amb} - e_\infty)`
    with :math:`a = 1 - \Delta t\,Q/V`, :math:`Q = \dot m_f/\rho` and :math:`e_\infty = g/Q`
    (exact to round-off; the prediction models use it for a whole control step).
    """
    q = m_fresh_kg_s / cab.rho_air_kg_m3  # m^3/s
    a = 1.0 - dt_s * q / cab.volume_m3
    e_inf = co2_generation_ppm_m3_s(n_occ, p) / q  # steady excess over ambient, ppm
    return p.co2_amb_ppm + e_inf + em.ipow(a, n_steps) * (co2_ppm - p.co2_amb_ppm - e_inf)


@kernel
def rebreathed_fraction(co2_ppm, p: AirQualityParams):
    r"""Rudnick–Milton rebreathed fraction :math:`f = (C - C_{amb})/C_a` [1] (rudnick2003), zero below ambient."""
    return np.maximum(asfloat(co2_ppm) - p.co2_amb_ppm, 0.0) / p.co2_exhaled_ppm


@kernel
def infection_probability(f_dt_integral_s, n_occ, p: AirQualityParams):
    r"""Wells–Riley probability [1] (Rudnick–Milton form) for one susceptible occupant.

    Parameters
    ----------
    f_dt_integral_s : array_like
        :math:`\int f\,dt` over the trip [s].
    n_occ : array_like
        Occupants (at least one is counted).
    p : AirQualityParams

    Notes
    -----
    .. math:: P = 1 - \exp\left(-\frac{I\,q}{n}\int f\,dt\right)

    with ``I`` infectors emitting ``q`` quanta/s among ``n`` occupants (riley1978,
    rudnick2003).  A relative ranking of ventilation strategies, not an absolute risk.
    """
    n = np.maximum(asfloat(n_occ), 1.0)
    return 1.0 - em.exp(-p.n_infectors * p.quanta_per_s * asfloat(f_dt_integral_s) / n)
