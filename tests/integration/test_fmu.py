import xml.etree.ElementTree as ET

import numpy as np
import pytest

from openev import control, episode, fmu, scenarios, vocabulary
from openev.fmu import build
from openev.params import PlantParams

P = PlantParams()


def test_variable_table_speaks_the_plants_vocabulary():
    vs = fmu.variables(P)
    names = [v.name for v in vs]
    assert len(names) == len(set(names))
    for group, causality in ((vocabulary.INPUTS, "input"), (vocabulary.DISTURBANCES, "input"), (vocabulary.STATES, "output")):
        for n in group:
            assert next(v for v in vs if v.name == n).causality == causality
    assert all(v.unit for v in vs)
    assert build.guid(vs) == build.guid(fmu.variables(P))
    other = fmu.variables(PlantParams(cabin=__import__("dataclasses").replace(P.cabin, m_inf_kg_s=0.01)))
    assert build.guid(other) != build.guid(vs)  # the GUID follows the table (defaults included)


def test_model_description_is_generated_from_the_table():
    vs = fmu.variables(P)
    root = ET.fromstring(build.model_description(vs))
    assert root.get("guid") == build.guid(vs) and root.get("fmiVersion") == "2.0"
    sv = root.find("ModelVariables").findall("ScalarVariable")
    assert [s.get("name") for s in sv] == [v.name for v in vs]
    assert [int(s.get("valueReference")) for s in sv] == list(range(len(vs)))
    assert {s.find("Real").get("unit") for s in sv} <= {u.get("name") for u in root.find("UnitDefinitions")}
    # one unit convention (FMI's), each unit with its SI base units
    for unit in root.find("UnitDefinitions"):
        assert unit.get("name") not in ("-", "m^2", "m^3")
        # every unit with integer SI exponents has its BaseUnit (the natural-convection coefficient's K^(-4/3) has none)
        assert (unit.find("BaseUnit") is not None) == (build.BASE_UNITS[unit.get("name")] is not None)
    w = next(u for u in root.find("UnitDefinitions") if u.get("name") == "W").find("BaseUnit")
    assert (w.get("kg"), w.get("m"), w.get("s")) == ("1", "2", "-3")
    h = build.header(vs)
    assert f"#define N_VARS {len(vs)}" in h and "#define VR_U_COMP" in h


def test_fmu_plant_matches_the_episode_interface_and_refuses_misuse(tmp_path):
    with pytest.raises(FileNotFoundError, match="make fmu"):
        fmu.FMUPlant(P, fmu=tmp_path / "missing.fmu")
    f = fmu.FMUPlant(P)
    try:
        with pytest.raises(RuntimeError, match="reset"):
            f.advance(np.zeros(5), np.array([[0, 300, 0, 1, 290, 0, 0, 3, 0.01, 101325.0]]))
        sc = scenarios.get("C")
        x0 = f.reset(sc.initial_state(0))
        np.testing.assert_allclose(x0, sc.initial_state(0))
        with pytest.raises(ValueError, match="outside"):
            f.advance(np.full(5, 2.0), np.array([[0, 300, 0, 1, 290, 0, 0, 3, 0.01, 101325.0]]))
        frame, k = episode.run_episode(sc, control.ConstantController([0.5, 0.5, 0.3, 0.3, 0.1]), 0, plant_model=f)
        assert np.isfinite(frame[list(vocabulary.STATES)].to_numpy()).all()
        again, k2 = episode.run_episode(sc, control.ConstantController([0.5, 0.5, 0.3, 0.3, 0.1]), 0, plant_model=f)
        assert k == k2  # reset really resets
    finally:
        f.close()
