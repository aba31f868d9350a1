"""Reversible heat pump with one compressor capacity split between cabin and battery.

Mode: the HVAC controller runs the refrigerant circuit in **cooling** mode when the
ambient is at or above ``t_mode_switch_K`` (15 degC) and in **heating** mode below it, as
a production ECU selects the valve configuration from the ambient (:func:`is_cooling`, the
one place the test is written).  ``u_comp`` then sets the electrical power of the
compressor (heating mode: compressor plus the high-voltage PTC stage, whose COP of 1 is
the floor of the heating COP).

The capacity split (the paper's coupling), one function per step::

    Q_avail = COP(T_amb) P_comp                                       cop(), electrical_power_W()
    Q_cab,req = (1 - s_batt) Q_avail eta_cab,  Q_batt,req = s_batt Q_avail eta_batt   split_request_W()
    Q_cab = sigma_cab Q_cab,req,  Q_batt = sigma_batt Q_batt,req       saturate() against
                                                                      supply_limit_W(), loop_limit_W()

Every function is pure and vectorised over any leading batch shape.
"""

from __future__ import annotations

import numpy as np

from .. import elementary as em
from ..params import HeatPumpParams
from .kernel import asfloat, kernel, where


@kernel
def is_cooling(t_amb_K, p: HeatPumpParams):
    """True where the circuit runs in cooling mode (ambient at or above ``t_mode_switch_K``).

    Parameters
    ----------
    t_amb_K : array_like
        Ambient temperature [K].
    p : HeatPumpParams
    """
    return asfloat(t_amb_K) >= p.t_mode_switch_K


@kernel
def cop_cooling(t_amb_K, p: HeatPumpParams):
    """Cooling COP [1]: falls linearly with ambient, floored at ``cop_cool_min``.

    Parameters
    ----------
    t_amb_K : array_like
        Ambient temperature [K].
    p : HeatPumpParams
    """
    return np.maximum(p.cop_cool_ref - p.cop_cool_slope_per_K * (asfloat(t_amb_K) - p.t_cop_ref_K),
                      p.cop_cool_min)


@kernel
def cop_heating(t_amb_K, p: HeatPumpParams):
    r"""Heating COP [1]: a logistic roll-off from ``cop_heat_ref`` down to the resistive floor 1.

    Parameters
    ----------
    t_amb_K : array_like
        Ambient temperature [K].
    p : HeatPumpParams

    Notes
    -----
    .. math:: \mathrm{COP}_h = 1 + \frac{\mathrm{COP}_{h,ref} - 1}{1 + \exp[-(T_{amb} - T_{1/2})/w]}
    """
    z = (asfloat(t_amb_K) - p.cop_heat_t_half_K) / p.cop_heat_width_K
    return 1.0 + (p.cop_heat_ref - 1.0) / (1.0 + em.exp(-z))


@kernel
def cop(t_amb_K, p: HeatPumpParams):
    """COP [1] of the mode the circuit runs in at this ambient.

    Parameters
    ----------
    t_amb_K : array_like
        Ambient temperature [K].
    p : HeatPumpParams
    """
    return where(is_cooling(t_amb_K, p), cop_cooling(t_amb_K, p), cop_heating(t_amb_K, p))


@kernel
def electrical_power_W(u_comp, u_blow, u_pump, cooling, p: HeatPumpParams):
    """Electrical powers [W] of the compressor (+ PTC in heating), the blower and the pump.

    Parameters
    ----------
    u_comp, u_blow, u_pump : array_like
        Commands [1].
    cooling : array_like of bool
        :func:`is_cooling` of the ambient.
    p : HeatPumpParams

    Returns
    -------
    tuple of numpy.ndarray
        ``(p_comp_W, p_blow_W, p_pump_W)``; the compressor scales linearly with its
        command, blower and pump with its cube (fan and pump affinity laws).  The HVAC
        power is their sum, in that order.
    """
    p_comp = u_comp * where(cooling, p.p_comp_max_W, p.p_heat_max_W)
    return p_comp, p.p_blow_max_W * (u_blow * u_blow * u_blow), p.p_pump_max_W * (u_pump * u_pump * u_pump)


@kernel
def split_request_W(q_avail_W, s_batt, p: HeatPumpParams):
    """The capacity split: heat requested for the cabin and for the battery loop [W] (magnitudes).

    Parameters
    ----------
    q_avail_W : array_like
        Capacity of the circuit, ``COP x P_comp`` [W].
    s_batt : array_like
        Battery share of the capacity [1].
    p : HeatPumpParams
        ``eta_cab``, ``eta_batt``: the share of each branch reaching its sink.
    """
    return (1.0 - s_batt) * q_avail_W * p.eta_cab, s_batt * q_avail_W * p.eta_batt


@kernel
def blower_flow_kg_s(u_blow, p: HeatPumpParams):
    """Blower air mass flow [kg/s], linear in the command."""
    return u_blow * p.m_blow_max_kg_s


@kernel
def mixed_air_K(f_fresh, t_amb_K, t_air_K):
    """Temperature [K] of the air entering the evaporator/condenser: outside and recirculated air mixed."""
    return f_fresh * t_amb_K + (1.0 - f_fresh) * t_air_K


@kernel
def supply_limit_W(m_blow_kg_s, t_mix_K, cooling, p: HeatPumpParams, cp_air_J_kgK):
    """Largest heat [W] the air side can move: the blower flow brought to the approach limit.

    Parameters
    ----------
    m_blow_kg_s : array_like
        Blower flow [kg/s].
    t_mix_K : array_like
        Air entering the heat exchanger (:func:`mixed_air_K`) [K].
    cooling : array_like of bool
    p : HeatPumpParams
        ``t_evap_min_K`` (coldest supply in cooling), ``t_cond_max_K`` (hottest in heating).
    cp_air_J_kgK : float
        Specific heat of air [J/(kg K)].
    """
    return m_blow_kg_s * cp_air_J_kgK * where(cooling, t_mix_K - p.t_evap_min_K, p.t_cond_max_K - t_mix_K)


@kernel
def loop_limit_W(u_pump, t_surf_K, cooling, p: HeatPumpParams):
    """Largest heat [W] the coolant loop can move: loop conductance times the plate-to-coolant-limit difference.

    Parameters
    ----------
    u_pump : array_like
        Pump command [1] (the loop conductance is linear in it).
    t_surf_K : array_like
        Pack surface (plate) temperature [K].
    cooling : array_like of bool
    p : HeatPumpParams
        ``t_chiller_min_K`` (coldest coolant), ``t_coolant_max_K`` (hottest coolant).
    """
    return u_pump * p.g_loop_max_W_K * where(cooling, t_surf_K - p.t_chiller_min_K, p.t_coolant_max_K - t_surf_K)


@kernel
def saturate(q_request_W, q_max_W):
    r"""Smooth approach-temperature saturation: :math:`Q = Q_{max}\tanh(Q_{req}/Q_{max})`.

    Never exceeds either argument, equals the request when far from the limit, and is 0
    when ``q_max_W`` is 0.  The ratio to the request is the paper's :math:`\sigma`.
    """
    q_max = np.maximum(q_max_W, 0.0)
    safe = where(q_max > 0.0, q_max, 1.0)
    return where(q_max > 0.0, safe * em.tanh(np.maximum(q_request_W, 0.0) / safe), 0.0)


@kernel
def ideal_limit(q_request_W, q_max_W):
    """The ideal approach limit a designer starts from (the nominal model's closure): the request, up to the limit."""
    return np.minimum(q_request_W, np.maximum(q_max_W, 0.0))


@kernel
def heat_sign(cooling):
    """+1 where the circuit heats, -1 where it cools: the sign of the heat it delivers to cabin and pack."""
    return where(cooling, -1.0, 1.0)
