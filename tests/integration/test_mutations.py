"""Edited evidence makes ``make test`` fail: each mutation of issue 24, applied to a scratch copy.

Every test copies the repository's evidence (sources, tests, results, paper, data manifest,
lock) to a temporary folder, applies one mutation there, runs the gate that guards it on the
copy (``pytest`` in a subprocess, the copy's ``src`` first on the path) and asserts that the
gate fails with the message that names the mutation.  The unmutated copy passes the same
gates (:func:`test_the_unmutated_copy_passes`), so each failure is the mutation's doing.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from openev import paths
from openev.experiments import cache

COPIED = ("src", "tests", "results", "paper", "fmu", "data", "environment.lock", "pyproject.toml", "README.md")
G13_RUNS = "tests/gates/test_g09_g11_closed_loop.py"
PROVENANCE = f"{G13_RUNS}::test_g13_committed_runs_come_from_the_current_inputs"
REDERIVE = f"{G13_RUNS}::test_g13_tables_and_macros_rederive_from_the_runs"
PAPER = "tests/gates/test_g13_paper.py::test_no_hand_typed_numbers_and_every_macro_defined"
G12_GAINS = "tests/gates/test_g12_fmu.py::test_all_gains_are_positive_on_the_fmu"
G05_TRIPS = "tests/gates/test_g05_real_bms.py::test_grouped_by_trip"


@pytest.fixture
def repo(tmp_path) -> Path:
    """A scratch copy of the repository's evidence."""
    root = tmp_path / "repo"
    for name in COPIED:
        src = paths.ROOT / name
        if src.is_dir():
            shutil.copytree(src, root / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
        else:
            root.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, root / name)
    return root


def run_gates(root: Path, *node_ids: str) -> subprocess.CompletedProcess:
    env = os.environ | {"PYTHONPATH": str(root / "src"), "OPENEV_EXTERNAL_DATA": str(paths.external_data()),
                        "OPENEV_CACHE": str(root.parent / "cache")}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *node_ids],
                          cwd=root, env=env, capture_output=True, text=True, timeout=600)


def assert_fails(proc: subprocess.CompletedProcess, message: str) -> None:
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, f"the gate passed on mutated evidence:\n{out[-3000:]}"
    assert re.search(message, out), f"the gate failed, but not with {message!r}:\n{out[-3000:]}"


def edit(path: Path, old: str, new: str, count: int = 1) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, count))


def test_the_unmutated_copy_passes(repo):
    proc = run_gates(repo, PROVENANCE, REDERIVE, PAPER, G12_GAINS)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]


def scale_first_value(csv: Path, row_pattern: str, factor: float) -> None:
    """Multiply the value of the first tidy row of ``csv`` that matches ``row_pattern`` by ``factor``."""
    lines = csv.read_text().splitlines(keepends=True)
    i = next(i for i, line in enumerate(lines) if re.search(row_pattern, line))
    head, _, value = lines[i].rstrip("\n").rpartition(",")
    lines[i] = f"{head},{float(value) * factor:.10g}\n"
    csv.write_text("".join(lines))


def test_a_rule_based_energy_times_1_5_in_the_main_runs(repo):
    scale_first_value(repo / "results/runs/main.csv", r"^main,A,rule_based,,nominal,0,energy_kWh,", 1.5)
    assert_fails(run_gates(repo, PROVENANCE), r"main\.csv differs from the file its runs produced")
    assert_fails(run_gates(repo, REDERIVE), r"tab10b_main_kpis\.csv differs from its re-derivation")


def test_a_hand_edited_value_macro(repo):
    tex = repo / "results/values/closed_loop.tex"
    old = re.search(r"\\newcommand\{\\MainWorstGain\}\{[^}]*\}", tex.read_text()).group(0)
    edit(tex, old, r"\newcommand{\MainWorstGain}{9.9}")
    assert_fails(run_gates(repo, REDERIVE), r"closed_loop\.tex differs")


@pytest.mark.parametrize("typed", [r"\texttt{tol 1e-9}", r"$\eta = 0.92$", r"\[ q = 3.5\,\mathrm{kW} \]"])
def test_a_number_typed_into_the_paper(repo, typed):
    edit(repo / "paper/main.tex", r"\paragraph{Reproducibility.}", rf"\paragraph{{Reproducibility.}} {typed}")
    assert_fails(run_gates(repo, PAPER), r"[1-9] stray numbers")


@pytest.mark.parametrize("field, factor", [("h_ae_W_K", 3.0), ("r0_ref_ohm", 4.0)])
def test_a_plant_parameter_changed_after_the_runs(repo, field, factor):
    params = repo / "src/openev/params.py"
    m = re.search(rf"^    {field}: float = P\(([0-9.e+-]+),", params.read_text(), flags=re.M)
    assert m, field
    edit(params, m.group(0), m.group(0).replace(m.group(1), repr(float(m.group(1)) * factor)))
    assert_fails(run_gates(repo, PROVENANCE), r"input 'code' changed since main\.csv was produced")
    if field == "r0_ref_ohm":  # the plant's own battery, scored on the real trips
        assert_fails(run_gates(repo, G05_TRIPS), r"BAD the plant's own battery parameters")


def test_an_fmu_run_edited(repo):
    scale_first_value(repo / "results/runs/fmu.csv", r"^fmu,A,mpc,sciml,nominal,0,energy_kWh,", 3.0)
    # G12's gains check is a strict xfail on the honest results (the cold trip's energy): the edited run shows up
    # in what it reports as not positive, and the provenance check refuses the edited file outright
    out = run_gates(repo, G12_GAINS).stdout
    assert re.search(r"FMU closed-loop gains that are positive \(runs/fmu\.csv, seed 0\): \d+/30; not positive: "
                     r"[^\n]*\bA/energy_kWh", out), out[-3000:]
    assert_fails(run_gates(repo, PROVENANCE), r"fmu\.csv differs from the file its runs produced")


@pytest.mark.parametrize("name", ["data/MANIFEST.csv", "environment.lock", "results/models/MANIFEST.json"])
def test_the_run_key_depends_on_data_lock_and_models(repo, name):
    code = "from openev.experiments import cache; print(cache.code_version())"
    env = os.environ | {"PYTHONPATH": str(repo / "src")}
    before = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    with open(repo / name, "a") as fh:
        fh.write("\n")
    after = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert before.strip() == cache.code_version() and after != before


def _g13_module():
    spec = importlib.util.spec_from_file_location("g13_runs", paths.ROOT / G13_RUNS)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_rerun_sample_is_drawn_afresh_and_covers_every_experiment_and_controller():
    from openev.experiments import verify

    g13 = _g13_module()
    a, b = verify.draw_sample(1, g13.RERUN_BUDGET_S), verify.draw_sample(2, g13.RERUN_BUDGET_S)
    assert a == verify.draw_sample(1, g13.RERUN_BUDGET_S) and a != b  # reproducible by its seed, different across seeds
    for s in (a, b):
        assert {r.experiment for r in s} == set(verify.POOL_EXPERIMENTS)  # the baseline's tuning runs too
        assert {r.controller for r in s} == set(g13.ex.CONTROLLERS)
        assert sum(verify.cost_s(r) for r in s) <= g13.RERUN_BUDGET_S
    # every committed run can be drawn: the oracle's, the estimated-state MPC's and the tuning's among them
    pool = verify.pool()
    assert any(r.model == "oracle" for r in pool) and any(r.variant == "mpc:estimated" for r in pool)
    assert sum(r.experiment == "baseline_design" for r in pool) > 1000
    drawn = set().union(*(verify.draw_sample(k, g13.RERUN_BUDGET_S) for k in range(40)))
    assert any(r.model == "oracle" or r.variant == "mpc:estimated" for r in drawn)
    # the gate's seed is fresh on every invocation unless OPENEV_RERUN_SEED repeats one
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("OPENEV_RERUN_SEED", raising=False)
        assert len({g13.sample_seed() for _ in range(5)}) > 1
        mp.setenv("OPENEV_RERUN_SEED", "123")
        assert g13.sample_seed() == 123


def test_g08_reports_an_exact_state_as_exact_not_as_a_ratio_to_a_floor():
    """The committed gate table says "exact" for a zero Sci-ML error (it once printed x1.27e+301)."""
    import pandas as pd

    g08 = pd.read_csv(paths.RESULTS / "gates.csv").query("gate == 'G08'")
    ratios = [float(x) for m in g08.measured for x in re.findall(r"x([0-9.]+(?:e[+-]?\d+)?)", m)]
    assert ratios and max(ratios) < 1e6, ratios
    assert any("exact" in m for m in g08.measured)
