import pandas as pd
import pytest

from openev import paths, report


@pytest.fixture
def out(tmp_path, monkeypatch):
    for name in ("TABLES", "FIGURES", "VALUES"):
        monkeypatch.setattr(paths, name, tmp_path / name.lower())
    return tmp_path


def test_values_become_macros_with_a_csv_twin(out):
    p = report.write_values("demo", {"GainEnergy": (12.3456, ".1f"), "SiteName": "Golden"})
    tex = p.read_text()
    assert r"\newcommand{\GainEnergy}{12.3}" in tex and r"\newcommand{\SiteName}{Golden}" in tex
    csv = pd.read_csv(out / "values" / "demo.csv")
    assert csv.loc[0, "value"] == pytest.approx(12.3456)


@pytest.mark.parametrize("bad", ["Gain2", "gain_energy", ""])
def test_macro_names_must_be_letters(out, bad):
    with pytest.raises(ValueError, match="letters only"):
        report.write_values("demo", {bad: (1.0, ".1f")})


def test_table_csv_full_precision_and_escaped_tex(out):
    df = pd.DataFrame({"name": ["a_b", "50%"], "x": [1.23456789, float("nan")]})
    csv, tex = report.save_table(df, "t", formats={"x": ".2f"})
    assert pd.read_csv(csv).x.iloc[0] == pytest.approx(1.23456789)
    body = tex.read_text()
    assert r"a\_b & 1.23 \\" in body and r"50\% & -- \\" in body
    assert body.startswith(r"\begin{tabular}{lr}")
