"""G13 (paper part): the manuscript contains no hand-typed result numbers and every macro it uses is
defined; its numbers come from results/values (generated).

Checked: the prose, captions, hand-written table cells and ``\\texttt{}`` arguments (no digit at
all), and inline and display math, where a digit may only be structural: a one-digit exponent
or index (``I^2``, ``R_0``, ``x_{t+1}``), a one-digit coefficient of a symbol (``2P``,
``4R_0P``), ``1-x`` or ``1+x``, the unit interval ``[0,1]``, or a one-digit fraction
(``\\frac12``).  Names with digits (standards, cycles, tools, CO2) are macros defined in the
preamble; what a value file defines carries every measured number.
"""

import re

from openev import paths

CLAIM = "every number in the paper comes from results/values"
TEX = paths.ROOT / "paper" / "main.tex"
ENVS_MATH = ("equation", "equation*", "align", "align*", "split")
ALLOWED_UPPER = {"Big", "Bigg", "TeX", "LaTeX", "Delta"}  # capitalised LaTeX commands, not value macros
# commands whose arguments are plumbing (keys, labels, files, lengths), not text
PLUMBING = (r"cite[tp]?|citealp|ref|eqref|label|input|includegraphics|bibliography|bibliographystyle|graphicspath"
            r"|begin|end|hspace|vspace|setlength|url")
STRUCTURAL_MATH = [
    r"[\^_]\{?-?\d\}?(?!\d)",  # a one-digit exponent or index: I^2, R_0, x_{t+1}, T^{-1}
    r"(?<![\d.])\d(?=\s*(?:\\[A-Za-z]|[A-Za-z(]))",  # a one-digit coefficient of a symbol: 2P, 4R_0P, 2\pi
    r"(?<![\d.])1\s*[-+]",  # 1 - beta, 1 + x
    r"\[\s*0\s*,\s*1\s*\]",  # the unit interval
    r"\\t?frac\s*\{?\d\}?\s*\{?\d\}?",  # \frac12, \tfrac{1}{2}
    r"(?<=[-+])\s*1(?![\d.])",  # x - 1, t+1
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
    """Every hand-typed number of the document body: in the prose and in math."""
    _, maths = split_math(body)
    return re.findall(r"[^\s]*\d[^\s]*", prose(body)) + [s for m in maths for s in stray_in_math(m)]


def test_no_hand_typed_numbers_and_every_macro_defined(gate):
    text = TEX.read_text()
    pre, body = _body(text)
    stray = stray_numbers(body)
    defined = set(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}", pre))
    for f in sorted(paths.VALUES.glob("*.tex")):
        defined |= set(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}", f.read_text()))
    inputs = set(re.findall(r"\\input\{\.\./results/values/([a-z_]+)\.tex\}", pre))
    missing_inputs = [i for i in inputs if not (paths.VALUES / f"{i}.tex").is_file()]
    used = {m for m in re.findall(r"\\([A-Z][A-Za-z]+)", body) if m not in ALLOWED_UPPER}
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
