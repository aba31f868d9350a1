
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from openev import control, env, episode, evaluate, paths, scenarios


def test_environment_passes_gymnasiums_checker():
    e = env.ThermalEnv("C")
    check_env(e, skip_render_check=True)
    e.close()


def test_an_episode_through_the_environment_equals_run_episode():
    e = env.ThermalEnv("A")
    k_env = env.run_controller(e, control.RuleBased(), seed=3)
    e.close()
    _, k_ref = episode.run_episode(scenarios.get("A"), control.RuleBased(), 3,
                                   forecaster=control.Forecaster())
    assert k_env == k_ref


def test_reward_is_minus_the_cost_and_bad_actions_are_refused():
    e = env.ThermalEnv("C")
    obs, info = e.reset(seed=0)
    assert obs.shape == e.observation_space.shape
    _, r, done, trunc, info = e.step(np.full(5, 0.5))
    assert r == -info["cost"] and not done and not trunc
    with pytest.raises(ValueError, match=r"u_comp=1\.5, u_blow=1\.5.* at t = 10 s"):
        e.step(np.full(5, 1.5))
    for bad in (np.full(5, 0.5 + 0j), ["0.5"] * 5, np.ones(5, dtype=bool), np.full(4, 0.5)):  # never converted silently
        with pytest.raises(ValueError, match="real numbers"):
            e.step(bad)
    with pytest.raises(ValueError, match="plant_kind"):
        env.ThermalEnv("C", plant_kind="modelica")
    for h in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="horizon"):
            env.ThermalEnv("C", horizon=h)
    e.close()


def test_the_environment_runs_on_the_fmu():
    e = env.ThermalEnv("C", plant_kind="fmu")
    obs, _ = e.reset(seed=1)
    for _ in range(3):
        obs, r, *_ = e.step(np.full(5, 0.4))
    assert np.isfinite(obs).all() and np.isfinite(r)
    e.close()


def test_evaluate_scores_the_example_controller(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "cache"))
    spec = str(paths.ROOT / "examples" / "pi_controller.py") + ":make"
    res = evaluate.evaluate(spec, "python", seeds=1, keys=["C"], progress=False)
    t = res["table"].set_index("controller")
    assert set(t.index) == {"yours", "paper_mpc"}
    assert np.isfinite(t.loc["yours", ["energy_kWh", "comfort_rmse"]].astype(float)).all()
    with pytest.raises(ValueError, match="module:factory"):
        evaluate.load_factory("no_colon_here")


def test_evaluate_reuses_a_run_only_for_the_same_scenario_definition_and_package(tmp_path, capsys):
    """A finished run of the user's controller is reused for the same controller code, plant, scenario
    definition and package version: a scenario file edited in place between two evaluations into the same
    --out is recomputed, and stderr says so (the issue's 5 degC -> 40 degC case)."""
    import json

    from openev import metrics

    sc = tmp_path / "trip.toml"
    text = (paths.ROOT / "examples" / "greensboro_summer.toml").read_text()
    sc.write_text(text)
    key = str(sc.resolve())
    spec = str(paths.ROOT / "examples" / "pi_controller.py") + ":make"
    version = evaluate.controller_version(spec)
    kpi = {m: 1.0 for m in metrics.ALL_METRICS}
    line = {"version": version, "plant": "python", "scenario": key, "seed": 0,
            "run_version": evaluate.run_version(version, "python", key), **kpi}
    (tmp_path / evaluate.RUNS_FILE).write_text(json.dumps(line) + "\n")
    done, notes = evaluate._finished(tmp_path, version, "python", [key])
    assert done == {(key, 0): kpi} and notes == []  # unchanged: reused
    sc.write_text(text.replace("start_hour = 16.0", "start_hour = 10.0"))  # the same file, another trip
    done, notes = evaluate._finished(tmp_path, version, "python", [key])
    assert done == {} and len(notes) == 1 and "recomputed, not reused" in notes[0] and "trip.toml" in notes[0]
    old = dict(line, run_version="0" * 24)  # a line written by another package version
    (tmp_path / evaluate.RUNS_FILE).write_text(json.dumps(old) + "\n")
    sc.write_text(text)
    assert evaluate._finished(tmp_path, version, "python", [key])[0] == {}


def test_the_reward_counts_the_comfort_of_the_step_it_scores():
    """One step's cost includes PMV (and the fog margin) at the state it reaches: the MPC's horizon
    evaluates PMV every other step, which a one-step window must not skip."""
    from dataclasses import replace

    from openev import plant
    from openev.physics import comfort

    costs = {}
    for name, w in (("all", control.CostWeights()), ("no_pmv", replace(control.CostWeights(), pmv=0.0, pmv_viol=0.0))):
        e = env.ThermalEnv("A", weights=w)
        e.reset(seed=0)
        _, _, _, _, info = e.step(np.full(5, 0.5))
        costs[name], x1, d1, p, sc = info["cost"], e._loop.x, e._loop.d_all[0], e._loop.params, e._loop.scenario
        e.close()
    t_rad, v = comfort.cabin_comfort_inputs(x1[4], x1[6], 0.5, p.comfort)
    pmv = comfort.pmv_ppd(x1[3], t_rad, v, plant.relative_humidity_pct(x1, d1), sc.met, sc.clo)[0][0]
    w = control.CostWeights()
    expected = w.pmv * pmv ** 2 + w.pmv_viol * max(abs(pmv) - p.guards.pmv_band, 0.0) ** 2
    assert expected > 1.0  # a hot-soaked cabin ten seconds in
    assert costs["all"] - costs["no_pmv"] == pytest.approx(expected, rel=1e-9)


def test_an_episodes_objective_is_the_sum_of_the_environments_step_costs():
    """control.trajectory_cost (how the baselines' designs are scored) is the return of the same
    episode through the environment, negated."""
    e = env.ThermalEnv("C")
    e.reset(seed=2)
    rb, total, done = control.RuleBased(), 0.0, False
    while not done:
        _, r, done, _, _ = e.step(rb.act(e.observation))
        total -= r
    frame, _ = e.episode_result()
    assert control.trajectory_cost(frame, e._loop.scenario, e._loop.params) == pytest.approx(total, rel=1e-9)
    e.close()


def test_evaluate_prints_a_change_where_a_share_would_compare_noise():
    import pandas as pd

    rows = [{"controller": "yours", "scenario": "A", "seed": s, "metric": m, "rb": rb, "candidate": c,
             "gain_pct": 100 * (rb - c) / rb}
            for s in range(2) for m, rb, c in (("energy_kWh", 1.0, 0.9), ("comfort_rmse", 1.0, 1.1),
                                                ("co2_max_ppm", 900.0, 800.0), ("grad_mean_K", 0.02, 0.21),
                                                ("health_pct", 5.0, 5.0))]
    t = evaluate.gain_cells(pd.DataFrame(rows)).iloc[0]
    assert t["Energy"] == "10.0" and t["Comfort RMSE"] == "-10.0" and t["CO2 max"] == "11.1"
    assert t["Battery gradient"] == "Δ +0.19 K"  # not -950 %: the baseline's gradient is 0.02 K
    assert evaluate.SEEDS == 6 and evaluate.evaluate.__defaults__[1] == 6
