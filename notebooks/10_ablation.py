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
# # 10 — Model ablation: the same shielded MPC with five prediction models
# Only the prediction model changes (nominal, black-box, Koopman, Sci-ML, oracle); six
# scenarios x 3 seeds (fewer than the main experiment's 15: the oracle MPC is ~5x slower).
# Gains are against the tuned rule-based baseline of the main experiment on the same seeds.
# The second part is the information-parity ablation: the paper's MPC without a preview (a
# persistence forecast: what is measured now, held over the horizon) and with a state estimate
# (an extended Kalman filter on the nominal model from five noisy sensors, `control.estimator`)
# instead of the true plant state, seeds 0-4.
#
# Outputs: `results/tables/tab11_ablation.{csv,tex}`, `results/tables/tab11b_information.{csv,tex}`,
# `results/figures/fig10_ablation.{pdf,png}`, `results/values/{ablation,information}.tex`.

# %%
import numpy as np

from openev import derived, metrics, report
from openev import experiments as ex

abl = derived.ablation(ex.load("ablation"), ex.load("main"))  # from the committed runs alone (G13 re-derives it)
report.write_rendered(abl.outputs)
wide = abl.frames["wide"]
wide

# %%
fig, ax = report.figure(height_in=2.8)
w = 0.16
for i, model in enumerate(ex.MODELS):
    v = wide.set_index("model").loc[model, list(metrics.GAIN_METRICS)].to_numpy(dtype=float)
    ax.bar(np.arange(len(v)) + (i - 2) * w, v, w, label=model)
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(np.arange(len(metrics.GAIN_METRICS)), [metrics.LABELS[m] for m in metrics.GAIN_METRICS])
ax.set_ylabel("mean gain over the tuned baseline [%]")
ax.legend(ncol=5, loc="upper center", bbox_to_anchor=(0.5, 1.18))
ax.grid(alpha=0.3, axis="y")
fig.tight_layout()
report.save_figure(fig, "fig10_ablation")

# %%
abl.frames["values:ablation"]

# %% [markdown]
# ## Information parity (seeds 0-4)

# %%
abl.frames["information"]

# %%
abl.frames["values:information"]
