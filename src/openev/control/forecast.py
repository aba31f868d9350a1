"""The one disturbance preview every MPC (and the Gymnasium environment) shares."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import draws
from ..units import S_PER_H
from ..vocabulary import CONTROL_DT_S, DISTURBANCES, N_D


@dataclass
class Forecaster:
    """The one disturbance preview every MPC gets: the route's traction power and the weather.

    For the next ``horizon`` control steps it gives the 10 s means of the true disturbances
    with seeded errors that grow with lead time: traction power x (1 + e_p), e_p ~ N(0,
    ``p_rel``) per trip and lead-dependent; ambient + N(0, ``t_amb_K`` sqrt(lead / 1 h));
    irradiance x (1 + N(0, ``sun_rel``)).  Occupancy is known.  Past the end of the trip
    the last value is held.  With ``persistence`` the preview is only what is measured now, held
    over the horizon (what a controller without a route or weather forecast knows).
    """

    horizon: int = 30
    persistence: bool = False
    p_rel: float = 0.10
    t_amb_K: float = 1.0
    sun_rel: float = 0.10
    blocks: np.ndarray | None = field(default=None, repr=False)

    def reset(self, scenario, seed: int, dist) -> None:
        k = int(CONTROL_DT_S)
        d = dist[list(DISTURBANCES)].to_numpy()
        n = (len(d) - 1) // k + 1
        pad = np.concatenate([d[:-1], np.repeat(d[-1:], n * k - (len(d) - 1), axis=0)])
        self.blocks = pad[:n * k].reshape(n, k, N_D).mean(axis=1)
        rng = scenario.rng(seed, "forecast")
        self.err_p = self.p_rel * draws.normal(rng, n + self.horizon)
        self.err_t = self.t_amb_K * draws.normal(rng)
        self.err_s = self.sun_rel * draws.normal(rng)

    def forecast(self, k0: int) -> np.ndarray:
        """Disturbances ``[horizon, 8]`` of the control steps starting at second ``k0`` (the sky follows the
        ambient's error, the solar sums the irradiance's)."""
        if self.blocks is None:
            raise RuntimeError("call reset(scenario, seed, disturbances) first")
        j0 = int(k0 // CONTROL_DT_S)
        if self.persistence:
            return np.repeat(self.blocks[j0][None], self.horizon, axis=0)
        idx = np.minimum(j0 + np.arange(self.horizon), len(self.blocks) - 1)
        f = self.blocks[idx].copy()
        lead = np.arange(self.horizon) * CONTROL_DT_S / S_PER_H
        f[1:, 0] *= 1.0 + self.err_p[j0 + 1:j0 + self.horizon] * np.sqrt(lead[1:] / lead[-1])
        f[:, [1, 4]] += (self.err_t * np.sqrt(lead))[:, None]
        f[:, [2, 5, 6]] = np.maximum(f[:, [2, 5, 6]] * (1.0 + self.err_s * np.sqrt(lead / lead[-1]))[:, None], 0.0)
        f[0] = self.blocks[j0]  # the current step's disturbances are measured
        return f
