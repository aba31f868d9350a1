"""G01 data: every input matches its MANIFEST sha256; the EPA cycles match their published
duration, distance and top speed (within 0.5 %)."""

import pytest

from openev import data, manifest

CLAIM = "every input matches MANIFEST sha256; EPA cycles match published duration, distance, top speed"

# Published schedule figures (US EPA dynamometer drive schedules; 1 mi = 1.609344 km).
PUBLISHED = {
    "udds": {"duration_s": 1369.0, "distance_km": 11.99, "top_speed_kmh": 91.25},   # 7.45 mi, 56.7 mph
    "us06": {"duration_s": 600.0, "distance_km": 12.89, "top_speed_kmh": 129.2},    # 8.01 mi, 80.3 mph
    "hwfet": {"duration_s": 765.0, "distance_km": 16.51, "top_speed_kmh": 96.4},    # 10.26 mi, 59.9 mph
    "sc03": {"duration_s": 596.0, "distance_km": 5.76, "top_speed_kmh": 88.2},      # 3.58 mi, 54.8 mph
}
TOL = 0.005


def test_every_input_matches_manifest(gate):
    entries = manifest.entries()
    bad = []
    for name in entries:
        try:
            manifest.verified_path(name)
        except manifest.DataIntegrityError as exc:
            bad.append(f"{name}: {exc}")
    ok = gate("G01", "sha256 of every input", CLAIM, f"{len(entries) - len(bad)}/{len(entries)} match",
              "all", not bad)
    assert ok, "\n".join(bad)


@pytest.mark.parametrize("cycle", sorted(PUBLISHED))
def test_cycle_matches_published_figures(gate, cycle):
    got = data.cycle_summary(data.load_cycle(cycle))
    pub = PUBLISHED[cycle]
    rel = {k: abs(got[k] - v) / v for k, v in pub.items()}
    worst = max(rel, key=rel.get)
    measured = (f"{got['duration_s']:.0f} s, {got['distance_km']:.3f} km, {got['top_speed_kmh']:.1f} km/h "
                f"(worst {worst} {100 * rel[worst]:.2f} %)")
    ok = gate("G01", f"{cycle} vs published", CLAIM, measured, f"<= {100 * TOL:.1f} %", rel[worst] <= TOL)
    assert ok, f"{cycle}: {got} vs published {pub}"
