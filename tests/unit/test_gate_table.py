"""The committed gate table is rewritten only by a full gate run in which nothing failed unexpectedly."""

import importlib.util
from pathlib import Path
from types import SimpleNamespace

from openev import paths

HERE = Path(__file__).resolve().parents[1] / "gates"


def _conftest():
    spec = importlib.util.spec_from_file_location("gate_conftest", HERE / "conftest.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _session(files, failed=0):
    items = [SimpleNamespace(fspath=str(HERE / f)) for f in files]
    return SimpleNamespace(items=items, shouldstop=False, shouldfail=False, testsfailed=failed)


def test_gate_table_goes_where_the_run_allows():
    c = _conftest()
    every = sorted(p.name for p in HERE.glob("test_g*.py"))
    assert c.gate_table_path(_session(every), []) == c.GATE_FILE == paths.RESULTS / "gates.csv"
    assert c.gate_table_path(_session(every, failed=1), []) == paths.ROOT / ".cache" / "gates.csv"
    assert c.gate_table_path(_session(every[:-1]), []) is None
    assert c.gate_table_path(_session(every), [SimpleNamespace(fspath=str(HERE / every[0]))]) is None
