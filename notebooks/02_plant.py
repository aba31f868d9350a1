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
# Then the road load against the BMW i3's EPA label, and the battery's charge-current limit
# and aging severity.
#
# Outputs: `results/tables/tab03_scenarios.{csv,tex}`, `results/tables/tab03c_heldout_families.{csv,tex}`,
# `results/figures/fig01_scenarios.{pdf,png}`,
# `results/figures/fig02_open_loop.{pdf,png}`, `results/tables/tab03b_roadload.{csv,tex}`,
# `results/figures/fig02b_battery_limits.{pdf,png}`, `results/values/plant.tex`.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import control, data, derived, episode, report, scenarios
from openev.params import BatteryParams, VehicleParams
from openev.physics import battery, roadload
from openev.units import S_PER_H, ZERO_C_K, k_to_c
from openev.validation import bmw, epa_label

SEEDS = range(15)
table = derived.scenario_table()  # reader names: cycles in driving order, weather in words and units
table["duration_min"] = table.duration_s / 60.0
report.save_table(
    table, "tab03_scenarios",
    display=table[["label", "cycles", "weather", "t_air0_C", "t_batt0_C", "clo", "family"]],
    formats={"t_air0_C": ".0f", "t_batt0_C": ".0f", "clo": ".1f"}, raw_latex=("cycles", "weather", "family"),
    tex_columns={"label": "Scenario", "cycles": "Base trip", "weather": "Base weather",
                 "t_air0_C": r"$T_{cab,0}$ [$^\circ$C]", "t_batt0_C": r"$T_{batt,0}$ [$^\circ$C]",
                 "clo": "clo", "family": "What a seed draws"},
)
# the held-out families: no design step of either controller saw them
held_table = derived.scenario_table(list(scenarios.HELDOUT))
report.save_table(
    held_table, "tab03c_heldout_families", display=held_table[["label", "weather", "family"]],
    raw_latex=("weather", "family"),
    tex_columns={"label": "Held-out family", "weather": "Base weather", "family": "What a seed draws"},
)
table

# %%
fig, axes = plt.subplots(4, 6, figsize=(16, 9), sharex="col", sharey="row")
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
    # every seed is another trip of the family (another day, hour, length): thin lines, seed 0 bold
    for k, r in enumerate(runs):
        tk = r.time_s / 60
        axes[1, j].plot(tk, k_to_c(r.t_amb_K), color="C0", lw=0.8 if k == 0 else 0.3, alpha=1.0 if k == 0 else 0.4)
        axes[2, j].plot(tk, r.i_sol_W_m2, color="C1", lw=0.8 if k == 0 else 0.3, alpha=1.0 if k == 0 else 0.4)
    # what the body sees beyond the dry-bulb: the sky's long-wave deficit and the sun the glazing transmits
    axes[3, j].plot(t, runs[0].t_amb_K - runs[0].t_sky_K, color="C4", lw=0.8, label="$T_{amb}-T_{sky}$ [K]")
    axes[3, j].plot(t, runs[0].q_glaz_W / 10, color="C1", lw=0.8, ls="--", label="$Q_{tr}$ [10 W]")
    axes[3, j].set_xlabel("time [min]")
axes[0, 0].set_ylabel("speed [km/h]")
axes[1, 0].set_ylabel(r"$T_{amb}$ [$^\circ$C]")
axes[2, 0].set_ylabel(r"$I_{sol}$ [W/m$^2$]")
axes[3, 0].set_ylabel("exterior")
axes[3, 0].legend(fontsize=7)
fig.suptitle("Scenario families: seed 0's trip (speed, traction, exterior) and the ambient and sun of 15 trips "
             "(thin lines)", y=1.0)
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

# %% [markdown]
# ## Road load against the EPA label
# Each cycle alone at 22 °C (no HVAC): the tractive energy at the wheels (positive and net;
# the kinetic-energy term of a cycle from rest to rest is zero by construction) and the
# battery-side energy with the 12 V auxiliaries, per km, beside the battery-out figure behind
# the i3's label (`openev.validation.epa_label`: label MPGe, EPA's 0.7 adjustment undone,
# FASTSim's 0.86 charging efficiency).

# %%
veh = VehicleParams()
rows = []
for name in ("udds", "hwfet", "us06", "sc03"):
    cyc = data.load_cycle(name)
    e = roadload.cycle_energy(cyc.speed_m_s.to_numpy(), cyc.grade.to_numpy(), veh)
    aux_kWh = veh.p_aux_W * (len(cyc) - 1) / S_PER_H / 1e3
    wh_km = 1e3 * (e["e_batt_kWh"] + aux_kWh) / e["distance_km"]
    label = epa_label.battery_wh_per_km(epa_label.I3_LABEL_MPGE[name]) if name in epa_label.I3_LABEL_MPGE else np.nan
    rows.append({"cycle": name.upper(), **e, "wh_per_km_aux": wh_km, "label_wh_per_km": label,
                 "diff_pct": 100.0 * (wh_km - label) / label})
road = pd.DataFrame(rows)
report.save_table(
    road, "tab03b_roadload",
    display=road[["cycle", "distance_km", "e_wheel_pos_kWh", "e_wheel_net_kWh", "e_inertia_net_kWh", "e_batt_kWh",
                  "wh_per_km_aux", "label_wh_per_km", "diff_pct"]],
    formats={"distance_km": ".2f", "e_wheel_pos_kWh": ".3f", "e_wheel_net_kWh": ".3f", "e_inertia_net_kWh": ".1e",
             "e_batt_kWh": ".3f", "wh_per_km_aux": ".1f", "label_wh_per_km": ".1f", "diff_pct": "+.1f"},
    tex_columns={"cycle": "Cycle", "distance_km": "Distance [km]", "e_wheel_pos_kWh": r"$E^+_{wheel}$ [kWh]",
                 "e_wheel_net_kWh": r"$E_{wheel}$ net [kWh]", "e_inertia_net_kWh": r"$E_{kin}$ net [kWh]",
                 "e_batt_kWh": r"$E_{trac}$ [kWh]", "wh_per_km_aux": "Battery [Wh/km]",
                 "label_wh_per_km": "EPA label [Wh/km]", "diff_pct": r"$\Delta$ [\%]"},
)
road

# %% [markdown]
# ## Charge-current limit and aging severity
# Left: the pack's charge (regeneration) current limit against temperature, with the largest
# charge current the real i3's BMS allowed in each 1 K bin of its 70 logged trips (the ramp is
# their envelope, `bmw.charge_envelope`). Right: the aging severity's two branches, SEI growth
# (faster when warm) and lithium plating (only under charge, faster when cold).

# %%
bp = BatteryParams()
env = bmw.charge_envelope()
t_c = np.linspace(-15.0, 40.0, 221)
t_k = t_c + ZERO_C_K
fig, axes = report.figure(1, 2, height_in=2.8)
axes[0].plot(t_c, battery.charge_current_limit(t_k, 0.5, bp), color="C0", label="limit, SOC 0.5")
axes[0].plot(t_c, battery.charge_current_limit(t_k, 0.95, bp), color="C0", ls="--", label="limit, SOC 0.95")
axes[0].scatter(env["bins"].t_K - ZERO_C_K, env["bins"].i_chg_max_obs_A, s=10, color="k", zorder=3,
                label="BMW i3 logs, largest per 1 K")
axes[0].set_xlabel(r"pack temperature [$^\circ$C]")
axes[0].set_ylabel("charge current [A]")
axes[0].legend(fontsize=7)
for c_rate, style, lab in ((0.0, ":", "rest"), (1.0, "-", "1C discharge"), (-1.0, "--", "1C charge")):
    axes[1].semilogy(t_c, battery.aging_severity(t_k, c_rate, bp), ls=style, color="C3", label=lab)
cyc = 0.5 * (battery.aging_severity(t_k, 1.0, bp) + battery.aging_severity(t_k, -1.0, bp))
axes[1].semilogy(t_c, cyc, color="k", lw=1.2, label="1C cycling (mean)")
axes[1].set_xlabel(r"cell temperature [$^\circ$C]")
axes[1].set_ylabel("aging severity [1]")
axes[1].legend(fontsize=7)
for ax in axes:
    ax.grid(alpha=0.3)
fig.tight_layout()
report.save_figure(fig, "fig02b_battery_limits")
t_min_cyc = float(t_c[np.argmin(cyc)])

# %%
udds, hwfet = road.set_index("cycle").loc["UDDS"], road.set_index("cycle").loc["HWFET"]
lo, hi = frames[0.2], frames[0.8]
report.write_values("plant", {
    "RoadUddsWhKm": (float(udds.wh_per_km_aux), ".1f"),
    "RoadUddsLabelWhKm": (float(udds.label_wh_per_km), ".1f"),
    "RoadUddsDiffPct": (float(udds.diff_pct), "+.1f"),
    "RoadHwfetWhKm": (float(hwfet.wh_per_km_aux), ".1f"),
    "RoadHwfetLabelWhKm": (float(hwfet.label_wh_per_km), ".1f"),
    "RoadHwfetDiffPct": (float(hwfet.diff_pct), "+.1f"),
    "ChargeLimitZeroC": (env["t_chg_zero_K"] - ZERO_C_K, ".1f"),
    "ChargeLimitFullC": (env["t_chg_full_K"] - ZERO_C_K, ".1f"),
    "ChargeLimitMaxA": (env["i_chg_max_A"], ".0f"),
    "AgingCyclingMinC": (t_min_cyc, ".0f"),
    "AgingRefC": (bp.t_ref_K - ZERO_C_K, ".0f"),
    "ChargeTaperSoc": (bp.soc_chg_taper, ".1f"),
    "RegenFadeKmh": (veh.v_regen_full_m_s * 3.6, ".0f"),
    "EpaAdjustment": (epa_label.LABEL_ADJUSTMENT, ".1f"),
    "EpaChargeEff": (epa_label.CHARGE_EFFICIENCY, ".2f"),
    "OpenLoopCabinEndLowSplit": (float(k_to_c(lo.t_air_K.iloc[-1])), ".1f"),
    "OpenLoopCabinEndHighSplit": (float(k_to_c(hi.t_air_K.iloc[-1])), ".1f"),
    "OpenLoopPackEndLowSplit": (float(k_to_c(lo.t_batt_K.iloc[-1])), ".1f"),
    "OpenLoopPackEndHighSplit": (float(k_to_c(hi.t_batt_K.iloc[-1])), ".1f"),
    "NumScenarios": (len(scenarios.SCENARIOS), "d"),
    "NumSeeds": (len(SEEDS), "d"),
})
