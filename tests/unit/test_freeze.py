"""The frozen design record: written once, read back as the tuned baseline, and any later change is reported."""

import dataclasses
import json

import pytest

from openev.control import RuleBasedConfig
from openev.experiments import freeze


def test_a_frozen_design_reports_every_later_change(tmp_path):
    path = tmp_path / "design_freeze.json"
    tuned = RuleBasedConfig(kp_per_K=0.4, comfort_target=True)
    assert freeze.problems(path) and "make design" in freeze.problems(path)[0]  # not frozen yet
    with pytest.raises(FileNotFoundError, match="make design"):
        freeze.tuned_config(path)
    freeze.write(tuned, path)
    assert freeze.problems(path) == []
    assert freeze.tuned_config(path) == tuned
    rec = json.loads(path.read_text())
    rec["baseline_tuned_settings"]["kp_per_K"] = 0.25  # edited by hand: its digest no longer matches
    rec["mpc"], rec["families"]["A"] = "0" * 64, "0" * 64
    path.write_text(json.dumps(rec))
    assert freeze.problems(path) == ["mpc changed since the design was frozen",
                                     "baseline_tuned changed since the design was frozen",
                                     "scenario family 'A' changed since the design was frozen"]
    assert set(rec["families"]) >= {"REAL_cold", "HO_tampa_humid"}  # the held-out families are frozen too
    assert dataclasses.asdict(tuned).keys() == rec["baseline_tuned_settings"].keys()
