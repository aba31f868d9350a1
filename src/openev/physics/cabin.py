"""Two-node cabin: an air node (air plus the light layers coupled to it) and a trim node.

The heat balances of the paper, one function each (arithmetic only: they take floats or
arrays of any shape)::

    C_air dT_air/dt  = Q_cab + P_blow + n q_occ + (1 - beta) Q_sol
                       + (UA + m_fresh c_p)(T_amb - T_air) + h_at (T_trim - T_air)     air_heat_W()
    C_trim dT_trim/dt = beta Q_sol + h_at (T_air - T_trim) + UA_trim (T_amb - T_trim)  trim_heat_W()

with ``Q_sol = aperture x I_sol`` (:func:`solar_gain_W`) and the outside-air flow
``m_fresh = f_fresh m_blow + m_inf`` (:func:`outside_air_kg_s`).  The conductances are
arguments, so the real-data fits (``openev.validation.bmw``) and the EnergyPlus comparison
call the same balance with their own identified values; :func:`linear_system` gives the
passive cabin as matrices for an exact discretisation.

References
----------
marcos2014: D. Marcos et al., "The development and validation of a thermal model for the
cabin of a vehicle", Appl. Therm. Eng. 66 (2014) 646-656, doi:10.1016/j.applthermaleng.2014.02.054.
"""

from __future__ import annotations

import numpy as np

from ..params import CabinParams


def solar_gain_W(i_sol_W_m2, p: CabinParams):
    """Solar heat entering the cabin [W]: ``solar_aperture_m2 x I_sol`` (glazing area x SHGC x projection)."""
    return p.solar_aperture_m2 * i_sol_W_m2


def occupant_heat_W(n_occ, p: CabinParams):
    """Sensible heat of the occupants [W]."""
    return n_occ * p.q_occ_W


def outside_air_kg_s(f_fresh, m_blow_kg_s, p: CabinParams):
    """Outside air entering the cabin [kg/s]: the blower's fresh fraction plus infiltration."""
    return f_fresh * m_blow_kg_s + p.m_inf_kg_s


def air_to_ambient_W_K(m_fresh_kg_s, p: CabinParams):
    """Conductance of the air node to ambient [W/K]: leakage paths plus the outside-air flow's heat capacity rate."""
    return p.ua_W_K + m_fresh_kg_s * p.cp_air_J_kgK


def air_heat_W(t_air_K, t_trim_K, t_amb_K, q_hvac_W, p_blow_W, q_occ_W, q_sol_W, g_amb_W_K, h_at_W_K, beta_trim):
    r"""Net heat into the air node [W] (the air balance's right-hand side).

    Parameters
    ----------
    t_air_K, t_trim_K, t_amb_K : array_like
        Air, trim and ambient temperature [K].
    q_hvac_W : array_like
        HVAC heat delivered to the air [W] (negative when cooling).
    p_blow_W : array_like
        Blower power, dissipated in the air stream [W].
    q_occ_W : array_like
        Occupants' sensible heat [W].
    q_sol_W : array_like
        Solar gain [W]; the air node takes ``1 - beta_trim`` of it.
    g_amb_W_K : array_like
        Air-to-ambient conductance [W/K] (:func:`air_to_ambient_W_K`).
    h_at_W_K : float
        Air-to-trim convection [W/K].
    beta_trim : float
        Share of the solar gain absorbed by the trim [1].

    Notes
    -----
    .. math:: Q_{cab} + P_{blow} + n q_{occ} + (1-\beta)Q_{sol} + G_{amb}(T_{amb}-T_{air})
              + h_{at}(T_{trim}-T_{air})
    """
    return (q_hvac_W + p_blow_W + q_occ_W + (1.0 - beta_trim) * q_sol_W
            + g_amb_W_K * (t_amb_K - t_air_K) + h_at_W_K * (t_trim_K - t_air_K))


def trim_heat_W(t_air_K, t_trim_K, t_amb_K, q_sol_W, ua_trim_W_K, h_at_W_K, beta_trim):
    r"""Net heat into the trim node [W]: :math:`\beta Q_{sol} + h_{at}(T_{air}-T_{trim}) + UA_{trim}(T_{amb}-T_{trim})`.

    Parameters
    ----------
    t_air_K, t_trim_K, t_amb_K : array_like
        Air, trim and ambient temperature [K].
    q_sol_W : array_like
        Solar gain [W].
    ua_trim_W_K : float
        Shell (trim) to ambient conductance [W/K].
    h_at_W_K : float
        Air-to-trim convection [W/K].
    beta_trim : float
        Share of the solar gain absorbed by the trim [1].
    """
    return beta_trim * q_sol_W + h_at_W_K * (t_air_K - t_trim_K) + ua_trim_W_K * (t_amb_K - t_trim_K)


def passive_heats_W(t_air_K, t_trim_K, t_amb_K, q_sol_W, p: CabinParams):
    """Both balances of a parked cabin (no HVAC, no blower, no occupants; infiltration only) [W]."""
    g = air_to_ambient_W_K(p.m_inf_kg_s, p)
    return (air_heat_W(t_air_K, t_trim_K, t_amb_K, 0.0, 0.0, 0.0, q_sol_W, g, p.h_at_W_K, p.beta_trim),
            trim_heat_W(t_air_K, t_trim_K, t_amb_K, q_sol_W, p.ua_trim_W_K, p.h_at_W_K, p.beta_trim))


def linear_system(p: CabinParams) -> tuple[np.ndarray, np.ndarray]:
    """The parked cabin as ``dT/dt = A T + B [T_amb, Q_sol]`` (``T = [T_air, T_trim]``).

    Built by evaluating :func:`passive_heats_W` on unit vectors (the balances are linear
    in temperatures and gains), so the matrices are the balances themselves, not a
    second transcription.

    Returns
    -------
    A : numpy.ndarray, shape (2, 2) [1/s]
    B : numpy.ndarray, shape (2, 2) [K/s per K, K/s per W]
    """
    caps = np.array([p.c_air_J_K, p.c_trim_J_K])
    unit = np.eye(4)  # columns: t_air, t_trim, t_amb, q_sol
    cols = [np.array(passive_heats_W(e[0], e[1], e[2], e[3], p)) / caps for e in unit]
    m = np.column_stack(cols)
    return m[:, :2], m[:, 2:]
