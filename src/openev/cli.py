"""The ``openev`` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_data(args: argparse.Namespace) -> int:
    from . import data, manifest

    written = data.fetch_registry_inputs()
    print(f"registry inputs: {len(written)} file(s) written" if written else "registry inputs: up to date")
    ok = manifest.verify_all()
    kinds: dict[str, int] = {}
    for name, _ in ok:
        kinds[name.split("/")[0]] = kinds.get(name.split("/")[0], 0) + 1
    print("verified against data/MANIFEST.csv: " + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())))
    return 0


def _cmd_notebook(args: argparse.Namespace) -> int:
    from . import notebook

    for p in args.paths:
        notebook.run(p)
    return 0


def _cmd_params(args: argparse.Namespace) -> int:
    from . import params

    print(params.table().to_string(index=False))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from . import experiments, scenarios

    spec = str(Path(args.scenario).resolve()) if scenarios.is_file_spec(args.scenario) else args.scenario
    scenarios.get(spec)  # a bad key or file is reported before anything runs
    run = experiments.Run("cli", spec, args.controller, args.model if args.controller == "mpc" else "",
                          args.variant, args.seed)
    res = experiments.execute(run, args.trajectory_dir)
    for k in ("energy_kWh", "comfort_rmse", "co2_max_ppm", "grad_mean_K", "health_pct", "aging_h", "violation_s",
              "shield_pct"):
        print(f"{k:>14s}  {res[k]:.6g}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from . import evaluate

    return evaluate.main(args)


def _month_day(text: str) -> tuple[int, int]:
    try:
        m, d = (int(x) for x in text.split("-"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected MONTH-DAY, e.g. 7-20, got {text!r}") from None
    return m, d


def _cmd_crosscheck(args: argparse.Namespace) -> int:
    import dataclasses
    import json

    from .params import BodyParams
    from .validation import energyplus as ep

    try:
        overrides = json.loads(args.body) if args.body else {}
    except json.JSONDecodeError as e:
        raise ValueError(f"--body must be a JSON object of BodyParams fields: {e}") from None
    unknown = set(overrides) - {f.name for f in dataclasses.fields(BodyParams)}
    if unknown:
        raise ValueError(f"--body: {sorted(unknown)} are not BodyParams fields (openev params lists them)")
    kw = {k: v for k, v in (("id_day", args.id_day), ("val_day", args.val_day)) if v is not None}
    if args.run_period:
        kw["run_period"] = (*args.run_period[0], *args.run_period[1])
    check = ep.CrossCheck(site=args.site, heading_deg=args.heading, body=BodyParams(**overrides), **kw)
    ep.cross_check(check, Path(args.out), idf=Path(args.idf) if args.idf else None, refit=not args.no_refit)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from . import experiments

    if args.scheduler is not None and args.backend != "dask":
        raise SystemExit("openev reproduce: --scheduler needs --backend dask")
    for name, path in experiments.reproduce(args.experiments, args.jobs, backend=args.backend,
                                            scheduler=args.scheduler).items():
        print(f"{name}: {path}")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from .models import training

    if args.check:
        ok, table = training.check_retraining()
        print(table.to_string(index=False))
        print(f"openev train --check: re-trained scores {'within' if ok else 'NOT within'} "
              f"{training.CHECK_RTOL:g} (relative) of the frozen models'")
        return 0 if ok else 1
    run = training.train_all()
    print(f"trained in {run['timing']['total_s']:.0f} s: {', '.join(run['manifest']['sha256'])} written to results/models")
    return 0


def _cmd_verify(args: argparse.Namespace) -> int:
    import secrets

    from .experiments import verify

    if args.all:
        from .experiments import runner

        every = verify.pool()
        print(f"openev verify --all: {len(every)} committed runs, about {sum(map(verify.cost_s, every)) / 3600:.1f} "
              f"h of one core by the run engine's estimate, on {runner.resolve_jobs(args.jobs)} worker(s) here "
              "or on the cluster", flush=True)
        table = verify.verify_all(every, jobs=args.jobs, backend=args.backend, scheduler=args.scheduler)
        table.to_csv(args.out, index=False)
        bad = table[table.worst_rel > verify.TOLERANCE]
        print(f"openev verify --all: {len(table)} committed runs re-run from scratch ({args.backend}); "
              f"{len(bad)} differ by more than {verify.TOLERANCE:g} relative; every run's worst difference: {args.out}")
        for r in bad.head(20).itertuples():
            print(f"  {r.experiment}/{r.scenario}/{r.controller}/{r.model or '-'}/{r.variant}/seed {r.seed}: "
                  f"{r.metric} {r.worst_rel:.1e}")
        return 0 if bad.empty else 1
    seed = int(args.sample_seed) if args.sample_seed is not None else secrets.randbelow(2**31)
    sample = verify.draw_sample(seed, args.budget)
    print(f"openev verify: re-running {len(sample)} committed runs (draw seed {seed}, budget {args.budget:g} s)", flush=True)
    worst, where = verify.rerun(sample, progress=lambda i, n, r: print(
        f"  [{i}/{n}] {r.experiment}/{r.scenario}/{r.controller}/{r.model or '-'}/{r.variant}/seed {r.seed}", flush=True))
    ok = worst <= verify.TOLERANCE
    print(f"openev verify: max relative difference {worst:.1e}" + (f" ({where})" if worst > 0 else "")
          + (" -- every KPI as committed" if ok else f" -- above {verify.TOLERANCE:g}: NOT as committed"))
    return 0 if ok else 1


def pin_numba_cache() -> str:
    """Put the compiled-code cache that :mod:`openev.jit` chooses (a folder per source digest) into the
    environment as ``NUMBA_CACHE_DIR``, and return it.

    numba's compiler re-reads its configuration from the environment on every compilation, so a cache
    folder set only in ``numba.config`` is forgotten after the first one: every function decorated later
    was cached next to its source file, keyed by that file alone, and after an edit of a kernel it calls
    (in another file) ran the stale compiled code (found on the physics branch: a Sci-ML rollout that
    still had the old water balance).  With the folder in the environment every compilation, and every
    process this one starts (notebook kernels, workers), uses the digest's folder."""
    import os

    import numba

    from . import jit  # noqa: F401  (sets numba.config.CACHE_DIR unless NUMBA_CACHE_DIR is set)

    os.environ.setdefault("NUMBA_CACHE_DIR", numba.config.CACHE_DIR)
    return os.environ["NUMBA_CACHE_DIR"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="openev", description="OpenEV-ThermoSciML, a benchmark for battery-electric vehicle thermal management.",
        epilog="examples:\n  openev run --scenario E --controller mpc --seed 3\n"
               "  openev evaluate --controller examples/pi_controller.py:make\n"
               "  openev reproduce main\n\n'openev <command> --help' describes a command.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("data", help="fetch registry inputs and verify every input against data/MANIFEST.csv")
    p.set_defaults(func=_cmd_data)
    p = sub.add_parser("notebook", help="execute jupytext notebooks headlessly")
    p.add_argument("paths", nargs="+")
    p.set_defaults(func=_cmd_notebook)
    p = sub.add_parser("run", help="run one closed-loop episode and print its KPIs")
    p.add_argument("--scenario", required=True, metavar="KEY|FILE",
                   help="a paper scenario (A, C, D, E, REAL_hot, REAL_cold) or the path of a scenario file (*.toml)")
    p.add_argument("--controller", default="mpc", choices=["mpc", "rule_based", "rule_based_tuned"],
                   help="the MPC, the rule-based production default or the baseline tuned by `make design`")
    p.add_argument("--model", default="sciml", help="prediction model of the MPC")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--variant", default="nominal",
                   help="'nominal', '<subsystem.field>*<factor>', 'design:<step>', 'design:<step>@<subsystem.field>*<factor>', "
                        "'rb:<json of rule-based settings>', 'mpc:comfort*<factor>', 'mpc:persistence' or 'mpc:estimated'")
    p.add_argument("--trajectory-dir", default=None, help="also write the 1 s frame here (csv.gz)")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("reproduce", help="run (or take from the cache) the paper's closed-loop experiments")
    p.add_argument("experiments", nargs="*", default=["main", "pareto", "ablation", "sensitivity", "heldout", "fmu"],
                   help="main, pareto, ablation, sensitivity, heldout, fmu (default: these six, the evaluation of the "
                        "frozen design); baseline_design, design and design_check: make design")
    p.add_argument("--jobs", default=None, help="parallel workers, a positive integer (default $JOBS or all cores)")
    p.add_argument("--backend", default="loky", choices=["loky", "dask"],
                   help="local processes (loky, default) or a Dask cluster (dask); results are byte-identical")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (default with --backend dask: a local "
                        "cluster of --jobs workers); the workers need the same environment, not a shared filesystem")
    p.set_defaults(func=_cmd_reproduce)
    p = sub.add_parser("evaluate", help="score your controller on the benchmark like the paper's controllers")
    p.add_argument("--controller", required=True,
                   help="module:factory or path/to/file.py:factory (the module or file is imported, i.e. executed)")
    p.add_argument("--plant", default="python", choices=["python", "fmu"])
    p.add_argument("--seeds", type=int, default=6, help="seeds 0..N-1 per scenario (default 6, the fewest the statistics need)")
    p.add_argument("--scenarios", nargs="*", default=None, metavar="KEY|FILE",
                   help="paper scenario keys or scenario files (*.toml) (default: the six paper scenarios)")
    p.add_argument("--out", default="evaluation", help="folder for kpis.csv, gains.csv, stats.csv and the "
                   "finished runs of your controller (runs_yours.jsonl: a rerun resumes from them)")
    p.add_argument("--decision-timeout", type=float, default=None, metavar="S",
                   help="fail a run whose controller takes longer than S seconds for one decision")
    p.set_defaults(func=_cmd_evaluate)
    p = sub.add_parser("train", help="train the learned prediction models into results/models (a design step: make design)")
    p.add_argument("--check", action="store_true",
                   help="re-train into a temporary folder and compare the scores with the committed models' instead")
    p.set_defaults(func=_cmd_train)
    p = sub.add_parser("verify", help="re-run committed runs from scratch and compare every KPI with results/runs")
    p.add_argument("--sample-seed", type=int, default=None, help="repeat a draw (default: a fresh one, printed)")
    p.add_argument("--budget", type=float, default=120.0, metavar="S",
                   help="estimated seconds of runs to draw beyond one run of every experiment and controller")
    p.add_argument("--all", action="store_true", help="re-run every committed run instead of a sample (make verify)")
    p.add_argument("--out", default="verify.csv", help="with --all: every run's worst relative difference")
    p.add_argument("--jobs", default=None, help="with --all: parallel workers (default $JOBS or all cores)")
    p.add_argument("--backend", default="loky", choices=["loky", "dask"], help="with --all: where the runs execute")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="with --all and --backend dask: the cluster")
    p.set_defaults(func=_cmd_verify)
    p = sub.add_parser("crosscheck", help="cross-check the plant's cabin against EnergyPlus for a car, site and heading")
    p.add_argument("--site", default="golden", metavar="SITE|EPW", help="a bundled TMY3 site or the path of an EPW file")
    p.add_argument("--heading", type=float, default=180.0, help="direction the car faces, deg clockwise from north")
    p.add_argument("--body", default=None, metavar="JSON", help='BodyParams overrides, e.g. \'{"length_m": 2.2}\'')
    p.add_argument("--idf", default=None, help="your own one-zone IDF (default: the generated car cabin)")
    p.add_argument("--run-period", nargs=2, type=_month_day, default=None, metavar="M-D",
                   help="first and last day of the run (default 7-18 7-27); the first day settles the soak")
    p.add_argument("--id-day", type=_month_day, default=None, metavar="M-D", help="identification day (default 7-20)")
    p.add_argument("--val-day", type=_month_day, default=None, metavar="M-D", help="held-out day (default 7-25)")
    p.add_argument("--no-refit", action="store_true", help="score the plant's defaults only (no re-identification)")
    p.add_argument("--out", default="crosscheck", help="folder for outputs.csv, comparison.csv, summary.json, crosscheck.png")
    p.set_defaults(func=_cmd_crosscheck)
    p = sub.add_parser("params", help="print the parameter table")
    p.set_defaults(func=_cmd_params)
    args = parser.parse_args(argv)
    pin_numba_cache()
    try:
        return args.func(args)
    except Exception as exc:  # a clear one-line message for users; tracebacks with OPENEV_DEBUG=1
        import os

        if os.environ.get("OPENEV_DEBUG"):
            raise
        print(f"openev {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
