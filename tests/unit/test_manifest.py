import csv

import pytest

from openev import manifest


def _write_manifest(tmp_path, target, sha):
    m = tmp_path / "MANIFEST.csv"
    with open(m, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=manifest.COLUMNS)
        w.writeheader()
        w.writerow(dict(name="x/file", location=str(target), source="unit test", licence="-",
                        sha256=sha, obtain="regenerate it with the unit test", description="-"))
    return m


def test_verified_path_accepts_matching_file(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("t,v\n0,1\n")
    m = _write_manifest(tmp_path, f, manifest.sha256(f))
    assert manifest.verified_path("x/file", m) == f


def test_corrupted_file_names_file_and_both_hashes(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("t,v\n0,1\n")
    good = manifest.sha256(f)
    m = _write_manifest(tmp_path, f, good)
    f.write_text("t,v\n0,2\n")  # corrupt one byte
    with pytest.raises(manifest.DataIntegrityError) as err:
        manifest.verified_path("x/file", m)
    msg = str(err.value)
    assert str(f) in msg and good in msg and manifest.sha256(f) in msg
    assert "regenerate it with the unit test" in msg


def test_missing_file_says_how_to_obtain(tmp_path):
    f = tmp_path / "gone.csv"
    m = _write_manifest(tmp_path, f, "0" * 64)
    with pytest.raises(manifest.DataIntegrityError, match="missing.*How to obtain it: regenerate"):
        manifest.verified_path("x/file", m)


def test_external_location_follows_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENEV_EXTERNAL_DATA", str(tmp_path))
    assert manifest.resolve("external:cycles/sc03.csv") == tmp_path / "cycles" / "sc03.csv"


def test_unknown_name_is_a_key_error():
    with pytest.raises(KeyError, match="not in"):
        manifest.entry("cycle/nedc")


def test_real_manifest_is_complete():
    e = manifest.entries()
    assert {"cycle/udds", "cycle/us06", "cycle/hwfet", "cycle/sc03", "weather/golden", "bmw_i3/Overview"} <= set(e)
    assert sum(n.startswith("bmw_i3/Trip") for n in e) == 70
    for entry in e.values():
        assert len(entry.sha256) == 64 and entry.source and entry.licence and entry.obtain
