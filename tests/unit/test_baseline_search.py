"""The rule-based baseline's tuning: variants round-trip, the coordinate search keeps the best."""

import pandas as pd
import pytest

from openev.control import RuleBasedConfig
from openev.experiments import baseline


def test_a_configuration_is_a_run_variant_and_back():
    cfg = RuleBasedConfig(kp_per_K=0.4, comfort_target=True, target_offset_K=-0.5)
    v = baseline.variant_of(cfg)
    assert v.startswith("rb:") and baseline.config_of(v) == cfg
    assert baseline.variant_of(RuleBasedConfig()) == "nominal" and baseline.config_of("nominal") == RuleBasedConfig()
    with pytest.raises(ValueError, match="unknown field 'gain'"):
        baseline.config_of('rb:{"gain": 1}')
    runs = baseline.runs_of(cfg, ["A", "C"])
    assert len(runs) == 2 * len(baseline.DEVELOPMENT_SEEDS) and {r.seed for r in runs} == set(baseline.DEVELOPMENT_SEEDS)
    assert not set(baseline.DEVELOPMENT_SEEDS) & set(range(15))  # never an evaluation seed


def test_the_coordinate_search_keeps_each_groups_best_and_records_every_candidate():
    """On a synthetic objective with a known minimum inside the grids, the search finds it."""
    target = {"kp_per_K": 0.4, "ti_s": 150.0, "pump_idle": 0.5, "comfort_target": True, "target_offset_K": 0.5}

    def objective(cfg):  # lower is better; each field's distance from the target
        return 1.0 + sum(abs(float(getattr(cfg, k)) - float(v)) for k, v in target.items())

    calls = []

    def run_all(runs):
        calls.append(len(runs))
        cfg = baseline.config_of(runs[0].variant)
        return pd.DataFrame([{"scenario": r.scenario, "objective_J": objective(cfg) * (2.0 if r.scenario == "C" else 1.0)}
                             for r in runs])

    best, hist = baseline.search(run_all, ["A", "C"], rounds=1)
    for k, v in target.items():
        assert getattr(best, k) == v
    assert len(hist) == sum(len(c) for _, c in baseline.SEARCH) and hist.chosen.sum() == len(baseline.SEARCH)
    assert hist.groupby("group").apply(lambda g: g.loc[g.chosen, "score"].iloc[0] == g.score.min()).all()
    # the score is relative to the production default's objective, family by family
    assert hist.score.min() == pytest.approx(objective(best) / objective(RuleBasedConfig()))
    assert all(n == 2 * len(baseline.DEVELOPMENT_SEEDS) for n in calls)
