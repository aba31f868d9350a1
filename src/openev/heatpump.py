"""Reversible heat pump with one compressor capacity split between cabin and battery.

Mode: the HVAC controller runs the refrigerant circuit in **cooling** mode when the
ambient is at or above ``t_mode_switch_K`` (15 degC) and in **heating** mode below it, as
a production ECU selects the valve configuration from the ambient.  ``u_comp`` then
sets the electrical power of the compressor (heating mode: compressor plus the
high-voltage PTC stage, whose COP of 1 is the floor of the heating COP).
"""

from __future__ import annotations

import numpy as np

from .params import HeatPumpParams


def is_cooling(t_amb_K, p: HeatPumpParams):
    """True where the circuit runs in cooling mode."""
    return np.asarray(t_amb_K) >= p.t_mode_switch_K


def cop_cooling(t_amb_K, p: HeatPumpParams):
    """Cooling COP: falls linearly with ambient, floored at ``cop_cool_min``."""
    return np.maximum(p.cop_cool_ref - p.cop_cool_slope_per_K * (np.asarray(t_amb_K, float) - p.t_cop_ref_K),
                      p.cop_cool_min)


def cop_heating(t_amb_K, p: HeatPumpParams):
    r"""Heating COP: a logistic roll-off from ``cop_heat_ref`` down to the resistive floor 1.

    .. math:: \mathrm{COP}_h = 1 + \frac{\mathrm{COP}_{h,ref} - 1}{1 + \exp[-(T_{amb} - T_{1/2})/w]}
    """
    z = (np.asarray(t_amb_K, float) - p.cop_heat_t_half_K) / p.cop_heat_width_K
    return 1.0 + (p.cop_heat_ref - 1.0) / (1.0 + np.exp(-z))


def cop(t_amb_K, p: HeatPumpParams):
    """COP of the mode the circuit runs in at this ambient."""
    return np.where(is_cooling(t_amb_K, p), cop_cooling(t_amb_K, p), cop_heating(t_amb_K, p))


def saturate(q_request_W, q_max_W):
    r"""Smooth approach-temperature saturation: :math:`Q = Q_{max}\tanh(Q_{req}/Q_{max})`.

    Never exceeds either argument, equals the request when far from the limit, and is 0
    when ``q_max_W`` is 0.  The ratio to the request is the paper's :math:`\sigma`.
    """
    q_max = np.maximum(q_max_W, 0.0)
    safe = np.where(q_max > 0.0, q_max, 1.0)
    return np.where(q_max > 0.0, safe * np.tanh(np.maximum(q_request_W, 0.0) / safe), 0.0)
