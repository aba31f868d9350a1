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
# # 08 — Controllers in closed loop: the tuned rule-based baseline vs shielded Sci-ML CEM-MPC
# Scenario E (a hot-soaked US06/HWFET trip at 42 degC), seed 0, on the Python plant: states,
# commands, the split of the one heat-pump capacity between cabin and pack, and the shield's
# interventions. The rule-based controller is the baseline as tuned on the development seeds
# (`results/design_freeze.json`). Both see the same disturbances; the MPC gets the shared
# forecaster's preview.
#
# The second part shows how both designs were chosen, on development seeds disjoint from the
# evaluation seeds: `results/runs/baseline_design.csv`, `design.csv` and `design_check.csv`
# (`make design`, not rerun by `make reproduce`).
#
# Outputs: `results/figures/fig08_closed_loop.{pdf,png}`, `results/tables/tab09_closed_loop_E.{csv,tex}`,
# `results/tables/tab10c_mpc_design.{csv,tex}`, `results/tables/tab10d_design_check.{csv,tex}`,
# `results/figures/fig08b_baseline_search.{pdf,png}`, `results/tables/tab10k_baseline_search.{csv,tex}`,
# `results/tables/tab10l_baseline_settings.{csv,tex}`,
# `results/values/{controllers,design,design_check,baseline_design}.tex`.

# %%
import matplotlib.pyplot as plt
import pandas as pd

from openev import control, derived, episode, metrics, models, report, scenarios
from openev import experiments as ex
from openev.experiments import freeze
from openev.params import PlantParams
from openev.units import k_to_c

P = PlantParams()
SC, SEED = scenarios.get("E"), 0
predictors = models.load_all(P)
cfg = control.MPCConfig()
runs = {"rule-based": control.RuleBased(freeze.tuned_config()), "Sci-ML MPC": control.CEMMPC(predictors["sciml"], cfg)}
frames, kpis = {}, {}
for label, ctrl in runs.items():
    frames[label], kpis[label] = episode.run_episode(SC, ctrl, SEED, params=P,
                                                     forecaster=control.Forecaster(horizon=cfg.horizon))
tab = pd.DataFrame(kpis).T
tab.loc["gain [%]"] = [metrics.gain_pct(tab.iloc[0][c], tab.iloc[1][c]) for c in tab.columns]
tab = tab.reset_index(names="controller")
report.save_table(tab, "tab09_closed_loop_E",
                  formats={"energy_kWh": ".3f", "comfort_rmse": ".3f", "co2_max_ppm": ".0f", "grad_mean_K": ".3f",
                           "health_pct": ".2f", "aging_h": ".3f", "violation_s": ".0f"},
                  tex_columns={"controller": "", "energy_kWh": "energy [kWh]", "comfort_rmse": "PMV RMSE",
                               "co2_max_ppm": "CO$_2$ max [ppm]", "grad_mean_K": "gradient [K]",
                               "health_pct": "health [\\%]", "aging_h": "aging [h]", "violation_s": "violations [s]"})
tab

# %%
fig, axes = plt.subplots(3, 2, figsize=(13, 8.5), sharex=True)
for label, c in (("rule-based", "C1"), ("Sci-ML MPC", "C0")):
    f = frames[label]
    t = f.time_s / 60
    axes[0, 0].plot(t, k_to_c(f.t_air_K), c, label=f"{label} cabin")
    axes[0, 0].plot(t, k_to_c(f.t_batt_K), c, ls="--", label=f"{label} pack")
    axes[0, 1].plot(t, f.co2_ppm, c, label=label)
    axes[1, 0].plot(t, f.u_comp, c, lw=0.8, label=f"{label} $u_{{comp}}$")
    axes[1, 0].plot(t, f.f_fresh, c, lw=0.8, ls=":", label=f"{label} $f_{{fresh}}$")
    axes[1, 1].plot(t, -f.q_cab_hvac_W / 1e3, c, lw=0.8, label=f"{label} to cabin")
    axes[1, 1].plot(t, -f.q_batt_hvac_W / 1e3, c, lw=0.8, ls="--", label=f"{label} to pack")
    axes[2, 0].plot(t, f.pmv.clip(-3, 3), c, lw=0.8, label=label)
    axes[2, 1].plot(t, f.grad_K.abs(), c, lw=0.8, label=label)
f = frames["Sci-ML MPC"]
shield = f.ctrl_shield.fillna(0).astype(int)
for bit, name, col in ((1, "CO$_2$ guard", "C2"), (2, "comfort guard", "C3"), (4, "pack guard", "C4")):
    on = (shield & bit) > 0
    axes[0, 1].fill_between(f.time_s / 60, 0, 1, where=on, transform=axes[0, 1].get_xaxis_transform(),
                            color=col, alpha=0.15, label=f"MPC {name}")
axes[0, 0].axhline(k_to_c(SC.t_set_K), color="k", lw=0.6, ls=":")
axes[0, 0].axhline(k_to_c(P.guards.t_batt_guard_K), color="C4", lw=0.6, ls=":")
labels = [r"temperature [$^\circ$C]", "CO$_2$ [ppm]", "command [-]", "cooling delivered [kW]",
          "PMV (clipped)", r"$|T_{core}-T_{surf}|$ [K]"]
for ax, lab in zip(axes.flat, labels):
    ax.set_ylabel(lab)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
for ax in axes[-1]:
    ax.set_xlabel("time [min]")
fig.suptitle(f"Scenario {SC.label}, seed {SEED}", fontsize=10)
fig.tight_layout()
report.save_figure(fig, "fig08_closed_loop")

# %%
g = tab.set_index("controller").loc["gain [%]"]
report.write_values("controllers", {
    "CtlHorizon": (cfg.horizon, "d"), "CtlSamples": (cfg.samples, "d"), "CtlElites": (cfg.elites, "d"),
    "CtlIterations": (cfg.iterations, "d"),
    "CtlEGainEnergy": (g["energy_kWh"], ".1f"), "CtlEGainComfort": (g["comfort_rmse"], ".1f"),
    "CtlEGainCo": (g["co2_max_ppm"], ".1f"), "CtlEGainGrad": (g["grad_mean_K"], ".1f"),
    "CtlEGainHealth": (g["health_pct"], ".1f"),
    "CtlEShieldPct": (100 * float((shield > 0).mean()), ".0f"),
})

# %% [markdown]
# ## How the MPC was chosen (development seeds 100-104)
# Each step adds one design choice to the one above it (`experiments.DESIGN_STEPS`): the
# first cost weights with a plain CEM; structured proposals with one input at a bound;
# coordinate-step proposals; the pump floor R4 also keeps; the re-chosen weights; an
# outside-air flow floor (blower x fresh fraction), tried at the production floor's flow at
# full blower (0.20), above it (0.25) and at the chosen 0.22; offset-free prediction (a
# disturbance estimate on the temperatures); a heavier pack-gradient weight; a lower
# outside-air floor in heating mode; and the rule-based command held over the horizon as one
# more candidate (the baseline proposal), the paper's MPC.  Per step:
# of the 30 scenario x metric cells, how many have a positive mean gain and how many are
# positive on every development seed, and the worst cell.

# %%
if not (ex.RUNS_DIR / "design.csv").is_file():
    raise FileNotFoundError("results/runs/design.csv is missing: run `make design` (about 20 min)")
des = derived.design(ex.load("design"))  # from the committed runs alone (G13 re-derives it)
report.write_rendered(des.outputs)
des.frames["tab10c_mpc_design"]

# %% [markdown]
# ## The robustness check before the evaluation (development seed 100)
# The last three design steps under every +-20 % variant of the sensitivity study, on
# development seed 100 (`results/runs/design_check.csv`): the controllers keep the nominal
# design, the plant (or the shield's thresholds) changes.  `grad_80` failed this check in the
# cold trip's energy, which the heating-mode air floor of `heat_floor` was added for; the
# baseline proposal of `selected` must pass it too.

# %%
if not (ex.RUNS_DIR / "design_check.csv").is_file():
    raise FileNotFoundError("results/runs/design_check.csv is missing: run `make design`")
chk = derived.design_check(ex.load("design_check"))
report.write_rendered(chk.outputs)
print(chk.frames["grad_80_not_positive"][["variant", "scenario", "metric", "gain_pct"]].to_string(index=False))
chk.frames["tab10d_design_check"]


# %% [markdown]
# ## How the rule-based baseline was tuned (development seeds 100-104)
# The same budget as the MPC's design, on the same development seeds: a coordinate search over
# six groups of its settings (comfort target, thermostat gains, fresh-air floor and CO2 trigger,
# pump idle, battery thresholds, capacity split), twice, each candidate scored by the objective
# J the MPC minimises, evaluated on the realised trip, relative to the production default's, and
# averaged over the six families (`openev.experiments.baseline`).  The table replays the search
# from the committed runs; the choice is the one frozen in `results/design_freeze.json`.

# %%
if not (ex.RUNS_DIR / "baseline_design.csv").is_file():
    raise FileNotFoundError("results/runs/baseline_design.csv is missing: run `make design`")
bsd = derived.baseline_search(ex.load("baseline_design"))
report.write_rendered(bsd.outputs)
bsd.frames["tab10l_baseline_settings"]

# %%
hist = bsd.frames["history"]
fig, ax = report.figure(1, 1, height_in=2.6)
ax.plot(range(len(hist)), hist.score, ".", color="0.5", ms=4, label="candidate")
ch = hist[hist.chosen]
ax.plot(ch.index, ch.score, "o", color="C0", ms=5, label="chosen in its group")
ax.step(ch.index, ch.score.cummin(), where="post", color="C0", lw=0.8)
ax.axhline(1.0, color="k", lw=0.6, ls=":")
ax.set(xlabel="candidate (in search order)", ylabel="score $J/J_{default}$", ylim=(None, min(1.6, hist.score.max() * 1.05)))
ax.legend(fontsize=7)
ax.grid(alpha=0.3)
fig.tight_layout()
report.save_figure(fig, "fig08b_baseline_search")
bsd.frames["values:baseline_design"]
