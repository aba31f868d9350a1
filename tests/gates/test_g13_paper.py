"""G13 (paper part): the manuscript contains no hand-typed result numbers and every macro it uses is
defined; its numbers come from results/values (generated).

Checked: the prose, captions, hand-written table cells, ``\\texttt{}`` and ``\\url{}`` arguments (no
digit at all, no number spelled out as a word where it reads as a quantity, no Unicode numeral such
as ``½`` or ``²``), and inline and display math, where a digit may only be structural: a one-digit
exponent or index (``I^2``, ``R_0``, ``x_{t+1}``), a one-digit coefficient written against a symbol
(``2P``, ``4R_0P``; not ``3\\times``, not ``9 W``), ``1-x`` or ``1+x``, the unit interval ``[0,1]``,
or a unit fraction (``\\frac12``, ``\\tfrac{1}{3}``).  The preamble is scanned too (its title and
author), and every file the paper ``\\input``s or ``\\include``s besides the generated value files is
scanned as body.  Names with digits (standards, cycles, tools, CO2) are the preamble's name macros
(:data:`NAME_MACROS`, each with its exact text); any other macro the paper defines may not hold a
digit.  What a value file defines carries every measured number.
"""

import re
import unicodedata

from openev import paths

CLAIM = "every number in the paper comes from results/values"
TEX = paths.ROOT / "paper" / "main.tex"
ENVS_MATH = ("equation", "equation*", "align", "align*", "split")
ALLOWED_UPPER = {"Big", "Bigg", "TeX", "LaTeX", "Delta"}  # capitalised LaTeX commands, not value macros
# commands whose arguments are plumbing (keys, labels, files, lengths), not text
PLUMBING = (r"cite[tp]?|citealp|ref|eqref|label|input|include|includegraphics|bibliography|bibliographystyle"
            r"|graphicspath|begin|end|hspace|vspace|setlength")
# the preamble's names that contain digits, with their exact text: anything else a \newcommand defines
# may not hold a digit (a result typed into the preamble is a hand-typed number)
NAME_MACROS = {"FMI": "FMI~2.0", "EPlus": "EnergyPlus~25.2.0", "ISO": "ISO~7730", "TMY": "TMY3", "USsix": "US06",
               "SCthree": "SC03", "iThree": "BMW~i3", "COtwo": "CO$_2$"}
STRUCTURAL_MATH = [
    r"[\^_]\{?-?\d\}?(?!\d)",  # a one-digit exponent or index: I^2, R_0, x_{t+1}, T^{-1}
    # a one-digit coefficient written against a symbol: 2P, 4R_0P, 2\pi (not 3\times, 2\cdot, 9\,W or 9 W)
    r"(?<![\d.])\d(?=\\(?!times|cdot|,|;|:|!|quad|qquad|text|mathrm|rm|mbox)[A-Za-z]|[A-Za-z(])",
    r"(?<![\d.])1\s*[-+]",  # 1 - beta, 1 + x
    r"\[\s*0\s*,\s*1\s*\]",  # the unit interval
    r"\\t?frac\s*(?:1|\{1\})\s*\{?\d\}?",  # a unit fraction: \frac12, \tfrac{1}{3}
    r"(?<=[-+])\s*1(?![\d.])",  # x - 1, t+1
]
# numbers spelled out: any compound or large number word, and a small one read as a quantity
_UNITS_WORD = r"(?:\s|~|-)*(?:per\s*cent|percent|\\%|percentage\s+points?|-?fold|times\b)"
SPELLED = [
    r"\b(?:eleven|twelve|thirteen|fourteen|fifteen|sixteen|seventeen|eighteen|nineteen|twenty|thirty|forty|fifty"
    r"|sixty|seventy|eighty|ninety|hundred|thousand|million|billion)\b",
    r"\b(?:zero|one|two|three|four|five|six|seven|eight|nine|ten|half|a\s+third|a\s+quarter|twice|double|triple)"
    + _UNITS_WORD,
]


def _body(text: str) -> tuple[str, str]:
    text = re.sub(r"(?<!\\)%.*", "", text)  # comments
    pre, _, body = text.partition(r"\begin{document}")
    return pre, body


def split_math(body: str) -> tuple[str, list[str]]:
    """(the body with every inline and display math removed, the math it held)."""
    maths = []

    def take(m):
        maths.append(m.group(1))
        return " "

    for env in ENVS_MATH:
        body = re.sub(rf"\\begin\{{{re.escape(env)}\}}(.*?)\\end\{{{re.escape(env)}\}}", take, body, flags=re.S)
    body = re.sub(r"\\\[(.*?)\\\]", take, body, flags=re.S)
    body = re.sub(r"(?<!\\)\$([^$]*)\$", take, body)
    return body, maths


def spelled_numbers(text: str) -> list[str]:
    """Numbers written as words where they read as quantities (``twenty-seven percent``, ``three times``),
    and Unicode numerals (``½``, ``²``)."""
    out = [m.group(0) for pat in SPELLED for m in re.finditer(pat, text, flags=re.I)]
    return out + [ch for ch in text if ord(ch) > 127 and unicodedata.numeric(ch, None) is not None]


def prose(body: str) -> str:
    """The text a reader sees outside math: prose, captions, table cells, ``\\texttt`` arguments."""
    body, _ = split_math(body)
    body = re.sub(rf"\\({PLUMBING})(\[[^\]]*\])?\{{[^}}]*\}}", " ", body)
    body = re.sub(r"\\begin\{tabular\}\{[^}]*\}", " ", body)
    body = re.sub(r"\\[A-Za-z]+\*?", " ", body)  # command names (macros carry the numbers; arguments stay)
    body = re.sub(r"\[[0-9.]+\\linewidth\]|width=[0-9.]*\\?linewidth|\\\\\[[0-9.]+(pt|em|ex|mm)\]", " ", body)
    return body


def stray_in_math(math: str) -> list[str]:
    """Numbers in a piece of math that are not structural (see the module docstring)."""
    m = re.sub(rf"\\({PLUMBING}|text|mathrm|operatorname)\{{[^}}]*\}}",
               lambda g: " " if g.group(1) not in ("text", "mathrm", "operatorname") else g.group(0), math)
    texts = re.findall(r"\\(?:text|mathrm|operatorname)\{([^}]*)\}", m)  # words inside math are prose
    stray = [t for x in texts for t in re.findall(r"[^\s]*\d[^\s]*", x)]
    m = re.sub(r"\\(?:text|mathrm|operatorname)\{[^}]*\}", " ", m)
    for pat in STRUCTURAL_MATH:
        m = re.sub(pat, lambda g: re.sub(r"\d", "#", g.group(0)), m)
    return stray + re.findall(r"\d[\d.,]*", m)


def stray_numbers(body: str) -> list[str]:
    """Every hand-typed number of the document body: in the prose and in math, in digits and in words."""
    _, maths = split_math(body)
    text = prose(body)
    return (re.findall(r"[^\s]*\d[^\s]*", text) + [s for m in maths for s in stray_in_math(m)]
            + spelled_numbers(text) + [s for m in maths for s in spelled_numbers(m)])


def _macro_definitions(pre: str) -> dict[str, str]:
    """{name: body} of every one-line ``\\newcommand{\\Name}{body}`` (nested braces allowed one level deep)."""
    return dict(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}(?:\[\d\])?\{((?:[^{}]|\{[^{}]*\})*)\}", pre))


def preamble_numbers(pre: str) -> list[str]:
    """Hand-typed numbers of the preamble: a macro other than :data:`NAME_MACROS` (or a name macro whose text
    changed) that holds a digit or a spelled number, and numbers in the preamble's own text (title, author)."""
    stray = []
    for name, text in _macro_definitions(pre).items():
        if name in NAME_MACROS:
            if text != NAME_MACROS[name]:
                stray.append(f"\\{name}={text}")
        elif re.search(r"\d", text) or spelled_numbers(text):
            stray.append(f"\\{name}={text}")
    rest = re.sub(r"\\newcommand\{\\[A-Za-z]+\}(?:\[\d\])?\{(?:[^{}]|\{[^{}]*\})*\}", " ", pre)
    rest = re.sub(r"\\(?:documentclass|usepackage)(\[[^\]]*\])?\{[^}]*\}", " ", rest)
    return stray + stray_numbers(rest)


def included_files(text: str) -> list[str]:
    """Files the paper reads with ``\\input`` or ``\\include`` other than the generated value files and tables
    (``results/values``, ``results/tables``: written by the notebooks, re-derived by G13)."""
    names = re.findall(r"\\(?:input|include)\{([^}]*)\}", text)
    return [n for n in names if not re.fullmatch(r"\.\./results/(values|tables)/[A-Za-z0-9_]+(\.tex)?", n)]


def _included_text(name: str, seen: set) -> tuple[str, list[str]]:
    """The text of an included file and of the files it includes (relative to paper/), and the missing ones."""
    path = (TEX.parent / name)
    path = path if path.suffix else path.with_suffix(".tex")
    if path in seen:
        return "", []
    seen.add(path)
    if not path.is_file():
        return "", [name]
    text = re.sub(r"(?<!\\)%.*", "", path.read_text())
    missing = []
    for sub in included_files(text):
        t, m = _included_text(sub, seen)
        text += "\n" + t
        missing += m
    return text, missing


def test_no_hand_typed_numbers_and_every_macro_defined(gate):
    text = TEX.read_text()
    pre, body = _body(text)
    extra, missing_files = "", []
    seen: set = set()
    for name in included_files(pre + body):
        t, m = _included_text(name, seen)
        extra, missing_files = extra + "\n" + t, missing_files + m
    stray = preamble_numbers(pre) + stray_numbers(body + "\n" + extra) + [f"missing \\input {m}" for m in missing_files]
    defined = set(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}", pre + extra))
    for f in sorted(paths.VALUES.glob("*.tex")):
        defined |= set(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}", f.read_text()))
    inputs = set(re.findall(r"\\input\{\.\./results/values/([a-z_]+)\.tex\}", pre))
    missing_inputs = [i for i in inputs if not (paths.VALUES / f"{i}.tex").is_file()]
    used = {m for m in re.findall(r"\\([A-Z][A-Za-z]+)", body + extra) if m not in ALLOWED_UPPER}
    undefined = sorted(used - defined)
    ok = gate("G13", "paper: digits in prose, captions, tables, texttt and math (beyond structural); undefined macros",
              CLAIM, f"{len(stray)} stray numbers {stray[:5]}; {len(undefined)} undefined {undefined[:5]}; "
              f"{len(used)} value macros used; missing value files {missing_inputs}", "0 and 0",
              not stray and not undefined and not missing_inputs)
    assert ok


def test_the_number_check_can_fail():
    body = (r"We save 12 \% with \citep{a1} and $x_2$, \MainPositive{} of \MainComparisons, Fig.~\ref{fig:x3}; "
            r"\texttt{tol 1e-9}; $\eta = 0.92$; \[ q = 3.5\,m \]; \caption{gain 7 \%}; a & 4 \\ "
            r"$I^2 R_0 (1-\beta) [0,1]^5 \frac{2P}{V} \sqrt{V^2-4R_0P} x_{t+1}$")
    assert stray_numbers(body) == ["12", "1e-9};", "7", "4", "3.5", "0.92"]  # prose first, then display and inline math
    assert stray_in_math(r"T = 25 + x_{10} \text{at 3 s}") == ["3", "25", "10"]


def test_the_number_check_finds_the_gaps_a_reviewer_found():
    """Numbers in words, as multipliers, fractions, units, Unicode, URLs, the preamble and \\input files."""
    assert stray_numbers("a twenty-seven percent gain") == ["twenty", "seven percent"]
    assert stray_numbers("energy falls by a third \\% and three times less") == ["a third \\%", "three times"]
    assert stray_numbers("two controllers on three-node cabins") == []  # counts of the design, not results
    assert stray_numbers(r"$3\times$ faster") == ["3"]
    assert stray_numbers(r"$\frac{3}{4}$ of it; $\frac12 x$") == ["3", "4"]
    assert stray_numbers(r"$9 W$ and $2P$") == ["9"]
    assert stray_numbers("half of it is ½ and x²³") == ["½", "²", "³"]
    assert stray_numbers(r"see \url{https://example.org/run42}") != []
    pre = r"\newcommand{\MyGain}{42.0}\newcommand{\ISO}{ISO~7730}\newcommand{\TMY}{TMY4}\title{A 3 K result}"
    assert preamble_numbers(pre) == [r"\MyGain=42.0", r"\TMY=TMY4", "3"]
    assert included_files(r"\input{../results/values/gates.tex}\input{../results/tables/tab01_x.tex}\input{extra.tex}"
                          r"\include{more}") == ["extra.tex", "more"]
