"""G06 EnergyPlus: a fresh EnergyPlus 25.2.0 run of the committed IDF reproduces the stored
outputs; the plant's three-node cabin re-identified on one day is within 0.20 degC RMSE of EnergyPlus on
that day and 0.50 degC on a held-out day, every identified parameter inside its bounds."""

import numpy as np

from openev.validation import energyplus as ep

CLAIM = "EnergyPlus re-run reproduces stored outputs; re-identified three-node <= 0.20 degC (id day), <= 0.50 (held out)"
TOL_ID_K, TOL_VAL_K = 0.20, 0.50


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
