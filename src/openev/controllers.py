"""Controllers: a production-like rule-based baseline, a shielded CEM-MPC, and the forecaster.

Every controller implements :class:`openev.episode.Controller` (``act(observation,
forecast) -> u``, optional ``reset(scenario, seed)``); a controller that also has
``step_info()`` returns a dict of scalars per control step, which :func:`run_episode`
writes into the episode frame (the MPC logs its shield interventions and cost this way).

Rule-based controller (no preview), rule by rule
------------------------------------------------
R1  Mode: cooling at and above the plant's switch ambient (15 degC), heating below (the HVAC
    ECU's valve logic; the controller only commands magnitudes).
R2  Cabin: a PI thermostat on the cabin-air error to the setpoint (cooling: T - T_set,
    heating: T_set - T) gives a demand d_cab in [0, 1] (gain 0.25 /K, integral time 300 s,
    anti-windup by clamping).
R3  Blower: staged on the demand, u_blow = 0.25 + 0.75 d_cab (full blower in pull-down).
R4  Battery: hysteresis on the pack temperature.  Cooling on above 35 degC, off below
    32 degC; heating on below 5 degC, off above 10 degC.  Pump 1.0 while conditioning, 0.3
    otherwise (circulation keeps the cell gradient down).
R5  Shared capacity, fixed priority: the battery share is 0.3 when the pack asks for
    conditioning and 0.7 (battery first) above the 38 degC guard; 0 otherwise.  The
    compressor runs at max(d_cab, 0.6 while the pack is conditioned).
R6  Fresh air: a fixed minimum of 20 %, raised to 70 % by a CO2 trigger above 1100 ppm until
    CO2 falls below 900 ppm.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import battery, comfort, plant, surrogates
from .episode import CONTROL_DT_S, Observation
from .params import PlantParams
from .units import c_to_k

N_U = plant.N_U
PMV_STRIDE = 2  # the MPC cost evaluates PMV on every PMV_STRIDE-th horizon step


# --------------------------------------------------------------------------- rule-based
@dataclass
class RuleBasedConfig:
    kp_per_K: float = 0.25
    ti_s: float = 300.0
    blow_min: float = 0.25
    batt_cool_on_K: float = c_to_k(35.0).item()
    batt_cool_off_K: float = c_to_k(32.0).item()
    batt_heat_on_K: float = c_to_k(5.0).item()
    batt_heat_off_K: float = c_to_k(10.0).item()
    pump_idle: float = 0.3
    share_batt: float = 0.3
    share_batt_first: float = 0.7
    comp_batt: float = 0.6
    fresh_min: float = 0.2
    fresh_co2: float = 0.7
    co2_on_ppm: float = 1100.0
    co2_off_ppm: float = 900.0


class RuleBased:
    """The production-like baseline (rules R1-R6 of the module docstring)."""

    name = "rule_based"

    def __init__(self, config: RuleBasedConfig | None = None):
        self.cfg = config or RuleBasedConfig()
        self.reset()

    def reset(self, scenario=None, seed=None):
        self.integral = 0.0
        self.batt_on = False
        self.co2_on = False

    def act(self, obs: Observation, forecast=None) -> np.ndarray:
        c, p = self.cfg, obs.params
        soc, t_batt, t_cab, co2 = obs.y
        t_amb = obs.d[1]
        cooling = t_amb >= p.heat_pump.t_mode_switch_K
        err = (t_cab - obs.scenario.t_set_K) if cooling else (obs.scenario.t_set_K - t_cab)
        # R2: PI with clamping anti-windup
        raw = c.kp_per_K * (err + self.integral / c.ti_s)
        if 0.0 < raw < 1.0 or (raw >= 1.0 and err < 0) or (raw <= 0.0 and err > 0):
            self.integral += err * CONTROL_DT_S
        d_cab = float(np.clip(c.kp_per_K * (err + self.integral / c.ti_s), 0.0, 1.0))
        # R4: battery hysteresis
        if cooling:
            if t_batt > c.batt_cool_on_K:
                self.batt_on = True
            elif t_batt < c.batt_cool_off_K:
                self.batt_on = False
        else:
            if t_batt < c.batt_heat_on_K:
                self.batt_on = True
            elif t_batt > c.batt_heat_off_K:
                self.batt_on = False
        # R5: fixed priority for the shared capacity
        if self.batt_on:
            first = cooling and t_batt >= p.guards.t_batt_guard_K
            s_batt = c.share_batt_first if first else c.share_batt
            u_comp = max(d_cab, c.comp_batt)
            u_pump = 1.0
        else:
            s_batt, u_comp, u_pump = 0.0, d_cab, c.pump_idle
        # R6: fresh air with a CO2 trigger
        if co2 > c.co2_on_ppm:
            self.co2_on = True
        elif co2 < c.co2_off_ppm:
            self.co2_on = False
        f_fresh = c.fresh_co2 if self.co2_on else c.fresh_min
        u_blow = c.blow_min + (1.0 - c.blow_min) * d_cab  # R3
        return np.array([u_comp, u_blow, u_pump, f_fresh, s_batt])


# --------------------------------------------------------------------------- forecaster
@dataclass
class Forecaster:
    """The one disturbance preview every MPC gets: the route's traction power and the weather.

    For the next ``horizon`` control steps it gives the 10 s means of the true disturbances
    with seeded errors that grow with lead time: traction power x (1 + e_p), e_p ~ N(0,
    ``p_rel``) per trip and lead-dependent; ambient + N(0, ``t_amb_K`` sqrt(lead / 1 h));
    irradiance x (1 + N(0, ``sun_rel``)).  Occupancy is known.  Past the end of the trip
    the last value is held.
    """

    horizon: int = 30
    p_rel: float = 0.10
    t_amb_K: float = 1.0
    sun_rel: float = 0.10
    blocks: np.ndarray | None = field(default=None, repr=False)

    def reset(self, scenario, seed: int, dist) -> None:
        k = int(CONTROL_DT_S)
        d = dist[list(plant.DISTURBANCES)].to_numpy()
        n = (len(d) - 1) // k + 1
        pad = np.concatenate([d[:-1], np.repeat(d[-1:], n * k - (len(d) - 1), axis=0)])
        self.blocks = pad[:n * k].reshape(n, k, plant.N_D).mean(axis=1)
        rng = scenario.rng(seed, "forecast")
        self.err_p = self.p_rel * rng.standard_normal(n + self.horizon)
        self.err_t = self.t_amb_K * rng.standard_normal()
        self.err_s = self.sun_rel * rng.standard_normal()

    def forecast(self, k0: int) -> np.ndarray:
        """Disturbances ``[horizon, 4]`` of the control steps starting at second ``k0``."""
        if self.blocks is None:
            raise RuntimeError("call reset(scenario, seed, disturbances) first")
        j0 = int(k0 // CONTROL_DT_S)
        idx = np.minimum(j0 + np.arange(self.horizon), len(self.blocks) - 1)
        f = self.blocks[idx].copy()
        lead = np.arange(self.horizon) * CONTROL_DT_S / 3600.0
        f[1:, 0] *= 1.0 + self.err_p[j0 + 1:j0 + self.horizon] * np.sqrt(lead[1:] / lead[-1])
        f[:, 1] += self.err_t * np.sqrt(lead)
        f[:, 2] = np.maximum(f[:, 2] * (1.0 + self.err_s * np.sqrt(lead / lead[-1])), 0.0)
        f[0] = self.blocks[j0]  # the current step's disturbances are measured
        return f


# --------------------------------------------------------------------------- cost and shield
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


@dataclass(frozen=True)
class ShieldConfig:
    """State-triggered guards applied to every proposed command (thresholds in GuardParams)."""

    fresh_min_guard: float = 0.6  # G1: fresh-air fraction above the CO2 guard
    blow_min_guard: float = 0.4
    comp_min_batt: float = 0.6  # G3: pack above its guard: compressor, pump and share floors
    share_min_batt: float = 0.5
    share_min_batt_cold: float = 0.3
    share_min_batt_cold_late: float = 0.5  # G3 in the last comfort_lead_s of the allowance, pack still too cold
    comfort_margin_K: float = 2.0  # G2: within this of a hard cabin limit (one control step of headroom)
    comp_min_comfort: float = 0.9
    fresh_max_comfort: float = 0.3
    comfort_lead_s: float = 300.0  # G2 acts this long before the pull-down allowance ends


class Shield:
    """Auditable guards; :meth:`apply` returns the safe command and a bitmask of guards fired.

    G1 CO2      CO2 >= guard: fresh air >= 0.6 and blower >= 0.4
    G2 comfort  from 300 s before the end of the pull-down allowance (so that the cabin is
                inside its limits when they start to count), cabin within 2 K of a hard limit on the wrong
                side: compressor >= 0.9, blower >= 0.6, fresh air <= 0.3 (unless G1 fires)
                and the battery share capped at 0.5 (unless G3 fires)
    G3 pack     pack >= guard in cooling: compressor >= 0.6, pump = 1, battery share >= 0.5;
                pack <= its low limit in heating: compressor >= 0.6, pump = 1, share >= 0.3, and
                from 300 s before the end of the pull-down allowance (when the low limit starts
                to count) full compressor and share >= 0.5, so that the pack is above the limit in time
    """

    BITS = {"co2": 1, "comfort": 2, "pack": 4}

    def __init__(self, config: ShieldConfig | None = None):
        self.cfg = config or ShieldConfig()

    def apply(self, u: np.ndarray, obs: Observation) -> tuple[np.ndarray, int]:
        c, g = self.cfg, obs.params.guards
        u = np.array(u, dtype=float)
        soc, t_batt, t_cab, co2 = obs.y
        cooling = obs.d[1] >= obs.params.heat_pump.t_mode_switch_K
        fired = 0
        if co2 >= g.co2_guard_ppm:
            u[3] = max(u[3], c.fresh_min_guard)
            u[1] = max(u[1], c.blow_min_guard)
            fired |= self.BITS["co2"]
        pack = (cooling and t_batt >= g.t_batt_guard_K) or (not cooling and t_batt <= g.t_batt_min_K)
        if obs.time_s >= g.pulldown_s - c.comfort_lead_s and ((cooling and t_cab >= g.t_cab_max_K - c.comfort_margin_K)
                                          or (not cooling and t_cab <= g.t_cab_min_K + c.comfort_margin_K)):
            u[0] = max(u[0], c.comp_min_comfort)
            u[1] = max(u[1], 0.6)
            if not fired & self.BITS["co2"]:
                u[3] = min(u[3], c.fresh_max_comfort)
            if not pack:
                u[4] = min(u[4], 0.5)
            fired |= self.BITS["comfort"]
        if pack:
            late_cold = not cooling and obs.time_s >= g.pulldown_s - c.comfort_lead_s
            u[0] = 1.0 if late_cold else max(u[0], c.comp_min_batt)
            u[2] = 1.0
            u[4] = max(u[4], c.share_min_batt if cooling else
                       (c.share_min_batt_cold_late if late_cold else c.share_min_batt_cold))
            fired |= self.BITS["pack"]
        return np.clip(u, 0.0, 1.0), fired


def hvac_power_W(u: np.ndarray, cooling, p: PlantParams) -> np.ndarray:
    """Electrical HVAC power [W] of commands ``u[..., 5]`` (compressor + blower + pump)."""
    hp = p.heat_pump
    p_max = np.where(cooling, hp.p_comp_max_W, hp.p_heat_max_W)
    return p_max * u[..., 0] + hp.p_blow_max_W * u[..., 1] ** 3 + hp.p_pump_max_W * u[..., 2] ** 3


def _cost_params(p: PlantParams) -> tuple:
    """The parameters :func:`stage_cost` reads (members of one :meth:`CEMMPC.act_batch` share them)."""
    return p.battery, p.heat_pump, p.comfort, p.air, p.guards.pmv_band


def stage_cost(xs, us, u_prev, d, obs: Observation, w: CostWeights) -> np.ndarray:
    """Cost J of each candidate: states ``xs[N, H+1, 6]``, commands ``us[N, H, 5]``, previous
    command ``u_prev[5]`` or ``[N, 5]``, forecast ``d[H, 4]`` or ``[N, H, 4]``."""
    p, s = obs.params, obs.scenario
    b, air = p.battery, p.air
    x = xs[:, 1:]
    cooling = d[..., 1] >= p.heat_pump.t_mode_switch_K
    e_kwh = hvac_power_W(us, cooling, p) * CONTROL_DT_S / 3.6e6
    t_batt = (b.c_core_J_K * x[..., 1] + b.c_surf_J_K * x[..., 2]) / b.c_total_J_K
    grad = np.abs(x[..., 1] - x[..., 2])
    j = w.energy * e_kwh
    j += w.t_batt * np.maximum(t_batt - w.t_batt_soft_K, 0.0) ** 2
    j += w.t_batt_cold * np.maximum(w.t_batt_soft_min_K - t_batt, 0.0) ** 2
    j += w.grad * grad + w.grad_viol * np.maximum(grad - w.grad_soft_K, 0.0) ** 2
    j += w.soh * battery.aging_severity(x[..., 1], 0.0, b)
    # PMV on every other step (the cabin moves little in 10 s; PMV is the costliest term),
    # unclipped: beyond the +-3 ends of the scale it keeps growing, so a hot-soaked cabin
    # still shows the planner which way is better
    xc, uc = x[:, PMV_STRIDE - 1::PMV_STRIDE], us[:, PMV_STRIDE - 1::PMV_STRIDE]
    t_rad, v = comfort.cabin_comfort_inputs(xc[..., 3], xc[..., 4], uc[..., 1], p.comfort)
    pmv = comfort.pmv_ppd(xc[..., 3], t_rad, v, s.rh_pct, s.met, s.clo)[0]
    j_pmv = PMV_STRIDE * (w.pmv * pmv ** 2 + w.pmv_viol * np.maximum(np.abs(pmv) - p.guards.pmv_band, 0.0) ** 2)
    j += w.co2 * comfort.rebreathed_fraction(x[..., 5], air)
    j += w.co2_viol * (np.maximum(x[..., 5] - w.co2_soft_ppm, 0.0) / 100.0) ** 2
    u0 = np.broadcast_to(np.asarray(u_prev, dtype=float).reshape(-1, 1, N_U), (len(us), 1, N_U))
    du = np.diff(np.concatenate([u0, us], axis=1), axis=1)
    j += w.move * (du ** 2).sum(axis=2)
    return j.sum(axis=1) + j_pmv.sum(axis=1)


# --------------------------------------------------------------------------- CEM-MPC
def structured_proposals(mean: np.ndarray, lo: np.ndarray, c: "MPCConfig") -> np.ndarray:
    """Deterministic candidate plans added to each CEM iteration's random samples.

    With ``bound_proposals``: the mean plan with one input held at its lower or upper bound
    over the whole horizon (thermal optima often sit on a bound -- full compressor in a
    pull-down, the fresh-air floor in a cold cabin -- which random perturbations of a
    six-block plan rarely reach in every block at once).  With ``step_proposals > 0``: the
    mean with one input shifted by +-that amount over the horizon (a coordinate step).
    Returns ``[M, H, 5]``, ``M`` = 10 per kind enabled.
    """
    out = []
    base = np.clip(mean, lo, 1.0)
    for j in range(N_U):
        if c.bound_proposals:
            for bound in (lo[j], 1.0):
                p = base.copy()
                p[:, j] = bound
                out.append(p)
        if c.step_proposals > 0.0:
            for sgn in (-1.0, 1.0):
                p = base.copy()
                p[:, j] = np.clip(p[:, j] + sgn * c.step_proposals, lo[j], 1.0)
                out.append(p)
    return np.array(out).reshape(-1, *mean.shape)


def fresh_flow_floor(plans: np.ndarray, q_min) -> np.ndarray:
    """Raise the commands ``plans[..., H, 5]`` in place so that the outside-air flow, blower x fresh
    fraction (in units of the blower's maximum flow), is at least ``q_min`` (a scalar or one per
    step ``[H]``): blower first to ``q_min``, then the fresh fraction to ``q_min / blower``."""
    q = np.broadcast_to(q_min, plans.shape[:-1])
    plans[..., 1] = np.maximum(plans[..., 1], q)
    need = np.divide(q, plans[..., 1], out=np.zeros(plans.shape[:-1]), where=plans[..., 1] > 0.0)
    plans[..., 3] = np.minimum(np.maximum(plans[..., 3], need), 1.0)
    return plans


def _block_mean(a: np.ndarray, block: int) -> np.ndarray:
    """Means of ``a[H, ...]`` over consecutive blocks of ``block`` rows (last block shorter)."""
    n = -(-len(a) // block)
    return np.stack([a[i * block:(i + 1) * block].mean(axis=0) for i in range(n)])


@dataclass(frozen=True)
class MPCConfig:
    horizon: int = 30  # control steps (5 min)
    samples: int = 64
    elites: int = 8
    iterations: int = 3
    sigma0: float = 0.3
    sigma_min: float = 0.03
    smoothing: float = 0.2  # new mean = (1 - a) elite mean + a old mean
    block: int = 5  # sampled perturbations are constant over blocks of this many steps
    fresh_min: float = 0.2  # minimum outside-air fraction (the production floor R6 also keeps)
    pump_min: float = 0.3  # minimum coolant pump command (the idle circulation R4 also keeps)
    # minimum outside-air flow as a fraction of the blower's maximum flow (ventilation codes set
    # an outside-air rate, not a fraction): 0.22 = the production floor at full blower + 10 %
    fresh_flow_min: float = 0.22
    # ... in heating mode (None: the same as fresh_flow_min).  Outside air is dearest in the
    # cold: at -22 degC each 0.01 of floor is ~67 W of heat; 0.18 is still 22 L/s (notebook 08)
    fresh_flow_min_heating: float | None = 0.18
    # offset-free prediction: the disturbance estimate b of the four temperatures is an
    # exponential average of the one-step prediction errors with this weight on the newest
    # (0: no estimate); every rollout step adds it, x' = f(x, u, d) + b.  Added for
    # plant-model mismatch (a weaker COP than the model's costs comfort without it)
    offset_gain: float = 0.3
    first_iterations: int = 8  # iterations of the very first decision (no warm start yet)
    bound_proposals: bool = True  # each iteration, also try the mean with one input held at a bound
    step_proposals: float = 0.1  # ... and the mean with one input shifted by +-this over the horizon
    # ... and the rule-based controller's command of this instant held over the horizon (a
    # shadow RuleBased on the MPC's own observations): a plan the production logic would run
    # is always among the candidates, so the chosen plan never costs more under the model
    baseline_proposal: bool = True
    weights: CostWeights = field(default_factory=CostWeights)

    def __post_init__(self):
        if not 0.0 <= self.offset_gain <= 1.0:
            raise ValueError(f"offset_gain={self.offset_gain} must lie in [0, 1] (the weight of the newest prediction error)")
        for name in ("fresh_flow_min", "fresh_flow_min_heating"):
            q = getattr(self, name)
            if q is not None and not 0.0 <= q <= 1.0:
                raise ValueError(f"{name}={q} must lie in [0, 1] (a fraction of the blower's maximum flow)")
        n_struct = (2 + 2 * N_U * (int(self.bound_proposals) + int(self.step_proposals > 0.0))
                    + int(self.baseline_proposal))
        if self.samples < n_struct + self.elites:
            raise ValueError(f"samples={self.samples} leaves too few random plans: need at least "
                             f"{n_struct} structured candidates + {self.elites} elites")


class CEMMPC:
    """Receding-horizon cross-entropy planner over any :class:`PredictionModel`, shielded.

    Each control step: sample ``samples`` plans ``[H, 5]`` from a Gaussian around the mean
    (the previous plan shifted by one step), clip to the actuator envelope, roll them out
    with the prediction model on the forecast, keep the ``elites`` cheapest, refit mean and
    standard deviation, ``iterations`` times; apply the first command of the best plan
    through the :class:`Shield`.  The mean plan, the previous best (shifted), the
    :func:`structured_proposals` of the current mean and (``baseline_proposal``) the
    rule-based command of this instant held over the horizon are always among the candidates.
    """

    def __init__(self, model, config: MPCConfig | None = None, shield: Shield | None = None,
                 name: str | None = None):
        self.model = model
        self.cfg = config or MPCConfig()
        self.shield = shield if shield is not None else Shield()
        self.name = name or f"mpc_{model.name}"
        self._info: dict[str, float] = {}
        self.mean = None

    def reset(self, scenario, seed):
        self.rng = scenario.rng(seed, "mpc")
        self.mean = None
        self.best = None
        self.offset = np.zeros(plant.N_X)  # disturbance estimate (offset-free prediction)
        self._x_pred = None  # the model's prediction of this step's outcome
        # the shadow production controller of the baseline proposal (its PI integral and
        # hysteresis states follow this MPC's closed loop)
        self._baseline = RuleBased() if self.cfg.baseline_proposal else None

    def _update_offset(self, obs: Observation) -> None:
        g = self.cfg.offset_gain
        if g > 0.0 and self._x_pred is not None:
            err = np.zeros(plant.N_X)
            err[surrogates.TEMPS] = obs.x[surrogates.TEMPS] - self._x_pred[surrogates.TEMPS]
            self.offset = (1.0 - g) * self.offset + g * err

    def act(self, obs: Observation, forecast) -> np.ndarray:
        return self.act_batch([self], [obs], [forecast])[0]

    def _warm_start(self, obs: Observation, forecast) -> np.ndarray:
        """Shift the previous mean and best plan by one step; returns the horizon's forecast ``[H, 4]``."""
        h = self.cfg.horizon
        if forecast is None:
            forecast = np.repeat(obs.d[None], h, axis=0)
        d = np.asarray(forecast, dtype=float)[:h]
        if len(d) < h:
            d = np.concatenate([d, np.repeat(d[-1:], h - len(d), axis=0)])
        if self.mean is None:
            self.mean = np.tile(obs.u_prev if obs.time_s > 0 else np.full(N_U, 0.5), (h, 1))
            self.best = self.mean.copy()
        else:
            self.mean = np.concatenate([self.mean[1:], self.mean[-1:]])
            self.best = np.concatenate([self.best[1:], self.best[-1:]])
        return d

    def flow_floor(self, d: np.ndarray, p: PlantParams) -> np.ndarray:
        """The outside-air flow floor of each horizon step ``[H]`` on the forecast ``d[H, 4]`` (by HVAC mode)."""
        c = self.cfg
        heating = c.fresh_flow_min if c.fresh_flow_min_heating is None else c.fresh_flow_min_heating
        return np.where(d[:, 1] >= p.heat_pump.t_mode_switch_K, c.fresh_flow_min, heating)

    def _candidates(self, mean, sigma, best_plan, lo, q_min, u_base=None) -> np.ndarray:
        """One CEM iteration's plans ``[samples, H, 5]``, drawn from this controller's own stream;
        ``q_min[H]`` is the outside-air flow floor (:meth:`flow_floor`), ``u_base[5]`` the
        shadow rule-based command (``None``: no baseline proposal)."""
        c = self.cfg
        h = c.horizon
        n_blocks = -(-h // c.block)
        noise = np.repeat(self.rng.standard_normal((c.samples, n_blocks, N_U)), c.block, axis=1)[:, :h]
        plans = np.clip(mean + sigma * noise, lo, 1.0)
        plans[0] = np.clip(mean, lo, 1.0)
        plans[1] = np.clip(best_plan, lo, 1.0)
        props = structured_proposals(mean, lo, c)
        plans[2:2 + len(props)] = props
        if u_base is not None:
            plans[2 + len(props)] = np.clip(u_base, lo, 1.0)
        if np.any(q_min > 0.0):
            fresh_flow_floor(plans, q_min)
        return plans

    @staticmethod
    def act_batch(mpcs: list["CEMMPC"], observations: list[Observation], forecasts: list) -> list[np.ndarray]:
        """One decision of several MPCs in lock-step, their candidates rolled out and costed together.

        The members share the prediction model, the configuration, the scenario and the
        parameters the cost uses; each keeps its own warm start and random stream.  Every
        operation on a candidate is row-wise (the rollouts, the cost, PMV), so a member's
        command is bit-identical to its own :meth:`act` (a unit test holds this): batching
        only amortises numpy's per-call overhead over ``len(mpcs) * samples`` rows.
        """
        m0, o0 = mpcs[0], observations[0]
        c = m0.cfg
        for m, o in zip(mpcs[1:], observations[1:]):
            if m.model is not m0.model or m.cfg != c:
                raise ValueError("act_batch: every MPC must share one prediction model and one MPCConfig")
            if o.time_s != o0.time_s or o.scenario != o0.scenario or _cost_params(o.params) != _cost_params(o0.params):
                raise ValueError("act_batch: the members must be at the same instant of one scenario and share "
                                 "the parameters of the cost (battery, heat pump, comfort, air, PMV band)")
        n_mem, n, h = len(mpcs), c.samples, c.horizon
        d = np.stack([m._warm_start(o, f) for m, o, f in zip(mpcs, observations, forecasts)])  # [B, H, 4]
        for m, o in zip(mpcs, observations):
            m._update_offset(o)
        u_base = [m._baseline.act(o) if c.baseline_proposal else None for m, o in zip(mpcs, observations)]
        bias = np.repeat(np.stack([m.offset for m in mpcs]), n, axis=0) if c.offset_gain > 0.0 else None
        x0 = np.repeat(np.stack([o.x for o in observations]), n, axis=0)
        dd = np.repeat(d, n, axis=0)
        u_prev = np.repeat(np.stack([o.u_prev for o in observations]), n, axis=0)
        lo = np.zeros(N_U)
        lo[3] = c.fresh_min
        lo[2] = c.pump_min
        q_min = [m.flow_floor(d[b], o.params) for b, (m, o) in enumerate(zip(mpcs, observations))]
        mean = [m.mean for m in mpcs]
        sigma = [np.full((h, N_U), c.sigma0)] * n_mem
        best_j, best_plan = [np.inf] * n_mem, [m.best for m in mpcs]
        iters = c.first_iterations if o0.time_s == 0 else c.iterations
        for it in range(iters):
            plans = np.concatenate([m._candidates(mean[b], sigma[b], best_plan[b], lo, q_min[b], u_base[b]) for b, m in enumerate(mpcs)])
            xs = surrogates.rollout(m0.model, x0, plans, dd, bias=bias)
            j_all = stage_cost(xs, plans, u_prev, dd, o0, c.weights)
            j_all = np.where(np.isfinite(j_all), j_all, np.inf)
            for b in range(n_mem):
                j, pl = j_all[b * n:(b + 1) * n], plans[b * n:(b + 1) * n]
                order = np.argsort(j, kind="stable")
                if j[order[0]] < best_j[b]:
                    best_j[b], best_plan[b] = float(j[order[0]]), pl[order[0]].copy()
                el = pl[order[:c.elites]]
                mean[b] = (1.0 - c.smoothing) * el.mean(axis=0) + c.smoothing * mean[b]
                s = np.maximum(el.std(axis=0), c.sigma_min)
                sigma[b] = np.repeat(_block_mean(s, c.block), c.block, axis=0)[:h]
        out = []
        for b, (m, o) in enumerate(zip(mpcs, observations)):
            m.mean, m.best = mean[b], best_plan[b]
            u, fired = m.shield.apply(best_plan[b][0], o)
            m._info = {"shield": float(fired), "cost": best_j[b]}
            if c.offset_gain > 0.0:
                m._info["offset_air_K"] = float(m.offset[3])
            out.append(u)
        if c.offset_gain > 0.0:  # what the model expects of the applied commands (no estimate added);
            # one member at a time: a one-row product may round differently from a many-row one
            for b, (m, o) in enumerate(zip(mpcs, observations)):
                m._x_pred = surrogates.rollout(m0.model, o.x[None], out[b][None, None], d[b:b + 1, :1])[0, 1]
        return out

    def step_info(self) -> dict[str, float]:
        return dict(self._info)
