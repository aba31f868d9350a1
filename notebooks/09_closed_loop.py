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
# # 09 — Main result: shielded Sci-ML MPC vs the tuned rule-based baseline, six families x 15 seeds
# Each seed of a family is a different trip (day and start hour in the family's season window or
# tolerance band, cycles, traffic, occupants, SOC, soak). Paired by seed (same trip, disturbances and
# forecasts for every controller). For each of the 30 scenario x metric pairs: the mean gain over
# the tuned baseline, a paired two-sided Wilcoxon signed-rank test, the rank-biserial correlation,
# and Holm's correction over the 30 (pingouin); the production default is a second row. Then the
# between-seed spread, the energy-comfort fronts and the comparison at equal comfort, the held-out
# families, and what the MPC does differently (from the runs' trajectories).  Reads
# `results/runs/{main,pareto,heldout}.csv` (`make experiments`).
#
# Outputs: `results/tables/tab10_main_gains`, `tab10b_main_kpis`, `tab10g_magnitudes`, `tab10h_spread`,
# `tab10i_fronts`, `tab10j_equal_comfort`, `tab10e_heldout`, `tab10m_mechanism` (`.csv`, `.tex`);
# `results/figures/fig09_main_gains`, `fig09c_fronts`, `fig09d_heldout` (`.pdf`, `.png`);
# `results/values/{closed_loop,pareto,heldout,mechanism}.tex`.  Every table and macro that follows from
# the runs alone comes from `openev.derived` (gate G13 re-derives them from the committed runs).

# %%
import numpy as np
import pandas as pd

from openev import derived, mechanism, metrics, report, scenarios
from openev import experiments as ex
from openev.params import PlantParams

P = PlantParams()
runs = ex.load("main")
main = derived.closed_loop(runs)  # tables and macros from the committed runs alone (G13 re-derives them)
report.write_rendered(main.outputs)
g, st = main.frames["gains"], main.frames["tab10_main_gains"]
st

# %%
main.frames["tab10g_magnitudes"]

# %%
order = list(scenarios.SCENARIOS)
g_default = ex.gains(runs, baseline="rule_based")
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
    dm = [g_default[(g_default.metric == m) & (g_default.scenario == s)].gain_pct.mean() for s in order]
    ax.scatter(np.arange(1, len(order) + 1), dm, marker="x", color="0.4", zorder=3, s=12)
    ax.set(title=metrics.LABELS[m], ylabel="gain over the tuned baseline [%]" if i % 3 == 0 else "")
    ax.tick_params(axis="x", rotation=45)
    ax.grid(alpha=0.3)
axes[-1].axis("off")
axes[-1].text(0.0, 0.5, f"shielded Sci-ML MPC vs the tuned\nrule-based baseline, {len(ex.MAIN_SEEDS)} paired trips\n"
              "per family\n\nboxes: per-seed gains\ndots: means (red: not positive)\n"
              "crosses: mean gain over the\nproduction default", va="center", fontsize=7)
fig.tight_layout()
report.save_figure(fig, "fig09_main_gains")

# %% [markdown]
# ## Seeds that differ: the between-seed spread
# Coefficient of variation (sample standard deviation over the mean) of every KPI across the 15
# trips of each family, per controller.

# %%
main.frames["tab10h_spread"]

# %% [markdown]
# ## Equal comfort: the energy-comfort fronts
# The tuned baseline over a sweep of its comfort-target offset, the MPC over a sweep of its comfort
# weight (`results/runs/pareto.csv`; the nominal points are the main runs), seed means over
# evaluation seeds 0-4.  The energy saved at equal comfort is the tuned baseline's front,
# interpolated at the MPC's PMV RMS, minus the MPC's energy; the comfort gained at equal energy is
# the front's PMV RMS at the MPC's energy minus the MPC's (blank where the MPC's point lies outside
# the range the front spans).

# %%
par = derived.pareto(runs, ex.load("pareto"))
report.write_rendered(par.outputs)
fr = par.frames["fronts"]
fig, axes = report.figure(2, 3, height_in=4.8)
for ax, sc in zip(axes.ravel(), order):
    f = fr[fr.scenario == sc]
    for c, style, label in (("rule_based_tuned", "o-", "tuned baseline (target offset)"),
                            ("mpc", "s-", "MPC (comfort weight)")):
        pts = f[f.controller == c].sort_values("comfort_rmse")
        ax.plot(pts.comfort_rmse, pts.energy_kWh, style, ms=3, lw=0.9, label=label)
        nominal = pts[pts.knob == (0.0 if c != "mpc" else 1.0)]
        ax.plot(nominal.comfort_rmse, nominal.energy_kWh, style[0], ms=7, mfc="none", color=ax.lines[-1].get_color())
    d = f[f.controller == "rule_based"]
    ax.plot(d.comfort_rmse, d.energy_kWh, "x", color="0.3", ms=6, label="production default")
    ax.set(title=scenarios.get(sc).label, xlabel="PMV RMS", ylabel="energy [kWh]")
    ax.grid(alpha=0.3)
axes.ravel()[0].legend(fontsize=6)
fig.suptitle(f"energy-comfort fronts, means over seeds {min(ex.PARETO_SEEDS)}-{max(ex.PARETO_SEEDS)} "
             "(open markers: the evaluated designs)", fontsize=8)
fig.tight_layout()
report.save_figure(fig, "fig09c_fronts")
par.frames["tab10j_equal_comfort"]

# %% [markdown]
# ## Held-out families, scored once with the frozen designs
# Humid Tampa afternoons, Chicago winter mornings, Sterling summer afternoons, mild San Francisco
# mornings, a single US06 on a hot Golden afternoon and a six-to-nine-cycle Sterling summer trip:
# sites, climates and trip lengths no design step of either controller saw.

# %%
held = ex.load("heldout")
ho = derived.heldout(held)
report.write_rendered(ho.outputs)
gh = ho.frames["gains"]
hkeys = list(scenarios.HELDOUT)
fig, ax = report.figure(1, 1, height_in=2.8)
w = 0.15
for j, m in enumerate(metrics.GAIN_METRICS):
    means = [gh[(gh.scenario == s) & (gh.metric == m)].gain_pct.mean() for s in hkeys]
    ax.bar(np.arange(len(hkeys)) + (j - 2) * w, means, w, label=metrics.LABELS[m])
ax.axhline(0, color="k", lw=0.8)
ax.set_xticks(range(len(hkeys)), [scenarios.get(s).label for s in hkeys], rotation=20, fontsize=7)
ax.set(ylabel="mean gain over the tuned baseline [%]")
ax.legend(fontsize=6, ncol=3)
ax.grid(alpha=0.3, axis="y")
fig.tight_layout()
report.save_figure(fig, "fig09d_heldout")
ho.frames["tab10e_heldout"]

# %% [markdown]
# ## Mechanism: what the MPC does differently
# From the 1 s trajectories of the main runs on seeds 0-4 (the run cache; re-run and checked
# against the committed KPIs where it is missing): the cabin air it holds after the pull-down, the
# mean of each command, the heat moved at the cabin and at the pack, and the capacity split.

# %%
rows = []
for r in ex.plan("main"):
    if r.seed in ex.PARETO_SEEDS:
        rows.append({"scenario": r.scenario, "controller": r.controller,
                     **mechanism.summary(mechanism.trajectory(r, runs), P.guards.pulldown_s)})
mech = pd.DataFrame(rows).groupby(["scenario", "controller"], sort=False).mean().reset_index()
report.save_table(mech, "tab10m_mechanism",
                  display=mech.assign(scenario=mech.scenario.map(derived.scenario_label),
                                      controller=mech.controller.map(derived.CONTROLLER_LABELS)),
                  formats={c: ".2f" for c in mechanism.LABELS},
                  tex_columns={"scenario": "scenario", "controller": "controller"} | mechanism.LABELS)
mi = mech.set_index(["scenario", "controller"])
vals = {}
for sc in order:
    tag = sc.replace("_", "")
    for c, ct in (("rule_based_tuned", "Tuned"), ("mpc", "Mpc")):
        for col, name in (("t_air_C", "Tair"), ("f_fresh", "Fresh"), ("u_pump", "Pump"), ("s_batt", "Share"),
                          ("u_comp", "Comp"), ("q_batt_kWh", "Qbatt"), ("pmv_mean", "Pmv")):
            vals[f"Mech{tag}{ct}{name}"] = (float(mi.loc[(sc, c), col]), ".2f" if col != "t_air_C" else ".1f")
report.write_values("mechanism", vals)
mech
