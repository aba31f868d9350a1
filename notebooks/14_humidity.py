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
# # 14 — Humidity: the latent load and the fogging windshield
# The cabin air carries water. The occupants breathe it in, the outside air brings the weather
# file's dew point, and the evaporator condenses it when its coil is below the dew point. This
# notebook shows three things:
#
# 1. **The windshield on the cold day.** The fog margin over REAL_cold (seed 0), for the
#    rule-based controller (rule R7 defogs on the windshield sensor) and the shielded Sci-ML MPC
#    (guard G4 and the cost's fog term). These are the same runs as `results/runs/main.csv`.
# 2. **What a humid day costs.** The rule-based controller on a Tampa TMY3 July afternoon: the
#    latent share of the cooling duty, and the energy against the same trip with the outside air
#    dried to a 5 degC dew point.
# 3. **How much of the MPC's cold-day energy gain survives the fog constraint.** REAL_cold,
#    seeds 0-2, with both controllers' fog handling switched off (a counterfactual that may fog)
#    and on (the benchmark).
#
# Outputs: `results/figures/fig14_fog_margin.{pdf,png}`, `results/tables/tab14_humidity.{csv,tex}`,
# `results/values/humidity.tex`.

# %%
import dataclasses

import numpy as np
import pandas as pd

from openev import control, episode, metrics, report, scenarios
from openev import experiments as ex
from openev.params import PlantParams
from openev.physics import psychro
from openev.units import ZERO_C_K

P = PlantParams()
cold = scenarios.get("REAL_cold")
main = ex.load("main")

# %%
# 1. the fog margin on the cold day: the main experiment's seed-0 runs, rerun with their frames
frames = {}
for ctrl, model in (("rule_based", ""), ("mpc", "sciml")):
    run = ex.Run("main", "REAL_cold", ctrl, model, "nominal", 0)
    frame, kpi = episode.run_episode(cold, ex.make_controller(run), 0, params=P)
    row = main[(main.scenario == "REAL_cold") & (main.controller == ctrl) & (main.seed == 0)].iloc[0]
    assert abs(kpi["energy_kWh"] - row["energy_kWh"]) < 1e-9, "the rerun must be the committed run"
    frames[ctrl] = frame
fig, (ax, ax2) = report.figure(height_in=3.6, nrows=2, sharex=True)
for ctrl, label in (("rule_based", "rule-based (R7 defog)"), ("mpc", "Sci-ML MPC (G4 + fog cost)")):
    f = frames[ctrl]
    ax.plot(f.time_s / 60, f.fog_margin_K, lw=1.0, label=label)
    ax2.plot(f.time_s / 60, f.rh_pct, lw=1.0, label=label)
ax.axhline(0.0, color="k", lw=0.8)
ax.axhline(P.guards.fog_guard_K, color="k", lw=0.6, ls=":", label="G4 guard")
for a in (ax, ax2):
    a.axvspan(0, P.guards.demist_s / 60, color="0.9", zorder=0)
    a.grid(alpha=0.3)
ax.set_ylabel("fog margin [K]")
ax2.set_ylabel("cabin RH [%]")
ax2.set_xlabel("time [min] (shaded: demisting allowance)")
ax.legend(fontsize=7, loc="upper right")
fig.tight_layout()
report.save_figure(fig, "fig14_fog_margin")
fog = {c: (float(metrics.fog_margin_min_K(f, P)), metrics.fog_s(f)) for c, f in frames.items()}
fog

# %%
# 2. a humid day: Tampa, 15 July from 13:00, UDDS x2, two occupants, the car soaked at the outside air


class DryAir(scenarios.Scenario):
    """The same trip with the outside air (and the soaked cabin) at a 5 degC dew point."""

    def disturbances(self, seed, vehicle=None, body_params=None):
        d = super().disturbances(seed, vehicle, body_params)
        d["w_amb"] = psychro.humidity_ratio(psychro.saturation_pressure_Pa(ZERO_C_K + 5.0), d["p_amb_Pa"].to_numpy())
        return d

    def initial_state(self, seed):
        x0 = super().initial_state(seed)
        x0[7] = float(psychro.humidity_ratio(psychro.saturation_pressure_Pa(ZERO_C_K + 5.0), 101325.0))
        return x0


hot = scenarios.get("REAL_hot")
tampa = dataclasses.replace(hot, key="tampa_humid", label="Tampa humid UDDS", cycles=("udds", "udds"),
                            weather=scenarios.TMYWeather("tampa", 7, 15, 13.0), soc0=0.85,
                            t_batt0_K=ZERO_C_K + 33.0, t_air0_K=ZERO_C_K + 45.0, t_trim0_K=ZERO_C_K + 50.0)
dry = DryAir(**{f.name: getattr(tampa, f.name) for f in dataclasses.fields(tampa)})  # same key: same seed draws
rows = []
for case, sc in (("tampa_humid", tampa), ("tampa_dry", dry)):
    f, k = episode.run_episode(sc, control.RuleBased(), 0, params=P)
    cool = f.t_amb_K >= P.heat_pump.t_mode_switch_K
    duty = (f.q_lat_W - f.q_cab_hvac_W)[cool].clip(lower=0.0)
    rows.append({"case": case, "dew_point_C": float(np.mean(psychro.dew_point_K(
                     psychro.vapour_pressure_Pa(f.w_amb, f.p_amb_Pa)) - ZERO_C_K)),
                 "energy_kWh": k["energy_kWh"], "latent_kWh": float(f.q_lat_W[cool].sum() / 3.6e6),
                 "cooling_duty_kWh": float(duty.sum() / 3.6e6), "latent_share_pct": float(100 * f.q_lat_W[cool].sum()
                                                                                        / max(duty.sum(), 1e-9)),
                 "rh_mean_pct": float(f.rh_pct.mean()), "comfort_rmse": k["comfort_rmse"]})
humid = pd.DataFrame(rows).set_index("case")
humid

# %%
# 3. the fog constraint's price on the cold day: both controllers without their fog handling (G4 and R7
# acting on nothing, the cost's fog term at zero), against the benchmark's, seeds 0-2
seeds = [0, 1, 2]
no_fog_rb = control.RuleBasedConfig(fresh_fog=0.0, blow_fog=0.0, comp_fog=0.0)
no_fog_shield = control.ShieldConfig(fresh_min_fog=0.0, blow_min_fog=0.0, comp_min_fog=0.0)
sciml = ex.make_controller(ex.Run("main", "REAL_cold", "mpc", "sciml", "nominal", 0)).model
cmp_rows = []
for label, rb_cfg, sh_cfg, weights in (("with the fog constraint", None, None, control.CostWeights()),
                                       ("without it", no_fog_rb, no_fog_shield,
                                        dataclasses.replace(control.CostWeights(), fog=0.0))):
    mpcs = [control.CEMMPC(sciml, dataclasses.replace(control.MPCConfig(), weights=weights),
                           shield=control.Shield(sh_cfg), name="mpc_sciml") for _ in seeds]
    for ctrl, results in (("rule_based", [episode.run_episode(cold, control.RuleBased(rb_cfg), s, params=P)
                                          for s in seeds]),
                          ("mpc", episode.run_episodes(cold, mpcs, seeds))):
        for s, (f, k) in zip(seeds, results):
            cmp_rows.append({"variant": label, "controller": ctrl, "seed": s, "energy_kWh": k["energy_kWh"],
                             "comfort_rmse": k["comfort_rmse"], "fog_s": k["fog_s"],
                             "fog_violation_s": float(metrics.violations(f, P)["fog"].sum())})
cmp = pd.DataFrame(cmp_rows)
agg = cmp.groupby(["variant", "controller"])[["energy_kWh", "comfort_rmse", "fog_s", "fog_violation_s"]].mean()
gain = {v: 100 * (agg.loc[(v, "rule_based"), "energy_kWh"] - agg.loc[(v, "mpc"), "energy_kWh"])
        / agg.loc[(v, "rule_based"), "energy_kWh"] for v in agg.index.get_level_values(0).unique()}
agg, gain

# %%
tab = pd.concat([
    pd.DataFrame([{"quantity": f"REAL_cold seed 0, {c}: smallest fog margin after the allowance [K]", "value": fog[c][0]}
                  for c in frames] + [{"quantity": f"REAL_cold seed 0, {c}: seconds fogged", "value": fog[c][1]}
                                      for c in frames]),
    pd.DataFrame([{"quantity": f"Tampa {k}: {q}", "value": humid.loc[k, q]} for k in humid.index
                  for q in ("dew_point_C", "energy_kWh", "latent_share_pct", "rh_mean_pct")]),
    pd.DataFrame([{"quantity": f"REAL_cold seeds 0-2, {v}, {c}: {q}", "value": agg.loc[(v, c), q]}
                  for (v, c) in agg.index for q in ("energy_kWh", "fog_violation_s")]),
    pd.DataFrame([{"quantity": f"REAL_cold seeds 0-2, {v}: MPC energy gain [%]", "value": g} for v, g in gain.items()]),
], ignore_index=True)
report.save_table(tab, "tab14_humidity", formats={"value": ".4g"})
report.write_values("humidity", {
    "FogMinRuleColdK": (fog["rule_based"][0], ".2f"), "FogMinMpcColdK": (fog["mpc"][0], ".2f"),
    "TampaLatentSharePct": (float(humid.loc["tampa_humid", "latent_share_pct"]), ".0f"),
    "TampaEnergyKWh": (float(humid.loc["tampa_humid", "energy_kWh"]), ".3f"),
    "TampaDryEnergyKWh": (float(humid.loc["tampa_dry", "energy_kWh"]), ".3f"),
    "TampaDewPointC": (float(humid.loc["tampa_humid", "dew_point_C"]), ".1f"),
    "ColdGainWithFogPct": (float(gain["with the fog constraint"]), ".1f"),
    "ColdGainNoFogPct": (float(gain["without it"]), ".1f"),
    "ColdNoFogViolationRuleS": (float(agg.loc[("without it", "rule_based"), "fog_violation_s"]), ".0f"),
    "ColdNoFogViolationMpcS": (float(agg.loc[("without it", "mpc"), "fog_violation_s"]), ".0f"),
    "HumidityColdSeed": (0, "d"), "HumidityCfSeeds": (len(seeds), "d"),
})
tab
