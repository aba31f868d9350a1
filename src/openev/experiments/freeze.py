"""The frozen design: what both controllers are, recorded before any evaluation run.

:func:`design_record` digests every choice a design step may make -- the MPC's configuration, the
tuned rule-based baseline, the production default kept beside it, and the scenario families that
define the trips -- and ``make design`` writes it to ``results/design_freeze.json``
(:func:`write`).  An evaluation run refuses to start while :func:`problems` reports a difference
(a choice changed after the freeze must go through ``make design`` again), so the evaluation of
a frozen design is run once, on that design.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from .. import paths, scenarios
from ..control import MPCConfig, RuleBasedConfig

FREEZE_PATH = paths.RESULTS / "design_freeze.json"


def _digest(obj) -> str:
    return hashlib.sha256(repr(obj).encode()).hexdigest()


def design_record(tuned: RuleBasedConfig) -> dict:
    """The digests of the frozen choices (``tuned``: the tuned baseline's configuration)."""
    return {"mpc": _digest(MPCConfig()), "baseline_tuned": _digest(tuned),
            "baseline_production_default": _digest(RuleBasedConfig()),
            "families": {k: scenarios.definition_digest(k) for k in scenarios.SCENARIOS}}


def write(tuned: RuleBasedConfig, path: Path = FREEZE_PATH) -> Path:
    """Record the frozen design (``make design``, after the MPC's steps and the baseline's search)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(design_record(tuned), indent=1, sort_keys=True) + "\n")
    return path


def problems(tuned: RuleBasedConfig, path: Path = FREEZE_PATH) -> list[str]:
    """What differs between the design as it is now and as it was frozen (empty: unchanged)."""
    if not path.is_file():
        return [f"{path.name} is missing: run `make design` to freeze the design before evaluating it"]
    rec, now = json.loads(path.read_text()), design_record(tuned)
    out = [f"{k} changed since the design was frozen" for k in ("mpc", "baseline_tuned", "baseline_production_default")
           if rec.get(k) != now[k]]
    out += [f"scenario family {k!r} changed since the design was frozen"
            for k in sorted(set(now["families"]) | set(rec.get("families", {})))
            if rec.get("families", {}).get(k) != now["families"].get(k)]
    return out
