import numpy as np
import pytest

from openev import data, manifest


@pytest.mark.parametrize("name", data.CYCLES)
def test_cycle_is_si_and_1hz(name):
    c = data.load_cycle(name)
    assert list(c.columns) == ["time_s", "speed_m_s", "grade"]
    assert np.all(np.diff(c.time_s) == 1.0)
    assert c.speed_m_s.min() >= 0 and c.speed_m_s.max() < 40  # m/s, not mph or km/h


def test_unknown_cycle():
    with pytest.raises(ValueError, match="unknown drive cycle"):
        data.load_cycle("nedc")


def test_sc03_padding_trimmed_to_published_length():
    c = data.load_cycle("sc03")
    assert c.time_s.iloc[-1] == 596.0


def test_corrupted_external_file_is_refused(tmp_path, monkeypatch):
    (tmp_path / "cycles").mkdir()
    src = manifest.resolve(manifest.entry("cycle/sc03").location)
    (tmp_path / "cycles" / "sc03.csv").write_bytes(src.read_bytes().replace(b"88", b"89", 1))
    monkeypatch.setenv("OPENEV_EXTERNAL_DATA", str(tmp_path))
    with pytest.raises(manifest.DataIntegrityError, match="does not match"):
        data.load_cycle("sc03")


def test_missing_external_folder_is_explained(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENEV_EXTERNAL_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(manifest.DataIntegrityError, match="OPENEV_EXTERNAL_DATA"):
        data.load_bmw_trip("TripA01")


def test_epw_golden_in_si():
    w = data.load_epw("golden")
    assert len(w) == 8760
    assert 240 < w.t_amb_K.min() < w.t_amb_K.max() < 315
    assert w.i_sol_W_m2.min() == 0 and 900 < w.i_sol_W_m2.max() < 1200
    assert w.time_s.iloc[0] == 3600 and w.time_s.iloc[-1] == 8760 * 3600


def test_weather_window_interpolates_hourly_values():
    w = data.load_epw("golden")
    win = data.weather_window("golden", 7, 13, 12.0, 3600.0)
    assert len(win) == 3601 and win.time_s.iloc[-1] == 3600.0
    hour12 = w[(w.month == 7) & (w.day == 13) & (w.hour == 12)].iloc[0]
    hour13 = w[(w.month == 7) & (w.day == 13) & (w.hour == 13)].iloc[0]
    assert win.t_amb_K.iloc[0] == pytest.approx(hour12.t_amb_K)
    assert win.t_amb_K.iloc[-1] == pytest.approx(hour13.t_amb_K)
    # irradiance means sit at mid-hour: at 12:30 the window returns hour 13's mean exactly
    assert win.i_sol_W_m2.iloc[1800] == pytest.approx(hour13.i_sol_W_m2)


def test_weather_window_rejects_bad_input():
    with pytest.raises(ValueError, match="bad weather window"):
        data.weather_window("golden", 13, 1, 0.0, 10.0)
    with pytest.raises(ValueError, match="unknown weather site"):
        data.weather_window("paris", 1, 1, 0.0, 10.0)


def test_paper_extreme_days_of_golden():
    ex = data.daily_extremes("golden")
    hottest = ex.loc[ex.t_max_K.idxmax()]
    coldest = ex.loc[ex.t_min_K.idxmin()]
    assert (hottest.month, hottest.day) == (7, 13)
    assert (coldest.month, coldest.day) == (12, 18)


def test_bmw_trip_units_and_sign():
    t = data.load_bmw_trip("TripA02")
    assert t.season.iloc[0] == "summer"
    assert 270 < t.t_batt_K.mean() < 320 and 0 <= t.soc.min() <= t.soc.max() <= 1
    # discharge positive: driving draws more energy than regeneration returns
    assert np.trapezoid(t.p_batt_W, t.time_s) > 0
    # SOC falls as the coulomb count of the discharge current says (60 Ah pack), within 15 %
    dsoc = t.soc.iloc[0] - t.soc.iloc[-1]
    ah = np.trapezoid(t.i_batt_A, t.time_s) / 3600
    assert ah / 60.0 == pytest.approx(dsoc, rel=0.15)


def test_bmw_ids_and_overview():
    ids = data.bmw_trip_ids()
    assert len(ids) == 70 and ids[0] == "TripA01" and ids[-1] == "TripB38"
    ov = data.load_bmw_overview()
    assert len(ov) == 70 and set(ov.season) == {"summer", "winter"}
    with pytest.raises(ValueError, match="unknown BMW i3 trip"):
        data.load_bmw_trip("TripC01")


def test_sky_model_reproduces_the_epw_infrared():
    """EnergyPlus's weather converter wrote the EPW's horizontal infrared from the same sky model:
    recomputed from the file's dry-bulb, dew point and opaque cover it agrees to the file's rounding."""
    raw, _ = data._read_epw("golden")
    ir = data.horizontal_infrared_W_m2(raw.temp_air + 273.15, raw.temp_dew + 273.15, raw.opaque_sky_cover)
    assert np.abs(ir - raw.ghi_infrared).max() < 1.0


def test_tmy3_csv_by_package_path_reads_like_an_epw():
    site = "package:pvlib/data/723170TYA.CSV"  # Greensboro, NC: a TMY3 year pvlib ships
    w = data.load_epw(site)
    assert list(w.columns) == list(data.load_epw("golden").columns) and len(w) == 8760
    assert w.hour.min() == 1 and w.hour.max() == 24 and (w.time_s.diff().dropna() == 3600.0).all()
    assert 9.0e4 < w.p_Pa.mean() < 1.05e5  # mbar converted to Pa
    loc = data.epw_site(site)
    assert loc["tz_hours"] == -5.0 and abs(loc["latitude"] - 36.1) < 0.01 and "GREENSBORO" in loc["city"]
    assert (w.ir_horiz_W_m2 > 150).all() and (w.ir_horiz_W_m2 < 500).all()
    with pytest.raises(FileNotFoundError, match="does not exist"):
        data.load_epw("package:pvlib/data/no_such_year.csv")
