"""Which cabin structure EnergyPlus supports: a ladder of passive cabin models, each fitted on one day.

Every rung is driven only by what the weather file gives a vehicle (dry-bulb, direct-normal and
diffuse irradiance, horizontal infrared, wind; EnergyPlus's own interpolation of the hourly
TMY3 values to its 1 min steps, read from its ``Site`` outputs) and by the car's geometry (the
surfaces of :func:`openev.validation.energyplus.geometry`, oriented: sun position and
transposition through :mod:`openev.physics.exterior`).  Each rung is fitted by bounded least
squares on the identification day and scored on it and on the held-out day; the table records
the RMSEs and which fitted parameters sit at a bound.

Rungs (``RUNGS``)::

    two_node    the earlier plant's two-node cabin: solar = aperture x GHI, linear losses of air and trim
    sky_linear  + a constant loss from the trim node
    oriented    two nodes, solar split into what the glazing transmits (oriented, incidence-angle
                transmittance) and what the body absorbs (oriented), linear exterior
    exterior    two nodes, + grey long-wave to sky and ground and convection h_n|dT|^(1/3) + h_v V
    envelope    three nodes (air / interior mass / outer envelope), the same exterior
    envelope_ghi the envelope rung fed horizontal irradiance only (does orientation matter?)
    skin        four nodes: air / interior / opaque skin behind the felt / glazing
    plant       the plant's three-node cabin (openev.physics.cabin) as gate G06 re-identifies it
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..physics import body, exterior
from . import energyplus as ep

SUBSTEPS = 6  # explicit Euler at 10 s inside each 1 min EnergyPlus step
EMISSIVITY = 0.9  # thermal absorptance of every opaque material of the IDF (and ~0.84 for glass)
H_NATURAL = 1.31  # W/m2K^(4/3): natural part of the outside convection (Walton 1983, EnergyPlus's TARP)
CP_AIR = 1005.0
RHO_AIR_GOLDEN = 1.0  # kg/m3 at 1829 m and ~25 degC
SOLAR_ABSORPTANCE_IDF = 0.6  # the shell's outer steel layer in the IDF
GLASS_EMISSIVITY = 0.84  # soda-lime glass
C_GLASS = 2500.0 * 840.0 * 0.004 * 2.43  # 4 mm of glass over the IDF's 2.43 m2 of glazing [J/K]


def surfaces() -> list[body.Surface]:
    """The IDF's surfaces with net area, tilt from horizontal and azimuth clockwise from north (+y is north)."""
    return body.surfaces(ep.BODY)


def drivers(d: pd.DataFrame) -> dict[str, np.ndarray]:
    """:func:`openev.validation.energyplus.drivers` plus the envelope's areas seen by sky, ground and air,
    split between glazing and opaque shell (for the ``skin`` rung) and the sun on the glass itself."""
    drv = ep.drivers(d)
    sun_zen = 90.0 - drv["sun_altitude_deg"]
    dni, dhi = d.dni_W_m2.to_numpy(), d.dhi_W_m2.to_numpy()
    q_glass_inc = np.zeros(len(d))  # irradiance x area on the glazing (what the glass itself absorbs a share of)
    for s in surfaces():
        if s.sunlit and s.kind == "Window":
            poa = exterior.plane_of_array_W_m2(s.tilt_deg, s.azimuth_deg, sun_zen, drv["sun_azimuth_deg"], dni,
                                               drv["ghi_W_m2"], dhi)
            q_glass_inc += s.area_m2 * (poa["beam"] + poa["sky"] + poa["ground"])
    # the areas that see sky and ground (EnergyPlus's split, openev.physics.body), whole and by glazing / shell
    windows = tuple(s.name for s in surfaces() if s.kind == "Window")
    whole = body.exterior_areas(ep.BODY)
    glass = body.exterior_areas(ep.BODY, windows)
    shell = body.exterior_areas(ep.BODY, tuple(s.name for s in surfaces() if s.kind != "Window"))
    return drv | {"a_sky_m2": whole["a_sky_m2"], "a_gnd_m2": whole["a_gnd_m2"], "a_ext_m2": whole["a_ext_m2"],
                  "q_glass_inc_W": q_glass_inc, "a_sky_glass_m2": glass["a_sky_m2"], "a_gnd_glass_m2": glass["a_gnd_m2"],
                  "a_sky_opaque_m2": shell["a_sky_m2"], "a_gnd_opaque_m2": shell["a_gnd_m2"],
                  "a_glass_m2": glass["a_ext_m2"], "a_opaque_m2": shell["a_ext_m2"]}

G_INF_W_K = 0.0  # set from the IDF's infiltration at import (below)


def _g_inf() -> float:
    from ..params import CabinParams

    c = CabinParams()
    return c.m_inf_kg_s / c.rho_air_kg_m3 * RHO_AIR_GOLDEN * CP_AIR


def simulate(rung: str, theta: dict, d: pd.DataFrame, drv: dict) -> np.ndarray:
    """Zone-air temperature [degC] of one rung over a stored day (the first row is the initial state)."""
    n = len(d)
    dt = ep.DT_S / SUBSTEPS
    t_amb, t_sky, wind = drv["t_amb_K"], drv["t_sky_K"], drv["wind_m_s"]
    g_inf = _g_inf()
    solar_in = theta.get("tau", 1.0) * (drv["q_glaz_W"] if rung != "envelope_ghi" else theta["aperture_m2"] * drv["ghi_W_m2"])
    solar_body = theta.get("alpha", 0.0) * (drv["q_body_W"] if rung != "envelope_ghi" else
                                            drv["a_ext_m2"] * 0.5 * drv["ghi_W_m2"])
    ta = d.t_zone_C.iloc[0] + 273.15
    ti = te = tg = d.t_mrt_C.iloc[0] + 273.15
    glass_abs = theta.get("a_glass", 0.0) * drv["q_glass_inc_W"]
    out = np.empty(n)
    out[0] = ta - 273.15
    beta = theta["beta"]
    if rung in ("two_node", "sky_linear"):
        solar_in = theta["aperture_m2"] * drv["ghi_W_m2"]
    for k in range(1, n):  # EnergyPlus reports at the end of each step: hold step k's inputs over it
        tamb, tsky, v, qs, qb, qg = t_amb[k], t_sky[k], wind[k], solar_in[k], solar_body[k], glass_abs[k]
        for _ in range(SUBSTEPS):
            if rung in ("two_node", "sky_linear"):  # the earlier plant: trim and air both lose to ambient
                q_air = (1 - beta) * qs + theta["h_at"] * (te - ta) + (g_inf + theta["ua_air"]) * (tamb - ta)
                q_env = beta * qs + theta["h_at"] * (ta - te) + theta["ua_trim"] * (tamb - te) - theta.get("q_sky", 0.0)
                ta += dt * q_air / theta["c_air"]
                te += dt * q_env / theta["c_trim"]
            elif rung in ("oriented", "exterior"):
                q_air = (1 - beta) * qs + theta["h_at"] * (te - ta) + (g_inf + theta["ua_air"]) * (tamb - ta)
                q_env = beta * qs + qb + theta["h_at"] * (ta - te)
                if rung == "oriented":
                    q_env += theta["ua_env"] * (tamb - te)
                else:
                    h = exterior.convection_W_m2K(te, tamb, v, H_NATURAL, theta["h_v"])
                    q_env += drv["a_ext_m2"] * h * (tamb - te) + EMISSIVITY * exterior.SIGMA_W_M2K4 * (
                        drv["a_sky_m2"] * (tsky ** 4 - te ** 4) + drv["a_gnd_m2"] * (tamb ** 4 - te ** 4))
                ta += dt * q_air / theta["c_air"]
                te += dt * q_env / theta["c_env"]
            elif rung == "skin":  # air / interior (trim + mass) / outer skin behind the felt / glazing
                lw = EMISSIVITY * exterior.SIGMA_W_M2K4
                h_s = exterior.convection_W_m2K(te, tamb, v, H_NATURAL, theta["h_v"])
                h_g = exterior.convection_W_m2K(tg, tamb, v, H_NATURAL, theta["h_v"])
                q_air = (1 - beta) * qs + theta["h_ai"] * (ti - ta) + theta["h_ag"] * (tg - ta) + g_inf * (tamb - ta)
                q_int = beta * qs + theta["h_ai"] * (ta - ti) + theta["g_felt"] * (te - ti) + theta["g_ig"] * (tg - ti)
                lw_skin = lw * (drv["a_sky_opaque_m2"] * (tsky ** 4 - te ** 4)
                                + drv["a_gnd_opaque_m2"] * (tamb ** 4 - te ** 4))
                q_skin = qb + theta["g_felt"] * (ti - te) + drv["a_opaque_m2"] * h_s * (tamb - te) + lw_skin
                lw_glass = GLASS_EMISSIVITY * exterior.SIGMA_W_M2K4 * (drv["a_sky_glass_m2"] * (tsky ** 4 - tg ** 4)
                                                                       + drv["a_gnd_glass_m2"] * (tamb ** 4 - tg ** 4))
                q_glass = (qg + theta["h_ag"] * (ta - tg) + theta["g_ig"] * (ti - tg)
                           + drv["a_glass_m2"] * h_g * (tamb - tg) + lw_glass)
                ta += dt * q_air / theta["c_air"]
                ti += dt * q_int / theta["c_int"]
                te += dt * q_skin / theta["c_env"]
                tg += dt * q_glass / C_GLASS
            else:  # the envelope rungs: air / interior / envelope
                h = exterior.convection_W_m2K(te, tamb, v, H_NATURAL, theta["h_v"])
                q_air = (1 - beta) * qs + theta["h_ai"] * (ti - ta) + theta["h_ae"] * (te - ta) + g_inf * (tamb - ta)
                q_int = beta * qs + theta["h_ai"] * (ta - ti) + theta["g_ie"] * (te - ti)
                q_env = (qb + theta["h_ae"] * (ta - te) + theta["g_ie"] * (ti - te) + drv["a_ext_m2"] * h * (tamb - te)
                         + EMISSIVITY * exterior.SIGMA_W_M2K4 * (drv["a_sky_m2"] * (tsky ** 4 - te ** 4)
                                                                 + drv["a_gnd_m2"] * (tamb ** 4 - te ** 4)))
                ta += dt * q_air / theta["c_air"]
                ti += dt * q_int / theta["c_int"]
                te += dt * q_env / theta["c_env"]
        out[k] = ta - 273.15
    return out


# the fitted parameters of each rung with their physical bounds and start values
# the zone's air (the box less the wedge in front of the windshield) x rho x cp; the node may also carry
# the light layers coupled to it (glass, trim skins: up to ten times the air, as the plant's C_air does)
C_AIR_ZONE = (ep.L_M * ep.H_M - 0.5 * ep.RAKE_M * (ep.H_M - ep.BELT_M)) * ep.W_M * RHO_AIR_GOLDEN * CP_AIR
C_AIR = (0.8 * C_AIR_ZONE, 10.0 * C_AIR_ZONE, C_AIR_ZONE)
BOUNDS = {
    "two_node": {"aperture_m2": (0.1, 3.0, 1.0), "beta": (0.0, 1.0, 0.8), "h_at": (10.0, 300.0, 50.0),
                 "ua_air": (0.0, 150.0, 40.0), "ua_trim": (5.0, 150.0, 20.0), "c_trim": (2.0e4, 3.0e5, 8.0e4),
                 "c_air": C_AIR},
    "oriented": {"tau": (0.3, 0.85, 0.5), "alpha": (0.3, 0.95, 0.6), "beta": (0.3, 1.0, 0.7), "h_at": (5.0, 300.0, 50.0),
                 "ua_air": (0.0, 60.0, 5.0), "ua_env": (10.0, 400.0, 80.0), "c_env": (2.0e4, 5.0e5, 1.0e5),
                 "c_air": C_AIR},
    "exterior": {"tau": (0.3, 0.85, 0.5), "alpha": (0.3, 0.95, 0.6), "beta": (0.3, 1.0, 0.7), "h_at": (5.0, 300.0, 50.0),
                 "ua_air": (0.0, 60.0, 5.0), "h_v": (0.5, 8.0, 3.0), "c_env": (2.0e4, 5.0e5, 1.0e5), "c_air": C_AIR},
    "envelope": {"tau": (0.3, 0.85, 0.5), "alpha": (0.3, 0.95, 0.6), "beta": (0.3, 1.0, 0.7), "h_ai": (5.0, 300.0, 40.0),
                 "h_ae": (2.0, 300.0, 30.0), "g_ie": (0.0, 300.0, 40.0), "h_v": (0.5, 8.0, 3.0),
                 "c_int": (1.0e4, 3.0e5, 5.0e4), "c_env": (1.0e4, 3.0e5, 4.0e4), "c_air": C_AIR},
}
BOUNDS["sky_linear"] = BOUNDS["two_node"] | {"q_sky": (0.0, 2000.0, 50.0)}
BOUNDS["envelope_ghi"] = BOUNDS["envelope"] | {"aperture_m2": (0.1, 3.0, 1.0)}
# the felt's conductance: 8.4 m2 of opaque shell over 0.25 m2K/W (10 mm at 0.04 W/mK) ~ 34 W/K, and film
BOUNDS["skin"] = {"tau": (0.3, 0.85, 0.45), "alpha": (0.3, 0.95, 0.6), "beta": (0.3, 1.0, 0.8), "a_glass": (0.02, 0.3, 0.1),
                  "h_ai": (5.0, 300.0, 40.0), "h_ag": (2.0, 100.0, 8.0), "g_ig": (2.0, 100.0, 10.0),
                  "g_felt": (10.0, 100.0, 30.0), "h_v": (0.5, 8.0, 3.0), "c_int": (2.0e4, 3.0e5, 9.0e4),
                  "c_env": (1.0e4, 1.0e5, 3.0e4), "c_air": C_AIR}
RUNGS = ("two_node", "sky_linear", "oriented", "exterior", "envelope", "envelope_ghi", "skin")


# the glazing's solar transmittance at normal incidence from the IDF's simple glazing (U 5.6, SHGC 0.55)
# by EnergyPlus's simple-glazing correlation; a property of the glass, not a fitted number
TAU_GLAZING = ep.simple_glazing_transmittance(0.55)


def fit(rung: str, d1: pd.DataFrame, d2: pd.DataFrame, fixed: dict | None = None) -> dict:
    """Fit one rung on ``d1`` within its bounds (``fixed`` values held); RMSE on ``d1`` and ``d2`` [K] and
    the fitted parameters at a bound."""
    from scipy.optimize import least_squares

    fixed = dict(fixed or {})
    spec = {k: v for k, v in BOUNDS[rung].items() if k not in fixed}
    names = list(spec)
    lo = np.array([spec[k][0] for k in names])
    hi = np.array([spec[k][1] for k in names])
    x0 = np.array([spec[k][2] for k in names])
    drv1, drv2 = drivers(d1), drivers(d2)
    y1 = d1.t_zone_C.to_numpy()

    def res(v):
        return simulate(rung, fixed | dict(zip(names, v)), d1, drv1)[1:] - y1[1:]

    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=np.abs(x0), xtol=1e-8, ftol=1e-10, max_nfev=400)
    theta = fixed | dict(zip(names, sol.x.tolist()))
    rm = [float(np.sqrt(np.mean((simulate(rung, theta, d, drv)[1:] - d.t_zone_C.to_numpy()[1:]) ** 2)))
          for d, drv in ((d1, drv1), (d2, drv2))]
    at = [k for k, v, a, b in zip(names, sol.x, lo, hi) if min(v - a, b - v) <= 1e-3 * (b - a)]
    return {"rung": rung, "id_day": rm[0], "val_day": rm[1], "n_params": len(names), "at_bound": at, "theta": theta,
            "fixed": sorted(fixed)}


def ladder(df: pd.DataFrame | None = None) -> pd.DataFrame:
    """Every rung of :data:`RUNGS` fitted on the identification day and scored on both days."""
    df = ep.load_outputs() if df is None else df
    d1, d2 = ep.day(df, ep.ID_DAY), ep.day(df, ep.VAL_DAY)
    rows = [fit(rung, d1, d2) for rung in RUNGS[:2]]
    for rung in RUNGS[2:]:  # the glazing's transmittance is the glass's (TAU_GLAZING), not fitted, on the oriented rungs
        rows.append(fit(rung, d1, d2, fixed={"tau": TAU_GLAZING} if rung != "envelope_ghi" else None))
    r = ep.compare(df)  # the plant's three-node cabin (openev.physics.cabin), re-identified as gate G06 does
    v, lo, hi = r["reid"]["values"], r["reid"]["lower"], r["reid"]["upper"]
    rows.append({"rung": "plant", "id_day": r["reidentified"]["id_day"], "val_day": r["reidentified"]["val_day"],
                 "n_params": len(v), "at_bound": [k for k in v if min(v[k] - lo[k], hi[k] - v[k]) <= 1e-3 * (hi[k] - lo[k])],
                 "theta": v, "fixed": []})
    return pd.DataFrame(rows)
