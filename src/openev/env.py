"""A Gymnasium environment over the benchmark: the same plant, scenarios, forecasts and metrics.

One step is one control step (10 s) of a scenario.  The action is the five commands in
[0, 1]; the observation is the vector

    [x (6 states), d (4 disturbances now), u_prev (5), t / duration, forecast (horizon x 4)]

with the forecast of the shared :class:`openev.controllers.Forecaster` (so an agent sees the
same preview the paper's MPC sees).  The reward is minus the MPC's stage cost
(:func:`openev.controllers.stage_cost` with :class:`~openev.controllers.CostWeights`) of the
step just taken, evaluated on the plant's true next state: energy, battery temperature and
gradient, aging, PMV, CO2 and actuator moves, so maximising the return is the MPC's problem.
``info`` carries the per-step signals (flows, the step's cost, the forecast); the
:class:`~openev.episode.Observation` a :class:`~openev.episode.Controller` would receive is
``env.observation``, so any controller of the benchmark runs through the environment
(:func:`run_controller`); at the end of an episode
``info["kpis"]`` holds the paper's KPIs, computed by :func:`openev.episode.run_episode`'s own
frame builder, so a controller scored through the environment gets the same numbers as
through ``run_episode``.

``reset(seed=s)`` draws the scenario's disturbances and initial state of seed ``s``
(``options={"scenario": key}`` switches the scenario).  ``plant="fmu"`` steps the FMU plant.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from . import controllers, episode, metrics, plant, scenarios
from .params import PlantParams


class ThermalEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "C", plant_kind: str = "python", params: PlantParams | None = None,
                 horizon: int = 30, weights: controllers.CostWeights | None = None):
        if plant_kind not in ("python", "fmu"):
            raise ValueError(f"plant_kind must be 'python' or 'fmu', got {plant_kind!r}")
        self.params = params or PlantParams()
        self.scenario = scenarios.get(scenario)
        self.plant_kind = plant_kind
        self.horizon = int(horizon)
        self.weights = weights or controllers.CostWeights()
        self._plant = None
        n_obs = plant.N_X + plant.N_D + plant.N_U + 1 + self.horizon * plant.N_D
        # finite bounds that no physical signal reaches (traction power is below 1 MW)
        self.observation_space = gym.spaces.Box(-1e6, 1e6, (n_obs,), dtype=np.float64)
        self.observation = None
        self.action_space = gym.spaces.Box(0.0, 1.0, (plant.N_U,), dtype=np.float64)

    # ------------------------------------------------------------------ helpers
    def _make_plant(self):
        if self._plant is None:
            if self.plant_kind == "fmu":
                from .fmu import FMUPlant

                self._plant = FMUPlant(self.params)
            else:
                self._plant = episode.PythonPlant(self.params)
        return self._plant

    def _observation(self):
        k0 = self._k
        obs = episode.Observation(time_s=float(k0), x=self._x.copy(), y=plant.observe(self._x, self.params),
                                  d=self._d[k0].copy(), u_prev=self._u_prev.copy(), scenario=self.scenario,
                                  params=self.params)
        fc = self._fc.forecast(k0)
        vec = np.concatenate([obs.x, obs.d, obs.u_prev, [k0 / self._n], fc.ravel()])
        return vec, obs, fc

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options and "scenario" in options:
            self.scenario = scenarios.get(options["scenario"])
        self._seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2 ** 31 - 1))
        dist = self.scenario.disturbances(self._seed, self.params.vehicle)
        self._dist = dist
        self._d = dist[list(plant.DISTURBANCES)].to_numpy()
        self._n = len(self._d) - 1
        self._fc = controllers.Forecaster(horizon=self.horizon)
        self._fc.reset(self.scenario, self._seed, dist)
        self._x = self._make_plant().reset(self.scenario.initial_state(self._seed))
        self._k = 0
        self._u_prev = np.zeros(plant.N_U)
        self._xs = np.empty((self._n + 1, plant.N_X))
        self._us = np.empty((self._n + 1, plant.N_U))
        self._rec = {c: np.empty(self._n + 1) for c in episode.FLOW_COLUMNS}
        self._xs[0] = self._x
        vec, self.observation, fc = self._observation()
        return vec, {"forecast": fc, "time_s": 0.0}

    def step(self, action):
        if not hasattr(self, "_k"):
            raise RuntimeError("call reset() before step()")
        if self._k >= self._n:
            raise RuntimeError("the episode has ended: call reset()")
        u = np.asarray(action, dtype=float).reshape(plant.N_U)
        if not np.isfinite(u).all() or (u < 0).any() or (u > 1).any():
            raise ValueError(f"action must be 5 finite commands in [0, 1], got {u}")
        _, obs, fc = self._observation()
        k0 = self._k
        k1 = min(k0 + int(episode.CONTROL_DT_S), self._n)
        traj, f = self._plant.advance(u, self._d[k0:k1])
        self._xs[k0 + 1:k1 + 1] = traj
        self._us[k0:k1] = u
        for c in episode.FLOW_COLUMNS:
            self._rec[c][k0:k1] = f[c]
        cost = float(controllers.stage_cost(np.stack([self._x, traj[-1]])[None], u[None, None], self._u_prev,
                                            fc[:1], obs, self.weights)[0])
        self._x, self._k, self._u_prev = traj[-1], k1, u
        terminated = self._k >= self._n
        info = {"time_s": float(self._k), "cost": cost, **{c: float(np.mean(f[c])) for c in episode.FLOW_COLUMNS}}
        vec, self.observation, fc_next = self._observation() if not terminated else (self._last_vec(), None, None)
        if fc_next is not None:
            info["forecast"] = fc_next
        if terminated:
            frame, kpis = self.episode_result()
            info["kpis"] = kpis
        return vec, -cost, terminated, False, info

    def _last_vec(self):
        k = self._n
        d = self._d[k]
        fc = np.repeat(d[None], self.horizon, axis=0)
        return np.concatenate([self._x, d, self._u_prev, [1.0], fc.ravel()])

    def episode_result(self):
        """The episode's 1 s frame and KPIs, exactly as :func:`openev.episode.run_episode` builds them."""
        xs, us, rec = self._xs.copy(), self._us.copy(), {c: v.copy() for c, v in self._rec.items()}
        us[-1] = us[-2]
        for c in rec:
            rec[c][-1] = rec[c][-2]
        frame = episode.episode_frame(self._dist, xs, us, rec, self.scenario, self.params)
        return frame, metrics.compute(frame, self.params)

    def close(self):
        if self._plant is not None and hasattr(self._plant, "close"):
            self._plant.close()
        self._plant = None


def run_controller(env: ThermalEnv, controller, seed: int) -> dict[str, float]:
    """Drive a :class:`~openev.episode.Controller` through the environment; returns the KPIs."""
    _, info = env.reset(seed=seed)
    if hasattr(controller, "reset"):
        controller.reset(env.scenario, seed)
    while True:
        u = controller.act(env.observation, info["forecast"])
        _, _, done, _, info = env.step(u)
        if done:
            return info["kpis"]
