"""A Gymnasium environment over the benchmark: the same plant, scenarios, forecasts and metrics.

One step is one control step (10 s) of a scenario.  The action is the five commands in
[0, 1]; the observation is the vector

    [x (6 states), d (4 disturbances now), u_prev (5), t / duration, forecast (horizon x 4)]

with the forecast of the shared :class:`openev.control.Forecaster` (so an agent sees the
same preview the paper's MPC sees).  The reward is minus the MPC's stage cost
(:func:`openev.control.stage_cost` with :class:`~openev.control.CostWeights`) of the
step just taken, evaluated on the plant's true next state: energy, battery temperature and
gradient, aging, PMV, CO2 and actuator moves, so maximising the return is the MPC's problem.
``info`` carries the per-step signals (flows, the step's cost, the forecast); the
:class:`~openev.vocabulary.Observation` a :class:`~openev.vocabulary.Controller` would receive is
``env.observation``, so any controller of the benchmark runs through the environment
(:func:`run_controller`); at the end of an episode
``info["kpis"]`` holds the paper's KPIs: the environment drives the same
:class:`openev.episode.EpisodeLoop` as :func:`openev.episode.run_episode`, so a controller scored
through the environment gets the same numbers as
through ``run_episode``.

``reset(seed=s)`` draws the scenario's disturbances and initial state of seed ``s``
(``options={"scenario": key}`` switches the scenario).  ``plant="fmu"`` steps the FMU plant.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from . import episode, scenarios
from .control import CostWeights, Forecaster, stage_cost
from .params import PlantParams
from .plant import PythonPlant
from .vocabulary import CONTROL_DT_S, INPUTS, N_D, N_U, N_X


class ThermalEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "C", plant_kind: str = "python", params: PlantParams | None = None,
                 horizon: int = 30, weights: CostWeights | None = None):
        if plant_kind not in ("python", "fmu"):
            raise ValueError(f"plant_kind must be 'python' or 'fmu', got {plant_kind!r}")
        self.params = params or PlantParams()
        self.scenario = scenarios.get(scenario)
        self.plant_kind = plant_kind
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"horizon must be a whole number of control steps >= 1 (the forecast the agent sees), "
                             f"got {horizon!r}")
        self.horizon = int(horizon)
        self.weights = weights or CostWeights()
        self._plant = None
        n_obs = N_X + N_D + N_U + 1 + self.horizon * N_D
        # finite bounds that no physical signal reaches (traction power is below 1 MW)
        self.observation_space = gym.spaces.Box(-1e6, 1e6, (n_obs,), dtype=np.float64)
        self.observation = None
        self.action_space = gym.spaces.Box(0.0, 1.0, (N_U,), dtype=np.float64)

    # ------------------------------------------------------------------ helpers
    def _make_plant(self):
        if self._plant is None:
            if self.plant_kind == "fmu":
                from .fmu.plant import FMUPlant

                self._plant = FMUPlant(self.params)
            else:
                self._plant = PythonPlant(self.params)
        return self._plant

    def _observation(self):
        k0 = self._k
        obs, fc = self._loop.observe(k0)
        vec = np.concatenate([obs.x, obs.d, obs.u_prev, [k0 / self._n], fc.ravel()])
        return vec, obs, fc

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options and "scenario" in options:
            self.scenario = scenarios.get(options["scenario"])
        self._seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2 ** 31 - 1))
        # the episode loop of openev.episode (no controller: the agent's actions come through step)
        self._loop = episode.EpisodeLoop(self.scenario, None, self._seed, self._make_plant(), self.params,
                                         Forecaster(horizon=self.horizon), None)
        self._n = self._loop.n_steps
        self._k = 0
        vec, self.observation, fc = self._observation()
        return vec, {"forecast": fc, "time_s": 0.0}

    def step(self, action):
        if not hasattr(self, "_k"):
            raise RuntimeError("call reset() before step()")
        if self._k >= self._n:
            raise RuntimeError("the episode has ended: call reset()")
        raw = np.asarray(action)
        if raw.dtype.kind not in "fiu" or raw.size != N_U:  # no bool, complex, string or object actions
            raise ValueError(f"action must be {N_U} real numbers [{', '.join(INPUTS)}] in [0, 1], got "
                             f"{action!r} (dtype {raw.dtype}, {raw.size} values) at t = {self._k:g} s")
        u = raw.astype(float).reshape(N_U)
        if not np.isfinite(u).all() or (u < 0).any() or (u > 1).any():
            bad = [f"{INPUTS[j]}={u[j]:g}" for j in range(N_U) if not (np.isfinite(u[j]) and 0.0 <= u[j] <= 1.0)]
            raise ValueError(f"action must be {N_U} finite commands in [0, 1]: {', '.join(bad)} at t = {self._k:g} s")
        _, obs, fc = self._observation()
        k0 = self._k
        k1 = min(k0 + int(CONTROL_DT_S), self._n)
        x0, u_prev = self._loop.x, self._loop.u_prev
        self._loop.advance(k0, k1, u)
        x1 = self._loop.x
        cost = float(stage_cost(np.stack([x0, x1])[None], u[None, None], u_prev, fc[:1], obs, self.weights,
                                pmv_stride=1)[0])
        self._k = k1
        terminated = self._k >= self._n
        flows = {c: float(np.mean(v[k0:k1])) for c, v in self._loop.rec.items()}
        info = {"time_s": float(self._k), "cost": cost, **flows}
        vec, self.observation, fc_next = self._observation() if not terminated else (self._last_vec(), None, None)
        if fc_next is not None:
            info["forecast"] = fc_next
        if terminated:
            frame, kpis = self.episode_result()
            info["kpis"] = kpis
        return vec, -cost, terminated, False, info

    def _last_vec(self):
        d = self._loop.d_all[self._n]
        fc = np.repeat(d[None], self.horizon, axis=0)
        return np.concatenate([self._loop.x, d, self._loop.u_prev, [1.0], fc.ravel()])

    def episode_result(self):
        """The episode's 1 s frame and KPIs, built by :meth:`openev.episode.EpisodeLoop.finish` (as in ``run_episode``).

        Raises ``RuntimeError`` before the episode has ended (the KPIs of a partial trip would
        be computed over states that were never simulated).
        """
        if not hasattr(self, "_k") or self._k < self._n:
            raise RuntimeError("episode_result() is available once the episode has ended (terminated)")
        return self._loop.finish()

    def close(self):
        if self._plant is not None and hasattr(self._plant, "close"):
            self._plant.close()
        self._plant = None


def run_controller(env: ThermalEnv, controller, seed: int) -> dict[str, float]:
    """Drive a :class:`~openev.vocabulary.Controller` through the environment; returns the KPIs."""
    _, info = env.reset(seed=seed)
    if hasattr(controller, "reset"):
        controller.reset(env.scenario, seed)
    while True:
        u = controller.act(env.observation, info["forecast"])
        _, _, done, _, info = env.step(u)
        if done:
            return info["kpis"]
