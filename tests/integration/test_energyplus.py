import dataclasses

import numpy as np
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
    # the plant's air loses to ambient through its infiltration: scale it to the IDF's at the site's density
    cab = dataclasses.replace(p.cabin, m_inf_kg_s=ep.infiltration_W_K(p.cabin) / p.cabin.cp_air_J_kgK)
    q = dataclasses.replace(p, cabin=cab)
    for k in range(1, len(d)):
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
