"""openev.physics.solar against pvlib (the reference it is held to): the sun's position within 0.015 deg
of the SPA over a year at the benchmark's sites, and, given the same sun, the extraterrestrial irradiance,
air mass, Perez sky diffuse and the glass incidence-angle modifier to round-off."""

import numpy as np
import pandas as pd
import pytest

from openev import data
from openev.physics import exterior, solar

pvlib = pytest.importorskip("pvlib")
SITES = ("golden", "tampa", "chicago", "sterling", "san_francisco")


def _times(site):
    return pd.date_range("2001-01-01", "2001-12-31 23:50", freq="37min", tz=f"Etc/GMT{-int(site['tz_hours']):+d}")


@pytest.mark.parametrize("name", SITES)
def test_sun_position_within_0_015_deg_of_the_spa(name):
    s = data.epw_site(name)
    t = _times(s)
    ref = pvlib.solarposition.get_solarposition(t, s["latitude"], s["longitude"], altitude=s["altitude_m"])
    mine = solar.position(t, s["latitude"], s["longitude"], s["altitude_m"])
    z_ref = ref["apparent_zenith"].to_numpy()
    up = z_ref < 90.0
    assert np.abs(mine["zenith"] - z_ref)[up].max() < 0.015
    steep = z_ref < 80.0  # the azimuth is ill-defined near the zenith; checked where the sun is not overhead
    da = np.abs((mine["azimuth"] - ref["azimuth"].to_numpy() + 180.0) % 360.0 - 180.0)
    assert da[steep & (z_ref > 10.0)].max() < 0.05


def test_sky_models_equal_pvlib_given_the_same_sun():
    s = data.epw_site("golden")
    t = _times(s)
    sun = pvlib.solarposition.get_solarposition(t, s["latitude"], s["longitude"], altitude=s["altitude_m"])
    z, az = sun["apparent_zenith"].to_numpy(), sun["azimuth"].to_numpy()
    e0 = pvlib.irradiance.get_extra_radiation(t).to_numpy()
    assert np.allclose(solar.extraterrestrial_W_m2(solar.day_of_year(t)), e0, rtol=1e-14, atol=0)
    am = pvlib.atmosphere.get_relative_airmass(z)
    mine_am = solar.relative_airmass(z)
    assert np.array_equal(np.isnan(am), np.isnan(mine_am))
    assert np.allclose(mine_am[~np.isnan(am)], am[~np.isnan(am)], rtol=1e-13)
    rng = np.random.default_rng(0)
    dni, dhi = rng.uniform(0, 900, len(z)), rng.uniform(0, 300, len(z))
    ghi = dhi + dni * np.clip(np.cos(np.radians(z)), 0, None)
    for tilt, surf_az in ((90.0, 180.0), (30.0, 90.0), (63.0, 300.0), (0.0, 0.0)):
        ref = pvlib.irradiance.get_total_irradiance(tilt, surf_az, z, az, dni, ghi, dhi, albedo=0.2, model="perez",
                                                    dni_extra=e0, airmass=am)
        mine = exterior.plane_of_array_W_m2(tilt, surf_az, z, az, dni, ghi, dhi, dni_extra_W_m2=e0, airmass=am)
        for k, kk in (("beam", "poa_direct"), ("sky", "poa_sky_diffuse"), ("ground", "poa_ground_diffuse")):
            assert np.allclose(mine[k], np.nan_to_num(np.asarray(ref[kk], float)), rtol=1e-12, atol=1e-9), (tilt, k)


def test_perez_coefficients_are_pvlibs_all_sites_composite():
    from pvlib.irradiance import _get_perez_coefficients

    f1, f2 = _get_perez_coefficients("allsitescomposite1990")
    assert np.array_equal(np.asarray(solar.PEREZ_F1), f1) and np.array_equal(np.asarray(solar.PEREZ_F2), f2)


def test_glass_modifier_equals_pvlibs_physical_model():
    aoi = np.linspace(0.0, 95.0, 2000)
    ref = np.where(aoi < 90.0, pvlib.iam.physical(np.clip(aoi, 0, 90), n=1.526, K=4.0, L=0.004), 0.0)
    assert np.allclose(solar.glass_iam(aoi), ref, rtol=1e-12, atol=1e-14)
