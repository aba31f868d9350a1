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
# Sci-ML MPC and the rule-based controller close the loop on the FMU in all six scenarios
# (seed 0), and the gains are compared with the same runs on the Python plant.
#
# Outputs: `results/tables/tab02_fmu_gains.{csv,tex}`, `results/tables/tab02b_fmu_crosscheck.{csv,tex}`,
# `results/figures/fig12_fmu_gains.{pdf,png}`, `results/values/fmu.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import control, episode, fmu, metrics, models, report, scenarios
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
predictors = models.load_all(P)
rows = []
for key in scenarios.SCENARIOS:
    sc = scenarios.get(key)
    for name, make in (("rule_based", control.RuleBased), ("mpc", lambda: control.CEMMPC(predictors["sciml"]))):
        plant_fmu = fmu.FMUPlant(P)
        try:
            _, k = episode.run_episode(sc, make(), 0, plant_model=plant_fmu, params=P,
                                       forecaster=control.Forecaster())
        finally:
            plant_fmu.close()
        rows.append({"scenario": key, "controller": name, **k})
runs_fmu = pd.DataFrame(rows).assign(seed=0, variant="nominal",
                                     model=lambda f: np.where(f.controller == "mpc", "sciml", ""))
g_fmu = ex.gains(runs_fmu).set_index(["scenario", "metric"]).gain_pct
main = ex.load("main")
g_py = ex.gains(main[main.seed == 0]).set_index(["scenario", "metric"]).gain_pct
tab = pd.DataFrame([{"scenario": s, "metric": m, "gain_fmu_pct": v, "gain_python_pct": g_py[(s, m)],
                     "gap_pct_points": v - g_py[(s, m)]} for (s, m), v in g_fmu.items()])
wide = tab.pivot(index="scenario", columns="metric", values="gain_fmu_pct")[list(metrics.GAIN_METRICS)]
wide = wide.loc[list(scenarios.SCENARIOS)].reset_index()
report.save_table(tab, "tab02_fmu_gains", display=wide, formats={m: ".1f" for m in metrics.GAIN_METRICS},
                  tex_columns={"scenario": "scenario"} | {m: metrics.LABELS[m] + " [\\%]" for m in metrics.GAIN_METRICS})
wide

# %%
fig, ax = plt.subplots(figsize=(10, 3.8))
w = 0.14
keys = list(scenarios.SCENARIOS)
for i, m in enumerate(metrics.GAIN_METRICS):
    v = wide.set_index("scenario").loc[keys, m].to_numpy()
    ax.bar(np.arange(len(keys)) + (i - 2) * w, v, w, label=metrics.LABELS[m])
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(np.arange(len(keys)), keys)
ax.set_ylabel("gain over rule-based on the FMU [%]")
ax.legend(fontsize=8, ncol=5)
ax.grid(alpha=0.3, axis="y")
fig.tight_layout()
report.save_figure(fig, "fig12_fmu_gains")

# %%
report.write_values("fmu", {
    "FmuPositive": (int((tab.gain_fmu_pct > 0).sum()), "d"), "FmuComparisons": (len(tab), "d"),
    "FmuMinGain": (float(tab.gain_fmu_pct.min()), ".1f"),
    "FmuMaxGap": (float(tab.gap_pct_points.abs().max()), ".1f"),
    "FmuMedianGap": (float(tab.gap_pct_points.abs().median()), ".1f"),
    "FmuCabinRmse": (float(xc.loc[xc.check == "cabin air vs 8-node reference", "rmse"].iloc[0]), ".3f"),
    "FmuBatteryRmse": (float(xc.loc[xc.check == "pack temperature vs two-state plant", "rmse"].iloc[0]), ".3f"),
    "FmuViolations": (float(runs_fmu[runs_fmu.controller == "mpc"].violation_s.sum()), ".0f"),
})
tab
