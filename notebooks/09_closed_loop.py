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
# `results/figures/fig09_main_gains.{pdf,png}`, `results/figures/fig09b_worst_seed.{pdf,png}`,
# `results/values/closed_loop.tex`, `results/values/closed_loop_worst.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import controllers, episode, experiments as ex, metrics, report, scenarios
from openev.params import PlantParams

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

# %% [markdown]
# ## The worst per-seed gain, up close
# The one cell whose unanimity breaks, re-run with its trajectories: the worst seed against
# the seed with the cell's median gain (same scenario, same MPC).  From the end of the pull-down
# allowance to the middle of the trip: the compressor and blower commands, the pack's share, and how much of its request
# the cabin side of the heat pump delivers (the approach-temperature saturation
# sigma = Q_cab / ((1 - s) COP P_comp eta_cab), 1 = unsaturated).

# %%
P = PlantParams()
worst = g.loc[g.gain_pct.idxmin()]
cell = g[(g.scenario == worst.scenario) & (g.metric == worst.metric)].reset_index(drop=True)
typical = cell.loc[(cell.gain_pct - cell.gain_pct.median()).abs().idxmin()]
seeds = [int(worst.seed), int(typical.seed)]
close_runs = [ex.Run("main", worst.scenario, "mpc", "sciml", "nominal", sd) for sd in seeds]
done = episode.run_episodes(scenarios.get(worst.scenario), [ex.make_controller(r) for r in close_runs], seeds,
                            forecasters=[controllers.Forecaster(horizon=controllers.MPCConfig().horizon) for _ in seeds])
for r, (_, k) in zip(close_runs, done):  # the re-run is the committed run
    committed = runs[(runs.scenario == r.scenario) & (runs.controller == "mpc") & (runs.seed == r.seed)]
    assert abs(k[worst.metric] / float(committed[worst.metric].iloc[0]) - 1.0) < 1e-9, r


def sigma_cab(f):
    req = (1.0 - f.s_batt) * f.cop * f.p_comp_W * P.heat_pump.eta_cab
    return np.where(req > 1.0, f.q_cab_hvac_W.abs() / np.maximum(req, 1.0), np.nan)


def smooth(a):
    """One-minute running mean of a 1 s series."""
    return pd.Series(np.asarray(a, dtype=float)).rolling(60, min_periods=1).mean()


mid = {}
fig, axes = plt.subplots(1, 4, figsize=(16, 3.4), sharex=True)
for (f, _), sd, ls in zip(done, seeds, ("-", "--")):
    t = f.time_s.to_numpy() / 60.0
    w = (f.time_s >= P.guards.pulldown_s) & (f.time_s <= 0.5 * f.time_s.max())
    sig = sigma_cab(f)
    mid[sd] = {"comp": f.u_comp[w].mean(), "blow": f.u_blow[w].mean(), "share": f.s_batt[w].mean(),
               "sigma": float(np.nanmean(sig[w.to_numpy()])), "grad_mK": 1e3 * f.grad_K[w].abs().mean()}
    label = f"seed {sd} ({'worst' if sd == seeds[0] else 'median'} {metrics.LABELS[worst.metric]} gain)"
    for ax, y, name in zip(axes, (f.u_comp, f.u_blow, f.s_batt, sig),
                           ("compressor command", "blower command", "pack share s", "cabin-side delivery sigma")):
        ax.plot(t, smooth(y), ls, lw=1.0, label=label)
        ax.set(title=name, xlabel="time [min]")
        ax.grid(alpha=0.3)
for ax in axes:
    ax.axvspan(P.guards.pulldown_s / 60.0, 0.5 * t.max(), color="0.9", zorder=0)
axes[0].legend(fontsize=7)
fig.suptitle(f"Scenario {worst.scenario}, MPC: the worst seed against the median seed (1-min means; shaded: pull-down end to mid-trip)",
             fontsize=10)
fig.tight_layout()
report.save_figure(fig, "fig09b_worst_seed")
w_, t_ = mid[seeds[0]], mid[seeds[1]]
report.write_values("closed_loop_worst", {
    "WorstSeed": (seeds[0], "d"), "TypicalSeed": (seeds[1], "d"),
    "WorstSeedCompMid": (w_["comp"], ".2f"), "TypicalSeedCompMid": (t_["comp"], ".2f"),
    "WorstSeedBlowMid": (w_["blow"], ".2f"), "TypicalSeedBlowMid": (t_["blow"], ".2f"),
    "WorstSeedShareMid": (w_["share"], ".3f"), "TypicalSeedShareMid": (t_["share"], ".3f"),
    "WorstSeedSigmaMid": (w_["sigma"], ".2f"), "TypicalSeedSigmaMid": (t_["sigma"], ".2f"),
    "WorstSeedGradMid": (w_["grad_mK"], ".0f"), "TypicalSeedGradMid": (t_["grad_mK"], ".0f")})
pd.DataFrame(mid)
