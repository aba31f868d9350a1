"""Physics checks of any prediction model's rollouts (the overview's training-loss penalties)."""

from __future__ import annotations

import numpy as np

from .. import plant
from ..params import PlantParams
from ..vocabulary import N_D, N_U, N_X


def physics_penalties(model_xs: np.ndarray, u_seq, d_seq, params: PlantParams) -> dict[str, float]:
    """Mean squared violations of the overview's physics terms along rollouts ``[B, H+1, 8]``.

    ``co2_below_ambient``  relu(C_amb - CO2)^2 [ppm^2]
    ``water_negative``     relu(-w)^2: a negative humidity ratio [(kg/kg)^2]
    ``soc_wrong_sign``     relu(sgn(I) dSOC)^2: SOC rising while the pack discharges (or
                           falling while it charges), with I the plant's current at the
                           model's state and commands
    """
    co2 = model_xs[:, 1:, 5]
    xs = model_xs[:, :-1].reshape(-1, N_X)
    f = plant.flows(np.clip(xs, [0, 150, 150, 150, 150, 0, 150, 0], None), u_seq.reshape(-1, N_U),
                    d_seq.reshape(-1, N_D), params)
    dsoc = (model_xs[:, 1:, 0] - model_xs[:, :-1, 0]).reshape(-1)
    return {"co2_below_ambient": float(np.mean(np.maximum(params.air.co2_amb_ppm - co2, 0.0) ** 2)),
            "water_negative": float(np.mean(np.maximum(-model_xs[:, 1:, 7], 0.0) ** 2)),
            "soc_wrong_sign": float(np.mean(np.maximum(np.sign(f["i_A"]) * dsoc, 0.0) ** 2))}


