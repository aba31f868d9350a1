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
# # 09 — Main result: shielded Sci-ML MPC vs rule-based, six scenarios x 15 seeds
# Paired by seed (same disturbances and forecasts for both controllers). For each of the
# 30 scenario x metric pairs: the mean gain over the rule-based controller, a paired
# two-sided Wilcoxon signed-rank test, the rank-biserial correlation, and Holm's correction
# over the 30 (pingouin). Reads `results/runs/main.csv` (`make experiments`).
#
# Outputs: `results/tables/tab10_main_gains.{csv,tex}`, `results/tables/tab10b_main_kpis.{csv,tex}`,
# `results/figures/fig09_main_gains.{pdf,png}`, `results/values/closed_loop.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import experiments as ex, metrics, report, scenarios

runs = ex.load("main")
g = ex.gains(runs)
st = ex.statistics(g)
st["label"] = st.metric.map(metrics.LABELS)
report.save_table(st, "tab10_main_gains", display=st[["scenario", "label", "n", "mean_gain_pct", "min_gain_pct",
                                                      "rbc", "p_holm"]],
                  formats={"mean_gain_pct": ".1f", "min_gain_pct": ".1f", "rbc": ".2f", "p_holm": ".1e"},
                  tex_columns={"scenario": "scenario", "label": "metric", "n": "seeds",
                               "mean_gain_pct": "mean gain [\\%]", "min_gain_pct": "min gain [\\%]",
                               "rbc": "$r_{rb}$", "p_holm": "$p_{Holm}$"}, raw_latex=("label",))
st

# %%
kpi = runs.groupby(["scenario", "controller"])[list(metrics.ALL_METRICS)].mean().reset_index()
report.save_table(kpi, "tab10b_main_kpis", formats={m: ".3f" for m in metrics.ALL_METRICS})
kpi

# %%
order = list(scenarios.SCENARIOS)
fig, axes = plt.subplots(1, len(metrics.GAIN_METRICS), figsize=(16, 3.6), sharey=False)
for ax, m in zip(axes, metrics.GAIN_METRICS):
    sub = g[g.metric == m]
    data = [sub[sub.scenario == s].gain_pct.to_numpy() for s in order]
    ax.boxplot(data, tick_labels=order, showfliers=True)
    ax.axhline(0, color="k", lw=0.8)
    means = [d.mean() for d in data]
    ax.scatter(np.arange(1, len(order) + 1), means, color=["C0" if v > 0 else "C3" for v in means], zorder=3, s=18)
    ax.set(title=metrics.LABELS[m], ylabel="gain over rule-based [%]")
    ax.tick_params(axis="x", rotation=45)
    ax.grid(alpha=0.3)
fig.suptitle("Shielded Sci-ML MPC vs rule-based, 15 paired seeds per scenario (dots: means; red: negative)", fontsize=10)
fig.tight_layout()
report.save_figure(fig, "fig09_main_gains")

# %%
pos = int((st.mean_gain_pct > 0).sum())
sig = int(((st.p_holm < 0.01) & (st.rbc == 1.0)).sum())
real = st[st.scenario == "REAL_hot"].set_index("metric")
vals = {"MainComparisons": (len(st), "d"), "MainPositive": (pos, "d"), "MainSignificant": (sig, "d"),
        "MainSeeds": (len(ex.MAIN_SEEDS), "d"),
        "MainViolationsMpc": (float(runs[runs.controller == "mpc"].violation_s.sum()), ".0f"),
        "MainShieldPct": (float(runs[runs.controller == "mpc"].shield_pct.mean()), ".1f"),
        "MainWorstGain": (float(st.mean_gain_pct.min()), ".1f"),
        "MainPHolmMax": (float(st.p_holm.max()), ".1e"),
        # per-seed gains that are not positive (they break a cell's unanimity), and the worst of them
        "MainSeedGainsNotPositive": (int((g.gain_pct <= 0).sum()), "d"), "MainSeedGains": (len(g), "d"),
        "MainWorstSeedGain": (float(g.gain_pct.min()), ".1f")}
for m, name in (("energy_kWh", "Energy"), ("comfort_rmse", "Comfort"), ("co2_max_ppm", "Co"),
                ("grad_mean_K", "Grad"), ("health_pct", "Health")):
    vals[f"RealHotGain{name}"] = (real.loc[m, "mean_gain_pct"], ".1f")
report.write_values("closed_loop", vals)
vals
