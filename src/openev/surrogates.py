"""Prediction models: (x, u, d) -> state one control step ahead, batched.

Every model maps the full plant state ``x[B, 6]`` (``soc, t_core, t_surf, t_air, t_trim,
co2``; the observed ``[SOC, T_batt, T_cab, CO2]`` follow from it by
:func:`openev.plant.observe`, the core/surface split and the trim are the internal states
the nominal model carries), commands ``u[B, 5]`` and disturbances ``d[B, 4]`` held over one
control step of :data:`openev.episode.CONTROL_DT_S` seconds to the state at its end.

``Oracle``   the true plant (upper bound of any model-based controller).
``Nominal``  the plant's equations with nominal closures (constant COP, no HVAC
             saturation): charge and CO2 balances are the plant's, the heat-pump closure is
             what there is to learn.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from . import plant
from .episode import CONTROL_DT_S
from .params import PlantParams

SUBSTEPS = int(round(CONTROL_DT_S / plant.DT_S))


@runtime_checkable
class PredictionModel(Protocol):
    name: str

    def predict(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray: ...


class _Stepped:
    closures = "plant"

    def __init__(self, params: PlantParams | None = None):
        self.params = params or PlantParams()

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = plant.validate(x, u, d)
        b = max(len(x), len(u), len(d))
        x = np.broadcast_to(x, (b, plant.N_X)).copy()
        u, d = np.broadcast_to(u, (b, plant.N_U)), np.broadcast_to(d, (b, plant.N_D))
        for _ in range(SUBSTEPS):
            x = plant.step(x, u, d, self.params, check=False, closures=self.closures)
        return x


class Oracle(_Stepped):
    """The true plant stepped ``SUBSTEPS`` times under held inputs."""

    name = "oracle"


class Nominal(_Stepped):
    """The plant's structure with nominal closures (constant COP, no saturation)."""

    name = "nominal"
    closures = "nominal"
