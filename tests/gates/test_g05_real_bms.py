"""G05 real BMS: the battery thermal core fitted on real BMW i3 logs predicts held-out trips'
pack temperature within 2.0 degC RMSE and >= 40 % below persistence (5 trip-grouped folds),
and within 2.5 degC when a whole season is held out; the plant's own battery parameters (R0 and its
activation energy from the fit to all trips, so in-sample for those two) are scored on the same
held-out trips against the same 2.0 degC."""

import pytest

from openev.validation import bmw

CLAIM = "BMS held out by trip: RMSE <= 2.0 degC and >= 40 % below persistence; by season <= 2.5 degC"
TOL_TRIP_K, MIN_GAIN, TOL_SEASON_K = 2.0, 0.40, 2.5


@pytest.fixture(scope="module")
def batch():
    return bmw.load_batch()


def test_grouped_by_trip(gate, batch, printed):
    df = bmw.battery_holdout(batch, bmw.grouped_splits(batch.trips))
    assert len(df) == bmw.N_FOLDS and sorted(sum((list(t) for _, t in bmw.grouped_splits(batch.trips).values()), [])) \
        == sorted(batch.trips)
    p = bmw.pooled(df)
    gain = 1 - p["rmse_two_state_K"] / p["rmse_persistence_K"]
    ok1 = gate("G05", "5 trip-grouped folds, pooled held-out pack RMSE", CLAIM,
               f"{p['rmse_two_state_K']:.2f} K (persistence {p['rmse_persistence_K']:.2f}, "
               f"relaxation {p['rmse_relaxation_K']:.2f})", f"<= {TOL_TRIP_K} K", p["rmse_two_state_K"] <= TOL_TRIP_K)
    ok2 = gate("G05", "reduction against persistence, same held-out trips", CLAIM,
               f"{100 * gain:.0f} %", f">= {100 * MIN_GAIN:.0f} %", gain >= MIN_GAIN)
    # the plant's own battery (its parameters, not refitted: what the experiments simulate) on the same trips
    ok3 = gate("G05", "the plant's own battery parameters (R0, E_a from the all-trip fit: in-sample for those two), "
               "pooled held-out pack RMSE", CLAIM,
               f"{p['rmse_plant_params_K']:.2f} K ({', '.join(f'{k} {v:g}' for k, v in bmw.plant_theta().items())})",
               f"<= {TOL_TRIP_K} K", p["rmse_plant_params_K"] <= TOL_TRIP_K)
    printed("bmw", "BmwTrips", len(batch.trips))
    printed("bmw", "BmwBatteryRmse", p["rmse_two_state_K"])
    printed("bmw", "BmwPersistenceRmse", p["rmse_persistence_K"])
    printed("bmw", "BmwPlantParamsRmse", p["rmse_plant_params_K"])
    assert ok1 and ok2 and ok3, df


def test_leave_one_season_out(gate, batch):
    df = bmw.battery_holdout(batch, bmw.season_splits(batch.trips))
    worst = df.loc[df.rmse_two_state_K.idxmax()]
    detail = "; ".join(f"{r.split}: {r.rmse_two_state_K:.2f}" for r in df.itertuples())
    ok = gate("G05", "leave-one-season-out held-out pack RMSE, worst season", CLAIM,
              f"{worst.rmse_two_state_K:.2f} K ({detail})", f"<= {TOL_SEASON_K} K",
              worst.rmse_two_state_K <= TOL_SEASON_K)
    assert ok, df
