"""What the paper states about its own evidence is what the evidence says: the gate statement is the
committed gate table's, and every figure the paper shows exists and is written by a notebook."""

import csv
import re

from openev import paths, report


def test_the_gate_statement_is_the_committed_gate_table():
    """``\\GatesPassed``, ``\\GatesTotal`` and tab13 are re-rendered from ``results/gates.csv``: an edited
    count (the issue's 8 -> 13) fails here; the table itself is rewritten by every full gate run."""
    with open(paths.RESULTS / "gates.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["gate"] for r in rows} == {f"G{k:02d}" for k in range(1, 14)}
    for path, text in report.gate_statement(rows).items():
        assert path.read_text() == text, f"{path.relative_to(paths.ROOT)} differs from results/gates.csv's statement"


def test_every_figure_the_paper_shows_exists_and_a_notebook_writes_it():
    tex = (paths.ROOT / "paper" / "main.tex").read_text()
    shown = {re.sub(r"\.(pdf|png)$", "", n) for n in re.findall(r"\\includegraphics(?:\[[^\]]*\])?\{([^}]*)\}", tex)}
    assert shown
    written = set()
    for nb in sorted((paths.ROOT / "notebooks").glob("*.py")):
        written |= set(re.findall(r"save_figure\([^,]+,\s*[\"']([A-Za-z0-9_]+)[\"']", nb.read_text()))
    for name in sorted(shown):
        for ext in ("pdf", "png"):
            assert (paths.RESULTS / "figures" / f"{name}.{ext}").is_file(), f"results/figures/{name}.{ext} is missing"
    assert shown <= written, f"figures the paper shows that no notebook writes: {sorted(shown - written)}"
