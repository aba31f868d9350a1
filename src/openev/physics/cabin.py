"""Three-node cabin: air (with the light layers coupled to it), interior (trim and internal mass)
and the outer envelope (shell and glazing), with the exterior a weather file gives.

The heat balances, one function each (arithmetic and the closures of
:mod:`openev.physics.exterior`; floats or arrays of any shape)::

    C_air dT_air/dt  = Q_cab + P_blow + n q_occ + (1 - beta) Q_tr + G_amb (T_amb - T_air)
                       + h_at (T_trim - T_air) + h_ae (T_env - T_air)                     air_heat_W()
    C_trim dT_trim/dt = beta Q_tr + h_at (T_air - T_trim) + h_ie (T_env - T_trim)          trim_heat_W()
    C_env dT_env/dt  = alpha Q_body + h_ae (T_air - T_env) + h_ie (T_trim - T_env) + A_ext h_out (T_amb - T_env)
                       + eps sigma [A_sky (T_sky^4 - T_env^4) + A_gnd (T_amb^4 - T_env^4)]  envelope_heat_W()

``Q_tr`` is the solar power the glazing transmits and ``Q_body`` the irradiance on the sunlit
body (disturbances from :func:`openev.physics.body.solar_gains_W`); ``G_amb = m_fresh c_p``
the outside air the blower and the leaks bring (:func:`outside_air_kg_s`,
:func:`air_to_ambient_W_K`); ``h_out = h_n |T_env - T_amb|^(1/3) + h_v V`` the outside convection
at the air speed ``V`` over the body; ``h_ie`` the long-wave exchange between the interior's
surfaces (dashboard, seats) and the inner faces of shell and glazing.

References
----------
marcos2014: D. Marcos et al., "The development and validation of a thermal model for the
cabin of a vehicle", Appl. Therm. Eng. 66 (2014) 646-656, doi:10.1016/j.applthermaleng.2014.02.054.
eplus_eng, mowitt: the exterior closures (:mod:`openev.physics.exterior`).
"""

from __future__ import annotations

import numpy as np

from ..params import BodyParams, CabinParams
from . import body, exterior
from .kernel import alltrue, asfloat, kernel


@kernel
def occupant_heat_W(n_occ, p: CabinParams):
    """Sensible heat of the occupants [W]."""
    return n_occ * p.q_occ_W


@kernel
def outside_air_kg_s(f_fresh, m_blow_kg_s, p: CabinParams):
    """Outside air entering the cabin [kg/s]: the blower's fresh fraction plus infiltration."""
    return f_fresh * m_blow_kg_s + p.m_inf_kg_s


@kernel
def dry_air_kg(p: CabinParams):
    """Dry air in the cabin [kg] (the water balance's capacity): volume times density."""
    return p.volume_m3 * p.rho_air_kg_m3


@kernel
def glass_film_W_m2K(u_blow, p: CabinParams):
    """Inside film coefficient of the windshield [W/(m2 K)]: still air plus the defrost vents' share of the blower."""
    return p.h_glass_in_W_m2K + p.h_glass_defrost_W_m2K * asfloat(u_blow)


@kernel
def air_to_ambient_W_K(m_fresh_kg_s, p: CabinParams):
    """Conductance of the air node to ambient [W/K]: the outside-air flow's heat capacity rate."""
    return m_fresh_kg_s * p.cp_air_J_kgK


@kernel
def body_absorbed_W(q_body_W, bp: BodyParams):
    """Solar power the opaque body absorbs [W]: its absorptance times the irradiance on it."""
    return bp.alpha_body * q_body_W


@kernel
def air_heat_W(t_air_K, t_trim_K, t_env_K, t_amb_K, q_hvac_W, p_blow_W, q_occ_W, q_tr_W, g_amb_W_K, p: CabinParams):
    r"""Net heat into the air node [W].

    .. math:: Q_{cab} + P_{blow} + nq_{occ} + (1-\beta)Q_{tr} + G_{amb}(T_{amb}-T_{air})
              + h_{at}(T_{trim}-T_{air}) + h_{ae}(T_{env}-T_{air})
    """
    return (q_hvac_W + p_blow_W + q_occ_W + (1.0 - p.beta_trim) * q_tr_W + g_amb_W_K * (t_amb_K - t_air_K)
            + p.h_at_W_K * (t_trim_K - t_air_K) + p.h_ae_W_K * (t_env_K - t_air_K))


@kernel
def trim_heat_W(t_air_K, t_trim_K, t_env_K, q_tr_W, p: CabinParams):
    r"""Net heat into the interior node [W]: :math:`\beta Q_{tr} + h_{at}(T_{air}-T_{trim}) + h_{ie}(T_{env}-T_{trim})`."""
    return p.beta_trim * q_tr_W + p.h_at_W_K * (t_air_K - t_trim_K) + p.h_ie_W_K * (t_env_K - t_trim_K)


@kernel
def exterior_heat_W(t_K, t_amb_K, t_sky_K, v_air_m_s, a_ext_m2, a_sky_m2, a_gnd_m2, h_forced, bp: BodyParams):
    r"""Heat the outside gives a surface of outside area ``a_ext_m2`` at ``t_K`` [W]: convection and grey long-wave.

    .. math:: A_{ext}h_{out}(T_{amb}-T)
              + \varepsilon\sigma[A_{sky}(T_{sky}^4-T^4) + A_{gnd}(T_{amb}^4-T^4)],
              \quad h_{out} = h_n|T-T_{amb}|^{1/3} + h_v V

    ``a_sky_m2`` / ``a_gnd_m2`` are the long-wave areas that see the sky / the ground and air
    (:func:`openev.physics.body.exterior_areas`); the ground is taken at the dry-bulb temperature
    (eplus_eng's default for a surface's ground view).
    """
    h = exterior.convection_W_m2K(t_K, t_amb_K, v_air_m_s, bp.h_natural_W_m2K43, h_forced)
    t4 = exterior._fourth(t_K)
    lw = bp.emissivity * exterior.SIGMA_W_M2K4 * (a_sky_m2 * (exterior._fourth(t_sky_K) - t4)
                                                  + a_gnd_m2 * (exterior._fourth(t_amb_K) - t4))
    return a_ext_m2 * h * (t_amb_K - t_K) + lw


@kernel
def envelope_exterior_W(t_env_K, t_amb_K, t_sky_K, v_air_m_s, p: CabinParams, bp: BodyParams):
    """Heat the outside gives the envelope node [W]: :func:`exterior_heat_W` over the whole body's
    outside areas at the plant's forced-convection coefficient."""
    a_ext, a_sky, a_gnd = body.envelope_areas(bp)
    return exterior_heat_W(t_env_K, t_amb_K, t_sky_K, v_air_m_s, a_ext, a_sky, a_gnd, p.h_forced_W_m2K_per_m_s, bp)


@kernel
def envelope_heat_W(t_air_K, t_trim_K, t_env_K, q_abs_W, q_ext_W, p: CabinParams):
    r"""Net heat into the envelope node [W]:
    :math:`\alpha Q_{body} + h_{ae}(T_{air}-T_{env}) + h_{ie}(T_{trim}-T_{env}) + Q_{ext}`
    with :math:`Q_{ext}` from :func:`envelope_exterior_W`."""
    return q_abs_W + p.h_ae_W_K * (t_air_K - t_env_K) + p.h_ie_W_K * (t_trim_K - t_env_K) + q_ext_W


@kernel
def glass_net_W_m2(t_glass_K, t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, a_sky, a_gnd, bp: BodyParams):
    """Heat into a thin window per m2 of it [W/m2]: the inside film less what the outside takes
    (:func:`exterior_heat_W` with the window's own long-wave views ``a_sky``, ``a_gnd`` per m2)."""
    return h_in_W_m2K * (t_in_K - t_glass_K) + exterior_heat_W(t_glass_K, t_amb_K, t_sky_K, v_air_m_s, 1.0, a_sky,
                                                               a_gnd, h_forced, bp)


@kernel
def glazing_balance_K(t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, a_sky, a_gnd, bp: BodyParams,
                      iterations=20):
    """The root of :func:`glass_net_W_m2` [K] by Newton's method (central-difference slope), from the
    mean of the inside and outside air; stops when every step is below 1e-10 K."""
    t = 0.5 * (asfloat(t_in_K) + asfloat(t_amb_K))
    for _ in range(iterations):
        dt = 1e-4
        slope = (glass_net_W_m2(t + dt, t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, a_sky, a_gnd, bp)
                 - glass_net_W_m2(t - dt, t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, a_sky, a_gnd,
                                  bp)) / (2 * dt)
        step = glass_net_W_m2(t, t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, a_sky, a_gnd, bp) / slope
        t = t - step
        if alltrue(np.abs(step) < 1e-10):
            break
    return t


def window_views(bp: BodyParams, window: str = "Windshield") -> tuple[float, float]:
    """Long-wave views of a window per m2 of it: ``(a_sky, a_gnd)`` (:func:`openev.physics.body.exterior_areas`)."""
    s = next(x for x in body.surfaces(bp) if x.name == window)
    a = body.exterior_areas(bp, (window,))
    return a["a_sky_m2"] / s.area_m2, a["a_gnd_m2"] / s.area_m2


def glazing_inner_K(t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, bp: BodyParams,
                    window: str = "Windshield", iterations: int = 20):
    r"""Inner surface temperature of a window [K]: the thin glass (its conduction and heat capacity
    neglected against its films) between the inside film (at ``t_in_K``, coefficient ``h_in``) and
    the outdoors, at steady state.

    .. math:: h_{in}(T_{in}-T_g) = h_{out}(T_g-T_{amb})
              + \varepsilon\sigma\,[F_{sky}\sqrt{F_{sky}}\,(T_g^4-T_{sky}^4) + (1-F_{sky}\sqrt{F_{sky}})(T_g^4-T_{amb}^4)]

    with the outside convection and views of :func:`exterior_heat_W` on the window's own tilt
    (the raked windshield sees most of the sky, so it is the first to fog on a clear night).
    Solved by Newton's method (:func:`glazing_balance_K`; the balance is monotonic in ``T_g``). The
    sun on the glass is left out: it only raises the glass's temperature, so the fog margin is
    conservative.
    """
    a_sky, a_gnd = window_views(bp, window)
    return glazing_balance_K(t_in_K, t_amb_K, t_sky_K, v_air_m_s, h_in_W_m2K, h_forced, a_sky, a_gnd, bp, iterations)
