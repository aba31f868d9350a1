"""The shared vocabulary: signal names, time steps and the three interfaces.

This is the bottom layer of the library (it imports nothing of ``openev``).  The Python
plant, the FMU's variable table, the prediction models, the controllers and every table
use these names::

    state        x = [soc, t_core_K, t_surf_K, t_air_K, t_trim_K, co2_ppm, t_env_K, w_cab]
    input        u = [u_comp, u_blow, u_pump, f_fresh, s_batt]       each in [0, 1]
    disturbance  d = [p_trac_W, t_amb_K, i_sol_W_m2, n_occ, t_sky_K, q_glaz_W, q_body_W, v_air_m_s,
                      w_amb, p_amb_Pa]

(the outer envelope ``t_env_K``, the exterior disturbances and the humidity -- the cabin air's
humidity ratio ``w_cab`` and the outside air's ``w_amb``, kg of water per kg of dry air, and the
barometric pressure ``p_amb_Pa`` -- were appended, so the older indices stay what they were)
    observed     y = [soc, t_batt_K, t_cab_K, co2_ppm]

Interfaces
----------
:class:`PredictionModel`  ``predict(x[B, 8], u[B, 5], d[B, 10]) -> x_next[B, 8]``, one
                          control step of :data:`CONTROL_DT_S` seconds
:class:`Controller`       ``act(observation, forecast) -> u[5]``
:class:`Observation`      what a controller sees at a control instant, with named fields
                          (``obs.t_cab_K``, ``obs.t_amb_K``, ...)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

STATES = ("soc", "t_core_K", "t_surf_K", "t_air_K", "t_trim_K", "co2_ppm", "t_env_K", "w_cab")
INPUTS = ("u_comp", "u_blow", "u_pump", "f_fresh", "s_batt")
DISTURBANCES = ("p_trac_W", "t_amb_K", "i_sol_W_m2", "n_occ", "t_sky_K", "q_glaz_W", "q_body_W", "v_air_m_s",
                "w_amb", "p_amb_Pa")
OBSERVED = ("soc", "t_batt_K", "t_cab_K", "co2_ppm")
N_X, N_U, N_D = len(STATES), len(INPUTS), len(DISTURBANCES)
TEMPS = [1, 2, 3, 4, 6]  # the temperature columns of the state (t_core, t_surf, t_air, t_trim, t_env)

# physically admissible ranges (inclusive): what the plant, the FMU and the input checks accept
STATE_RANGE = {"soc": (0.0, 1.0), "t_core_K": (200.0, 400.0), "t_surf_K": (200.0, 400.0),
               "t_air_K": (200.0, 400.0), "t_trim_K": (200.0, 400.0), "co2_ppm": (0.0, 1e5),
               "t_env_K": (200.0, 400.0), "w_cab": (0.0, 0.1)}
DISTURBANCE_RANGE = {"p_trac_W": (-5e5, 5e5), "t_amb_K": (200.0, 340.0), "i_sol_W_m2": (0.0, 1500.0),
                     "n_occ": (0.0, 9.0), "t_sky_K": (150.0, 340.0), "q_glaz_W": (0.0, 1e4), "q_body_W": (0.0, 5e4),
                     "v_air_m_s": (0.0, 100.0), "w_amb": (0.0, 0.05), "p_amb_Pa": (5e4, 1.1e5)}

DT_S = 1.0  # the plant's integration step [s]
CONTROL_DT_S = 10.0  # the control step shared by every controller, prediction model and the MPC [s]
SUBSTEPS = int(round(CONTROL_DT_S / DT_S))  # plant steps per control step

# the per-step flows an episode records (columns of its frame), from :func:`openev.plant.flows`
FLOW_COLUMNS = ("p_comp_W", "p_blow_W", "p_pump_W", "p_hvac_W", "p_unmet_W", "p_brake_W", "i_A", "q_gen_W",
                "q_cab_hvac_W", "q_batt_hvac_W", "cop", "q_lat_W", "m_cond_kg_s")


@dataclass(frozen=True)
class Observation:
    """What a controller sees at a control instant.

    ``x`` is the full plant state (a state estimate in a vehicle: pack core and surface,
    cabin air and interior, CO2 sensor); ``y`` the observed ``[soc, t_batt_K, t_cab_K,
    co2_ppm]``; ``d`` the disturbances measured now ``[p_trac_W, t_amb_K, i_sol_W_m2, n_occ]``.
    The named properties read the same arrays (``obs.t_cab_K is obs.y[2]``).
    """

    time_s: float
    x: np.ndarray
    y: np.ndarray
    d: np.ndarray
    u_prev: np.ndarray
    scenario: Any  # an openev.scenarios.Scenario (a layer above this one)
    params: Any  # the openev.params.PlantParams the controller is told

    @property
    def soc(self) -> float:
        """State of charge [-]."""
        return self.y[0]

    @property
    def t_batt_K(self) -> float:
        """Capacity-weighted pack temperature [K]."""
        return self.y[1]

    @property
    def t_cab_K(self) -> float:
        """Cabin air temperature [K]."""
        return self.y[2]

    @property
    def co2_ppm(self) -> float:
        """Cabin CO2 concentration [ppm]."""
        return self.y[3]

    @property
    def t_amb_K(self) -> float:
        """Ambient temperature now [K]."""
        return self.d[1]

    @property
    def p_trac_W(self) -> float:
        """Traction power at the battery now [W]."""
        return self.d[0]


@runtime_checkable
class Controller(Protocol):
    """Anything with ``act(observation, forecast) -> u`` (5 commands in [0, 1]).

    ``reset(scenario, seed)`` is optional; ``forecast`` is the disturbance preview of the
    episode's forecaster (``None`` when the episode runs without one).  A controller that
    also has ``step_info()`` returns a dict of scalars per control step, which the episode
    writes into its frame as ``ctrl_<key>`` columns.
    """

    def act(self, observation: Observation, forecast) -> np.ndarray: ...


@runtime_checkable
class PredictionModel(Protocol):
    """``predict(x[B, 8], u[B, 5], d[B, 10]) -> x_next[B, 8]`` one control step ahead."""

    name: str

    def predict(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray: ...
