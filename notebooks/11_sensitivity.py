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
# # 11 — Sensitivity: +-20 % one at a time, controllers designed on the nominal parameters
# Plant parameters perturb only the plant (the MPC's model and the rule-based thresholds
# stay nominal); guard thresholds perturb only the controllers (the CO2 guard, and the margin
# of the pack guard below its hard limit). Gain of the shielded Sci-ML MPC over the
# rule-based controller under the same perturbation, six scenarios, seed 0. Bars: mean over the
# scenarios; ticks: the worst scenario.
#
# Outputs: `results/tables/tab12_sensitivity.{csv,tex}`, `results/figures/fig11_sensitivity.{pdf,png}`,
# `results/values/sensitivity.tex`.

# %%
import matplotlib.pyplot as plt

from openev import experiments as ex
from openev import metrics, report

sens = ex.load("sensitivity")
g = ex.gains(sens, by=("variant", "scenario"))
g["parameter"] = g.variant.str.partition("*")[0]
g["factor"] = g.variant.str.partition("*")[2].astype(float)
agg = g.groupby(["parameter", "factor", "metric"]).agg(mean_gain_pct=("gain_pct", "mean"),
                                                        min_gain_pct=("gain_pct", "min")).reset_index()
report.save_table(agg, "tab12_sensitivity", formats={"mean_gain_pct": ".1f", "min_gain_pct": ".1f"},
                  tex_columns={"parameter": "parameter", "factor": "factor", "metric": "metric",
                               "mean_gain_pct": "mean gain [\\%]", "min_gain_pct": "min over scenarios [\\%]"})
agg

# %%
params = list(ex.SENSITIVITY_PARAMS + ex.SENSITIVITY_GUARDS)
fig, axes = plt.subplots(1, len(metrics.GAIN_METRICS), figsize=(17, 4.2), sharey=True)
for ax, m in zip(axes, metrics.GAIN_METRICS):
    sub = agg[agg.metric == m]
    for i, p in enumerate(params):
        lo = sub[(sub.parameter == p) & (sub.factor == 0.8)].mean_gain_pct.iloc[0]
        hi = sub[(sub.parameter == p) & (sub.factor == 1.2)].mean_gain_pct.iloc[0]
        ax.barh(i, lo, color="C0", alpha=0.7, label="-20 %" if i == 0 else None)
        ax.barh(i, hi, color="C1", alpha=0.7, left=0, height=0.4, label="+20 %" if i == 0 else None)
        worst = sub[sub.parameter == p].min_gain_pct.min()  # the worst scenario under either factor
        ax.plot(worst, i, "k|", ms=9, mew=1.5, label="worst scenario" if i == 0 else None)
    ax.axvline(0, color="k", lw=0.8)
    ax.set(title=metrics.LABELS[m], xlabel="gain over rule-based [%]")
    ax.grid(alpha=0.3, axis="x")
axes[0].set_yticks(range(len(params)), params, fontsize=7)
axes[0].legend(fontsize=7)
fig.tight_layout()
report.save_figure(fig, "fig11_sensitivity")

# %%
worst = g.groupby(["variant", "metric"]).gain_pct.mean()
cells = ex.sensitivity_cells(sens)  # what gate G11 counts
neg = cells[cells <= 0].reset_index()
n_neg = neg.metric.value_counts()  # the exceptions by metric
report.write_values("sensitivity", {"SensVariants": (g.variant.nunique(), "d"),
                                    "SensCells": (int(len(cells)), "d"), "SensCellsPositive": (int((cells > 0).sum()), "d"),
                                    "SensCellsNegativeGrad": (int(n_neg.get("grad_mean_K", 0)), "d"),
                                    "SensCellsNegativeComfort": (int(n_neg.get("comfort_rmse", 0)), "d"),
                                    "SensWorstMeanGain": (float(worst.min()), ".1f"),
                                    "SensWorstCellGain": (float(cells.min()), ".2f"),
                                    "SensPositive": (int((worst > 0).sum()), "d"),
                                    "SensComparisons": (int(len(worst)), "d")})
worst.sort_values().head(10)
