"""Writing declared outputs: tables (CSV + LaTeX), figures (PDF + PNG), paper macros.

Notebooks call these and nothing else to put results in ``results/``; the paper reads
numbers only through the ``\\newcommand`` macros written by :func:`write_values`.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Mapping

import pandas as pd

from . import paths

_MACRO = re.compile(r"^[A-Za-z]+$")


def _atomic_write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


def latex_escape(s: str) -> str:
    """``s`` with LaTeX's special characters escaped."""
    rep = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{", "}": r"\}",
           "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
    return "".join(rep.get(c, c) for c in str(s))


def render_table(df: pd.DataFrame, stem: str, *, formats: Mapping[str, str] | None = None,
                 tex_columns: Mapping[str, str] | None = None, index: bool = False,
                 display: pd.DataFrame | None = None, raw_latex: tuple[str, ...] = (),
                 align: str | None = None) -> dict[Path, str]:
    """The text of ``results/tables/<stem>.csv`` (full precision) and ``<stem>.tex`` (a booktabs
    ``tabular`` body to ``\\input`` inside a table environment), by path; nothing is written.

    ``formats`` maps a column to a format spec for the .tex file (e.g. ``'.2f'``);
    ``tex_columns`` renames columns for the .tex header (LaTeX allowed); ``display``, if
    given, is what the .tex shows (e.g. fewer, pre-formatted columns) while the CSV keeps
    ``df`` in full.  Cells of the columns named in ``raw_latex`` are written unescaped;
    ``align`` overrides the column specification (default: ``r`` for numbers, ``l`` otherwise).
    """
    formats = dict(formats or {})
    tex_columns = dict(tex_columns or {})
    body = display if display is not None else (df.reset_index() if index else df)
    cols = list(body.columns)
    align = align or "".join("r" if pd.api.types.is_numeric_dtype(body[c]) else "l" for c in cols)
    lines = [rf"\begin{{tabular}}{{{align}}}", r"\toprule",
             " & ".join(tex_columns.get(c, latex_escape(c)) for c in cols) + r" \\", r"\midrule"]
    for _, row in body.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            if isinstance(v, float) and c in formats:
                cells.append(format(v, formats[c]) if math.isfinite(v) else "--")
            elif isinstance(v, float):
                cells.append(f"{v:.4g}" if math.isfinite(v) else "--")
            else:
                cells.append(str(v) if c in raw_latex else latex_escape(v))
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", ""]
    return {paths.TABLES / f"{stem}.csv": df.to_csv(index=index, lineterminator="\n"),
            paths.TABLES / f"{stem}.tex": "\n".join(lines)}


def save_table(df: pd.DataFrame, stem: str, **kw) -> tuple[Path, Path]:
    """Write ``results/tables/<stem>.csv`` and ``<stem>.tex`` (:func:`render_table`, same arguments)."""
    csv_path, tex_path = write_rendered(render_table(df, stem, **kw))
    return csv_path, tex_path


def write_rendered(outputs: Mapping[Path, str]) -> list[Path]:
    """Write rendered outputs (:func:`render_table`, :func:`render_values`), each atomically."""
    return [_atomic_write(Path(path), text) for path, text in outputs.items()]


# figures are drawn at the size they are printed: the paper's text width (A4, 2.2 cm margins),
# 8 pt text, so tick labels and legends stay legible on paper
TEXT_WIDTH_IN = 6.5
STYLE = {"font.size": 8.0, "axes.titlesize": 8.0, "axes.labelsize": 8.0, "xtick.labelsize": 7.0,
         "ytick.labelsize": 7.0, "legend.fontsize": 7.0, "figure.titlesize": 8.0, "lines.linewidth": 1.0,
         "axes.linewidth": 0.6, "grid.linewidth": 0.4, "legend.frameon": False}


def figure(nrows: int = 1, ncols: int = 1, height_in: float = 2.6, **kw):
    """``plt.subplots`` at the paper's text width with the print style (:data:`STYLE`)."""
    import matplotlib as mpl
    import matplotlib.pyplot as plt

    mpl.rcParams.update(STYLE)
    return plt.subplots(nrows, ncols, figsize=(TEXT_WIDTH_IN, height_in), **kw)


def save_figure(fig, stem: str) -> tuple[Path, Path]:
    """Write ``results/figures/<stem>.pdf`` and ``.png`` (150 dpi), deterministic metadata."""
    paths.FIGURES.mkdir(parents=True, exist_ok=True)
    pdf = paths.FIGURES / f"{stem}.pdf"
    png = paths.FIGURES / f"{stem}.png"
    fig.savefig(pdf, bbox_inches="tight", metadata={"CreationDate": None, "ModDate": None, "Producer": None})
    fig.savefig(png, bbox_inches="tight", dpi=150, metadata={"Software": None})
    return pdf, png


def render_values(stem: str, values: Mapping[str, tuple[float, str] | str]) -> dict[Path, str]:
    """The text of ``results/values/<stem>.tex`` (one ``\\newcommand`` per number the paper
    quotes) and of its CSV twin ``<stem>.csv`` (full precision), by path; nothing is written.

    ``values`` maps a macro name (letters only) to ``(number, format_spec)`` or to a
    ready string.
    """
    lines = [f"% generated by openev.report.write_values -- do not edit ({stem})"]
    rows = []
    for name, v in values.items():
        if not _MACRO.match(name):
            raise ValueError(f"macro name {name!r} must be letters only")
        if isinstance(v, tuple):
            num, fmt = v
            text = format(num, fmt)
            rows.append({"macro": name, "value": num, "text": text})
        else:
            text = str(v)
            rows.append({"macro": name, "value": float("nan"), "text": text})
        lines.append(rf"\newcommand{{\{name}}}{{{text}}}")
    return {paths.VALUES / f"{stem}.csv": pd.DataFrame(rows).to_csv(index=False, lineterminator="\n"),
            paths.VALUES / f"{stem}.tex": "\n".join(lines) + "\n"}


def write_values(stem: str, values: Mapping[str, tuple[float, str] | str]) -> Path:
    """Write ``results/values/<stem>.tex`` and its CSV twin (:func:`render_values`); returns the .tex path."""
    return write_rendered(render_values(stem, values))[1]


def gate_statement(rows: list[dict]) -> dict[Path, str]:
    """The paper's gate statement from the rows of ``results/gates.csv``, by path: ``results/tables/tab13_gates.tex``
    (one line per gate) and ``results/values/gates.tex`` (``\\GatesPassed``, ``\\GatesTotal``)."""
    uni = {"±": r"$\pm$", "×": r"$\times$", "≤": r"$\le$", "≥": r"$\ge$", "°": r"$^\circ$", "→": r"$\to$",
           "↔": r"$\leftrightarrow$", "−": "-", "µ": r"$\mu$", "Δ": r"$\Delta$", "≈": r"$\approx$"}

    def esc(text):
        return "".join(uni.get(c, c) for c in latex_escape(text.replace("degC", "°C")))

    by_gate: dict[str, list[dict]] = {}
    for r in rows:
        by_gate.setdefault(r["gate"], []).append(r)
    lines = [r"\begin{tabular}{lp{0.33\linewidth}lp{0.42\linewidth}}", r"\toprule",
             r"gate & claim & status & measured (threshold) \\", r"\midrule"]
    passed = 0
    for gid in sorted(by_gate):
        rs = by_gate[gid]
        ok = all(str(r["passed"]) == "True" for r in rs)
        passed += ok
        shown = next((r for r in rs if str(r["passed"]) != "True"), rs[0])
        lines.append(f"{gid} & {esc(rs[0]['claim'])} & {'PASS' if ok else 'FAIL'} & "
                     f"{esc(shown['check'])}: {esc(shown['measured'])} ({esc(shown['threshold'])}) \\\\")
    lines += [r"\bottomrule", r"\end{tabular}", ""]
    return {paths.TABLES / "tab13_gates.tex": "\n".join(lines),
            paths.VALUES / "gates.tex": ("% generated by tests/gates/conftest.py -- do not edit\n"
                                         f"\\newcommand{{\\GatesPassed}}{{{passed}}}\n"
                                         f"\\newcommand{{\\GatesTotal}}{{{len(by_gate)}}}\n")}
