"""The run engine: every closed-loop experiment of the paper as cached, parallel runs.

A :class:`Run` is (experiment, scenario, controller, prediction model, parameter variant,
seed).  :func:`execute` runs one and returns its KPIs; :func:`run_all` runs a list with
joblib, skipping every run whose result is already in the cache.  The cache key hashes the
run, the code a run executes (:data:`RUN_MODULES`) and the trained weights
(``results/models``), so an edit to either reruns what it can affect.  Entries are written atomically (a
temporary file renamed into place): an interrupted sweep resumes where it stopped and never
leaves a partial entry.

Parallelism goes through joblib alone (``JOBS=N``, default all cores; one BLAS thread per
worker).  Each run is a pure function of its key, so results are bit-identical for any
number of workers.  MPC runs of one scenario, prediction model and design are decided in
lock-step batches (:func:`batches`: one batched rollout per CEM iteration for up to
:data:`MAX_BATCH` seeds or variants); a run's result does not depend on its batch.  To run a sweep on a cluster, register joblib's Dask or Ray backend and
wrap the call, with no change to this module::

    from dask.distributed import Client; import joblib
    client = Client("tcp://scheduler:8786")
    with joblib.parallel_config(backend="dask"):
        experiments.run_all(experiments.plan("main"))

(``ray.util.joblib.register_ray()`` then ``backend="ray"`` likewise.)

Experiments
-----------
``main``         shielded Sci-ML MPC and rule-based, six scenarios x 15 seeds, paired by seed
``ablation``     the same MPC with each of the five prediction models, six scenarios x 3 seeds
``sensitivity``  +-20 % one at a time on the plant parameters that matter and on the shield's
                 guard margins, controllers designed on the nominal set, six scenarios x 1 seed
``design``       how the MPC was chosen, on development seeds 100-104 (disjoint from the
                 evaluation seeds): each step of :data:`DESIGN_STEPS` adds one design choice,
                 variant ``design:<step>``; not part of ``make reproduce`` (``make design``)
``design_check`` the last three design steps under every +-20 % variant of ``sensitivity`` on
                 development seed 100 (variant ``design:<step>@<variant>``): the robustness
                 check made before the evaluation runs; also ``make design``
``heldout``      the cell that prompted the last design step (the long mixed trip D), on
                 seeds 200-229 that no design step saw: rule-based, the paper's MPC and the
                 design before the last step (``design:heat_floor``, also on the evaluation
                 seeds, where it was first run)
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import asdict, dataclass, replace
from functools import lru_cache, partial
from pathlib import Path

import numpy as np
import pandas as pd

from . import controllers, episode, metrics, paths, scenarios
from .params import PlantParams, get, perturb

MAIN_SEEDS = tuple(range(15))
ABLATION_SEEDS = tuple(range(3))
SENSITIVITY_SEEDS = (0,)
MODELS = ("nominal", "blackbox", "koopman", "sciml", "oracle")
SENSITIVITY_PARAMS = ("cabin.c_air_J_K", "cabin.c_trim_J_K", "cabin.ua_W_K", "cabin.solar_aperture_m2",
                      "heat_pump.cop_cool_ref", "heat_pump.cop_heat_ref", "battery.r0_ref_ohm",
                      "battery.ha_W_K", "battery.c_core_J_K")
SENSITIVITY_GUARDS = ("guards.co2_guard_ppm", "guards.t_batt_guard_margin")
FACTORS = (0.8, 1.2)
# the one-at-a-time perturbations of the sensitivity study and of the design check
SENSITIVITY_VARIANTS = tuple(f"{p}*{f}" for p in SENSITIVITY_PARAMS + SENSITIVITY_GUARDS for f in FACTORS)
DESIGN_SEEDS = tuple(range(100, 105))
# the first cost weights (before the selection) and the path to the paper's MPC
FIRST_WEIGHTS = controllers.CostWeights(energy=400.0, pmv=2.0, pmv_viol=4.0, co2=200.0, co2_soft_ppm=800.0, grad=20.0)
# every option a later step adds is off here, explicitly: a step must not inherit a later default
_PLAIN = controllers.MPCConfig(weights=FIRST_WEIGHTS, bound_proposals=False, step_proposals=0.0, pump_min=0.0,
                               fresh_flow_min=0.0, fresh_flow_min_heating=None, offset_gain=0.0,
                               baseline_proposal=False)
_W20 = replace(controllers.CostWeights(), grad=20.0)  # the re-chosen weights, before the step grad_80
_NO_BASELINE = replace(controllers.MPCConfig(), baseline_proposal=False)  # before the baseline proposal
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
    "selected": controllers.MPCConfig(),
}
DESIGN_CHECK_STEPS = ("grad_80", "heat_floor", "selected")
DESIGN_CHECK_SEEDS = DESIGN_SEEDS[:1]
# the last design step was prompted by an evaluation run; its cell is confirmed on fresh seeds
HELDOUT_SCENARIO = "D"
HELDOUT_PRIOR = "heat_floor"  # the design before the last step
HELDOUT_SEEDS = tuple(range(200, 230))
RUNS_DIR = paths.RESULTS / "runs"


@dataclass(frozen=True)
class Run:
    experiment: str
    scenario: str
    controller: str  # "rule_based" or "mpc"
    model: str  # prediction model of the MPC ("" for the rule-based controller)
    variant: str  # "nominal", "<subsystem.field>*<factor>", "design:<step>" or "design:<step>@<subsystem.field>*<factor>"
    seed: int

    def key(self) -> str:
        blob = json.dumps(asdict(self), sort_keys=True) + code_version()
        return hashlib.sha256(blob.encode()).hexdigest()[:24]


# the modules a closed-loop run executes (the FMU, the validation references, reporting and
# the command line cannot change a run's result, so editing them keeps the cache)
RUN_MODULES = ("battery", "comfort", "controllers", "data", "episode", "experiments", "heatpump", "manifest",
               "metrics", "mlp", "params", "paths", "plant", "roadload", "scenarios", "surrogate_train",
               "surrogates", "units")


@lru_cache(maxsize=1)
def code_version() -> str:
    """sha256 over the sources of :data:`RUN_MODULES` and the trained weights' manifest."""
    h = hashlib.sha256()
    for name in RUN_MODULES:
        f = paths.ROOT / "src" / "openev" / f"{name}.py"
        h.update(f.name.encode())
        h.update(f.read_bytes())
    mf = paths.RESULTS / "models" / "MANIFEST.json"
    if mf.is_file():
        h.update(mf.read_bytes())
    return h.hexdigest()


def split_variant(variant: str) -> tuple[str | None, str]:
    """(design step or None, parameter variant) of a run's variant: ``"design:grad_80@battery.r0_ref_ohm*0.8"``
    -> ``("grad_80", "battery.r0_ref_ohm*0.8")``, ``"design:plain"`` -> ``("plain", "nominal")``."""
    if not variant.startswith("design:"):
        return None, variant
    step, _, params = variant.removeprefix("design:").partition("@")
    if step not in DESIGN_STEPS:
        raise ValueError(f"unknown design step {step!r}; choose one of {list(DESIGN_STEPS)}")
    return step, params or "nominal"


def variant_params(variant: str) -> tuple[PlantParams, PlantParams]:
    """(plant params, controller params) of a variant.

    A plant parameter perturbs only the plant (the controllers keep the nominal design); a
    guard perturbs only what the controllers are told.  ``guards.t_batt_guard_margin`` scales
    the margin between the pack's shield threshold and its hard limit (a temperature in
    kelvin cannot sensibly be scaled by 20 %).
    """
    nominal = PlantParams()
    variant = split_variant(variant)[1]
    if variant == "nominal":
        return nominal, nominal
    path, _, fac = variant.partition("*")
    factor = float(fac)
    if path == "guards.t_batt_guard_margin":
        import dataclasses

        g = nominal.guards
        margin = (g.t_batt_max_K - g.t_batt_guard_K) * factor
        return nominal, dataclasses.replace(nominal, guards=dataclasses.replace(g, t_batt_guard_K=g.t_batt_max_K - margin))
    varied = perturb(nominal, path, factor)
    return (nominal, varied) if path.startswith("guards.") else (varied, nominal)


def plan(experiment: str) -> list[Run]:
    """Every run of an experiment (``main``, ``ablation``, ``sensitivity``, ``design``, ``design_check``, ``heldout``)."""
    keys = list(scenarios.SCENARIOS)
    if experiment == "main":
        return [Run("main", s, c, m, "nominal", seed) for s in keys for seed in MAIN_SEEDS
                for c, m in (("rule_based", ""), ("mpc", "sciml"))]
    if experiment == "ablation":
        return [Run("ablation", s, "mpc", m, "nominal", seed) for s in keys for seed in ABLATION_SEEDS for m in MODELS]
    if experiment == "sensitivity":
        return [Run("sensitivity", s, c, m, v, seed) for v in SENSITIVITY_VARIANTS for s in keys for seed in SENSITIVITY_SEEDS
                for c, m in (("rule_based", ""), ("mpc", "sciml"))]
    if experiment == "design":
        return ([Run("design", s, "rule_based", "", "nominal", seed) for s in keys for seed in DESIGN_SEEDS]
                + [Run("design", s, "mpc", "sciml", f"design:{step}", seed) for step in DESIGN_STEPS
                   for s in keys for seed in DESIGN_SEEDS])
    if experiment == "design_check":
        return ([Run("design_check", s, "rule_based", "", v, seed) for v in SENSITIVITY_VARIANTS for s in keys for seed in DESIGN_CHECK_SEEDS]
                + [Run("design_check", s, "mpc", "sciml", f"design:{step}@{v}", seed) for step in DESIGN_CHECK_STEPS
                   for v in SENSITIVITY_VARIANTS for s in keys for seed in DESIGN_CHECK_SEEDS])
    if experiment == "heldout":
        sc, prior = HELDOUT_SCENARIO, f"design:{HELDOUT_PRIOR}"
        return ([Run("heldout", sc, c, m, v, seed) for seed in HELDOUT_SEEDS
                 for c, m, v in (("rule_based", "", "nominal"), ("mpc", "sciml", "nominal"), ("mpc", "sciml", prior))]
                + [Run("heldout", sc, "mpc", "sciml", prior, seed) for seed in MAIN_SEEDS])
    raise ValueError(f"unknown experiment {experiment!r}; choose main, ablation, sensitivity, design, design_check or heldout")


@lru_cache(maxsize=1)
def _models():
    from . import surrogate_train

    return surrogate_train.load_all(PlantParams())  # the controllers are designed on the nominal set


def make_controller(run: Run):
    if run.controller == "rule_based":
        return controllers.RuleBased()
    if run.controller == "mpc":
        models = _models()
        if run.model not in models:
            raise ValueError(f"unknown prediction model {run.model!r}; choose one of {list(models)}")
        step = split_variant(run.variant)[0]
        cfg = controllers.MPCConfig() if step is None else DESIGN_STEPS[step]
        return controllers.CEMMPC(models[run.model], cfg)
    raise ValueError(f"unknown controller {run.controller!r}; choose rule_based or mpc")


def execute(run: Run, trajectory_dir: Path | None = None) -> dict:
    """Run one episode; returns the run's fields, its KPIs and the shield's activity."""
    return execute_batch([run], trajectory_dir)[0]


def execute_batch(runs: list[Run], trajectory_dir: Path | None = None) -> list[dict]:
    """Runs of one scenario in lock-step (:func:`openev.episode.run_episodes`).

    MPC runs of one :func:`batches` group decide together (one batched rollout and cost per
    CEM iteration); every run's result is bit-identical to its own :func:`execute`.
    """
    if len({r.scenario for r in runs}) != 1:
        raise ValueError("execute_batch: the runs must share one scenario")
    sc = scenarios.get(runs[0].scenario)
    pp = [variant_params(r.variant) for r in runs]
    ctrls = [make_controller(r) for r in runs]
    fcs = [controllers.Forecaster(horizon=controllers.MPCConfig().horizon) for _ in runs]
    done = episode.run_episodes(sc, ctrls, [r.seed for r in runs], params=[p for p, _ in pp],
                                controller_params=[c for _, c in pp], forecasters=fcs)
    out = []
    for run, (frame, kpi) in zip(runs, done):
        shield = frame["ctrl_shield"].fillna(0).to_numpy() if "ctrl_shield" in frame else np.zeros(len(frame))
        out.append(asdict(run) | kpi | {"shield_pct": float(100.0 * np.mean(shield > 0)), "key": run.key()})
        if trajectory_dir is not None:
            _atomic_write(Path(trajectory_dir) / f"{run.key()}.csv.gz", frame, kind="frame")
    return out


MAX_BATCH = 16  # MPC runs decided together (larger batches gain little and balance the workers worse)


def batches(runs: list[Run], size: int = MAX_BATCH) -> list[list[Run]]:
    """Split runs into :func:`execute_batch` tasks, the longest first.

    MPC runs sharing an experiment, a scenario, a prediction model and an MPC design form a group (seeds and
    parameter variants may differ), cut into near-equal chunks of at most ``size``; every
    rule-based run is a task of its own (it costs a few per cent of an MPC run).
    """
    groups: dict[tuple, list[Run]] = {}
    tasks = []
    for r in runs:
        if r.controller == "mpc":
            design = split_variant(r.variant)[0] or ""
            groups.setdefault((r.experiment, r.scenario, r.model, design), []).append(r)
        else:
            tasks.append([r])
    for g in groups.values():
        k = -(-len(g) // size)
        cuts = np.cumsum([0] + [len(g) // k + (i < len(g) % k) for i in range(k)])
        tasks += [g[a:b] for a, b in zip(cuts[:-1], cuts[1:])]
    cost = lambda t: len(t) * (20.0 if t[0].controller == "mpc" else 1.0) * _duration(t[0].scenario)  # noqa: E731
    return sorted(tasks, key=cost, reverse=True)


@lru_cache(maxsize=None)
def _duration(scenario: str) -> float:
    return float(len(scenarios.get(scenario).disturbances(0, PlantParams().vehicle)))


def _atomic_write(path: Path, obj, kind: str = "json") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        if kind == "json":
            Path(tmp).write_text(json.dumps(obj, sort_keys=True))
        else:
            obj.to_csv(tmp, index=False, compression="gzip", float_format="%.9g")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def cache_dir() -> Path:
    return paths.cache() / "runs"


def _cached(run: Run) -> dict | None:
    f = cache_dir() / f"{run.key()}.json"
    if not f.is_file():
        return None
    try:
        return json.loads(f.read_text())
    except json.JSONDecodeError:  # cannot happen with atomic writes; treat as missing
        return None


def _execute_and_store(runs: list[Run], root: Path) -> list[dict]:
    """Worker task; ``root`` is the parent's cache folder (workers may outlive an environment change)."""
    res = execute_batch(runs, Path(root) / "trajectories")
    for run, r in zip(runs, res):
        _atomic_write(Path(root) / "runs" / f"{run.key()}.json", r)
    return res


def run_all(runs: list[Run], jobs: int | None = None, progress: bool = True) -> pd.DataFrame:
    """Execute the runs not yet cached (in parallel, in :func:`batches`) and return every run's result row."""
    from joblib import Parallel, delayed, parallel_config

    jobs = jobs or int(os.environ.get("JOBS", os.cpu_count() or 1))
    results = {r: _cached(r) for r in runs}
    todo = [r for r, v in results.items() if v is None]
    if todo:
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), initial=len(runs) - len(todo), desc=f"{runs[0].experiment} runs",
                       unit="run", dynamic_ncols=True)
        # one BLAS thread per worker (loky's default backend; a cluster backend set by the
        # caller through joblib.parallel_config is used as it is)
        from joblib.parallel import get_active_backend

        backend = get_active_backend()[0]
        cfg = {} if type(backend).__name__ != "LokyBackend" else {"backend": "loky", "inner_max_num_threads": 1}
        with parallel_config(**cfg):
            gen = Parallel(n_jobs=jobs, return_as="generator_unordered")(
                delayed(_execute_and_store)(t, paths.cache()) for t in batches(todo))
            for res in gen:
                for r in res:
                    results[Run(**{k: r[k] for k in Run.__dataclass_fields__})] = r
                if bar is not None:
                    bar.update(len(res))
        if bar is not None:
            bar.close()
    rows = [results[r] for r in runs]
    return pd.DataFrame(rows)


def tidy(df: pd.DataFrame) -> pd.DataFrame:
    """Long format: one row per run and metric (what ``results/runs/*.csv`` hold)."""
    ids = list(Run.__dataclass_fields__)
    value_cols = list(metrics.ALL_METRICS) + ["shield_pct"]
    long = df[ids + value_cols].melt(id_vars=ids, var_name="metric", value_name="value")
    return long.sort_values(ids + ["metric"], kind="stable").reset_index(drop=True)


def write(experiment: str, df: pd.DataFrame) -> Path:
    RUNS_DIR.mkdir(parents=True, exist_ok=True)
    path = RUNS_DIR / f"{experiment}.csv"
    text = tidy(df).to_csv(index=False, lineterminator="\n", float_format="%.10g")
    if path.is_file() and path.read_text() == text:
        return path  # unchanged: keep the mtime, so make does not rerun what depends on it
    fd, tmp = tempfile.mkstemp(dir=RUNS_DIR, suffix=".tmp")
    os.close(fd)
    Path(tmp).write_text(text)
    os.replace(tmp, path)
    return path


def load(experiment: str) -> pd.DataFrame:
    """Wide table (one row per run) of a committed experiment."""
    path = RUNS_DIR / f"{experiment}.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `make reproduce` (or `openev reproduce`)")
    long = pd.read_csv(path, keep_default_na=False, dtype={"model": str})
    ids = list(Run.__dataclass_fields__)
    wide = long.pivot_table(index=ids, columns="metric", values="value", aggfunc="first").reset_index()
    wide.columns.name = None
    return wide


def gains(df: pd.DataFrame, by=("scenario",), candidate=("mpc", "sciml")) -> pd.DataFrame:
    """Per-seed paired gains [%] of a candidate over the rule-based controller."""
    base = df[df.controller == "rule_based"]
    cand = df[(df.controller == candidate[0]) & (df.model == candidate[1])]
    keys = list(by) + ["seed"]
    m = base.merge(cand, on=keys + ["variant"] if "variant" not in by else keys, suffixes=("_rb", "_c"))
    rows = []
    for _, r in m.iterrows():
        for k in metrics.GAIN_METRICS:
            rows.append({**{c: r[c] for c in keys}, "metric": k, "rb": r[f"{k}_rb"], "candidate": r[f"{k}_c"],
                         "gain_pct": metrics.gain_pct(r[f"{k}_rb"], r[f"{k}_c"])})
    return pd.DataFrame(rows)


def statistics(g: pd.DataFrame) -> pd.DataFrame:
    """Mean gain, paired Wilcoxon signed-rank, rank-biserial and Holm over all comparisons."""
    import pingouin as pg

    rows = []
    for (sc, k), grp in g.groupby(["scenario", "metric"], sort=False):
        w = pg.wilcoxon(grp["rb"].to_numpy(), grp["candidate"].to_numpy(), alternative="two-sided")
        rows.append({"scenario": sc, "metric": k, "n": len(grp), "mean_gain_pct": grp["gain_pct"].mean(),
                     "min_gain_pct": grp["gain_pct"].min(), "p": float(w["p_val"].iloc[0]),
                     "rbc": float(w["RBC"].iloc[0])})
    st = pd.DataFrame(rows)
    reject, p_holm = pg.multicomp(st["p"].to_numpy(), alpha=0.01, method="holm")
    st["p_holm"], st["significant"] = p_holm, reject
    return st


def reproduce(experiments=("main", "ablation", "sensitivity", "heldout"), jobs: int | None = None) -> dict[str, Path]:
    """Run (or take from the cache) every experiment and write ``results/runs/<name>.csv``."""
    out = {}
    for e in experiments:
        out[e] = write(e, run_all(plan(e), jobs))
    return out


def parameter_value(variant: str) -> float:
    path = variant.partition("*")[0]
    return get(PlantParams(), path) if path != "guards.t_batt_guard_margin" else float("nan")
