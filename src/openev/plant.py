"""The coupled plant: battery, heat pump with capacity split, two-node cabin, CO2.

Vocabulary (shared with the FMU and every table)::

    state        x = [soc, t_core_K, t_surf_K, t_air_K, t_trim_K, co2_ppm]
    input        u = [u_comp, u_blow, u_pump, f_fresh, s_batt]       each in [0, 1]
    disturbance  d = [p_trac_W, t_amb_K, i_sol_W_m2, n_occ]

Every function is pure and vectorised over a leading batch axis ``B``: ``x[B, 6]``,
``u[B, 5]``, ``d[B, 4]``.  The integrator is explicit Euler at ``dt = 1 s`` (the fastest
time constant, the cabin air node, is ~50 s), so the discrete energy, charge and CO2
balances close to round-off (:func:`balance_residuals`).
"""

from __future__ import annotations

import numpy as np

from . import battery, heatpump
from .params import PlantParams

STATES = ("soc", "t_core_K", "t_surf_K", "t_air_K", "t_trim_K", "co2_ppm")
INPUTS = ("u_comp", "u_blow", "u_pump", "f_fresh", "s_batt")
DISTURBANCES = ("p_trac_W", "t_amb_K", "i_sol_W_m2", "n_occ")
OBSERVED = ("soc", "t_batt_K", "t_cab_K", "co2_ppm")
N_X, N_U, N_D = len(STATES), len(INPUTS), len(DISTURBANCES)
DT_S = 1.0
ULPS = 4.0  # round-off floor of the balance check, in units in the last place of the state

# physically admissible ranges of the states and disturbances (for input checking and fuzzing)
STATE_RANGE = {"soc": (0.0, 1.0), "t_core_K": (223.15, 353.15), "t_surf_K": (223.15, 353.15),
               "t_air_K": (223.15, 363.15), "t_trim_K": (223.15, 373.15), "co2_ppm": (300.0, 20000.0)}
DISTURBANCE_RANGE = {"p_trac_W": (-150e3, 300e3), "t_amb_K": (233.15, 328.15),
                     "i_sol_W_m2": (0.0, 1400.0), "n_occ": (0.0, 5.0)}


def _as_batch(a, n: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (B, {n}), got {a.shape}")
    return a


def validate(x, u, d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Check shapes and values; return 2-D float arrays.

    Raises
    ------
    ValueError
        on a wrong shape, NaN/inf anywhere, or an actuator command outside [0, 1].
    """
    x, u, d = _as_batch(x, N_X, "x"), _as_batch(u, N_U, "u"), _as_batch(d, N_D, "d")
    if not (x.shape[0] == u.shape[0] == d.shape[0] or 1 in (x.shape[0], u.shape[0], d.shape[0])):
        raise ValueError(f"batch sizes differ: x {x.shape}, u {u.shape}, d {d.shape}")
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
    if (x[:, 1:5] < 150.0).any() or (d[:, 1] < 150.0).any():
        raise ValueError("temperatures must be in kelvin (values below 150 K look like Celsius)")
    if (d[:, 3] < 0.0).any() or (d[:, 2] < 0.0).any():
        raise ValueError("disturbances 'n_occ' and 'i_sol_W_m2' must be non-negative")
    return x, u, d


def flows(x, u, d, p: PlantParams, closures: str = "plant") -> dict[str, np.ndarray]:
    """Every power and heat flow of one instant [W] (and the current [A]).

    ``closures="nominal"`` replaces the plant's hard closures by the simple ones a designer
    would start from (the nominal model of :mod:`openev.surrogates`): a constant COP at its
    reference value and an ideal approach-temperature limit (HVAC heat delivered as
    requested up to the limit, ``min`` instead of the plant's smooth ``tanh`` roll-off).
    Charge, CO2 and electrical power are unaffected.

    Signs: ``q_cab_hvac_W`` and ``q_batt_hvac_W`` are heat *into* the cabin air and the
    battery surface (negative when cooling); ``q_hp_amb_W`` is heat the refrigerant
    circuit rejects to ambient; ``p_*`` are electrical powers drawn from the pack.
    """
    b, hp, cab, air = p.battery, p.heat_pump, p.cabin, p.air
    soc, t_core, t_surf, t_air, t_trim, co2 = x.T
    u_comp, u_blow, u_pump, f_fresh, s_batt = u.T
    p_trac, t_amb, i_sol, n_occ = d.T

    # heat pump: one capacity, split by s_batt, saturated by the approach temperatures
    cooling = t_amb >= hp.t_mode_switch_K
    p_comp = u_comp * np.where(cooling, hp.p_comp_max_W, hp.p_heat_max_W)
    if closures == "plant":
        cop = heatpump.cop(t_amb, hp)
    elif closures == "nominal":
        cop = np.where(cooling, hp.cop_cool_ref, hp.cop_heat_ref)
    else:
        raise ValueError(f"closures must be 'plant' or 'nominal', got {closures!r}")
    q_avail = cop * p_comp
    m_blow = u_blow * hp.m_blow_max_kg_s
    t_mix = f_fresh * t_amb + (1.0 - f_fresh) * t_air
    q_cab_max = m_blow * cab.cp_air_J_kgK * np.where(cooling, t_mix - hp.t_evap_min_K, hp.t_cond_max_K - t_mix)
    g_loop = u_pump * hp.g_loop_max_W_K
    q_bat_max = g_loop * np.where(cooling, t_surf - hp.t_chiller_min_K, hp.t_coolant_max_K - t_surf)
    sign = np.where(cooling, -1.0, 1.0)
    if closures == "plant":
        q_cab = sign * heatpump.saturate((1.0 - s_batt) * q_avail * hp.eta_cab, q_cab_max)
        q_bat = sign * heatpump.saturate(s_batt * q_avail * hp.eta_batt, q_bat_max)
    else:
        q_cab = sign * np.clip((1.0 - s_batt) * q_avail * hp.eta_cab, 0.0, np.maximum(q_cab_max, 0.0))
        q_bat = sign * np.clip(s_batt * q_avail * hp.eta_batt, 0.0, np.maximum(q_bat_max, 0.0))
    p_blow = hp.p_blow_max_W * u_blow ** 3
    p_pump = hp.p_pump_max_W * u_pump ** 3
    p_hvac = p_comp + p_blow + p_pump

    # battery electrics: exact Thevenin root, demand above the derated limit goes unmet
    v_oc = battery.ocv(soc, b)
    r = battery.r0(t_core, b)
    p_demand = p_trac + p.vehicle.p_aux_W + p_hvac
    p_load = np.minimum(p_demand, battery.deliverable_power(v_oc, r, b.i_max_A))
    i = battery.current(p_load, v_oc, r)
    q_gen = i * i * r

    m_fresh = f_fresh * m_blow + cab.m_inf_kg_s
    q_sol = cab.solar_aperture_m2 * i_sol
    return {
        "p_comp_W": p_comp, "p_blow_W": p_blow, "p_pump_W": p_pump, "p_hvac_W": p_hvac,
        "p_load_W": p_load, "p_unmet_W": p_demand - p_load, "p_trac_W": p_load - p.vehicle.p_aux_W - p_hvac,
        "v_oc_V": v_oc, "r0_ohm": r, "i_A": i, "q_gen_W": q_gen,
        "cop": cop, "q_avail_W": q_avail, "q_cab_hvac_W": q_cab, "q_batt_hvac_W": q_bat,
        "q_hp_amb_W": p_comp - q_cab - q_bat, "cooling": cooling.astype(float),
        "g_cs_W_K": battery.core_surface_conductance(u_pump, b),
        "q_batt_amb_W": b.ha_W_K * (t_surf - t_amb),
        "q_sol_W": q_sol, "q_occ_W": n_occ * cab.q_occ_W,
        "q_env_W": cab.ua_W_K * (t_amb - t_air) + cab.ua_trim_W_K * (t_amb - t_trim), "m_fresh_kg_s": m_fresh,
        "q_fresh_W": m_fresh * cab.cp_air_J_kgK * (t_amb - t_air),
        "q_air_trim_W": cab.h_at_W_K * (t_air - t_trim),
        "co2_gen_ppm_m3_s": n_occ * air.co2_gen_m3_s * 1e6,
    }


def derivatives(x, f: dict[str, np.ndarray], d, p: PlantParams) -> np.ndarray:
    """Time derivatives of the six states from the flows of :func:`flows`."""
    b, cab, air = p.battery, p.cabin, p.air
    _, t_core, t_surf, t_air, t_trim, co2 = x.T
    t_amb = d[:, 1]
    q_cs = f["g_cs_W_K"] * (t_core - t_surf)
    dx = np.empty((f["i_A"].shape[0], N_X))
    dx[:, 0] = -f["i_A"] / (3600.0 * b.capacity_Ah)
    dx[:, 1] = (f["q_gen_W"] - q_cs) / b.c_core_J_K
    dx[:, 2] = (q_cs + f["q_batt_hvac_W"] + f["p_pump_W"] - b.ha_W_K * (t_surf - t_amb)) / b.c_surf_J_K
    dx[:, 3] = (f["q_cab_hvac_W"] + f["p_blow_W"] + f["q_occ_W"] + (1.0 - cab.beta_trim) * f["q_sol_W"]
                + (cab.ua_W_K + f["m_fresh_kg_s"] * cab.cp_air_J_kgK) * (t_amb - t_air)
                + cab.h_at_W_K * (t_trim - t_air)) / cab.c_air_J_K
    dx[:, 4] = (cab.beta_trim * f["q_sol_W"] + cab.h_at_W_K * (t_air - t_trim)
                + cab.ua_trim_W_K * (t_amb - t_trim)) / cab.c_trim_J_K
    dx[:, 5] = (f["co2_gen_ppm_m3_s"] - f["m_fresh_kg_s"] / cab.rho_air_kg_m3 * (co2 - air.co2_amb_ppm)) / cab.volume_m3
    return dx


def step(x, u, d, p: PlantParams, dt_s: float = DT_S, check: bool = True, with_flows: bool = False,
         closures: str = "plant"):
    """Advance the plant by ``dt_s`` (explicit Euler) under held ``u`` and ``d``.

    Returns ``x_next`` (and the flows of the step if ``with_flows``).  ``check=False``
    skips :func:`validate` for inner loops whose inputs are known to be admissible.
    """
    if check:
        x, u, d = validate(x, u, d)
    f = flows(x, u, d, p, closures)
    x_next = x + dt_s * derivatives(x, f, d, p)
    np.clip(x_next[:, 0], 0.0, 1.0, out=x_next[:, 0])
    return (x_next, f) if with_flows else x_next


def observe(x, p: PlantParams) -> np.ndarray:
    """Observed state ``[soc, t_batt_K, t_cab_K, co2_ppm]``; T_batt is capacity-weighted."""
    x = np.asarray(x, dtype=float)
    b = p.battery
    t_batt = (b.c_core_J_K * x[..., 1] + b.c_surf_J_K * x[..., 2]) / b.c_total_J_K
    return np.stack([x[..., 0], t_batt, x[..., 3], x[..., 5]], axis=-1)


def balance_residuals(x, x_next, f: dict[str, np.ndarray], d, p: PlantParams, dt_s: float = DT_S) -> dict[str, np.ndarray]:
    """Relative residuals of the discrete balances of one step (all ~1e-15 when closed).

    ``electrical``  chemical power V_oc I = terminal load + Joule heat
    ``charge``      C_Ah 3600 dSOC = -I dt
    ``battery``     heat stored in core + surface = (Q_gen + Q_hvac + P_pump - hA dT) dt
    ``cabin``       heat stored in air + trim = net gains of the cabin dt
    ``co2``         V dC = (n G - Q_fresh (C - C_amb)) dt
    ``vehicle``     whole-vehicle first law: chemical energy + solar + occupants =
                    traction + aux + heat stored + heat to ambient
    Each residual is the imbalance, less the round-off floor of the stored quantity
    (``ULPS`` units in the last place of the state it updates: an error below the state's
    float64 resolution is round-off, not a violation), divided by the sum of the
    magnitudes of the balance's terms.
    """
    b, cab, air = p.battery, p.cabin, p.air
    dsoc = x_next[:, 0] - x[:, 0]
    d_core, d_surf = x_next[:, 1] - x[:, 1], x_next[:, 2] - x[:, 2]
    d_air, d_trim = x_next[:, 3] - x[:, 3], x_next[:, 4] - x[:, 4]
    d_co2 = x_next[:, 5] - x[:, 5]
    t_amb = d[:, 1]

    eps = ULPS * np.finfo(float).eps

    def rel(*terms, stored=0.0):
        total = sum(terms)
        scale = sum(np.abs(t) for t in terms) + 1e-300
        return np.maximum(np.abs(total) - eps * np.abs(stored), 0.0) / scale

    u_batt = b.c_core_J_K * np.abs(x[:, 1]) + b.c_surf_J_K * np.abs(x[:, 2])  # stored heat (scale)
    u_cab = cab.c_air_J_K * np.abs(x[:, 3]) + cab.c_trim_J_K * np.abs(x[:, 4])
    e_chem = f["v_oc_V"] * f["i_A"] * dt_s
    s_batt = b.c_core_J_K * d_core + b.c_surf_J_K * d_surf
    s_cab = cab.c_air_J_K * d_air + cab.c_trim_J_K * d_trim
    q_cab_amb = -(f["q_env_W"] + f["q_fresh_W"])  # cabin heat lost to ambient (W)
    return {
        "electrical": rel(e_chem, -f["p_load_W"] * dt_s, -f["q_gen_W"] * dt_s),
        "charge": rel(3600.0 * b.capacity_Ah * dsoc, f["i_A"] * dt_s, stored=3600.0 * b.capacity_Ah * x[:, 0]),
        "battery": rel(s_batt, -f["q_gen_W"] * dt_s, -f["q_batt_hvac_W"] * dt_s, -f["p_pump_W"] * dt_s,
                       f["q_batt_amb_W"] * dt_s, stored=u_batt),
        "cabin": rel(s_cab, -f["q_cab_hvac_W"] * dt_s, -f["p_blow_W"] * dt_s, -f["q_occ_W"] * dt_s,
                     -f["q_sol_W"] * dt_s, q_cab_amb * dt_s, stored=u_cab),
        "co2": rel(cab.volume_m3 * d_co2, -f["co2_gen_ppm_m3_s"] * dt_s,
                   f["m_fresh_kg_s"] / cab.rho_air_kg_m3 * (x[:, 5] - air.co2_amb_ppm) * dt_s,
                   stored=cab.volume_m3 * x[:, 5]),
        "vehicle": rel(e_chem, f["q_sol_W"] * dt_s, f["q_occ_W"] * dt_s,
                       -f["p_trac_W"] * dt_s, -p.vehicle.p_aux_W * np.ones_like(e_chem) * dt_s,
                       -s_batt, -s_cab, -f["q_hp_amb_W"] * dt_s, -f["q_batt_amb_W"] * dt_s, -q_cab_amb * dt_s,
                       stored=u_batt + u_cab),
    }
