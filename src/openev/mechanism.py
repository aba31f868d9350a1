"""What a controller does, from a run's 1 s trajectory: the mechanism behind its KPIs.

:func:`summary` condenses one trajectory into the quantities the paper's mechanism table compares
(cabin air held after the pull-down, the commands' means, the heat delivered to cabin and pack, and
how the one heat-pump capacity was split); :func:`trajectory` returns a committed run's trajectory
from the run cache (``.cache/trajectories``, written by every run) or, on a machine without the
cache, re-runs it and checks its KPIs against the committed ones.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import experiments as ex
from . import paths
from .experiments.cache import atomic_write, read_frame
from .units import S_PER_H, k_to_c

# the quantities of the mechanism table: column -> reader label (with unit)
LABELS = {"t_air_C": "cabin air after pull-down [$^\\circ$C]", "pmv_mean": "mean PMV after pull-down",
          "u_comp": "compressor command", "u_blow": "blower command", "f_fresh": "fresh-air fraction",
          "u_pump": "pack pump command", "s_batt": "capacity share to the pack",
          "q_cab_kWh": "heat moved at the cabin [kWh]", "q_batt_kWh": "heat moved at the pack [kWh]",
          "p_hvac_kWh": "HVAC electricity [kWh]"}


def trajectory(run: ex.Run, committed: pd.DataFrame | None = None) -> pd.DataFrame:
    """The 1 s frame of ``run``: from the cache if there, else re-run (its energy checked against ``committed``)."""
    path = paths.cache() / "trajectories" / f"{run.key()}.npz"
    if path.is_file():
        return read_frame(path)
    res, frame = ex.runner._run_batch([run])[0]
    atomic_write(path, frame, kind="frame")
    if committed is not None:
        row = committed[(committed.scenario == run.scenario) & (committed.controller == run.controller)
                        & (committed.model == run.model) & (committed.variant == run.variant) & (committed.seed == run.seed)]
        if len(row) != 1 or abs(res["energy_kWh"] / float(row.energy_kWh.iloc[0]) - 1.0) > 1e-9:
            raise RuntimeError(f"re-run of {run} does not reproduce its committed energy")
    return frame


def summary(frame: pd.DataFrame, pulldown_s: float) -> dict[str, float]:
    """The mechanism quantities of one trajectory (means over the trip after ``pulldown_s`` for the cabin and
    the commands; energies over the whole trip)."""
    dt = np.diff(frame.time_s.to_numpy(), append=frame.time_s.iloc[-1] + 1.0)
    after = (frame.time_s >= pulldown_s).to_numpy()
    if not after.any():
        after = np.ones(len(frame), dtype=bool)

    def mean_after(col):
        return float(np.average(frame[col].to_numpy()[after], weights=dt[after]))

    def kwh(col):
        return float(np.sum(np.abs(frame[col].to_numpy()) * dt) / S_PER_H / 1e3)

    return {"t_air_C": float(k_to_c(mean_after("t_air_K"))), "pmv_mean": mean_after("pmv"),
            "u_comp": mean_after("u_comp"), "u_blow": mean_after("u_blow"), "f_fresh": mean_after("f_fresh"),
            "u_pump": mean_after("u_pump"), "s_batt": mean_after("s_batt"), "q_cab_kWh": kwh("q_cab_hvac_W"),
            "q_batt_kWh": kwh("q_batt_hvac_W"), "p_hvac_kWh": kwh("p_hvac_W")}
