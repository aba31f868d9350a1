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


def test_two_node_zoh_is_the_plant_cabin():
    """The minute-step exact hold equals the plant's 1 s Euler cabin to well under the gate's tolerance."""
    p = PlantParams()
    d = ep.day(ep.load_outputs(), ep.ID_DAY).iloc[:181].reset_index(drop=True)
    zoh = ep.two_node(d, p.cabin)
    x = np.array([[0.8, 300.0, 300.0, d.t_zone_C.iloc[0] + 273.15, d.t_mrt_C.iloc[0] + 273.15, 420.0]])
    g = ep.ghi(d)
    for k in range(1, len(d)):
        dk = np.array([[0.0, d.t_amb_C.iloc[k] + 273.15, g[k], 0.0]])
        for _ in range(60):
            x = plant.step(x, np.zeros((1, 5)), dk, p, check=False)
    assert abs(x[0, 3] - 273.15 - zoh[-1]) < 0.02


def test_structural_bound_nests_the_reidentification():
    """The bound frees a superset of the re-identified parameters (and a sky loss that may be
    zero), so on the identification day it can only fit as well or better; the explicit solar
    input reproduces the plant's aperture x GHI exactly."""
    df = ep.load_outputs()
    cab = PlantParams().cabin
    d1, d2 = ep.day(df, ep.ID_DAY), ep.day(df, ep.VAL_DAY)
    np.testing.assert_array_equal(ep.two_node(d1, cab),
                                  ep.two_node(d1, cab, q_sol_W=cab.solar_aperture_m2 * ep.ghi(d1)))
    assert ep.two_node(d1, cab, q_sky_W=100.0)[-1] < ep.two_node(d1, cab)[-1]  # a loss cools
    reid = ep.rmse_day(d1, ep.reidentify(d1, cab)["cabin"])
    bound = ep.structural_bound(d1, d2, cab)
    assert bound["ghi"]["id_day"] <= reid + 1e-3
    assert set(bound["ghi"]["values"]) == set(ep.BOUND_FIELDS) | {"q_sky_W"}
    assert ep.SKY_LOSS_BOUNDS_W[0] <= bound["transmitted"]["values"]["q_sky_W"] <= ep.SKY_LOSS_BOUNDS_W[1]
