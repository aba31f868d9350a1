"""Episodes: a controller closes the loop on a plant through one scenario.

The loop is BOPTEST-like and narrow::

    plant.reset(x0)
    every control step:  u = controller.act(observation, forecast)
                         trajectory = plant.advance(u, disturbances of the next 10 s)

:func:`run_episode` accepts any object with ``reset``/``advance`` (:class:`openev.plant.PythonPlant`,
:class:`openev.fmu.FMUPlant`) and any :class:`openev.vocabulary.Controller`.  :class:`EpisodeLoop`
is one episode's state between control instants; :func:`run_episodes` and the Gymnasium
environment (:mod:`openev.env`) both drive it.  It returns the tidy 1 s frame
and the KPIs of :mod:`openev.metrics`, which are pure functions of the frame.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import metrics, plant
from .control.forecast import Forecaster
from .params import PlantParams
from .physics import battery, comfort
from .physics.kernel import compiled_params
from .scenarios import Scenario
from .vocabulary import CONTROL_DT_S, DISTURBANCES, DT_S, FLOW_COLUMNS, INPUTS, N_U, N_X, STATES, Observation


def run_episode(scenario: Scenario, controller, seed: int, *, plant_model=None,
                params: PlantParams | None = None, forecaster=None,
                control_dt_s: float = CONTROL_DT_S,
                controller_params: PlantParams | None = None) -> tuple[pd.DataFrame, dict[str, float]]:
    """Run ``controller`` through ``scenario`` with disturbances of ``seed``.

    ``params`` are the plant's (true) parameters; ``controller_params`` (default: the
    same) are what the controller is told in its observations -- a sensitivity run perturbs
    the plant and keeps the controller on the nominal set, or perturbs only the guards.

    A controller that plans on a preview (one with a ``forecast_horizon``, e.g. ``CEMMPC``) gets the
    benchmark's :class:`~openev.control.Forecaster` of that horizon when ``forecaster`` is None, the
    same one the run engine gives it, so a run here equals the run engine's.

    Returns the 1 s frame (one row per instant, ``time_s`` from 0 to the scenario's end,
    states at the instant and the commands/flows of the step that starts there) and its KPIs.
    """
    return run_episodes(scenario, [controller], [seed], plant_models=[plant_model], params=[params],
                        forecasters=[forecaster], control_dt_s=control_dt_s, controller_params=[controller_params])[0]


def run_episodes(scenario: Scenario, controllers, seeds, *, plant_models=None, params=None, forecasters=None,
                 control_dt_s: float = CONTROL_DT_S, controller_params=None) -> list[tuple[pd.DataFrame, dict[str, float]]]:
    """Several episodes of one scenario in lock-step: one :func:`run_episode` per member.

    The lists (one entry per member; ``None`` entries take :func:`run_episode`'s defaults)
    may differ in seed, plant and parameters; each member drives its seed's trip
    (:meth:`Scenario.trip`), so a family's members may differ in length and drop out as they
    finish.  When every controller is of one class that has a static
    ``act_batch(controllers, observations, forecasts)`` (the MPC), each control instant is
    decided by one call for the members still driving; otherwise each member's ``act`` is
    called in turn.  A member's result equals its own :func:`run_episode`.
    """
    n = len(controllers)
    if len(seeds) != n:
        raise ValueError(f"{n} controllers but {len(seeds)} seeds")
    lists = {"plant_models": plant_models, "params": params, "forecasters": forecasters,
             "controller_params": controller_params}
    for name, v in lists.items():
        if v is not None and len(v) != n:
            raise ValueError(f"{name} has {len(v)} entries for {n} episodes")
    pick = lambda v, i: None if v is None else v[i]  # noqa: E731

    def forecaster_of(i):  # a planning controller without a forecaster gets the benchmark's
        f = pick(forecasters, i)
        horizon = getattr(controllers[i], "forecast_horizon", None)
        return Forecaster(horizon=int(horizon)) if f is None and horizon is not None else f

    loops = [EpisodeLoop(scenario, controllers[i], seeds[i], pick(plant_models, i), pick(params, i), forecaster_of(i),
                         pick(controller_params, i)) for i in range(n)]
    if int(round(control_dt_s)) == CONTROL_DT_S and all(_compiled_trip_applies(lp) for lp in loops):
        return [lp.run_compiled() for lp in loops]
    cls = type(controllers[0])
    batch = getattr(cls, "act_batch", None) if n > 1 and all(type(c) is cls for c in controllers) else None
    k_ctrl = int(round(control_dt_s))
    for k0 in range(0, max(lp.n_steps for lp in loops), k_ctrl):
        live = [lp for lp in loops if k0 < lp.n_steps]  # a family's trips differ in length: members drop out
        seen = [lp.observe(k0) for lp in live]
        if batch is not None and len(live) > 1:
            us = batch([lp.controller for lp in live], [o for o, _ in seen], [f for _, f in seen])
        else:
            us = [lp.controller.act(o, f) for lp, (o, f) in zip(live, seen)]
        for lp, u in zip(live, us):
            lp.advance(k0, min(k0 + k_ctrl, lp.n_steps), u)
    return [lp.finish() for lp in loops]


def _compiled_trip_applies(lp: "EpisodeLoop") -> bool:
    """Whether an episode is the production rule-based controller (its own class, not a subclass) on the
    Python plant with no preview: then it runs as one compiled loop (:meth:`EpisodeLoop.run_compiled`)."""
    from .control.rule_based import RuleBased

    return (type(lp.controller) is RuleBased and type(lp.plant_model) is plant.PythonPlant and lp.forecaster is None)


class EpisodeLoop:
    """One episode's plant, forecaster and records between control instants."""

    def __init__(self, scenario, controller, seed, plant_model, params, forecaster, controller_params):
        scenario = scenario.trip(seed)  # the trip this seed drives (the scenario itself without a family)
        self.scenario, self.controller, self.forecaster = scenario, controller, forecaster
        self.params = params = params or PlantParams()
        self.controller_params = controller_params or params
        self.plant_model = plant_model or plant.PythonPlant(params)
        self.dist = scenario.disturbances(seed, params.vehicle, params.body)
        self.d_all = self.dist[list(DISTURBANCES)].to_numpy()
        self.n_steps = n_steps = len(self.dist) - 1  # steps between the samples
        self.x = self.plant_model.reset(scenario.initial_state(seed))
        if hasattr(controller, "reset"):
            controller.reset(scenario, seed)
        if forecaster is not None:
            forecaster.reset(scenario, seed, self.dist)
        self.xs = np.empty((n_steps + 1, N_X))
        self.us = np.empty((n_steps + 1, N_U))
        self.rec = {c: np.empty(n_steps + 1) for c in FLOW_COLUMNS}
        self.xs[0] = self.x
        self.u_prev = np.zeros(N_U)
        self.info: dict[str, np.ndarray] = {}

    def observe(self, k0: int):
        x = self.x
        obs = Observation(time_s=float(k0), x=x.copy(), y=plant.observe(x, self.params), d=self.d_all[k0].copy(),
                          u_prev=self.u_prev.copy(), scenario=self.scenario, params=self.controller_params)
        return obs, (self.forecaster.forecast(k0) if self.forecaster is not None else None)

    def advance(self, k0: int, k1: int, u) -> None:
        ctrl = self.controller
        u = np.asarray(u, dtype=float).reshape(N_U)
        if not np.isfinite(u).all() or (u < 0).any() or (u > 1).any():
            raise ValueError(f"controller {getattr(ctrl, 'name', ctrl)!r} returned "
                             f"{u} at t = {k0} s: commands must be finite and in [0, 1]")
        if hasattr(ctrl, "step_info"):  # per-step controller signals (shield, cost...)
            for key, val in ctrl.step_info().items():
                self.info.setdefault(key, np.full(self.n_steps + 1, np.nan))[k0:k1 + 1] = val
        traj, f = self.plant_model.advance(u, self.d_all[k0:k1])
        self.xs[k0 + 1:k1 + 1] = traj
        self.us[k0:k1] = u
        for c in FLOW_COLUMNS:
            self.rec[c][k0:k1] = f[c]
        self.x = traj[-1]
        self.u_prev = u

    def run_compiled(self) -> tuple[pd.DataFrame, dict[str, float]]:
        """The whole episode of the production rule-based controller on the Python plant in one compiled
        loop (:func:`openev.control.rule_based.trip`: the same operations as :meth:`observe`,
        ``act`` and :meth:`advance`, without Python between the steps)."""
        from .control import rule_based as rb

        ctrl, pl = self.controller, self.plant_model
        out = np.empty((self.n_steps + 1, len(plant.FLOW_NAMES)))
        code, k0 = rb.trip(ctrl.state, ctrl._rec[0], self.x.copy(), np.ascontiguousarray(self.d_all),
                           float(self.scenario.t_set_K), float(self.scenario.met), float(self.scenario.clo),
                           compiled_params(self.controller_params)[0], compiled_params(pl.params)[0], float(DT_S),
                           plant._X_LO, plant._X_HI, plant._D_LO, plant._D_HI, self.xs, self.us, out)
        if code == rb.TRIP_BAD_COMMAND:  # the messages of the step-by-step loop
            raise ValueError(f"controller {getattr(ctrl, 'name', ctrl)!r} returned {self.us[k0]} at t = {k0} s: "
                             "commands must be finite and in [0, 1]")
        if code == rb.TRIP_OUTSIDE:
            plant.validate(self.xs[k0], self.us[k0], self.d_all[k0])
        if code != rb.TRIP_OK:
            raise FloatingPointError("plant state became non-finite")
        for c, j in zip(FLOW_COLUMNS, plant._FLOW_INDEX):
            self.rec[c][:] = out[:, j]
        pl.x = self.xs[-1:].copy()
        return self.finish()

    def finish(self) -> tuple[pd.DataFrame, dict[str, float]]:
        us, rec = self.us, self.rec
        us[-1] = us[-2]
        for c in FLOW_COLUMNS:  # the last instant has no step after it: repeat the last step's flows
            rec[c][-1] = rec[c][-2]
        frame = episode_frame(self.dist, self.xs, us, rec, self.scenario, self.params)
        for key, val in self.info.items():
            frame[f"ctrl_{key}"] = val
        return frame, metrics.compute(frame, self.params)


def episode_frame(dist: pd.DataFrame, xs, us, rec, scenario: Scenario, params: PlantParams) -> pd.DataFrame:
    """Assemble the tidy per-step frame, with PMV/PPD and aging severity computed in one batch."""
    cols = {"time_s": dist["time_s"].to_numpy()}
    for j, name in enumerate(STATES):
        cols[name] = xs[:, j]
    obs = plant.observe(xs, params)
    cols["t_batt_K"] = obs[:, 1]
    cols["grad_K"] = xs[:, 1] - xs[:, 2]
    for j, name in enumerate(INPUTS):
        cols[name] = us[:, j]
    for name in DISTURBANCES:
        cols[name] = dist[name].to_numpy()
    cols["speed_m_s"] = dist["speed_m_s"].to_numpy()
    cols |= rec
    d = dist[list(DISTURBANCES)].to_numpy()
    rh = plant.relative_humidity_pct(xs, d)
    t_rad, v_air = comfort.cabin_comfort_inputs(xs[:, 4], xs[:, 6], us[:, 1], params.comfort)
    pmv, ppd = comfort.pmv_ppd(xs[:, 3], t_rad, v_air, rh, scenario.met, scenario.clo)
    cols["pmv"], cols["ppd"], cols["rh_pct"] = pmv, ppd, rh
    cols["fog_margin_K"] = plant.fog_margin_K(xs, us, d, params)
    cols["severity"] = battery.aging_severity(xs[:, 1], rec["i_A"] / params.battery.capacity_Ah, params.battery)
    cols["t_set_K"] = np.full(len(xs), scenario.t_set_K)
    return pd.DataFrame(cols)
