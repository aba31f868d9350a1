"""The coupled plant: battery, heat pump with capacity split, three-node cabin, CO2 and humidity.

The state, input and disturbance vectors are those of :mod:`openev.vocabulary`::

    state        x = [soc, t_core_K, t_surf_K, t_air_K, t_trim_K, co2_ppm, t_env_K, w_cab]
    input        u = [u_comp, u_blow, u_pump, f_fresh, s_batt]       each in [0, 1]
    disturbance  d = [p_trac_W, t_amb_K, i_sol_W_m2, n_occ, t_sky_K, q_glaz_W, q_body_W, v_air_m_s,
                      w_amb, p_amb_Pa]

This module composes the balances of :mod:`openev.physics` (it writes none of its own):
:func:`flows` evaluates every power and heat flow of an instant, :func:`derivatives` the
eight state derivatives, :func:`step` one explicit-Euler step at ``dt = 1 s`` (the fastest
time constant, the cabin air node, is ~50 s), so the discrete energy, charge, CO2 and water
balances close to round-off (:func:`balance_residuals`).  In cooling the heat pump's cabin
duty is split at the evaporator into the sensible heat the air node sees and the latent heat
of the water it condenses (:func:`openev.physics.moisture.coil_apparatus_K`), so a humid day
costs compressor energy; :func:`fog_margin_K` is the windshield's distance from fogging.  :class:`PythonPlant` gives it
the stateful ``reset``/``advance`` interface of an episode (the FMU plant has the same).

Every function is pure and vectorised over a leading batch axis ``B``: ``x[B, 8]``,
``u[B, 5]``, ``d[B, 10]``.
"""

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np

from .params import PlantParams
from .physics import air, battery, cabin, heatpump, moisture, psychro
from .physics.kernel import compiled_params, kernel, where
from .units import S_PER_H
from .vocabulary import DISTURBANCE_RANGE, DISTURBANCES, DT_S, FLOW_COLUMNS, INPUTS, N_D, N_U, N_X, STATE_RANGE, STATES

ULPS = 4.0  # round-off floor of the balance check, in units in the last place of the state


def _as_batch(a, n: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (B, {n}), got {a.shape}")
    return a


# the admissible box of each array (finite bounds, so NaN and infinity fall outside it too): every
# check of _explain passes inside it (its kelvin and sign checks are looser than these ranges)
_X_LO, _X_HI = (np.array([STATE_RANGE[n][k] for n in STATES]) for k in (0, 1))
_D_LO, _D_HI = (np.array([DISTURBANCE_RANGE[n][k] for n in DISTURBANCES]) for k in (0, 1))


def _inside(a, lo, hi) -> bool:
    return bool(np.logical_and(a >= lo, a <= hi).all())


def validate(x, u, d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Check shapes and values; return 2-D float arrays.

    Inside the admissible box (a few array operations: an episode calls this every control
    step) the values pass; outside it, :func:`_explain` finds the first failing check and says which.

    Raises
    ------
    ValueError
        on a wrong shape, NaN/inf anywhere, an actuator command outside [0, 1], or a state
        or disturbance outside its physically admissible range
        (:data:`openev.vocabulary.STATE_RANGE`, :data:`~openev.vocabulary.DISTURBANCE_RANGE`).
    """
    x, u, d = _as_batch(x, N_X, "x"), _as_batch(u, N_U, "u"), _as_batch(d, N_D, "d")
    if not (x.shape[0] == u.shape[0] == d.shape[0] or 1 in (x.shape[0], u.shape[0], d.shape[0])):
        raise ValueError(f"batch sizes differ: x {x.shape}, u {u.shape}, d {d.shape}")
    if not (_inside(x, _X_LO, _X_HI) and _inside(u, 0.0, 1.0) and _inside(d, _D_LO, _D_HI)):
        _explain(x, u, d)
    return x, u, d


def _explain(x, u, d) -> None:
    """Raise the ValueError that names the first check ``x``, ``u``, ``d`` fail (see :func:`validate`)."""
    for arr, names, what in ((x, STATES, "state"), (u, INPUTS, "input"), (d, DISTURBANCES, "disturbance")):
        bad = ~np.isfinite(arr)
        if bad.any():
            j = int(np.argwhere(bad)[0][1])
            raise ValueError(f"{what} {names[j]!r} is NaN or infinite")
    if (u < 0.0).any() or (u > 1.0).any():
        j = int(np.argwhere((u < 0.0) | (u > 1.0))[0][1])
        raise ValueError(f"actuator command {INPUTS[j]!r} outside [0, 1]: "
                         f"min {u[:, j].min():.6g}, max {u[:, j].max():.6g}")
    if (x[:, 0] < 0.0).any() or (x[:, 0] > 1.0).any():
        raise ValueError("state 'soc' outside [0, 1]")
    if (x[:, [1, 2, 3, 4, 6]] < 150.0).any() or (d[:, [1, 4]] < 150.0).any():
        raise ValueError("temperatures must be in kelvin (values below 150 K look like Celsius)")
    if (d[:, [2, 3, 5, 6, 7, 8]] < 0.0).any():
        raise ValueError("disturbances 'i_sol_W_m2', 'n_occ', 'q_glaz_W', 'q_body_W', 'v_air_m_s' and 'w_amb' "
                         "must be non-negative")
    for arr, names, ranges, what in ((x, STATES, STATE_RANGE, "state"), (d, DISTURBANCES, DISTURBANCE_RANGE, "disturbance")):
        for j, name in enumerate(names):
            lo, hi = ranges[name]
            col = arr[:, j]
            if (col < lo).any() or (col > hi).any():
                raise ValueError(f"{what} {name!r} outside its physical range [{lo:g}, {hi:g}]: "
                                 f"min {col.min():.6g}, max {col.max():.6g}")
    raise AssertionError("validate: outside the admissible box, yet no check failed (the box and the checks disagree)")


# every flow of an instant, in the order :func:`instant` computes them
FLOW_NAMES = ("p_comp_W", "p_blow_W", "p_pump_W", "p_hvac_W", "p_load_W", "p_unmet_W", "p_brake_W", "p_trac_W",
              "v_oc_V", "r0_ohm", "i_A", "q_gen_W", "cop", "q_avail_W", "q_cab_hvac_W", "q_batt_hvac_W", "q_lat_W",
              "m_cond_kg_s", "w_sup", "m_blow_kg_s", "q_hp_amb_W", "cooling", "g_cs_W_K", "q_batt_amb_W", "q_tr_W",
              "q_abs_W", "q_occ_W", "q_env_W", "m_fresh_kg_s", "q_fresh_W", "q_air_trim_W", "co2_gen_ppm_m3_s",
              "water_gen_kg_s")
Flows = namedtuple("Flows", FLOW_NAMES)
Flows.__doc__ = "Every power and heat flow of an instant (:func:`instant`)."
_FLOW_INDEX = tuple(FLOW_NAMES.index(c) for c in FLOW_COLUMNS)


@kernel
def instant(x, u, d, p):
    """Every flow of one instant (:class:`Flows`), from the state ``x``, the inputs ``u`` and the
    disturbances ``d`` indexed by their vocabulary positions: one row each in compiled code, or
    their columns (``x.T``) from numpy.  ``p`` is the parameter set (or its
    :func:`~openev.physics.kernel.compiled_params`).  :func:`flows` documents the signs."""
    b, hp, cab = p.battery, p.heat_pump, p.cabin
    soc, t_core, t_surf, t_air, t_env, w_cab = x[0], x[1], x[2], x[3], x[6], x[7]
    u_comp, u_blow, u_pump, f_fresh, s_batt = u[0], u[1], u[2], u[3], u[4]
    p_trac, t_amb, n_occ, t_sky, q_glaz, q_body, v_air, w_amb, p_amb = d[0], d[1], d[3], d[4], d[5], d[6], d[7], d[8], d[9]

    # heat pump: one capacity, split by s_batt, saturated by the approach temperatures
    cooling = heatpump.is_cooling(t_amb, hp)
    p_comp, p_blow, p_pump = heatpump.electrical_power_W(u_comp, u_blow, u_pump, cooling, hp)
    cop = heatpump.cop(t_amb, hp)
    q_avail = cop * p_comp
    m_blow = heatpump.blower_flow_kg_s(u_blow, hp)
    t_mix = heatpump.mixed_air_K(f_fresh, t_amb, t_air)
    q_cab_max = heatpump.supply_limit_W(m_blow, t_mix, cooling, hp, cab.cp_air_J_kgK)
    q_bat_max = heatpump.loop_limit_W(u_pump, t_surf, cooling, hp)
    sign = heatpump.heat_sign(cooling)
    q_cab_req, q_bat_req = heatpump.split_request_W(q_avail, s_batt, hp)
    q_cab = sign * heatpump.saturate(q_cab_req, q_cab_max)
    q_bat = sign * heatpump.saturate(q_bat_req, q_bat_max)
    p_hvac = p_comp + p_blow + p_pump

    # evaporator: in cooling the cabin duty dries the air as well as cooling it (heating leaves the water alone)
    w_mix = moisture.mixed_humidity(w_cab, w_amb, f_fresh)
    t_adp = moisture.coil_apparatus_K(where(cooling, -q_cab, 0.0), t_mix, w_mix, m_blow, p_amb, hp.coil_bypass,
                                      cab.cp_air_J_kgK)
    w_sup = where(cooling, moisture.coil_leaving_humidity(w_mix, t_adp, p_amb, hp.coil_bypass), w_mix)
    m_cond = moisture.condensate_kg_s(m_blow, w_mix, w_sup)
    q_lat = moisture.latent_heat_W(m_cond)

    # battery electrics: exact Thevenin root; demand above the derated discharge limit goes unmet,
    # regeneration beyond the charge limit goes to the friction brakes
    p_demand = p_trac + p.vehicle.p_aux_W + p_hvac
    pack = battery.pack_current(soc, t_core, p_demand, b)
    p_load = pack.p_load_W

    m_fresh = cabin.outside_air_kg_s(f_fresh, m_blow, cab)
    return Flows(
        p_comp, p_blow, p_pump, p_hvac,
        p_load, np.maximum(p_demand - p_load, 0.0), np.maximum(p_load - p_demand, 0.0), p_load - p.vehicle.p_aux_W - p_hvac,
        pack.v_oc_V, pack.r0_ohm, pack.i_A, pack.q_gen_W,
        cop, q_avail, q_cab + q_lat, q_bat, q_lat, m_cond, w_sup, m_blow,
        p_comp - q_cab - q_bat, where(cooling, 1.0, 0.0),
        battery.core_surface_conductance(u_pump, b), b.ha_W_K * (t_surf - t_amb),
        q_glaz, cabin.body_absorbed_W(q_body, p.body), cabin.occupant_heat_W(n_occ, cab),
        cabin.envelope_exterior_W(t_env, t_amb, t_sky, v_air, cab, p.body), m_fresh,
        m_fresh * cab.cp_air_J_kgK * (t_amb - t_air), cab.h_at_W_K * (t_air - x[4]),
        air.co2_generation_ppm_m3_s(n_occ, p.air), n_occ * p.air.water_gen_kg_s)


@kernel
def rates(x, f, d, p):
    """Time derivatives of the eight states (a tuple in vocabulary order) from the flows ``f`` of
    :func:`instant`, each from its :mod:`openev.physics` balance (``x``, ``d`` as in :func:`instant`)."""
    b, cab = p.battery, p.cabin
    t_core, t_surf, t_air, t_trim, co2, t_env, w_cab = x[1], x[2], x[3], x[4], x[5], x[6], x[7]
    t_amb = d[1]
    q_cs = f.g_cs_W_K * (t_core - t_surf)
    g_amb = cabin.air_to_ambient_W_K(f.m_fresh_kg_s, cab)
    return (battery.soc_rate(f.i_A, b),
            battery.core_heat_W(f.q_gen_W, q_cs) / b.c_core_J_K,
            battery.surface_heat_W(q_cs, f.q_batt_hvac_W, f.p_pump_W, t_surf, t_amb, b.ha_W_K) / b.c_surf_J_K,
            cabin.air_heat_W(t_air, t_trim, t_env, t_amb, f.q_cab_hvac_W, f.p_blow_W, f.q_occ_W, f.q_tr_W, g_amb,
                             cab) / cab.c_air_J_K,
            cabin.trim_heat_W(t_air, t_trim, t_env, f.q_tr_W, cab) / cab.c_trim_J_K,
            air.co2_rate_ppm_s(co2, f.m_fresh_kg_s, f.co2_gen_ppm_m3_s, cab, p.air),
            cabin.envelope_heat_W(t_air, t_trim, t_env, f.q_abs_W, f.q_env_W, cab) / cab.c_env_J_K,
            moisture.moisture_rate_kg_s(w_cab, d[8], f.w_sup, f.m_blow_kg_s, cab.m_inf_kg_s,
                                        f.water_gen_kg_s) / cabin.dry_air_kg(cab))


@numba.njit(cache=True)
def _flows_rows(x, u, d, pv, out):
    p = pv[0]
    for i in range(out.shape[0]):
        f = instant(x[i], u[i], d[i], p)
        for j in range(len(f)):
            out[i, j] = f[j]


@numba.njit(cache=True)
def _step_row(x, u, d, p, dt, x_next, flows_out):
    """One Euler step of one row into ``x_next`` (and its flows into ``flows_out``, if it has room)."""
    f = instant(x, u, d, p)
    r = rates(x, f, d, p)
    for j in range(len(r)):
        x_next[j] = x[j] + dt * r[j]
    x_next[0] = min(max(x_next[0], 0.0), 1.0)
    for j in range(flows_out.shape[0]):
        flows_out[j] = f[j]


@numba.njit(cache=True)
def _step_rows(x, u, d, pv, dt, x_next, flows_out):
    p = pv[0]
    for i in range(x_next.shape[0]):
        _step_row(x[i], u[i], d[i], p, dt, x_next[i], flows_out[i])


@numba.njit(cache=True)
def _hold_rows(x0, u, d_block, pv, dt, xs, flows_out):
    """Steps under held ``u`` through the rows of ``d_block``: the states after each step into ``xs``."""
    p = pv[0]
    x = x0.copy()
    for k in range(xs.shape[0]):
        _step_row(x, u, d_block[k], p, dt, xs[k], flows_out[k])
        x[:] = xs[k]


def _rows(x, u, d):
    """``x``, ``u``, ``d`` broadcast to one batch size (size-1 batches repeat without copying)."""
    n = max(len(x), len(u), len(d))
    if len(x) == len(u) == len(d):
        return x, u, d
    return tuple(np.broadcast_to(a, (n, a.shape[1])) for a in (x, u, d))


def flows(x, u, d, p: PlantParams) -> dict[str, np.ndarray]:
    """Every power and heat flow of one instant [W] (and the current [A]): :func:`instant`, compiled, on every row.

    Parameters
    ----------
    x : numpy.ndarray, shape (B, 8)
    u : numpy.ndarray, shape (B, 5)
    d : numpy.ndarray, shape (B, 10)
    p : PlantParams

    Returns
    -------
    dict of numpy.ndarray, shape (B,)
        Signs: ``q_cab_hvac_W`` and ``q_batt_hvac_W`` are the sensible heat *into* the cabin
        air and the battery surface (negative when cooling); ``q_lat_W`` (>= 0) is the latent
        heat of the water the evaporator condenses (``m_cond_kg_s``), the rest of the cabin
        duty; ``q_hp_amb_W`` is heat the refrigerant circuit rejects to ambient; ``p_*`` are
        electrical powers drawn from the pack.
    """
    x, u, d = _rows(*(np.asarray(a, dtype=float) for a in (x, u, d)))
    out = np.empty((len(x), len(FLOW_NAMES)))
    _flows_rows(x, u, d, compiled_params(p), out)
    return dict(zip(FLOW_NAMES, out.T))


def derivatives(x, f: dict[str, np.ndarray], d, p: PlantParams) -> np.ndarray:
    """Time derivatives of the eight states ``[B, 8]`` from the flows of :func:`flows` (:func:`rates` on the columns)."""
    x, d = np.asarray(x, dtype=float), np.asarray(d, dtype=float)
    return np.stack(np.broadcast_arrays(*rates(x.T, Flows(**{k: f[k] for k in FLOW_NAMES}), d.T, p)), axis=1)


def step(x, u, d, p: PlantParams, dt_s: float = DT_S, check: bool = True, with_flows: bool = False,
         compiled: bool = True):
    """Advance the plant by ``dt_s`` (explicit Euler) under held ``u`` and ``d``.

    Returns ``x_next`` (and the flows of the step if ``with_flows``).  ``check=False``
    skips :func:`validate` for inner loops whose inputs are known to be admissible.
    ``compiled=False`` runs the same source (:func:`instant`, :func:`rates`) under numpy instead
    of numba, so that a test can swap a closure of :mod:`openev.physics` in at run time.
    """
    if check:
        x, u, d = validate(x, u, d)
        if not (np.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive, finite step in seconds, got {dt_s!r}")
    x, u, d = _rows(*(np.asarray(a, dtype=float) for a in (x, u, d)))
    if not compiled:
        f = instant(x.T, u.T, d.T, p)
        x_next = x + dt_s * np.stack(np.broadcast_arrays(*rates(x.T, f, d.T, p)), axis=1)
        np.clip(x_next[:, 0], 0.0, 1.0, out=x_next[:, 0])
        f = {k: np.broadcast_to(v, (len(x),)) for k, v in f._asdict().items()}
        return (x_next, f) if with_flows else x_next
    x_next = np.empty((len(x), N_X))
    out = np.empty((len(x), len(FLOW_NAMES) if with_flows else 0))
    _step_rows(x, u, d, compiled_params(p), float(dt_s), x_next, out)
    return (x_next, dict(zip(FLOW_NAMES, out.T))) if with_flows else x_next


@kernel
def supply_temperature_K(t_mix_K, q_cab_hvac_W, m_blow_kg_s, t_air_K, cp_air_J_kgK):
    """Temperature of the air the blower delivers [K]: the mixed air after the cabin duty's sensible
    part ``q_cab_hvac_W`` (the cabin air itself with the blower off)."""
    m_cp = m_blow_kg_s * cp_air_J_kgK
    return where(m_cp > 0.0, t_mix_K + q_cab_hvac_W / where(m_cp > 0.0, m_cp, 1.0), t_air_K)


def supply_air_K(x, u, f: dict[str, np.ndarray], d, p: PlantParams) -> np.ndarray:
    """:func:`supply_temperature_K` of the rows ``x[B, 8]``, ``u[B, 5]``, ``d[B, 10]`` with their :func:`flows` ``f``."""
    t_mix = heatpump.mixed_air_K(u[:, 3], d[:, 1], x[:, 3])
    return supply_temperature_K(t_mix, f["q_cab_hvac_W"], f["m_blow_kg_s"], x[:, 3], p.cabin.cp_air_J_kgK)


@kernel
def fog_margin(x, u, d, p):
    """The windshield's fog margin [K] of one instant (``x``, ``u``, ``d`` as in :func:`instant`; the
    windshield's views from the parameter record, so compiled code only): :func:`fog_margin_K`."""
    cab = p.cabin
    f = instant(x, u, d, p)
    t_sup = supply_temperature_K(heatpump.mixed_air_K(u[3], d[1], x[3]), f.q_cab_hvac_W, f.m_blow_kg_s, x[3],
                                 cab.cp_air_J_kgK)
    h_in = cabin.glass_film_W_m2K(u[1], cab)
    t_film = (cab.h_glass_in_W_m2K * x[3] + cab.h_glass_defrost_W_m2K * u[1] * t_sup) / h_in
    t_glass = cabin.glazing_balance_K(t_film, d[1], d[4], d[7], h_in, p.reference.cab_h_forced_W_m2K_per_m_s,
                                      p.body.windshield_sky, p.body.windshield_gnd, p.body)
    return moisture.fog_margin_K(t_glass, x[7], d[9])


@numba.njit(cache=True)
def _fog_rows(x, u, d, pv, out):
    p = pv[0]
    for i in range(out.shape[0]):
        out[i] = fog_margin(x[i], u[i], d[i], p)


def fog_margin_K(x, u, d, p: PlantParams) -> np.ndarray:
    """The windshield's inner face above the cabin air's dew point [K] (negative: it fogs).

    The glass is held between its inside film and the exterior closures on its own tilt
    (:func:`openev.physics.cabin.glazing_balance_K`, with MoWiTT's forced convection of the
    reference cabin).  Inside, still cabin air and the defrost vents' jet of supply air
    (:func:`openev.physics.cabin.glass_film_W_m2K`, :func:`supply_temperature_K`) act in parallel:
    the film's temperature is their conductance-weighted mean.  The sun on the glass is left out,
    so the margin errs on the side of fogging.  ``x[..., 8]``, ``u[..., 5]``, ``d[..., 10]``;
    compiled, row by row (:func:`fog_margin`).
    """
    x, u, d = (np.asarray(a, dtype=float) for a in (x, u, d))
    shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1], d.shape[:-1])
    x2, u2, d2 = (np.broadcast_to(a, shape + a.shape[-1:]).reshape(-1, a.shape[-1]) for a in (x, u, d))
    out = np.empty(len(x2))
    _fog_rows(x2, u2, d2, compiled_params(p), out)
    return out.reshape(shape)


@kernel
def cabin_relative_humidity_pct(t_air_K, w, p_amb_Pa):
    """Relative humidity [%] of the cabin air at ``t_air_K`` with humidity ratio ``w``, capped at saturation."""
    rh = psychro.relative_humidity_pct(t_air_K, w, p_amb_Pa)
    return where(rh > 100.0, 100.0, rh)


def relative_humidity_pct(x, d) -> np.ndarray:
    """:func:`cabin_relative_humidity_pct` of the states ``x[..., 8]`` under the disturbances ``d[..., 10]``."""
    x, d = np.asarray(x, dtype=float), np.asarray(d, dtype=float)
    return cabin_relative_humidity_pct(x[..., 3], x[..., 7], d[..., 9])


def observe(x, p: PlantParams) -> np.ndarray:
    """Observed state ``[soc, t_batt_K, t_cab_K, co2_ppm]``; T_batt is capacity-weighted."""
    x = np.asarray(x, dtype=float)
    t_batt = battery.mean_temperature(x[..., 1], x[..., 2], p.battery)
    return np.stack([x[..., 0], t_batt, x[..., 3], x[..., 5]], axis=-1)


def balance_residuals(x, x_next, f: dict[str, np.ndarray], d, p: PlantParams, dt_s: float = DT_S) -> dict[str, np.ndarray]:
    """Relative residuals of the discrete balances of one step (all ~1e-15 when closed).

    ``electrical``  chemical power V_oc I = terminal load + Joule heat
    ``charge``      C_Ah 3600 dSOC = -I dt
    ``battery``     heat stored in core + surface = (Q_gen + Q_hvac + P_pump - hA dT) dt
    ``cabin``       heat stored in air + interior + envelope = net gains of the cabin dt
    ``co2``         V dC = (n G - Q_fresh (C - C_amb)) dt
    ``water``       m_a dw = (n g + m_out (w_amb - w) - m_cond) dt
    ``vehicle``     whole-vehicle first law: chemical energy + solar + occupants + the latent
                    heat the evaporator's condensate releases = traction + aux + heat stored +
                    heat to ambient
    Each residual is the imbalance, less the round-off floor of the stored quantity
    (``ULPS`` units in the last place of the state it updates: an error below the state's
    float64 resolution is round-off, not a violation), divided by the sum of the
    magnitudes of the balance's terms.
    """
    b, cab, aq = p.battery, p.cabin, p.air
    dsoc = x_next[:, 0] - x[:, 0]
    d_core, d_surf = x_next[:, 1] - x[:, 1], x_next[:, 2] - x[:, 2]
    d_air, d_trim = x_next[:, 3] - x[:, 3], x_next[:, 4] - x[:, 4]
    d_co2, d_env = x_next[:, 5] - x[:, 5], x_next[:, 6] - x[:, 6]
    d_w = x_next[:, 7] - x[:, 7]
    m_a = cabin.dry_air_kg(cab)

    eps = ULPS * np.finfo(float).eps

    def rel(*terms, stored=0.0):
        total = sum(terms)
        scale = sum(np.abs(t) for t in terms) + 1e-300
        return np.maximum(np.abs(total) - eps * np.abs(stored), 0.0) / scale

    u_batt = b.c_core_J_K * np.abs(x[:, 1]) + b.c_surf_J_K * np.abs(x[:, 2])  # stored heat (scale)
    u_cab = cab.c_air_J_K * np.abs(x[:, 3]) + cab.c_trim_J_K * np.abs(x[:, 4]) + cab.c_env_J_K * np.abs(x[:, 6])
    e_chem = f["v_oc_V"] * f["i_A"] * dt_s
    s_batt = b.c_core_J_K * d_core + b.c_surf_J_K * d_surf
    s_cab = cab.c_air_J_K * d_air + cab.c_trim_J_K * d_trim + cab.c_env_J_K * d_env
    q_cab_amb = -(f["q_env_W"] + f["q_fresh_W"])  # cabin heat lost to the outside: air, sky, ground (W)
    q_sol = f["q_tr_W"] + f["q_abs_W"]  # solar heat the cabin takes in (W)
    return {
        "electrical": rel(e_chem, -f["p_load_W"] * dt_s, -f["q_gen_W"] * dt_s),
        "charge": rel(S_PER_H * b.capacity_Ah * dsoc, f["i_A"] * dt_s, stored=S_PER_H * b.capacity_Ah * x[:, 0]),
        "battery": rel(s_batt, -f["q_gen_W"] * dt_s, -f["q_batt_hvac_W"] * dt_s, -f["p_pump_W"] * dt_s,
                       f["q_batt_amb_W"] * dt_s, stored=u_batt),
        "cabin": rel(s_cab, -f["q_cab_hvac_W"] * dt_s, -f["p_blow_W"] * dt_s, -f["q_occ_W"] * dt_s,
                     -q_sol * dt_s, q_cab_amb * dt_s, stored=u_cab),
        "co2": rel(cab.volume_m3 * d_co2, -f["co2_gen_ppm_m3_s"] * dt_s,
                   f["m_fresh_kg_s"] / cab.rho_air_kg_m3 * (x[:, 5] - aq.co2_amb_ppm) * dt_s,
                   stored=cab.volume_m3 * x[:, 5]),
        "water": rel(m_a * d_w, -f["water_gen_kg_s"] * dt_s, f["m_cond_kg_s"] * dt_s,
                     (f["m_fresh_kg_s"]) * (x[:, 7] - d[:, 8]) * dt_s, stored=m_a * x[:, 7]),
        "vehicle": rel(e_chem, q_sol * dt_s, f["q_occ_W"] * dt_s, f["q_lat_W"] * dt_s,
                       -f["p_trac_W"] * dt_s, -p.vehicle.p_aux_W * np.ones_like(e_chem) * dt_s,
                       -s_batt, -s_cab, -f["q_hp_amb_W"] * dt_s, -f["q_batt_amb_W"] * dt_s, -q_cab_amb * dt_s,
                       stored=u_batt + u_cab),
    }


class PythonPlant:
    """The Python plant with the stateful ``reset``/``advance`` interface of an episode."""

    name = "python"

    def __init__(self, params: PlantParams | None = None):
        self.params = params or PlantParams()
        self.x: np.ndarray | None = None

    def reset(self, x0) -> np.ndarray:
        self.x = np.asarray(x0, dtype=float).reshape(1, N_X).copy()
        validate(self.x, np.zeros((1, N_U)), np.array([[0.0, 293.15, 0.0, 1.0, 283.15, 0.0, 0.0, 0.0, 0.007, 101325.0]]))
        return self.x[0].copy()

    def advance(self, u, d_block) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Hold ``u`` over the rows of ``d_block`` (one per 1 s step).

        Returns the states *after* each step ``[n, 8]`` and the flows *during* each step.
        """
        if self.x is None:
            raise RuntimeError("call reset(x0) before advance()")
        u = np.asarray(u, dtype=float).reshape(1, N_U)
        d_block = np.asarray(d_block, dtype=float).reshape(-1, N_D)
        validate(self.x, u, d_block[:1])
        n = len(d_block)
        xs = np.empty((n, N_X))
        out = np.empty((n, len(FLOW_NAMES)))
        _hold_rows(self.x[0], u[0], d_block, compiled_params(self.params), float(DT_S), xs, out)
        rec = {c: out[:, j].copy() for c, j in zip(FLOW_COLUMNS, _FLOW_INDEX)}
        x = xs[-1:].copy() if n else self.x
        if not np.isfinite(xs).all():
            raise FloatingPointError("plant state became non-finite")
        self.x = x
        return xs, rec
