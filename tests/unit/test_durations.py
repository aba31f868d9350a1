"""The long targets' measured durations (openev.durations): what the README points to instead of typed numbers."""

import pytest

from openev import durations


def test_a_target_records_its_wall_time_cold_or_warm(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENEV_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(durations, "RECORD", tmp_path / "durations.csv")
    durations.start("reproduce")
    t0 = durations.json.loads(durations._stamp("reproduce").read_text())["t0"]
    row = durations.stop("reproduce", now=t0 + 90.0)
    assert row["minutes"] == "1.5" and row["cold"] == "True" and int(row["cores"]) >= 1 and row["cpu"]
    (tmp_path / "cache" / "runs").mkdir(parents=True)
    (tmp_path / "cache" / "runs" / "x.json").write_text("{}")
    durations.start("reproduce")  # a warm run replaces the row; another target's stays
    durations.start("design")
    durations.stop("design")
    durations.stop("reproduce")
    rows = {r["target"]: r for r in durations.read()}
    assert set(rows) == {"design", "reproduce"} and rows["reproduce"]["cold"] == "False"
    with pytest.raises(FileNotFoundError, match="no start noted"):
        durations.stop("design")
    assert durations.main(["nonsense"]) == 2
