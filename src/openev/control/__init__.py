"""Controllers: a production-like rule-based baseline, a shielded CEM-MPC, and the forecaster.

Every controller implements :class:`openev.vocabulary.Controller` (``act(observation,
forecast) -> u``, optional ``reset(scenario, seed)``); a controller that also has
``step_info()`` returns a dict of scalars per control step, which the episode writes into
its frame (the MPC logs its shield interventions and cost this way).

=================  ==============================================================
``rule_based``     :class:`RuleBased`, rules R1-R8 (its module docstring); :func:`calibrate_radiant`
``forecast``       :class:`Forecaster`, the disturbance preview every MPC shares
``cost``           :class:`CostWeights`, :func:`stage_cost` (the MPC's objective J) and :func:`trajectory_cost` (J of an episode)
``shield``         :class:`Shield`, the auditable guards G1-G3
``mpc``            :class:`CEMMPC` over any prediction model, :class:`MPCConfig`
``open_loop``      :class:`ConstantController`
``estimator``      :class:`ExtendedKalman`, :class:`StateEstimated`: a controller on measured signals
=================  ==============================================================
"""

from .cost import CostWeights, stage_cost, trajectory_cost
from .estimator import ExtendedKalman, SensorNoise, StateEstimated
from .forecast import Forecaster
from .mpc import CEMMPC, MPCConfig, fresh_flow_floor, structured_proposals
from .open_loop import ConstantController
from .rule_based import RuleBased, RuleBasedConfig, calibrate_radiant
from .shield import Shield, ShieldConfig

__all__ = ["CEMMPC", "ConstantController", "CostWeights", "ExtendedKalman", "Forecaster", "MPCConfig", "RuleBased",
           "RuleBasedConfig", "SensorNoise", "Shield", "ShieldConfig", "StateEstimated", "calibrate_radiant",
           "fresh_flow_floor", "stage_cost", "structured_proposals", "trajectory_cost"]
