"""Open-loop control: one command vector held for the whole episode."""

from __future__ import annotations

import numpy as np

from ..vocabulary import Observation


class ConstantController:
    """Holds one command vector ``u[5]`` (the validation cases' open-loop excitation)."""

    name = "constant"

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)

    def act(self, observation: Observation, forecast) -> np.ndarray:
        return self.u
