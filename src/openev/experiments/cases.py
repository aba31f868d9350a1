"""Validation cases that need closed-loop episodes (they sit above control and the episode loop).

:func:`battery_load`  the battery boundary conditions of a scenario under an open-loop command (G03)
:func:`fmu_cross_check`  the FMU against the Python references, open loop (G12, notebook 12)
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import episode, scenarios
from ..control import ConstantController
from ..fmu import FMUPlant
from ..params import PlantParams
from ..validation import battery_reference as rb
from ..validation import cabin_reference as rc
from ..vocabulary import DISTURBANCES, STATES

BATTERY_U = (0.8, 0.7, 0.5, 0.2, 0.4)  # the command under which each scenario's battery load is drawn
CROSS_U = (0.8, 0.9, 0.6, 0.3, 0.3)  # the FMU cross-check: a pull-down with the pack conditioned


def battery_load(scenario, seed: int, p: PlantParams):
    """Battery boundary conditions of a scenario under :data:`BATTERY_U`, and the initial temperature.

    Returns
    -------
    inp : dict of numpy.ndarray
        :func:`openev.validation.battery_reference.battery_inputs`, one entry per 1 s step.
    t0_K : float
        The pack's initial core temperature [K].
    """
    frame, _ = episode.run_episode(scenario, ConstantController(BATTERY_U), seed=seed, params=p)
    inp = {k: v[:-1] for k, v in rb.battery_inputs(frame, p).items()}  # one entry per step
    return inp, float(frame["t_core_K"].iloc[0])


def fmu_cross_check(p: PlantParams | None = None, scenario_key: str = "A", seed: int = 0) -> pd.DataFrame:
    """Open loop, same commands (:data:`CROSS_U`) and disturbances: FMU vs the Python references.

    Cabin: the FMU's mean air against :func:`openev.validation.cabin_reference.simulate_8node` (the same
    8-node network, stepped exactly; HVAC from the plant's closures).  Battery: the FMU's
    8-layer pack temperature against the Python plant's two-state pack (G03 holds the two
    within 0.01 K of the converged layered reference).
    """
    p = p or PlantParams()
    sc = scenarios.get(scenario_key)
    u = np.asarray(CROSS_U, dtype=float)
    py_frame, _ = episode.run_episode(sc, ConstantController(u), seed, params=p)
    f = FMUPlant(p)
    try:
        fmu_frame, _ = episode.run_episode(sc, ConstantController(u), seed, params=p, plant_model=f)
    finally:
        f.close()
    d = py_frame[list(DISTURBANCES)].to_numpy()[:-1]
    x0 = sc.initial_state(seed)
    ix = {k: STATES.index(k) for k in ("t_air_K", "t_trim_K", "t_env_K")}
    ref, w_ref = rc.simulate_8node(np.tile(u, (len(d), 1)), d, x0[ix["t_air_K"]], x0[ix["t_trim_K"]], p,
                                   t0_env_K=x0[ix["t_env_K"]], w0=x0[STATES.index("w_cab")], water=True)
    rows = []
    for check, a, b in (("cabin air vs 8-node reference", fmu_frame["t_air_K"].to_numpy(), rc.mean_air(ref, p.reference)),
                        ("pack temperature vs two-state plant", fmu_frame["t_batt_K"].to_numpy(),
                         py_frame["t_batt_K"].to_numpy()),
                        ("CO2 vs plant", fmu_frame["co2_ppm"].to_numpy(), py_frame["co2_ppm"].to_numpy()),
                        ("cabin air vs three-node plant", fmu_frame["t_air_K"].to_numpy(), py_frame["t_air_K"].to_numpy()),
                        ("humidity ratio vs 8-node reference", 1e3 * fmu_frame["w_cab"].to_numpy(), 1e3 * w_ref),
                        ("humidity ratio vs plant", 1e3 * fmu_frame["w_cab"].to_numpy(), 1e3 * py_frame["w_cab"].to_numpy())):
        e = a - b
        unit = "ppm" if check.startswith("CO2") else "g/kg" if check.startswith("humidity") else "K"
        rows.append({"check": check, "unit": unit,
                     "rmse": float(np.sqrt(np.mean(e ** 2))), "max_abs": float(np.abs(e).max())})
    return pd.DataFrame(rows)
