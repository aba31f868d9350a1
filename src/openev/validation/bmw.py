"""Anchoring the reduced models to real BMS logs: 70 BMW i3 trips (doi:10.21227/6jr9-5235).

The logs carry, at 1 Hz, the pack current, the BMS pack temperature (whole degrees), the
ambient and cabin temperatures and the electric heating and A/C powers.  There is no
irradiance and no record of fresh-air setting or occupancy.

Battery: the plant's two-state core/surface model (Joule heat ``I^2 R0(T)`` with Arrhenius
``R0``, core-to-surface conductance, surface-to-ambient convection) driven by the measured
current and ambient.  Fitted within the physical bounds of :class:`BatteryParams`:
``R0`` at 25 degC, its activation energy and ``hA``; the heat capacity, its core/surface
split and ``G_cs`` stay at the plant's (temperature data identify only ``R0/C`` and ``hA/C``).
Baselines: persistence (the pack stays at its first reading) and ambient relaxation (the
same model without Joule heat, ``hA`` fitted).

Cabin: the plant's three-node cabin (capacities and inside couplings from the plant)
driven by the measured ambient and one of two HVAC inputs: the logged heating and A/C
powers (``eta_heat`` through a heater-loop lag, ``COP_ac``), or the logged heater-core /
evaporator temperature through a supply conductance.  Also fitted: the envelope
conductance and a constant gain standing in for the unlogged sun and occupants.  The
logger clips the cabin reading to [10, 39.84] degC; clipped readings are not used.
Baseline: persistence.

All models are simulated on 10 s windows (window means of ``I^2``, ambient and powers;
explicit Euler, stable by two orders of magnitude) for all trips at once, padded and masked.
Held-out scores are pooled RMSE over every held-out window end of every held-out trip.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from .. import data
from ..params import BatteryParams, CabinParams, PlantParams
from ..physics import battery, cabin
from ..units import ZERO_C_K

DT_S = 10.0
N_FOLDS = 5
FOLD_SEED = 20240611


@dataclass(frozen=True)
class TripBatch:
    """Trips resampled to ``DT_S`` windows, padded to a common length (``mask`` marks real windows)."""

    trips: tuple[str, ...]
    seasons: np.ndarray  # [B] 'summer' / 'winter'
    i2_A2: np.ndarray  # [B, K] window mean of I^2
    t_amb_K: np.ndarray  # [B, K]
    p_heat_W: np.ndarray  # [B, K]
    p_ac_W: np.ndarray  # [B, K]
    t_hx_K: np.ndarray  # [B, K] heater-core / evaporator temperature (the supply air's source)
    t_batt_K: np.ndarray  # [B, K+1] measured pack temperature at window boundaries
    t_batt_max_K: np.ndarray  # [B, K+1] hottest cell reading (NaN where not logged)
    t_cab_K: np.ndarray  # [B, K+1] measured cabin temperature
    mask: np.ndarray  # [B, K+1] True at real samples

    def subset(self, trips) -> "TripBatch":
        idx = [self.trips.index(t) for t in trips]
        return TripBatch(tuple(self.trips[i] for i in idx),
                         **{f.name: getattr(self, f.name)[idx] for f in dataclasses.fields(self) if f.name != "trips"})


def load_batch(trips=None) -> TripBatch:
    """All (or the named) BMW i3 trips as a :class:`TripBatch`."""
    trips = tuple(trips or data.bmw_trip_ids())
    n = int(DT_S)
    frames = [data.load_bmw_trip(t) for t in trips]
    k_max = max((len(f) - 1) // n for f in frames)
    b = len(trips)
    out = {k: np.full((b, k_max), np.nan) for k in ("i2_A2", "t_amb_K", "p_heat_W", "p_ac_W", "t_hx_K")}
    out.update({k: np.full((b, k_max + 1), np.nan) for k in ("t_batt_K", "t_batt_max_K", "t_cab_K")})
    mask = np.zeros((b, k_max + 1), bool)
    for j, f in enumerate(frames):
        k = (len(f) - 1) // n
        win = lambda col: f[col].to_numpy()[: k * n].reshape(k, n)  # noqa: E731
        out["i2_A2"][j, :k] = (win("i_batt_A") ** 2).mean(axis=1)
        for col in ("p_heat_W", "p_ac_W"):
            out[col][j, :k] = np.nan_to_num(win(col)).mean(axis=1)
        for col in ("t_amb_K", "t_hx_K"):  # gaps in a window: the mean of its readings
            out[col][j, :k] = np.nanmean(win(col), axis=1)
        for col, src in (("t_batt_K", "t_batt_K"), ("t_batt_max_K", "t_batt_max_K"), ("t_cab_K", "t_cabin_K")):
            out[col][j, : k + 1] = f[src].to_numpy()[: k * n + 1 : n]
        mask[j, : k + 1] = True
    out["t_hx_K"] = pd.DataFrame(out["t_hx_K"].T).ffill().bfill().to_numpy().T  # short sensor gaps
    for col in ("i2_A2", "t_amb_K", "p_heat_W", "p_ac_W", "t_hx_K"):  # pad with the last value (masked anyway)
        a = out[col]
        last = np.array([a[j, np.flatnonzero(mask[j, 1:])[-1]] for j in range(b)])
        out[col] = np.where(np.isnan(a), last[:, None], a)
    if np.isnan(out["t_amb_K"]).any() or np.isnan(out["t_batt_K"][mask]).any():
        raise ValueError("a BMW trip has missing ambient or pack temperature readings")
    seasons = np.array([data.BMW_SEASONS[t[4]] for t in trips])
    return TripBatch(trips, seasons, mask=mask, **out)


# --------------------------------------------------------------------------- battery models
# Temperature alone identifies only the ratios R0/C and hA/C: the heat capacity is held at the
# plant's mass-based value (inside the i3 pack's PACK_MASS_KG x PACK_CP bracket) and R0(T), hA fitted.
BATTERY_FIELDS = ("r0_ref_ohm", "r0_ea_J_mol", "ha_W_K")
RELAX_FIELDS = ("ha_W_K",)


PACK_MASS_KG = 230.0  # BMW i3 60 Ah pack (bmw2013i3)
PACK_CP_J_KGK = (700.0, 1500.0)  # mass-averaged specific heat: aluminium housing .. cell stack


def battery_bounds(names) -> tuple[np.ndarray, np.ndarray]:
    """Physical bounds of the fitted fields: those of :class:`BatteryParams`, and for the total
    heat capacity the i3 pack's mass times a bracketing specific heat."""
    meta = {f.name: f.metadata["bounds"] for f in dataclasses.fields(BatteryParams)}
    meta["c_total_J_K"] = (PACK_MASS_KG * PACK_CP_J_KGK[0], PACK_MASS_KG * PACK_CP_J_KGK[1])
    return np.array([meta[k][0] for k in names]), np.array([meta[k][1] for k in names])


def simulate_battery(theta: dict, batch: TripBatch, joule: bool = True, p: BatteryParams | None = None) -> dict:
    """Two-state pack temperatures of every trip: ``t_batt``, ``t_core``, ``t_surf``, shape (B, K+1), in kelvin."""
    p = p or BatteryParams()
    c_tot = theta.get("c_total_J_K", p.c_total_J_K)
    c_core = c_tot * p.c_core_J_K / p.c_total_J_K
    c_surf = c_tot - c_core
    ha, g = theta["ha_W_K"], p.g_cs_W_K
    if joule:  # the fitted R0(T) law
        p_r0 = dataclasses.replace(p, r0_ref_ohm=theta["r0_ref_ohm"], r0_ea_J_mol=theta["r0_ea_J_mol"])
    tc = batch.t_batt_K[:, 0].copy()
    ts = tc.copy()
    k_n = batch.i2_A2.shape[1]
    core, surf = np.empty((len(tc), k_n + 1)), np.empty((len(tc), k_n + 1))
    core[:, 0], surf[:, 0] = tc, ts
    for k in range(k_n):
        q = batch.i2_A2[:, k] * battery.r0(tc, p_r0) if joule else 0.0
        q_cs = g * (tc - ts)
        tc = tc + DT_S * battery.core_heat_W(q, q_cs) / c_core
        ts = ts + DT_S * battery.surface_heat_W(q_cs, 0.0, 0.0, ts, batch.t_amb_K[:, k], ha) / c_surf
        core[:, k + 1], surf[:, k + 1] = tc, ts
    return {"t_batt": (c_core * core + c_surf * surf) / c_tot, "t_core": core, "t_surf": surf}


def _pooled_rmse(err: np.ndarray, mask: np.ndarray) -> float:
    return float(np.sqrt(np.mean(err[mask] ** 2)))


def fit_battery(batch: TripBatch, joule: bool = True) -> dict:
    """Least-squares fit of the battery thermal core (or the relaxation baseline) on ``batch``."""
    names = BATTERY_FIELDS if joule else RELAX_FIELDS
    lo, hi = battery_bounds(names)
    b = BatteryParams()
    x0 = np.array([getattr(b, k) if k != "c_total_J_K" else b.c_total_J_K for k in names])
    m = batch.mask[:, 1:]

    def res(v):
        pred = simulate_battery(dict(zip(names, v)), batch, joule=joule)["t_batt"]
        return (pred - batch.t_batt_K)[:, 1:][m]

    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=x0, xtol=1e-8, ftol=1e-10)
    return {"theta": dict(zip(names, sol.x.tolist())), "train_rmse_K": float(np.sqrt(np.mean(sol.fun ** 2))),
            "at_bound": [k for k, v, l_, h_ in zip(names, sol.x, lo, hi) if min(v - l_, h_ - v) <= 1e-6 * (h_ - l_)]}


def folds(trips, n_folds: int = N_FOLDS, seed: int = FOLD_SEED) -> list[list[str]]:
    """Trip groups for grouped cross-validation, stratified by season, deterministic in ``seed``."""
    rng = np.random.default_rng(seed)
    out: list[list[str]] = [[] for _ in range(n_folds)]
    for season in ("A", "B"):
        ts = sorted(t for t in trips if t[4] == season)
        for i, j in enumerate(rng.permutation(len(ts))):
            out[i % n_folds].append(ts[j])
    return [sorted(f) for f in out]


def _score(pred: np.ndarray, batch: TripBatch, meas: np.ndarray) -> float:
    m = batch.mask.copy()
    m[:, 0] = False  # the initial value is given to every model
    m &= ~np.isnan(meas)
    return _pooled_rmse(pred - meas, m)


def plant_theta(p: BatteryParams | None = None) -> dict:
    """The plant's own values of :data:`BATTERY_FIELDS` (no fit: what the closed-loop experiments simulate)."""
    p = p or PlantParams().battery
    return {k: getattr(p, k) for k in BATTERY_FIELDS}


def battery_holdout(batch: TripBatch, splits: dict[str, tuple[list[str], list[str]]],
                    plant: BatteryParams | None = None) -> pd.DataFrame:
    """Held-out pack-temperature RMSE of the two-state model and the baselines, per split.

    ``rmse_two_state_K`` is the model refitted on the split's training trips;
    ``rmse_plant_params_K`` the same model with the plant's own parameters (``plant``, default
    :class:`PlantParams`; not fitted to any trip), scored on the same held-out trips.
    """
    theta_plant = plant_theta(plant)
    rows = []
    for name, (train, test) in splits.items():
        tr, te = batch.subset(train), batch.subset(test)
        fit = fit_battery(tr)
        relax = fit_battery(tr, joule=False)
        y = te.t_batt_K
        rows.append({"split": name, "n_train": len(train), "n_test": len(test),
                     "windows": int(te.mask[:, 1:].sum()),
                     "rmse_two_state_K": _score(simulate_battery(fit["theta"], te)["t_batt"], te, y),
                     "rmse_plant_params_K": _score(simulate_battery(theta_plant, te, p=plant)["t_batt"], te, y),
                     "rmse_relaxation_K": _score(simulate_battery(relax["theta"], te, joule=False)["t_batt"], te, y),
                     "rmse_persistence_K": _score(np.repeat(y[:, :1], y.shape[1], axis=1), te, y),
                     "train_rmse_K": fit["train_rmse_K"], "at_bound": ",".join(fit["at_bound"]),
                     **{f"fit_{k}": v for k, v in fit["theta"].items()}})
    return pd.DataFrame(rows)


def grouped_splits(trips) -> dict[str, tuple[list[str], list[str]]]:
    """Train/test trip lists of the trip-grouped folds (:func:`folds`)."""
    fs = folds(trips)
    return {f"fold {i + 1}": (sorted(set(trips) - set(f)), f) for i, f in enumerate(fs)}


def season_splits(trips) -> dict[str, tuple[list[str], list[str]]]:
    """Train/test trip lists of leave-one-season-out (summer <-> winter)."""
    return {f"train {a}, test {b}": ([t for t in trips if data.BMW_SEASONS[t[4]] == a],
                                     [t for t in trips if data.BMW_SEASONS[t[4]] == b])
            for a, b in (("summer", "winter"), ("winter", "summer"))}


def pooled(df: pd.DataFrame) -> dict[str, float]:
    """Window-weighted pooled RMSE over the splits of a hold-out table."""
    w = df["windows"].to_numpy()
    return {c: float(np.sqrt((df[c].to_numpy() ** 2 * w).sum() / w.sum()))
            for c in ("rmse_two_state_K", "rmse_plant_params_K", "rmse_relaxation_K", "rmse_persistence_K")
            if c in df}


# --------------------------------------------------------------------------- cabin model
# The logged cabin temperature is clipped to [10.0, 39.84] degC by the logger: clipped readings
# are neither fitted nor scored, and each trip's cabin model starts at its first valid reading.
CABIN_VALID_K = (283.15 + 0.05, 273.15 + 39.8)
# Two HVAC inputs: "power" drives the cabin with the logged heating and A/C powers (heating
# through a first-order lag: the i3's heater warms a coolant loop); "supply" drives it with the
# logged heater-core/evaporator temperature through a supply conductance (blower flow x cp,
# constant because the blower speed is not logged).  The logs carry neither sky, sun nor speed, so
# the envelope's exterior is a fitted linear conductance ``ua_env_W_K`` to the logged ambient, and
# the unlogged fresh air a fitted conductance ``g_fresh_W_K`` of the air node.
CABIN_FIELDS = {"power": ("eta_heat", "tau_heat_s", "cop_ac", "g_fresh_W_K", "ua_env_W_K", "q_gain_W"),
                "supply": ("g_supply_W_K", "g_fresh_W_K", "ua_env_W_K", "q_gain_W")}
CABIN_BOUNDS = {"eta_heat": (0.3, 1.0),  # heater power reaching the cabin air (coolant loop, ducts)
                "tau_heat_s": (30.0, 1200.0),  # lag of the heater's coolant loop and heater core
                "cop_ac": (0.5, 4.0),  # cooling delivered per W of A/C power (R134a, i3)
                "g_supply_W_K": (1.0, 300.0),  # supply air flow x cp (0.001-0.3 kg/s)
                "g_fresh_W_K": (2.0, 150.0),  # unlogged outside air and leaks x cp (0.002-0.15 kg/s)
                "ua_env_W_K": (5.0, 300.0),  # envelope to ambient: the unlogged exterior, linear
                "q_gain_W": (0.0, 1500.0)}  # unlogged sun and occupants, constant per fit
CABIN_X0 = {"eta_heat": 0.8, "tau_heat_s": 200.0, "cop_ac": 2.0, "g_supply_W_K": 50.0, "g_fresh_W_K": 20.0,
            "ua_env_W_K": 60.0, "q_gain_W": 200.0}


def cabin_valid(batch: TripBatch) -> np.ndarray:
    """Windows whose cabin reading is a real (unclipped) measurement."""
    y = batch.t_cab_K
    return batch.mask & ~np.isnan(y) & (y > CABIN_VALID_K[0]) & (y < CABIN_VALID_K[1])


def cabin_start(batch: TripBatch) -> np.ndarray:
    """Index of each trip's first valid cabin reading (where its cabin model starts)."""
    v = cabin_valid(batch)
    if not v.any(axis=1).all():
        raise ValueError("a trip has no valid cabin reading")
    return v.argmax(axis=1)


def simulate_cabin(theta: dict, batch: TripBatch, hvac: str = "supply", c: CabinParams | None = None) -> np.ndarray:
    """The plant's three-node cabin air temperature of every trip, shape (B, K+1), in kelvin, with the
    HVAC input ``hvac``.

    Before a trip's first valid reading the nodes are held at the reading; from it on the
    model runs free (interior and envelope starting at the air reading).  The constant unlogged
    gain ``q_gain_W`` enters as the plant's transmitted sun (split by ``beta_trim``).
    """
    if hvac not in CABIN_FIELDS:
        raise ValueError(f"hvac must be one of {sorted(CABIN_FIELDS)}, got {hvac!r}")
    c = c or PlantParams().cabin
    k0 = cabin_start(batch)
    y = batch.t_cab_K
    ta = y[np.arange(len(k0)), k0].copy()
    tt, te = ta.copy(), ta.copy()
    q_heat = np.zeros(len(k0))
    out = np.empty_like(y)
    a_heat = 1.0 - np.exp(-1.0 / theta.get("tau_heat_s", 1.0))
    for k in range(batch.i2_A2.shape[1] + 1):
        before = k <= k0
        ta = np.where(before, y[:, k], ta)
        tt = np.where(before, y[:, k], tt)
        te = np.where(before, y[:, k], te)
        out[:, k] = ta
        if k == batch.i2_A2.shape[1]:
            break
        t_amb = batch.t_amb_K[:, k]
        for _ in range(int(DT_S)):  # 1 s sub-steps: the air node is stiff at 10 s under strong HVAC
            if hvac == "power":
                q_heat = q_heat + a_heat * (theta["eta_heat"] * batch.p_heat_W[:, k] - q_heat)
                q_hvac = q_heat - theta["cop_ac"] * batch.p_ac_W[:, k]
            else:
                q_hvac = theta["g_supply_W_K"] * (batch.t_hx_K[:, k] - ta)
            # the plant's balances; no blower or occupant term (unlogged: the constant gain stands in)
            q_air = cabin.air_heat_W(ta, tt, te, t_amb, q_hvac, 0.0, 0.0, theta["q_gain_W"], theta["g_fresh_W_K"], c)
            q_trim = cabin.trim_heat_W(ta, tt, te, theta["q_gain_W"], c)
            q_env = cabin.envelope_heat_W(ta, tt, te, 0.0, theta["ua_env_W_K"] * (t_amb - te), c)
            ta, tt, te = ta + q_air / c.c_air_J_K, tt + q_trim / c.c_trim_J_K, te + q_env / c.c_env_J_K
    return out


def _cabin_score_mask(batch: TripBatch) -> np.ndarray:
    m = cabin_valid(batch)
    m[np.arange(len(m)), cabin_start(batch)] = False  # the starting value is given to every model
    return m


def fit_cabin(batch: TripBatch, hvac: str = "supply") -> dict:
    """Least-squares fit of the cabin's free parameters (:data:`CABIN_FIELDS`) within :data:`CABIN_BOUNDS`."""
    names = CABIN_FIELDS[hvac]
    lo = np.array([CABIN_BOUNDS[k][0] for k in names])
    hi = np.array([CABIN_BOUNDS[k][1] for k in names])
    x0 = np.array([CABIN_X0[k] for k in names])
    m = _cabin_score_mask(batch)

    def res(v):
        return (simulate_cabin(dict(zip(names, v)), batch, hvac) - batch.t_cab_K)[m]

    sol = least_squares(res, x0, bounds=(lo, hi), x_scale=x0, xtol=1e-8, ftol=1e-10)
    return {"theta": dict(zip(names, sol.x.tolist())), "train_rmse_K": float(np.sqrt(np.mean(sol.fun ** 2))),
            "at_bound": [k for k, v, l_, h_ in zip(names, sol.x, lo, hi) if min(v - l_, h_ - v) <= 1e-6 * (h_ - l_)]}


def cabin_persistence(batch: TripBatch) -> np.ndarray:
    """The persistence baseline: each trip's cabin held at its first valid reading [K]."""
    k0 = cabin_start(batch)
    y0 = batch.t_cab_K[np.arange(len(k0)), k0]
    return np.repeat(y0[:, None], batch.t_cab_K.shape[1], axis=1)


def cabin_holdout(batch: TripBatch, splits, hvac: str = "supply") -> pd.DataFrame:
    """Held-out cabin RMSE of the fitted three-node cabin and of persistence, one row per split [K]."""
    rows = []
    for name, (train, test) in splits.items():
        tr, te = batch.subset(train), batch.subset(test)
        fit = fit_cabin(tr, hvac)
        y, m = te.t_cab_K, _cabin_score_mask(te)
        rows.append({"split": name, "hvac_input": hvac, "n_test": len(test), "windows": int(m.sum()),
                     "rmse_plant_K": _pooled_rmse(simulate_cabin(fit["theta"], te, hvac) - y, m),
                     "rmse_persistence_K": _pooled_rmse(cabin_persistence(te) - y, m),
                     "train_rmse_K": fit["train_rmse_K"], "at_bound": ",".join(fit["at_bound"]),
                     **{f"fit_{k}": v for k, v in fit["theta"].items()}})
    return pd.DataFrame(rows)


def spread(batch: TripBatch, theta: dict) -> dict[str, float]:
    """Measured hottest-cell minus mean pack reading against the model's core-minus-mean scale [K]."""
    meas = (batch.t_batt_max_K - batch.t_batt_K)[batch.mask & ~np.isnan(batch.t_batt_max_K)]
    sim = simulate_battery(theta, batch)
    model = (sim["t_core"] - sim["t_batt"])[batch.mask]
    return {"measured_mean_K": float(meas.mean()), "measured_p95_K": float(np.percentile(meas, 95)),
            "model_mean_K": float(model.mean()), "model_p95_K": float(np.percentile(model, 95)),
            "n_measured": int(meas.size)}


def heldout_predictions(batch: TripBatch, splits, what: str = "battery") -> np.ndarray:
    """Each trip's prediction from the fit that did not see it: ``[B, K+1]`` in ``batch``'s order
    (``what`` = ``battery`` for the two-state pack, ``cabin`` for the supply-driven cabin)."""
    out = np.full_like(batch.t_batt_K, np.nan)
    for train, test in splits.values():
        tr, te = batch.subset(train), batch.subset(test)
        if what == "battery":
            pred = simulate_battery(fit_battery(tr)["theta"], te)["t_batt"]
        elif what == "cabin":
            pred = simulate_cabin(fit_cabin(tr)["theta"], te)
        else:
            raise ValueError(f"what must be 'battery' or 'cabin', got {what!r}")
        for j, t in enumerate(test):
            out[batch.trips.index(t)] = pred[j]
    return out


# --------------------------------------------------------------------------- charge limit
CHARGE_BIN_MIN_SAMPLES = 60  # a 1 K bin of the BMS temperature needs a minute of data to count
CHARGE_GRID_K = 0.5  # resolution of the ramp's corner temperatures


def charge_envelope(trips=None) -> dict:
    """The charge (regeneration) currents the i3's BMS allowed, and the linear ramp that envelopes them.

    For every whole degree of the BMS pack temperature with at least
    :data:`CHARGE_BIN_MIN_SAMPLES` samples over all trips, the largest charge current seen.  The
    ramp ``I_max clip((T - T0) / (T1 - T0), 0, 1)`` (the form of
    :func:`openev.physics.battery.charge_current_limit`) has ``I_max`` = the largest charge
    current of all trips and the corners ``T0 < T1`` (on a 0.5 K grid) that lie closest to the
    observations from above: the ramp never falls below what the car did, and exceeds it by
    the least summed margin.  Drivers rarely brake at the limit, so the envelope is a lower
    bound on the true limit where data are sparse.

    Returns
    -------
    dict
        ``bins`` (DataFrame: ``t_K``, ``i_chg_max_obs_A``, ``n``), ``i_chg_max_A``, ``t_chg_zero_K``,
        ``t_chg_full_K`` and ``margin_A`` (mean margin of the ramp over the observed bins below ``T1``;
        the corners minimise the summed margin over all bins).
    """
    rows: dict[float, list] = {}
    for trip in trips or data.bmw_trip_ids():
        f = data.load_bmw_trip(trip)
        t = f["t_batt_K"].to_numpy()
        i = f["i_batt_A"].to_numpy()
        ok = np.isfinite(t) & np.isfinite(i)
        for tk in np.unique(np.round(t[ok], 2)):
            m = ok & (np.round(t, 2) == tk)
            n_old, i_old = rows.get(tk, [0, 0.0])
            rows[tk] = [n_old + int(m.sum()), max(i_old, float(np.max(-i[m])))]
    bins = pd.DataFrame([(k, v[1], v[0]) for k, v in sorted(rows.items())], columns=["t_K", "i_chg_max_obs_A", "n"])
    bins = bins[bins["n"] >= CHARGE_BIN_MIN_SAMPLES].reset_index(drop=True)
    t_obs, i_obs = bins["t_K"].to_numpy(), np.maximum(bins["i_chg_max_obs_A"].to_numpy(), 0.0)
    i_max = float(i_obs.max())
    # the corners on whole and half degrees Celsius inside the parameters' physical bounds
    bounds = {f.name: f.metadata["bounds"] for f in dataclasses.fields(BatteryParams)}

    def grid(name):
        lo, hi = bounds[name]
        c = np.arange(np.ceil((lo - ZERO_C_K) / CHARGE_GRID_K), np.floor((hi - ZERO_C_K) / CHARGE_GRID_K) + 1)
        return np.clip(np.round(ZERO_C_K + c * CHARGE_GRID_K, 9), lo, hi)

    def ramp(t0, t1):  # the plant's own limit (physics.battery), at a SOC below the taper
        p = dataclasses.replace(BatteryParams(), i_chg_max_A=i_max, t_chg_zero_K=float(t0), t_chg_full_K=float(t1))
        return battery.charge_current_limit(t_obs, 0.0, p)

    best = None
    for t0 in grid("t_chg_zero_K"):
        for t1 in grid("t_chg_full_K"):
            if t1 <= t0:
                continue
            r = ramp(t0, t1)
            if np.all(r >= i_obs - 1e-9):
                margin = float(np.sum(r - i_obs))
                if best is None or margin < best[0] - 1e-9:
                    best = (margin, t0, t1)
    margin, t0, t1 = best
    n_below = int(np.sum(t_obs < t1))
    r = ramp(t0, t1)
    return {"bins": bins, "i_chg_max_A": i_max, "t_chg_zero_K": float(t0), "t_chg_full_K": float(t1),
            "margin_A": float(np.sum((r - i_obs)[t_obs < t1])) / max(n_below, 1)}
