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
# Gains are against the rule-based controller of the main experiment on the same seeds.
#
# Outputs: `results/tables/tab11_ablation.{csv,tex}`, `results/figures/fig10_ablation.{pdf,png}`,
# `results/values/ablation.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import experiments as ex
from openev import metrics, report

abl, main = ex.load("ablation"), ex.load("main")
rb = main[(main.controller == "rule_based") & main.seed.isin(ex.ABLATION_SEEDS)]
rows = []
for model in ex.MODELS:
    g = ex.gains(pd.concat([rb, abl[abl.model == model]]), candidate=("mpc", model))
    for m in metrics.GAIN_METRICS:
        rows.append({"model": model, "metric": m, "mean_gain_pct": g[g.metric == m].gain_pct.mean(),
                     "positive_of_6": int((g[g.metric == m].groupby("scenario").gain_pct.mean() > 0).sum())})
tab = pd.DataFrame(rows)
wide = tab.pivot(index="model", columns="metric", values="mean_gain_pct").loc[list(ex.MODELS)].reset_index()
report.save_table(tab, "tab11_ablation", display=wide, formats={m: ".1f" for m in metrics.GAIN_METRICS},
                  tex_columns={"model": "prediction model"} | {m: metrics.LABELS[m] + " [\\%]" for m in metrics.GAIN_METRICS})
wide

# %%
fig, ax = plt.subplots(figsize=(9, 3.6))
w = 0.16
for i, model in enumerate(ex.MODELS):
    v = wide.set_index("model").loc[model, list(metrics.GAIN_METRICS)].to_numpy(dtype=float)
    ax.bar(np.arange(len(v)) + (i - 2) * w, v, w, label=model)
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(np.arange(len(metrics.GAIN_METRICS)), [metrics.LABELS[m] for m in metrics.GAIN_METRICS])
ax.set_ylabel("mean gain over rule-based [%]")
ax.legend(fontsize=8, ncol=5)
ax.grid(alpha=0.3, axis="y")
fig.tight_layout()
report.save_figure(fig, "fig10_ablation")

# %%
mean_all = tab.groupby("model").mean_gain_pct.mean()
n_pos = tab.groupby("model").positive_of_6.sum()  # scenario x metric means improved, of 30
report.write_values("ablation", {f"Abl{m.capitalize()}MeanGain": (mean_all[m], ".1f") for m in ex.MODELS}
                    | {f"Abl{m.capitalize()}Positive": (int(n_pos[m]), "d") for m in ex.MODELS}
                    | {"AblCells": (len(metrics.GAIN_METRICS) * main.scenario.nunique(), "d"),
                       "AblSeeds": (len(ex.ABLATION_SEEDS), "d")})
mean_all
