"""The frozen design record: written once, and any later change of a choice is reported."""

import dataclasses
import json

from openev.control import RuleBasedConfig
from openev.experiments import freeze


def test_a_frozen_design_reports_every_later_change(tmp_path):
    path = tmp_path / "design_freeze.json"
    tuned = RuleBasedConfig(kp_per_K=0.4, comfort_target=True)
    assert freeze.problems(tuned, path) and "make design" in freeze.problems(tuned, path)[0]  # not frozen yet
    freeze.write(tuned, path)
    assert freeze.problems(tuned, path) == []
    assert freeze.problems(dataclasses.replace(tuned, kp_per_K=0.25), path) == ["baseline_tuned changed since the design "
                                                                               "was frozen"]
    rec = json.loads(path.read_text())
    rec["mpc"], rec["families"]["A"] = "0" * 64, "0" * 64
    path.write_text(json.dumps(rec))
    assert freeze.problems(tuned, path) == ["mpc changed since the design was frozen",
                                            "scenario family 'A' changed since the design was frozen"]
