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
# # 05 — Anchoring to real BMS logs: 70 BMW i3 trips
# The two-state battery (R0(T) and hA fitted, heat capacity from the plant) and the three-node
# cabin are scored on trips they were not fitted on: five trip-grouped folds (stratified by
# season) and leave-one-season-out. Baselines: persistence and ambient relaxation.
# Data: Steinstraeter et al., doi:10.21227/6jr9-5235 (CC BY 4.0), read in place.
#
# Outputs: `results/tables/tab06_bmw_battery.{csv,tex}`, `results/tables/tab06b_bmw_cabin.{csv,tex}`,
# `results/figures/fig06_bmw.{pdf,png}`, `results/values/bmw.tex`.

# %%
import numpy as np
import pandas as pd

from openev import report
from openev.units import k_to_c
from openev.validation import bmw

B = bmw.load_batch()
grouped, seasons = bmw.grouped_splits(B.trips), bmw.season_splits(B.trips)
bat = pd.concat([bmw.battery_holdout(B, grouped).assign(protocol="trip-grouped 5-fold"),
                 bmw.battery_holdout(B, seasons).assign(protocol="leave-one-season-out")], ignore_index=True)
pool = bmw.pooled(bat[bat.protocol.str.startswith("trip")])
cols = ["protocol", "split", "n_test", "rmse_two_state_K", "rmse_plant_params_K", "rmse_relaxation_K",
        "rmse_persistence_K", "fit_r0_ref_ohm", "fit_r0_ea_J_mol", "fit_ha_W_K", "at_bound"]
tab = bat[cols].copy()
tab["fit_r0_ea_J_mol"] /= 1e3
tab.loc[len(tab)] = ["trip-grouped 5-fold", "pooled", len(B.trips), pool["rmse_two_state_K"], pool["rmse_plant_params_K"],
                     pool["rmse_relaxation_K"], pool["rmse_persistence_K"], np.nan, np.nan, np.nan, ""]
report.save_table(tab, "tab06_bmw_battery",
                  formats={"rmse_two_state_K": ".2f", "rmse_plant_params_K": ".2f", "rmse_relaxation_K": ".2f",
                           "rmse_persistence_K": ".2f",
                           "fit_r0_ref_ohm": ".3f", "fit_r0_ea_J_mol": ".1f", "fit_ha_W_K": ".1f"},
                  tex_columns={"protocol": "Protocol", "split": "Held out", "n_test": "trips",
                               "rmse_two_state_K": "two-state, refitted [K]",
                               "rmse_plant_params_K": "plant's parameters [K]", "rmse_relaxation_K": "relaxation [K]",
                               "rmse_persistence_K": "persistence [K]", "fit_r0_ref_ohm": r"$R_0$ [$\Omega$]",
                               "fit_r0_ea_J_mol": "$E_a$ [kJ/mol]", "fit_ha_W_K": "$hA$ [W/K]", "at_bound": "at bound"})
tab

# %% [markdown]
# ## Hottest cell against mean pack temperature, and the model's gradient scale

# %%
full = bmw.fit_battery(B)
spread = bmw.spread(B, full["theta"])
full, spread

# %% [markdown]
# ## Cabin: held-out three-node cabin driven by the logged supply temperature or by the logged powers

# %%
cab = pd.concat([bmw.cabin_holdout(B, grouped, hv).assign(protocol="trip-grouped 5-fold")
                 for hv in ("supply", "power")] +
                [bmw.cabin_holdout(B, seasons, hv).assign(protocol="leave-one-season-out")
                 for hv in ("supply", "power")], ignore_index=True)


def pooled_cab(df):
    w = df.windows.to_numpy()
    return {c: float(np.sqrt((df[c] ** 2 * w).sum() / w.sum())) for c in ("rmse_plant_K", "rmse_persistence_K")}


cab_pool = {hv: pooled_cab(cab[(cab.hvac_input == hv) & cab.protocol.str.startswith("trip")]) for hv in ("supply", "power")}
ctab = cab[["protocol", "split", "hvac_input", "n_test", "rmse_plant_K", "rmse_persistence_K", "at_bound"]].copy()
for hv, p in cab_pool.items():
    ctab.loc[len(ctab)] = ["trip-grouped 5-fold", "pooled", hv, len(B.trips), p["rmse_plant_K"],
                           p["rmse_persistence_K"], ""]
report.save_table(ctab, "tab06b_bmw_cabin", formats={"rmse_plant_K": ".2f", "rmse_persistence_K": ".2f"},
                  tex_columns={"protocol": "Protocol", "split": "Held out", "hvac_input": "HVAC input",
                               "n_test": "trips", "rmse_plant_K": "three-node [K]",
                               "rmse_persistence_K": "persistence [K]", "at_bound": "at bound"})
ctab

# %%
pred_b = bmw.heldout_predictions(B, grouped, "battery")
pred_c = bmw.heldout_predictions(B, grouped, "cabin")
valid_c = bmw.cabin_valid(B)
rm = lambda a, b, m: np.sqrt(np.nanmean(((a - b)[m]) ** 2))  # noqa: E731
per_trip = pd.DataFrame({"trip": B.trips, "season": B.seasons,
                         "model": [rm(pred_b[j], B.t_batt_K[j], B.mask[j]) for j in range(len(B.trips))],
                         "persistence": [rm(B.t_batt_K[j, :1], B.t_batt_K[j], B.mask[j]) for j in range(len(B.trips))]})


def median_trip(season):
    """The trip of a season whose held-out RMSE is the season's median (a representative, not a chosen, trip)."""
    s = per_trip[per_trip.season == season].sort_values("model")
    return s.iloc[(len(s) - 1) // 2]


fig, axes = report.figure(2, 2, height_in=4.6)
axes = axes.ravel()
shown = {}
for ax, season in zip(axes[:2], ("summer", "winter")):
    row = median_trip(season)
    trip = row.trip
    shown[season] = row
    j = B.trips.index(trip)
    m = B.mask[j]
    t = np.arange(m.sum()) * bmw.DT_S / 60
    ax.plot(t, k_to_c(B.t_batt_K[j, m]), "k.", ms=2, label="BMS (whole degrees)")
    ax.plot(t, k_to_c(pred_b[j, m]), "C0", label="two-state, held out")
    ax.axhline(k_to_c(B.t_batt_K[j, 0]), color="C1", ls="--", label="persistence")
    ax.set(title=f"{trip}: the {season} median trip (RMSE {row.model:.2f} K)", xlabel="time [min]",
           ylabel=r"$T_{batt}$ [$^\circ$C]")
    ax.legend()
for season, c in (("summer", "C3"), ("winter", "C0")):
    s = per_trip[per_trip.season == season]
    axes[2].scatter(s.persistence, s.model, s=8, color=c, label=season)
lim = per_trip[["model", "persistence"]].to_numpy().max() * 1.05
axes[2].plot([0, lim], [0, lim], "k:", lw=0.8)
axes[2].set(xlabel="persistence RMSE [K]", ylabel="two-state RMSE [K]", title="every trip, held out")
axes[2].legend()
cab_rmse = pd.Series([rm(pred_c[j], B.t_cab_K[j], valid_c[j]) if valid_c[j].sum() > 10 else np.nan
                      for j in range(len(B.trips))], index=list(B.trips)).dropna().sort_values()
cab_trip = cab_rmse.index[(len(cab_rmse) - 1) // 2]  # the median trip again
j = B.trips.index(cab_trip)
t = np.arange(B.mask[j].sum()) * bmw.DT_S / 60
axes[3].plot(t, k_to_c(B.t_cab_K[j, B.mask[j]]), "k.", ms=2, label="measured (clipped at 39.8)")
axes[3].plot(t, k_to_c(pred_c[j, B.mask[j]]), "C0", label="three-node, held out")
axes[3].plot(t, k_to_c(B.t_hx_K[j, : B.mask[j].sum()]), color="0.6", lw=0.8, label="evaporator")
axes[3].set(title=f"cabin, {cab_trip}: the median trip (RMSE {cab_rmse[cab_trip]:.2f} K)", xlabel="time [min]",
            ylabel=r"$T_{cab}$ [$^\circ$C]")
axes[3].legend()
for ax in axes:
    ax.grid(alpha=0.3)
fig.tight_layout()
report.save_figure(fig, "fig06_bmw")

# %%
seas = bat[bat.protocol.str.startswith("leave")].set_index("split")
report.write_values("bmw", {
    "BmwTrips": (len(B.trips), "d"),
    "BmwSummerTrips": (int((B.seasons == "summer").sum()), "d"),
    "BmwWinterTrips": (int((B.seasons == "winter").sum()), "d"),
    "BmwBatteryRmse": (pool["rmse_two_state_K"], ".2f"),
    "BmwPlantParamsRmse": (pool["rmse_plant_params_K"], ".2f"),
    "BmwPersistenceRmse": (pool["rmse_persistence_K"], ".2f"),
    "BmwRelaxationRmse": (pool["rmse_relaxation_K"], ".2f"),
    "BmwBatteryGainPct": (100 * (1 - pool["rmse_two_state_K"] / pool["rmse_persistence_K"]), ".0f"),
    "BmwWinterHeldOutRmse": (seas.loc["train summer, test winter", "rmse_two_state_K"], ".2f"),
    "BmwSummerHeldOutRmse": (seas.loc["train winter, test summer", "rmse_two_state_K"], ".2f"),
    "BmwRzeroFit": (full["theta"]["r0_ref_ohm"], ".3f"),
    "BmwEaFit": (full["theta"]["r0_ea_J_mol"] / 1e3, ".1f"),
    "BmwHaFit": (full["theta"]["ha_W_K"], ".1f"),
    "BmwSpreadMeasured": (spread["measured_mean_K"], ".2f"),
    "BmwSpreadMeasuredPninetyfive": (spread["measured_p95_K"], ".1f"),
    "BmwSpreadModel": (spread["model_mean_K"], ".2f"),
    "BmwSpreadModelPninetyfive": (spread["model_p95_K"], ".1f"),
    "BmwCabinRmse": (cab_pool["supply"]["rmse_plant_K"], ".2f"),
    "BmwCabinPowerRmse": (cab_pool["power"]["rmse_plant_K"], ".2f"),
    "BmwCabinPersistenceRmse": (cab_pool["supply"]["rmse_persistence_K"], ".2f"),
})
