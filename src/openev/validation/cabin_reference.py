"""8-node cabin reference, the reduction to the plant's three-node cabin, and a one-node baseline.

The plant lumps the cabin into an air node (air plus the light layers coupled to it), an
interior node (trim and internal mass) and an outer envelope (shell and glazing).  The
reference resolves the cabin into

    air_front, air_rear, glazing, roof, doors, dashboard, seats, floor

with the physics the three-node model averages away: front/rear stratification with a
blower-driven exchange flow, HVAC supply and fresh air entering mostly at the front,
occupants split by seat row, transmitted sun deposited surface by surface (most of it on the
dashboard and seats, which have no outside face), long-wave radiation between the interior
surfaces, and the exterior resolved per outside surface: each of glazing, roof, doors and
floor has its own outside area, its own views of sky and ground (:mod:`openev.physics.body`'s
surfaces, grouped by :data:`OUTSIDE`), the outside convection and grey long-wave exchange of
:func:`openev.physics.cabin.exterior_heat_W`, and its share of the sun the opaque body absorbs.
Its totals (capacities, convection, solar split, zone shares) are
:class:`openev.params.ReferenceParams`; their distribution over the nodes is tabled below.

Reduction: the plant's capacities are the reference's sums (air; dashboard and seats;
glazing, roof, doors and floor); its solar split, its two inside convections, the interior-envelope
long-wave exchange and its forced outside convection are identified by least squares on the hot-soak and scenario-A pull-down
cases (:func:`identify_plant_cabin`) and stored, rounded, as the defaults of
:class:`openev.params.CabinParams` (source ``reduced``).  The scenario-E pull-down is held
out.  A one-node cabin identified the same way is the baseline.

HVAC heat and blower power come from :func:`openev.plant.flows` at the cabin model's air
temperature, so supply saturation is the plant's in every model.  Integration: the
reference's linear network (conduction, convection, radiation, air exchange) is stepped
exactly (matrix exponential); the HVAC heat and the exterior's nonlinear convection and
radiation are held over each sub-step of 1 s; :func:`convergence` halves that hold to show it
is converged.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import plant, scenarios
from ..params import BodyParams, CabinParams, PlantParams, ReferenceParams
from ..physics import body, cabin, exterior, moisture
from ..vocabulary import DISTURBANCES, STATES

NODES = ("air_front", "air_rear", "glazing", "roof", "doors", "dashboard", "seats", "floor")
SURFACES = NODES[2:]
N_NODES = len(NODES)
INTERIOR = ("dashboard", "seats")  # no outside face: the plant's interior node
ENVELOPE = ("glazing", "roof", "doors", "floor")  # the outside-facing surfaces: the plant's envelope node

# The reference's totals (capacities, convection, solar split, zone shares, mixing) are
# :class:`openev.params.ReferenceParams` (``PlantParams.reference``); here is their
# distribution over the nodes (assumed, documented per node).
SURF_C_SHARE = np.array([0.12, 0.12, 0.22, 0.18, 0.22, 0.14])  # thin glass/roof, heavy seats and doors
SURF_H_SHARE = np.array([0.26, 0.13, 0.21, 0.10, 0.17, 0.13])  # ~ surface area x film coefficient
SURF_FRONT = np.array([0.6, 0.5, 0.5, 1.0, 0.5, 0.5])  # share of each surface facing the front zone
SOLAR_SHARE = np.array([0.10, 0.05, 0.10, 0.35, 0.30, 0.10])  # of the transmitted sun on surfaces (beam on dash/seats)
# the body's outside surfaces (openev.physics.body) behind each reference surface
OUTSIDE = {"glazing": ("Windshield", "Window_East", "Window_West", "Window_Rear"), "roof": ("Roof",),
           "doors": ("Dash", "Windshield_Face", "Rear", "Door_East", "Door_West"), "floor": ("Floor",)}


def air_shares(r: ReferenceParams) -> np.ndarray:
    """Capacity (= volume) shares of the front and rear air zones."""
    return np.array([r.cab_air_front_share, 1.0 - r.cab_air_front_share])


@dataclass(frozen=True)
class CabinReference:
    """Node capacities, conductances, outside areas and distributions, all in SI."""

    c_J_K: np.ndarray  # [8]
    g_as_W_K: np.ndarray  # [2, 6] air zone -> surface convection
    g_rad_W_K: np.ndarray  # [6, 6] surface <-> surface radiation (symmetric, zero diagonal)
    a_ext_m2: np.ndarray  # [6] outside area of each surface (zero: no outside face)
    a_sky_m2: np.ndarray  # [6] its long-wave area that sees the sky
    a_gnd_m2: np.ndarray  # [6] ... the ground and the outside air
    body_sun: np.ndarray  # [6] shares of the sun the opaque body absorbs (sum 1)
    ua_direct_W_K: float  # air -> ambient not through a surface (seals, leaks), split by air capacity
    solar_surf: np.ndarray  # [6] fractions of the transmitted sun on each surface (sum 1 - solar_air)
    solar_air: float  # fraction of the transmitted sun into the air zones
    air_share: np.ndarray  # [2] capacity shares of the front and rear air zones
    params: ReferenceParams
    body: BodyParams


def outside_areas(bp: BodyParams) -> dict[str, np.ndarray]:
    """Per reference surface: outside area, sky- and ground-seeing long-wave areas [m2], and its share of
    the sun the opaque body absorbs, in proportion to its sunlit opaque area times its sky view (assumed:
    the roof, facing the sky, takes the largest share; the floor faces the road)."""
    out = {k: np.zeros(len(SURFACES)) for k in ("a_ext_m2", "a_sky_m2", "a_gnd_m2", "body_sun")}
    by_name = {s.name: s for s in body.surfaces(bp)}
    for j, name in enumerate(SURFACES):
        names = OUTSIDE.get(name, ())
        if names:
            a = body.exterior_areas(bp, names)
            for k in ("a_ext_m2", "a_sky_m2", "a_gnd_m2"):
                out[k][j] = a[k]
        out["body_sun"][j] = sum(by_name[n].area_m2 * float(exterior.sky_view(by_name[n].tilt_deg)) for n in names
                                 if by_name[n].sunlit and by_name[n].kind == "opaque")
    out["body_sun"] /= out["body_sun"].sum()
    return out


def build(r: ReferenceParams | None = None, bp: BodyParams | None = None) -> CabinReference:
    """The 8-node reference cabin from the totals ``r`` and the body ``bp`` (HVAC, occupants and
    infiltration come from the plant's parameters at simulation time: they are boundary
    conditions, shared by every cabin model)."""
    r, bp = r or ReferenceParams(), bp or BodyParams()
    share = air_shares(r)
    c = np.r_[share * r.cab_c_air_J_K, SURF_C_SHARE * r.cab_c_surf_J_K]
    h = SURF_H_SHARE * r.cab_h_as_W_K
    g_as = np.stack([h * SURF_FRONT, h * (1.0 - SURF_FRONT)])
    g_rad = r.cab_h_rad_W_K * np.outer(view_weights(), view_weights())
    np.fill_diagonal(g_rad, 0.0)
    o = outside_areas(bp)
    return CabinReference(c_J_K=c, g_as_W_K=g_as, g_rad_W_K=g_rad, a_ext_m2=o["a_ext_m2"], a_sky_m2=o["a_sky_m2"],
                          a_gnd_m2=o["a_gnd_m2"], body_sun=o["body_sun"], ua_direct_W_K=r.cab_ua_direct_W_K,
                          solar_surf=(1.0 - r.cab_solar_air) * SOLAR_SHARE / SOLAR_SHARE.sum(),
                          solar_air=r.cab_solar_air, air_share=share, params=r, body=bp)


def capacities(r: ReferenceParams) -> dict[str, float]:
    """The plant's three capacities as the reference's sums [J/K]."""
    ref = build(r)
    pick = lambda names: float(sum(ref.c_J_K[NODES.index(n)] for n in names))  # noqa: E731
    return {"c_air_J_K": r.cab_c_air_J_K, "c_trim_J_K": pick(INTERIOR), "c_env_J_K": pick(ENVELOPE)}


def view_weights() -> np.ndarray:
    """Radiative view weights of the six surfaces (~ their areas)."""
    return SURF_H_SHARE / SURF_H_SHARE.sum()


def table(ref: CabinReference) -> pd.DataFrame:
    """One row per node: capacity, convection to each air zone, outside area, shares of the sun."""
    rows = []
    for i, name in enumerate(NODES):
        row = {"node": name, "c_kJ_K": ref.c_J_K[i] / 1e3}
        if i < 2:
            row.update(g_front_W_K=np.nan, g_rear_W_K=np.nan, a_ext_m2=0.0,
                       solar_pct=100 * ref.solar_air * ref.air_share[i], body_sun_pct=0.0)
        else:
            j = i - 2
            row.update(g_front_W_K=ref.g_as_W_K[0, j], g_rear_W_K=ref.g_as_W_K[1, j],
                       a_ext_m2=ref.a_ext_m2[j], solar_pct=100 * ref.solar_surf[j], body_sun_pct=100 * ref.body_sun[j])
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- simulation
def mean_air(t: np.ndarray, r: ReferenceParams | None = None) -> np.ndarray:
    """Capacity- (= volume-) weighted mean air temperature of the two zones (the cabin reading)."""
    share = air_shares(r or ReferenceParams())
    return share[0] * t[..., 0] + share[1] * t[..., 1]


def _hvac(t_air_K: float, w: float, u: np.ndarray, d: np.ndarray, p: PlantParams) -> tuple[float, float, float, float]:
    """Sensible HVAC heat into the cabin, blower power, fresh-air mass flow and the rate of change of the
    cabin air's humidity ratio (one well-mixed volume, the plant's water balance) at return air
    ``t_air_K`` and humidity ratio ``w``."""
    x = np.array([[0.5, 298.15, 298.15, t_air_K, t_air_K, 420.0, t_air_K, w]])
    f = plant.flows(x, u[None, :], d[None, :], p)
    dw = moisture.moisture_rate_kg_s(w, d[DISTURBANCES.index("w_amb")], f["w_sup"][0], f["m_blow_kg_s"][0],
                                     p.cabin.m_inf_kg_s, f["water_gen_kg_s"][0]) / cabin.dry_air_kg(p.cabin)
    return float(f["q_cab_hvac_W"][0]), float(f["p_blow_W"][0]), float(f["m_fresh_kg_s"][0]), float(dw)


def _passive_water(w: float, d: np.ndarray, p: PlantParams) -> float:
    """Rate of change of the humidity ratio with the blower off: occupants and infiltration."""
    return float(moisture.moisture_rate_kg_s(w, d[DISTURBANCES.index("w_amb")], w, 0.0, p.cabin.m_inf_kg_s,
                                             d[DISTURBANCES.index("n_occ")] * p.air.water_gen_kg_s)
                 / cabin.dry_air_kg(p.cabin))


def _conductances(u: np.ndarray, ref: CabinReference, p: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """Conductance matrix ``L`` (heat out of node i = (L T)_i) and the linear ambient conductances
    ``g_amb`` (outside air into the zones, leaks) under command ``u`` [W/K]."""
    cab = p.cabin
    m_blow = u[1] * p.heat_pump.m_blow_max_kg_s
    m_fresh = cabin.outside_air_kg_s(u[3], m_blow, cab)
    r = ref.params
    m_mix = r.cab_m_mix_base_kg_s + r.cab_m_mix_blow * m_blow
    g = np.zeros((N_NODES, N_NODES))  # symmetric node-to-node conductances
    g[:2, 2:] = ref.g_as_W_K
    g[2:, :2] = ref.g_as_W_K.T
    g[2:, 2:] = ref.g_rad_W_K
    g[0, 1] = g[1, 0] = m_mix * cab.cp_air_J_kgK
    supply = np.array([r.cab_supply_front, 1.0 - r.cab_supply_front])
    g_amb = np.r_[supply * cabin.air_to_ambient_W_K(m_fresh, cab) + ref.air_share * ref.ua_direct_W_K, np.zeros(6)]
    lap = np.diag(g.sum(axis=1) + g_amb) - g
    return lap, g_amb


def exterior_W(t_surf_K: np.ndarray, d: np.ndarray, ref: CabinReference) -> np.ndarray:
    """Heat the outside gives each of the six surfaces [W] at disturbance row ``d``
    (:func:`openev.physics.cabin.exterior_heat_W` on each surface's own areas)."""
    i = {k: DISTURBANCES.index(k) for k in ("t_amb_K", "t_sky_K", "v_air_m_s")}
    return cabin.exterior_heat_W(t_surf_K, d[i["t_amb_K"]], d[i["t_sky_K"]], d[i["v_air_m_s"]], ref.a_ext_m2,
                                 ref.a_sky_m2, ref.a_gnd_m2, ref.params.cab_h_forced_W_m2K_per_m_s, ref.body)


def _discretise(lap: np.ndarray, c: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold step of ``C dT/dt = -L T + q``: ``T+ = Phi T + Gam q``."""
    from scipy.linalg import expm

    n = len(c)
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -lap / c[:, None]
    m[:n, n:] = np.diag(1.0 / c)
    e = expm(m * h)
    return e[:n, :n], e[:n, n:]


def simulate_8node(u: np.ndarray, d: np.ndarray, t0_air_K: float, t0_trim_K: float, p: PlantParams,
                   dt_s: float = 1.0, ref: CabinReference | None = None, t0_env_K: float | None = None,
                   w0: float | None = None, water: bool = False):
    """The reference over ``len(u)`` 1 s intervals of held ``u[k]``, ``d[k]``; returns ``[n+1, 8]`` [K]
    (and, with ``water``, the cabin air's humidity ratio ``[n+1]``, from ``w0``, default the outside air's).

    Starts with the air at ``t0_air_K``, dashboard and seats at ``t0_trim_K`` and the outside-facing
    surfaces at ``t0_env_K`` (default: ``t0_trim_K``).  The linear network is stepped exactly (matrix
    exponential); the HVAC heat and the exterior are held over each sub-step of ``dt_s`` (which must
    divide 1 s), evaluated at the temperatures at its start.
    """
    ref = ref or build(p.reference, p.body)
    r = ref.params
    cab = p.cabin
    sub = int(round(1.0 / dt_s))
    if sub < 1 or abs(sub * dt_s - 1.0) > 1e-12:
        raise ValueError(f"dt_s must divide 1 s, got {dt_s}")
    u, d = np.asarray(u, float), np.asarray(d, float)
    if u.ndim != 2 or d.ndim != 2 or u.shape[0] != d.shape[0] or d.shape[1] != len(DISTURBANCES):
        raise ValueError(f"u and d must have one row per second and d {len(DISTURBANCES)} columns "
                         f"({', '.join(DISTURBANCES)}): {u.shape} vs {d.shape}")
    i_amb, i_occ, i_tr, i_body = (DISTURBANCES.index(k) for k in ("t_amb_K", "n_occ", "q_glaz_W", "q_body_W"))
    supply = np.r_[r.cab_supply_front, 1.0 - r.cab_supply_front, np.zeros(6)]
    occ = np.r_[r.cab_occ_front, 1.0 - r.cab_occ_front, np.zeros(6)]
    sol = np.r_[ref.air_share * ref.solar_air, ref.solar_surf]
    sun_body = np.r_[0.0, 0.0, ref.body_sun]
    t0_env_K = t0_trim_K if t0_env_K is None else t0_env_K
    t = np.array([t0_air_K if n.startswith("air") else t0_trim_K if n in INTERIOR else t0_env_K for n in NODES],
                 dtype=float)
    out = np.empty((len(u) + 1, N_NODES))
    out[0] = t
    i_w = DISTURBANCES.index("w_amb")
    w = float(d[0, i_w]) if w0 is None else float(w0)
    ws = np.empty(len(u) + 1)
    ws[0] = w
    cache: dict[tuple, tuple] = {}
    q_ext = np.zeros(N_NODES)
    for k in range(len(u)):
        uk, dk = u[k], d[k]
        key = tuple(uk)
        if key not in cache:
            lap, g_amb = _conductances(uk, ref, p)
            cache[key] = (*_discretise(lap, ref.c_J_K, dt_s), g_amb)
        phi, gam, g_amb = cache[key]
        q_fixed = (g_amb * dk[i_amb] + occ * cabin.occupant_heat_W(dk[i_occ], cab) + sol * dk[i_tr]
                   + sun_body * cabin.body_absorbed_W(dk[i_body], ref.body))
        passive = uk[1] == 0.0  # blower off: no HVAC heat, no blower power
        for _ in range(sub):
            q_ext[2:] = exterior_W(t[2:], dk, ref)
            q = q_fixed + q_ext
            if not passive:
                q_hvac, p_blow, _m, dw = _hvac(float(mean_air(t, r)), w, uk, dk, p)
                q = q + supply * (q_hvac + p_blow)
            else:
                dw = _passive_water(w, dk, p)
            t = phi @ t + gam @ q
            w = w + dt_s * dw
        out[k + 1] = t
        ws[k + 1] = w
    return (out, ws) if water else out


def simulate_plant_cabin(u, d, t0_air_K: float, t0_trim_K: float, t0_env_K: float, p: PlantParams,
                         w0: float | None = None) -> np.ndarray:
    """The plant's three-node cabin channel alone (explicit Euler, 1 s): ``[n+1, 3]`` (air, interior,
    envelope) [K].

    The plant's balances (:mod:`openev.physics.cabin`) in scalar arithmetic, so that identification
    loops are fast; the HVAC heat is the plant's.
    """
    c, bp = p.cabin, p.body
    u, d = np.asarray(u, float), np.asarray(d, float)
    out = np.empty((len(u) + 1, 3))
    ta, tt, te = float(t0_air_K), float(t0_trim_K), float(t0_env_K)
    w = float(d[0, DISTURBANCES.index("w_amb")]) if w0 is None else float(w0)
    out[0] = ta, tt, te
    ca, ct, ce = c.c_air_J_K, c.c_trim_J_K, c.c_env_J_K
    for k in range(len(u)):
        _, t_amb, _, n_occ, t_sky, q_tr, q_body, v_air = (float(v) for v in d[k][:8])
        if u[k, 1] > 0.0:
            q_hvac, p_blow, m_fresh, dw = _hvac(ta, w, u[k], d[k], p)
        else:
            q_hvac, p_blow, m_fresh, dw = 0.0, 0.0, c.m_inf_kg_s, _passive_water(w, d[k], p)
        w += dw
        q_ext = cabin.envelope_exterior_W(te, t_amb, t_sky, v_air, c, bp)
        d_air = cabin.air_heat_W(ta, tt, te, t_amb, q_hvac, p_blow, cabin.occupant_heat_W(n_occ, c), q_tr,
                                 cabin.air_to_ambient_W_K(m_fresh, c), c) / ca
        d_trim = cabin.trim_heat_W(ta, tt, te, q_tr, c) / ct
        d_env = cabin.envelope_heat_W(ta, tt, te, cabin.body_absorbed_W(q_body, bp), q_ext, c) / ce
        ta, tt, te = ta + d_air, tt + d_trim, te + d_env
        out[k + 1] = ta, tt, te
    return out


def simulate_one_node(u, d, t0_K: float, p: PlantParams, c_J_K: float, ua_W_K: float, f_body: float,
                      w0: float | None = None) -> np.ndarray:
    """A one-node cabin: one capacity ``c_J_K`` receiving the transmitted sun, the share ``f_body`` of
    what the body absorbs and every inside gain, losing ``ua_W_K`` to ambient [K]."""
    cab = dataclasses.replace(p.cabin, beta_trim=0.0)
    u, d = np.asarray(u, float), np.asarray(d, float)
    out = np.empty(len(u) + 1)
    t = out[0] = float(t0_K)
    w = float(d[0, DISTURBANCES.index("w_amb")]) if w0 is None else float(w0)
    for k in range(len(u)):
        if u[k, 1] > 0.0:
            q_hvac, p_blow, m_fresh, dw = _hvac(t, w, u[k], d[k], p)
        else:
            q_hvac, p_blow, m_fresh, dw = 0.0, 0.0, cab.m_inf_kg_s, _passive_water(w, d[k], p)
        w += dw
        _, t_amb, _, n_occ, _, q_tr, q_body, _ = (float(v) for v in d[k][:8])
        q_sun = q_tr + f_body * cabin.body_absorbed_W(q_body, p.body)
        # the air balance with all the cabin's capacity on one node: interior and envelope at its temperature
        q = cabin.air_heat_W(t, t, t, t_amb, q_hvac, p_blow, cabin.occupant_heat_W(n_occ, cab), q_sun,
                             ua_W_K + cabin.air_to_ambient_W_K(m_fresh, cab), cab)
        t = t + q / c_J_K
        out[k + 1] = t
    return out


# --------------------------------------------------------------------------- validation cases
PULLDOWN_U = (0.8, 0.9, 0.3, 0.2, 0.15)  # sustained cooling command of the pull-down cases
SOAK = scenarios.TMYWeather(site="golden", month=7, day=20, start_hour=8.0)
SOAK_S = 6 * 3600  # 08-14 h


@dataclass(frozen=True)
class Case:
    key: str
    label: str
    u: np.ndarray  # [n, 5]
    d: np.ndarray  # [n, len(DISTURBANCES)]
    t0_air_K: float
    t0_trim_K: float
    t0_env_K: float
    w0: float | None = None  # the cabin air's humidity ratio at the start (None: the outside air's)


def cases(p: PlantParams) -> list[Case]:
    """The hot-soak case (parked, HVAC off, Golden TMY3 summer morning to afternoon, heading-averaged,
    starting at ambient) and the pull-down cases of scenarios A and E (the files' own trips, seed 0: soaked
    start, sustained cooling)."""
    ext = scenarios.exterior_base(SOAK, SOAK_S + 1, None, p.body)
    w_amb, p_amb = scenarios.ambient_humidity(SOAK, SOAK_S + 1)
    cols = {"p_trac_W": 0.0, "n_occ": 0.0, "v_air_m_s": ext["wind_m_s"], "w_amb": w_amb, "p_amb_Pa": p_amb} | {
        k: ext[k] for k in ("t_amb_K", "i_sol_W_m2", "t_sky_K", "q_glaz_W", "q_body_W")}
    d = np.column_stack([np.broadcast_to(cols[k], (SOAK_S + 1,)) for k in DISTURBANCES])[:-1]
    t0 = float(ext["t_amb_K"][0])
    out = [Case("soak", "hot soak, parked (Golden, 20 Jul 08-14 h)", np.zeros((SOAK_S, 5)), d, t0, t0, t0)]
    ix = {k: STATES.index(k) for k in ("t_air_K", "t_trim_K", "t_env_K")}
    for key in ("A", "E"):
        # the scenario file's own trip, not a family's draw: the reduction's cases are fixed, whatever trip a
        # seed of the family drives (the plant's cabin parameters are identified on these)
        sc = dataclasses.replace(scenarios.get(key), family=None)
        dd = sc.disturbances(0, p.vehicle, p.body)[list(DISTURBANCES)].to_numpy()[:-1]
        x0 = sc.initial_state(0)
        out.append(Case(f"pulldown_{key}", f"pull-down, scenario {key}", np.tile(PULLDOWN_U, (len(dd), 1)),
                        dd, float(x0[ix["t_air_K"]]), float(x0[ix["t_trim_K"]]), float(x0[ix["t_env_K"]]),
                        float(x0[STATES.index("w_cab")])))
    return out


def _rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def _reference(case: Case, p: PlantParams, dt_s: float = 1.0) -> np.ndarray:
    return simulate_8node(case.u, case.d, case.t0_air_K, case.t0_trim_K, p, dt_s=dt_s, t0_env_K=case.t0_env_K,
                          w0=case.w0)


def compare(case: Case, p: PlantParams, one_node: dict) -> dict:
    """Cabin-air RMSE of the plant's three-node cabin and of the identified one-node cabin
    (:func:`identify_one_node`) against the 8-node reference [K]."""
    ref = _reference(case, p)
    three = simulate_plant_cabin(case.u, case.d, case.t0_air_K, case.t0_trim_K, case.t0_env_K, p, w0=case.w0)
    one = simulate_one_node(case.u, case.d, one_node_start(case, p.reference), p, one_node["c_J_K"],
                            one_node["ua_W_K"], one_node["f_body"], w0=case.w0)
    t_ref = mean_air(ref, p.reference)
    return {"case": case.key, "label": case.label, "identification": case.key in ID_CASES,
            "duration_h": len(case.u) / 3600.0,
            "rmse_plant_K": _rmse(three[:, 0], t_ref), "rmse_one_node_K": _rmse(one, t_ref),
            "max_abs_plant_K": float(np.abs(three[:, 0] - t_ref).max()),
            "front_rear_max_K": float(np.abs(ref[:, 0] - ref[:, 1]).max()),
            "trajectories": {"ref_air": t_ref, "ref": ref, "plant": three, "one_node": one}}


def convergence(case: Case, p: PlantParams) -> float:
    """Max change of the reference's mean air temperature when the 1 s hold of the HVAC heat and the
    exterior is halved [K]."""
    a, b = _reference(case, p, 1.0), _reference(case, p, 0.5)
    return float(np.abs(mean_air(a, p.reference) - mean_air(b, p.reference)).max())


# --------------------------------------------------------------------------- reduction
# identified; the capacities are the reference's sums
ID_FIELDS = ("beta_trim", "h_at_W_K", "h_ae_W_K", "h_ie_W_K", "h_forced_W_m2K_per_m_s")


ID_CASES = ("soak", "pulldown_A")  # identification cases; pulldown_E is held out


def one_node_start(case: Case, r: ReferenceParams) -> float:
    """Initial temperature of a one-node cabin: the capacity-weighted mean of air, interior and envelope."""
    c = capacities(r)
    w = np.array([c["c_air_J_K"], c["c_trim_J_K"], c["c_env_J_K"]])
    return float(w @ [case.t0_air_K, case.t0_trim_K, case.t0_env_K] / w.sum())


def _cab_with(p: PlantParams, **values) -> PlantParams:
    return dataclasses.replace(p, cabin=dataclasses.replace(p.cabin, **{k: float(v) for k, v in values.items()}))


def identify_plant_cabin(case_list: list[Case], p: PlantParams) -> dict:
    """Reduce the reference to the plant's three-node cabin.

    Capacities are the reference's sums (:func:`capacities`); the solar split, the air's convection
    to interior and envelope and the forced outside convection (:data:`ID_FIELDS`) are identified
    by least squares on ``case_list`` (each case weighted equally, whatever its length) within the
    parameters' physical bounds.  Returns the identified values, their bounds and the fit RMSE per case.
    """
    from scipy.optimize import least_squares

    r = p.reference
    refs = [mean_air(_reference(c, p), r) for c in case_list]
    meta = {f.name: f.metadata for f in dataclasses.fields(CabinParams)}
    lo = np.array([meta[k]["bounds"][0] for k in ID_FIELDS])
    hi = np.array([meta[k]["bounds"][1] for k in ID_FIELDS])
    caps = capacities(r)
    base = _cab_with(p, **caps)

    def per_case(v):
        q = _cab_with(base, **dict(zip(ID_FIELDS, v)))
        return [simulate_plant_cabin(c.u, c.d, c.t0_air_K, c.t0_trim_K, c.t0_env_K, q, w0=c.w0)[:, 0] - y
                for c, y in zip(case_list, refs)]

    def res(v):
        return np.concatenate([e / np.sqrt(len(e)) for e in per_case(v)])

    x0 = np.clip([getattr(p.cabin, k) for k in ID_FIELDS], lo, hi)
    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=np.abs(x0), xtol=1e-8, ftol=1e-10)
    return {"values": dict(zip(ID_FIELDS, sol.x.tolist())), "lower": dict(zip(ID_FIELDS, lo.tolist())),
            "upper": dict(zip(ID_FIELDS, hi.tolist())),
            "rmse_K": {c.key: float(np.sqrt(np.mean(e ** 2))) for c, e in zip(case_list, per_case(sol.x))}} | caps


def identify_one_node(case_list: list[Case], p: PlantParams) -> dict:
    """The best one-node cabin on the same cases: capacity (between the air's and the whole
    cabin's), conductance and the share of the body's absorbed sun it receives, identified the same
    way - the baseline is given every chance."""
    from scipy.optimize import least_squares

    rp = p.reference
    refs = [mean_air(_reference(c, p), rp) for c in case_list]
    c_all = sum(capacities(rp).values())

    def res(v):
        errs = []
        for c, y in zip(case_list, refs):
            e = simulate_one_node(c.u, c.d, one_node_start(c, rp), p, c_J_K=v[0], ua_W_K=v[1], f_body=v[2], w0=c.w0) - y
            errs.append(e / np.sqrt(len(e)))
        return np.concatenate(errs)

    lo, hi = np.array([rp.cab_c_air_J_K, 2.0, 0.0]), np.array([c_all, 300.0, 1.0])
    x0 = np.array([0.5 * (lo[0] + hi[0]), 60.0, 0.3])
    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=np.array([x0[0], x0[1], 1.0]))
    return {"c_J_K": float(sol.x[0]), "ua_W_K": float(sol.x[1]), "f_body": float(sol.x[2])}
