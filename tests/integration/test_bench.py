"""``make bench`` runs on the current plant: its synthetic inputs have the vocabulary's widths.

A smoke test with the shortest timing budget; the figures themselves are ``make bench``'s, never a test's."""

import numpy as np

from openev import bench


def test_the_plant_and_fmu_benchmarks_run_on_the_current_vocabulary():
    rows = bench.plant_step_throughput(batches=(4,), min_time_s=0.0) + bench.fmu_step_cost(n_steps=20, reps=1)
    assert {r["benchmark"] for r in rows} == {"plant step", "plant step + PMV", "FMU plant step (FMPy)",
                                              "Python plant step (episode)"}
    assert all(np.isfinite(r["seconds_per_call"]) and r["seconds_per_call"] > 0 for r in rows)
