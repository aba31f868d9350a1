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
# # 02 — The plant: scenario disturbances and an open-loop response
# The six scenarios' disturbances (speed and traction power, ambient, solar) and the
# open-loop response of scenario E to two constant commands that differ only in the
# capacity split `s_batt`: the coupling the benchmark is built around.
#
# Outputs: `results/tables/tab03_scenarios.{csv,tex}`, `results/figures/fig01_scenarios.{pdf,png}`,
# `results/figures/fig02_open_loop.{pdf,png}`, `results/values/plant.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np

from openev import control, derived, episode, report, scenarios
from openev.units import k_to_c

SEEDS = range(15)
table = derived.scenario_table()  # reader names: cycles in driving order, weather in words and units
table["duration_min"] = table.duration_s / 60.0
report.save_table(
    table, "tab03_scenarios",
    display=table[["label", "cycles", "duration_min", "weather", "n_occ", "t_air0_C", "t_batt0_C", "clo"]],
    formats={"duration_min": ".0f", "t_air0_C": ".0f", "t_batt0_C": ".0f", "clo": ".1f"}, raw_latex=("cycles", "weather"),
    tex_columns={"label": "Scenario", "cycles": "Cycles", "duration_min": "Duration [min]", "weather": "Weather",
                 "n_occ": "Occ.", "t_air0_C": r"$T_{cab,0}$ [$^\circ$C]", "t_batt0_C": r"$T_{batt,0}$ [$^\circ$C]",
                 "clo": "clo"},
)
table

# %%
fig, axes = plt.subplots(3, 6, figsize=(16, 7), sharex="col", sharey="row")
for j, sc in enumerate(scenarios.SCENARIOS.values()):
    runs = [sc.disturbances(s) for s in SEEDS]
    t = runs[0].time_s / 60
    ax = axes[0, j]
    ax.plot(t, runs[0].speed_m_s * 3.6, color="0.5", lw=0.6)
    ax2 = ax.twinx()
    ax2.plot(t, runs[0].p_trac_W / 1e3, color="C3", lw=0.5)
    ax2.set_ylim(-60, 130)
    if j == 5:
        ax2.set_ylabel("$P_{trac}$ [kW]", color="C3")
    else:
        ax2.set_yticklabels([])
    ax.set_title(sc.label, fontsize=10)
    amb = np.array([k_to_c(r.t_amb_K) for r in runs])
    sol = np.array([r.i_sol_W_m2 for r in runs])
    axes[1, j].fill_between(t, amb.min(0), amb.max(0), color="C0", alpha=0.3, lw=0)
    axes[1, j].plot(t, amb[0], color="C0", lw=0.8)
    axes[2, j].fill_between(t, sol.min(0), sol.max(0), color="C1", alpha=0.3, lw=0)
    axes[2, j].plot(t, sol[0], color="C1", lw=0.8)
    axes[2, j].set_xlabel("time [min]")
axes[0, 0].set_ylabel("speed [km/h]")
axes[1, 0].set_ylabel(r"$T_{amb}$ [$^\circ$C]")
axes[2, 0].set_ylabel(r"$I_{sol}$ [W/m$^2$]")
fig.suptitle("Scenario disturbances (seed 0; band: 15 seeds)", y=1.0)
fig.tight_layout()
report.save_figure(fig, "fig01_scenarios")

# %% [markdown]
# Open loop, scenario E (42 °C, hot cabin and pack): full compressor and blower, 10 %
# fresh air, with 20 % or 80 % of the capacity sent to the battery.

# %%
sc = scenarios.get("E")
frames = {}
for s_batt in (0.2, 0.8):
    frames[s_batt], _ = episode.run_episode(sc, control.ConstantController([1.0, 1.0, 1.0, 0.1, s_batt]), seed=0)

fig, axes = report.figure(2, 2, height_in=4.4, sharex=True)
axes = axes.ravel()
for s_batt, fr in frames.items():
    t = fr.time_s / 60
    lab = f"$s_{{batt}}$ = {s_batt}"
    axes[0].plot(t, k_to_c(fr.t_air_K), label=lab)
    axes[1].plot(t, k_to_c(fr.t_batt_K), label=lab)
    axes[2].plot(t, fr.grad_K, label=lab)
    axes[3].plot(t, fr.pmv.clip(-3, 3), label=lab)
for i, (ax, yl) in enumerate(zip(axes, [r"cabin air [$^\circ$C]", r"pack $T_{batt}$ [$^\circ$C]",
                                         r"gradient $T_{core}-T_{surf}$ [K]", "PMV (clipped to ±3)"])):
    if i >= 2:
        ax.set_xlabel("time [min]")
    ax.set_ylabel(yl)
    ax.grid(alpha=0.3)
axes[0].legend()
fig.tight_layout()
report.save_figure(fig, "fig02_open_loop")

# %%
lo, hi = frames[0.2], frames[0.8]
report.write_values("plant", {
    "OpenLoopCabinEndLowSplit": (float(k_to_c(lo.t_air_K.iloc[-1])), ".1f"),
    "OpenLoopCabinEndHighSplit": (float(k_to_c(hi.t_air_K.iloc[-1])), ".1f"),
    "OpenLoopPackEndLowSplit": (float(k_to_c(lo.t_batt_K.iloc[-1])), ".1f"),
    "OpenLoopPackEndHighSplit": (float(k_to_c(hi.t_batt_K.iloc[-1])), ".1f"),
    "NumScenarios": (len(scenarios.SCENARIOS), "d"),
    "NumSeeds": (len(SEEDS), "d"),
})
