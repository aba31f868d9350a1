"""MkDocs hooks: pages take their tables from the code and from results/, never from hand copies.

A page may contain these markers (each on its own line):

``{{ vocabulary }}``                 the signals of :mod:`openev.vocabulary` with unit, range and meaning
``{{ csv: results/<path>.csv }}``    a generated CSV (a results table, the gate table) as a Markdown table
``{{ md: results/<path>.md }}``      a generated Markdown file (the claims table)
``{{ parameters }}``                 the parameter table of :mod:`openev.params` (value, unit, bounds, source)
``{{ code: <path> }}``               a file of the repository verbatim, as a code block

The build fails when a signal of the vocabulary has no meaning below, or a meaning names a
signal that no longer exists, so the page cannot drift from the code.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]

MEANING = {
    # states
    "soc": "state of charge of the pack",
    "t_core_K": "temperature of the cell cores (the pack's inner node)",
    "t_surf_K": "temperature of cans, module frames and cooling plates (the outer node)",
    "t_air_K": "cabin air temperature (the air node and the light layers coupled to it)",
    "t_trim_K": "interior temperature (seats, dashboard: trim and internal mass)",
    "co2_ppm": "cabin CO2 concentration",
    "t_env_K": "outer envelope temperature (shell and glazing, the node the outdoors acts on)",
    "w_cab": "humidity ratio of the cabin air (kg of water per kg of dry air)",
    # inputs
    "u_comp": "compressor command (share of the heat pump's electrical power)",
    "u_blow": "cabin blower command",
    "u_pump": "battery coolant pump command",
    "f_fresh": "share of outside air in the blower's flow",
    "s_batt": "share of the heat pump's capacity sent to the battery loop",
    # disturbances
    "p_trac_W": "battery-side traction power from the drive cycle (negative: regeneration)",
    "t_amb_K": "ambient dry-bulb temperature",
    "i_sol_W_m2": "solar irradiance (global horizontal)",
    "n_occ": "occupants",
    "t_sky_K": "effective sky temperature, from the weather file's horizontal infrared",
    "q_glaz_W": "solar power the glazing transmits (oriented windows, incidence-angle transmittance)",
    "q_body_W": "irradiance times area on the sunlit opaque body (before its absorptance)",
    "v_air_m_s": "air speed over the body: the wind and the vehicle's own speed",
    "w_amb": "humidity ratio of the outside air (the weather file's dew point and pressure)",
    "p_amb_Pa": "barometric pressure",
    # observed
    "t_batt_K": "capacity-weighted pack temperature (what the BMS reports)",
    "t_cab_K": "cabin air temperature as a sensor reads it",
    # flows
    "p_comp_W": "compressor electrical power",
    "p_blow_W": "blower electrical power",
    "p_pump_W": "coolant pump electrical power",
    "p_hvac_W": "HVAC electrical power (compressor + blower + pump)",
    "p_unmet_W": "demand above the pack's discharge limit (not delivered)",
    "p_brake_W": "regeneration above the pack's charge limit (to the friction brakes)",
    "i_A": "pack current (positive on discharge)",
    "q_gen_W": "Joule heat of the pack",
    "q_cab_hvac_W": "sensible HVAC heat into the cabin air (negative when cooling)",
    "q_batt_hvac_W": "HVAC heat into the battery plates (negative when cooling)",
    "cop": "coefficient of performance of the heat pump",
    "q_lat_W": "latent heat of the water the evaporator condenses (the rest of the cabin's cooling duty)",
    "m_cond_kg_s": "water the evaporator condenses",
}


def _unit(name: str) -> str:
    for suffix, unit in (("_K", "K"), ("_W_m2", "W/m²"), ("_W", "W"), ("_ppm", "ppm"), ("_A", "A"), ("_m_s", "m/s")):
        if name.endswith(suffix):
            return unit
    return "1"


def vocabulary_table() -> str:
    from openev import vocabulary as v

    groups = [("state x", v.STATES), ("input u", v.INPUTS), ("disturbance d", v.DISTURBANCES),
              ("observed y", v.OBSERVED), ("recorded flow", v.FLOW_COLUMNS)]
    names = [n for _, g in groups for n in g]
    missing = [n for n in names if n not in MEANING]
    stale = [n for n in MEANING if n not in names]
    if missing or stale:
        raise ValueError(f"docs/hooks.py MEANING is out of date: no meaning for {missing}; no such signal {stale}")
    ranges = {**v.STATE_RANGE, **v.DISTURBANCE_RANGE, **{u: (0.0, 1.0) for u in v.INPUTS}}
    rows = ["| signal | role | index | unit | admissible range | meaning |", "|---|---|---|---|---|---|"]
    for role, group in groups:
        for i, n in enumerate(group):
            lo_hi = ranges.get(n)
            rng = f"[{lo_hi[0]:g}, {lo_hi[1]:g}]" if lo_hi else ""
            rows.append(f"| `{n}` | {role} | {i} | {_unit(n)} | {rng} | {MEANING[n]} |")
    return "\n".join(rows)


def csv_table(rel: str) -> str:
    path = ROOT / rel
    if not path.is_file():
        raise FileNotFoundError(f"{rel} is missing: run `make reproduce` (or `make test` for results/gates.csv)")
    df = pd.read_csv(path)
    cols = list(df.columns)
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = [f"{x:.4g}" if isinstance(x, float) else str(x) for x in r]
        out.append("| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |")
    return "\n".join(out)


def md_file(rel: str) -> str:
    path = ROOT / rel
    if not path.is_file():
        raise FileNotFoundError(f"{rel} is missing: run `make reproduce`")
    return path.read_text()


def parameters_table() -> str:
    from openev import params

    t = params.table()
    rows = ["| subsystem | parameter | value | unit | bounds | source | meaning |", "|---|---|---|---|---|---|---|"]
    for _, r in t.iterrows():
        rows.append(f"| {r.subsystem} | `{r['name']}` | {r.value:g} | {r.unit} | [{r.lower:g}, {r.upper:g}] | "
                    f"{r.source} | {str(r.description).replace('|', '/')} |")
    return "\n".join(rows)


MARKER = re.compile(r"^\{\{\s*(vocabulary|parameters|csv:\s*(\S+)|md:\s*(\S+)|code:\s*(\S+))\s*\}\}\s*$", re.M)


def code_file(rel: str) -> str:
    path = ROOT / rel
    if not path.is_file():
        raise FileNotFoundError(f"{rel} is missing")
    lang = {".toml": "toml", ".py": "python", ".csv": "text"}.get(path.suffix, "text")
    return f"```{lang}\n{path.read_text(encoding='utf-8').rstrip()}\n```"


def on_page_markdown(markdown: str, **_) -> str:
    def sub(m: re.Match) -> str:
        if m.group(1) == "vocabulary":
            return vocabulary_table()
        if m.group(1) == "parameters":
            return parameters_table()
        if m.group(2):
            return csv_table(m.group(2))
        if m.group(4):
            return code_file(m.group(4))
        return md_file(m.group(3))

    return MARKER.sub(sub, markdown)
