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
# # 06 — Three-node cabin vs EnergyPlus 25.2.0 (free-floating hot soak, Golden TMY3)
# Reads the stored EnergyPlus outputs (`data/energyplus/outputs.csv`, refreshed by
# `make energyplus` from the committed `cabin.idf`). The plant's three-node cabin is driven only
# by the weather a parked car sees (dry-bulb, sky temperature from the horizontal infrared, wind,
# the sun on its oriented glazing and body), first as-is, then with eight cabin parameters
# re-identified on the first day within their bounds. The ladder of cabin structures that led to
# the three nodes is `data/energyplus/ladder_exploration.csv` (docs: "Cabin structure: the ladder").
#
# Outputs: `results/tables/tab07_energyplus.{csv,tex}`, `results/tables/tab07b_energyplus_params.csv`,
# `results/tables/tab07c_parked_soak.{csv,tex}`,
# `results/figures/fig03_energyplus.{pdf,png}`, `results/values/energyplus.tex`.

# %%
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from openev import report
from openev.params import PlantParams
from openev.validation import energyplus as ep

P = PlantParams()
df = ep.load_outputs()
r = ep.compare(df, P)
d1, d2 = r["days"]
drv1, drv2 = r["drivers"]
reid = r["reid"]
ladder = pd.read_csv(ep.DIR / "ladder_exploration.csv").set_index("rung")
tab = pd.DataFrame([{"model": "three-node (plant) as-is", "id_day_K": r["as_is"]["id_day"], "val_day_K": r["as_is"]["val_day"]},
                    {"model": "three-node (plant) re-identified", "id_day_K": r["reidentified"]["id_day"],
                     "val_day_K": r["reidentified"]["val_day"]},
                    {"model": "earlier two-node, aperture x GHI, re-identified",
                     "id_day_K": ladder.loc["two_node", "id_day"], "val_day_K": ladder.loc["two_node", "val_day"]}])
report.save_table(tab, "tab07_energyplus", formats={"id_day_K": ".2f", "val_day_K": ".2f"},
                  tex_columns={"model": "Model", "id_day_K": f"RMSE {ep.ID_DAY[1]} Jul [K]",
                               "val_day_K": f"RMSE {ep.VAL_DAY[1]} Jul, held out [K]"})
params = pd.DataFrame([{"parameter": k, "plant": getattr(P.cabin, k), "reidentified": v,
                        "lower": reid["lower"][k], "upper": reid["upper"][k]} for k, v in reid["values"].items()])
report.save_table(params, "tab07b_energyplus_params", formats={c: ".4g" for c in params.columns if c != "parameter"})
at_bound = [k for k, v in reid["values"].items()
            if min(v - reid["lower"][k], reid["upper"][k] - v) <= 1e-3 * (reid["upper"][k] - reid["lower"][k])]
tab, params, at_bound

# %% [markdown]
# At night EnergyPlus's cabin falls below ambient: the roof and glazing radiate to a sky colder
# than the air. By day the opaque shell absorbs sun on its oriented faces and the glazing
# transmits it at its incidence angle. The plant's envelope node carries both, through the
# exterior closures of `openev.physics.exterior`; the earlier two-node cabin, which saw the sun
# as one horizontal number and no sky, could not follow either (third row).

# %%
below = float((d1.t_zone_C - d1.t_amb_C).min())
fig, axes = report.figure(2, 2, height_in=3.6, sharex="col", gridspec_kw={"height_ratios": [3, 1.3]})
for j, (d, drv, label) in enumerate(((d1, drv1, f"{ep.ID_DAY[1]} Jul (identification)"),
                                     (d2, drv2, f"{ep.VAL_DAY[1]} Jul (held out)"))):
    h = np.arange(len(d)) / 60
    asis, re = ep.plant_cabin(d, P.cabin, drv), ep.plant_cabin(d, reid["cabin"], drv)
    ax = axes[0, j]
    ax.plot(h, d.t_zone_C, "k", lw=1.6, label="EnergyPlus zone air")
    ax.plot(h, asis, "C0", label="three-node as-is")
    ax.plot(h, re, "C2", label="three-node re-identified")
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

# %% [markdown]
# ## The defaults the closed loop runs, and a parked day at three sites
#
# The first row of the table is the cabin every closed-loop run uses: the plant's defaults, reduced
# from the 8-node reference and not fitted to EnergyPlus. It soaks far cooler. EnergyPlus's own report
# of the glazing shows one reason: the equivalent glass it makes of the simple glazing system absorbs
# about half the sun on it, and the plant's envelope absorbs none of it. Parked on the same day at
# three TMY3 sites, facing south (the cross-check of `openev.validation.energyplus.CrossCheck`), the
# plant stays about half as far above ambient as EnergyPlus's car. Gate G06 records both as failing.

# %%
optics = ep.glazing_optics()
asis_peak = float(ep.plant_cabin(d1, P.cabin, drv1).max())
rows = []
with tempfile.TemporaryDirectory() as tmp:
    for site in ("golden", "tampa", "sterling"):
        check = ep.CrossCheck(site=site)
        d = ep.day(ep.run(out_csv=Path(tmp) / f"{site}.csv", check=check), check.id_day)
        t_plant = ep.plant_cabin(d, P.cabin, ep.drivers(d, check), check.body)
        amb = float(d.t_amb_C.max())
        rows.append({"site": site, "ambient_max_C": amb, "energyplus_max_C": float(d.t_zone_C.max()),
                     "plant_max_C": float(t_plant.max()), "energyplus_excess_K": float(d.t_zone_C.max()) - amb,
                     "plant_excess_K": float(t_plant.max()) - amb})
soak = pd.DataFrame(rows)
report.save_table(soak, "tab07c_parked_soak", formats={c: ".1f" for c in soak.columns if c != "site"},
                  tex_columns={"site": "Site (20 Jul)", "ambient_max_C": r"ambient max [$^\circ$C]",
                               "energyplus_max_C": r"\EPlus{} max [$^\circ$C]", "plant_max_C": r"plant max [$^\circ$C]",
                               "energyplus_excess_K": r"\EPlus{} excess [K]", "plant_excess_K": "plant excess [K]"})
soak, optics

# %%
report.write_values("energyplus", {
    "EplusPlantAsIsMax": (asis_peak, ".1f"),
    "EplusGlassAbsorptance": (optics["alpha"], ".2f"),
    "EplusSoakPlantExcessMin": (soak.plant_excess_K.min(), ".0f"),
    "EplusSoakPlantExcessMax": (soak.plant_excess_K.max(), ".0f"),
    "EplusSoakEplusExcessMin": (soak.energyplus_excess_K.min(), ".0f"),
    "EplusSoakEplusExcessMax": (soak.energyplus_excess_K.max(), ".0f"),
    "EplusAsIsIdRmse": (r["as_is"]["id_day"], ".2f"),
    "EplusAsIsValRmse": (r["as_is"]["val_day"], ".2f"),
    "EplusReidIdRmse": (r["reidentified"]["id_day"], ".2f"),
    "EplusReidValRmse": (r["reidentified"]["val_day"], ".2f"),
    "EplusZoneMax": (float(d1.t_zone_C.max()), ".1f"),
    "EplusBelowAmbient": (-below, ".1f"),
    "EplusGlazingArea": (ep.glazing_area_m2(), ".2f"),
    "EplusTwoNodeId": (ladder.loc["two_node", "id_day"], ".2f"), "EplusTwoNodeVal": (ladder.loc["two_node", "val_day"], ".2f"),
    "EplusReidAtBound": (len(at_bound), "d"),
})
