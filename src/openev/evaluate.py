"""``openev evaluate``: score a user's controller exactly as the paper scores its own.

The controller is named ``module:factory`` or ``path/to/file.py:factory`` (the file is
executed, as any import is); ``factory()`` returns an object with
``act(observation, forecast) -> u`` and optionally ``reset(scenario, seed)``).  It runs on
every scenario (or those asked for) and seed on the Python or the FMU plant, with the
shared forecaster; the rule-based controller and the paper's shielded Sci-ML MPC run on the
same seeds (their runs come from the cached run engine, so repeated evaluations are fast).
Printed and written: the KPI table, the gains of both controllers over the rule-based one,
and, with at least six seeds, the paired Wilcoxon test with Holm's correction.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from . import control, episode, experiments, metrics, scenarios
from .experiments import cache, runner
from .params import PlantParams
from .vocabulary import CONTROL_DT_S, INPUTS, N_U


def load_factory(spec: str):
    """``'package.module:factory'`` or ``'path/to/file.py:factory'`` -> the factory callable.

    A file is *executed* (imported) under a module name of its own (``openev_user_<hash>``),
    so a file called ``json.py`` neither shadows nor is shadowed by the standard library.
    """
    mod_name, sep, attr = spec.rpartition(":")
    if not sep or not mod_name or not attr:
        raise ValueError(f"--controller must look like module:factory or path/to/file.py:factory, got {spec!r}")
    if mod_name.endswith(".py"):
        path = Path(mod_name).resolve()
        if not path.is_file():
            raise FileNotFoundError(f"no such controller file: {path}")
        unique = f"openev_user_{hashlib.sha256(str(path).encode()).hexdigest()[:12]}_{path.stem}"
        spec_ = importlib.util.spec_from_file_location(unique, path)
        module = importlib.util.module_from_spec(spec_)
        sys.modules[unique] = module
        spec_.loader.exec_module(module)
    else:
        module = importlib.import_module(mod_name)
    factory = getattr(module, attr, None)
    if factory is None:
        raise AttributeError(f"{mod_name!r} has no attribute {attr!r}")
    if not callable(factory):
        raise TypeError(f"{spec!r} is not callable: --controller names a factory that returns a controller")
    return factory


def controller_version(spec: str) -> str:
    """sha256 of the factory spec and its module's source: finished runs are reused only for the same code."""
    mod_name = spec.rpartition(":")[0]
    path = Path(mod_name).resolve() if mod_name.endswith(".py") else None
    if path is None:
        found = importlib.util.find_spec(mod_name)
        path = Path(found.origin) if found is not None and found.origin else None
    h = hashlib.sha256(spec.encode())
    if path is not None and path.is_file():
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


class _Checked:
    """A user's controller inside the benchmark: checks every command, times every decision, names
    the scenario, seed and time of any failure, and shows progress in control steps."""

    def __init__(self, ctrl, name: str, key: str, seed: int, timeout_s: float | None, bar=None):
        if not hasattr(ctrl, "act"):
            raise TypeError(f"the factory returned {type(ctrl).__name__!r}, which has no act(observation, forecast)")
        self.ctrl, self.name, self.key, self.seed, self.timeout_s, self.bar = ctrl, name, key, seed, timeout_s, bar
        self.worst_s = 0.0

    def reset(self, scenario, seed):
        if hasattr(self.ctrl, "reset"):
            self._call(lambda: self.ctrl.reset(scenario, seed), 0.0)

    def _where(self, t) -> str:
        return f"controller {self.name!r} in scenario {self.key}, seed {self.seed}, at t = {t:g} s"

    def _call(self, fn, t):
        try:
            return fn()
        except Exception as exc:  # noqa: BLE001 (re-raised with where it happened)
            raise RuntimeError(f"{self._where(t)}: {type(exc).__name__}: {exc}") from exc

    def act(self, obs, forecast):
        t0 = time.perf_counter()
        u = self._call(lambda: self.ctrl.act(obs, forecast), obs.time_s)
        dt = time.perf_counter() - t0
        self.worst_s = max(self.worst_s, dt)
        if self.timeout_s is not None and dt > self.timeout_s:
            raise TimeoutError(f"{self._where(obs.time_s)}: one decision took {dt:.2f} s, "
                               f"more than the limit of {self.timeout_s:g} s (--decision-timeout)")
        arr = np.asarray(u, dtype=float) if np.ndim(u) else None
        if arr is None or arr.shape != (N_U,):
            shape = "a scalar" if arr is None else f"shape {arr.shape}"
            raise ValueError(f"{self._where(obs.time_s)} returned {shape}; act() must return {N_U} commands "
                             f"[{', '.join(INPUTS)}], each in [0, 1]")
        if self.bar is not None:
            self.bar.update(1)
        return arr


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


def check_out(out) -> Path:
    """The output folder, created; an error before anything runs if it is an existing file."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


SEEDS = 6  # seeds 0..5 per scenario: the fewest the paired Wilcoxon test with Holm's correction needs


def evaluate(spec: str, plant_kind: str = "python", seeds: int = SEEDS, keys=None, progress: bool = True,
             out: Path | str | None = None, decision_timeout_s: float | None = None) -> dict:
    """KPIs of the user's, the rule-based and the paper's MPC controller, their gains and statistics.

    Every argument is checked before anything runs.  With ``out``, each finished run of the
    user's controller is appended to ``out/runs_yours.jsonl`` at once, and a rerun with the same
    controller code (:func:`controller_version`), plant, scenario definitions and package version
    (:func:`run_version`) takes those runs from there: an interrupted or failed evaluation resumes,
    and an edited scenario file or package is recomputed (said on stderr).
    """
    if plant_kind not in ("python", "fmu"):
        raise ValueError(f"--plant must be python or fmu, got {plant_kind!r}")
    if int(seeds) != seeds or seeds < 1:
        raise ValueError(f"--seeds must be a positive integer (seeds 0..N-1), got {seeds!r}")
    if decision_timeout_s is not None and not decision_timeout_s > 0:
        raise ValueError(f"--decision-timeout must be positive seconds, got {decision_timeout_s!r}")
    keys = [str(Path(k).resolve()) if scenarios.is_file_spec(k) else k for k in (keys or scenarios.SCENARIOS)]
    for k in keys:
        scenarios.get(k)  # an unknown key or a bad scenario file is an error now, not after the other scenarios ran
    factory = load_factory(spec)
    _Checked(factory(), spec, keys[0], 0, None)  # the factory returns a controller (checked once, up front)
    out = check_out(out) if out is not None else None
    version = controller_version(spec)
    done, notes = _finished(out, version, plant_kind, keys) if out is not None else ({}, [])
    for note in notes:
        print(note, file=sys.stderr)
    p = PlantParams()
    rows = []
    if plant_kind == "python":  # the baselines through the cached run engine
        runs = [experiments.Run("evaluate", k, c, m, "nominal", s) for k in keys for s in range(seeds)
                for c, m in (("rule_based", ""), ("rule_based_tuned", ""), ("mpc", "sciml"))]
        base = experiments.run_all(runs, progress=progress)
        for r in base.itertuples():
            rows.append({"scenario": r.scenario, "seed": r.seed,
                         "controller": "paper_mpc" if r.controller == "mpc" else r.controller,
                         **{m: getattr(r, m) for m in metrics.ALL_METRICS}})
    todo = [(k, s) for k in keys for s in range(seeds)]
    for i, (k, s) in enumerate(todo):
        if plant_kind != "python":
            predictors = runner._models()
            for name, ctrl in (("rule_based", control.RuleBased()),
                               ("rule_based_tuned", control.RuleBased(experiments.freeze.tuned_config())),
                               ("paper_mpc", control.CEMMPC(predictors["sciml"]))):
                rows.append({"scenario": k, "seed": s, "controller": name, **_run(ctrl, k, s, plant_kind, p)})
        if (k, s) in done:
            rows.append({"scenario": k, "seed": s, "controller": "yours", **done[(k, s)]})
            continue
        bar = None
        if progress:
            from tqdm import tqdm

            n_steps = -(-int(scenarios.get(k).duration_s) // int(CONTROL_DT_S))
            bar = tqdm(total=n_steps, desc=f"yours {k} seed {s} ({i + 1}/{len(todo)})", unit="step",
                       leave=False, dynamic_ncols=True)
        try:
            kpi = _run(_Checked(factory(), spec, k, s, decision_timeout_s, bar), k, s, plant_kind, p)
        except KeyboardInterrupt:
            saved = f"; {len(done)} finished runs are in {out / RUNS_FILE}, rerun the same command to resume" if out else ""
            print(f"\ninterrupted in scenario {k}, seed {s}{saved}", file=sys.stderr)
            raise SystemExit(130) from None
        finally:
            if bar is not None:
                bar.close()
        done[(k, s)] = kpi
        if out is not None:
            with open(out / RUNS_FILE, "a") as fh:
                fh.write(json.dumps({"version": version, "plant": plant_kind, "scenario": k, "seed": s,
                                     "run_version": run_version(version, plant_kind, k), **kpi}) + "\n")
        rows.append({"scenario": k, "seed": s, "controller": "yours", **kpi})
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


RUNS_FILE = "runs_yours.jsonl"
# the KPIs' names as the paper prints them (metrics.LABELS without LaTeX), with their units
TEXT_LABELS = {m: metrics.LABELS[m].replace("CO$_2$", "CO2").replace("$", "") for m in metrics.LABELS} | {
    "wh_per_km": "Consumption", "violation_s": "Outside a hard limit", "fog_s": "Fogged"}
UNITS = {"energy_kWh": "kWh", "comfort_rmse": "PMV", "co2_max_ppm": "ppm", "grad_mean_K": "K", "health_pct": "%",
         "wh_per_km": "Wh/km", "violation_s": "s", "fog_s": "s"}
# below these baseline means a percentage compares noise (a pack with no gradient, a trip with no infection risk):
# the gain is printed as the change in the KPI's own unit instead (assumed resolutions of each KPI)
GAIN_FLOOR = {"energy_kWh": 0.01, "comfort_rmse": 0.05, "co2_max_ppm": 1.0, "grad_mean_K": 0.1, "health_pct": 0.01}
# the magnitudes printed beside the gains (a gain is only as meaningful as what it is a share of)
MAGNITUDES = ("energy_kWh", "comfort_rmse", "co2_max_ppm", "grad_mean_K", "health_pct", "wh_per_km", "violation_s",
              "fog_s")


def run_version(controller: str, plant_kind: str, key: str) -> str:
    """What a finished run of the user's controller was computed from: the controller's code
    (:func:`controller_version`), the plant, the scenario's definition (a scenario file's contents,
    :func:`openev.scenarios.definition_digest`) and the package's own code, data, lock and models
    (:func:`openev.experiments.cache.code_version`).  A run is reused only when all of them match."""
    blob = json.dumps({"controller": controller, "plant": plant_kind, "scenario": scenarios.definition_digest(key),
                       "code": cache.code_version(fmu=plant_kind == "fmu")}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _finished(out: Path, version: str, plant_kind: str, keys) -> tuple[dict, list[str]]:
    """Finished runs of this controller version on this plant, from ``out/runs_yours.jsonl``, each
    reused only if its :func:`run_version` is today's; and, for the user, what was not reused and why."""
    path = out / RUNS_FILE
    done, stale = {}, set()
    today = {k: run_version(version, plant_kind, k) for k in keys}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by an interrupt
            if r.get("version") != version or r.get("plant") != plant_kind or r.get("scenario") not in today:
                continue
            if r.get("run_version") == today[r["scenario"]]:
                done[(r["scenario"], r["seed"])] = {m: r[m] for m in metrics.ALL_METRICS}
            else:
                stale.add(r["scenario"])
    notes = [f"{RUNS_FILE}: the runs of {Path(k).name if scenarios.is_file_spec(k) else k} were computed from another "
             f"scenario definition or package version; they are recomputed, not reused" for k in sorted(stale)]
    return done, notes


def gain_cells(gains: pd.DataFrame) -> pd.DataFrame:
    """The printed gain table: per controller and scenario, each KPI's mean per-trip gain [%], or, where the
    baseline's mean is below the KPI's :data:`GAIN_FLOOR`, the mean change in its own unit (``Δ +0.19 K``)."""
    rows = []
    for (c, sc), g in gains.groupby(["controller", "scenario"], sort=False):
        row = {"controller": c, "scenario": sc}
        for m, gm in g.groupby("metric", sort=False):
            if abs(gm.rb.mean()) >= GAIN_FLOOR[m]:
                row[TEXT_LABELS[m]] = f"{gm.gain_pct.mean():.1f}"
            else:
                row[TEXT_LABELS[m]] = f"Δ {(gm.candidate - gm.rb).mean():+.3g} {UNITS[m]}"
        rows.append(row)
    return pd.DataFrame(rows)


def main(args) -> int:
    out = check_out(args.out)
    res = evaluate(args.controller, args.plant, args.seeds, args.scenarios, out=out,
                   decision_timeout_s=args.decision_timeout)
    res["kpis"].to_csv(out / "kpis.csv", index=False)
    res["table"].to_csv(out / "gains.csv", index=False)
    short = lambda k: Path(k).name if scenarios.is_file_spec(k) else k  # noqa: E731  (a file's name, not its path)
    names = {m: f"{TEXT_LABELS[m]} [{UNITS[m]}]" for m in MAGNITUDES}
    with pd.option_context("display.float_format", "{:.3g}".format, "display.width", 200):
        print("\nmean KPIs over the seeds")
        mag = res["kpis"].assign(scenario=res["kpis"].scenario.map(short))
        print(mag.groupby(["scenario", "controller"], sort=False)[list(MAGNITUDES)].mean().reset_index()
              .rename(columns=names).to_string(index=False))
    print("\nmean gain over the tuned rule-based baseline [%] (positive = better; rule_based is its production default);\n"
          "where the baseline's mean is too small for a share, the change in the KPI's unit (+ = worse)")
    with pd.option_context("display.width", 200):
        print(gain_cells(res["gains"]).assign(scenario=lambda t: t.scenario.map(short)).to_string(index=False))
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
