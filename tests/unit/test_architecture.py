"""The library's layers: every import points down (or within a package), never up.

The layers, bottom to top (see the README's layout)::

    vocabulary, units, paths -> jit, params, manifest -> linalg, elementary -> draws -> data, report, notebook
    -> physics -> plant, scenarios, metrics -> models, validation -> control, fmu -> episode
    -> env, experiments -> evaluate, bench, derived, mechanism -> cli

Function-level (lazy) imports count too.
"""

import ast
from pathlib import Path

import openev

LAYERS = {
    "vocabulary": 0, "units": 0, "paths": 0,
    "jit": 1, "params": 1, "manifest": 1,
    "linalg": 1.5, "elementary": 1.5,
    "draws": 1.7,
    "data": 2, "report": 2, "notebook": 2, "durations": 2,
    "physics": 3,
    "plant": 4, "scenarios": 4, "metrics": 4,
    "models": 5, "validation": 5,
    "control": 6, "fmu": 6,
    "episode": 7,
    "env": 8, "experiments": 8,
    "evaluate": 9, "bench": 9, "derived": 9, "mechanism": 9,
    "cli": 10,
}
PKG = Path(openev.__file__).parent


def _imports(path: Path):
    """(top-level openev component imported, line) of every relative or absolute openev import."""
    rel = path.relative_to(PKG).with_suffix("").parts
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level == 0:
            if not (node.module or "").startswith("openev"):
                continue
            parts = node.module.split(".")[1:]
        else:
            base = list(rel[:-1])[: len(rel) - node.level] if node.level > 1 else list(rel[:-1])
            parts = base + (node.module.split(".") if node.module else [])
        if parts:
            yield parts[0], node.lineno
        else:  # "from . import a, b" at the package root, or "from .. import a"
            for alias in node.names:
                yield alias.name, node.lineno


def test_every_module_has_a_layer():
    tops = {p.relative_to(PKG).parts[0].removesuffix(".py") for p in PKG.rglob("*.py")} - {"__init__"}
    assert tops <= set(LAYERS), sorted(tops - set(LAYERS))


def test_imports_point_down():
    wrong = []
    for path in sorted(PKG.rglob("*.py")):
        own = path.relative_to(PKG).parts[0].removesuffix(".py")
        if own == "__init__":
            continue
        for target, line in _imports(path):
            if target == own:
                continue  # within one package
            if LAYERS[target] >= LAYERS[own]:
                wrong.append(f"{path.relative_to(PKG)}:{line} imports {target} (layer {LAYERS[target]} >= {LAYERS[own]})")
    assert not wrong, "\n".join(wrong)


def _sources_containing(pattern: str) -> set[str]:
    import re

    rx = re.compile(pattern)
    return {str(p.relative_to(PKG)) for p in PKG.rglob("*.py") if rx.search(p.read_text())}


def test_each_closure_is_written_once():
    # the heating/cooling mode test, the blower and pump affinity laws and the kWh conversion
    assert _sources_containing(r">=\s*\w*\.?t_mode_switch_K") == {"physics/heatpump.py"}
    assert _sources_containing(r"p_blow_max_W \* \(?u_blow( \*\* 3| \* u_blow \* u_blow)|"
                               r"p_pump_max_W \* \(?u_pump( \*\* 3| \* u_pump \* u_pump)") == {"physics/heatpump.py"}
    assert _sources_containing(r"3\.6e6") == {"units.py"}
    assert _sources_containing(r"8\.314") == {"units.py"}
