"""8-node cabin reference, the reduction to the plant's two-node cabin, and a one-node baseline.

The plant lumps the cabin into an air node (air plus the light layers coupled to it) and a
trim node (interior and shell mass).  The reference resolves the cabin into

    air_front, air_rear, glazing, roof, doors, dashboard, seats, floor

with the physics the two-node model averages away: front/rear stratification with a
blower-driven exchange flow, HVAC supply and fresh air entering mostly at the front,
occupants split by seat row, solar gain deposited surface by surface (most of it on the
dashboard and seats, which have no outside face), long-wave radiation between the interior
surfaces, and shell conduction to ambient resolved per surface.  Its totals (capacities,
convection, envelope conductances, solar split, zone shares) are
:class:`openev.params.ReferenceParams`; their distribution over the nodes is tabled below.

Reduction: the plant's capacities are the reference's sums; its solar split, its two
envelope conductances and its air-to-trim convection are identified by least squares on
the hot-soak and scenario-A pull-down cases (:func:`identify_two_node`) and stored, rounded,
as the defaults of :class:`openev.params.CabinParams` (source ``reduced``).  The scenario-E
pull-down is held out.  A one-node cabin identified the same way is the baseline.

HVAC heat and blower power come from :func:`openev.plant.flows` at the cabin model's air
temperature, so supply saturation is the plant's in every model.  Integration: the
reference's linear network is stepped exactly (matrix exponential) with the HVAC heat held
over each 1 s step; :func:`convergence` halves that hold to show it is converged.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import data, plant, scenarios
from ..params import CabinParams, PlantParams, ReferenceParams
from ..physics import cabin
from ..vocabulary import DISTURBANCES

NODES = ("air_front", "air_rear", "glazing", "roof", "doors", "dashboard", "seats", "floor")
SURFACES = NODES[2:]
N_NODES = len(NODES)

# The reference's totals (capacities, convection, envelope, solar split, zone shares, mixing)
# are :class:`openev.params.ReferenceParams` (``PlantParams.reference``); here is their
# distribution over the nodes (assumed, documented per node).
SURF_C_SHARE = np.array([0.12, 0.12, 0.22, 0.18, 0.22, 0.14])  # thin glass/roof, heavy seats and doors
SURF_H_SHARE = np.array([0.26, 0.13, 0.21, 0.10, 0.17, 0.13])  # ~ surface area x film coefficient
SURF_FRONT = np.array([0.6, 0.5, 0.5, 1.0, 0.5, 0.5])  # share of each surface facing the front zone
ENV_SHARE = np.array([0.45, 0.20, 0.22, 0.0, 0.0, 0.13])  # of the shell conductance (dashboard, seats: no outside face)
SOLAR_SHARE = np.array([0.10, 0.05, 0.10, 0.35, 0.30, 0.10])  # of the solar gain on surfaces (beam on dash/seats)


def air_shares(r: ReferenceParams) -> np.ndarray:
    """Capacity (= volume) shares of the front and rear air zones."""
    return np.array([r.cab_air_front_share, 1.0 - r.cab_air_front_share])


@dataclass(frozen=True)
class CabinReference:
    """Node capacities, conductances and distributions, all in SI."""

    c_J_K: np.ndarray  # [8]
    g_as_W_K: np.ndarray  # [2, 6] air zone -> surface convection
    g_rad_W_K: np.ndarray  # [6, 6] surface <-> surface radiation (symmetric, zero diagonal)
    g_out_W_K: np.ndarray  # [6] surface -> ambient
    ua_direct_W_K: float  # air -> ambient not through a surface (seals, leaks), split by air capacity
    solar_surf: np.ndarray  # [6] fractions of the solar gain on each surface (sum beta_trim)
    solar_air: float  # fraction of the solar gain into the air zones (1 - beta_trim)
    air_share: np.ndarray  # [2] capacity shares of the front and rear air zones
    params: ReferenceParams


def build(r: ReferenceParams | None = None) -> CabinReference:
    """The 8-node reference cabin from the totals ``r`` (HVAC, occupants, infiltration and aperture
    come from the plant's parameters at simulation time: they are boundary conditions, shared
    by every cabin model)."""
    r = r or ReferenceParams()
    share = air_shares(r)
    c = np.r_[share * r.cab_c_air_J_K, SURF_C_SHARE * r.cab_c_surf_J_K]
    h = SURF_H_SHARE * r.cab_h_as_W_K
    g_as = np.stack([h * SURF_FRONT, h * (1.0 - SURF_FRONT)])
    g_rad = r.cab_h_rad_W_K * np.outer(view_weights(), view_weights())
    np.fill_diagonal(g_rad, 0.0)
    return CabinReference(c_J_K=c, g_as_W_K=g_as, g_rad_W_K=g_rad, g_out_W_K=ENV_SHARE * r.cab_ua_shell_W_K,
                          ua_direct_W_K=r.cab_ua_direct_W_K,
                          solar_surf=(1.0 - r.cab_solar_air) * SOLAR_SHARE / SOLAR_SHARE.sum(),
                          solar_air=r.cab_solar_air, air_share=share, params=r)


def view_weights() -> np.ndarray:
    """Radiative view weights of the six surfaces (~ their areas)."""
    return SURF_H_SHARE / SURF_H_SHARE.sum()


def table(ref: CabinReference) -> pd.DataFrame:
    """One row per node: capacity, convection to each air zone, outside conductance, solar share."""
    rows = []
    for i, name in enumerate(NODES):
        row = {"node": name, "c_kJ_K": ref.c_J_K[i] / 1e3}
        if i < 2:
            row.update(g_front_W_K=np.nan, g_rear_W_K=np.nan, g_out_W_K=ref.ua_direct_W_K * ref.air_share[i],
                       solar_pct=100 * ref.solar_air * ref.air_share[i])
        else:
            j = i - 2
            row.update(g_front_W_K=ref.g_as_W_K[0, j], g_rear_W_K=ref.g_as_W_K[1, j],
                       g_out_W_K=ref.g_out_W_K[j], solar_pct=100 * ref.solar_surf[j])
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- simulation
def mean_air(t: np.ndarray, r: ReferenceParams | None = None) -> np.ndarray:
    """Capacity- (= volume-) weighted mean air temperature of the two zones (the cabin reading)."""
    share = air_shares(r or ReferenceParams())
    return share[0] * t[..., 0] + share[1] * t[..., 1]


def _hvac(t_air_K: float, u: np.ndarray, d: np.ndarray, p: PlantParams) -> tuple[float, float, float]:
    """HVAC heat into the cabin, blower power and fresh-air mass flow at return air ``t_air_K``."""
    x = np.array([[0.5, 298.15, 298.15, t_air_K, t_air_K, 420.0]])
    f = plant.flows(x, u[None, :], d[None, :], p)
    return float(f["q_cab_hvac_W"][0]), float(f["p_blow_W"][0]), float(f["m_fresh_kg_s"][0])


def _conductances(u: np.ndarray, ref: CabinReference, p: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """Conductance matrix ``L`` (heat out of node i = (L T)_i) and the ambient conductances ``g_amb``
    under command ``u`` [W/K]."""
    cab = p.cabin
    m_blow = u[1] * p.heat_pump.m_blow_max_kg_s
    m_fresh = u[3] * m_blow + cab.m_inf_kg_s
    r = ref.params
    m_mix = r.cab_m_mix_base_kg_s + r.cab_m_mix_blow * m_blow
    g = np.zeros((N_NODES, N_NODES))  # symmetric node-to-node conductances
    g[:2, 2:] = ref.g_as_W_K
    g[2:, :2] = ref.g_as_W_K.T
    g[2:, 2:] = ref.g_rad_W_K
    g[0, 1] = g[1, 0] = m_mix * cab.cp_air_J_kgK
    supply = np.array([r.cab_supply_front, 1.0 - r.cab_supply_front])
    g_amb = np.r_[supply * m_fresh * cab.cp_air_J_kgK + ref.air_share * ref.ua_direct_W_K, ref.g_out_W_K]
    lap = np.diag(g.sum(axis=1) + g_amb) - g
    return lap, g_amb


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
                   dt_s: float = 1.0, ref: CabinReference | None = None) -> np.ndarray:
    """The reference over ``len(u)`` 1 s intervals of held ``u[k]``, ``d[k]``; returns ``[n+1, 8]`` [K].

    The linear network (conduction, convection, radiation, air exchange) is stepped exactly
    (matrix exponential); the HVAC heat, the only nonlinearity, is held over each sub-step of
    ``dt_s`` (which must divide 1 s), evaluated at the mean air temperature at its start.
    """
    ref = ref or build(p.reference)
    r = ref.params
    cab = p.cabin
    sub = int(round(1.0 / dt_s))
    if sub < 1 or abs(sub * dt_s - 1.0) > 1e-12:
        raise ValueError(f"dt_s must divide 1 s, got {dt_s}")
    u, d = np.asarray(u, float), np.asarray(d, float)
    if u.ndim != 2 or u.shape[0] != d.shape[0]:
        raise ValueError(f"u and d must have one row per second: {u.shape} vs {d.shape}")
    supply = np.r_[r.cab_supply_front, 1.0 - r.cab_supply_front, np.zeros(6)]
    occ = np.r_[r.cab_occ_front, 1.0 - r.cab_occ_front, np.zeros(6)]
    sol = np.r_[ref.air_share * ref.solar_air, ref.solar_surf]
    t = np.r_[np.full(2, t0_air_K), np.full(6, t0_trim_K)]
    out = np.empty((len(u) + 1, N_NODES))
    out[0] = t
    cache: dict[tuple, tuple] = {}
    for k in range(len(u)):
        uk, dk = u[k], d[k]
        key = tuple(uk)
        if key not in cache:
            lap, g_amb = _conductances(uk, ref, p)
            cache[key] = (*_discretise(lap, ref.c_J_K, dt_s), g_amb)
        phi, gam, g_amb = cache[key]
        q_fixed = g_amb * dk[1] + occ * dk[3] * cab.q_occ_W + sol * cab.solar_aperture_m2 * dk[2]
        passive = uk[1] == 0.0  # blower off: no HVAC heat, no blower power
        for _ in range(sub):
            q = q_fixed
            if not passive:
                q_hvac, p_blow, _m = _hvac(float(mean_air(t, r)), uk, dk, p)
                q = q_fixed + supply * (q_hvac + p_blow)
            t = phi @ t + gam @ q
        out[k + 1] = t
    return out


def simulate_two_node(u, d, t0_air_K: float, t0_trim_K: float, p: PlantParams) -> np.ndarray:
    """The plant's two-node cabin channel alone (explicit Euler, 1 s): ``[n+1, 2]`` (air, trim) [K].

    The plant's balances (:func:`openev.physics.cabin.air_heat_W`, :func:`~openev.physics.cabin.trim_heat_W`)
    in scalar arithmetic, so that identification loops are fast; the HVAC heat is the plant's.
    """
    c = p.cabin
    u, d = np.asarray(u, float), np.asarray(d, float)
    out = np.empty((len(u) + 1, 2))
    ta, tt = float(t0_air_K), float(t0_trim_K)
    out[0] = ta, tt
    m_inf, ca, ct = c.m_inf_kg_s, c.c_air_J_K, c.c_trim_J_K
    for k in range(len(u)):
        t_amb, i_sol, n_occ = float(d[k, 1]), float(d[k, 2]), float(d[k, 3])
        if u[k, 1] > 0.0:
            q_hvac, p_blow, m_fresh = _hvac(ta, u[k], d[k], p)
        else:
            q_hvac, p_blow, m_fresh = 0.0, 0.0, m_inf
        q_sol = cabin.solar_gain_W(i_sol, c)
        d_air = cabin.air_heat_W(ta, tt, t_amb, q_hvac, p_blow, cabin.occupant_heat_W(n_occ, c), q_sol,
                                 cabin.air_to_ambient_W_K(m_fresh, c), c.h_at_W_K, c.beta_trim) / ca
        d_trim = cabin.trim_heat_W(ta, tt, t_amb, q_sol, c.ua_trim_W_K, c.h_at_W_K, c.beta_trim) / ct
        ta, tt = ta + d_air, tt + d_trim
        out[k + 1] = ta, tt
    return out


def simulate_one_node(u, d, t0_K: float, p: PlantParams, c_J_K: float, ua_W_K: float) -> np.ndarray:
    """A one-node cabin: one capacity ``c_J_K`` receiving every gain, losing ``ua_W_K`` to ambient [K]."""
    cab = p.cabin
    u, d = np.asarray(u, float), np.asarray(d, float)
    out = np.empty(len(u) + 1)
    t = out[0] = float(t0_K)
    for k in range(len(u)):
        if u[k, 1] > 0.0:
            q_hvac, p_blow, m_fresh = _hvac(t, u[k], d[k], p)
        else:
            q_hvac, p_blow, m_fresh = 0.0, 0.0, cab.m_inf_kg_s
        t_amb, i_sol, n_occ = float(d[k, 1]), float(d[k, 2]), float(d[k, 3])
        # the air balance with all the cabin's capacity on one node: no trim, all the sun on the air
        q = cabin.air_heat_W(t, t, t_amb, q_hvac, p_blow, cabin.occupant_heat_W(n_occ, cab),
                             cabin.solar_gain_W(i_sol, cab), ua_W_K + m_fresh * cab.cp_air_J_kgK, 0.0, 0.0)
        t = t + q / c_J_K
        out[k + 1] = t
    return out


# --------------------------------------------------------------------------- validation cases
PULLDOWN_U = (0.8, 0.9, 0.3, 0.2, 0.15)  # sustained cooling command of the pull-down cases
SOAK = dict(site="golden", month=7, day=20, start_hour=8.0, duration_s=6 * 3600.0)


@dataclass(frozen=True)
class Case:
    key: str
    label: str
    u: np.ndarray  # [n, 5]
    d: np.ndarray  # [n, 4]
    t0_air_K: float
    t0_trim_K: float


def cases(p: PlantParams) -> list[Case]:
    """The hot-soak case (parked, HVAC off, Golden TMY3 summer morning to afternoon, starting at
    ambient) and the pull-down cases of scenarios A and E (soaked start, sustained cooling)."""
    w = data.weather_window(**SOAK)
    n = len(w) - 1
    d = np.column_stack([np.zeros(n), w["t_amb_K"].to_numpy()[:-1], w["i_sol_W_m2"].to_numpy()[:-1], np.zeros(n)])
    t0 = float(w["t_amb_K"].iloc[0])
    out = [Case("soak", "hot soak, parked (Golden, 20 Jul 08-14 h)", np.zeros((n, 5)), d, t0, t0)]
    for key in ("A", "E"):
        sc = scenarios.get(key)
        dist = sc.disturbances(0, p.vehicle)
        dd = dist[list(DISTURBANCES)].to_numpy()[:-1]
        x0 = sc.initial_state(0)
        out.append(Case(f"pulldown_{key}", f"pull-down, scenario {key}", np.tile(PULLDOWN_U, (len(dd), 1)),
                        dd, float(x0[3]), float(x0[4])))
    return out


def _rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def compare(case: Case, p: PlantParams, one_node: dict) -> dict:
    """Cabin-air RMSE of the plant's two-node cabin and of the identified one-node cabin
    (:func:`identify_one_node`) against the 8-node reference [K]."""
    ref = simulate_8node(case.u, case.d, case.t0_air_K, case.t0_trim_K, p)
    two = simulate_two_node(case.u, case.d, case.t0_air_K, case.t0_trim_K, p)
    t0_one = one_node_start(case, p.reference)
    one = simulate_one_node(case.u, case.d, t0_one, p, one_node["c_J_K"], one_node["ua_W_K"])
    t_ref = mean_air(ref, p.reference)
    return {"case": case.key, "label": case.label, "identification": case.key in ID_CASES,
            "duration_h": len(case.u) / 3600.0,
            "rmse_two_node_K": _rmse(two[:, 0], t_ref), "rmse_one_node_K": _rmse(one, t_ref),
            "max_abs_two_node_K": float(np.abs(two[:, 0] - t_ref).max()),
            "front_rear_max_K": float(np.abs(ref[:, 0] - ref[:, 1]).max()),
            "trajectories": {"ref_air": t_ref, "ref": ref, "two_node": two, "one_node": one}}


def convergence(case: Case, p: PlantParams) -> float:
    """Max change of the reference's mean air temperature when the 1 s hold of the HVAC heat is halved [K]."""
    a = simulate_8node(case.u, case.d, case.t0_air_K, case.t0_trim_K, p, dt_s=1.0)
    b = simulate_8node(case.u, case.d, case.t0_air_K, case.t0_trim_K, p, dt_s=0.5)
    return float(np.abs(mean_air(a, p.reference) - mean_air(b, p.reference)).max())


# --------------------------------------------------------------------------- reduction
ID_FIELDS = ("beta_trim", "ua_W_K", "ua_trim_W_K", "h_at_W_K")  # identified; capacities are the reference's sums


ID_CASES = ("soak", "pulldown_A")  # identification cases; pulldown_E is held out


def one_node_start(case: Case, r: ReferenceParams) -> float:
    """Initial temperature of a one-node cabin: the capacity-weighted mean of air and trim."""
    return (r.cab_c_air_J_K * case.t0_air_K + r.cab_c_surf_J_K * case.t0_trim_K) / (r.cab_c_air_J_K + r.cab_c_surf_J_K)


def _cab_with(p: PlantParams, **values) -> PlantParams:
    return dataclasses.replace(p, cabin=dataclasses.replace(p.cabin, **{k: float(v) for k, v in values.items()}))


def identify_two_node(case_list: list[Case], p: PlantParams) -> dict:
    """Reduce the reference to the plant's two-node cabin.

    Capacities are the reference's sums (``C_air``, ``C_surf``); the solar split, the two
    envelope conductances and the air-to-trim convection are identified by least squares on
    ``case_list`` (each case weighted equally, whatever its length) within the parameters'
    physical bounds.  Returns the identified values, their bounds and the fit RMSE per case.
    """
    from scipy.optimize import least_squares

    r = p.reference
    refs = [mean_air(simulate_8node(c.u, c.d, c.t0_air_K, c.t0_trim_K, p), r) for c in case_list]
    meta = {f.name: f.metadata for f in dataclasses.fields(CabinParams)}
    lo = np.array([meta[k]["bounds"][0] for k in ID_FIELDS])
    hi = np.array([meta[k]["bounds"][1] for k in ID_FIELDS])
    base = _cab_with(p, c_air_J_K=r.cab_c_air_J_K, c_trim_J_K=r.cab_c_surf_J_K)

    def per_case(v):
        q = _cab_with(base, **dict(zip(ID_FIELDS, v)))
        return [simulate_two_node(c.u, c.d, c.t0_air_K, c.t0_trim_K, q)[:, 0] - r for c, r in zip(case_list, refs)]

    def res(v):
        return np.concatenate([e / np.sqrt(len(e)) for e in per_case(v)])

    x0 = np.array([1.0 - r.cab_solar_air, r.cab_ua_direct_W_K, r.cab_ua_shell_W_K, r.cab_h_as_W_K])
    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=np.abs(x0), xtol=1e-8, ftol=1e-10)
    return {"values": dict(zip(ID_FIELDS, sol.x.tolist())), "lower": dict(zip(ID_FIELDS, lo.tolist())),
            "upper": dict(zip(ID_FIELDS, hi.tolist())),
            "rmse_K": {c.key: float(np.sqrt(np.mean(e ** 2))) for c, e in zip(case_list, per_case(sol.x))},
            "c_air_J_K": r.cab_c_air_J_K, "c_trim_J_K": r.cab_c_surf_J_K}


def identify_one_node(case_list: list[Case], p: PlantParams) -> dict:
    """The best one-node cabin on the same cases: capacity (between the air's and the whole
    cabin's) and conductance identified the same way - the baseline is given every chance."""
    from scipy.optimize import least_squares

    rp = p.reference
    refs = [mean_air(simulate_8node(c.u, c.d, c.t0_air_K, c.t0_trim_K, p), rp) for c in case_list]

    def res(v):
        errs = []
        for c, r in zip(case_list, refs):
            e = simulate_one_node(c.u, c.d, one_node_start(c, rp), p, c_J_K=v[0], ua_W_K=v[1]) - r
            errs.append(e / np.sqrt(len(e)))
        return np.concatenate(errs)

    lo, hi = np.array([rp.cab_c_air_J_K, 2.0]), np.array([rp.cab_c_air_J_K + rp.cab_c_surf_J_K, 150.0])
    x0 = np.array([0.5 * (lo[0] + hi[0]), rp.cab_ua_direct_W_K + rp.cab_ua_shell_W_K])
    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=x0)
    return {"c_J_K": float(sol.x[0]), "ua_W_K": float(sol.x[1])}
