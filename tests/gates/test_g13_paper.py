"""G13 (paper part): the manuscript contains no hand-typed result numbers and every macro it uses is
defined; its numbers come from results/values (generated)."""

import re

from openev import paths

CLAIM = "every number in the paper comes from results/values"
TEX = paths.ROOT / "paper" / "main.tex"
ENVS_MATH = ("equation", "equation*", "align", "align*", "split")
ALLOWED_UPPER = {"Big", "Bigg", "TeX", "LaTeX", "Delta"}  # capitalised LaTeX commands, not value macros


def _body(text: str) -> tuple[str, str]:
    text = re.sub(r"(?<!\\)%.*", "", text)  # comments
    pre, _, body = text.partition(r"\begin{document}")
    return pre, body


def prose(body: str) -> str:
    """The body with math, citations, references, inputs and table/figure plumbing removed."""
    for env in ENVS_MATH:
        body = re.sub(rf"\\begin\{{{re.escape(env)}\}}.*?\\end\{{{re.escape(env)}\}}", " ", body, flags=re.S)
    body = re.sub(r"\$[^$]*\$", " ", body)
    body = re.sub(r"\\(cite[tp]?|citealp|ref|label|input|includegraphics|bibliography|bibliographystyle|graphicspath"
                  r"|begin|end|texttt)(\[[^\]]*\])?\{[^}]*\}", " ", body)
    body = re.sub(r"\\begin\{tabular\}\{[^}]*\}", " ", body)
    body = re.sub(r"\\[A-Za-z]+\*?", " ", body)  # remaining commands (macros carry the numbers)
    body = re.sub(r"\[[0-9.]+\\linewidth\]|width=[0-9.]*\\?linewidth", " ", body)
    return body


def test_no_hand_typed_numbers_and_every_macro_defined(gate):
    text = TEX.read_text()
    pre, body = _body(text)
    stray = [m.group(0) for m in re.finditer(r"[^\s]*\d[^\s]*", prose(body))]
    defined = set(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}", pre))
    for f in sorted(paths.VALUES.glob("*.tex")):
        defined |= set(re.findall(r"\\newcommand\{\\([A-Za-z]+)\}", f.read_text()))
    inputs = set(re.findall(r"\\input\{\.\./results/values/([a-z_]+)\.tex\}", pre))
    missing_inputs = [i for i in inputs if not (paths.VALUES / f"{i}.tex").is_file()]
    used = {m for m in re.findall(r"\\([A-Z][A-Za-z]+)", body) if m not in ALLOWED_UPPER}
    undefined = sorted(used - defined)
    ok = gate("G13", "paper: digits in prose outside macros/math/citations; undefined value macros", CLAIM,
              f"{len(stray)} stray numbers {stray[:5]}; {len(undefined)} undefined {undefined[:5]}; "
              f"{len(used)} value macros used; missing value files {missing_inputs}", "0 and 0",
              not stray and not undefined and not missing_inputs)
    assert ok


def test_the_number_check_can_fail():
    body = r"We save 12 \% with \citep{a1} and $x_2$, \MainPositive{} of \MainComparisons, Fig.~\ref{fig:x3}."
    stray = re.findall(r"[^\s]*\d[^\s]*", prose(body))
    assert stray == ["12"]
