import dataclasses

import numpy as np
import pandas as pd
import pytest

from openev import plant
from openev.params import PlantParams
from openev.validation import energyplus as ep


def test_committed_idf_is_the_generator_output():
    assert ep.IDF.read_text() == ep.idf_text(), "data/energyplus/cabin.idf is stale: run `make energyplus`"


def test_geometry_is_car_sized_and_outward():
    g = ep.geometry()
    assert {k for k, v in g.items() if v[0] == "Window"} == {"Windshield", "Window_East", "Window_West", "Window_Rear"}
    assert 2.0 < ep.glazing_area_m2() < 3.5
    for name, (_, out, verts, _) in g.items():
        assert np.dot(ep._normal(verts), out) > 0, name


def test_stored_outputs_cover_both_days():
    df = ep.load_outputs()
    for md in (ep.ID_DAY, ep.VAL_DAY):
        d = ep.day(df, md)
        assert len(d) == 1441 and d.t_zone_C.notna().all()
    with pytest.raises(ValueError, match="full day"):
        ep.day(df, (1, 1))


def test_minute_steps_are_the_plant_cabin():
    """The minute-step exponential integration equals the plant's 1 s Euler cabin, driven by the same
    exterior, to well under the gate's tolerance."""
    p = PlantParams()
    d = ep.day(ep.load_outputs(), ep.ID_DAY).iloc[:361].reset_index(drop=True)
    drv = ep.drivers(d)
    minute = ep.plant_cabin(d, p.cabin, drv)
    t0 = d.t_mrt_C.iloc[0] + 273.15
    x = np.array([[0.8, 300.0, 300.0, d.t_zone_C.iloc[0] + 273.15, t0, 420.0, t0, 0.005]])
    for k in range(1, len(d)):
        # the plant's air loses to ambient through its infiltration: the IDF's at the outdoor air's density
        cab = dataclasses.replace(p.cabin, m_inf_kg_s=drv["g_inf_W_K"][k] / p.cabin.cp_air_J_kgK)
        q = dataclasses.replace(p, cabin=cab)
        dk = np.array([[0.0, drv["t_amb_K"][k], 0.0, 0.0, drv["t_sky_K"][k], p.body.tau_glazing * drv["q_glaz_W"][k],
                        drv["q_body_W"][k], drv["wind_m_s"][k], 0.005, 101325.0]])  # parked, HVAC off: water is inert
        for _ in range(60):
            x = plant.step(x, np.zeros((1, 5)), dk, q, check=False)
    assert abs(x[0, 3] - 273.15 - minute[-1]) < 0.02


def test_reidentification_fits_better_and_stays_inside_its_bounds(energyplus_comparison):
    r = energyplus_comparison  # ep.compare(): reidentify on the first day (shared with G06)
    cab = PlantParams().cabin
    d1, drv = r["days"][0], r["drivers"][0]
    reid = r["reid"]
    assert ep.rmse_day(d1, reid["cabin"], drv) <= ep.rmse_day(d1, cab, drv)
    assert set(reid["values"]) == set(ep.REID_FIELDS)
    assert all(reid["lower"][k] <= v <= reid["upper"][k] for k, v in reid["values"].items())
    # the drivers come from the weather alone and the sun is on the car only by day
    night = drv["sun_altitude_deg"] < -5
    assert (drv["q_glaz_W"][night] == 0).all() and (drv["q_body_W"][night] == 0).all()
    assert (drv["t_sky_K"] < drv["t_amb_K"]).mean() > 0.9


# --------------------------------------------------------------------------- any car, site and heading
def test_heading_turns_the_energyplus_car_as_it_turns_the_plants(tmp_path):
    """Facing east, EnergyPlus's transmitted sun follows the plant's exterior for an east-facing car,
    not for a west-facing one: the two codes turn the car the same way."""
    check = ep.CrossCheck(heading_deg=90.0)
    assert check.north_axis_deg() == 270.0 and ep.CrossCheck().north_axis_deg() == 0.0
    d = ep.day(ep.run(out_csv=tmp_path / "east.csv", check=check), ep.ID_DAY)
    e = d.q_transmitted_W.to_numpy()[1:]
    rmse = {h: float(np.sqrt(np.mean((check.body.tau_glazing * ep.drivers(d, ep.CrossCheck(heading_deg=h))["q_glaz_W"][1:]
                                      - e) ** 2))) for h in (90.0, 270.0)}
    assert rmse[90.0] < 0.35 * rmse[270.0], rmse
    assert rmse[90.0] < 0.03 * e.max(), rmse  # 2 % of the peak (south-facing, the project's own: 3 %)


def test_a_users_own_idf_and_epw_run_without_edits(tmp_path):
    """A user's IDF without the comparison's output variables or output control runs on another site's EPW:
    the cross-check adds what it reads, and the site is the weather file's."""
    check = ep.CrossCheck(site="tampa", heading_deg=45.0)
    text = ep.idf_text(check)
    assert "27.97" in text and "Tampa" in text  # the EPW header's site, not Golden's
    assert ep.IDF.read_text() != text
    user = "\n".join(chunk for chunk in text.split("\n\n")
                     if not chunk.lstrip().startswith(("Output:Variable", "OutputControl:Files")))
    (tmp_path / "mine.idf").write_text(user)
    df = ep.run(out_csv=tmp_path / "out.csv", idf=tmp_path / "mine.idf", check=check)
    d = ep.day(df, check.id_day)
    assert set(ep.SITE_OUTPUTS.values()) | set(ep.ZONE_OUTPUTS.values()) <= set(df.columns)
    assert d.t_zone_C.max() > d.t_amb_C.max()  # a parked car in a Florida July
    rmse = ep.rmse_day(d, PlantParams().cabin, ep.drivers(d, check), check.body)
    assert np.isfinite(rmse)


def test_the_body_given_is_the_body_energyplus_and_the_plant_see():
    bp = dataclasses.replace(ep.BODY, length_m=2.4, alpha_body=0.8, emissivity=0.85, tau_glazing=0.3)
    text = ep.idf_text(ep.CrossCheck(body=bp))
    steel = text[text.index("Material,\n    Steel sheet"):].split(";")[0].split(",\n")
    assert [f.strip() for f in steel[-3:]] == ["0.85", "0.8", "0.8"]
    assert f"{ep.simple_glazing_shgc(0.3):.3f}" in text and ep.glazing_area_m2(bp) > ep.glazing_area_m2()
    assert abs(ep.simple_glazing_transmittance(ep.simple_glazing_shgc(0.3)) - 0.3) < 1e-12
    assert abs(ep.simple_glazing_shgc(ep.BODY.tau_glazing) - 0.55) < 1e-3  # the project's glass: SHGC 0.55
    with pytest.raises(ValueError, match="simple-glazing"):
        ep.simple_glazing_shgc(0.8)


def test_bad_cross_checks_and_outputs_are_named(tmp_path):
    no_csv = ep.idf_text().replace("OutputControl:Files,\n    Yes,", "OutputControl:Files,\n    No,")
    (tmp_path / "nocsv.idf").write_text(no_csv)
    with pytest.raises(ValueError, match="nocsv.idf: OutputControl:Files has 'Output CSV' off"):
        ep.run(out_csv=tmp_path / "x.csv", idf=tmp_path / "nocsv.idf")
    with pytest.raises(ValueError, match="heading_deg"):
        ep.CrossCheck(heading_deg=float("nan"))
    with pytest.raises(ValueError, match="id_day"):
        ep.CrossCheck(id_day=(8, 1))
    with pytest.raises(ValueError, match="needs an EPW"):
        ep.CrossCheck(site="package:pvlib/data/723170TYA.CSV").epw()
    raw = pd.DataFrame({"Date/Time": [" 07/18  00:01:00"], "Environment:Site Wind Speed [m/s](TimeStep)": [1.0]})
    with pytest.raises(ValueError, match="mine.csv: the time-step output 'Site Outdoor Air Drybulb Temperature' is missing; "
                                         "add 'Output:Variable, \\*, Site Outdoor Air Drybulb Temperature, Timestep;'"):
        ep.extract(raw, "mine.csv")


def test_infiltration_at_the_outdoor_air_density_energyplus_uses():
    assert abs(ep.outdoor_air_density_kg_m3(101325.0, 20.0, 0.0) - 1.2043) < 1e-3
    d = ep.day(ep.load_outputs(), ep.ID_DAY)
    g = ep.infiltration_W_K(PlantParams().cabin, d)
    assert 0.8 < g.mean() / (PlantParams().cabin.m_inf_kg_s * PlantParams().cabin.cp_air_J_kgK) < 0.9  # ~0.96 kg/m3 at 1.8 km


def test_crosscheck_command_writes_its_comparison(tmp_path, capsys):
    import json

    from openev import cli

    rc = cli.main(["crosscheck", "--site", "tampa", "--heading", "90", "--body", '{"alpha_body": 0.4}', "--no-refit",
                   "--out", str(tmp_path)])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    c = pd.read_csv(tmp_path / "comparison.csv")
    assert len(c) == 2 * 1441 and (tmp_path / "crosscheck.png").stat().st_size > 1000
    rmse = np.sqrt(np.mean((c.t_plant_as_is_C - c.t_energyplus_C)[c.month.ne(0)].iloc[:1441].iloc[1:] ** 2))
    assert abs(rmse - s["as_is"]["id_day"]["rmse_K"]) < 1e-3
    assert "RMSE" in capsys.readouterr().out
    assert cli.main(["crosscheck", "--body", '{"wheels": 4}', "--out", str(tmp_path)]) == 1
    assert "not BodyParams fields" in capsys.readouterr().err


def test_energyplus_glass_is_the_plants_glass_and_absorbs_half_the_sun():
    """EnergyPlus's equivalent layer of the IDF's simple glazing: its transmittance is the plant's
    tau_glazing (to its rounding) and the correlation's; it absorbs about half the sun it receives,
    which the plant's envelope does not yet take up (issue 39 item 1)."""
    o = ep.glazing_optics()
    assert abs(o["tau"] - ep.simple_glazing_transmittance(0.55)) < 1e-4
    assert abs(o["tau"] - ep.BODY.tau_glazing) < 1e-3
    assert 0.45 < o["alpha"] < 0.55 and o["emissivity"] == 0.84
