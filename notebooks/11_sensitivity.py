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
# of the pack guard below its hard limit). Gain of the shielded Sci-ML MPC over the tuned
# rule-based baseline under the same perturbation, six families, on fresh seeds 300-301 that
# neither a design step nor the evaluation drew. Bars: mean over the scenarios; ticks: the
# worst scenario.
#
# Outputs: `results/tables/tab12_sensitivity.{csv,tex}`, `results/figures/fig11_sensitivity.{pdf,png}`,
# `results/values/sensitivity.tex`.

# %%

from openev import derived, metrics, report
from openev import experiments as ex

sens = derived.sensitivity(ex.load("sensitivity"))  # from the committed runs alone (G13 re-derives it)
report.write_rendered(sens.outputs)
agg = sens.frames["tab12_sensitivity"]
agg

# %%
params = list(ex.SENSITIVITY_PARAMS + ex.SENSITIVITY_GUARDS)
fig, axes = report.figure(2, 3, height_in=5.6, sharey=True)
axes = axes.ravel()
for k, (ax, m) in enumerate(zip(axes, metrics.GAIN_METRICS)):
    sub = agg[agg.metric == m]
    for i, p in enumerate(params):
        lo = sub[(sub.parameter == p) & (sub.factor == 0.8)].mean_gain_pct.iloc[0]
        hi = sub[(sub.parameter == p) & (sub.factor == 1.2)].mean_gain_pct.iloc[0]
        ax.barh(i + 0.2, lo, height=0.4, color="C0", alpha=0.8, label="parameter -20 %" if i == 0 else None)
        ax.barh(i - 0.2, hi, height=0.4, color="C1", alpha=0.8, label="parameter +20 %" if i == 0 else None)
        worst = sub[sub.parameter == p].min_gain_pct.min()  # the worst scenario under either factor
        ax.plot(worst, i, "k|", ms=6, mew=1.2, label="worst scenario" if i == 0 else None)
    ax.axvline(0, color="k", lw=0.8)
    ax.set(title=metrics.LABELS[m], xlabel="gain over the tuned baseline [%]" if k >= 2 else "")
    ax.grid(alpha=0.3, axis="x")
    ax.set_yticks(range(len(params)), [derived.parameter_label(p) for p in params])
axes[-1].axis("off")
handles, labels = axes[0].get_legend_handles_labels()
axes[-1].legend(handles, labels, loc="center", title="mean gain over six scenarios")
fig.tight_layout()
report.save_figure(fig, "fig11_sensitivity")

# %%
sens.frames["worst"].head(10)
