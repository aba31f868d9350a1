import dataclasses

import pytest

from openev import params


def test_defaults_are_within_bounds_and_documented():
    t = params.table()
    assert len(t) > 50
    assert (t.value >= t.lower).all() and (t.value <= t.upper).all()
    assert t.unit.str.len().gt(0).all() and t.source.str.len().gt(0).all()
    assert t.description.str.len().gt(10).all()


def test_out_of_bounds_value_names_the_field():
    with pytest.raises(params.ParameterError, match=r"CabinParams\.h_ae_W_K = 1000"):
        params.CabinParams(h_ae_W_K=1000.0)


def test_replace_revalidates():
    b = params.BatteryParams()
    with pytest.raises(params.ParameterError, match="r0_ref_ohm"):
        dataclasses.replace(b, r0_ref_ohm=-1.0)


def test_nan_is_refused():
    with pytest.raises(params.ParameterError, match="finite"):
        params.HeatPumpParams(p_comp_max_W=float("nan"))


def test_sets_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.VehicleParams().mass_kg = 1.0


def test_perturb_scales_one_field():
    p = params.PlantParams()
    q = params.perturb(p, "cabin.h_ae_W_K", 1.2)
    assert params.get(q, "cabin.h_ae_W_K") == pytest.approx(1.2 * params.get(p, "cabin.h_ae_W_K"))
    assert q.battery == p.battery
    with pytest.raises(KeyError, match="unknown parameter"):
        params.perturb(p, "cabin.nothing", 1.2)


def test_every_source_is_cited_in_refs_bib():
    from openev import paths

    bib = (paths.PAPER / "refs.bib").read_text()
    keys = set(params.table().source) - {"assumed", "reduced"}
    missing = [k for k in keys if "{" + k + "," not in bib]
    assert not missing, f"sources without a refs.bib entry: {missing}"
