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
# `results/tables/tab10e_heldout.{csv,tex}`, `results/figures/fig09_main_gains.{pdf,png}`,
# `results/figures/fig09b_baseline_proposal.{pdf,png}`,
# `results/values/closed_loop.tex`, `results/values/closed_loop_prior.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import control, episode, metrics, report, scenarios
from openev import experiments as ex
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
# ## The loss that prompted the last design step, and fresh seeds
# The design before the last step (`heat_floor`, without the baseline proposal) was the one
# first evaluated on these seeds; its runs are in `results/runs/heldout.csv` (`make
# experiments`).  Its one per-seed loss, on the long mixed trip's energy, prompted the last
# step, so the evaluation seeds are no longer blind to that step.  The same file therefore
# holds both designs and the rule-based controller on 30 seeds (200-229) that no design step
# saw, on that scenario and every metric.

# %%
P = PlantParams()
held = ex.load("heldout")
SCEN, PRIOR, METRIC = ex.HELDOUT_SCENARIO, f"design:{ex.HELDOUT_PRIOR}", "energy_kWh"


def design_gains(rb, mpc_runs, variant):
    """Per-seed gains of the MPC design ``variant`` over the rule-based runs ``rb`` (paired by seed)."""
    cand = mpc_runs[(mpc_runs.controller == "mpc") & (mpc_runs.variant == variant)].assign(variant="nominal")
    return ex.gains(pd.concat([rb, cand]))


rb_eval = runs[(runs.scenario == SCEN) & (runs.controller == "rule_based")]
rb_held = held[held.controller == "rule_based"]
sets = {("heat_floor", "evaluation"): design_gains(rb_eval, held[held.seed.isin(ex.MAIN_SEEDS)], PRIOR),
        ("selected", "evaluation"): g[g.scenario == SCEN],
        ("heat_floor", "held-out"): design_gains(rb_held, held, PRIOR),
        ("selected", "held-out"): design_gains(rb_held, held, "nominal")}
rows = []
for (design, seed_set), gd in sets.items():
    for m, grp in gd.groupby("metric", sort=False):
        rows.append({"design": design, "seeds": seed_set, "n": len(grp), "metric": m, "label": metrics.LABELS[m],
                     "mean_gain_pct": grp.gain_pct.mean(), "min_gain_pct": grp.gain_pct.min(),
                     "not_positive": int((grp.gain_pct <= 0).sum())})
ho = pd.DataFrame(rows)
report.save_table(ho, "tab10e_heldout", display=ho[["design", "seeds", "n", "label", "mean_gain_pct", "min_gain_pct",
                                                    "not_positive"]],
                  formats={"mean_gain_pct": ".1f", "min_gain_pct": ".1f"},
                  tex_columns={"design": "design", "seeds": "seeds", "n": "n", "label": "metric",
                               "mean_gain_pct": "mean gain [\\%]", "min_gain_pct": "min gain [\\%]",
                               "not_positive": "seeds $\\le 0$"}, raw_latex=("label",))
ho_i = ho.set_index(["design", "seeds", "metric"])
prior_gain = sets[("heat_floor", "evaluation")].query("metric == @METRIC").set_index("seed").gain_pct
sel_gain = sets[("selected", "evaluation")].query("metric == @METRIC").set_index("seed").gain_pct
sd_loss = int(prior_gain.idxmin())
# the loss seed's trajectories under both designs, re-run (each checked against its committed run)
close = {}
for name, variant, committed in (("heat_floor", PRIOR, held), ("selected", "nominal", runs)):
    r = ex.Run("main", SCEN, "mpc", "sciml", variant, sd_loss)
    (frame, k), = episode.run_episodes(scenarios.get(SCEN), [ex.make_controller(r)], [sd_loss],
                                       forecasters=[control.Forecaster(horizon=control.MPCConfig().horizon)])
    row = committed[(committed.scenario == SCEN) & (committed.controller == "mpc") & (committed.variant == variant)
                    & (committed.seed == sd_loss)]
    assert len(row) == 1 and abs(k[METRIC] / float(row[METRIC].iloc[0]) - 1.0) < 1e-9, name
    close[name] = frame
rb_frame, rb_k = episode.run_episode(scenarios.get(SCEN), control.RuleBased(), sd_loss)
assert abs(rb_k[METRIC] / float(rb_eval[rb_eval.seed == sd_loss][METRIC].iloc[0]) - 1.0) < 1e-9
ho


# %%
def sigma_cab(f):
    req = (1.0 - f.s_batt) * f.cop * f.p_comp_W * P.heat_pump.eta_cab
    return np.where(req > 1.0, f.q_cab_hvac_W.abs() / np.maximum(req, 1.0), np.nan)


def smooth(a):
    """One-minute running mean of a 1 s series."""
    return pd.Series(np.asarray(a, dtype=float)).rolling(60, min_periods=1).mean()


mid = {}
fig, axes = plt.subplots(1, 4, figsize=(16, 3.4), sharex=True)
for f, name, ls in ((close["heat_floor"], "heat_floor", "--"), (close["selected"], "selected", "-"),
                    (rb_frame, "rule_based", ":")):
    t = f.time_s.to_numpy() / 60.0
    w = (f.time_s >= P.guards.pulldown_s) & (f.time_s <= 0.5 * f.time_s.max())
    sig = sigma_cab(f)
    mid[name] = {"comp": f.u_comp[w].mean(), "blow": f.u_blow[w].mean(), "share": f.s_batt[w].mean(),
                 "sigma": float(np.nanmean(sig[w.to_numpy()]))}
    label = "rule-based" if name == "rule_based" else \
        f"MPC {name} (energy gain {(prior_gain if name == 'heat_floor' else sel_gain)[sd_loss]:+.1f} %)"
    for ax, y, title in zip(axes, (f.u_comp, f.u_blow, f.s_batt, sig),
                            ("compressor command", "blower command", "pack share s", "cabin-side delivery sigma")):
        ax.plot(t, smooth(y), ls, lw=1.0, label=label)
        ax.set(title=title, xlabel="time [min]")
        ax.grid(alpha=0.3)
for ax in axes:
    ax.axvspan(P.guards.pulldown_s / 60.0, 0.5 * t.max(), color="0.9", zorder=0)
axes[0].legend(fontsize=7)
fig.suptitle(f"Scenario {SCEN}, seed {sd_loss}: the MPC without the baseline proposal (heat_floor), "
             "with it, and the rule-based controller "
             "(1-min means; shaded: pull-down end to mid-trip)", fontsize=10)
fig.tight_layout()
report.save_figure(fig, "fig09b_baseline_proposal")
p_, s_, r_ = mid["heat_floor"], mid["selected"], mid["rule_based"]


def cell(design, seed_set, col, metric=METRIC):
    return ho_i.loc[(design, seed_set, metric), col]


report.write_values("closed_loop_prior", {
    "PriorLossSeed": (sd_loss, "d"), "PriorLossGain": (float(prior_gain.min()), ".1f"),
    "PriorNotPositive": (int((prior_gain <= 0).sum()), "d"),
    "SelectedLossSeedGain": (float(sel_gain[sd_loss]), ".1f"),
    "PriorCompMid": (p_["comp"], ".2f"), "SelectedCompMid": (s_["comp"], ".2f"),
    "PriorBlowMid": (p_["blow"], ".2f"), "SelectedBlowMid": (s_["blow"], ".2f"),
    "PriorShareMid": (p_["share"], ".3f"), "SelectedShareMid": (s_["share"], ".3f"),
    "PriorSigmaMid": (p_["sigma"], ".2f"), "SelectedSigmaMid": (s_["sigma"], ".2f"),
    "RuleBasedCompMid": (r_["comp"], ".2f"), "RuleBasedBlowMid": (r_["blow"], ".2f"),
    "HeldoutSeeds": (len(ex.HELDOUT_SEEDS), "d"), "HeldoutSeedFirst": (min(ex.HELDOUT_SEEDS), "d"),
    "HeldoutSeedLast": (max(ex.HELDOUT_SEEDS), "d"),
    "HeldoutSelectedNotPositive": (int(ho[(ho.design == "selected") & (ho.seeds == "held-out")].not_positive.sum()), "d"),
    "HeldoutPriorNotPositive": (int(ho[(ho.design == "heat_floor") & (ho.seeds == "held-out")].not_positive.sum()), "d"),
    "HeldoutSelectedEnergyMin": (float(cell("selected", "held-out", "min_gain_pct")), ".1f"),
    "HeldoutPriorEnergyMin": (float(cell("heat_floor", "held-out", "min_gain_pct")), ".1f"),
    "HeldoutSelectedEnergyMean": (float(cell("selected", "held-out", "mean_gain_pct")), ".1f"),
    "HeldoutPriorEnergyMean": (float(cell("heat_floor", "held-out", "mean_gain_pct")), ".1f"),
    "HeldoutCells": (int(((ho.design == "selected") & (ho.seeds == "held-out")).sum()), "d")})
pd.DataFrame(mid)
