"""``make verify``: every committed run re-run from scratch through the run engine, each difference reported."""

import pandas as pd

from openev import metrics
from openev.experiments import runner, verify
from openev.experiments.plan import Run


def test_fresh_reruns_match_the_committed_runs_and_an_edit_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "mine"))
    committed = runner.load("main")
    rb = committed[(committed.controller == "rule_based_tuned") & (committed.scenario == "A")].head(2)
    runs = [Run("main", r.scenario, r.controller, r.model, r.variant, int(r.seed)) for r in rb.itertuples()]
    table = verify.verify_all(runs, jobs=1, progress=False)
    assert len(table) == 2 and (table.worst_rel <= verify.TOLERANCE).all(), table  # the CSVs keep 10 digits
    assert not (tmp_path / "mine" / "runs").exists()  # nothing was taken from, or written to, the user's cache
    # the same comparison catches an edited committed value and names the KPI
    fresh = rb.assign(experiment="main")
    edited = fresh.copy()
    edited.loc[edited.index[0], "energy_kWh"] *= 1.2
    d = verify.differences(fresh, edited)
    assert d.metric.iloc[0] == "energy_kWh" and abs(d.worst_rel.iloc[0] - 1 / 6) < 1e-12
    assert d.worst_rel.iloc[1] == 0.0
    missing = verify.differences(fresh, edited.iloc[1:])
    assert missing.metric.iloc[0] == "no committed row"
    assert set(metrics.ALL_METRICS) <= set(pd.DataFrame(fresh).columns)
