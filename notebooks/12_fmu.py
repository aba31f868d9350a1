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
# # 12 — The independent FMU plant: cross-check and closed loop
# The FMU (FMI 2.0 co-simulation, written in C: 8-node cabin, 8-layer battery, heat pump with
# the capacity split, CO2, RK4) is built by `make fmu` and stepped with FMPy. First, open
# loop against the Python 8-node cabin reference and the plant's battery; then the shielded
# Sci-ML MPC and the rule-based controllers (tuned, and the production default) close the loop on
# the FMU in all six families (seed 0); the MPC's gains over the tuned baseline are compared with
# the same runs on the Python plant.
#
# Outputs: `results/tables/tab02_fmu_gains.{csv,tex}`, `results/tables/tab02b_fmu_crosscheck.{csv,tex}`,
# `results/figures/fig12_fmu_gains.{pdf,png}`, `results/values/fmu.tex`, `results/values/fmu_crosscheck.tex`.

# %%
import numpy as np

from openev import derived, fmu, metrics, report, scenarios
from openev import experiments as ex
from openev.experiments import cases
from openev.params import PlantParams

P = PlantParams()
problems = fmu.validate()
assert not problems, problems
xc = cases.fmu_cross_check(P)
report.save_table(xc, "tab02b_fmu_crosscheck", formats={"rmse": ".3g", "max_abs": ".3g"})
xc

# %%
# the closed loop on the FMU is an experiment of the run engine (`make experiments`: cached,
# results/runs/fmu.csv); the gains follow from its runs alone (G12 and G13 recompute them)
runs_fmu = ex.load("fmu")
fg = derived.fmu(runs_fmu, ex.load("main"))
report.write_rendered(fg.outputs)
tab, wide = fg.frames["tab02_fmu_gains"], fg.frames["wide"]
wide

# %%
fig, ax = report.figure(height_in=2.8)
w = 0.14
keys = list(scenarios.SCENARIOS)
for i, m in enumerate(metrics.GAIN_METRICS):
    v = wide.set_index("scenario").loc[keys, m].to_numpy()
    ax.bar(np.arange(len(keys)) + (i - 2) * w, v, w, label=metrics.LABELS[m])
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(np.arange(len(keys)), [scenarios.get(k).label for k in keys], rotation=20, ha="right")
ax.set_ylabel("gain over the tuned baseline on the FMU [%]")
ax.legend(ncol=5, loc="upper center", bbox_to_anchor=(0.5, 1.18))
ax.grid(alpha=0.3, axis="y")
fig.tight_layout()
report.save_figure(fig, "fig12_fmu_gains")

# %%
report.write_values("fmu_crosscheck", {
    "FmuCabinRmse": (float(xc.loc[xc.check == "cabin air vs 8-node reference", "rmse"].iloc[0]), ".3f"),
    "FmuBatteryRmse": (float(xc.loc[xc.check == "pack temperature vs two-state plant", "rmse"].iloc[0]), ".3f"),
})
tab
