"""The frozen design: what both controllers are, recorded before any evaluation run.

:func:`design_record` holds every choice a design step may make -- the MPC's configuration (its
digest), the tuned rule-based baseline (its settings, as the search chose them, and their digest),
the production default kept beside it, and the scenario families that define the trips -- and
``make design`` writes it to ``results/design_freeze.json`` (:func:`write`, after the baseline's
search).  The evaluation experiments refuse to start while :func:`problems` reports a difference (a
choice changed after the freeze must go through ``make design`` again), so the evaluation of a
frozen design is run once, on that design.  The tuned baseline of every evaluation run is
:func:`tuned_config`, read from the record.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from functools import lru_cache
from pathlib import Path

from .. import paths, scenarios
from ..control import MPCConfig, RuleBasedConfig

FREEZE_PATH = paths.RESULTS / "design_freeze.json"


def _digest(obj) -> str:
    return hashlib.sha256(repr(obj).encode()).hexdigest()


def design_record(tuned: RuleBasedConfig) -> dict:
    """The frozen choices (``tuned``: the tuned baseline's configuration) and their digests."""
    return {"mpc": _digest(MPCConfig()), "baseline_tuned": _digest(tuned),
            "baseline_tuned_settings": dataclasses.asdict(tuned),
            "baseline_production_default": _digest(RuleBasedConfig()),
            "families": {k: scenarios.definition_digest(k) for k in (*scenarios.SCENARIOS, *scenarios.HELDOUT)}}


def write(tuned: RuleBasedConfig, path: Path = FREEZE_PATH) -> Path:
    """Record the frozen design (``make design``, after the MPC's steps and the baseline's search)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(design_record(tuned), indent=1, sort_keys=True) + "\n"
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
    tuned_config.cache_clear()
    return path


@lru_cache(maxsize=4)
def tuned_config(path: Path = FREEZE_PATH) -> RuleBasedConfig:
    """The tuned baseline as frozen in ``results/design_freeze.json``."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"{path} is missing: run `make design` (it tunes the rule-based baseline on the "
                                "development seeds and freezes both designs) before an evaluation run")
    rec = json.loads(Path(path).read_text())
    return RuleBasedConfig(**rec["baseline_tuned_settings"])


def problems(path: Path = FREEZE_PATH) -> list[str]:
    """What differs between the design as it is now and as it was frozen (empty: unchanged)."""
    if not Path(path).is_file():
        return [f"{Path(path).name} is missing: run `make design` to freeze the design before evaluating it"]
    rec = json.loads(Path(path).read_text())
    now = design_record(RuleBasedConfig(**rec.get("baseline_tuned_settings", {})))
    out = [f"{k} changed since the design was frozen" for k in ("mpc", "baseline_tuned", "baseline_production_default")
           if rec.get(k) != now[k]]
    out += [f"scenario family {k!r} changed since the design was frozen"
            for k in sorted(set(now["families"]) | set(rec.get("families", {})))
            if rec.get("families", {}).get(k) != now["families"].get(k)]
    return out
