"""Two-state (core/surface) battery electro-thermal model and Arrhenius aging severity.

All functions are pure and vectorised over any leading batch shape.
"""

from __future__ import annotations

import numpy as np

from .params import BatteryParams

R_GAS = 8.314462618  # J/(mol K)


def ocv(soc, p: BatteryParams):
    """Pack open-circuit voltage [V]: linear cell OCV fitted to the BMW i3 logs, times n_series."""
    return p.n_series * (p.ocv_0_V + p.ocv_slope_V * np.asarray(soc, dtype=float))


def r0(t_K, p: BatteryParams):
    r"""Pack ohmic resistance [ohm] with Arrhenius temperature dependence.

    .. math:: R_0(T) = R_{0,ref}\exp\left[\frac{E_R}{R}\left(\frac1T - \frac1{T_{ref}}\right)\right]
    """
    return p.r0_ref_ohm * np.exp(p.r0_ea_J_mol / R_GAS * (1.0 / np.asarray(t_K, float) - 1.0 / p.t_ref_K))


def current_limit(v_oc, r, i_max_A=400.0):
    """Largest discharge current [A] the pack is allowed: ``min(I_max, 0.45 V_oc / R0)``.

    The second term keeps the terminal efficiency ``1 - R I / V_oc`` above 55 %, the
    derating a BMS applies to a cold pack; it also keeps the current solution real.
    """
    return np.minimum(i_max_A, 0.45 * v_oc / r)


def current(p_load_W, v_oc, r):
    r"""Pack current [A] (positive on discharge) delivering ``p_load_W`` at the terminals.

    Notes
    -----
    The Thevenin pack :math:`V_{oc}I - R_0 I^2 = P` is solved for the physical root,
    written in the cancellation-free form

    .. math:: I = \frac{2P}{V_{oc} + \sqrt{V_{oc}^2 - 4R_0P}}.

    The paper's :math:`I = P/V_{oc}` is its first-order expansion; the exact root makes the
    chemical power :math:`V_{oc}I` equal load plus Joule heat, so energy closes exactly.
    ``p_load_W`` must not exceed :func:`deliverable_power`.
    """
    disc = v_oc * v_oc - 4.0 * r * p_load_W
    return 2.0 * p_load_W / (v_oc + np.sqrt(np.maximum(disc, 0.0)))


def deliverable_power(v_oc, r, i_max_A=400.0):
    """Largest terminal power [W] at the current limit."""
    i = current_limit(v_oc, r, i_max_A)
    return v_oc * i - r * i * i


def aging_severity(t_K, c_rate, p: BatteryParams):
    r"""Relative Arrhenius aging severity (1 at the reference temperature and zero current).

    .. math:: S = \exp\left[\frac{E_a}{R}\left(\frac1{T_{ref}} - \frac1T\right)\right](1 + k|C|)

    A comparative SOH-stress proxy, not an absolute capacity-fade prediction (wang2011).
    """
    t = np.asarray(t_K, dtype=float)
    return np.exp(p.aging_ea_J_mol / R_GAS * (1.0 / p.t_ref_K - 1.0 / t)) * (1.0 + p.aging_c_rate_coeff * np.abs(c_rate))


def core_surface_conductance(u_pump, p: BatteryParams):
    """Core-to-surface conductance [W/K], rising with coolant flow over the plates."""
    return p.g_cs_W_K + p.g_cs_pump_W_K * np.asarray(u_pump, dtype=float)
