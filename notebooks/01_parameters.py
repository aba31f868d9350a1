# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 01 — Parameter table
# Every physical parameter of the plant, with unit, bounds and source, generated from the
# frozen dataclasses in `openev.params` (the vehicle is a BMW i3, 60 Ah).
#
# Outputs: `results/tables/tab01_parameters.csv`, `results/tables/tab01_parameters.tex`,
# `results/values/parameters.tex`.

# %%
from openev import params, report

table = params.table()
table.groupby("subsystem", sort=False).size()

# %%
shown = table.assign(bounds=[f"[{lo:g}, {hi:g}]" for lo, hi in zip(table.lower, table.upper)],
                     value=[f"{v:g}" for v in table.value],
                     source=[s if s == "assumed" else rf"\cite{{{s}}}" for s in table.source])
report.save_table(
    table, "tab01_parameters",
    display=shown[["subsystem", "name", "value", "unit", "bounds", "source"]],
    tex_columns={"subsystem": "Subsystem", "name": "Parameter", "value": "Value", "unit": "Unit",
                 "bounds": "Bounds", "source": "Source"},
    raw_latex=("source",),
)

# %%
n_assumed = int((table.source == "assumed").sum())
report.write_values("parameters", {
    "NumParameters": (len(table), "d"),
    "NumParametersAssumed": (n_assumed, "d"),
    "NumParametersCited": (len(table) - n_assumed, "d"),
})
table[["subsystem", "name", "value", "unit", "source"]]
