"""N-node battery reference: core-to-surface conduction resolved on N layers.

The two-state model lumps each cell's jelly roll into one core node joined to the surface
node (cans, frames, cooling plates) by the conductance ``G_cs(u_pump)``.  The reference
resolves the half-thickness of a prismatic cell (a slab with uniform volumetric heat
generation, symmetric about its mid-plane) into ``N`` layers of equal capacity
``C_core/N``.  The lumped conductance splits, in series, into internal conduction
``G_int = 3 k A / L`` (the slab's mean-to-surface conductance at steady uniform generation)
and a contact/plate conductance ``G_c(u_pump)`` chosen so that the series combination is the
plant's ``G_cs(u_pump)``; layer-to-layer conductance is ``N k A / L`` and the outer half
layer ``2 N k A / L``.  Heat generation ``I^2 R_0(T)`` uses each layer's own temperature,
distributed by capacity; the surface node, HVAC heat (with the plant's saturation), pump
heat and convection to ambient are exactly the plant's.

Conduction is integrated implicitly (backward Euler, tridiagonal solve) so that fine
meshes are stable at the plant's 1 s step; ``substeps`` refines the time step.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded

from ..params import BatteryParams, HeatPumpParams, PlantParams
from ..physics import battery, heatpump


def battery_inputs(frame, p: PlantParams) -> dict[str, np.ndarray]:
    """The battery's boundary conditions from an episode frame (one row per 1 s step)."""
    hp = p.heat_pump
    t_amb = frame["t_amb_K"].to_numpy()
    cooling = heatpump.is_cooling(t_amb, hp)
    q_avail = heatpump.cop(t_amb, hp) * frame["p_comp_W"].to_numpy()
    q_req = heatpump.split_request_W(q_avail, frame["s_batt"].to_numpy(), hp)[1]
    return {"i_A": frame["i_A"].to_numpy(), "t_amb_K": frame["t_amb_K"].to_numpy(),
            "u_pump": frame["u_pump"].to_numpy(), "q_req_W": q_req, "cooling": cooling,
            "p_pump_W": frame["p_pump_W"].to_numpy()}


def _hvac(t_surf, k, inp, hp: HeatPumpParams):
    """The plant's battery-loop heat [W] at surface temperature ``t_surf`` in step ``k``."""
    cooling = inp["cooling"][k]
    q_max = heatpump.loop_limit_W(inp["u_pump"][k], t_surf, cooling, hp)
    return heatpump.heat_sign(cooling) * heatpump.saturate(inp["q_req_W"][k], q_max)


def simulate_two_state(inp, t0_K: float, p: PlantParams, dt_s: float = 1.0) -> np.ndarray:
    """The plant's two-state battery alone, driven by ``inp``: returns ``[n+1, 2]`` (core, surface)."""
    b = p.battery
    n = len(inp["i_A"])
    out = np.empty((n + 1, 2))
    tc = ts = float(t0_K)
    out[0] = tc, ts
    for k in range(n):
        i = inp["i_A"][k]
        q_gen = i * i * float(battery.r0(tc, b))
        g = float(battery.core_surface_conductance(inp["u_pump"][k], b))
        q_h = float(_hvac(ts, k, inp, p.heat_pump))
        q_cs = g * (tc - ts)
        dtc = battery.core_heat_W(q_gen, q_cs) / b.c_core_J_K
        dts = battery.surface_heat_W(q_cs, q_h, inp["p_pump_W"][k], ts, inp["t_amb_K"][k], b.ha_W_K) / b.c_surf_J_K
        tc, ts = tc + dt_s * dtc, ts + dt_s * dts
        out[k + 1] = tc, ts
    return out


def simulate_n_node(inp, t0_K: float, p: PlantParams, n_nodes: int, dt_s: float = 1.0,
                    substeps: int = 1, g_int_W_K: float | None = None) -> np.ndarray:
    """The N-layer reference: returns ``[n+1, n_nodes + 1]`` (layers centre→outside, then surface)."""
    b = p.battery
    g_int_W_K = p.reference.batt_g_int_W_K if g_int_W_K is None else g_int_W_K
    if n_nodes < 1:
        raise ValueError("n_nodes must be >= 1")
    g_max = float(battery.core_surface_conductance(1.0, b))
    if g_int_W_K <= g_max:
        raise ValueError(f"internal conduction {g_int_W_K} W/K must exceed G_cs at full pump ({g_max} W/K)")
    ka_l = g_int_W_K / 3.0  # k A / L
    c_layer = b.c_core_J_K / n_nodes
    g_link = n_nodes * ka_l
    n_steps = len(inp["i_A"])
    h = dt_s / substeps
    m = n_nodes + 1
    out = np.empty((n_steps + 1, m))
    t = np.full(m, float(t0_K))
    out[0] = t
    cap = np.r_[np.full(n_nodes, c_layer), b.c_surf_J_K]
    for k in range(n_steps):
        g_cs = float(battery.core_surface_conductance(inp["u_pump"][k], b))
        g_c = 1.0 / (1.0 / g_cs - 1.0 / g_int_W_K)  # contact/plate part of the lumped conductance
        g_out = 1.0 / (1.0 / (2.0 * n_nodes * ka_l) + 1.0 / g_c)  # outer half layer + contact, in series
        g = np.r_[np.full(n_nodes - 1, g_link), g_out]  # conductances between node j and j+1
        i2 = inp["i_A"][k] ** 2
        for _ in range(substeps):
            q = np.zeros(m)
            q[:n_nodes] = i2 * battery.r0(t[:n_nodes], b) / n_nodes  # R0 is a series sum over cells
            q[-1] = float(_hvac(t[-1], k, inp, p.heat_pump)) + inp["p_pump_W"][k] + b.ha_W_K * inp["t_amb_K"][k]
            # backward Euler on conduction and ambient convection: (C/h + K) t_new = C/h t + q
            diag = cap / h
            diag = diag + np.r_[0.0, g] + np.r_[g, 0.0]
            diag[-1] += b.ha_W_K
            ab = np.zeros((3, m))
            ab[0, 1:] = -g
            ab[1] = diag
            ab[2, :-1] = -g
            t = solve_banded((1, 1), ab, cap / h * t + q)
        out[k + 1] = t
    return out


def observed_temperature(states: np.ndarray, p: BatteryParams) -> np.ndarray:
    """Capacity-weighted pack temperature of a two-state or N-layer trajectory."""
    core = states[:, :-1].mean(axis=1)  # equal-capacity layers
    return battery.mean_temperature(core, states[:, -1], p)


# --------------------------------------------------------------------------- validation
MESHES = (1, 2, 4, 8, 16, 32, 64)
TOL_CONVERGED_K = 0.01


def _core_mean(states):
    return states[:, :-1].mean(axis=1)


def convergence(inp, t0_K: float, p: PlantParams, meshes=MESHES) -> list[dict]:
    """Max change of T_batt and of the mean core temperature when the mesh is doubled,
    and when the time step of the finest mesh is quartered."""
    runs = {n: simulate_n_node(inp, t0_K, p, n) for n in meshes}
    rows = []
    for a, b in zip(meshes[:-1], meshes[1:]):
        rows.append({"refinement": f"N {a} -> {b}",
                     "dT_batt_max_K": float(np.abs(observed_temperature(runs[a], p.battery)
                                                   - observed_temperature(runs[b], p.battery)).max()),
                     "dT_core_max_K": float(np.abs(_core_mean(runs[a]) - _core_mean(runs[b])).max())})
    fine = simulate_n_node(inp, t0_K, p, meshes[-1], substeps=4)
    rows.append({"refinement": f"N {meshes[-1]}: dt 1 s -> 0.25 s",
                 "dT_batt_max_K": float(np.abs(observed_temperature(runs[meshes[-1]], p.battery)
                                               - observed_temperature(fine, p.battery)).max()),
                 "dT_core_max_K": float(np.abs(_core_mean(runs[meshes[-1]]) - _core_mean(fine)).max())})
    return rows


def compare(inp, t0_K: float, p: PlantParams, n_nodes: int = 64) -> dict[str, float]:
    """RMSE of the two-state model against the converged N-layer reference [K]."""
    two = simulate_two_state(inp, t0_K, p)
    ref = simulate_n_node(inp, t0_K, p, n_nodes)

    def rmse(a, b):
        return float(np.sqrt(np.mean((a - b) ** 2)))

    return {"rmse_t_batt_K": rmse(observed_temperature(two, p.battery), observed_temperature(ref, p.battery)),
            "rmse_t_surf_K": rmse(two[:, 1], ref[:, -1]),
            "rmse_t_core_K": rmse(two[:, 0], _core_mean(ref)),
            "rmse_gradient_K": rmse(two[:, 0] - two[:, 1], _core_mean(ref) - ref[:, -1]),
            "hotspot_over_core_mean_K": float(np.mean(np.abs(ref[:, 0] - _core_mean(ref))))}
