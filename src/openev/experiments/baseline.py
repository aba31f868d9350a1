"""Tuning the rule-based baseline: the same design budget as the MPC, on development trips only.

The production default (:class:`openev.control.RuleBasedConfig`) is tuned by a coordinate search
over the groups of :data:`SEARCH`, in that order, :data:`ROUNDS` times: each group's candidates
replace that group's fields of the current best configuration, every candidate drives the six
families' development seeds :data:`DEVELOPMENT_SEEDS`, and the one with the lowest
:func:`score` becomes the current best.  The score is the objective the MPC minimises in
prediction, scored on what happened (:func:`openev.control.trajectory_cost`), as the mean over the
families of its seed-mean relative to the production default's: the MPC's cost terms are the
paper's KPIs, so both controllers are designed for one objective.

A candidate is a run variant ``rb:<json>`` of the fields it changes from the production default
(:func:`variant_of`, :func:`config_of`); its runs are ordinary cached runs of the experiment
``baseline_design``, so the search resumes where it stopped and reruns nothing.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd

from ..control import RuleBasedConfig
from ..control.rule_based import RAD_AMB, RAD_SUN_K_PER_KW
from ..units import c_to_k
from .plan import DESIGN_SEEDS, Run

EXPERIMENT = "baseline_design"
DEVELOPMENT_SEEDS = DESIGN_SEEDS  # the MPC's development seeds: disjoint from the evaluation seeds
ROUNDS = 2
PREFIX = "rb:"


def _c(t):
    return c_to_k(t).item()


# each group: the candidates for its fields (the production default's values among them); the
# fresh-air floor never goes below the production floor the MPC also keeps
SEARCH: tuple[tuple[str, tuple[dict, ...]], ...] = (
    ("target", ({"comfort_target": False},)
     + tuple({"comfort_target": True, "rad_sun_K_per_kW": RAD_SUN_K_PER_KW, "rad_amb": RAD_AMB, "target_offset_K": o}
             for o in (-1.0, -0.5, 0.0, 0.5, 1.0))),
    ("thermostat", tuple({"kp_per_K": kp, "ti_s": ti} for kp in (0.15, 0.25, 0.4) for ti in (150.0, 300.0, 600.0))),
    ("fresh_air", tuple({"fresh_min": f, "co2_on_ppm": on, "co2_off_ppm": on - 200.0}
                        for f in (0.2, 0.25, 0.3) for on in (900.0, 1100.0, 1300.0))),
    ("pump", tuple({"pump_idle": v} for v in (0.15, 0.3, 0.5))),
    ("battery", tuple({"batt_cool_on_K": _c(on), "batt_cool_off_K": _c(on - 3.0), "batt_heat_on_K": _c(hon),
                       "batt_heat_off_K": _c(hon + 5.0)} for on in (33.0, 35.0, 37.0) for hon in (3.0, 5.0, 8.0))),
    ("capacity", tuple({"share_batt": s, "comp_batt": c} for s in (0.2, 0.3, 0.5) for c in (0.4, 0.6, 0.8))),
)


def variant_of(cfg: RuleBasedConfig) -> str:
    """The run variant of a configuration: ``rb:`` and the JSON of the fields that differ from the
    production default (``"nominal"`` for the default itself)."""
    default = RuleBasedConfig()
    diff = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)
            if getattr(cfg, f.name) != getattr(default, f.name)}
    return PREFIX + json.dumps(diff, sort_keys=True) if diff else "nominal"


def config_of(variant: str, base: RuleBasedConfig | None = None) -> RuleBasedConfig:
    """The settings a variant gives the controller whose own settings are ``base`` (default: the
    production default): ``base`` with the fields of ``rb:<json>`` replaced; ``"nominal"`` and plant
    variants leave ``base`` as it is.  For the production default, :func:`variant_of` inverted."""
    base = base or RuleBasedConfig()
    if not variant.startswith(PREFIX):
        return base
    fields = {f.name for f in dataclasses.fields(RuleBasedConfig)}
    changes = json.loads(variant.removeprefix(PREFIX))
    unknown = sorted(set(changes) - fields)
    if unknown:
        raise ValueError(f"rule-based variant {variant!r}: unknown field {unknown[0]!r}")
    return dataclasses.replace(base, **changes)


def runs_of(cfg: RuleBasedConfig, scenario_keys) -> list[Run]:
    """The development runs of one candidate configuration."""
    v = variant_of(cfg)
    return [Run(EXPERIMENT, s, "rule_based", "", v, seed) for s in scenario_keys for seed in DEVELOPMENT_SEEDS]


def score(results: pd.DataFrame, reference: pd.DataFrame) -> float:
    """Mean over the families of the seed-mean objective J relative to the production default's."""
    mine = results.groupby("scenario")["objective_J"].mean()
    ref = reference.groupby("scenario")["objective_J"].mean()
    return float((mine / ref.loc[mine.index]).mean())


def search(run_all, scenario_keys, rounds: int = ROUNDS) -> tuple[RuleBasedConfig, pd.DataFrame]:
    """The coordinate search (module docstring).  ``run_all(runs) -> DataFrame`` executes or takes
    from the cache (:func:`openev.experiments.run_all`).  Returns the chosen configuration and the
    history: one row per evaluated candidate (round, group, variant, score, chosen)."""
    best = RuleBasedConfig()
    reference = run_all(runs_of(best, scenario_keys))
    history = []
    for rnd in range(1, rounds + 1):
        for group, candidates in SEARCH:
            scored = []
            for change in candidates:
                cfg = dataclasses.replace(best, **change)
                s = score(run_all(runs_of(cfg, scenario_keys)), reference)
                scored.append((s, cfg))
                history.append({"round": rnd, "group": group, "variant": variant_of(cfg), "score": s})
            i = int(np.argmin([s for s, _ in scored]))  # ties: the first listed
            best = scored[i][1]
            history[-len(candidates) + i]["chosen"] = True
    hist = pd.DataFrame(history)
    hist["chosen"] = hist.get("chosen", False)
    hist["chosen"] = hist["chosen"].fillna(False).astype(bool)
    return best, hist
