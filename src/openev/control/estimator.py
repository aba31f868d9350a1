"""State estimation from the signals a vehicle measures: an extended Kalman filter on a prediction model.

The benchmark's controllers are handed the full plant state.  A vehicle measures five signals:
the BMS's state of charge and pack temperature (the capacity-weighted mean of core and surface,
:func:`openev.plant.observe`), the cabin-air temperature, the CO2 sensor and the humidity sensor
beside the windshield.  :class:`ExtendedKalman` estimates the eight states from them with a
prediction model (the nominal physics), and :class:`StateEstimated` hands any controller the
estimate instead of the truth, with the sensors' noise (:class:`SensorNoise`) drawn from the
run's own stream: the information-parity ablation of the MPC.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import draws, linalg
from ..params import PlantParams
from ..physics import battery
from ..vocabulary import N_X, Observation


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the measured signals (white, per control step).

    ``soc``       the BMS's state-of-charge estimate (assumed, ~0.5 %)
    ``t_batt_K``  the pack temperature sensors' mean (assumed, thermistor class +-0.5 K)
    ``t_cab_K``   the cabin-air sensor (assumed)
    ``co2_ppm``   an NDIR CO2 sensor (assumed, +-30 ppm class)
    ``w_cab``     the windshield humidity sensor, as a humidity ratio [kg/kg] (assumed, ~3 % RH at 22 degC)
    """

    soc: float = 0.005
    t_batt_K: float = 0.5
    t_cab_K: float = 0.3
    co2_ppm: float = 30.0
    w_cab: float = 5e-4

    def std(self) -> np.ndarray:
        return np.array([self.soc, self.t_batt_K, self.t_cab_K, self.co2_ppm, self.w_cab])


# the process noise per control step of each state (the model's error the filter allows; assumed,
# set before any run): soc, core, surface, air, trim, CO2, envelope, humidity ratio
PROCESS_STD = np.array([1e-5, 0.05, 0.1, 0.3, 0.1, 10.0, 0.2, 5e-5])


def measurement_matrix(p: PlantParams) -> np.ndarray:
    """``H[5, 8]``: the measured signals as linear functions of the state; the pack's row is
    :func:`openev.physics.battery.mean_temperature`'s weights (it is linear without offset)."""
    h = np.zeros((5, N_X))
    h[0, 0] = 1.0
    h[1, 1], h[1, 2] = battery.mean_temperature(1.0, 0.0, p.battery), battery.mean_temperature(0.0, 1.0, p.battery)
    h[2, 3], h[3, 5], h[4, 7] = 1.0, 1.0, 1.0
    return h


class ExtendedKalman:
    """EKF over one control step of ``model`` (any :class:`openev.models.PredictionModel`): the
    Jacobian by central differences, ``Q = diag(PROCESS_STD^2)``, ``R = diag(noise^2)``."""

    def __init__(self, model, params: PlantParams, noise: SensorNoise | None = None):
        self.model, self.params = model, params
        self.noise = noise or SensorNoise()
        self.h = measurement_matrix(params)
        self.q = np.diag(PROCESS_STD ** 2)
        self.r = np.diag(self.noise.std() ** 2)
        self.x = self.p = None

    def start(self, y: np.ndarray, t_amb_K: float) -> np.ndarray:
        """The first estimate from one measurement: the pack isothermal at its reading, the interior
        at the cabin air's, the envelope halfway to the outside air; wide covariances."""
        x = np.array([y[0], y[1], y[1], y[2], y[2], y[3], 0.5 * (y[2] + t_amb_K), y[4]])
        self.x = x
        self.p = np.diag(np.array([0.02, 3.0, 3.0, 1.0, 5.0, 50.0, 5.0, 1e-3]) ** 2)
        return x.copy()

    def jacobian(self, u, d) -> np.ndarray:
        scale = np.maximum(np.abs(self.x) * 1e-6, np.array([1e-6, 1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-3, 1e-7]))
        rows = np.concatenate([self.x + np.diag(scale), self.x - np.diag(scale)])
        f = self.model.predict(rows, np.repeat(u[None], len(rows), axis=0), np.repeat(d[None], len(rows), axis=0))
        return ((f[:N_X] - f[N_X:]) / (2.0 * scale)).T

    def step(self, u, d, y) -> np.ndarray:
        """Predict over the control step just held (commands ``u``, disturbances ``d``), then correct
        with the new measurement ``y[5]``; returns the estimate."""
        f = self.jacobian(u, d)
        mm = linalg.matmul  # fixed-order products: the same bits on every CPU
        self.x = self.model.predict(self.x[None], u[None], d[None])[0]
        self.p = mm(mm(f, self.p), f.T) + self.q
        hp = mm(self.h, self.p)
        s = mm(hp, self.h.T) + self.r
        k = linalg.solve(s, hp).T
        self.x = self.x + mm(k, y - mm(self.h, self.x))
        self.p = mm(np.eye(N_X) - mm(k, self.h), self.p)
        self.x[0] = min(max(self.x[0], 0.0), 1.0)
        return self.x.copy()


class StateEstimated:
    """Any controller, handed the EKF's estimate from noisy sensors instead of the true state."""

    def __init__(self, inner, model, noise: SensorNoise | None = None):
        self.inner, self.model, self.noise = inner, model, noise or SensorNoise()
        self.name = f"{getattr(inner, 'name', 'controller')}_estimated"

    @property
    def forecast_horizon(self):
        return getattr(self.inner, "forecast_horizon", None)

    def reset(self, scenario, seed):
        if hasattr(self.inner, "reset"):
            self.inner.reset(scenario, seed)
        self.rng = scenario.rng(seed, "sensor")
        self.ekf, self._held = None, None

    def measure(self, obs: Observation) -> np.ndarray:
        h = measurement_matrix(obs.params)
        return linalg.matmul(h, obs.x) + self.noise.std() * draws.normal(self.rng, 5)

    def act(self, obs: Observation, forecast=None) -> np.ndarray:
        y = self.measure(obs)
        if self.ekf is None:
            self.ekf = ExtendedKalman(self.model, obs.params, self.noise)
            x_hat = self.ekf.start(y, obs.t_amb_K)
        else:
            x_hat = self.ekf.step(*self._held, y)
        from .. import plant

        seen = dataclasses.replace(obs, x=x_hat, y=plant.observe(x_hat, obs.params))
        u = np.asarray(self.inner.act(seen, forecast), dtype=float)
        self._held = (u, obs.d.copy())
        return u

    def step_info(self) -> dict[str, float]:
        info = self.inner.step_info() if hasattr(self.inner, "step_info") else {}
        return dict(info)
