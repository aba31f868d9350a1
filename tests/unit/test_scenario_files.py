"""Scenario files: the paper's six are files, any file of the format runs, a bad file names its field."""

import dataclasses
import shutil

import numpy as np
import pytest

from openev import data, paths, scenarios

GOOD = """
key = "mine"
label = "My trip"
cycles = ["udds"]
[weather]
t_amb_C = 30.0
i_sol_W_m2 = 500.0
rh_pct = 40.0
[initial]
soc = 0.8
t_batt_C = 25.0
t_air_C = 30.0
t_trim_C = 32.0
co2_ppm = 420.0
[cabin]
n_occ = 2
t_set_C = 22.0
met = 1.2
clo = 0.5
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_paper_scenarios_are_files():
    assert list(scenarios.SCENARIOS) == list(scenarios.PAPER_KEYS)
    for k in scenarios.PAPER_KEYS:
        assert scenarios.get(str(scenarios.SCENARIO_DIR / f"{k}.toml")) == scenarios.get(k)


def test_a_file_scenario_runs_like_a_bundled_one(tmp_path):
    sc = scenarios.get(str(write(tmp_path, GOOD)))
    assert sc.key == "mine" and sc.t_air0_K == pytest.approx(303.15) and sc.weather.rh_pct == 40.0
    d = sc.disturbances(0)
    assert len(d) == len(data.load_cycle("udds")) and np.isfinite(d.p_trac_W).all()


@pytest.mark.parametrize("edit, message", [
    (("t_air_C = 30.0", "t_air_C = 300.0"), r"'initial.t_air_C' = 300.0 is outside"),
    (("n_occ = 2", "n_occ = 2.5"), r"'cabin.n_occ' must be an integer"),
    (("soc = 0.8", "soc = \"full\""), r"'initial.soc' must be a number"),
    (("clo = 0.5", "clo = 0.5\nclothing = 1"), r"unknown field cabin.'clothing'"),
    (("co2_ppm = 420.0\n", ""), r"missing field initial.'co2_ppm'"),
    (('cycles = ["udds"]', 'cycles = ["nedc"]'), r"unknown cycle 'nedc'"),
    (('cycles = ["udds"]', 'cycles = ["nowhere.csv"]'), r"'nowhere.csv' is not a file"),
    (("t_amb_C = 30.0\ni_sol_W_m2 = 500.0\nrh_pct = 40.0", 'site = "mars"\nmonth = 7\nday = 1\nstart_hour = 9.0'),
     r"'weather.site': unknown site 'mars'"),
    (("t_amb_C = 30.0\ni_sol_W_m2 = 500.0\nrh_pct = 40.0", 'site = "golden"\nmonth = 13\nday = 1\nstart_hour = 9.0'),
     r"'weather.month' = 13 is outside"),
    (('key = "mine"', 'key = "my trip"'), r"'key' must be a non-empty name without spaces"),
    (("[cabin]", "[cabins]"), r"unknown field 'cabins'"),
])
def test_a_bad_file_names_its_field(tmp_path, edit, message):
    path = write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(scenarios.ScenarioFileError, match=message):
        scenarios.get(str(path))


def test_not_toml_and_missing_file(tmp_path):
    with pytest.raises(scenarios.ScenarioFileError, match="not valid TOML"):
        scenarios.get(str(write(tmp_path, "key = ")))
    with pytest.raises(scenarios.ScenarioFileError, match="does not exist"):
        scenarios.get(str(tmp_path / "absent.toml"))
    with pytest.raises(KeyError, match="scenario file"):
        scenarios.get("B")


def test_any_epw_and_csv_cycle_by_path_and_their_content_in_the_key(tmp_path):
    epw = tmp_path / "city.epw"
    shutil.copy(data.epw_path("tampa"), epw)
    (tmp_path / "trip.csv").write_text("time_s,speed_m_s\n" + "".join(f"{t},{min(t, 10) * 1.0}\n" for t in range(30))
                                      + "30,0.0\n")
    text = GOOD.replace("t_amb_C = 30.0\ni_sol_W_m2 = 500.0\nrh_pct = 40.0",
                        'site = "city.epw"\nmonth = 7\nday = 15\nstart_hour = 15.0')
    text = text.replace('cycles = ["udds"]', 'cycles = ["trip.csv", "udds"]')
    spec = str(write(tmp_path, text))
    sc = scenarios.get(spec)
    assert sc.weather.site == str(epw.resolve())
    bundled = dataclasses.replace(sc, weather=dataclasses.replace(sc.weather, site="tampa"))
    np.testing.assert_array_equal(sc.disturbances(1).t_amb_K, bundled.disturbances(1).t_amb_K)
    before = scenarios.definition_digest(spec)
    with open(epw, "a") as fh:  # the same path, edited content: a new key
        fh.write("\n")
    assert scenarios.definition_digest(spec) != before


def test_the_run_engine_and_the_cli_take_a_file(tmp_path, monkeypatch, capsys):
    from openev import cli
    from openev import experiments as ex

    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "cache"))
    spec = str(write(tmp_path, GOOD.replace('cycles = ["udds"]', 'cycles = ["sc03"]')))
    res = ex.execute(ex.Run("test", spec, "rule_based", "", "nominal", 0))
    assert res["scenario"] == spec and np.isfinite(res["energy_kWh"])
    assert cli.main(["run", "--scenario", spec, "--controller", "rule_based", "--seed", "0"]) == 0
    assert f"{res['energy_kWh']:.6g}" in capsys.readouterr().out
    bad = str(write(tmp_path, GOOD.replace("soc = 0.8", "soc = 2.0"), "bad.toml"))
    assert cli.main(["run", "--scenario", bad, "--controller", "rule_based"]) == 1
    assert "field 'initial.soc' = 2.0 is outside [0, 1]" in capsys.readouterr().err


def test_the_example_site_is_not_bundled_and_comes_from_a_tmy3_file():
    """examples/greensboro_summer.toml: a TMY3 CSV that pvlib ships (``package:`` path), in the key by content."""
    spec = str(paths.ROOT / "examples" / "greensboro_summer.toml")
    sc = scenarios.get(spec)
    assert sc.weather.site == "package:pvlib/data/723170TYA.CSV" and sc.heading_deg == 0.0
    assert "greensboro" not in data.WEATHER_SITES
    d = sc.disturbances(0)
    assert (d.t_sky_K < d.t_amb_K).all() and (d.q_glaz_W > 0).all()  # a summer afternoon: sky below air, sun up
    assert len(scenarios.definition_digest(spec)) == 64


FAMILY = """
[family]
t_amb_C = [28.0, 32.0]
i_sol_W_m2 = [400.0, 600.0]
rh_pct = [30.0, 50.0]
cycles = ["udds", "us06"]
n_cycles = [1, 3]
traffic = [0.9, 1.1]
n_occ = [1, 4]
soc = [0.5, 0.9]
soak_K = [-2.0, 2.0]
batt_K = [-1.0, 1.0]
"""


def test_a_family_draws_a_different_trip_per_seed_within_its_bands(tmp_path):
    sc = scenarios.get(str(write(tmp_path, GOOD + FAMILY)))
    f = sc.family
    trips = [sc.trip(seed) for seed in range(40)]
    assert sc.trip(7) == trips[7] and trips[7].family is None and trips[7].trip(7) is trips[7]  # seeded, concrete
    for t in trips:
        shift = t.weather.t_amb_K - sc.weather.t_amb_K  # the soak follows the drawn ambient
        assert f.t_amb_C[0] <= t.weather.t_amb_K - 273.15 <= f.t_amb_C[1]
        assert f.i_sol_W_m2[0] <= t.weather.i_sol_W_m2 <= f.i_sol_W_m2[1] and f.rh_pct[0] <= t.weather.rh_pct <= f.rh_pct[1]
        assert 1 <= len(t.cycles) <= 3 and set(t.cycles) <= {"udds", "us06"} and 0.9 <= t.speed_scale <= 1.1
        assert 1 <= t.n_occ <= 4 and 0.5 <= t.soc0 <= 0.9
        assert -2.0 <= t.t_air0_K - sc.t_air0_K - shift <= 2.0 and t.t_trim0_K - t.t_air0_K == pytest.approx(2.0)
        assert -1.0 <= t.t_batt0_K - sc.t_batt0_K - shift <= 1.0
    # every drawn quantity takes many values: the seeds are different trips, not copies
    for what in (lambda t: t.cycles, lambda t: t.n_occ, lambda t: round(t.soc0, 6), lambda t: t.weather):
        assert len({what(t) for t in trips}) >= 3
    # what a run of the seed sees is its trip: its cycles, its occupants, its initial state
    d, t3 = sc.disturbances(3), trips[3]
    assert len(d) == len(t3.speed_trace()) and (d.n_occ == t3.n_occ).all()
    np.testing.assert_array_equal(sc.initial_state(3), t3.initial_state(3))
    plain = scenarios.get(str(write(tmp_path, GOOD, "plain.toml")))
    assert plain.trip(3) is plain  # without a family every seed drives the scenario's one trip


def test_a_tmy_family_draws_days_and_hours_within_its_window_and_ambient_band():
    cold = scenarios.get("REAL_cold")
    f, nominal = cold.family, cold.weather
    doy0 = scenarios.pd.Timestamp(2001, nominal.month, nominal.day).day_of_year
    for seed in range(12):
        w = cold.trip(seed).weather
        doy = scenarios.pd.Timestamp(2001, w.month, w.day).day_of_year
        assert min(abs(doy - doy0), 365 - abs(doy - doy0)) <= f.day_window_d
        assert f.start_hour[0] <= w.start_hour <= f.start_hour[1]
        assert f.t_start_C[0] <= scenarios._start_ambient_K(w) - 273.15 <= f.t_start_C[1]


@pytest.mark.parametrize("edit, message", [
    (("n_occ = [1, 4]", "n_occ = [4, 1]"), r"'family.n_occ' = \[4, 1\]: the low end exceeds the high end"),
    (("n_occ = [1, 4]", "n_occ = [1, 2.5]"), r"'family.n_occ' must be an integer"),
    (("soc = [0.5, 0.9]", "soc = 0.7"), r"'family.soc' must be a band \[low, high\]"),
    (("traffic = [0.9, 1.1]", "traffic = [0.9, 3.0]"), r"'family.traffic' = 3.0 is outside"),
    (("n_cycles = [1, 3]\n", ""), r"'family.cycles' needs 'family.n_cycles'"),
    (('cycles = ["udds", "us06"]', 'cycles = ["udds", "wltp"]'), r"'family.cycles': unknown cycle 'wltp'"),
    (("soak_K", "soaked_K"), r"unknown field family.'soaked_K'"),
    (("t_amb_C = [28.0, 32.0]", "day_window_d = 10"), r"family.'day_window_d' does not apply to fixed weather"),
])
def test_a_bad_family_names_its_field(tmp_path, edit, message):
    with pytest.raises(scenarios.ScenarioFileError, match=message):
        scenarios.get(str(write(tmp_path, GOOD + FAMILY.replace(*edit))))


def test_an_unreachable_ambient_band_is_an_error_not_a_silent_trip(tmp_path):
    text = GOOD.replace("t_amb_C = 30.0\ni_sol_W_m2 = 500.0\nrh_pct = 40.0",
                        'site = "golden"\nmonth = 7\nday = 13\nstart_hour = 14.0')
    sc = scenarios.get(str(write(tmp_path, text + "[family]\nday_window_d = 3\nt_start_C = [-30.0, -20.0]\n")))
    with pytest.raises(ValueError, match="no day in 200 draws"):
        sc.trip(0)


def test_the_held_out_families_load_and_are_not_paper_scenarios():
    assert len(scenarios.HELDOUT_FILES) == 6
    keys = set()
    for f in scenarios.HELDOUT_FILES:
        sc = scenarios.get(f)
        assert sc.family is not None and sc.key.startswith("HO_") and sc.key not in scenarios.SCENARIOS
        keys.add(sc.key)
    assert len(keys) == 6
    sites = {scenarios.get(f).weather.site for f in scenarios.HELDOUT_FILES}
    assert {"tampa", "chicago", "sterling", "san_francisco"} <= sites  # the bundled sites no paper scenario uses
