"""Two-state (core/surface) battery pack: electrics, heat balance and Arrhenius aging.

Every function is pure and vectorised over any leading batch shape; the heat-balance
functions use only arithmetic operators, so Python floats stay floats (the scalar loops of
the references and the fits call them too).  The paper's equations, one function each:

=============================  ======================================================
:func:`ocv`                    pack open-circuit voltage (linear in SOC)
:func:`r0`                     Arrhenius ohmic resistance
:func:`current_limit`          BMS discharge current limit (I_max and the terminal-efficiency derating)
:func:`charge_current_limit`   BMS charge (regeneration) current limit, by temperature and SOC
:func:`current`                exact Thevenin current for a terminal power
:func:`pack_current`           the pack's response to a power demand (demand above the limit unmet)
:func:`soc_rate`               charge balance dSOC/dt
:func:`core_heat_W`            core node: Joule heat less conduction to the surface
:func:`surface_heat_W`         surface node: conduction + HVAC loop + pump heat - convection to ambient
:func:`core_surface_conductance`  plate conductance rising with coolant flow
:func:`mean_temperature`       the capacity-weighted pack temperature the BMS reports
:func:`aging_severity`         comparative SOH-stress proxy: Arrhenius SEI branch + low-temperature plating branch
=============================  ======================================================

References
----------
lin2014: X. Lin et al., "A lumped-parameter electro-thermal model for cylindrical batteries",
J. Power Sources 257 (2014) 1-11, doi:10.1016/j.jpowsour.2014.01.097 (two-state form).
wang2011: J. Wang et al., "Cycle-life model for graphite-LiFePO4 cells", J. Power Sources
196 (2011) 3942-3948, doi:10.1016/j.jpowsour.2010.11.134 (Arrhenius severity).
waldmann2014: T. Waldmann et al., "Temperature dependent ageing mechanisms in Lithium-ion
batteries - A Post-Mortem study", J. Power Sources 262 (2014) 129-135,
doi:10.1016/j.jpowsour.2014.03.112 (two Arrhenius branches, crossover near 25 degC).
steinstraeter2020data: the BMW i3 logs (R0 and its activation energy, the charge-current envelope).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from .. import elementary as em
from ..params import BatteryParams
from ..units import R_GAS_J_MOL_K, S_PER_H
from .kernel import asfloat, clip, kernel

PackState = namedtuple("PackState", ["v_oc_V", "r0_ohm", "p_load_W", "i_A", "q_gen_W"])
PackState.__doc__ = "The pack's response to a power demand (:func:`pack_current`)."


@kernel
def ocv(soc, p: BatteryParams):
    """Pack open-circuit voltage [V]: the linear cell OCV fitted to the BMW i3 logs, times ``n_series``.

    Parameters
    ----------
    soc : array_like
        State of charge [1].
    p : BatteryParams

    Returns
    -------
    numpy.ndarray
        :math:`V_{oc} = n_s (V_0 + k\\,\\mathrm{SOC})` [V].
    """
    return p.n_series * (p.ocv_0_V + p.ocv_slope_V * asfloat(soc))


@kernel
def r0(t_K, p: BatteryParams):
    r"""Pack ohmic resistance [ohm] with Arrhenius temperature dependence.

    Parameters
    ----------
    t_K : array_like
        Cell (core) temperature [K].
    p : BatteryParams

    Notes
    -----
    .. math:: R_0(T) = R_{0,ref}\exp\left[\frac{E_R}{R}\left(\frac1T - \frac1{T_{ref}}\right)\right]
    """
    return p.r0_ref_ohm * em.exp(p.r0_ea_J_mol / R_GAS_J_MOL_K * (1.0 / asfloat(t_K) - 1.0 / p.t_ref_K))


@kernel
def current_limit(v_oc, r, p: BatteryParams):
    r"""Largest discharge current [A] the BMS allows: :math:`\min(I_{max},\ \phi V_{oc} / R_0)`.

    Parameters
    ----------
    v_oc : array_like
        Open-circuit voltage [V].
    r : array_like
        Ohmic resistance [ohm].
    p : BatteryParams
        ``i_max_A`` and ``bms_loss_frac_max`` (:math:`\phi`).

    Notes
    -----
    The second term keeps the resistive loss :math:`R_0 I / V_{oc}` at most :math:`\phi`
    (0.45: terminal efficiency above 55 %), the derating a BMS applies to a cold pack; with
    :math:`\phi \le 0.5` it also keeps the current solution real.
    """
    return np.minimum(p.i_max_A, p.bms_loss_frac_max * v_oc / r)


@kernel
def current(p_load_W, v_oc, r):
    r"""Pack current [A] (positive on discharge) delivering ``p_load_W`` at the terminals.

    Parameters
    ----------
    p_load_W : array_like
        Terminal power [W], at most :func:`deliverable_power`.
    v_oc : array_like
        Open-circuit voltage [V].
    r : array_like
        Ohmic resistance [ohm].

    Notes
    -----
    The Thevenin pack :math:`V_{oc}I - R_0 I^2 = P` is solved for the physical root,
    written in the cancellation-free form

    .. math:: I = \frac{2P}{V_{oc} + \sqrt{V_{oc}^2 - 4R_0P}}.

    The paper's :math:`I = P/V_{oc}` is its first-order expansion; the exact root makes the
    chemical power :math:`V_{oc}I` equal load plus Joule heat, so energy closes exactly.
    """
    disc = v_oc * v_oc - 4.0 * r * p_load_W
    return 2.0 * p_load_W / (v_oc + np.sqrt(np.maximum(disc, 0.0)))


@kernel
def deliverable_power(v_oc, r, p: BatteryParams):
    """Largest terminal power [W]: the power at :func:`current_limit`.

    Parameters
    ----------
    v_oc : array_like
        Open-circuit voltage [V].
    r : array_like
        Ohmic resistance [ohm].
    p : BatteryParams
    """
    i = current_limit(v_oc, r, p)
    return v_oc * i - r * i * i


@kernel
def charge_current_limit(t_K, soc, p: BatteryParams):
    r"""Largest charge (regeneration) current [A, positive magnitude] the BMS accepts.

    Parameters
    ----------
    t_K : array_like
        Cell temperature [K].
    soc : array_like
        State of charge [1].
    p : BatteryParams
        ``i_chg_max_A``, ``t_chg_zero_K``, ``t_chg_full_K``, ``soc_chg_taper``.

    Notes
    -----
    .. math:: I_{chg,max} = I_{chg,ref}\;
              \mathrm{clip}\!\left(\frac{T - T_0}{T_1 - T_0}, 0, 1\right)\;
              \mathrm{clip}\!\left(\frac{1 - \mathrm{SOC}}{1 - \mathrm{SOC}_{taper}}, 0, 1\right)

    A cold graphite anode plates lithium when charged fast, so a BMS cuts the charge current
    of a cold pack; the temperature ramp is the envelope of the charge currents the BMW i3's
    BMS allowed in 70 real trips (:func:`openev.validation.bmw.charge_envelope`); the SOC taper
    stands for the constant-voltage end of charge.
    """
    f_t = clip((asfloat(t_K) - p.t_chg_zero_K) / (p.t_chg_full_K - p.t_chg_zero_K), 0.0, 1.0)
    f_soc = clip((1.0 - asfloat(soc)) / (1.0 - p.soc_chg_taper), 0.0, 1.0)
    return p.i_chg_max_A * f_t * f_soc


@kernel
def charge_power_limit_W(v_oc, r, i_chg_max_A):
    r"""Largest terminal power [W, positive magnitude] the pack absorbs at the charge-current limit.

    At :math:`I = -I_{chg,max}` the Thevenin pack absorbs :math:`V_{oc} I_{chg,max} + R_0 I_{chg,max}^2`
    at its terminals (the chemical power plus the Joule heat).
    """
    return v_oc * i_chg_max_A + r * i_chg_max_A * i_chg_max_A


@kernel
def pack_current(soc, t_core_K, p_demand_W, p: BatteryParams):
    """The pack's response to a terminal power demand.

    Parameters
    ----------
    soc : array_like
        State of charge [1].
    t_core_K : array_like
        Core temperature [K] (sets :func:`r0` and :func:`charge_current_limit`).
    p_demand_W : array_like
        Terminal power asked for [W] (traction + auxiliaries + HVAC; negative on regeneration).
    p : BatteryParams

    Returns
    -------
    PackState
        A named tuple: ``v_oc_V``, ``r0_ohm``, ``p_load_W`` (the demand clipped to
        ``[-charge_power_limit_W, deliverable_power]``: demand above the discharge limit goes unmet,
        regeneration beyond the charge limit goes to the friction brakes), ``i_A``
        (:func:`current`) and ``q_gen_W`` (Joule heat :math:`I^2 R_0`).
    """
    v_oc = ocv(soc, p)
    r = r0(t_core_K, p)
    p_chg = charge_power_limit_W(v_oc, r, charge_current_limit(t_core_K, soc, p))
    p_load = clip(p_demand_W, -p_chg, deliverable_power(v_oc, r, p))
    i = current(p_load, v_oc, r)
    return PackState(v_oc, r, p_load, i, i * i * r)


@kernel
def soc_rate(i_A, p: BatteryParams):
    r"""Charge balance :math:`\dot{\mathrm{SOC}} = -I / (3600\,C_{Ah})` [1/s].

    Parameters
    ----------
    i_A : array_like
        Pack current [A], positive on discharge.
    p : BatteryParams
    """
    return -i_A / (S_PER_H * p.capacity_Ah)


@kernel
def core_surface_conductance(u_pump, p: BatteryParams):
    """Core-to-surface conductance [W/K], rising with coolant flow over the plates.

    Parameters
    ----------
    u_pump : array_like
        Coolant pump command [1].
    p : BatteryParams
    """
    return p.g_cs_W_K + p.g_cs_pump_W_K * asfloat(u_pump)


@kernel
def core_heat_W(q_gen_W, q_cs_W):
    r"""Net heat into the core node [W]: :math:`C_c \dot T_{core} = Q_{gen} - Q_{cs}`.

    Parameters
    ----------
    q_gen_W : array_like
        Joule heat [W].
    q_cs_W : array_like
        Conduction core -> surface, :math:`G_{cs}(T_{core} - T_{surf})` [W].
    """
    return q_gen_W - q_cs_W


@kernel
def surface_heat_W(q_cs_W, q_hvac_W, p_pump_W, t_surf_K, t_amb_K, ha_W_K):
    r"""Net heat into the surface node [W].

    .. math:: C_s \dot T_{surf} = Q_{cs} + Q^{hvac}_{batt} + P_{pump} - hA\,(T_{surf} - T_{amb})

    Parameters
    ----------
    q_cs_W : array_like
        Conduction core -> surface [W].
    q_hvac_W : array_like
        Heat the HVAC loop delivers to the plates [W] (negative when cooling).
    p_pump_W : array_like
        Coolant pump power, dissipated in the loop [W].
    t_surf_K, t_amb_K : array_like
        Surface and ambient temperature [K].
    ha_W_K : float
        Surface-to-ambient convection [W/K] (``BatteryParams.ha_W_K``; a fit passes its own).
    """
    return q_cs_W + q_hvac_W + p_pump_W - ha_W_K * (t_surf_K - t_amb_K)


@kernel
def mean_temperature(t_core_K, t_surf_K, p: BatteryParams):
    r"""Capacity-weighted pack temperature [K]: :math:`(C_c T_{core} + C_s T_{surf}) / (C_c + C_s)`."""
    return (p.c_core_J_K * t_core_K + p.c_surf_J_K * t_surf_K) / p.c_total_J_K


@kernel
def aging_severity(t_K, c_rate, p: BatteryParams):
    r"""Relative aging severity (1 at the reference temperature and zero current).

    Parameters
    ----------
    t_K : array_like
        Cell temperature [K].
    c_rate : array_like
        Current in units of the capacity [1/h], positive on discharge (negative on charge).
    p : BatteryParams

    Notes
    -----
    Two parallel mechanisms (waldmann2014): SEI growth, faster when warm (wang2011's Arrhenius
    form), and lithium plating, which needs a charge current and is faster when cold
    (:math:`E_{pl} < 0`):

    .. math:: S = e^{\frac{E_a}{R}\left(\frac1{T_{ref}} - \frac1T\right)}(1 + k|C|)
              + k_{pl}\,\max(-C, 0)\,e^{\frac{E_{pl}}{R}\left(\frac1{T_{ref}} - \frac1T\right)}

    A comparative SOH-stress proxy, not an absolute capacity-fade prediction.
    """
    t = asfloat(t_K)
    c = asfloat(c_rate)
    x = 1.0 / p.t_ref_K - 1.0 / t
    sei = em.exp(p.aging_ea_J_mol / R_GAS_J_MOL_K * x) * (1.0 + p.aging_c_rate_coeff * np.abs(c))
    plating = p.plating_coeff * np.maximum(-c, 0.0) * em.exp(p.plating_ea_J_mol / R_GAS_J_MOL_K * x)
    return sei + plating
