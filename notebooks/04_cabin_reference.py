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
# # 04 — Three-node cabin vs an 8-node reference cabin
# The 8-node reference (front/rear air, glazing, roof, doors, dashboard, seats, floor; each
# outside-facing surface with its own exterior) is reduced to the plant's three-node cabin (air,
# interior, envelope): capacities by sums, the solar split, the inside couplings and the forced
# outside convection identified on the hot soak and the scenario-A pull-down. The scenario-E
# pull-down is held out. A one-node cabin identified the same way is the baseline.
#
# Outputs: `results/tables/tab05_cabin_reference.{csv,tex}`, `results/tables/tab05b_cabin_nodes.{csv,tex}`,
# `results/tables/tab05c_cabin_reduction.csv`, `results/figures/fig05_cabin_reference.{pdf,png}`,
# `results/values/cabin_reference.tex`.

# %%
import numpy as np
import pandas as pd

from openev import report
from openev.params import PlantParams
from openev.units import k_to_c
from openev.validation import cabin_reference as rc

P = PlantParams()
cases = rc.cases(P)
id_cases = [c for c in cases if c.key in rc.ID_CASES]
nodes = rc.table(rc.build())
report.save_table(nodes, "tab05b_cabin_nodes", formats={c: ".1f" for c in nodes.columns if c != "node"},
                  tex_columns={"node": "Node", "c_kJ_K": "$C$ [kJ/K]", "g_front_W_K": "to front air [W/K]",
                               "g_rear_W_K": "to rear air [W/K]", "a_ext_m2": r"outside [m$^2$]",
                               "solar_pct": r"transmitted sun [\%]", "body_sun_pct": r"body sun [\%]"})
nodes

# %% [markdown]
# ## Reduction: identified three-node parameters against the plant's defaults

# %%
ident = rc.identify_plant_cabin(id_cases, P)
one = rc.identify_one_node(id_cases, P)
red = pd.DataFrame([{"parameter": k, "identified": v, "plant_default": getattr(P.cabin, k),
                     "lower": ident["lower"][k], "upper": ident["upper"][k]} for k, v in ident["values"].items()])
report.save_table(red, "tab05c_cabin_reduction", formats={c: ".4g" for c in red.columns if c != "parameter"})
red, one

# %%
res = [rc.compare(c, P, one) for c in cases]
conv = {c.key: rc.convergence(c, P) for c in cases}
tab = pd.DataFrame([{"case": r["label"], "use": "identification" if r["identification"] else "held out",
                     "rmse_plant_K": r["rmse_plant_K"], "rmse_one_node_K": r["rmse_one_node_K"],
                     "reduction_pct": 100 * (1 - r["rmse_plant_K"] / r["rmse_one_node_K"]),
                     "front_rear_max_K": r["front_rear_max_K"], "convergence_K": conv[r["case"]]} for r in res])
report.save_table(tab, "tab05_cabin_reference",
                  formats={"rmse_plant_K": ".2f", "rmse_one_node_K": ".2f", "reduction_pct": ".0f",
                           "front_rear_max_K": ".1f", "convergence_K": ".1e"},
                  tex_columns={"case": "Case", "use": "Use", "rmse_plant_K": "three-node RMSE [K]",
                               "rmse_one_node_K": "one-node RMSE [K]", "reduction_pct": r"reduction [\%]",
                               "front_rear_max_K": "front/rear max [K]", "convergence_K": "hold halved [K]"})
tab

# %%
fig, axes = report.figure(2, 3, height_in=3.6, sharex="col", gridspec_kw={"height_ratios": [3, 1.3]})
for j, r in enumerate(res):
    tr = r["trajectories"]
    t = np.arange(len(tr["ref_air"])) / (3600 if r["case"] == "soak" else 60)
    ax = axes[0, j]
    ax.plot(t, k_to_c(tr["ref"][:, 0]), color="0.6", lw=0.8, label="8-node front air")
    ax.plot(t, k_to_c(tr["ref"][:, 1]), color="0.6", lw=0.8, ls="--", label="8-node rear air")
    ax.plot(t, k_to_c(tr["ref_air"]), "k", lw=1.6, label="8-node mean air")
    ax.plot(t, k_to_c(tr["plant"][:, 0]), "C0", lw=1.5, label="three-node (plant)")
    ax.plot(t, k_to_c(tr["one_node"]), "C3", lw=1.0, label="one-node")
    ax.set(title=r["label"].replace(" (", "\n(") + (" [held out]" if not r["identification"] else ""))
    if j == 0:
        ax.set_ylabel(r"$T_{cab}$ [$^\circ$C]")
    axes[1, j].plot(t, tr["plant"][:, 0] - tr["ref_air"], "C0", label="three-node")
    axes[1, j].plot(t, tr["one_node"] - tr["ref_air"], "C3", label="one-node")
    axes[1, j].axhline(0, color="k", lw=0.5)
    axes[1, j].set(xlabel="time [h]" if r["case"] == "soak" else "time [min]", ylabel="error [K]" if j == 0 else "")
    for ax in axes[:, j]:
        ax.grid(alpha=0.3)
axes[0, 1].legend(loc="upper right")
fig.tight_layout()
report.save_figure(fig, "fig05_cabin_reference")

# %%
by = {r["case"]: r for r in res}
report.write_values("cabin_reference", {
    "CabinPlantRmseWorst": (max(r["rmse_plant_K"] for r in res), ".2f"),
    "CabinPlantRmseHeldOut": (by["pulldown_E"]["rmse_plant_K"], ".2f"),
    "CabinPlantRmseSoak": (by["soak"]["rmse_plant_K"], ".2f"),
    "CabinOneNodeRmseBest": (min(r["rmse_one_node_K"] for r in res), ".2f"),
    "CabinReductionPctMin": (min(100 * (1 - r["rmse_plant_K"] / r["rmse_one_node_K"]) for r in res), ".0f"),
    "CabinFrontRearMax": (max(r["front_rear_max_K"] for r in res), ".1f"),
    "CabinConvergence": (max(conv.values()), ".1e"),
    "CabinOneNodeC": (one["c_J_K"] / 1e3, ".1f"),
    "CabinOneNodeUA": (one["ua_W_K"], ".1f"),
    "CabinOneNodeBodySun": (100 * one["f_body"], ".0f"),
})
