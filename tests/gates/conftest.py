"""Gate bookkeeping: every gate check records what it measured against its threshold.

At the end of the session the records are printed one line per gate.  Only a full gate run
(every ``test_g*.py`` collected, nothing deselected, not stopped early: ``make gates`` or
``make test``) writes ``results/gates.csv`` and the paper's gate statement generated from it;
a partial run (one file, ``-k``, ``-x`` stopping) leaves the committed gate table alone, and so
does a run in which any test failed unexpectedly (its gate table goes to ``.cache/gates.csv``): a
failing ``make test`` leaves the tree as it found it.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from openev import paths

GATE_FILE = paths.RESULTS / "gates.csv"
FIELDS = ["gate", "check", "claim", "measured", "threshold", "passed"]
_records: list[dict] = []
_deselected: list = []


def pytest_deselected(items):
    _deselected.extend(items)


def full_gate_run(session, deselected=None) -> bool:
    """Whether this session ran every gate file in full (so its records are a whole gate table)."""
    here = Path(__file__).parent
    files = {p.name for p in here.glob("test_g*.py")}
    ran = {Path(str(i.fspath)).name for i in session.items if Path(str(i.fspath)).parent == here}
    skipped = any(Path(str(i.fspath)).parent == here for i in (_deselected if deselected is None else deselected))
    return ran == files and not skipped and not session.shouldstop and not session.shouldfail


def gate_table_path(session, deselected=None) -> Path | None:
    """Where this session's gate table goes: the committed ``results/gates.csv`` after a full run in which no
    test failed unexpectedly (a strict xfail is expected), ``.cache/gates.csv`` after a full run with failures,
    nowhere after a partial run."""
    if not full_gate_run(session, deselected):
        return None
    return GATE_FILE if session.testsfailed == 0 else paths.ROOT / ".cache" / "gates.csv"


@pytest.fixture
def gate(request):
    """``gate(id, check, claim, measured, threshold, passed)`` records one check.

    A check made by a test marked as an expected failure (a gate that fails honestly, kept as a
    strict xfail) is recorded as failing and reported as known in the terminal summary."""
    known = request.node.get_closest_marker("xfail") is not None

    def record(gid: str, check: str, claim: str, measured: str, threshold: str, passed: bool) -> bool:
        _records.append({"gate": gid, "check": check, "claim": claim, "measured": measured,
                         "threshold": threshold, "passed": bool(passed), "known": known and not passed})
        return bool(passed)

    return record


def printed_value(stem: str, macro: str) -> float:
    """The full-precision value behind the paper's macro ``\\<macro>`` (``results/values/<stem>.csv``)."""
    import pandas as pd

    v = pd.read_csv(paths.VALUES / f"{stem}.csv", keep_default_na=False, dtype=str).set_index("macro")
    if macro not in v.index:
        raise KeyError(f"results/values/{stem}.csv has no macro {macro!r}")
    return float(v.loc[macro, "value"])


@pytest.fixture
def printed():
    """``printed(stem, macro, measured)``: assert that what the paper prints for ``\\<macro>`` (written by a
    validation notebook) is what this gate measured now, to 1e-9 relative: a value file edited by hand, or
    left over from other inputs, fails the gate that recomputes it."""

    def check(stem: str, macro: str, measured: float, rel: float = 1e-9) -> None:
        value = printed_value(stem, macro)
        assert abs(value - measured) <= rel * max(abs(measured), 1e-12), (
            f"the paper prints \\{macro} = {value!r} (results/values/{stem}.csv) but the gate measures {measured!r}: "
            "the validation notebook's output is stale or was edited")

    return check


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
        failing = [r for r in rs if not r["passed"]]
        status = "PASS" if not failing else ("FAIL (known: a strict xfail)" if all(r["known"] for r in failing) else "FAIL")
        tr.write_line(f"{gid} {status}  {rs[0]['claim']}")
        for r in rs:
            mark = "ok " if r["passed"] else ("xfail" if r["known"] else "BAD")
            tr.write_line(f"      {mark} {r['check']}: {r['measured']} (threshold {r['threshold']})")


def pytest_sessionfinish(session):
    target = gate_table_path(session) if _records else None
    if target is None:
        return  # a partial gate run never rewrites the committed gate table
    rows = sorted(({k: v for k, v in r.items() if k in FIELDS} for r in _records), key=lambda r: (r["gate"], r["check"]))
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    if target == GATE_FILE:
        write_gate_statement(rows)
    else:
        print(f"\n{session.testsfailed} test(s) failed: the committed results/gates.csv is left alone; "
              f"this run's gate table is {target.relative_to(paths.ROOT)}")


def write_gate_statement(rows: list[dict]) -> None:
    """The paper's gate statement (:func:`openev.report.gate_statement`), written to ``results/``."""
    from openev import report

    for path, text in report.gate_statement(rows).items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
