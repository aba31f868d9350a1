"""Gate bookkeeping: every gate check records what it measured against its threshold.

At the end of the session the records are printed one line per gate and merged into
``results/gates.csv`` (rows of gates that did not run are kept), from which the paper's
gate statement is generated.
"""

from __future__ import annotations

import csv

import pytest

from openev import paths

GATE_FILE = paths.RESULTS / "gates.csv"
FIELDS = ["gate", "check", "claim", "measured", "threshold", "passed"]
_records: list[dict] = []


@pytest.fixture
def gate():
    """``gate(id, check, claim, measured, threshold, passed)`` records one check."""

    def record(gid: str, check: str, claim: str, measured: str, threshold: str, passed: bool) -> bool:
        _records.append({"gate": gid, "check": check, "claim": claim, "measured": measured,
                         "threshold": threshold, "passed": bool(passed)})
        return bool(passed)

    return record


def pytest_collection_modifyitems(items):
    for item in items:
        if "tests/gates/" in str(item.fspath):
            item.add_marker(pytest.mark.gate)


def pytest_terminal_summary(terminalreporter):
    if not _records:
        return
    tr = terminalreporter
    tr.section("gates")
    by_gate: dict[str, list[dict]] = {}
    for r in _records:
        by_gate.setdefault(r["gate"], []).append(r)
    for gid in sorted(by_gate):
        rs = by_gate[gid]
        status = "PASS" if all(r["passed"] for r in rs) else "FAIL"
        tr.write_line(f"{gid} {status}  {rs[0]['claim']}")
        for r in rs:
            tr.write_line(f"      {'ok ' if r['passed'] else 'BAD'} {r['check']}: {r['measured']} (threshold {r['threshold']})")


def pytest_sessionfinish(session):
    if not _records:
        return
    old = []
    if GATE_FILE.is_file():
        with open(GATE_FILE, newline="") as fh:
            old = list(csv.DictReader(fh))
    ran = {r["gate"] for r in _records}
    rows = [r for r in old if r["gate"] not in ran] + _records
    rows.sort(key=lambda r: (r["gate"], r["check"]))
    GATE_FILE.parent.mkdir(parents=True, exist_ok=True)
    with open(GATE_FILE, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
