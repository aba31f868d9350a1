"""Unit conversions and physical constants: the one place each is written.

Inside the library everything is SI; Celsius appears only at the edges where a standard or
a file uses it (PMV inputs, CSV columns), converted here.
"""

from __future__ import annotations

import numpy as np

ZERO_C_K = 273.15  # 0 degC in kelvin
J_PER_KWH = 3.6e6  # joules per kilowatt-hour
S_PER_H = 3600.0  # seconds per hour
# molar gas constant [J/(mol K)]: exact since the 2019 SI redefinition (CODATA 2018); a defining
# constant, not a parameter, so it has no bounds to vary within (the FMU's header is generated from it)
R_GAS_J_MOL_K = 8.314462618
# Stefan-Boltzmann constant [W/(m2 K4)] (CODATA 2018; exact from the defining constants)
SIGMA_W_M2K4 = 5.670374419e-8


def c_to_k(t_c):
    """Celsius to kelvin.

    Parameters
    ----------
    t_c : array_like
        Temperature [degC].

    Returns
    -------
    numpy.ndarray
        Temperature [K].
    """
    return np.asarray(t_c, dtype=float) + ZERO_C_K


def k_to_c(t_k):
    """Kelvin to Celsius.

    Parameters
    ----------
    t_k : array_like
        Temperature [K].

    Returns
    -------
    numpy.ndarray
        Temperature [degC].
    """
    return np.asarray(t_k, dtype=float) - ZERO_C_K
