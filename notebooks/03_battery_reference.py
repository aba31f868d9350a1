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
# # 03 — Two-state battery vs a converged N-layer reference
# Each scenario's battery load (the plant under `experiments.cases.BATTERY_U`, seed 0)
# drives the plant's two-state battery and the N-layer conduction reference. The
# reference's mesh and time step are refined until T_batt and the core temperature change
# by less than 0.01 °C; the two-state model is then scored against the finest mesh.
#
# Outputs: `results/tables/tab04_battery_reference.{csv,tex}`,
# `results/tables/tab04b_battery_convergence.csv`, `results/figures/fig04_battery_reference.{pdf,png}`,
# `results/values/battery_reference.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import report, scenarios
from openev.experiments import cases
from openev.params import PlantParams
from openev.units import k_to_c
from openev.validation import battery_reference as rb

P = PlantParams()
loads = {k: cases.battery_load(sc, 0, P) for k, sc in scenarios.SCENARIOS.items()}

# %%
conv = pd.DataFrame([dict(scenario=k, **r) for k, (inp, t0) in loads.items() for r in rb.convergence(inp, t0, P)])
report.save_table(conv, "tab04b_battery_convergence")
conv.pivot(index="refinement", columns="scenario", values="dT_core_max_K")

# %%
rows = []
for k, (inp, t0) in loads.items():
    rows.append(dict(scenario=scenarios.get(k).label, **rb.compare(inp, t0, P, n_nodes=rb.MESHES[-1])))
cmp = pd.DataFrame(rows)
report.save_table(cmp, "tab04_battery_reference",
                  formats={c: ".4f" for c in cmp.columns if c != "scenario"},
                  tex_columns={"scenario": "Scenario", "rmse_t_batt_K": r"$T_{batt}$ RMSE [K]",
                               "rmse_t_surf_K": r"$T_{surf}$ RMSE [K]", "rmse_t_core_K": r"$T_{core}$ RMSE [K]",
                               "rmse_gradient_K": r"$\Delta T$ RMSE [K]",
                               "hotspot_over_core_mean_K": "mid-plane over mean core [K]"})
cmp

# %%
k = "E"
inp, t0 = loads[k]
two = rb.simulate_two_state(inp, t0, P)
refs = {n: rb.simulate_n_node(inp, t0, P, n) for n in (1, 4, 64)}
t = np.arange(len(two)) / 60
fig, axes = plt.subplots(1, 3, figsize=(14, 3.6))
axes[0].plot(t, k_to_c(rb.observed_temperature(two, P.battery)), "k", lw=2, label="two-state")
for n, s in refs.items():
    axes[0].plot(t, k_to_c(rb.observed_temperature(s, P.battery)), "--", lw=1, label=f"{n} layers")
axes[1].plot(t, two[:, 0] - two[:, 1], "k", lw=2, label="two-state core - surface")
for n, s in refs.items():
    axes[1].plot(t, s[:, :-1].mean(1) - s[:, -1], "--", lw=1, label=f"{n} layers, mean core - surface")
axes[1].plot(t, refs[64][:, 0] - refs[64][:, -1], ":", color="C3", label="64 layers, mid-plane - surface")
err = [c.dT_core_max_K.to_numpy() for _, c in conv.groupby("scenario", sort=False)]
labels = conv.refinement.unique()
for kk, e in zip(conv.scenario.unique(), err):
    axes[2].semilogy(range(len(e)), e, "o-", label=kk)
axes[2].axhline(rb.TOL_CONVERGED_K, color="k", lw=0.8, ls=":")
axes[2].set_xticks(range(len(labels)), labels, rotation=45, ha="right", fontsize=7)
axes[0].set(xlabel="time [min]", ylabel=r"$T_{batt}$ [$^\circ$C]", title=f"scenario {k}")
axes[1].set(xlabel="time [min]", ylabel="gradient [K]")
axes[2].set(ylabel="max change of mean core T [K]", title="mesh / time-step refinement")
for ax in axes:
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
report.save_figure(fig, "fig04_battery_reference")

# %%
last_mesh = conv[conv.refinement.str.startswith(f"N {rb.MESHES[-2]} ->")]
report.write_values("battery_reference", {
    "BattRefLayers": (rb.MESHES[-1], "d"),
    "BattRefRmseMax": (cmp.rmse_t_batt_K.max(), ".4f"),
    "BattRefGradRmseMax": (cmp.rmse_gradient_K.max(), ".3f"),
    "BattRefSurfRmseMax": (cmp.rmse_t_surf_K.max(), ".3f"),
    "BattRefConvergedChange": (float(last_mesh[["dT_batt_max_K", "dT_core_max_K"]].to_numpy().max()), ".1e"),
    "BattRefHotspotMax": (cmp.hotspot_over_core_mean_K.max(), ".2f"),
})
