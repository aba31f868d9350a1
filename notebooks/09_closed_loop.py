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
# `results/values/closed_loop.tex`, `results/values/heldout.tex`, `results/values/closed_loop_prior.tex`.
# Every table and macro that follows from the runs alone comes from `openev.derived` (gate G13
# re-derives them from the committed runs and compares).

# %%
import numpy as np
import pandas as pd

from openev import control, derived, episode, metrics, report, scenarios
from openev import experiments as ex
from openev.params import PlantParams

runs = ex.load("main")
main = derived.closed_loop(runs)  # tables and macros from the committed runs alone (G13 re-derives them)
report.write_rendered(main.outputs)
g, st = main.frames["gains"], main.frames["tab10_main_gains"]
st

# %%
main.frames["tab10b_main_kpis"]

# %%
order = list(scenarios.SCENARIOS)
fig, axes = report.figure(2, 3, height_in=4.8)
axes = axes.ravel()
for i, (ax, m) in enumerate(zip(axes, metrics.GAIN_METRICS)):
    sub = g[g.metric == m]
    data = [sub[sub.scenario == s].gain_pct.to_numpy() for s in order]
    ax.boxplot(data, tick_labels=[s.replace("REAL_", "real ") for s in order], showfliers=True,
               flierprops={"markersize": 3}, medianprops={"color": "0.3"})
    ax.axhline(0, color="k", lw=0.8)
    means = [d.mean() for d in data]
    ax.scatter(np.arange(1, len(order) + 1), means, color=["C0" if v > 0 else "C3" for v in means], zorder=3, s=10)
    ax.set(title=metrics.LABELS[m], ylabel="gain over rule-based [%]" if i % 3 == 0 else "")
    ax.tick_params(axis="x", rotation=45)
    ax.grid(alpha=0.3)
axes[-1].axis("off")
axes[-1].text(0.0, 0.5, f"shielded Sci-ML MPC vs rule-based,\n{len(ex.MAIN_SEEDS)} paired seeds per scenario\n\n"
              "boxes: per-seed gains\ndots: means (red: negative)", va="center", fontsize=7)
fig.tight_layout()
report.save_figure(fig, "fig09_main_gains")

# %%
main.frames["values:closed_loop"]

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
ho = derived.heldout(runs, held)
report.write_rendered(ho.outputs)
prior_gain, sel_gain = ho.frames["prior_gain"].gain_pct, ho.frames["selected_gain"].gain_pct
rb_eval = runs[(runs.scenario == SCEN) & (runs.controller == "rule_based")]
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
ho.frames["tab10e_heldout"]


# %%
def sigma_cab(f):
    req = (1.0 - f.s_batt) * f.cop * f.p_comp_W * P.heat_pump.eta_cab
    return np.where(req > 1.0, f.q_cab_hvac_W.abs() / np.maximum(req, 1.0), np.nan)


def smooth(a):
    """One-minute running mean of a 1 s series."""
    return pd.Series(np.asarray(a, dtype=float)).rolling(60, min_periods=1).mean()


mid = {}
fig, axes = report.figure(2, 2, height_in=4.4, sharex=True)
axes = axes.ravel()
reader = {"heat_floor": "MPC before the baseline proposal", "selected": "MPC with it (the paper's)"}
for f, name, ls in ((close["heat_floor"], "heat_floor", "--"), (close["selected"], "selected", "-"),
                    (rb_frame, "rule_based", ":")):
    t = f.time_s.to_numpy() / 60.0
    w = (f.time_s >= P.guards.pulldown_s) & (f.time_s <= 0.5 * f.time_s.max())
    sig = sigma_cab(f)
    mid[name] = {"comp": f.u_comp[w].mean(), "blow": f.u_blow[w].mean(), "share": f.s_batt[w].mean(),
                 "sigma": float(np.nanmean(sig[w.to_numpy()]))}
    label = "rule-based" if name == "rule_based" else \
        f"{reader[name]}, energy gain {(prior_gain if name == 'heat_floor' else sel_gain)[sd_loss]:+.1f} %"
    for i, (ax, y, title) in enumerate(zip(axes, (f.u_comp, f.u_blow, f.s_batt, sig),
                                           ("compressor command", "blower command", "pack share $s_{batt}$",
                                            r"cabin-side delivery $\sigma_{cab}$"))):
        ax.plot(t, smooth(y), ls, lw=1.0, label=label)
        ax.set(title=title, xlabel="time [min]" if i >= 2 else "")
        ax.grid(alpha=0.3)
for ax in axes:
    ax.axvspan(P.guards.pulldown_s / 60.0, 0.5 * t.max(), color="0.9", zorder=0)
axes[0].legend(fontsize=6)
fig.suptitle(f"{scenarios.get(SCEN).label}, seed {sd_loss} (1-min means; shaded: pull-down end to mid-trip)")
fig.tight_layout()
report.save_figure(fig, "fig09b_baseline_proposal")
p_, s_, r_ = mid["heat_floor"], mid["selected"], mid["rule_based"]


report.write_values("closed_loop_prior", {  # from the re-run trajectories (the macros from the runs: heldout.tex)
    "PriorCompMid": (p_["comp"], ".2f"), "SelectedCompMid": (s_["comp"], ".2f"),
    "PriorBlowMid": (p_["blow"], ".2f"), "SelectedBlowMid": (s_["blow"], ".2f"),
    "PriorShareMid": (p_["share"], ".3f"), "SelectedShareMid": (s_["share"], ".3f"),
    "PriorSigmaMid": (p_["sigma"], ".2f"), "SelectedSigmaMid": (s_["sigma"], ".2f"),
    "RuleBasedCompMid": (r_["comp"], ".2f"), "RuleBasedBlowMid": (r_["blow"], ".2f")})
pd.DataFrame(mid)
