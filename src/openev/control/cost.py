"""The MPC's multi-objective stage cost J and its weights."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .. import plant
from ..params import PlantParams
from ..physics import air, battery, comfort, heatpump
from ..physics.kernel import compiled_params, compiled_record
from ..units import J_PER_KWH, ZERO_C_K, c_to_k
from ..vocabulary import CONTROL_DT_S, N_U, Observation

PMV_STRIDE = 2  # the MPC cost evaluates PMV on every PMV_STRIDE-th horizon step
FOG_STEPS = 12  # ... and the fog margin on those of the first FOG_STEPS


@dataclass(frozen=True)
class CostWeights:
    """Weights of the MPC cost J (overview eq. for J), per control step.

    ``energy``   per kWh of HVAC electricity
    ``t_batt``   per K^2 above ``t_batt_soft_K``; ``t_batt_cold`` per K^2 below
                 ``t_batt_soft_min_K`` (a cold pack only limits power; a hot one ages)
    ``grad``     per K of core-to-surface gradient (the benchmark's gradient metric) plus
                 ``grad_viol`` per K^2 above ``grad_soft_K``
    ``soh``      per unit of Arrhenius aging severity of the core temperature (1 at 25 degC;
                 the C-rate factor is left out: the controller cannot change the current)
    ``pmv``      per PMV^2 (the comfort RMSE; PMV not clipped to the scale) plus ``pmv_viol``
                 per PMV^2 outside the band
    ``co2``      per unit of rebreathed fraction (the health dose) plus ``co2_viol`` per
                 (100 ppm)^2 above ``co2_soft_ppm`` (keeps the peak down)
    ``move``     per ||u_k - u_{k-1}||^2
    ``fog``      per K^2 of predicted fog margin below the shield's ``fog_guard_K`` (on the
                 PMV steps of the first ``FOG_STEPS``; the shield's G4 is the hard guard, this
                 lets the plan see it coming)

    The values were chosen on development seeds 100-104, disjoint from the evaluation seeds
    0-14 (:data:`openev.experiments.DESIGN_STEPS` records the selection, ``make design`` reruns
    it into ``results/tables/tab10c_mpc_design``).
    """

    energy: float = 800.0
    t_batt: float = 10.0
    t_batt_soft_K: float = c_to_k(35.0).item()
    t_batt_soft_min_K: float = c_to_k(5.0).item()
    t_batt_cold: float = 0.5
    grad: float = 80.0  # 20 before the design step grad_80 (experiments.DESIGN_STEPS)
    grad_viol: float = 20.0
    grad_soft_K: float = 1.0
    soh: float = 0.2
    pmv: float = 5.0
    pmv_viol: float = 60.0
    co2: float = 100.0
    co2_viol: float = 2.0
    co2_soft_ppm: float = 750.0
    move: float = 0.2
    fog: float = 50.0


def cost_params(p: PlantParams) -> tuple:
    """The parameters :func:`stage_cost` reads (members of one :meth:`CEMMPC.act_batch` share them)."""
    return (p.battery, p.heat_pump, p.comfort, p.air, p.guards.pmv_band, p.guards.fog_guard_K, p.cabin, p.body,
            p.reference)


def stage_cost(xs, us, u_prev, d, obs: Observation, w: CostWeights, pmv_stride: int = PMV_STRIDE,
               fog_steps: int = FOG_STEPS) -> np.ndarray:
    """Cost J of each candidate: states ``xs[N, H+1, 8]``, commands ``us[N, H, 5]``, previous
    command ``u_prev[5]`` or ``[N, 5]``, forecast ``d[H, 10]`` or ``[N, H, 10]``.  PMV (and the fog
    margin) are evaluated on every ``pmv_stride``-th step and weighted by it: the MPC's horizon uses
    :data:`PMV_STRIDE`, a single step (the environment's reward) must pass 1; the fog margin on the
    first ``fog_steps`` steps.  Compiled, candidate by candidate (:func:`_stage_cost_rows`)."""
    if pmv_stride < 1:
        raise ValueError(f"pmv_stride must be a positive integer, got {pmv_stride}")
    xs, us = np.asarray(xs, dtype=float), np.asarray(us, dtype=float)
    n, h = us.shape[:2]
    if xs.shape[:2] != (n, h + 1):
        raise ValueError(f"stage_cost: states {xs.shape} do not match commands {us.shape} (need [N, H+1, 8])")
    d = np.asarray(d, dtype=float)
    d = np.broadcast_to(d, (n,) + d.shape[-2:])
    u0 = np.broadcast_to(np.asarray(u_prev, dtype=float).reshape(-1, N_U), (n, N_U))
    out = np.empty(n)
    _stage_cost_rows(xs, us, u0, d, compiled_params(obs.params), compiled_record(w), float(obs.scenario.met),
                     float(obs.scenario.clo), int(pmv_stride), max(fog_steps // pmv_stride, 1), out)
    return out


@numba.njit(cache=True)
def _stage_cost_rows(xs, us, u_prev, d, pv, wv, met, clo, stride, n_fog, out):
    """:func:`stage_cost` of each row into ``out``: per step the HVAC energy, the pack's temperature,
    gradient and aging, the CO2 dose and peak, the move from the previous command; on every
    ``stride``-th step PMV (unclipped: beyond the +-3 ends of the scale it keeps growing, so a
    hot-soaked cabin still shows the planner which way is better) and, on the first ``n_fog`` of
    those, the windshield's fog margin below the guard (the next two minutes: fog builds in
    seconds; the shield guards it), each weighted by ``stride``."""
    p, w = pv[0], wv[0]
    b, hp = p.battery, p.heat_pump
    for r in range(us.shape[0]):
        j, j_pmv = 0.0, 0.0
        for k in range(us.shape[1]):
            x, u, dk = xs[r, k + 1], us[r, k], d[r, k]
            cooling = heatpump.is_cooling(dk[1], hp)
            p_comp, p_blow, p_pump = heatpump.electrical_power_W(u[0], u[1], u[2], cooling, hp)
            j += w.energy * (p_comp + p_blow + p_pump) * CONTROL_DT_S / J_PER_KWH
            t_batt = battery.mean_temperature(x[1], x[2], b)
            grad = abs(x[1] - x[2])
            j += w.t_batt * max(t_batt - w.t_batt_soft_K, 0.0) ** 2
            j += w.t_batt_cold * max(w.t_batt_soft_min_K - t_batt, 0.0) ** 2
            j += w.grad * grad + w.grad_viol * max(grad - w.grad_soft_K, 0.0) ** 2
            j += w.soh * battery.aging_severity(x[1], 0.0, b)
            j += w.co2 * air.rebreathed_fraction(x[5], p.air)
            j += w.co2_viol * (max(x[5] - w.co2_soft_ppm, 0.0) / 100.0) ** 2
            for i in range(u.shape[0]):
                du = u[i] - (u_prev[r, i] if k == 0 else us[r, k - 1, i])
                j += w.move * du * du
            if (k + 1) % stride == 0:
                t_rad, v = comfort.cabin_comfort_inputs(x[4], x[6], u[1], p.comfort)
                rh = plant.cabin_relative_humidity_pct(x[3], x[7], dk[9])
                pmv = comfort.pmv_scalar(x[3] - ZERO_C_K, t_rad - ZERO_C_K, v, rh, met, clo)
                j_pmv += stride * (w.pmv * pmv ** 2 + w.pmv_viol * max(abs(pmv) - p.guards.pmv_band, 0.0) ** 2)
                if k // stride < n_fog:
                    fog = max(p.guards.fog_guard_K - plant.fog_margin(x, u, dk, p), 0.0)
                    j_pmv += stride * w.fog * fog * fog
        out[r] = j + j_pmv


def trajectory_cost(frame, scenario, params: PlantParams, w: CostWeights | None = None) -> float:
    """The objective J of a realized episode: :func:`stage_cost` on its 1 s frame sampled at the
    control instants (PMV and the fog margin at every one), the commands held over each control
    step, the first move from zero commands (where an episode starts); the sum of the environment's
    step costs over the episode.  What the MPC minimises in prediction, scored on what happened: the one objective both
    controllers' designs are judged by on development trips."""
    from ..vocabulary import DISTURBANCES, INPUTS, STATES

    k = np.arange(0, len(frame) - 1, int(CONTROL_DT_S))
    xs = frame[list(STATES)].to_numpy()[np.append(k, len(frame) - 1)]
    us = frame[list(INPUTS)].to_numpy()[k]
    d = frame[list(DISTURBANCES)].to_numpy()[k]
    u_prev = np.zeros(N_U)  # what an episode starts from (openev.episode.EpisodeLoop)
    obs = Observation(0.0, xs[0], np.zeros(4), d[0], u_prev, scenario, params)
    return float(stage_cost(xs[None], us[None], u_prev, d, obs, w or CostWeights(), pmv_stride=1,
                            fog_steps=len(k))[0])
