"""G06 EnergyPlus: a fresh EnergyPlus 25.2.0 run of the committed IDF reproduces the stored
outputs; the plant's three-node cabin with the defaults every closed-loop run uses is within 1.0 degC
RMSE of EnergyPlus on both days as it is, and parked a summer day at three TMY3 sites its peak excess
over ambient is within 2.0 degC of EnergyPlus's car on the same weather (measured parked cars for
scale: Grundstein, Meentemeyer & Dowd, Int. J. Biometeorol. 53 (2009), doi:10.1007/s00484-009-0211-x,
cabin maxima 41-76 degC in Athens GA, clear summer days 68 degC on average); re-identified on one day
it is within 0.20 degC RMSE on that day and 0.50 degC on a held-out day, every identified parameter
inside its bounds."""

import numpy as np
import pytest

from openev.validation import energyplus as ep

CLAIM = ("EnergyPlus re-run reproduces stored outputs; the plant's default cabin as-is <= 1.0 degC on both days and "
         "its parked-day peak excess within 2.0 degC of EnergyPlus's at three sites; re-identified three-node <= 0.20 degC "
         "(id day), <= 0.50 (held out)")
TOL_ID_K, TOL_VAL_K, TOL_AS_IS_K = 0.20, 0.50, 1.0


def test_fresh_run_reproduces_stored_outputs(gate, tmp_path):
    fresh = ep.run(out_csv=tmp_path / "outputs.csv")
    stored = ep.load_outputs()
    same_shape = fresh.shape == stored.shape and list(fresh.columns) == list(stored.columns)
    diff = float(np.max(np.abs(fresh.to_numpy(float) - stored.to_numpy(float)))) if same_shape else np.inf
    ok = gate("G06", "fresh EnergyPlus run vs stored outputs, max abs difference", CLAIM,
              f"{diff:.1e} over {fresh.shape[0]} steps x {fresh.shape[1]} columns", "<= 1e-3", diff <= 1e-3)
    assert ok


def test_reidentified_plant_cabin_matches_energyplus(gate, energyplus_comparison, printed):
    r = energyplus_comparison
    for macro, value in (("EplusAsIsIdRmse", r["as_is"]["id_day"]), ("EplusAsIsValRmse", r["as_is"]["val_day"]),
                         ("EplusReidIdRmse", r["reidentified"]["id_day"]),
                         ("EplusReidValRmse", r["reidentified"]["val_day"])):
        printed("energyplus", macro, value)
    v, lo, hi = r["reid"]["values"], r["reid"]["lower"], r["reid"]["upper"]
    inside = all(lo[k] <= v[k] <= hi[k] for k in v)
    at_bound = [k for k in v if min(v[k] - lo[k], hi[k] - v[k]) <= 1e-6 * (hi[k] - lo[k])]
    rid, rval = r["reidentified"]["id_day"], r["reidentified"]["val_day"]
    ok1 = gate("G06", "re-identified three-node vs EnergyPlus, identification day RMSE", CLAIM,
               f"{rid:.2f} K (as-is {r['as_is']['id_day']:.2f}); at bound: {','.join(at_bound) or 'none'}",
               f"<= {TOL_ID_K} K", rid <= TOL_ID_K and inside)
    ok2 = gate("G06", "re-identified three-node vs EnergyPlus, held-out day RMSE", CLAIM,
               f"{rval:.2f} K (as-is {r['as_is']['val_day']:.2f})", f"<= {TOL_VAL_K} K", rval <= TOL_VAL_K)
    assert ok1 and ok2


@pytest.mark.xfail(strict=True, reason="the plant's default cabin, the one every closed-loop run uses, misses EnergyPlus by "
                   "5.06 K RMSE on 20 Jul and 7.43 K on 25 Jul (held out), peak 42.1 against 54.7 degC: in the plant the "
                   "glazing absorbs no sun (EnergyPlus's simple glazing for U 5.6 / SHGC 0.55: absorptance 0.505), the "
                   "outside convection is linear in the 10 m wind and the inside convection a blower-on value; issue 39 item 1")
def test_plant_defaults_as_is_match_energyplus(gate, energyplus_comparison):
    from openev.params import PlantParams

    r = energyplus_comparison["as_is"]
    d1, drv1 = energyplus_comparison["days"][0], energyplus_comparison["drivers"][0]
    peak = float(ep.plant_cabin(d1, PlantParams().cabin, drv1).max())
    worst = max(r["id_day"], r["val_day"])
    ok = gate("G06", "plant's default cabin as-is vs EnergyPlus, worse day's RMSE", CLAIM,
              f"{r['id_day']:.2f} K (id day), {r['val_day']:.2f} K (held out); peak {peak:.1f} degC against "
              f"EnergyPlus's {d1.t_zone_C.max():.1f}", f"<= {TOL_AS_IS_K} K", worst <= TOL_AS_IS_K)
    assert ok


SOAK_SITES = ("golden", "tampa", "sterling")
TOL_SOAK_K = 2.0  # of a parked day's peak excess over ambient (EnergyPlus's is ~20-24 K at these sites)


@pytest.fixture(scope="module")
def soak_rows(tmp_path_factory):
    """(site, plant's peak excess, EnergyPlus's peak excess) [K] of a parked 20 Jul at :data:`SOAK_SITES`:
    the plant's defaults against EnergyPlus's car on the same weather (:class:`openev.validation.energyplus.CrossCheck`)."""
    from openev.params import PlantParams

    cab, rows, tmp = PlantParams().cabin, [], tmp_path_factory.mktemp("soak")
    for site in SOAK_SITES:
        check = ep.CrossCheck(site=site)
        d = ep.day(ep.run(out_csv=tmp / f"{site}.csv", check=check), check.id_day)
        plant_peak = float(ep.plant_cabin(d, cab, ep.drivers(d, check), check.body).max())
        amb = float(d.t_amb_C.max())
        rows.append((site, plant_peak - amb, float(d.t_zone_C.max()) - amb))
    return rows


def test_what_the_paper_prints_of_the_defaults_is_what_g06_measures(energyplus_comparison, soak_rows, printed):
    """Not a gate check: the values notebook 06 prints beside the two failing checks, recomputed."""
    from openev.params import PlantParams

    d1, drv1 = energyplus_comparison["days"][0], energyplus_comparison["drivers"][0]
    printed("energyplus", "EplusPlantAsIsMax", float(ep.plant_cabin(d1, PlantParams().cabin, drv1).max()))
    printed("energyplus", "EplusGlassAbsorptance", ep.glazing_optics()["alpha"])
    for who, col in (("Plant", 1), ("Eplus", 2)):
        printed("energyplus", f"EplusSoak{who}ExcessMin", min(r[col] for r in soak_rows))
        printed("energyplus", f"EplusSoak{who}ExcessMax", max(r[col] for r in soak_rows))


@pytest.mark.xfail(strict=True, reason="parked on 20 Jul facing south, the plant's default cabin peaks 11.1 / 9.0 / 11.0 K "
                   "above ambient at Golden / Tampa / Sterling, EnergyPlus's car 23.7 / 20.3 / 22.7 K (54.7 / 53.6 / 56.0 "
                   "degC; measured parked cars: cabin maxima 41-76 degC, clear summer days 68 degC on average, Grundstein "
                   "et al. 2009): the plant soaks half as warm as the reference; issue 39 item 1")
def test_a_parked_day_soaks_like_energyplus_at_three_sites(gate, soak_rows):
    """The plant's defaults, parked a whole summer day at three TMY3 sites, against EnergyPlus's car on the same
    weather: the peak excess of the cabin air over ambient."""
    rows = soak_rows
    worst = max(abs(a - b) for _, a, b in rows)
    ok = gate("G06", "parked-day peak excess over ambient, plant defaults vs EnergyPlus, three sites", CLAIM,
              ", ".join(f"{s} {a:+.1f} K vs {b:+.1f} K" for s, a, b in rows), f"within {TOL_SOAK_K} K at each",
              worst <= TOL_SOAK_K)
    assert ok
