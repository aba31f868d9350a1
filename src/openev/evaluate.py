"""``openev evaluate``: score a user's controller exactly as the paper scores its own.

The controller is named ``module:factory`` (``factory()`` returns an object with
``act(observation, forecast) -> u`` and optionally ``reset(scenario, seed)``).  It runs on
every scenario (or those asked for) and seed on the Python or the FMU plant, with the
shared forecaster; the rule-based controller and the paper's shielded Sci-ML MPC run on the
same seeds (their runs come from the cached run engine, so repeated evaluations are fast).
Printed and written: the KPI table, the gains of both controllers over the rule-based one,
and, with at least six seeds, the paired Wilcoxon test with Holm's correction.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pandas as pd

from . import control, episode, experiments, metrics, scenarios
from .experiments import runner
from .params import PlantParams


def load_factory(spec: str):
    """``'package.module:factory'`` (or ``path/to/file.py:factory``) -> the factory callable."""
    mod_name, sep, attr = spec.partition(":")
    if not sep or not attr:
        raise ValueError(f"--controller must look like module:factory, got {spec!r}")
    if mod_name.endswith(".py"):
        path = Path(mod_name).resolve()
        if not path.is_file():
            raise FileNotFoundError(f"no such controller file: {path}")
        sys.path.insert(0, str(path.parent))
        mod_name = path.stem
    module = importlib.import_module(mod_name)
    try:
        return getattr(module, attr)
    except AttributeError:
        raise AttributeError(f"{mod_name!r} has no attribute {attr!r}") from None


def _run(ctrl, key: str, seed: int, plant_kind: str, p: PlantParams) -> dict:
    plant_model = None
    if plant_kind == "fmu":
        from .fmu.plant import FMUPlant

        plant_model = FMUPlant(p)
    try:
        _, k = episode.run_episode(scenarios.get(key), ctrl, seed, params=p, plant_model=plant_model,
                                   forecaster=control.Forecaster(horizon=control.MPCConfig().horizon))
    finally:
        if plant_model is not None:
            plant_model.close()
    return k


def evaluate(spec: str, plant_kind: str = "python", seeds: int = 3, keys=None, progress: bool = True) -> dict:
    """KPIs of the user's, the rule-based and the paper's MPC controller, their gains and statistics."""
    factory = load_factory(spec)
    keys = list(keys or scenarios.SCENARIOS)
    p = PlantParams()
    rows = []
    if plant_kind == "python":  # the baselines through the cached run engine
        runs = [experiments.Run("evaluate", k, c, m, "nominal", s) for k in keys for s in range(seeds)
                for c, m in (("rule_based", ""), ("mpc", "sciml"))]
        base = experiments.run_all(runs, progress=progress)
        for r in base.itertuples():
            rows.append({"scenario": r.scenario, "seed": r.seed,
                         "controller": "rule_based" if r.controller == "rule_based" else "paper_mpc",
                         **{m: getattr(r, m) for m in metrics.ALL_METRICS}})
    for k in keys:
        for s in range(seeds):
            if plant_kind != "python":
                models = runner._models()
                for name, ctrl in (("rule_based", control.RuleBased()), ("paper_mpc", control.CEMMPC(models["sciml"]))):
                    rows.append({"scenario": k, "seed": s, "controller": name, **_run(ctrl, k, s, plant_kind, p)})
            ctrl = factory()
            rows.append({"scenario": k, "seed": s, "controller": "yours", **_run(ctrl, k, s, plant_kind, p)})
            if progress:
                print(f"  {k} seed {s}: done", file=sys.stderr)
    kpis = pd.DataFrame(rows).assign(model="", variant="nominal")
    gains = pd.concat([experiments.gains(kpis, candidate=(c, "")).assign(controller=c) for c in ("yours", "paper_mpc")],
                      ignore_index=True)
    table = gains.groupby(["controller", "scenario", "metric"], sort=False).gain_pct.mean().unstack("metric")
    table = table[list(metrics.GAIN_METRICS)].reset_index()
    stats = None
    if seeds >= 6:
        stats = pd.concat([experiments.statistics(gains[gains.controller == c]).assign(controller=c)
                           for c in ("yours", "paper_mpc")], ignore_index=True)
    return {"kpis": kpis, "gains": gains, "table": table, "stats": stats}


def main(args) -> int:
    res = evaluate(args.controller, args.plant, args.seeds, args.scenarios)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res["kpis"].to_csv(out / "kpis.csv", index=False)
    res["table"].to_csv(out / "gains.csv", index=False)
    with pd.option_context("display.float_format", "{:.1f}".format, "display.width", 160):
        print("\nmean gain over the rule-based controller [%] (positive = better)")
        print(res["table"].to_string(index=False))
    if res["stats"] is not None:
        res["stats"].to_csv(out / "stats.csv", index=False)
        s = res["stats"]
        for c in ("yours", "paper_mpc"):
            sc = s[s.controller == c]
            print(f"{c}: {int((sc.mean_gain_pct > 0).sum())}/{len(sc)} positive, "
                  f"{int(((sc.p_holm < 0.01) & (sc.rbc == 1.0)).sum())} significant (Holm p < 0.01, rank-biserial 1)")
    else:
        print(f"(statistics need at least 6 seeds; ran {args.seeds})")
    print(f"written: {out}/kpis.csv, {out}/gains.csv" + (f", {out}/stats.csv" if res["stats"] is not None else ""))
    return 0
