"""Faults and bad input, one test per probe: the FMU, the run cache, ``openev evaluate``,
interrupted sweeps, and the smaller checks of the plant, shield, MPC, environment and data."""

import dataclasses
import gc
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from openev import control, env, episode, evaluate, experiments, fmu, manifest, metrics, models, paths, plant, scenarios
from openev.experiments import cache, runner
from openev.params import PlantParams
from openev.vocabulary import Observation

P = PlantParams()
FMU = str(fmu.FMU_PATH)


# --------------------------------------------------------------------------- the FMU through FMPy
def test_fmu_long_communication_steps_stay_stable():
    from fmpy import simulate_fmu

    coarse = simulate_fmu(FMU, stop_time=3600, step_size=600, output_interval=600)
    fine = simulate_fmu(FMU, stop_time=3600, step_size=1, output_interval=600)
    for name in ("t_core_K", "t_surf_K", "t_air_K", "t_trim_K", "co2_ppm"):
        assert np.isfinite(coarse[name]).all()
        np.testing.assert_allclose(coarse[name], fine[name], atol=1e-3)


def _slave(tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(FMU)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(FMU, unzipdir=str(tmp_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, {v.name: v.valueReference for v in md.modelVariables}


def test_fmu_refuses_a_negative_step_and_a_wrong_time(tmp_path):
    s, _ = _slave(tmp_path)
    try:
        with pytest.raises(Exception, match="status 3"):
            s.doStep(currentCommunicationPoint=0.0, communicationStepSize=-10.0)
        with pytest.raises(Exception, match="status 3"):
            s.doStep(currentCommunicationPoint=5.0, communicationStepSize=1.0)  # the FMU is at t = 0
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)  # a proper step still works
    finally:
        s.terminate()
        s.freeInstance()


@pytest.mark.parametrize("start", [{"u_comp": 5.0}, {"n_occ": -3.0}, {"t_amb_K": 20.0}, {"battery.capacity_Ah": -60.0},
                                   {"x0.soc": 2.0}])
def test_fmu_refuses_inputs_and_parameters_outside_their_range(start):
    from fmpy import simulate_fmu

    with pytest.raises(Exception, match="status 3"):
        simulate_fmu(FMU, stop_time=10, step_size=1, start_values=start)


def test_fmu_refuses_a_fixed_parameter_change_after_initialisation(tmp_path):
    s, vr = _slave(tmp_path)
    try:
        cap = vr["battery.capacity_Ah"]
        s.setReal([cap], [P.battery.capacity_Ah])  # setting the same value is harmless
        with pytest.raises(Exception, match="status 3"):
            s.setReal([cap], [70.0])
        with pytest.raises(Exception, match="status 3"):
            s.setReal([vr["t_air_K"]], [300.0])  # an output
    finally:
        s.terminate()
        s.freeInstance()


def test_fmu_declares_the_range_of_every_input_and_parameter():
    with zipfile.ZipFile(FMU) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    for sv in root.find("ModelVariables"):
        real = sv.find("Real")
        if sv.get("causality") in ("input", "parameter"):
            assert real.get("min") is not None and real.get("max") is not None or real.get("unit") in ("J/K", "W/K", "m2"), \
                sv.get("name")
    u = next(sv for sv in root.find("ModelVariables") if sv.get("name") == "u_comp").find("Real")
    assert (u.get("min"), u.get("max")) == ("0.0", "1.0")


def test_fmu_plant_removes_its_unpacked_folder(tmp_path):
    f = fmu.FMUPlant(P)
    folder = Path(f._dir)
    assert folder.is_dir()
    f.close()
    assert not folder.exists()
    g = fmu.FMUPlant(P)
    folder = Path(g._dir)
    del g
    gc.collect()
    assert not folder.exists()  # forgotten without close(): removed when collected


# --------------------------------------------------------------------------- the run cache
@pytest.fixture
def cache_root(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path))
    return tmp_path


RUN = experiments.Run("probe", "A", "rule_based", "", "nominal", 0)
RESULT = {**{k: v for k, v in vars(RUN).items()}, "energy_kWh": 0.5, "comfort_rmse": 0.4, "co2_max_ppm": 900.0,
          "grad_mean_K": 0.1, "health_pct": 1.0, "aging_h": 0.5, "violation_s": 0.0, "shield_pct": 0.0, "key": RUN.key()}
METRICS = ("energy_kWh", "comfort_rmse", "co2_max_ppm", "grad_mean_K", "health_pct", "aging_h", "violation_s")


def test_a_good_cache_entry_is_used(cache_root):
    cache.store(RUN, RESULT)
    assert cache.cached(RUN, METRICS) == RESULT


@pytest.mark.parametrize("damage", ["edited", "empty_dict", "empty_list", "not_utf8", "other_run", "nan"])
def test_a_damaged_cache_entry_is_reported_and_recomputed(cache_root, damage):
    path = cache.store(RUN, RESULT)
    entry = json.loads(path.read_text())
    if damage == "edited":
        entry["result"]["energy_kWh"] = 0.001
        path.write_text(json.dumps(entry))
    elif damage == "empty_dict":
        path.write_text("{}")
    elif damage == "empty_list":
        path.write_text("[]")
    elif damage == "not_utf8":
        path.write_bytes(b"\xff\xfe\x00garbage")
    elif damage == "other_run":
        entry["run"]["seed"] = 7
        path.write_text(json.dumps(entry))
    elif damage == "nan":
        entry["result"]["energy_kWh"] = float("nan")
        entry["sha256"] = cache._digest(entry["result"])
        path.write_text(json.dumps(entry))
    with pytest.warns(cache.CacheWarning, match=path.name):
        assert cache.cached(RUN, METRICS) is None


# --------------------------------------------------------------------------- openev evaluate
def test_evaluate_refuses_bad_arguments_before_running(tmp_path):
    spec = f"{paths.ROOT / 'examples' / 'pi_controller.py'}:make"
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    with pytest.raises(NotADirectoryError, match="not a folder"):
        evaluate.evaluate(spec, seeds=1, keys=["A"], out=not_a_folder)
    with pytest.raises(ValueError, match="--seeds"):
        evaluate.evaluate(spec, seeds=0, keys=["A"])
    with pytest.raises(KeyError, match="unknown scenario"):
        evaluate.evaluate(spec, seeds=1, keys=["Z"])
    with pytest.raises(ValueError, match="decision-timeout"):
        evaluate.evaluate(spec, seeds=1, keys=["A"], decision_timeout_s=0.0)
    with pytest.raises(TypeError, match="no act"):
        bad = tmp_path / "bad.py"
        bad.write_text("def make():\n    return 42\n")
        evaluate.evaluate(f"{bad}:make", seeds=1, keys=["A"])


def test_a_controller_file_named_json_py_is_the_users_module(tmp_path):
    (tmp_path / "json.py").write_text("MARK = 'users'\ndef make():\n    return MARK\n")
    factory = evaluate.load_factory(f"{tmp_path / 'json.py'}:make")
    assert factory() == "users"
    assert json.dumps({"a": 1}) == '{"a": 1}'  # the standard library's json is untouched


class _Fixed:
    def __init__(self, u, fail_at=None, sleep_s=0.0):
        self.u, self.fail_at, self.sleep_s = u, fail_at, sleep_s

    def act(self, obs, forecast):
        if self.fail_at is not None and obs.time_s >= self.fail_at:
            raise ZeroDivisionError("late failure")
        time.sleep(self.sleep_s)
        return self.u


def _episode(ctrl):
    return episode.run_episode(scenarios.get("A"), ctrl, 0, forecaster=control.Forecaster())


@pytest.mark.parametrize("u", [np.full(4, 0.5), np.full(6, 0.5), 0.5])
def test_a_wrong_number_of_commands_gets_a_message_naming_the_shape(u):
    with pytest.raises(ValueError, match=r"scenario A, seed 0, at t = 0 s returned .*must return 5 commands \[u_comp"):
        _episode(evaluate._Checked(_Fixed(u), "mine", "A", 0, None))


def test_a_late_failure_names_controller_scenario_seed_and_time():
    with pytest.raises(RuntimeError, match=r"controller 'mine' in scenario A, seed 0, at t = 50 s: ZeroDivisionError"):
        _episode(evaluate._Checked(_Fixed(np.full(5, 0.3), fail_at=50), "mine", "A", 0, None))


def test_a_slow_decision_exceeds_the_time_limit():
    with pytest.raises(TimeoutError, match="decision-timeout"):
        _episode(evaluate._Checked(_Fixed(np.full(5, 0.3), sleep_s=0.05), "mine", "A", 0, 0.01))


def test_finished_user_runs_are_kept_for_the_same_controller_code(tmp_path):
    kpi = {m: 1.0 for m in metrics.ALL_METRICS}
    rv = {k: evaluate.run_version("v1", "python", k) for k in ("A", "C")}
    lines = [{"version": "v1", "plant": "python", "scenario": "A", "seed": 0, "run_version": rv["A"], **kpi},
             {"version": "v0", "plant": "python", "scenario": "A", "seed": 1, **kpi},  # older code: not reused
             {"version": "v1", "plant": "fmu", "scenario": "C", "seed": 0, **kpi},
             {"version": "v1", "plant": "python", "scenario": "C", "seed": 0, **kpi}]  # no run version: recomputed
    (tmp_path / evaluate.RUNS_FILE).write_text("\n".join(json.dumps(x) for x in lines) + '\n{"cut by an interr')
    done, notes = evaluate._finished(tmp_path, "v1", "python", ["A", "C"])
    assert set(done) == {("A", 0)} and len(notes) == 1 and notes[0].startswith(f"{evaluate.RUNS_FILE}: the runs of C")
    spec = f"{paths.ROOT / 'examples' / 'pi_controller.py'}:make"
    assert evaluate.controller_version(spec) == evaluate.controller_version(spec)


# --------------------------------------------------------------------------- sweeps
@pytest.mark.parametrize("bad", ["0", "-1", "abc", "2.5", 0])
def test_one_jobs_rule_refuses_what_is_not_a_positive_integer(bad, monkeypatch):
    monkeypatch.delenv("JOBS", raising=False)
    with pytest.raises(ValueError, match="JOBS must be a positive integer"):
        runner.resolve_jobs(bad)
    monkeypatch.setenv("JOBS", str(bad))
    with pytest.raises(ValueError, match="JOBS must be a positive integer"):
        runner.resolve_jobs()


def test_jobs_default_and_make_agree(monkeypatch):
    monkeypatch.delenv("JOBS", raising=False)
    assert runner.resolve_jobs() == (os.cpu_count() or 1)
    assert runner.resolve_jobs("2") == 2
    res = subprocess.run(["make", "-n", "help", "JOBS=abc"], cwd=paths.ROOT, capture_output=True, text=True)
    assert res.returncode != 0 and "JOBS must be a positive integer" in res.stderr


def test_an_interrupted_sweep_says_what_is_cached_and_how_to_resume(cache_root, monkeypatch, capsys):
    runs = [experiments.Run("probe", "A", "rule_based", "", "nominal", s) for s in range(3)]
    complete = {k: 0.0 for k in metrics.ALL_METRICS} | RESULT  # an entry of today's KPIs: reused, not recomputed
    cache.store(runs[0], {**complete, "seed": 0, "key": runs[0].key(), "experiment": "probe"})

    def interrupted(batch, parent_pid=None, expected=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "_execute_task", interrupted)
    with pytest.raises(SystemExit) as exc:
        runner.run_all(runs, jobs=1, progress=False)
    assert exc.value.code == 130
    err = capsys.readouterr().err
    assert "1 of 3 probe runs are cached" in err and "run the same command again to resume" in err


def test_a_worker_ends_when_its_parent_dies(tmp_path):
    child_code = textwrap.dedent("""
        import os, time
        from openev.experiments import runner
        runner._end_with_parent(os.getppid(), poll_s=0.1)  # a worker of the process that started it
        print("ready", flush=True)
        time.sleep(60)
    """)
    parent_code = textwrap.dedent(f"""
        import subprocess, sys, time
        c = subprocess.Popen([sys.executable, "-c", {child_code!r}], stdout=subprocess.PIPE, text=True)
        c.stdout.readline()  # the child's watchdog runs
        print(c.pid, flush=True)
        time.sleep(60)
    """)
    parent = subprocess.Popen([sys.executable, "-c", parent_code], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()

    def alive(pid):
        try:
            state = Path(f"/proc/{pid}/status").read_text().split("State:")[1].split()[0]
        except (FileNotFoundError, IndexError):
            return False
        return state != "Z"

    deadline = time.time() + 10
    while alive(child) and time.time() < deadline:
        time.sleep(0.1)
    assert not alive(child)


def test_a_batch_is_a_few_minutes_of_simulation_at_most():
    for task in experiments.batches(experiments.plan("main")):
        if len(task) > 1:
            assert len(task) * runner._duration(task[0].scenario) <= runner.MAX_BATCH_MEMBER_S


# --------------------------------------------------------------------------- the smaller probes
X0 = np.array([[0.8, 300.0, 300.0, 300.0, 300.0, 600.0, 300.0, 0.01]])
U0 = np.full((1, 5), 0.5)
D0 = np.array([[1e4, 300.0, 500.0, 2.0, 285.0, 200.0, 1000.0, 10.0, 0.01, 101325.0]])


@pytest.mark.parametrize("col,value,name", [(3, 4310.0, "t_air_K"), (5, -100.0, "co2_ppm")])
def test_the_plant_refuses_an_unphysical_state(col, value, name):
    x = X0.copy()
    x[0, col] = value
    with pytest.raises(ValueError, match=f"state '{name}' outside its physical range"):
        plant.step(x, U0, D0, P)


@pytest.mark.parametrize("dt", [-1.0, 0.0, float("nan"), float("inf")])
def test_the_plant_refuses_a_bad_time_step(dt):
    with pytest.raises(ValueError, match="dt_s must be a positive, finite step"):
        plant.step(X0, U0, D0, P, dt_s=dt)


def _obs():
    return Observation(time_s=0.0, x=X0[0], y=plant.observe(X0, P)[0], d=D0[0], u_prev=np.zeros(5),
                       scenario=scenarios.get("A"), params=P)


def test_the_shield_refuses_nan():
    with pytest.raises(ValueError, match="5 finite commands"):
        control.Shield().apply(np.array([0.5, np.nan, 0.5, 0.5, 0.5]), _obs())


class _Diverging(models.Nominal):
    name = "diverging"

    def rollout(self, x0, u_seq, d_seq, bias=None):
        return np.full((len(x0), u_seq.shape[1] + 1, x0.shape[1]), np.nan)


def test_an_mpc_whose_model_diverges_stops_with_a_clear_error():
    mpc = control.CEMMPC(_Diverging(P))
    mpc.reset(scenarios.get("A"), 0)
    o = _obs()
    with pytest.raises(FloatingPointError, match="'diverging' diverged"):
        mpc.act(o, np.repeat(o.d[None], mpc.forecast_horizon, axis=0))


def test_an_mpc_without_a_forecast_is_an_error_and_an_episode_gives_it_the_benchmarks():
    mpc = control.CEMMPC(models.Nominal(P), control.MPCConfig(horizon=5, samples=32, iterations=1, first_iterations=1))
    mpc.reset(scenarios.get("A"), 0)
    with pytest.raises(ValueError, match="needs a forecast"):
        mpc.act(_obs(), None)
    sc = dataclasses.replace(scenarios.get("A"), cycles=("sc03",))
    cfg = control.MPCConfig(horizon=5, samples=32, iterations=1, first_iterations=1)
    _, implicit = episode.run_episode(sc, control.CEMMPC(models.Nominal(P), cfg), 0)
    _, explicit = episode.run_episode(sc, control.CEMMPC(models.Nominal(P), cfg), 0,
                                      forecaster=control.Forecaster(horizon=cfg.horizon))
    assert implicit == explicit


def test_the_environment_gives_kpis_only_at_the_end():
    e = env.ThermalEnv("A")
    e.reset(seed=0)
    e.step(np.full(5, 0.5))
    with pytest.raises(RuntimeError, match="once the episode has ended"):
        e.episode_result()


def test_verify_all_reports_every_bad_input(tmp_path):
    rows = paths.MANIFEST.read_text().splitlines()
    # two entries whose sha256 is wrong
    bad = [rows[0]] + [",".join(f if len(f) != 64 else "0" * 64 for f in r.split(",")) for r in rows[1:3]]
    m = tmp_path / "MANIFEST.csv"
    m.write_text("\n".join(bad) + "\n")
    names = [r.split(",")[0] for r in rows[1:3]]
    with pytest.raises(manifest.DataIntegrityError, match="2 of 2 inputs failed") as exc:
        manifest.verify_all(m)
    assert all(n in str(exc.value) for n in names)


def test_a_partial_gate_run_leaves_the_committed_gate_table_alone():
    before = [(p, p.read_bytes()) for p in (paths.RESULTS / "gates.csv", paths.TABLES / "tab13_gates.tex",
                                            paths.VALUES / "gates.tex")]
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(paths.ROOT / "tests" / "gates" / "test_g07_comfort.py")],
                         cwd=paths.ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-2000:]
    assert "G07 PASS" in res.stdout
    for p, content in before:
        assert p.read_bytes() == content, p
