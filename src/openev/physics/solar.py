"""The sun: its position, the extraterrestrial irradiance, air mass and the sky's diffuse light on a tilted surface.

Written on :mod:`openev.elementary` so that a trip's solar disturbances are the same bits on every
machine (pvlib, which the project used before, evaluates the same models through numpy's and the C
library's trigonometry, whose last bits differ between CPUs).  ``tests/unit/test_solar.py`` holds
every function to pvlib (Holmgren et al. 2018): the sun's apparent zenith within 0.015 deg and azimuth within 0.05
deg of pvlib's SPA (Reda and Andreas 2008) over a year at the benchmark's sites, and given the same
sun, the extraterrestrial irradiance, air mass, angle of incidence, Perez sky diffuse and glass
incidence-angle modifier to round-off.

=========================  ========================================================================
:func:`position`            apparent zenith and azimuth [deg]: the NOAA solar calculator's equations
                            (Meeus, *Astronomical Algorithms*, 2nd ed., 1998, ch. 25 and 28) and
                            Bennett's refraction at the site's pressure
:func:`extraterrestrial_W_m2`  Spencer (1971): the solar constant over the Earth-Sun distance squared
:func:`relative_airmass`    Kasten and Young (1989)
:func:`cos_incidence`       cosine of the angle of incidence on a tilted surface
:func:`perez_sky_W_m2`      Perez, Ineichen, Seals, Michalsky and Stewart (1990): anisotropic sky
                            diffuse, the "all sites composite" coefficients (as EnergyPlus)
:func:`glass_iam`           De Soto, Klein and Beckman (2006): Fresnel reflection and Bouguer absorption
=========================  ========================================================================
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import elementary as em

SOLAR_CONSTANT_W_M2 = 1366.1  # the value pvlib and Spencer's fit use (Gueymard 2004: 1366.1 W/m2)
J2000_UNIX_S = 946728000  # 2000-01-01 12:00 UTC, Julian day 2451545.0 (the equations take UT for TT: < 0.001 deg)
DEG = em.PI / 180.0
# Perez et al. (1990), Table 6, "all sites composite": rows are the eight sky-clearness bins, columns
# the coefficients of brightness and zenith (F_i = f_i1 + f_i2 Delta + f_i3 Z, Z in radians)
PEREZ_EPS_BINS = (1.065, 1.23, 1.5, 1.95, 2.8, 4.5, 6.2)
PEREZ_F1 = ((-0.008, 0.588, -0.062), (0.130, 0.683, -0.151), (0.330, 0.487, -0.221), (0.568, 0.187, -0.295),
            (0.873, -0.392, -0.362), (1.132, -1.237, -0.412), (1.060, -1.600, -0.359), (0.678, -0.327, -0.250))
PEREZ_F2 = ((-0.060, 0.072, -0.022), (-0.019, 0.066, -0.029), (0.055, -0.064, -0.026), (0.109, -0.152, -0.014),
            (0.226, -0.462, 0.001), (0.288, -0.823, 0.056), (0.264, -1.127, 0.131), (0.156, -1.377, 0.251))
PEREZ_KAPPA = 1.041  # for the zenith angle in radians


def _sind(a):
    return em.sin(em.radians(a))


def _cosd(a):
    return em.cos(em.radians(a))


def pressure_Pa(altitude_m):
    """Standard-atmosphere pressure [Pa] at ``altitude_m`` (ICAO; the default SPA and pvlib use)."""
    return 100.0 * em.power((44331.514 - np.asarray(altitude_m, dtype=float)) / 11880.516, 1.0 / 0.1902632)


def position(times: pd.DatetimeIndex, latitude_deg: float, longitude_deg: float, altitude_m: float = 0.0,
             temperature_C: float = 12.0) -> dict[str, np.ndarray]:
    """Apparent zenith and azimuth (clockwise from north) of the sun [deg] at the tz-aware ``times``.

    The NOAA solar calculator's low-precision ephemeris (Meeus ch. 25: mean longitude and anomaly,
    the equation of the centre, nutation and aberration in longitude, the corrected obliquity; the
    equation of time; the hour angle from UTC and the longitude), then the refraction of Bennett's
    formula scaled to the site's pressure and ``temperature_C`` (the SPA's correction, applied while
    the sun is above -0.83 deg of geometric elevation).  Within 0.015 deg of the SPA for the years
    of the weather files (unit test).
    """
    ns = np.asarray(pd.DatetimeIndex(times).tz_convert("UTC").as_unit("ns").asi8)  # integer nanoseconds since 1970
    s_int, s_frac = np.divmod(ns, 1_000_000_000)
    s = (s_int - J2000_UNIX_S).astype(float) + s_frac.astype(float) * 1e-9  # exact integer part, then the rest
    t = s / (86400.0 * 36525.0)  # Julian centuries from J2000
    l0 = np.mod(280.46646 + t * (36000.76983 + t * 0.0003032), 360.0)  # geometric mean longitude [deg]
    m = 357.52911 + t * (35999.05029 - t * 0.0001537)  # mean anomaly [deg]
    e = 0.016708634 - t * (0.000042037 + t * 0.0000001267)  # orbital eccentricity
    m = np.mod(m, 360.0)
    c = (_sind(m) * (1.914602 - t * (0.004817 + t * 0.000014)) + _sind(2.0 * m) * (0.019993 - t * 0.000101)
         + _sind(3.0 * m) * 0.000289)  # equation of the centre [deg]
    omega = np.mod(125.04 - 1934.136 * t, 360.0)
    lam = l0 + c - 0.00569 - 0.00478 * _sind(omega)  # apparent longitude [deg]
    eps0 = 23.0 + (26.0 + (21.448 - t * (46.815 + t * (0.00059 - t * 0.001813))) / 60.0) / 60.0
    eps = eps0 + 0.00256 * _cosd(omega)  # corrected obliquity [deg]
    decl = em.arcsin(_sind(eps) * _sind(lam))  # [rad]
    y = em.tan(em.radians(eps) / 2.0)
    y = y * y
    l0r, mr = em.radians(l0), em.radians(m)
    eot_min = 4.0 / DEG * (y * em.sin(2.0 * l0r) - 2.0 * e * em.sin(mr) + 4.0 * e * y * em.sin(mr) * em.cos(2.0 * l0r)
                           - 0.5 * y * y * em.sin(4.0 * l0r) - 1.25 * e * e * em.sin(2.0 * mr))
    utc_min = np.mod(s_int, 86400).astype(float) / 60.0 + s_frac.astype(float) * (1e-9 / 60.0)
    hour_angle = em.radians(np.mod(utc_min + eot_min + 4.0 * longitude_deg, 1440.0) / 4.0 - 180.0)
    phi = latitude_deg * DEG
    sin_phi, cos_phi = float(em.sin(phi)), float(em.cos(phi))
    cos_z = np.clip(sin_phi * em.sin(decl) + cos_phi * em.cos(decl) * em.cos(hour_angle), -1.0, 1.0)
    zen = em.degrees(em.arccos(cos_z))
    az = np.mod(em.degrees(em.arctan2(em.sin(hour_angle),
                                      em.cos(hour_angle) * sin_phi - em.tan(decl) * cos_phi)) + 180.0, 360.0)
    elev = 90.0 - zen
    p_mbar = float(pressure_Pa(altitude_m)) / 100.0
    up = elev >= -(0.26667 + 0.5667)  # the sun's upper limb above the refracted horizon
    e_up = np.where(up, elev, 0.0)
    refr = (p_mbar / 1010.0) * (283.0 / (273.0 + temperature_C)) * 1.02 / (
        60.0 * em.tan(em.radians(e_up + 10.3 / (e_up + 5.11))))
    elev = elev + np.where(up, refr, 0.0)
    return {"zenith": 90.0 - elev, "azimuth": az}


def day_of_year(times: pd.DatetimeIndex) -> np.ndarray:
    """The UTC day of the year of tz-aware ``times`` (1 .. 366), as pvlib counts it."""
    return pd.DatetimeIndex(times).tz_convert("UTC").day_of_year.to_numpy()


def extraterrestrial_W_m2(day_of_year) -> np.ndarray:
    """Normal irradiance at the top of the atmosphere [W/m2] on ``day_of_year`` (Spencer 1971; UTC days, :func:`day_of_year`)."""
    b = 2.0 * em.PI * (np.asarray(day_of_year, dtype=float) - 1.0) / 365.0
    r2 = 1.00011 + 0.034221 * em.cos(b) + 0.00128 * em.sin(b) + 0.000719 * em.cos(2.0 * b) + 7.7e-05 * em.sin(2.0 * b)
    return SOLAR_CONSTANT_W_M2 * r2


def relative_airmass(zenith_deg) -> np.ndarray:
    """Relative optical air mass [1] at the apparent ``zenith_deg`` (Kasten and Young 1989); NaN with the sun below
    the horizon."""
    z = np.asarray(zenith_deg, dtype=float)
    below = z > 90.0
    zc = np.where(below, 0.0, z)
    am = 1.0 / (_cosd(zc) + 0.50572 * em.power(96.07995 - zc, -1.6364))
    return np.where(below, np.nan, am)


def cos_incidence(tilt_deg, azimuth_deg, sun_zenith_deg, sun_azimuth_deg) -> np.ndarray:
    """Cosine of the sun's angle of incidence on a surface (tilt from horizontal, azimuth clockwise from north) [1]."""
    c = (_cosd(sun_zenith_deg) * _cosd(tilt_deg)
         + _sind(sun_zenith_deg) * _sind(tilt_deg) * _cosd(np.subtract(sun_azimuth_deg, azimuth_deg)))
    return np.clip(c, -1.0, 1.0)


def incidence_deg(tilt_deg, azimuth_deg, sun_zenith_deg, sun_azimuth_deg) -> np.ndarray:
    """The sun's angle of incidence on a surface [deg] (:func:`cos_incidence`)."""
    return em.degrees(em.arccos(cos_incidence(tilt_deg, azimuth_deg, sun_zenith_deg, sun_azimuth_deg)))


def perez_sky_W_m2(tilt_deg, azimuth_deg, sun_zenith_deg, sun_azimuth_deg, dni_W_m2, dhi_W_m2, dni_extra_W_m2,
                   airmass) -> np.ndarray:
    r"""Sky diffuse irradiance on a tilted surface [W/m2], Perez et al. (1990).

    .. math:: I_d = DHI\,\Big[(1 - F_1)\frac{1 + \cos\beta}{2} + F_1\frac{\max(\cos\theta, 0)}{\max(\cos Z, \cos 85^\circ)}
              + F_2\sin\beta\Big],\qquad F_1 = \max(f_{11} + f_{12}\Delta + f_{13}Z,\ 0),\ F_2 = f_{21} + f_{22}\Delta + f_{23}Z

    with the sky's brightness :math:`\Delta = DHI\,AM/I_0` and clearness
    :math:`\varepsilon = ((DHI + DNI)/DHI + \kappa Z^3)/(1 + \kappa Z^3)` choosing the coefficient bin
    (:data:`PEREZ_F1`, :data:`PEREZ_F2`).  Zero at night (no air mass) and without diffuse light;
    never negative.
    """
    zen = np.asarray(sun_zenith_deg, dtype=float)
    dhi, dni = np.asarray(dhi_W_m2, dtype=float), np.asarray(dni_W_m2, dtype=float)
    am = np.asarray(airmass, dtype=float)
    valid = (dhi > 0.0) & np.isfinite(am)
    z = em.radians(zen)
    z3 = z * z * z
    safe_dhi = np.where(valid, dhi, 1.0)
    eps = ((safe_dhi + dni) / safe_dhi + PEREZ_KAPPA * z3) / (1.0 + PEREZ_KAPPA * z3)
    k = np.searchsorted(np.asarray(PEREZ_EPS_BINS), eps, side="right")  # bin 0 .. 7
    f1c, f2c = np.asarray(PEREZ_F1)[k], np.asarray(PEREZ_F2)[k]
    delta = np.where(valid, dhi * np.where(valid, am, 0.0) / np.asarray(dni_extra_W_m2, dtype=float), 0.0)
    f1 = np.maximum(f1c[..., 0] + f1c[..., 1] * delta + f1c[..., 2] * z, 0.0)
    f2 = f2c[..., 0] + f2c[..., 1] * delta + f2c[..., 2] * z
    a = np.maximum(cos_incidence(tilt_deg, azimuth_deg, zen, sun_azimuth_deg), 0.0)
    b = np.maximum(_cosd(zen), float(_cosd(85.0)))
    sky = dhi * (0.5 * (1.0 - f1) * (1.0 + _cosd(tilt_deg)) + f1 * a / b + f2 * _sind(tilt_deg))
    return np.where(valid, np.maximum(sky, 0.0), 0.0)


def glass_iam(aoi_deg, n: float = 1.526, k_per_m: float = 4.0, thickness_m: float = 0.004) -> np.ndarray:
    r"""Transmittance of a glass sheet at incidence ``aoi_deg`` relative to normal incidence [1] (De Soto et al. 2006).

    .. math:: \tau(\theta) = e^{-KL/\cos\theta_r}\Big[1 - \tfrac12\Big(\frac{\sin^2(\theta_r-\theta)}{\sin^2(\theta_r+\theta)}
              + \frac{\tan^2(\theta_r-\theta)}{\tan^2(\theta_r+\theta)}\Big)\Big],\qquad \sin\theta_r = \sin\theta / n

    normalised by :math:`\tau(0) = e^{-KL}\,[1 - ((n-1)/(n+1))^2]`; zero from grazing incidence on.
    """
    aoi = np.clip(np.asarray(aoi_deg, dtype=float), 0.0, 90.0)
    th = em.radians(aoi)
    th_safe = np.where(th > 0.0, th, 1.0)  # the Fresnel terms' limit at normal incidence is taken apart
    tr = em.arcsin(em.sin(th_safe) / n)
    s_m, s_p = em.sin(tr - th_safe), em.sin(tr + th_safe)
    t_m, t_p = em.tan(tr - th_safe), em.tan(tr + th_safe)
    refl = 0.5 * ((s_m * s_m) / (s_p * s_p) + (t_m * t_m) / (t_p * t_p))
    r0 = (n - 1.0) / (n + 1.0)
    tau = em.exp(-k_per_m * thickness_m / em.cos(tr)) * (1.0 - refl)
    tau = np.where(th > 0.0, tau, em.exp(-k_per_m * thickness_m) * (1.0 - r0 * r0))
    tau0 = float(em.exp(-k_per_m * thickness_m)) * (1.0 - r0 * r0)
    return np.where(aoi < 90.0, tau / tau0, 0.0)
