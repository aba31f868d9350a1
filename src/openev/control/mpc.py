"""The shielded cross-entropy-method MPC over any prediction model."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import draws
from ..models import rollout
from ..params import PlantParams
from ..physics import heatpump
from ..vocabulary import N_U, N_X, TEMPS, Observation
from .cost import CostWeights, cost_params, stage_cost
from .rule_based import RuleBased
from .shield import Shield


def structured_proposals(mean: np.ndarray, lo: np.ndarray, c: "MPCConfig") -> np.ndarray:
    """Deterministic candidate plans added to each CEM iteration's random samples.

    With ``bound_proposals``: the mean plan with one input held at its lower or upper bound
    over the whole horizon (thermal optima often sit on a bound -- full compressor in a
    pull-down, the fresh-air floor in a cold cabin -- which random perturbations of a
    six-block plan rarely reach in every block at once).  With ``step_proposals > 0``: the
    mean with one input shifted by +-that amount over the horizon (a coordinate step).
    ``mean[..., H, 5]`` (one plan, or one per MPC of a batch); returns ``[..., M, H, 5]``, ``M`` = 10
    per kind enabled.
    """
    base = np.clip(mean, lo, 1.0)
    out = []
    for j in range(N_U):
        if c.bound_proposals:
            for bound in (lo[j], 1.0):
                p = base.copy()
                p[..., j] = bound
                out.append(p)
        if c.step_proposals > 0.0:
            for sgn in (-1.0, 1.0):
                p = base.copy()
                p[..., j] = np.clip(p[..., j] + sgn * c.step_proposals, lo[j], 1.0)
                out.append(p)
    return np.stack(out, axis=-3) if out else np.empty(mean.shape[:-2] + (0,) + mean.shape[-2:])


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
    """Means of ``a[..., H, 5]`` over consecutive blocks of ``block`` steps (last block shorter)."""
    h = a.shape[-2]
    n = -(-h // block)
    return np.stack([a[..., i * block:(i + 1) * block, :].mean(axis=-2) for i in range(n)], axis=-2)


@dataclass(frozen=True)
class MPCConfig:
    """The CEM planner's sampling budget, actuator floors, structured candidates and cost weights."""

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
        self.offset = np.zeros(N_X)  # disturbance estimate (offset-free prediction)
        self._x_pred = None  # the model's prediction of this step's outcome
        # the shadow production controller of the baseline proposal (its PI integral and
        # hysteresis states follow this MPC's closed loop)
        self._baseline = RuleBased() if self.cfg.baseline_proposal else None

    def _update_offset(self, obs: Observation) -> None:
        g = self.cfg.offset_gain
        if g > 0.0 and self._x_pred is not None:
            err = np.zeros(N_X)
            err[TEMPS] = obs.x[TEMPS] - self._x_pred[TEMPS]
            self.offset = (1.0 - g) * self.offset + g * err

    @property
    def forecast_horizon(self) -> int:
        """Control steps of disturbance preview it plans on (an episode gives it a Forecaster of this horizon)."""
        return self.cfg.horizon

    def act(self, obs: Observation, forecast) -> np.ndarray:
        return self.act_batch([self], [obs], [forecast])[0]

    def _warm_start(self, obs: Observation, forecast) -> np.ndarray:
        """Shift the previous mean and best plan by one step; returns the horizon's forecast ``[H, 8]``."""
        h = self.cfg.horizon
        if forecast is None:
            raise ValueError("CEMMPC needs a forecast of the disturbances, got None: run it through "
                             "episode.run_episode (which gives a planning controller the benchmark's Forecaster) or "
                             "pass an explicit one, e.g. persistence np.repeat(obs.d[None], horizon, axis=0)")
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
        return np.where(heatpump.is_cooling(d[:, 1], p.heat_pump), c.fresh_flow_min, heating)

    @staticmethod
    def _candidates(mpcs, mean, sigma, best_plan, lo, q_min, u_base=None) -> np.ndarray:
        """One CEM iteration's plans ``[B, samples, H, 5]`` of the members ``mpcs``, each member's
        noise drawn from its own stream; ``mean``, ``sigma``, ``best_plan`` are ``[B, H, 5]``,
        ``q_min[B, H]`` the outside-air flow floor (:meth:`flow_floor`), ``u_base[B, 5]`` the
        shadow rule-based commands (``None``: no baseline proposal)."""
        c = mpcs[0].cfg
        h = c.horizon
        n_blocks = -(-h // c.block)
        noise = np.stack([draws.normal(m.rng, (c.samples, n_blocks, N_U)) for m in mpcs])
        noise = np.repeat(noise, c.block, axis=2)[:, :, :h]
        plans = np.clip(mean[:, None] + sigma[:, None] * noise, lo, 1.0)
        plans[:, 0] = np.clip(mean, lo, 1.0)
        plans[:, 1] = np.clip(best_plan, lo, 1.0)
        props = structured_proposals(mean, lo, c)
        n_p = props.shape[1]
        plans[:, 2:2 + n_p] = props
        if u_base is not None:
            plans[:, 2 + n_p] = np.clip(u_base, lo, 1.0)[:, None, :]
        if np.any(q_min > 0.0):
            fresh_flow_floor(plans, q_min[:, None, :])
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
            if (o.time_s != o0.time_s or (o.scenario.key, o.scenario.met, o.scenario.clo)
                    != (o0.scenario.key, o0.scenario.met, o0.scenario.clo) or cost_params(o.params) != cost_params(o0.params)):
                raise ValueError("act_batch: the members must be at the same instant of one scenario (its trips may "
                                 "differ, not the occupants' activity and clothing) and share the parameters of the "
                                 "cost (battery, heat pump, comfort, air, PMV band, fog guard, cabin, body, reference)")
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
        q_min = np.stack([m.flow_floor(d[b], o.params) for b, (m, o) in enumerate(zip(mpcs, observations))])
        mean = np.stack([m.mean for m in mpcs])  # [B, H, 5]
        sigma = np.full((n_mem, h, N_U), c.sigma0)
        best_j, best_plan = np.full(n_mem, np.inf), np.stack([m.best for m in mpcs])
        u_base = np.stack(u_base) if c.baseline_proposal else None
        iters = c.first_iterations if o0.time_s == 0 else c.iterations
        rows = np.arange(n_mem)
        for it in range(iters):
            plans = CEMMPC._candidates(mpcs, mean, sigma, best_plan, lo, q_min, u_base)  # [B, N, H, 5]
            xs = rollout(m0.model, x0, plans.reshape(n_mem * n, h, N_U), dd, bias=bias)
            j_all = stage_cost(xs, plans.reshape(n_mem * n, h, N_U), u_prev, dd, o0, c.weights)
            j_all = np.where(np.isfinite(j_all), j_all, np.inf).reshape(n_mem, n)
            if not np.isfinite(j_all).any():
                raise FloatingPointError(f"MPC {m0.name!r}: every candidate plan's predicted cost is non-finite at "
                                         f"t = {o0.time_s:g} s (the prediction model {m0.model.name!r} diverged)")
            order = np.argsort(j_all, axis=1, kind="stable")  # each member's candidates, cheapest first
            j_min = j_all[rows, order[:, 0]]
            better = j_min < best_j
            best_j = np.where(better, j_min, best_j)
            best_plan = np.where(better[:, None, None], plans[rows, order[:, 0]], best_plan)
            el = plans[rows[:, None], order[:, :c.elites]]  # [B, elites, H, 5]
            mean = (1.0 - c.smoothing) * el.mean(axis=1) + c.smoothing * mean
            s = np.maximum(el.std(axis=1), c.sigma_min)
            sigma = np.repeat(_block_mean(s, c.block), c.block, axis=1)[:, :h]
        out = []
        for b, (m, o) in enumerate(zip(mpcs, observations)):
            m.mean, m.best = mean[b].copy(), best_plan[b].copy()
            u, fired = m.shield.apply(best_plan[b][0], o, d[b])
            m._info = {"shield": float(fired), "cost": float(best_j[b])}
            if c.offset_gain > 0.0:
                m._info["offset_air_K"] = float(m.offset[3])
            out.append(u)
        if c.offset_gain > 0.0:  # what the model expects of the applied commands (no estimate added);
            # one member at a time: a one-row product may round differently from a many-row one
            for b, (m, o) in enumerate(zip(mpcs, observations)):
                m._x_pred = rollout(m0.model, o.x[None], out[b][None, None], d[b:b + 1, :1])[0, 1]
        return out

    def step_info(self) -> dict[str, float]:
        return dict(self._info)
