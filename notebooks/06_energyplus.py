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
# # 06 — Two-node cabin vs EnergyPlus 25.2.0 (free-floating hot soak, Golden TMY3)
# Reads the stored EnergyPlus outputs (`data/energyplus/outputs.csv`, refreshed by
# `make energyplus` from the committed `cabin.idf`). The plant's two-node cabin is driven by
# EnergyPlus's ambient temperature and global horizontal irradiance, first as-is, then with
# five cabin parameters re-identified on the first day within their bounds.
#
# Outputs: `results/tables/tab07_energyplus.{csv,tex}`, `results/figures/fig03_energyplus.{pdf,png}`,
# `results/values/energyplus.tex`.

# %%
import numpy as np
import pandas as pd

from openev import report
from openev.params import PlantParams
from openev.validation import energyplus as ep

P = PlantParams()
df = ep.load_outputs()
r = ep.compare(df, P)
d1, d2 = r["days"]
reid = r["reid"]
# how far the two-node *structure* can go: all seven thermal parameters and a sky loss free
bound = ep.structural_bound(d1, d2, P.cabin)
tab = pd.DataFrame([{"model": "two-node as-is", "id_day_K": r["as_is"]["id_day"], "val_day_K": r["as_is"]["val_day"]},
                    {"model": "two-node re-identified", "id_day_K": r["reidentified"]["id_day"],
                     "val_day_K": r["reidentified"]["val_day"]},
                    {"model": "structure bound: all free + sky loss, GHI", "id_day_K": bound["ghi"]["id_day"],
                     "val_day_K": bound["ghi"]["val_day"]},
                    {"model": "structure bound: all free + sky loss, E+ transmitted solar",
                     "id_day_K": bound["transmitted"]["id_day"], "val_day_K": bound["transmitted"]["val_day"]}])
report.save_table(tab, "tab07_energyplus", formats={"id_day_K": ".2f", "val_day_K": ".2f"},
                  tex_columns={"model": "Model", "id_day_K": f"RMSE {ep.ID_DAY[1]} Jul [K]",
                               "val_day_K": f"RMSE {ep.VAL_DAY[1]} Jul, held out [K]"})
params = pd.DataFrame([{"parameter": k, "plant": getattr(P.cabin, k), "reidentified": v,
                        "lower": reid["lower"][k], "upper": reid["upper"][k]} for k, v in reid["values"].items()])
print({k: v["at_bound"] for k, v in bound.items()})
tab, params

# %% [markdown]
# The gap is structural: at night EnergyPlus's cabin falls below ambient (sky long-wave
# exchange of the roof and glazing), and by day the opaque shell absorbs sun the two-node
# model only sees through its aperture.  The two "structure bound" rows test that: with every
# thermal parameter free within its bounds and a constant sky loss on the trim node, and even
# when the solar input is EnergyPlus's own transmitted solar (which the plant is not given),
# the two-node structure stays well above the 0.20 K / 0.50 K of gate G06.

# %%
below = float((d1.t_zone_C - d1.t_amb_C).min())
fig, axes = report.figure(2, 2, height_in=3.6, sharex="col", gridspec_kw={"height_ratios": [3, 1.3]})
for j, (d, label) in enumerate(((d1, f"{ep.ID_DAY[1]} Jul (identification)"), (d2, f"{ep.VAL_DAY[1]} Jul (held out)"))):
    h = np.arange(len(d)) / 60
    asis, re = ep.two_node(d, P.cabin), ep.two_node(d, reid["cabin"])
    ax = axes[0, j]
    ax.plot(h, d.t_zone_C, "k", lw=1.6, label="EnergyPlus zone air")
    ax.plot(h, asis, "C0", label="two-node as-is")
    ax.plot(h, re, "C2", label="two-node re-identified")
    ax.plot(h, d.t_amb_C, color="0.6", lw=0.8, label="ambient")
    ax.set(title=label, ylabel=r"$T$ [$^\circ$C]")
    axes[1, j].plot(h, asis - d.t_zone_C, "C0")
    axes[1, j].plot(h, re - d.t_zone_C, "C2")
    axes[1, j].axhline(0, color="k", lw=0.5)
    axes[1, j].set(xlabel="hour of day", ylabel="error [K]")
    for a in axes[:, j]:
        a.grid(alpha=0.3)
axes[0, 0].legend()
fig.tight_layout()
report.save_figure(fig, "fig03_energyplus")

# %%
report.write_values("energyplus", {
    "EplusAsIsIdRmse": (r["as_is"]["id_day"], ".2f"),
    "EplusAsIsValRmse": (r["as_is"]["val_day"], ".2f"),
    "EplusReidIdRmse": (r["reidentified"]["id_day"], ".2f"),
    "EplusReidValRmse": (r["reidentified"]["val_day"], ".2f"),
    "EplusZoneMax": (float(d1.t_zone_C.max()), ".1f"),
    "EplusBelowAmbient": (-below, ".1f"),
    "EplusGlazingArea": (ep.glazing_area_m2(), ".2f"),
    "EplusBoundGhiId": (bound["ghi"]["id_day"], ".2f"), "EplusBoundGhiVal": (bound["ghi"]["val_day"], ".2f"),
    "EplusBoundTransId": (bound["transmitted"]["id_day"], ".2f"),
    "EplusBoundTransVal": (bound["transmitted"]["val_day"], ".2f"),
})
