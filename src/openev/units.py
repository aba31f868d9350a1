"""The one place where units are converted.  Inside the library everything is SI."""

from __future__ import annotations

import numpy as np

ZERO_C_K = 273.15
KMH_PER_M_S = 3.6
J_PER_KWH = 3.6e6


def c_to_k(t_c):
    """Celsius to kelvin."""
    return np.asarray(t_c, dtype=float) + ZERO_C_K


def k_to_c(t_k):
    """Kelvin to Celsius."""
    return np.asarray(t_k, dtype=float) - ZERO_C_K
