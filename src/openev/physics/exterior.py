"""The vehicle's exterior: sky and ground long-wave, outside convection, sun on oriented surfaces.

What a parked or moving car's body and glazing exchange with the outdoors, each closure once
(arithmetic on floats or arrays; the sun's geometry in :mod:`.solar`)::

    T_sky   = (IR_h / sigma)^(1/4)                                      sky_temperature_K()
    q_lw    = eps sigma [F_sky (T_sky^4 - T^4) + (1 - F_sky)(T_gnd^4 - T^4)]   longwave_W_m2()
    h_out   = h_n |T_s - T_amb|^(1/3) + h_v V                            convection_W_m2K()
    F_sky   = (1 + cos tilt) / 2                                         sky_view()
    I_poa   = beam cos(AOI) + sky diffuse + ground-reflected diffuse     plane_of_array_W_m2()   (solar)
    tau(AOI) = tau_n K(AOI) / K(0)                                       glazing_transmittance() (solar)

References
----------
eplus_eng: EnergyPlus Engineering Reference 25.2, "Outside Surface Heat Balance": sky temperature
from the weather file's horizontal infrared radiation, the exterior long-wave exchange with sky,
ground and air, and the view factors ``(1 +- cos tilt)/2``.
mowitt: Yazdanian & Klems, ASHRAE Trans. 100 (1994) 1087-1096 (MoWiTT): outside convection as a
natural part ``~ |dT|^(1/3)`` plus a forced part growing with the local wind speed.
pvlib: Holmgren, Hansen & Mikofski, J. Open Source Softw. 3 (2018) 884 (solar position,
transposition, incidence-angle modifiers).
desoto2006: De Soto, Klein & Beckman, Solar Energy 80 (2006) 78-88 (the physical incidence-angle
model of a glass cover: Fresnel reflection and Bouguer absorption).
brandemuehl1980: Brandemuehl & Beckman, Solar Energy 24 (1980) 511-513 (the equivalent incidence
angle of isotropic sky diffuse on a tilted surface, ~59 deg for vertical and steep surfaces).
"""

from __future__ import annotations

import numpy as np

from .. import elementary as em
from ..units import SIGMA_W_M2K4  # Stefan-Boltzmann (CODATA 2018)
from . import solar
from .kernel import asfloat, kernel

DIFFUSE_AOI_DEG = 59.0  # equivalent incidence angle of isotropic diffuse light (brandemuehl1980)


@kernel
def _fourth(t):
    """t**4 as (t t)(t t): the same two roundings in numpy and compiled code."""
    t2 = t * t
    return t2 * t2


@kernel
def sky_temperature_K(ir_horizontal_W_m2):
    """Effective sky temperature [K] from the horizontal infrared radiation of the weather file (eplus_eng)."""
    return np.sqrt(np.sqrt(asfloat(ir_horizontal_W_m2) / SIGMA_W_M2K4))


def sky_view(tilt_deg):
    """View factor of a surface tilted ``tilt_deg`` from horizontal (0: roof, 90: wall) to the sky [1]."""
    return 0.5 * (1.0 + em.cos(em.radians(tilt_deg)))


@kernel
def longwave_W_m2(t_surf_K, t_sky_K, t_ground_K, emissivity, f_sky):
    r"""Net long-wave flux into an outside surface [W/m2] (grey, the ground at ``t_ground_K``).

    .. math:: \varepsilon\sigma\,[F_{sky}(T_{sky}^4-T^4)+(1-F_{sky})(T_{gnd}^4-T^4)]
    """
    t4 = _fourth(asfloat(t_surf_K))
    sky = f_sky * (_fourth(asfloat(t_sky_K)) - t4)
    ground = (1.0 - f_sky) * (_fourth(asfloat(t_ground_K)) - t4)
    return emissivity * SIGMA_W_M2K4 * (sky + ground)


@kernel
def convection_W_m2K(t_surf_K, t_air_K, v_air_m_s, h_natural, h_forced):
    r"""Outside convection coefficient [W/m2K]: :math:`h_n|T_s-T_{amb}|^{1/3}+h_v V` (mowitt's form, summed).

    ``v_air_m_s`` is the air speed over the body: the local wind, plus the vehicle's speed when it moves.
    """
    dt = np.abs(asfloat(t_surf_K) - asfloat(t_air_K))
    return h_natural * em.cbrt(dt) + h_forced * asfloat(v_air_m_s)


def glazing_transmittance(aoi_deg, tau_normal, n: float = 1.526, k_per_m: float = 4.0, thickness_m: float = 0.004):
    """Solar transmittance of the glazing at incidence ``aoi_deg`` [1]: ``tau_normal`` times the physical
    incidence-angle modifier of a glass sheet (desoto2006, :func:`openev.physics.solar.glass_iam`), zero beyond
    grazing incidence."""
    return tau_normal * solar.glass_iam(aoi_deg, n, k_per_m, thickness_m)


def plane_of_array_W_m2(tilt_deg, azimuth_deg, sun_zenith_deg, sun_azimuth_deg, dni_W_m2, ghi_W_m2, dhi_W_m2,
                        albedo: float = 0.2, dni_extra_W_m2=None, airmass=None) -> dict[str, np.ndarray]:
    """Irradiance on a surface (tilt from horizontal, azimuth clockwise from north) [W/m2].

    The beam at its angle of incidence, the sky diffuse of Perez's anisotropic model (what EnergyPlus
    uses, :func:`openev.physics.solar.perez_sky_W_m2`) when the extraterrestrial irradiance and the
    relative air mass are given, else isotropic, and the ground-reflected diffuse of ``albedo``.
    Returns the beam, sky-diffuse and ground-diffuse parts and the angle of incidence [deg].
    """
    zen = np.asarray(sun_zenith_deg, dtype=float)
    cos_aoi = solar.cos_incidence(tilt_deg, azimuth_deg, zen, sun_azimuth_deg)
    dni, ghi, dhi = (np.asarray(a, dtype=float) for a in (dni_W_m2, ghi_W_m2, dhi_W_m2))
    cos_tilt = float(em.cos(em.radians(tilt_deg)))
    if dni_extra_W_m2 is not None and airmass is not None:
        sky = solar.perez_sky_W_m2(tilt_deg, azimuth_deg, zen, sun_azimuth_deg, dni, dhi, dni_extra_W_m2, airmass)
    else:
        sky = np.maximum(dhi * (0.5 * (1.0 + cos_tilt)), 0.0)
    beam = np.maximum(dni * cos_aoi, 0.0)
    ground = np.maximum(ghi * albedo * (0.5 * (1.0 - cos_tilt)), 0.0)
    return {"beam": np.broadcast_to(beam, zen.shape).copy(), "sky": np.broadcast_to(sky, zen.shape).copy(),
            "ground": np.broadcast_to(ground, zen.shape).copy(), "aoi": em.degrees(em.arccos(cos_aoi))}


def solar_position(times, latitude_deg: float, longitude_deg: float, altitude_m: float) -> dict[str, np.ndarray]:
    """Apparent zenith and azimuth of the sun [deg] at ``times`` (tz-aware pandas timestamps):
    :func:`openev.physics.solar.position`."""
    return solar.position(times, latitude_deg, longitude_deg, altitude_m)
