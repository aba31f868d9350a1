"""Fingerprints of closed-loop runs, printed as JSON: run by ``test_same_bits.py`` in processes whose
numpy, C library, numba and BLAS are made to pick other kernels (not a test module itself).

Every fingerprint is the sha256 of a run's whole 1 s frame (every numeric column's bytes) and of its
KPIs: models Sci-ML (two members in lock-step and one alone), nominal, black box, Koopman and oracle,
the state-estimated MPC, the rule-based controller on fixed and TMY3 weather, both on the FMU plant,
and the disturbances of every scenario family.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys

import numpy as np


def digest(frame, kpis=None) -> str:
    h = hashlib.sha256()
    num = frame.select_dtypes("number")
    h.update(",".join(num.columns).encode())
    h.update(np.ascontiguousarray(num.to_numpy(dtype=float)).tobytes())
    if kpis is not None:
        h.update(json.dumps({k: float(v) for k, v in sorted(kpis.items())}).encode())
    return h.hexdigest()


def fingerprints() -> dict[str, str]:
    from openev import control, episode, fmu, scenarios
    from openev.experiments import runner

    out = {}
    for key in (*scenarios.SCENARIOS, *scenarios.HELDOUT):
        d = scenarios.get(key).disturbances(0)
        out[f"disturbances/{key}"] = hashlib.sha256(np.ascontiguousarray(d.to_numpy(dtype=float)).tobytes()).hexdigest()
    models = runner._models()
    short = dataclasses.replace(scenarios.get("E").trip(0), cycles=("us06",))  # 600 s, 42 degC
    cold = dataclasses.replace(scenarios.get("REAL_cold").trip(0), cycles=("udds",))
    cfg = control.MPCConfig()
    pair = episode.run_episodes(short, [control.CEMMPC(models["sciml"], cfg) for _ in range(2)], [0, 1])
    alone = episode.run_episode(short, control.CEMMPC(models["sciml"], cfg), 1)
    out["mpc/sciml/lock-step seed 0"] = digest(*pair[0])
    out["mpc/sciml/lock-step seed 1"] = digest(*pair[1])
    out["mpc/sciml/alone seed 1"] = digest(*alone)
    for name in ("nominal", "blackbox", "koopman", "oracle"):
        out[f"mpc/{name}"] = digest(*episode.run_episode(short, control.CEMMPC(models[name], cfg), 0))
    est = control.StateEstimated(control.CEMMPC(models["sciml"], cfg), models["nominal"])
    out["mpc/sciml/estimated state"] = digest(*episode.run_episode(cold, est, 0))
    out["rule_based/fixed weather"] = digest(*episode.run_episode(short, control.RuleBased(), 0))
    out["rule_based/TMY3"] = digest(*episode.run_episode(cold, control.RuleBased(), 0))
    out["fmu/rule_based"] = digest(*episode.run_episode(short, control.RuleBased(), 0, plant_model=fmu.FMUPlant()))
    out["fmu/mpc/nominal"] = digest(*episode.run_episode(short, control.CEMMPC(models["nominal"], cfg), 0,
                                                         plant_model=fmu.FMUPlant()))
    return out


if __name__ == "__main__":
    json.dump(fingerprints(), sys.stdout, indent=1, sort_keys=True)
