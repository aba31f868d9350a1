import numpy as np
import pandas as pd
import pytest

from openev import control, episode, metrics, scenarios, vocabulary
from openev.params import PlantParams

P = PlantParams()


def test_six_scenarios_of_the_paper():
    assert list(scenarios.SCENARIOS) == ["A", "C", "D", "E", "REAL_hot", "REAL_cold"]
    t = scenarios.table()
    assert (t.duration_s > 1000).all()
    e = scenarios.get("E")
    assert e.weather.t_amb_K == pytest.approx(315.15) and e.t_batt0_K > 310  # 42 degC, hot pack
    with pytest.raises(KeyError, match="unknown scenario"):
        scenarios.get("B")


def test_disturbances_deterministic_per_seed_and_different_across_seeds():
    s = scenarios.get("REAL_hot")
    a, b, c = s.disturbances(3), s.disturbances(3), s.disturbances(4)
    pd.testing.assert_frame_equal(a, b)
    assert s.trip(3) != s.trip(4) and not a.equals(c)  # another seed drives another trip of the family
    np.testing.assert_array_equal(s.initial_state(3), s.initial_state(3))
    assert list(a.columns) == ["time_s", "speed_m_s", *vocabulary.DISTURBANCES]


def test_real_scenarios_follow_tmy3_weather():
    """A seed's ambient is its trip's TMY3 window plus the seed's small weather noise, and starts
    within the family's band (a hot afternoon, a cold morning)."""
    from openev import data

    for key, seed in (("REAL_hot", 0), ("REAL_cold", 0), ("REAL_cold", 5)):
        sc = scenarios.get(key)
        d, w = sc.disturbances(seed), sc.trip(seed).weather
        tmy = data.weather_window(w.site, w.month, w.day, w.start_hour, float(len(d) - 1))
        assert abs(d.t_amb_K.mean() - tmy.t_amb_K.mean()) < 2.0  # the noise: 0.5 K offset, 0.3 K fluctuation
        assert abs(d.i_sol_W_m2.mean() / max(tmy.i_sol_W_m2.mean(), 1.0) - 1.0) < 0.15  # passing clouds: 5 %
        lo, hi = sc.family.t_start_C
        assert lo <= tmy.t_amb_K.iloc[0] - 273.15 <= hi


def test_cycles_back_to_back():
    s = scenarios.get("D")
    tr = s.speed_trace()
    # 1370 + 766 + 601 + 1370 samples, the later cycles without their first idle sample
    assert len(tr) == 1370 + 765 + 600 + 1369
    assert np.all(np.diff(tr.time_s) == 1.0)


def test_run_episode_with_constant_controller():
    s = scenarios.get("C")
    frame, m = episode.run_episode(s, control.ConstantController([0.5, 0.5, 0.2, 0.3, 0.1]), seed=0)
    assert len(frame) == len(s.disturbances(0))
    for col in vocabulary.STATES + vocabulary.INPUTS + vocabulary.DISTURBANCES + ("pmv", "ppd", "t_batt_K", "p_hvac_W"):
        assert col in frame
    assert set(m) == set(metrics.ALL_METRICS)
    # energy is the integral of HVAC power: compressor + blower (cubic) + pump (cubic)
    hp = P.heat_pump
    p = 0.5 * hp.p_comp_max_W + hp.p_blow_max_W * 0.125 + hp.p_pump_max_W * 0.008
    assert m["energy_kWh"] == pytest.approx(p * len(frame) / 3.6e6, rel=1e-12)
    assert m["co2_max_ppm"] == frame.co2_ppm.max()


def test_episode_refuses_bad_controller_output():
    class Bad:
        def act(self, obs, fc):
            return np.array([0.5, 0.5, 0.5, 1.5, 0.0])

    with pytest.raises(ValueError, match="must be finite and in"):
        episode.run_episode(scenarios.get("A"), Bad(), seed=0)


def test_controller_protocol_is_a_few_lines():
    class Mine:
        def act(self, obs, forecast):
            hot = obs.y[2] > obs.scenario.t_set_K
            return np.array([1.0 if hot else 0.0, 0.6, 0.3, 0.2, 0.1])

    assert isinstance(Mine(), vocabulary.Controller)
    frame, m = episode.run_episode(scenarios.get("A"), Mine(), seed=1)
    assert m["comfort_rmse"] < 3.0


def test_metrics_on_a_hand_made_frame():
    n = 11
    f = pd.DataFrame({"time_s": np.arange(n, dtype=float), "p_hvac_W": np.full(n, 3600.0),
                      "pmv": np.r_[np.full(5, 1.0), np.full(6, -5.0)], "co2_ppm": np.linspace(420, 1420, n),
                      "t_core_K": np.full(n, 301.0), "t_surf_K": np.full(n, 300.0), "n_occ": np.full(n, 2.0),
                      "severity": np.full(n, 360.0), "t_batt_K": np.full(n, 300.6),
                      "t_air_K": np.full(n, 295.0), "p_trac_W": np.full(n, 7200.0), "speed_m_s": np.full(n, 10.0),
                      "p_unmet_W": np.zeros(n), "p_brake_W": np.zeros(n), "fog_margin_K": np.full(n, 4.0)})
    f.loc[3, "t_batt_K"] = P.guards.t_batt_max_K + 1.0  # one second above the pack limit
    f.loc[[1, 2], "fog_margin_K"] = -0.5  # fogged for 2 s, inside the demisting allowance: counted, no violation
    m = metrics.compute(f, P)
    assert m["violation_s"] == 1.0
    assert m["fog_s"] == 2.0 and m["fog_margin_min_K"] == -0.5  # a trip shorter than the allowance: its minimum
    late = f.assign(time_s=f.time_s + P.guards.demist_s)
    assert metrics.compute(late, P)["violation_s"] == 3.0  # after the allowance the fogged seconds count
    assert m["energy_kWh"] == pytest.approx(3600 * 11 / 3.6e6)
    assert m["comfort_rmse"] == pytest.approx(np.sqrt((5 * 1 + 6 * 9) / 11))  # PMV clipped to -3
    assert m["co2_max_ppm"] == 1420 and m["grad_mean_K"] == pytest.approx(1.0)
    assert m["aging_h"] == pytest.approx(1.1)
    dose = np.sum((np.linspace(420, 1420, n) - 420) / 38000)
    assert m["health_pct"] == pytest.approx(100 * (1 - np.exp(-(25 / 3600) * dose / 2)))
    assert metrics.gain_pct(2.0, 1.5) == pytest.approx(25.0)
    assert m["e_trac_kWh"] == pytest.approx(7200 * 11 / 3.6e6) and m["distance_km"] == pytest.approx(0.11)
    assert m["wh_per_km"] == pytest.approx((7200 + P.vehicle.p_aux_W + 3600) * 11 / 3600 / 0.11)
