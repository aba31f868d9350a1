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
