"""The README carries no hand-written measured numbers (issue 26: they live in results/, generated)."""

import re

from openev import paths

MEASURED = re.compile(r"\d[\d.,]*\s*(%|K\b|°C|degC|kWh|Wh/km|ppm|ms\b|µs|min\b|minutes?\b|hours?\b|h\b|seconds?\b|s\b|"
                      r"GB/s|GFLOP|x\b|×)", re.IGNORECASE)
SPELLED = re.compile(r"\b(a few|several|one|two|three|four|five|ten|fifteen|twenty|thirty|forty|fifty|sixty)\s+"
                     r"(minutes?|hours?|seconds?)\b", re.IGNORECASE)


def test_readme_has_no_measured_numbers():
    text = (paths.ROOT / "README.md").read_text(encoding="utf-8")
    hits = [m.group(0) for m in MEASURED.finditer(text)] + [m.group(0) for m in SPELLED.finditer(text)]
    assert not hits, f"measured numbers written by hand in README.md: {hits} (cite results/ instead)"


def test_readme_points_to_the_measured_durations():
    """How long the long targets take is read from the record they write (openev.durations), not typed."""
    text = (paths.ROOT / "README.md").read_text(encoding="utf-8")
    assert "results/durations.csv" in text
    assert MEASURED.search("make reproduce takes about 18 minutes") and SPELLED.search("it takes a few minutes")


def test_readme_stays_short():
    words = len((paths.ROOT / "README.md").read_text(encoding="utf-8").split())
    assert words <= 900, f"README.md has {words} words; the details belong in docs/"
