"""What the experiments are: runs, their parameter variants and the MPC's design history.

A :class:`Run` is (experiment, scenario, controller, prediction model, parameter variant,
seed); :func:`plan` lists an experiment's runs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import asdict, dataclass, replace
from functools import partial

from .. import scenarios
from ..control import CostWeights, MPCConfig
from ..params import PlantParams, get, perturb
from .cache import code_version

MAIN_SEEDS = tuple(range(15))
ABLATION_SEEDS = tuple(range(3))
# the +-20 % study runs on fresh seeds of every family: neither a design step nor the evaluation drew them
SENSITIVITY_SEEDS = (300, 301)
# the energy-comfort fronts and the information-parity ablation: the first five evaluation seeds
PARETO_SEEDS = tuple(range(5))
INFO_SEEDS = tuple(range(5))
# the controllers: the production default of the rule-based baseline, the baseline tuned on the
# development seeds (experiments.baseline, frozen in results/design_freeze.json), and the MPC
CONTROLLERS = ("rule_based", "rule_based_tuned", "mpc")
RULE_BASED = ("rule_based", "rule_based_tuned")
# the MPC's comfort weight (pmv and pmv_viol of CostWeights) scaled for the fronts; the tuned
# baseline's comfort target shifted [K]
PARETO_COMFORT_SCALES = (0.5, 2.0)
PARETO_OFFSETS_K = (-1.0, -0.5, 0.5, 1.0)
# the information-parity ablation: no preview (a persistence forecast), and a state estimate from
# noisy sensors (control.estimator) instead of the true state
INFO_VARIANTS = ("mpc:persistence", "mpc:estimated")
MODELS = ("nominal", "blackbox", "koopman", "sciml", "oracle")
SENSITIVITY_PARAMS = ("cabin.c_air_J_K", "cabin.c_trim_J_K", "cabin.h_forced_W_m2K_per_m_s", "body.tau_glazing",
                      "heat_pump.cop_cool_ref", "heat_pump.cop_heat_ref", "battery.r0_ref_ohm",
                      "battery.ha_W_K", "battery.c_core_J_K")
SENSITIVITY_GUARDS = ("guards.co2_guard_ppm", "guards.t_batt_guard_margin")
FACTORS = (0.8, 1.2)
# the one-at-a-time perturbations of the sensitivity study and of the design check
SENSITIVITY_VARIANTS = tuple(f"{p}*{f}" for p in SENSITIVITY_PARAMS + SENSITIVITY_GUARDS for f in FACTORS)
DESIGN_SEEDS = tuple(range(100, 105))
# the first cost weights (before the selection) and the path to the paper's MPC
FIRST_WEIGHTS = CostWeights(energy=400.0, pmv=2.0, pmv_viol=4.0, co2=200.0, co2_soft_ppm=800.0, grad=20.0)
# every option a later step adds is off here, explicitly: a step must not inherit a later default
_PLAIN = MPCConfig(weights=FIRST_WEIGHTS, bound_proposals=False, step_proposals=0.0, pump_min=0.0,
                               fresh_flow_min=0.0, fresh_flow_min_heating=None, offset_gain=0.0,
                               baseline_proposal=False)
_W20 = replace(CostWeights(), grad=20.0)  # the re-chosen weights, before the step grad_80
_NO_BASELINE = replace(MPCConfig(), baseline_proposal=False)  # before the baseline proposal
_ONE_FLOOR = partial(replace, _NO_BASELINE, fresh_flow_min_heating=None)  # before the heating floor
_FLOOR = _ONE_FLOOR(offset_gain=0.0, weights=_W20)  # before the offset-free prediction
DESIGN_STEPS = {
    "plain": _PLAIN,
    "bounds": replace(_PLAIN, bound_proposals=True),
    "steps": replace(_PLAIN, bound_proposals=True, step_proposals=0.1),
    "pump_floor": replace(_PLAIN, bound_proposals=True, step_proposals=0.1, pump_min=0.3),
    "weights": replace(_PLAIN, bound_proposals=True, step_proposals=0.1, pump_min=0.3, weights=_W20),
    # an outside-air flow floor: the production floor's flow at full blower (0.20), the
    # chosen 0.22, and 0.25 as the alternative above it
    "air_floor_0.20": replace(_FLOOR, fresh_flow_min=0.20),
    "air_floor_0.25": replace(_FLOOR, fresh_flow_min=0.25),
    "air_floor_0.22": _FLOOR,
    # offset-free prediction (a disturbance estimate on the temperatures)
    "offset_free": _ONE_FLOOR(weights=_W20),
    # the pack-gradient weight 20 -> 80 (the gradient must stay ahead when the pack's internal
    # heat differs from the model's)
    "grad_80": _ONE_FLOOR(),
    # the outside-air floor 0.18 in heating mode (the design check on seed 100 found the cold
    # trip's energy gain negative under three of the +-20 % variants)
    "heat_floor": _NO_BASELINE,
    # the last step: the rule-based command held over the horizon joins the candidates (the
    # evaluation of heat_floor lost energy on one seed of D, where the sampler missed a cheaper
    # plan the model knew of)
    "selected": MPCConfig(),
}
DESIGN_CHECK_STEPS = ("grad_80", "heat_floor", "selected")
DESIGN_CHECK_SEEDS = DESIGN_SEEDS[:1]
# the held-out families (scenarios.HELDOUT): no design step of either controller saw them
HELDOUT_SEEDS = MAIN_SEEDS
# the closed loop on the independent C plant (FMI 2.0, stepped with FMPy): both controllers, every scenario
FMU_EXPERIMENT = "fmu"
FMU_SEEDS = (0,)
EXPERIMENTS = ("main", "pareto", "ablation", "sensitivity", "design", "design_check", "heldout", FMU_EXPERIMENT)
# what `make reproduce` runs, on the design frozen by `make design` (experiments.freeze)
EVALUATION = ("main", "pareto", "ablation", "sensitivity", "heldout", FMU_EXPERIMENT)


@dataclass(frozen=True)
class Run:
    experiment: str
    scenario: str
    controller: str  # one of CONTROLLERS
    model: str  # prediction model of the MPC ("" for the rule-based controller)
    # "nominal", "<subsystem.field>*<factor>", "design:<step>", "design:<step>@<subsystem.field>*<factor>",
    # "rb:<json>" (rule-based settings changed from the controller's own), "mpc:comfort*<factor>",
    # "mpc:persistence" or "mpc:estimated"
    variant: str
    seed: int

    def key(self) -> str:
        """Cache key: the run's fields, its scenario's definition and :func:`openev.experiments.cache.code_version`
        (with the C plant's sources for the ``fmu`` experiment)."""
        blob = (json.dumps(asdict(self), sort_keys=True) + scenarios.definition_digest(self.scenario)
                + code_version(fmu=self.experiment == FMU_EXPERIMENT))
        if self.controller == "rule_based_tuned":  # the frozen design is an input of its runs
            from .freeze import tuned_config

            blob += repr(tuned_config())
        return hashlib.sha256(blob.encode()).hexdigest()[:24]


def split_variant(variant: str) -> tuple[str | None, str]:
    """(design step or None, parameter variant) of a run's variant: ``"design:grad_80@battery.r0_ref_ohm*0.8"``
    -> ``("grad_80", "battery.r0_ref_ohm*0.8")``, ``"design:plain"`` -> ``("plain", "nominal")``."""
    if variant.startswith("mpc:"):
        mpc_variant(variant)  # checks it
        return None, "nominal"
    if not variant.startswith("design:"):
        return None, variant
    step, _, params = variant.removeprefix("design:").partition("@")
    if step not in DESIGN_STEPS:
        raise ValueError(f"unknown design step {step!r}; choose one of {list(DESIGN_STEPS)}")
    return step, params or "nominal"


def mpc_variant(variant: str) -> tuple[str, float]:
    """(kind, factor) of an MPC variant: ``"mpc:comfort*0.5"`` -> ``("comfort", 0.5)``,
    ``"mpc:persistence"`` -> ``("persistence", 1.0)``."""
    kind, _, fac = variant.removeprefix("mpc:").partition("*")
    if kind not in ("comfort", "persistence", "estimated") or (kind == "comfort") != bool(fac):
        raise ValueError(f"unknown MPC variant {variant!r}; choose mpc:comfort*<factor>, mpc:persistence or "
                         "mpc:estimated")
    return kind, float(fac) if fac else 1.0


def controller_variant(variant: str) -> str:
    """The part of a run's variant that changes the controller (what lock-step members must share):
    ``"mpc:<...>"``, ``"rb:<...>"`` or the design step; ``""`` for a plant variant or ``"nominal"``."""
    if variant.startswith(("mpc:", "rb:")):
        return variant
    return split_variant(variant)[0] or ""


def variant_params(variant: str) -> tuple[PlantParams, PlantParams]:
    """(plant params, controller params) of a variant.

    A plant parameter perturbs only the plant (the controllers keep the nominal design); a
    guard perturbs only what the controllers are told.  ``guards.t_batt_guard_margin`` scales
    the margin between the pack's shield threshold and its hard limit (a temperature in
    kelvin cannot sensibly be scaled by 20 %).
    """
    nominal = PlantParams()
    variant = split_variant(variant)[1]
    if variant == "nominal" or variant.startswith(("rb:", "mpc:")):  # controller variants
        return nominal, nominal
    path, _, fac = variant.partition("*")
    factor = float(fac)
    if path == "guards.t_batt_guard_margin":
        g = nominal.guards
        margin = (g.t_batt_max_K - g.t_batt_guard_K) * factor
        return nominal, dataclasses.replace(nominal, guards=dataclasses.replace(g, t_batt_guard_K=g.t_batt_max_K - margin))
    varied = perturb(nominal, path, factor)
    return (nominal, varied) if path.startswith("guards.") else (varied, nominal)


def plan(experiment: str) -> list[Run]:
    """Every run of an experiment (one of :data:`EXPERIMENTS`)."""
    keys = list(scenarios.SCENARIOS)
    trio = (("rule_based", ""), ("rule_based_tuned", ""), ("mpc", "sciml"))
    if experiment == "main":
        return [Run("main", s, c, m, "nominal", seed) for s in keys for seed in MAIN_SEEDS for c, m in trio]
    if experiment == "pareto":  # the fronts' other points (their nominal points are main's)
        return ([Run("pareto", s, "rule_based_tuned", "", offset_variant(o), seed) for o in PARETO_OFFSETS_K
                 for s in keys for seed in PARETO_SEEDS]
                + [Run("pareto", s, "mpc", "sciml", f"mpc:comfort*{f:g}", seed) for f in PARETO_COMFORT_SCALES
                   for s in keys for seed in PARETO_SEEDS])
    if experiment == "ablation":
        return ([Run("ablation", s, "mpc", m, "nominal", seed) for s in keys for seed in ABLATION_SEEDS for m in MODELS]
                + [Run("ablation", s, "mpc", "sciml", v, seed) for v in INFO_VARIANTS for s in keys for seed in INFO_SEEDS])
    if experiment == "sensitivity":
        return [Run("sensitivity", s, c, m, v, seed) for v in SENSITIVITY_VARIANTS for s in keys for seed in SENSITIVITY_SEEDS
                for c, m in trio[1:]]
    if experiment == "design":
        return ([Run("design", s, "rule_based", "", "nominal", seed) for s in keys for seed in DESIGN_SEEDS]
                + [Run("design", s, "mpc", "sciml", f"design:{step}", seed) for step in DESIGN_STEPS
                   for s in keys for seed in DESIGN_SEEDS])
    if experiment == "design_check":
        return ([Run("design_check", s, "rule_based", "", v, seed) for v in SENSITIVITY_VARIANTS for s in keys
                 for seed in DESIGN_CHECK_SEEDS]
                + [Run("design_check", s, "mpc", "sciml", f"design:{step}@{v}", seed) for step in DESIGN_CHECK_STEPS
                   for v in SENSITIVITY_VARIANTS for s in keys for seed in DESIGN_CHECK_SEEDS])
    if experiment == "heldout":
        return [Run("heldout", s, c, m, "nominal", seed) for s in scenarios.HELDOUT for seed in HELDOUT_SEEDS
                for c, m in trio]
    if experiment == FMU_EXPERIMENT:
        return [Run(FMU_EXPERIMENT, s, c, m, "nominal", seed) for s in keys for seed in FMU_SEEDS for c, m in trio]
    raise ValueError(f"unknown experiment {experiment!r}; choose one of {list(EXPERIMENTS)}")


def offset_variant(offset_K: float) -> str:
    """The run variant of the tuned baseline with its comfort target shifted by ``offset_K``."""
    return "rb:" + json.dumps({"target_offset_K": float(offset_K)})


def parameter_value(variant: str) -> float:
    """Nominal value of the parameter a sensitivity variant scales (NaN for the guard margin)."""
    path = variant.partition("*")[0]
    return get(PlantParams(), path) if path != "guards.t_batt_guard_margin" else float("nan")
