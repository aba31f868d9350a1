"""The car body as oriented surfaces: one geometry for the plant's exterior and the EnergyPlus model.

A box cabin whose front is a vertical dash panel up to the belt line and above it a windshield
raked from vertical, with side and rear windows (:class:`openev.params.BodyParams`).  Local
coordinates: ``x`` across (0 .. width), ``y`` backwards from the dash (0 .. length), ``z`` up;
the car *faces* ``-y``.  In the EnergyPlus model ``+y`` is north, so that car faces south; a
surface's compass azimuth for a car heading ``h`` (the direction its front faces, clockwise from
north) is its south-facing azimuth plus ``h - 180``.

:func:`vertices` gives the polygons (the IDF generator writes them), :func:`surfaces` the areas
(opaque parents net of their windows), tilts and azimuths, :func:`exterior_areas` the areas that
see sky, ground and outside air, and :func:`solar_gains_W` the sun on the glazing and the body
for a heading (or averaged over headings): the plant's solar disturbances.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba.core import types
from numba.extending import overload

from .. import elementary as em
from ..params import BodyParams
from . import exterior

SOUTH_DEG = 180.0  # the heading of the geometry as built (the car faces -y = south)


@dataclass(frozen=True)
class Surface:
    """One outside surface: ``kind`` Window or opaque, net area, tilt from horizontal, azimuth of a
    south-facing car (clockwise from north), whether the sun reaches it (the floor faces the road)."""

    name: str
    kind: str
    area_m2: float
    tilt_deg: float
    azimuth_deg: float
    sunlit: bool


def _quad(*pts) -> list[tuple[float, float, float]]:
    return [tuple(float(c) for c in p) for p in pts]


def _norm(v) -> float:
    """Euclidean length of a 3-vector, summed in a fixed order (``numpy.linalg.norm`` calls BLAS, whose
    kernel, and so the last bit, depends on the CPU)."""
    return float(np.sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]))


def normal(verts) -> np.ndarray:
    """Unit outward normal of a counter-clockwise polygon (Newell's method)."""
    v = np.array(verts, dtype=float)
    n = np.zeros(3)
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        n += [(a[1] - b[1]) * (a[2] + b[2]), (a[2] - b[2]) * (a[0] + b[0]), (a[0] - b[0]) * (a[1] + b[1])]
    return n / _norm(n)


def polygon_area_m2(verts) -> float:
    """Area of a planar polygon [m2]."""
    v = np.array(verts, dtype=float)
    return float(0.5 * _norm(sum(np.cross(v[i], v[(i + 1) % len(v)]) for i in range(len(v)))))


def rake_run_m(p: BodyParams) -> float:
    """Horizontal run of the windshield from the belt line to the roof [m]."""
    return (p.height_m - p.belt_m) * float(em.tan(em.radians(p.rake_deg)))


def vertices(p: BodyParams) -> dict:
    """Opaque surfaces and windows: name -> (kind, outward direction, vertices, parent)."""
    L, W, H, B = p.length_m, p.width_m, p.height_m, p.belt_m
    R = rake_run_m(p)
    s = {
        "Floor": ("Floor", (0, 0, -1), _quad((W, L, 0), (W, 0, 0), (0, 0, 0), (0, L, 0)), None),
        "Roof": ("Roof", (0, 0, 1), _quad((0, L, H), (0, R, H), (W, R, H), (W, L, H)), None),
        "Dash": ("Wall", (0, -1, 0), _quad((0, 0, B), (0, 0, 0), (W, 0, 0), (W, 0, B)), None),
        "Windshield_Face": ("Wall", (0, -1, 1), _quad((0, R, H), (0, 0, B), (W, 0, B), (W, R, H)), None),
        "Rear": ("Wall", (0, 1, 0), _quad((W, L, H), (W, L, 0), (0, L, 0), (0, L, H)), None),
        "Door_East": ("Wall", (1, 0, 0), _quad((W, R, H), (W, 0, B), (W, 0, 0), (W, L, 0), (W, L, H)), None),
        "Door_West": ("Wall", (-1, 0, 0), _quad((0, L, H), (0, L, 0), (0, 0, 0), (0, 0, B), (0, R, H)), None),
    }

    def on_rake(x, f):  # point on the windshield plane at fraction f of its height above the belt line
        return (x, R * f, B + (H - B) * f)

    def rake_y(z):  # the windshield's run at height z
        return R * max(z - B, 0.0) / (H - B)

    m = p.frame_m
    s["Windshield"] = ("Window", (0, -1, 1), _quad(on_rake(m, 0.9), on_rake(m, 0.1), on_rake(W - m, 0.1),
                                                   on_rake(W - m, 0.9)), "Windshield_Face")
    z0, z1 = p.side_window_bottom_m, p.side_window_top_m
    s["Window_East"] = ("Window", (1, 0, 0), _quad((W, rake_y(z1) + m, z1), (W, rake_y(z0) + m, z0),
                                                  (W, L - 2 * m, z0), (W, L - 2 * m, z1)), "Door_East")
    s["Window_West"] = ("Window", (-1, 0, 0), _quad((0, L - 2 * m, z1), (0, L - 2 * m, z0), (0, rake_y(z0) + m, z0),
                                                   (0, rake_y(z1) + m, z1)), "Door_West")
    s["Window_Rear"] = ("Window", (0, 1, 0), _quad((W - 1.5 * m, L, z1), (W - 1.5 * m, L, z0), (1.5 * m, L, z0),
                                                  (1.5 * m, L, z1)), "Rear")
    for name, (_, out, verts, _) in s.items():
        if np.dot(normal(verts), out) <= 0:
            raise AssertionError(f"surface {name} is wound inwards")
    return s


@lru_cache(maxsize=16)
def surfaces(p: BodyParams) -> tuple[Surface, ...]:
    """The outside surfaces of a south-facing car, opaque parents net of their windows."""
    geo = vertices(p)
    win_area: dict[str, float] = {}
    raw = []
    for name, (kind, _, verts, parent) in geo.items():
        n = normal(verts)
        area = polygon_area_m2(verts)
        if kind == "Window":
            win_area[parent] = win_area.get(parent, 0.0) + area
        tilt = float(em.degrees(em.arccos(np.clip(n[2], -1.0, 1.0))))
        az = float(em.degrees(em.arctan2(n[0], n[1])) % 360.0)
        raw.append(Surface(name, "Window" if kind == "Window" else "opaque", area, tilt, az, kind != "Floor"))
    return tuple(Surface(s.name, s.kind, s.area_m2 - win_area.get(s.name, 0.0), s.tilt_deg, s.azimuth_deg, s.sunlit)
                 for s in raw)


@lru_cache(maxsize=64)
def exterior_areas(p: BodyParams, names: tuple[str, ...] | None = None) -> dict[str, float]:
    """Areas of the envelope (or of the surfaces ``names``) [m2]: ``a_ext`` in contact with outside
    air, ``a_sky`` the long-wave equivalent area that sees the sky and ``a_gnd`` the ground and the
    air (both at the dry-bulb).

    EnergyPlus splits a surface's sky-facing view ``F = (1 + cos tilt)/2`` between sky and air by
    ``sqrt(F)`` (eplus_eng), so the sky sees ``A F sqrt(F)`` and ground and air the rest.
    """
    a_ext = a_sky = 0.0
    for s in surfaces(p):
        if names is not None and s.name not in names:
            continue
        f_sky = float(exterior.sky_view(s.tilt_deg))
        a_ext += s.area_m2
        a_sky += s.area_m2 * f_sky * np.sqrt(f_sky)
    return {"a_ext_m2": float(a_ext), "a_sky_m2": float(a_sky), "a_gnd_m2": float(a_ext - a_sky)}


def envelope_areas(p: BodyParams) -> tuple[float, float, float]:
    """``(a_ext, a_sky, a_gnd)`` of the whole envelope [m2] (:func:`exterior_areas`); in compiled code
    they are fields of the parameter record (:func:`openev.physics.kernel.compiled_params`)."""
    a = exterior_areas(p)
    return a["a_ext_m2"], a["a_sky_m2"], a["a_gnd_m2"]


@overload(envelope_areas)
def _envelope_areas(p):
    if isinstance(p, types.Record):
        return lambda p: (p.a_ext_m2, p.a_sky_m2, p.a_gnd_m2)
    return None


def solar_gains_W(sun_zenith_deg, sun_azimuth_deg, dni_W_m2, ghi_W_m2, dhi_W_m2, p: BodyParams,
                  tau_normal: float, headings_deg=(SOUTH_DEG,), dni_extra_W_m2=None, airmass=None):
    """Sun on the car, averaged over ``headings_deg`` [W]: what the glazing transmits and what
    reaches the opaque body (before its absorptance).

    Parameters
    ----------
    sun_zenith_deg, sun_azimuth_deg, dni_W_m2, ghi_W_m2, dhi_W_m2 : array_like, shape (n,)
        Sun position and the weather file's irradiance components.
    p : BodyParams
    tau_normal : float
        Normal-incidence solar transmittance of the glazing.
    headings_deg : sequence of float
        Directions the car's front faces (clockwise from north); the result is their mean.
    dni_extra_W_m2, airmass : array_like, optional
        For Perez's sky diffuse (as EnergyPlus); isotropic without them.

    Returns
    -------
    q_glaz_W, q_body_W : numpy.ndarray, shape (n,)
        Transmitted solar power (beam at its incidence angle, diffuse at the equivalent diffuse
        angle) and irradiance times area on the sunlit opaque surfaces.
    """
    zen = np.asarray(sun_zenith_deg, dtype=float)
    q_glaz = np.zeros(zen.shape)
    q_body = np.zeros(zen.shape)
    k_diff = float(exterior.glazing_transmittance(exterior.DIFFUSE_AOI_DEG, tau_normal))
    surf = [s for s in surfaces(p) if s.sunlit]
    for h in headings_deg:
        for s in surf:
            az = (s.azimuth_deg + float(h) - SOUTH_DEG) % 360.0
            poa = exterior.plane_of_array_W_m2(s.tilt_deg, az, zen, sun_azimuth_deg, dni_W_m2, ghi_W_m2, dhi_W_m2,
                                               dni_extra_W_m2=dni_extra_W_m2, airmass=airmass)
            if s.kind == "Window":
                k_beam = exterior.glazing_transmittance(poa["aoi"], tau_normal)
                q_glaz += s.area_m2 * (poa["beam"] * k_beam + (poa["sky"] + poa["ground"]) * k_diff)
            else:
                q_body += s.area_m2 * (poa["beam"] + poa["sky"] + poa["ground"])
    n = len(headings_deg)
    return q_glaz / n, q_body / n
