import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from openev import control, metrics, scenarios
from openev import experiments as ex
from openev.experiments import cache, runner
from openev.params import PlantParams

P = PlantParams()


def test_plans_have_the_papers_sizes():
    trio = {"rule_based", "rule_based_tuned", "mpc"}
    main = ex.plan("main")
    assert len(main) == 6 * 15 * 3 and {r.controller for r in main} == trio
    assert len(ex.plan("ablation")) == 6 * 3 * 5 + 6 * len(ex.INFO_SEEDS) * len(ex.INFO_VARIANTS)
    sens = ex.plan("sensitivity")
    assert len(sens) == 6 * len(ex.SENSITIVITY_SEEDS) * 2 * len(ex.SENSITIVITY_VARIANTS)
    assert {r.controller for r in sens} == {"rule_based_tuned", "mpc"}  # the paper's comparison
    pareto = ex.plan("pareto")
    assert len(pareto) == 6 * len(ex.PARETO_SEEDS) * (len(ex.PARETO_OFFSETS_K) + len(ex.PARETO_COMFORT_SCALES))
    held = ex.plan("heldout")
    assert len(held) == 6 * 3 * len(ex.HELDOUT_SEEDS) and {r.scenario for r in held} == set(scenarios.HELDOUT)
    assert not {r.scenario for r in held} & set(scenarios.SCENARIOS)  # other families than the design's
    # the design's seeds, the sensitivity's and the evaluation's never meet
    assert not set(ex.SENSITIVITY_SEEDS) & (set(ex.MAIN_SEEDS) | set(ex.DESIGN_SEEDS))
    assert not set(ex.DESIGN_SEEDS) & set(ex.MAIN_SEEDS)
    assert {r.seed for e in ex.EVALUATION for r in ex.plan(e)} & set(ex.DESIGN_SEEDS) == set()
    fmu = ex.plan("fmu")
    assert len(fmu) == 6 * 3 and {r.seed for r in fmu} == set(ex.FMU_SEEDS)
    assert set(ex.EXPERIMENTS) == {"main", "pareto", "ablation", "sensitivity", "design", "design_check", "heldout", "fmu"}
    assert set(ex.EVALUATION) == set(ex.EXPERIMENTS) - {"design", "design_check"}
    with pytest.raises(ValueError, match="unknown experiment"):
        ex.plan("everything")


def test_controller_variants():
    assert ex.split_variant("mpc:comfort*0.5") == (None, "nominal") and ex.variant_params("mpc:estimated") == (P, P)
    assert ex.mpc_variant("mpc:comfort*2") == ("comfort", 2.0) and ex.mpc_variant("mpc:persistence") == ("persistence", 1.0)
    for bad in ("mpc:comfort", "mpc:estimated*2", "mpc:magic"):
        with pytest.raises(ValueError, match="unknown MPC variant"):
            ex.mpc_variant(bad)
    assert ex.controller_variant("battery.r0_ref_ohm*0.8") == "" and ex.controller_variant("design:plain@x*0.8") == "plain"
    assert ex.controller_variant("mpc:persistence") == "mpc:persistence"
    mpc = runner.make_controller(ex.Run("t", "A", "mpc", "sciml", "mpc:comfort*0.5", 100))
    w = control.CostWeights()
    assert (mpc.cfg.weights.pmv, mpc.cfg.weights.pmv_viol, mpc.cfg.weights.energy) == (0.5 * w.pmv, 0.5 * w.pmv_viol, w.energy)
    assert isinstance(runner.make_controller(ex.Run("t", "A", "mpc", "sciml", "mpc:estimated", 100)), control.StateEstimated)
    tuned = runner.make_controller(ex.Run("t", "A", "rule_based_tuned", "", ex.offset_variant(0.5), 100)).cfg
    assert tuned == dataclasses.replace(ex.freeze.tuned_config(), target_offset_K=0.5)
    with pytest.raises(ValueError, match="unknown controller"):
        runner.make_controller(ex.Run("t", "A", "fuzzy", "", "nominal", 100))


def test_variants_perturb_the_plant_or_the_controller_never_both():
    plant, ctrl = ex.variant_params("cabin.h_ae_W_K*1.2")
    assert plant.cabin.h_ae_W_K == pytest.approx(1.2 * P.cabin.h_ae_W_K) and ctrl == P
    plant, ctrl = ex.variant_params("guards.co2_guard_ppm*0.8")
    assert plant == P and ctrl.guards.co2_guard_ppm == pytest.approx(0.8 * P.guards.co2_guard_ppm)
    plant, ctrl = ex.variant_params("guards.t_batt_guard_margin*0.8")
    margin = P.guards.t_batt_max_K - P.guards.t_batt_guard_K
    assert P.guards.t_batt_max_K - ctrl.guards.t_batt_guard_K == pytest.approx(0.8 * margin)
    assert ex.variant_params("nominal") == (P, P)


def test_keys_change_with_every_field():
    a = ex.Run("main", "A", "mpc", "sciml", "nominal", 0)
    others = [ex.Run("main", "A", "mpc", "sciml", "nominal", 1), ex.Run("main", "C", "mpc", "sciml", "nominal", 0),
              ex.Run("main", "A", "mpc", "oracle", "nominal", 0), ex.Run("x", "A", "mpc", "sciml", "nominal", 0)]
    assert len({a.key()} | {o.key() for o in others}) == 5
    assert a.key() == ex.Run("main", "A", "mpc", "sciml", "nominal", 0).key()
    # only the fmu experiment's keys depend on the C plant's sources
    assert cache.code_version(fmu=True) != cache.code_version() and "fmu_source" not in cache.run_inputs()


def test_a_redefined_scenario_gets_new_keys(monkeypatch):
    a = ex.Run("main", "A", "rule_based", "", "nominal", 0)
    before = a.key()
    redefined = dataclasses.replace(scenarios.get("A"), n_occ=scenarios.get("A").n_occ + 1)
    monkeypatch.setitem(scenarios.SCENARIOS, "A", redefined)
    assert a.key() != before


def test_the_run_key_covers_every_module_a_run_executes():
    """The static import closure behind the key's code hash holds every openev module a run loads."""
    code = (
        "import sys, json\n"
        "import openev.experiments as ex\n"
        "ex.execute(ex.Run('fmu', 'A', 'mpc', 'sciml', 'nominal', 0))\n"
        "ex.execute(ex.Run('main', 'C', 'rule_based', '', 'battery.r0_ref_ohm*0.8', 0))\n"
        "print(json.dumps(sorted(m.__file__ for n, m in sys.modules.items()"
        " if n.split('.')[0] == 'openev' and getattr(m, '__file__', None))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = {Path(f).resolve() for f in json.loads(out.stdout.strip().splitlines()[-1])}
    closure = {f.resolve() for f in cache.run_code_files()}
    assert loaded <= closure, sorted(str(f) for f in loaded - closure)
    assert not {f.name for f in closure} & {"report.py", "derived.py", "cli.py", "bmw.py", "energyplus.py"}


def test_runs_are_cached_resumed_and_identical_for_any_jobs(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path))
    runs = [ex.Run("test", "C", "rule_based", "", "nominal", s) for s in (0, 1)]
    cols = list(ex.Run.__dataclass_fields__) + ["energy_kWh", "comfort_rmse", "violation_s", "key"]
    one = ex.run_all(runs, jobs=1, progress=False)[cols]
    files = sorted((tmp_path / "runs").glob("*.json"))
    assert len(files) == 2 and not list((tmp_path / "runs").glob("*.tmp"))
    stamp = [f.stat().st_mtime_ns for f in files]
    again = ex.run_all(runs, jobs=2, progress=False)[cols]  # from the cache: nothing re-executed
    assert [f.stat().st_mtime_ns for f in files] == stamp
    pd.testing.assert_frame_equal(one, again)
    files[0].unlink()  # an interrupted sweep: one entry missing
    two = ex.run_all(runs, jobs=2, progress=False)[cols]
    pd.testing.assert_frame_equal(one, two)  # bit-identical when recomputed by another worker count
    stored = {json.loads(f.read_text())["key"]: json.loads(f.read_text())["result"]["energy_kWh"] for f in files}
    assert [stored[k] for k in one.key] == one.energy_kWh.tolist()


def test_a_dask_cluster_gives_byte_identical_runs_and_the_client_writes_the_cache(tmp_path, monkeypatch):
    """A small sweep on a 2-worker LocalCluster equals JOBS=1 on local processes, KPI for KPI to the
    bit; the cache entries and frames are written by this process (the workers only return them)."""
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    # two runs whose frame the mechanism table reads (main, seeds 0-4) and one whose frame nothing reads
    runs = [ex.Run("main", "C", "rule_based", "", "nominal", s) for s in (0, 1)]
    runs.append(ex.Run("test", "C", "rule_based", "", "nominal", 2))
    metrics_cols = list(metrics.ALL_METRICS) + ["shield_pct", "key"]
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "local"))
    local = ex.run_all(runs, jobs=1, progress=False)
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "dask"))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = ex.run_all(runs, progress=False, backend="dask", scheduler=cluster.scheduler_address)
    for c in metrics_cols:
        assert local[c].tolist() == remote[c].tolist(), c
    assert len(list((tmp_path / "dask" / "runs").glob("*.json"))) == 3
    assert len(list((tmp_path / "dask" / "trajectories").glob("*.npz"))) == 2
    # a worker whose code differs from the client's (here: the client claims other code) refuses its task
    real = ex.runner.task_inputs()
    monkeypatch.setattr(ex.runner, "task_inputs", lambda: real | {"code": "0" * 64})
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "mismatch"))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with pytest.raises(ex.runner.WorkerMismatch, match=r"refuses the task: its code [0-9a-f]{12} \(client 000000000000\)"):
            ex.run_all(runs[:1], progress=False, backend="dask", scheduler=cluster.scheduler_address)
    assert not (tmp_path / "mismatch" / "runs").exists() or not list((tmp_path / "mismatch" / "runs").glob("*.json"))
    with pytest.raises(ValueError, match="backend"):
        ex.run_all(runs, backend="ray")
    with pytest.raises(ValueError, match="scheduler"):
        ex.run_all(runs, scheduler="tcp://nowhere:1")


def test_statistics_on_a_unanimous_sample():
    rng = np.random.default_rng(0)
    rb = rng.uniform(1, 2, 15)
    g = pd.DataFrame({"scenario": "A", "metric": "energy_kWh", "seed": range(15), "rb": rb, "candidate": 0.8 * rb,
                      "gain_pct": 20.0})
    st = ex.statistics(g)
    assert st.rbc.iloc[0] == 1.0 and st.p.iloc[0] == pytest.approx(2 / 2 ** 15)


def test_batches_group_mpc_runs_that_can_decide_together():
    runs = ex.plan("main") + ex.plan("sensitivity") + ex.plan("design") + ex.plan("design_check")
    tasks = ex.batches(runs)
    flat = [r for t in tasks for r in t]
    assert sorted(flat, key=lambda r: r.key()) == sorted(runs, key=lambda r: r.key())  # each run exactly once
    for t in tasks:
        assert 1 <= len(t) <= ex.MAX_BATCH
        assert len({(r.scenario, r.controller, r.model) for r in t}) == 1
        assert t[0].controller == "mpc" or len(t) == 1
        assert len({ex.controller_variant(r.variant) for r in t}) == 1  # one MPC design per batch
    # at most MAX_BATCH runs and MAX_BATCH_MEMBER_S simulated seconds, in near-equal chunks per group
    cap = {s: max(1, min(ex.MAX_BATCH, int(runner.MAX_BATCH_MEMBER_S // runner._duration(s)))) for s in scenarios.SCENARIOS}
    for experiment, per_group in (("main", 15), ("sensitivity", 22 * len(ex.SENSITIVITY_SEEDS)), ("design_check", 22)):
        for sc in scenarios.SCENARIOS:
            sizes = sorted(len(t) for t in tasks if t[0].experiment == experiment and t[0].controller == "mpc"
                           and t[0].scenario == sc and ex.split_variant(t[0].variant)[0] in (None, "selected"))
            k = -(-per_group // cap[sc])
            assert sizes == sorted([per_group // k + (i < per_group % k) for i in range(k)]), (experiment, sc, sizes)
    main_mpc = [t for t in tasks if t[0].experiment == "main" and t[0].controller == "mpc"]
    assert max(len(t) for t in main_mpc) == 15 and min(len(t) for t in main_mpc) < 15  # the long families are cut
    assert ex.batches([]) == []


def test_design_check_variants():
    assert ex.split_variant("design:grad_80@battery.r0_ref_ohm*0.8") == ("grad_80", "battery.r0_ref_ohm*0.8")
    assert ex.split_variant("design:plain") == ("plain", "nominal")
    assert ex.split_variant("cabin.h_ae_W_K*1.2") == (None, "cabin.h_ae_W_K*1.2")
    with pytest.raises(ValueError, match="unknown design step"):
        ex.split_variant("design:nope@cabin.h_ae_W_K*1.2")
    plant_p, ctrl_p = ex.variant_params("design:selected@battery.r0_ref_ohm*0.8")
    assert plant_p.battery.r0_ref_ohm == pytest.approx(0.8 * ctrl_p.battery.r0_ref_ohm)
    runs = ex.plan("design_check")
    assert {r.seed for r in runs} == set(ex.DESIGN_CHECK_SEEDS) and not set(ex.DESIGN_CHECK_SEEDS) & set(ex.MAIN_SEEDS)
    mpc = [r for r in runs if r.controller == "mpc"]
    assert len(mpc) == len(ex.DESIGN_CHECK_STEPS) * 22 * 6 and len(runs) - len(mpc) == 22 * 6
    cfg = ex.make_controller(mpc[0]).cfg
    assert cfg == ex.DESIGN_STEPS[ex.split_variant(mpc[0].variant)[0]]


def test_each_design_step_adds_exactly_its_own_choice():
    """A step must differ from the one before it only in what it names (no inherited later defaults)."""
    from dataclasses import fields


    def changed(a, b):
        return {f.name for f in fields(a) if getattr(a, f.name) != getattr(b, f.name)}

    s = ex.DESIGN_STEPS
    expected = [("plain", "bounds", {"bound_proposals"}), ("bounds", "steps", {"step_proposals"}),
                ("steps", "pump_floor", {"pump_min"}), ("pump_floor", "weights", {"weights"}),
                ("weights", "air_floor_0.20", {"fresh_flow_min"}), ("weights", "air_floor_0.25", {"fresh_flow_min"}),
                ("weights", "air_floor_0.22", {"fresh_flow_min"}), ("air_floor_0.22", "offset_free", {"offset_gain"}),
                ("offset_free", "grad_80", {"weights"}), ("grad_80", "heat_floor", {"fresh_flow_min_heating"}),
                ("heat_floor", "selected", {"baseline_proposal"})]
    for a, b, what in expected:
        assert changed(s[a], s[b]) == what, (a, b)
    assert s["plain"].fresh_flow_min == 0.0 and s["plain"].offset_gain == 0.0 and not s["plain"].bound_proposals
    assert s["selected"] == control.MPCConfig()  # the paper's MPC is the last step
    assert list(s) == ["plain", "bounds", "steps", "pump_floor", "weights", "air_floor_0.20", "air_floor_0.25",
                       "air_floor_0.22", "offset_free", "grad_80", "heat_floor", "selected"]
    # every step before heat_floor keeps one outside-air floor for both modes; only the last has the baseline proposal
    assert all(s[k].fresh_flow_min_heating is None for k in list(s)[:-2])
    assert [k for k in s if s[k].baseline_proposal] == ["selected"]


def test_the_evaluation_refuses_a_design_that_changed_after_the_freeze(monkeypatch):
    monkeypatch.setattr(ex.freeze, "problems", lambda path=None: ["mpc changed since the design was frozen"])
    with pytest.raises(RuntimeError, match="mpc changed since the design was frozen"):
        ex.reproduce(["fmu"])
