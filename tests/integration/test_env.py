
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
    with pytest.raises(ValueError, match="action"):
        e.step(np.full(5, 1.5))
    with pytest.raises(ValueError, match="plant_kind"):
        env.ThermalEnv("C", plant_kind="modelica")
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
