"""Tables and value macros that follow from the committed per-run KPIs alone (no simulation).

Each derivation reads run tables (``results/runs/<experiment>.csv`` through
:func:`openev.experiments.load`) and returns a :class:`Derived`: the rendered text of every
table and value file it produces, by path, and the frames a notebook shows or plots.
The notebooks write ``outputs`` (:func:`openev.report.write_rendered`); gate G13 re-derives
every one of them from the committed runs and compares them with the committed files byte
for byte (:func:`differences`), so a hand-edited run, table or macro fails ``make test``.

What needs simulation (trajectories re-run for a figure, the FMU's open-loop cross-check)
stays in the notebooks and is checked by the gates that recompute it.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import control, metrics, paths, report, scenarios
from . import experiments as ex
from .params import PlantParams
from .units import k_to_c


@dataclass
class Derived:
    """What a derivation produced: rendered files by path, and frames for display and figures."""

    outputs: dict[Path, str] = field(default_factory=dict)
    frames: dict[str, pd.DataFrame] = field(default_factory=dict)

    def table(self, df: pd.DataFrame, stem: str, **kw) -> None:
        self.outputs |= report.render_table(df, stem, **kw)
        self.frames[stem] = df

    def values(self, stem: str, vals: dict) -> None:
        self.outputs |= report.render_values(stem, vals)
        self.frames[f"values:{stem}"] = pd.DataFrame([{"macro": k, "value": v if isinstance(v, str) else v[0]}
                                                      for k, v in vals.items()])


# --------------------------------------------------------------------------- reader names
# what a reader sees in tables and figures instead of code identifiers (the CSVs keep the identifiers)
PARAMETER_LABELS = {
    "cabin.c_air_J_K": "cabin air capacity $C_{air}$", "cabin.c_trim_J_K": "trim capacity $C_{trim}$",
    "cabin.h_forced_W_m2K_per_m_s": "outside forced convection $h_v$", "body.tau_glazing": r"glazing transmittance $\tau_g$",
    "heat_pump.cop_cool_ref": "cooling COP", "heat_pump.cop_heat_ref": "heating COP",
    "battery.r0_ref_ohm": "pack resistance $R_0$", "battery.ha_W_K": "pack-to-ambient $hA$",
    "battery.c_core_J_K": "core capacity $C_{core}$", "guards.co2_guard_ppm": "shield CO$_2$ threshold",
    "guards.t_batt_guard_margin": "shield pack-temperature margin",
}


MODEL_LABELS = {"nominal": "nominal physics", "blackbox": "black-box MLP", "koopman": "Koopman (EDMD)",
                "sciml": "Sci-ML (physics + residual)", "oracle": "oracle (the plant)"}


def latex_sci(x: float, digits: int = 1) -> str:
    """A number in LaTeX scientific notation (``0.0018`` -> ``1.8\\times10^{-3}``)."""
    mant, exp = f"{x:.{digits}e}".split("e")
    return f"{mant}\\times10^{{{int(exp)}}}"


def parameter_label(path: str) -> str:
    """Reader name of a perturbed parameter (``battery.r0_ref_ohm`` -> ``pack resistance $R_0$``)."""
    return PARAMETER_LABELS.get(path, path)


def variant_label(variant: str) -> str:
    """Reader name of a parameter variant (``battery.r0_ref_ohm*0.8`` -> ``pack resistance $R_0$ -20 %``)."""
    path, _, factor = variant.partition("*")
    if not factor:
        return variant
    return f"{parameter_label(path)} {percent_change(float(factor))}"


def percent_change(factor: float) -> str:
    """A scale factor as a signed percentage for LaTeX (``0.8`` -> ``$-$20\\,\\%``)."""
    d = 100.0 * (factor - 1.0)
    return f"{'$-$' if d < 0 else '+'}{abs(d):.0f}\\,\\%"


def design_labels() -> dict[str, str]:
    """Reader names of the MPC's design steps (each adds one choice to the step above), from their configurations."""
    st = ex.DESIGN_STEPS
    return {"plain": "first weights, plain CEM", "bounds": "+ proposals at an input bound",
            "steps": "+ coordinate-step proposals", "pump_floor": "+ pump floor",
            "weights": "+ re-chosen weights",
            "air_floor_0.20": f"outside-air floor {st['air_floor_0.20'].fresh_flow_min:.2f}",
            "air_floor_0.25": f"outside-air floor {st['air_floor_0.25'].fresh_flow_min:.2f}",
            "air_floor_0.22": f"outside-air floor {st['air_floor_0.22'].fresh_flow_min:.2f} (kept)",
            "offset_free": "+ offset-free prediction",
            "grad_80": f"+ gradient weight {st['grad_80'].weights.grad:.0f}",
            "heat_floor": f"+ heating air floor {st['heat_floor'].fresh_flow_min_heating:.2f}",
            "selected": "+ baseline proposal (the paper's MPC)"}


def scenario_label(key: str) -> str:
    """Reader name of a scenario (``REAL_hot`` -> ``REAL hot US06``)."""
    return scenarios.get(key).label


def site_label(site: str) -> str:
    """Reader name of a bundled TMY3 site from its file name (``golden`` -> ``Golden, CO``)."""
    from . import data

    parts = data.WEATHER_SITES[site].split("_")  # country_state_station_TMY3
    station = parts[2].replace(".", " ").replace("-", " ")
    city = station.split()[0] if not station.startswith("San ") else " ".join(station.split()[:2])
    return f"{city}, {parts[1]}" + (" (Washington Dulles)" if site == "sterling" else "")


MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def _band(lo, hi, fmt=".0f", unit="") -> str:
    return f"{lo:{fmt}}--{hi:{fmt}}{unit}" if lo != hi else f"{lo:{fmt}}{unit}"


# the family bands that print as "<prefix><lo>--<hi><suffix>": (field, prefix, format, suffix)
_WEATHER_BANDS = (("t_amb_C", "", ".1f", "\\,$^\\circ$C"), ("i_sol_W_m2", "", ".0f", "\\,W/m$^2$"),
                  ("rh_pct", "RH ", ".0f", "\\,\\%"))
_TRIP_BANDS = (("traffic", "speed $\\times$", ".2f", ""), ("n_occ", "", "d", " occ."), ("soc", "SOC ", ".2f", ""))


def _band_words(f, bands) -> list[str]:
    return [f"{prefix}{_band(*getattr(f, k), fmt)}{suffix}" for k, prefix, fmt, suffix in bands if getattr(f, k) is not None]


def family_words(sc) -> str:
    """What a seed of the family draws, in words for the scenario tables (:class:`openev.scenarios.Family`)."""
    f = sc.family
    if f is None:
        return "one trip"
    parts = [f"day $\\pm${f.day_window_d}\\,d"] if f.day_window_d is not None else []
    if f.start_hour is not None:
        parts.append(f"start {_band(*f.start_hour, '02.0f')}\\,h")
    if f.t_start_C is not None:
        lo, hi = f.t_start_C
        parts.append(f"start $\\le{hi:.0f}\\,^\\circ$C" if lo <= -40 else f"start $\\ge{lo:.0f}\\,^\\circ$C"
                     if hi >= 45 else f"start {_band(lo, hi)}\\,$^\\circ$C")
    parts += _band_words(f, _WEATHER_BANDS)
    if f.cycles is not None:
        parts.append(f"{_band(*f.n_cycles, 'd')} of {'/'.join(c.upper() for c in f.cycles)}")
    parts += _band_words(f, _TRIP_BANDS)
    return "; ".join(parts)


def scenario_table(keys=None) -> pd.DataFrame:
    """The paper's scenario table with reader names (the cycles counted, the weather in words and units, what
    a seed draws); ``keys``: other families (the held-out ones) than the paper's six."""
    keys = list(keys or scenarios.SCENARIOS)
    tab = scenarios.table() if keys == list(scenarios.SCENARIOS) else pd.DataFrame([
        {"key": sc.key, "label": sc.label, "duration_s": sc.duration_s, "n_occ": sc.n_occ,
         "t_air0_C": float(k_to_c(sc.t_air0_K)), "t_batt0_C": float(k_to_c(sc.t_batt0_K)), "t_set_C": float(k_to_c(sc.t_set_K)),
         "clo": sc.clo, "met": sc.met} for sc in map(scenarios.get, keys)])
    rows = []
    for s in map(scenarios.get, keys):
        w = s.weather
        if isinstance(w, scenarios.FixedWeather):
            weather = f"fixed {k_to_c(w.t_amb_K):.0f} $^\\circ$C, {w.i_sol_W_m2:.0f} W/m$^2$"
        else:
            h, m = divmod(round(60 * w.start_hour), 60)
            weather = f"TMY3 {site_label(w.site)}, {w.day} {MONTHS[w.month - 1]} {h:02d}:{m:02d}"
        runs = [(c, len(list(g))) for c, g in itertools.groupby(s.cycles)]  # consecutive repeats, in driving order
        rows.append({"cycles": " + ".join(f"{n}$\\times${c.upper()}" if n > 1 else c.upper() for c, n in runs),
                     "weather": weather, "family": family_words(s)})
    return tab.assign(cycles=[r["cycles"] for r in rows], weather=[r["weather"] for r in rows],
                      family=[r["family"] for r in rows])


# the gain metrics as they appear in macro names
METRIC_MACROS = {"energy_kWh": "Energy", "comfort_rmse": "Comfort", "co2_max_ppm": "Co", "grad_mean_K": "Grad",
                 "health_pct": "Health"}
GAIN_TEX_COLUMNS = {m: metrics.LABELS[m] + " [\\%]" for m in metrics.GAIN_METRICS}


# --------------------------------------------------------------------------- notebook 09
SPREAD_CV_THRESHOLD_PCT = 10.0  # a family whose rule-based energy varies between trips by more is "spread"


def closed_loop(runs: pd.DataFrame) -> Derived:
    """The main result (six scenarios x 15 paired seeds): gains, statistics, KPI means, headline macros."""
    out = Derived()
    g = ex.gains(runs)
    st = ex.statistics(g)
    st["label"] = st.metric.map(metrics.LABELS)
    st["scenario_label"] = st.scenario.map(scenario_label)
    out.frames["gains"] = g
    # columns that are constant (every cell unanimous: the same exact p and r_rb) go to the caption's macros
    shown = ["scenario_label", "label", "n", "mean_gain_pct", "min_gain_pct"]
    shown += [c for c in ("rbc", "p_holm") if st[c].nunique() > 1]
    out.table(st, "tab10_main_gains", display=st[shown],
              formats={"mean_gain_pct": ".1f", "min_gain_pct": ".1f", "rbc": ".2f", "p_holm": ".1e"},
              tex_columns={"scenario_label": "scenario", "label": "metric", "n": "seeds", "mean_gain_pct": "mean gain [\\%]",
                           "min_gain_pct": "min gain [\\%]", "rbc": "$r_{rb}$", "p_holm": "$p_{Holm}$"},
              raw_latex=("label",))
    kpi = runs.groupby(["scenario", "controller"])[list(metrics.ALL_METRICS)].mean().reset_index()
    out.table(kpi, "tab10b_main_kpis", formats={m: ".3f" for m in metrics.ALL_METRICS})
    pos = int((st.mean_gain_pct > 0).sum())
    sig = int(((st.p_holm < 0.01) & (st.rbc == 1.0)).sum())
    real = st[st.scenario == "REAL_hot"].set_index("metric")
    mpc = runs[runs.controller == "mpc"]
    vals = {"MainComparisons": (len(st), "d"), "MainPositive": (pos, "d"), "MainSignificant": (sig, "d"),
            "MainSeeds": (len(ex.MAIN_SEEDS), "d"),
            "MainViolationsMpc": (float(mpc.violation_s.sum()), ".0f"),
            "MainShieldPct": (float(mpc.shield_pct.mean()), ".1f"),
            "MainWorstGain": (float(st.mean_gain_pct.min()), ".1f"),
            "MainPHolmMax": (float(st.p_holm.max()), ".1e"),
            "MainRbcMin": (float(st.rbc.min()), ".2f"),
            # what the main table's caption says of the columns it leaves out (constant when every cell is unanimous)
            "MainTableNote": (rf"In every cell $r_{{rb}}={st.rbc.iloc[0]:.2f}$ and $p_{{Holm}}={latex_sci(st.p_holm.iloc[0])}$: "
                              "every seed favours the MPC, so the exact two-sided Wilcoxon $p$ is the smallest "
                              f"possible for {len(ex.MAIN_SEEDS)} pairs, times {len(st)} by Holm's correction."
                              if st.rbc.nunique() == 1 and st.p_holm.nunique() == 1 else
                              "Rank-biserial correlation $r_{rb}$ and Holm-corrected $p$ per cell."),
            # per-seed gains that are not positive (they break a cell's unanimity), and the worst of them
            "MainSeedGainsNotPositive": (int((g.gain_pct <= 0).sum()), "d"), "MainSeedGains": (len(g), "d"),
            "MainWorstSeedGain": (float(g.gain_pct.min()), ".1f")}
    for m, name in METRIC_MACROS.items():
        vals[f"RealHotGain{name}"] = (real.loc[m, "mean_gain_pct"], ".1f")
    # the magnitudes behind the smallest mean gain: its metric, the comfort and the pack gradient of both
    # controllers in its scenario (a gain is only as meaningful as what it is a share of)
    worst = st.loc[st.mean_gain_pct.idxmin()]
    by = kpi[kpi.scenario == worst.scenario].set_index("controller")
    vals["MainWorstScenario"] = scenario_label(worst.scenario)
    for c, tag in (("mpc", "Mpc"), ("rule_based_tuned", "Rb")):
        vals[f"MainWorstValue{tag}"] = (float(by.loc[c, worst.metric]), ".3f")
        vals[f"MainWorstPmv{tag}"] = (float(by.loc[c, "comfort_rmse"]), ".2f")
        vals[f"MainWorstGrad{tag}"] = (float(by.loc[c, "grad_mean_K"]), ".2f")
        vals[f"MainWorstEnergy{tag}"] = (float(by.loc[c, "energy_kWh"]), ".3f")
    vals["MainWorstSeedsAgainst"] = (int((g[(g.scenario == worst.scenario) & (g.metric == worst.metric)].gain_pct
                                          <= 0).sum()), "d")
    # every mean that is not positive, worst first, in words the paper prints ("the comfort of A hot-soak
    # (-5.0\,\%)"), and the energy of each controller in those scenarios
    bad = st[st.mean_gain_pct <= 0].sort_values("mean_gain_pct")
    words = [f"the {metrics.LABELS[r.metric][0].lower() + metrics.LABELS[r.metric][1:]} of {scenario_label(r.scenario)} "
             f"(${r.mean_gain_pct:.1f}$\\,\\%)" for r in bad.itertuples()]
    vals["MainNotPositiveList"] = (", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1
                                   else words[0] if words else "none")
    vals["MainNotPositive"] = (len(bad), "d")
    # against the production default (the second row of the comparison)
    st_d = ex.statistics(ex.gains(runs, baseline="rule_based"))
    vals |= {"MainPositiveDefault": (int((st_d.mean_gain_pct > 0).sum()), "d"),
             "MainSignificantDefault": (int(((st_d.p_holm < 0.01) & (st_d.rbc == 1.0)).sum()), "d"),
             "MainWorstGainDefault": (float(st_d.mean_gain_pct.min()), ".1f")}
    mag = magnitudes(runs)
    out.table(mag, "tab10g_magnitudes", display=mag.assign(scenario=mag.scenario.map(scenario_label),
                                                           metric=mag.metric.map(metrics.LABELS))[
                  ["scenario", "metric", "unit", "default", "tuned", "mpc", "diff_tuned", "gain_tuned_pct", "gain_default_pct"]],
              formats={"default": ".3g", "tuned": ".3g", "mpc": ".3g", "diff_tuned": "+.3g", "gain_tuned_pct": "+.1f",
                       "gain_default_pct": "+.1f"},
              tex_columns={"scenario": "scenario", "metric": "metric", "unit": "unit", "default": "default",
                           "tuned": "tuned", "mpc": "MPC", "diff_tuned": "MPC $-$ tuned",
                           "gain_tuned_pct": "vs tuned [\\%]", "gain_default_pct": "vs default [\\%]"},
              raw_latex=("metric", "unit"))
    for m, name in METRIC_MACROS.items():
        for sc in scenarios.SCENARIOS:
            tag = sc.replace("_", "")
            vals[f"GainTuned{tag}{name}"] = (float(mag[(mag.scenario == sc) & (mag.metric == m)].gain_tuned_pct.iloc[0]), ".1f")
            vals[f"GainDefault{tag}{name}"] = (float(mag[(mag.scenario == sc) & (mag.metric == m)].gain_default_pct.iloc[0]),
                                               ".1f")
    # what the tuned baseline changed, in the evaluation: energy and comfort of both rule-based rows
    kd = kpi.set_index(["scenario", "controller"])
    for sc in scenarios.SCENARIOS:
        tag = sc.replace("_", "")
        for c, ct in (("rule_based", "Default"), ("rule_based_tuned", "Tuned"), ("mpc", "Mpc")):
            vals[f"Kpi{tag}{ct}Energy"] = (float(kd.loc[(sc, c), "energy_kWh"]), ".2f")
            vals[f"Kpi{tag}{ct}Comfort"] = (float(kd.loc[(sc, c), "comfort_rmse"]), ".2f")
    sp = spread(runs)
    out.table(sp, "tab10h_spread", display=sp.assign(scenario=sp.scenario.map(scenario_label)),
              formats={c: ".0f" for c in sp.columns if c.endswith("_cv_pct")} | {"energy_mean": ".2f",
                                                                                  "energy_min": ".2f", "energy_max": ".2f"},
              tex_columns={"scenario": "scenario", "controller": "controller", "energy_mean": "energy [kWh]",
                           "energy_min": "min", "energy_max": "max"}
              | {f"{m}_cv_pct": f"CV {metrics.LABELS[m]} [\\%]" for m in metrics.GAIN_METRICS},
              raw_latex=tuple(f"{m}_cv_pct" for m in metrics.GAIN_METRICS))
    rb_cv = sp[sp.controller == CONTROLLER_LABELS["rule_based_tuned"]].energy_kWh_cv_pct
    rb0_cv = sp[sp.controller == CONTROLLER_LABELS["rule_based"]].energy_kWh_cv_pct
    vals |= {"SpreadEnergyCvMinTuned": (float(rb_cv.min()), ".0f"), "SpreadEnergyCvMaxTuned": (float(rb_cv.max()), ".0f"),
             "SpreadEnergyCvMinDefault": (float(rb0_cv.min()), ".0f"),
             "SpreadFamiliesOverTen": (int((rb0_cv >= SPREAD_CV_THRESHOLD_PCT).sum()), "d"),
             "SpreadCvThresholdPct": (SPREAD_CV_THRESHOLD_PCT, ".0f")}
    out.values("closed_loop", vals)
    return out


CONTROLLER_LABELS = {"rule_based": "rule-based, production default", "rule_based_tuned": "rule-based, tuned",
                     "mpc": "shielded Sci-ML MPC"}
UNITS = {"energy_kWh": "kWh", "comfort_rmse": "PMV", "co2_max_ppm": "ppm", "grad_mean_K": "K", "health_pct": "\\%"}


def magnitudes(runs: pd.DataFrame) -> pd.DataFrame:
    """Per scenario and metric: the seed means of the three controllers, the MPC's absolute difference from the
    tuned baseline, and its mean per-seed gain over each rule-based row (the 6 x 5 table against both baselines)."""
    mean = runs.groupby(["scenario", "controller"])[list(metrics.GAIN_METRICS)].mean()
    gt = ex.gains(runs).groupby(["scenario", "metric"]).gain_pct.mean()
    gd = ex.gains(runs, baseline="rule_based").groupby(["scenario", "metric"]).gain_pct.mean()
    rows = []
    for sc in runs.scenario.unique():
        for m in metrics.GAIN_METRICS:
            d, t, c = (float(mean.loc[(sc, k), m]) for k in ("rule_based", "rule_based_tuned", "mpc"))
            rows.append({"scenario": sc, "metric": m, "unit": UNITS[m], "default": d, "tuned": t, "mpc": c,
                         "diff_tuned": c - t, "gain_tuned_pct": float(gt[(sc, m)]), "gain_default_pct": float(gd[(sc, m)])})
    return pd.DataFrame(rows)


def spread(runs: pd.DataFrame) -> pd.DataFrame:
    """Between-seed spread per family and controller: the coefficient of variation of every gain KPI, and
    the energy's mean and range (:func:`openev.experiments.seed_spread`)."""
    sp = ex.seed_spread(runs)
    rows = []
    for (sc, c), g in sp.groupby(["scenario", "controller"], sort=False):
        gi = g.set_index("metric")
        rows.append({"scenario": sc, "controller": CONTROLLER_LABELS[c],
                     **{f"{m}_cv_pct": 100.0 * float(gi.loc[m, "cv"]) for m in metrics.GAIN_METRICS},
                     "energy_mean": float(gi.loc["energy_kWh", "mean"]), "energy_min": float(gi.loc["energy_kWh", "min"]),
                     "energy_max": float(gi.loc["energy_kWh", "max"])})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- notebook 09: equal comfort
def fronts(runs: pd.DataFrame, par: pd.DataFrame) -> pd.DataFrame:
    """The energy-comfort points of every family (seed means over :data:`openev.experiments.PARETO_SEEDS`): the
    tuned baseline at each comfort-target offset (0: main's runs), the MPC at each comfort-weight scale (1:
    main's), and the production default."""
    seeds = list(ex.PARETO_SEEDS)
    m = runs[runs.seed.isin(seeds)]
    rows = []
    for sc in runs.scenario.unique():
        pts = [("rule_based", 0.0, m[(m.scenario == sc) & (m.controller == "rule_based")]),
               ("rule_based_tuned", 0.0, m[(m.scenario == sc) & (m.controller == "rule_based_tuned")]),
               ("mpc", 1.0, m[(m.scenario == sc) & (m.controller == "mpc")])]
        pts += [("rule_based_tuned", o, par[(par.scenario == sc) & (par.variant == ex.offset_variant(o))])
                for o in ex.PARETO_OFFSETS_K]
        pts += [("mpc", f, par[(par.scenario == sc) & (par.variant == f"mpc:comfort*{f:g}")]) for f in ex.PARETO_COMFORT_SCALES]
        for c, knob, d in pts:
            if sorted(d.seed) != seeds:
                raise ValueError(f"front of {sc}: {c} at {knob} has seeds {sorted(d.seed)}, expected {seeds}")
            rows.append({"scenario": sc, "controller": c, "knob": knob, "energy_kWh": float(d.energy_kWh.mean()),
                         "comfort_rmse": float(d.comfort_rmse.mean())})
    return pd.DataFrame(rows)


def _interp_front(x, y, at):
    """Piecewise-linear y(x) along a front's points sorted by x; NaN outside their range."""
    order = np.argsort(x)
    x, y = np.asarray(x)[order], np.asarray(y)[order]
    return float(np.interp(at, x, y)) if x[0] <= at <= x[-1] else float("nan")


def _at_equal(rb, mpc, rb0, mpc0, x, y):
    """The MPC's saving in ``y`` at equal ``x`` (both lower-is-better) and how it was found: on the tuned
    baseline's front interpolated at the MPC's ``x``; else on the MPC's front interpolated at the baseline's;
    else, where the fronts do not overlap in ``x``, whether the MPC dominates (better in both) every
    baseline point, with the difference between the two evaluated designs."""
    v = _interp_front(rb[x], rb[y], mpc0[x])
    if np.isfinite(v):
        return v - mpc0[y], "on the baseline's front"
    v = _interp_front(mpc[x], mpc[y], rb0[x])
    if np.isfinite(v):
        return rb0[y] - v, "on the MPC's front"
    if (mpc0[x] < rb[x]).all() and (mpc0[y] < rb[y]).all():
        return rb0[y] - mpc0[y], "MPC dominates"
    return float("nan"), "fronts do not overlap"


def equal_comfort(fr: pd.DataFrame) -> pd.DataFrame:
    """Per family: the energy the MPC saves at equal comfort (PMV RMS) and the comfort it gains at equal
    energy, by :func:`_at_equal` (interpolation along a front, never extrapolation; where the MPC dominates
    every point of the baseline's front, the difference between the evaluated designs, a lower bound
    on neither axis but a dominance)."""
    rows = []
    for sc, g in fr.groupby("scenario", sort=False):
        rb, mpc = g[g.controller == "rule_based_tuned"], g[g.controller == "mpc"]
        rb0, mpc0 = rb[rb.knob == 0.0].iloc[0], mpc[mpc.knob == 1.0].iloc[0]
        saved, how_e = _at_equal(rb, mpc, rb0, mpc0, "comfort_rmse", "energy_kWh")
        gained, how_c = _at_equal(rb, mpc, rb0, mpc0, "energy_kWh", "comfort_rmse")
        ref_e = rb0.energy_kWh if how_e != "on the baseline's front" else saved + mpc0.energy_kWh
        rows.append({"scenario": sc, "mpc_energy_kWh": mpc0.energy_kWh, "mpc_comfort_rmse": mpc0.comfort_rmse,
                     "rb_energy_kWh": rb0.energy_kWh, "rb_comfort_rmse": rb0.comfort_rmse,
                     "energy_saved_kWh": saved, "energy_saved_pct": 100.0 * saved / ref_e, "energy_how": how_e,
                     "comfort_gained": gained, "comfort_how": how_c})
    return pd.DataFrame(rows)


def pareto(runs: pd.DataFrame, par: pd.DataFrame) -> Derived:
    """The fronts and the comparison at equal comfort (and at equal energy)."""
    out = Derived()
    fr = fronts(runs, par)
    out.table(fr, "tab10i_fronts", formats={"knob": "g", "energy_kWh": ".3f", "comfort_rmse": ".3f"})
    eq = equal_comfort(fr)
    out.table(eq, "tab10j_equal_comfort", display=eq.assign(scenario=eq.scenario.map(scenario_label))[
                  ["scenario", "rb_comfort_rmse", "rb_energy_kWh", "mpc_comfort_rmse", "mpc_energy_kWh", "energy_saved_kWh",
                   "energy_saved_pct", "energy_how", "comfort_gained", "comfort_how"]],
              formats={"rb_comfort_rmse": ".3f", "rb_energy_kWh": ".3f", "mpc_comfort_rmse": ".3f", "mpc_energy_kWh": ".3f",
                       "energy_saved_kWh": "+.3f", "energy_saved_pct": "+.0f", "comfort_gained": "+.3f"},
              tex_columns={"scenario": "scenario", "rb_comfort_rmse": "tuned PMV RMS", "rb_energy_kWh": "tuned [kWh]",
                           "mpc_comfort_rmse": "MPC PMV RMS", "mpc_energy_kWh": "MPC [kWh]",
                           "energy_saved_kWh": "saved at equal comfort [kWh]", "energy_saved_pct": "[\\%]",
                           "energy_how": "found", "comfort_gained": "PMV RMS gained at equal energy",
                           "comfort_how": "found"})
    vals = {"ParetoSeeds": (len(ex.PARETO_SEEDS), "d"), "ParetoOffsetMin": (min(ex.PARETO_OFFSETS_K), ".1f"),
            "ParetoOffsetMax": (max(ex.PARETO_OFFSETS_K), ".1f"),
            "ParetoScaleMin": (min(ex.PARETO_COMFORT_SCALES), "g"), "ParetoScaleMax": (max(ex.PARETO_COMFORT_SCALES), "g"),
            "EqualComfortFound": (int(eq.energy_saved_kWh.notna().sum()), "d"),
            "EqualComfortSavedPositive": (int((eq.energy_saved_kWh > 0).sum()), "d"),
            "EqualComfortDominates": (int((eq.energy_how == "MPC dominates").sum()), "d"),
            "EqualComfortNoOverlap": (int((eq.energy_how == "fronts do not overlap").sum()), "d"),
            "EqualEnergyFound": (int(eq.comfort_gained.notna().sum()), "d"),
            "EqualEnergyGainedPositive": (int((eq.comfort_gained > 0).sum()), "d")}
    for r in eq.itertuples():
        tag = r.scenario.replace("_", "")
        ok = np.isfinite(r.energy_saved_kWh)
        vals[f"EqComfortSaved{tag}"] = (r.energy_saved_kWh, ".2f") if ok else "none"
        vals[f"EqComfortSavedPct{tag}"] = (r.energy_saved_pct, ".0f") if ok else "none"
        vals[f"EqComfortHow{tag}"] = r.energy_how
        vals[f"FrontEnergyDiff{tag}"] = (r.rb_energy_kWh - r.mpc_energy_kWh, ".2f")
        vals[f"FrontComfortDiff{tag}"] = (r.mpc_comfort_rmse - r.rb_comfort_rmse, ".3f")
    out.values("pareto", vals)
    out.frames["fronts"], out.frames["equal"] = fr, eq
    return out


def _cell_words(cells: pd.DataFrame, col: str) -> str:
    """Scenario x metric cells in words for the paper ("the comfort RMSE of HO Tampa humid ($-7.2$\\,\\%)")."""
    words = [f"the {metrics.LABELS[r.metric][0].lower() + metrics.LABELS[r.metric][1:]} of {scenario_label(r.scenario)} "
             f"(${getattr(r, col):.1f}$\\,\\%)" for r in cells.itertuples()]
    return ", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else words[0] if words else "none"


def heldout(held: pd.DataFrame) -> Derived:
    """The frozen designs on the six held-out families (15 seeds each), scored once: the MPC's gains over the tuned
    baseline and over the production default, with the magnitudes."""
    out = Derived()
    mag = magnitudes(held)
    st = ex.statistics(ex.gains(held))
    mag = mag.merge(st[["scenario", "metric", "p_holm", "rbc"]], on=["scenario", "metric"])
    out.table(mag, "tab10e_heldout", display=mag.assign(scenario=mag.scenario.map(scenario_label),
                                                        metric=mag.metric.map(metrics.LABELS))[
                  ["scenario", "metric", "unit", "tuned", "mpc", "diff_tuned", "gain_tuned_pct", "gain_default_pct", "rbc"]],
              formats={"tuned": ".3g", "mpc": ".3g", "diff_tuned": "+.3g", "gain_tuned_pct": "+.1f",
                       "gain_default_pct": "+.1f", "rbc": ".2f"},
              tex_columns={"scenario": "family", "metric": "metric", "unit": "unit", "tuned": "tuned", "mpc": "MPC",
                           "diff_tuned": "MPC $-$ tuned", "gain_tuned_pct": "vs tuned [\\%]",
                           "gain_default_pct": "vs default [\\%]", "rbc": "$r_{rb}$"},
              raw_latex=("metric", "unit"))
    en = mag[mag.metric == "energy_kWh"]
    out.values("heldout", {
        "HeldoutFamilies": (held.scenario.nunique(), "d"), "HeldoutSeeds": (len(ex.HELDOUT_SEEDS), "d"),
        "HeldoutCells": (len(mag), "d"), "HeldoutPositive": (int((mag.gain_tuned_pct > 0).sum()), "d"),
        "HeldoutPositiveDefault": (int((mag.gain_default_pct > 0).sum()), "d"),
        "HeldoutSignificant": (int(((st.p_holm < 0.01) & (st.rbc == 1.0)).sum()), "d"),
        "HeldoutEnergyPositive": (int((en.gain_tuned_pct > 0).sum()), "d"),
        "HeldoutWorstGain": (float(mag.gain_tuned_pct.min()), ".1f"),
        "HeldoutWorstCell": f"{scenario_label(mag.loc[mag.gain_tuned_pct.idxmin(), 'scenario'])}/"
                            f"{metrics.LABELS[mag.loc[mag.gain_tuned_pct.idxmin(), 'metric']]}",
        "HeldoutViolationsMpc": (float(held[held.controller == "mpc"].violation_s.sum()), ".0f"),
        "HeldoutViolationRunsMpc": (int((held[held.controller == "mpc"].violation_s > 0).sum()), "d"),
        "HeldoutNotPositiveList": _cell_words(mag[mag.gain_tuned_pct <= 0].sort_values("gain_tuned_pct"), "gain_tuned_pct"),
        "HeldoutNotPositiveDefaultList": _cell_words(mag[mag.gain_default_pct <= 0].sort_values("gain_default_pct"),
                                                     "gain_default_pct")})
    out.frames["gains"] = ex.gains(held)
    return out


# --------------------------------------------------------------------------- notebook 10
def ablation(abl: pd.DataFrame, runs: pd.DataFrame) -> Derived:
    """The MPC with each of the five prediction models against the same tuned-baseline runs (seeds 0-2), and the
    information-parity ablation (seeds 0-4): no preview, and a state estimate instead of the true state."""
    out = Derived()
    rb = runs[(runs.controller == "rule_based_tuned") & runs.seed.isin(ex.ABLATION_SEEDS)]
    rows = []
    for model in ex.MODELS:
        g = ex.gains(pd.concat([rb, abl[abl.model == model]]), candidate=("mpc", model))
        for m in metrics.GAIN_METRICS:
            rows.append({"model": model, "metric": m, "mean_gain_pct": g[g.metric == m].gain_pct.mean(),
                         "positive_of_6": int((g[g.metric == m].groupby("scenario").gain_pct.mean() > 0).sum())})
    tab = pd.DataFrame(rows)
    wide = tab.pivot(index="model", columns="metric", values="mean_gain_pct").loc[list(ex.MODELS)].reset_index()
    out.frames["wide"] = wide
    out.table(tab, "tab11_ablation", display=wide.assign(model=wide.model.map(MODEL_LABELS)),
              formats={m: ".1f" for m in metrics.GAIN_METRICS},
              tex_columns={"model": "prediction model"} | GAIN_TEX_COLUMNS)
    mean_all = tab.groupby("model").mean_gain_pct.mean()
    n_pos = tab.groupby("model").positive_of_6.sum()  # scenario x metric means improved, of 30
    out.values("ablation", {f"Abl{m.capitalize()}MeanGain": (mean_all[m], ".1f") for m in ex.MODELS}
               | {f"Abl{m.capitalize()}Positive": (int(n_pos[m]), "d") for m in ex.MODELS}
               | {"AblCells": (len(metrics.GAIN_METRICS) * runs.scenario.nunique(), "d"),
                  "AblSeeds": (len(ex.ABLATION_SEEDS), "d")})
    # information parity: the paper's MPC (main's runs) and its two reduced-information variants, seeds 0-4
    seeds = list(ex.INFO_SEEDS)
    base = runs[runs.seed.isin(seeds) & (runs.controller == "rule_based_tuned")]
    full = runs[runs.seed.isin(seeds) & (runs.controller == "mpc")]
    rows = []
    for name, cand in (("full state and preview", full),) + tuple(
            (INFO_LABELS[v], abl[(abl.variant == v)].assign(variant="nominal")) for v in ex.INFO_VARIANTS):
        g = ex.gains(pd.concat([base, cand]))
        means = cand.groupby("scenario")[list(metrics.GAIN_METRICS)].mean().mean()
        for m in metrics.GAIN_METRICS:
            gm = g[g.metric == m]
            rows.append({"information": name, "metric": m, "mean_gain_pct": gm.gain_pct.mean(),
                         "positive_of_6": int((gm.groupby("scenario").gain_pct.mean() > 0).sum()),
                         "mean_over_families": float(means[m])})
    info = pd.DataFrame(rows)
    wide = info.pivot(index="information", columns="metric", values="mean_gain_pct")
    wide = wide.loc[list(dict.fromkeys(info.information))].reset_index()
    out.table(info, "tab11b_information", display=wide, formats={m: "+.1f" for m in metrics.GAIN_METRICS},
              tex_columns={"information": "what the MPC knows"} | GAIN_TEX_COLUMNS)
    pos = info.groupby("information", sort=False).positive_of_6.sum()
    meang = info.groupby("information", sort=False).mean_gain_pct.mean()
    out.values("information", {"InfoSeeds": (len(seeds), "d"),
                               "InfoFullPositive": (int(pos.iloc[0]), "d"), "InfoFullMeanGain": (float(meang.iloc[0]), ".1f"),
                               "InfoPersistencePositive": (int(pos.iloc[1]), "d"),
                               "InfoPersistenceMeanGain": (float(meang.iloc[1]), ".1f"),
                               "InfoEstimatedPositive": (int(pos.iloc[2]), "d"),
                               "InfoEstimatedMeanGain": (float(meang.iloc[2]), ".1f")})
    out.frames["information"] = wide
    return out


INFO_LABELS = {"mpc:persistence": "no preview (persistence forecast)",
               "mpc:estimated": "state estimated from noisy sensors (EKF)"}


# --------------------------------------------------------------------------- notebook 11
def sensitivity(sens: pd.DataFrame) -> Derived:
    """Gains under each +-20 % variant (one at a time), per parameter, factor and metric."""
    out = Derived()
    g = ex.gains(sens, by=("variant", "scenario"))
    g["parameter"] = g.variant.str.partition("*")[0]
    g["factor"] = g.variant.str.partition("*")[2].astype(float)
    agg = g.groupby(["parameter", "factor", "metric"]).agg(mean_gain_pct=("gain_pct", "mean"),
                                                            min_gain_pct=("gain_pct", "min")).reset_index()
    shown = agg.assign(parameter=agg.parameter.map(parameter_label), metric=agg.metric.map(metrics.LABELS),
                       factor=[percent_change(f) for f in agg.factor])
    out.table(agg, "tab12_sensitivity", formats={"mean_gain_pct": ".1f", "min_gain_pct": ".1f"}, display=shown,
              raw_latex=("parameter", "factor", "metric"),
              tex_columns={"parameter": "parameter", "factor": "change", "metric": "metric",
                           "mean_gain_pct": "mean gain [\\%]", "min_gain_pct": "min over scenarios [\\%]"})
    worst = g.groupby(["variant", "metric"]).gain_pct.mean()
    cells = ex.sensitivity_cells(sens)  # what gate G11 counts
    n_neg = cells[cells <= 0].reset_index().metric.value_counts()  # the exceptions by metric
    out.frames["worst"] = worst.sort_values().to_frame()
    out.values("sensitivity", {"SensVariants": (g.variant.nunique(), "d"), "SensSeeds": (sens.seed.nunique(), "d"),
                               "SensSeedFirst": (int(sens.seed.min()), "d"), "SensSeedLast": (int(sens.seed.max()), "d"),
                               "SensCells": (int(len(cells)), "d"), "SensCellsPositive": (int((cells > 0).sum()), "d"),
                               "SensCellsNegativeGrad": (int(n_neg.get("grad_mean_K", 0)), "d"),
                               "SensCellsNegativeComfort": (int(n_neg.get("comfort_rmse", 0)), "d"),
                               "SensCellsNegativeEnergy": (int(n_neg.get("energy_kWh", 0)), "d"),
                               "SensWorstCellVariant": parameter_label(cells.idxmin()[0].partition("*")[0])
                               + " " + percent_change(float(cells.idxmin()[0].partition("*")[2])),
                               "SensWorstMeanGain": (float(worst.min()), ".1f"),
                               "SensWorstCellGain": (float(cells.min()), ".2f"),
                               "SensPositive": (int((worst > 0).sum()), "d"),
                               "SensComparisons": (int(len(worst)), "d")})
    return out


# --------------------------------------------------------------------------- notebook 12
def fmu_gains(fmu_runs: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """Gains of the MPC on the FMU plant beside the same seed's gains on the Python plant (what G12 counts)."""
    g_fmu = ex.gains(fmu_runs).set_index(["scenario", "metric"]).gain_pct
    g_py = ex.gains(runs[runs.seed.isin(ex.FMU_SEEDS)]).set_index(["scenario", "metric"]).gain_pct
    return pd.DataFrame([{"scenario": s, "metric": m, "gain_fmu_pct": v, "gain_python_pct": g_py[(s, m)],
                          "gap_pct_points": v - g_py[(s, m)]} for (s, m), v in g_fmu.items()])


def fmu(fmu_runs: pd.DataFrame, runs: pd.DataFrame) -> Derived:
    """The closed loop on the FMU: gains per scenario and metric, and how far they are from the Python plant's."""
    out = Derived()
    tab = fmu_gains(fmu_runs, runs)
    wide = tab.pivot(index="scenario", columns="metric", values="gain_fmu_pct")[list(metrics.GAIN_METRICS)]
    wide = wide.loc[list(scenarios.SCENARIOS)].reset_index()
    out.frames["wide"] = wide
    out.table(tab, "tab02_fmu_gains", display=wide.assign(scenario=wide.scenario.map(scenario_label)),
              formats={m: ".1f" for m in metrics.GAIN_METRICS},
              tex_columns={"scenario": "scenario"} | GAIN_TEX_COLUMNS)
    out.values("fmu", {
        "FmuPositive": (int((tab.gain_fmu_pct > 0).sum()), "d"), "FmuComparisons": (len(tab), "d"),
        "FmuSeed": (ex.FMU_SEEDS[0], "d"),
        "FmuMinGain": (float(tab.gain_fmu_pct.min()), ".1f"),
        "FmuMaxGap": (float(tab.gap_pct_points.abs().max()), ".1f"),
        "FmuMedianGap": (float(tab.gap_pct_points.abs().median()), ".1f"),
        "FmuViolations": (float(fmu_runs[fmu_runs.controller == "mpc"].violation_s.sum()), ".0f")}
        | {f"FmuMinGain{name}": (float(tab[tab.metric == m].gain_fmu_pct.min()), ".2f") for m, name in METRIC_MACROS.items()})
    return out


# --------------------------------------------------------------------------- notebook 08
def design(design_runs: pd.DataFrame) -> Derived:
    """How the MPC was chosen: per design step, the cells with a positive mean and positive on every development seed."""
    out = Derived()
    rb = design_runs[design_runs.controller == "rule_based"]
    rows = []
    for step in ex.DESIGN_STEPS:
        cand = design_runs[design_runs.variant == f"design:{step}"].assign(variant="nominal")
        gd = ex.gains(pd.concat([rb, cand]), baseline="rule_based")
        cell = gd.groupby(["scenario", "metric"]).gain_pct.agg(["mean", "min"]).reset_index()
        w = cell.loc[cell["mean"].idxmin()]
        rows.append({"step": step, "step_label": design_labels()[step], "cells_mean_positive": int((cell["mean"] > 0).sum()),
                     "cells_all_seeds_positive": int((cell["min"] > 0).sum()), "cells": len(cell),
                     "worst_mean_gain_pct": float(w["mean"]),
                     "worst_cell": f"{scenario_label(w.scenario)}/{metrics.LABELS[w.metric]}",
                     "worst_seed_gain_pct": float(cell["min"].min())})
    sel = pd.DataFrame(rows)
    out.table(sel, "tab10c_mpc_design", formats={"worst_mean_gain_pct": ".1f", "worst_seed_gain_pct": ".1f"},
              display=sel.drop(columns="step"),
              tex_columns={"step_label": "design step", "cells_mean_positive": "mean $>0$",
                           "cells_all_seeds_positive": "every seed $>0$", "cells": "cells",
                           "worst_mean_gain_pct": "worst mean [\\%]", "worst_cell": "worst cell",
                           "worst_seed_gain_pct": "worst seed [\\%]"}, raw_latex=("worst_cell",))
    by = sel.set_index("step")
    cfg = control.MPCConfig()

    def all_seeds(step):
        return (int(by.loc[step].cells_all_seeds_positive), "d")

    def worst_seed(step):
        return (float(by.loc[step].worst_seed_gain_pct), ".2f")

    out.values("design", {
        "DesignSeeds": (len(ex.DESIGN_SEEDS), "d"), "DesignSeedFirst": (min(ex.DESIGN_SEEDS), "d"),
        "DesignSeedLast": (max(ex.DESIGN_SEEDS), "d"),
        "DesignPlainPositive": (int(sel.iloc[0].cells_mean_positive), "d"),
        "DesignSelectedPositive": (int(sel.iloc[-1].cells_mean_positive), "d"),
        "DesignSelectedAllSeeds": (int(sel.iloc[-1].cells_all_seeds_positive), "d"),
        "DesignAirLowAllSeeds": all_seeds("air_floor_0.20"), "DesignAirHighAllSeeds": all_seeds("air_floor_0.25"),
        "DesignWeightsAllSeeds": all_seeds("weights"), "DesignAirLowWorstSeed": worst_seed("air_floor_0.20"),
        "DesignSelectedWorstSeed": (float(sel.iloc[-1].worst_seed_gain_pct), ".2f"),
        "DesignSelectedWorstMean": (float(sel.iloc[-1].worst_mean_gain_pct), ".1f"),
        "DesignSelectedWorstCell": sel.iloc[-1].worst_cell,
        "DesignFloorAllSeeds": all_seeds("air_floor_0.22"), "DesignFloorWorstSeed": worst_seed("air_floor_0.22"),
        "MpcOffsetGain": (cfg.offset_gain, ".1f"),
        "DesignOffsetAllSeeds": all_seeds("offset_free"), "DesignOffsetWorstSeed": worst_seed("offset_free"),
        "DesignGradWeightBefore": (ex.DESIGN_STEPS["offset_free"].weights.grad, ".0f"),
        "MpcGradWeight": (cfg.weights.grad, ".0f"),
        "DesignGradAllSeeds": all_seeds("grad_80"), "DesignGradWorstSeed": worst_seed("grad_80"),
        "DesignHeatFloorAllSeeds": all_seeds("heat_floor"), "DesignHeatFloorWorstSeed": worst_seed("heat_floor"),
        "DesignAirLow": (ex.DESIGN_STEPS["air_floor_0.20"].fresh_flow_min, ".2f"),
        "DesignAirHigh": (ex.DESIGN_STEPS["air_floor_0.25"].fresh_flow_min, ".2f"),
        "MpcFreshMin": (cfg.fresh_min, ".2f"), "MpcFreshFlowMin": (cfg.fresh_flow_min, ".2f"),
        "MpcFreshFlowMinHeating": (cfg.fresh_flow_min_heating, ".2f")})
    return out


def design_check(check: pd.DataFrame) -> Derived:
    """The last three design steps under every +-20 % variant on development seed 100."""
    out = Derived()
    rb = check[check.controller == "rule_based"]
    rows, low = [], {}
    for step in ex.DESIGN_CHECK_STEPS:
        cand = check[check.variant.str.startswith(f"design:{step}@")]
        cand = cand.assign(variant=[ex.split_variant(v)[1] for v in cand.variant])
        gc = ex.gains(pd.concat([rb, cand]), by=("variant", "scenario"), baseline="rule_based")
        w = gc.loc[gc.gain_pct.idxmin()]
        low[step] = gc[gc.gain_pct <= 0]
        rows.append({"step": step, "step_label": design_labels()[step], "cells": len(gc),
                     "cells_positive": int((gc.gain_pct > 0).sum()), "worst_gain_pct": float(w.gain_pct),
                     "worst_cell": f"{scenario_label(w.scenario)}/{metrics.LABELS[w.metric]}, {variant_label(w.variant)}"})
    chk = pd.DataFrame(rows)
    out.table(chk, "tab10d_design_check", formats={"worst_gain_pct": ".2f"}, display=chk.drop(columns="step"),
              tex_columns={"step_label": "design step", "cells": "cells", "cells_positive": "gain $>0$",
                           "worst_gain_pct": "worst [\\%]", "worst_cell": "worst cell (variant)"},
              raw_latex=("worst_cell",))
    out.frames["grad_80_not_positive"] = low["grad_80"]
    by = chk.set_index("step")
    # what the outside-air floor costs on the cold day: heat to bring 0.01 of the blower's maximum
    # flow from the mean outside temperature to the setpoint, and the heating floor in L/s
    p = PlantParams()
    cold = scenarios.get("REAL_cold")
    t_out = float(cold.disturbances(ex.DESIGN_CHECK_SEEDS[0], p.vehicle).t_amb_K.mean())
    hp, cab = p.heat_pump, p.cabin
    q_per_hundredth = 0.01 * hp.m_blow_max_kg_s * cab.cp_air_J_kgK * (cold.t_set_K - t_out)
    floor_lps = control.MPCConfig().fresh_flow_min_heating * hp.m_blow_max_kg_s / cab.rho_air_kg_m3 * 1e3
    out.values("design_check", {
        "FloorColdAmbientC": (float(k_to_c(t_out)), ".0f"), "FloorHeatPerHundredthW": (q_per_hundredth, ".0f"),
        "FloorHeatingLps": (floor_lps, ".0f"),
        "DesignCheckSeed": (ex.DESIGN_CHECK_SEEDS[0], "d"), "DesignCheckCells": (int(by.cells.iloc[0]), "d"),
        "DesignCheckGradPositive": (int(by.loc["grad_80"].cells_positive), "d"),
        "DesignCheckGradNegative": (int(len(low["grad_80"])), "d"),
        "DesignCheckGradWorst": (float(by.loc["grad_80"].worst_gain_pct), ".2f"),
        "DesignCheckHeatFloorPositive": (int(by.loc["heat_floor"].cells_positive), "d"),
        "DesignCheckHeatFloorWorst": (float(by.loc["heat_floor"].worst_gain_pct), ".2f"),
        "DesignCheckSelectedPositive": (int(by.loc["selected"].cells_positive), "d"),
        "DesignCheckSelectedWorst": (float(by.loc["selected"].worst_gain_pct), ".2f")})
    return out


# --------------------------------------------------------------------------- claimed vs reproduced
CLAIMS = paths.PAPER / "claims.csv"


def value_texts() -> dict[str, str]:
    """Every macro of ``results/values`` with the text the paper prints for it."""
    out = {}
    for f in sorted(paths.VALUES.glob("*.csv")):
        v = pd.read_csv(f, keep_default_na=False, dtype=str)
        out |= dict(zip(v.macro, v.text))
    return out


def claims() -> Derived:
    """The overview's headline numbers beside this project's value of the same quantity.

    ``paper/claims.csv`` holds, per quantity, the number the overview states (typed from it,
    with where it says so), a template of this project's figure in macro names
    (``{SurOodSciml}``) and where the definitions differ; the template is filled from
    ``results/values`` (as generated), so the table cannot drift from the values.
    """
    out = Derived()
    spec = pd.read_csv(CLAIMS, dtype=str, keep_default_na=False)
    texts = value_texts()

    def fill(template: str) -> str:
        names = re.findall(r"\{([A-Za-z]+)\}", template)
        missing = [n for n in names if n not in texts]
        if missing:
            raise KeyError(f"{CLAIMS.name}: no value macro {missing} in results/values")
        return re.sub(r"\{([A-Za-z]+)\}", lambda m: texts[m.group(1)], template)

    tab = spec.assign(ours=spec.ours.map(fill), difference=spec.difference.map(fill))
    out.table(tab, "tab00_claims", display=tab[["quantity", "claimed", "ours", "difference"]],
              align=r"p{0.25\linewidth}p{0.10\linewidth}p{0.16\linewidth}p{0.35\linewidth}",
              tex_columns={"quantity": "quantity", "claimed": "overview", "ours": "this artifact",
                           "difference": "where the definitions differ"})
    md = ["| quantity | overview | this artifact | where the definitions differ |", "|---|---|---|---|"]
    md += [f"| {r.quantity} | {r.claimed} | {r.ours} | {r.difference} |" for r in tab.itertuples()]
    out.outputs[paths.TABLES / "tab00_claims.md"] = "\n".join(md) + "\n"
    return out


# --------------------------------------------------------------------------- the registry
# derivation -> (the experiments it reads, in argument order; the function)
DERIVATIONS = {
    "closed_loop": (("main",), closed_loop),
    "pareto": (("main", "pareto"), pareto),
    "heldout": (("heldout",), heldout),
    "baseline_design": (("baseline_design",), lambda runs: baseline_search(runs)),
    "ablation": (("ablation", "main"), ablation),
    "sensitivity": (("sensitivity",), sensitivity),
    "fmu": (("fmu", "main"), fmu),
    "design": (("design",), design),
    "design_check": (("design_check",), design_check),
    "claims": ((), claims),  # from results/values (written by the other derivations and notebooks)
}


def derive(name: str, loaded: dict[str, pd.DataFrame] | None = None) -> Derived:
    """Run the derivation ``name`` of :data:`DERIVATIONS` on the committed runs (or on ``loaded``)."""
    inputs, fn = DERIVATIONS[name]
    loaded = loaded if loaded is not None else {}
    return fn(*(loaded[e] if e in loaded else ex.load(e) for e in inputs))


def check() -> tuple[list[str], int]:
    """(every derived file whose committed text differs from its re-derivation, the number of files compared).

    Each derivation runs once on runs loaded once; every value ``.tex`` is compared with its
    full-precision CSV twin.
    """
    loaded = {e: ex.load(e) for e in {e for inputs, _ in DERIVATIONS.values() for e in inputs}}
    outputs = {name: derive(name, loaded).outputs for name in DERIVATIONS}
    out = []
    for tex in sorted(paths.VALUES.glob("*.tex")):  # every macro file against its full-precision twin
        twin = tex.with_suffix(".csv")
        if twin.is_file():
            v = pd.read_csv(twin, keep_default_na=False, dtype=str)
            if report.render_values(tex.stem, dict(zip(v.macro, v.text)))[tex] != tex.read_text(encoding="utf-8"):
                out.append(f"{tex.relative_to(paths.ROOT)} differs from its twin {twin.name} (edited by hand?)")
    for name, rendered in outputs.items():
        for path, text in rendered.items():
            committed = Path(path)
            if not committed.is_file():
                out.append(f"{committed.relative_to(paths.ROOT)} is missing (derivation {name!r})")
            elif committed.read_text(encoding="utf-8") != text:
                old, new = committed.read_text(encoding="utf-8").splitlines(), text.splitlines()
                first = next((i for i, (a, b) in enumerate(zip(old, new)) if a != b), min(len(old), len(new)))
                show = lambda lines: lines[first] if first < len(lines) else "<end of file>"  # noqa: E731
                out.append(f"{committed.relative_to(paths.ROOT)} differs from its re-derivation from results/runs "
                           f"({name!r}), line {first + 1}: committed {show(old)!r}, derived {show(new)!r}")
    return out, sum(len(r) for r in outputs.values())


def differences() -> list[str]:
    """Every derived file whose committed text differs from its re-derivation from ``results/runs`` (:func:`check`)."""
    return check()[0]


# --------------------------------------------------------------------------- notebook 08: the baseline's tuning
def baseline_search(bd: pd.DataFrame) -> Derived:
    """The tuning of the rule-based baseline, replayed from its committed runs: every candidate's score, the
    chosen settings beside the production default's, and what they changed on the development seeds."""
    from .experiments import baseline as bl
    from .experiments import freeze

    out = Derived()
    ids = list(ex.Run.__dataclass_fields__)
    by_key = {tuple(r[k] for k in ids): r for r in bd.to_dict("records")}

    def lookup(rs):
        missing = [r for r in rs if tuple(getattr(r, k) for k in ids) not in by_key]
        if missing:
            raise ValueError(f"baseline_design.csv lacks a run the search evaluates: {missing[0]}")
        return pd.DataFrame([by_key[tuple(getattr(r, k) for k in ids)] for r in rs])

    tuned, hist = bl.search(lookup, list(scenarios.SCENARIOS))
    if tuned != freeze.tuned_config():
        raise ValueError("the search replayed from baseline_design.csv chooses another baseline than "
                         "results/design_freeze.json holds: run `make design`")
    hist = hist.assign(change=[_settings_words(bl.config_of(v)) for v in hist.variant])
    out.table(hist, "tab10k_baseline_search", display=hist.assign(chosen=hist.chosen.map({True: "yes", False: ""}))[
                  ["round", "group", "change", "score", "chosen"]],
              raw_latex=("change",),
              formats={"score": ".3f"},
              tex_columns={"round": "round", "group": "group", "change": "settings (changed from the default)",
                           "score": "score $J/J_{default}$", "chosen": "chosen"})
    default = control.RuleBasedConfig()
    rows = [{"setting": f, "default": getattr(default, f), "tuned": getattr(tuned, f)}
            for f in (x.name for x in dataclasses.fields(tuned)) if getattr(default, f) != getattr(tuned, f)]
    settings = pd.DataFrame(rows)
    shown = settings.assign(setting=settings.setting.map(lambda f: SETTING_LABELS.get(f, f)),
                            default=[_setting_text(r.setting, r.default) for r in settings.itertuples()],
                            tuned=[_setting_text(r.setting, r.tuned) for r in settings.itertuples()])
    out.table(settings, "tab10l_baseline_settings", raw_latex=("setting", "default", "tuned"), display=shown,
              tex_columns={"setting": "setting", "default": "production default", "tuned": "tuned"})
    # the development seeds' means of the chosen and the default settings
    chosen = bd[bd.variant == bl.variant_of(tuned)].groupby("scenario")[list(metrics.GAIN_METRICS) + ["objective_J"]].mean()
    dflt = bd[bd.variant == "nominal"].groupby("scenario")[list(metrics.GAIN_METRICS) + ["objective_J"]].mean()
    vals = {"BaselineCandidates": (len(hist), "d"), "BaselineRuns": (len(bd), "d"), "BaselineRounds": (bl.ROUNDS, "d"),
            "BaselineGroups": (len(bl.SEARCH), "d"), "BaselineScore": (float(hist.score.min()), ".3f"),
            "BaselineSettingsChanged": (len(settings), "d")}
    for sc in scenarios.SCENARIOS:
        tag = sc.replace("_", "")
        for name, d in (("Default", dflt), ("Tuned", chosen)):
            vals[f"Dev{tag}{name}Energy"] = (float(d.loc[sc, "energy_kWh"]), ".2f")
            vals[f"Dev{tag}{name}Comfort"] = (float(d.loc[sc, "comfort_rmse"]), ".2f")
    out.values("baseline_design", vals)
    out.frames["history"], out.frames["settings"] = hist, settings
    return out


SETTING_LABELS = {
    "kp_per_K": "thermostat gain [1/K]", "ti_s": "thermostat integral time [s]", "blow_min": "blower floor",
    "batt_cool_on_K": "pack cooling on", "batt_cool_off_K": "pack cooling off", "batt_heat_on_K": "pack heating on",
    "batt_heat_off_K": "pack heating off", "pump_idle": "idling pump command", "share_batt": "pack share of the capacity",
    "comp_batt": "compressor while conditioning the pack", "fresh_min": "fresh-air floor",
    "co2_on_ppm": "CO$_2$ trigger on [ppm]", "co2_off_ppm": "CO$_2$ trigger off [ppm]",
    "comfort_target": "PMV-neutral comfort target (R8)", "rad_sun_K_per_kW": "radiant excess per transmitted kW [K/kW]",
    "rad_amb": "radiant share of the ambient-to-air difference", "target_offset_K": "comfort-target offset [K]"}


def _setting_text(name: str, value) -> str:
    if name.endswith("_K") and name.startswith("batt"):
        return f"{k_to_c(value):.0f} $^\\circ$C"
    if isinstance(value, bool):
        return "on" if value else "off"
    return f"{value:g}"


def _settings_words(cfg) -> str:
    """The settings of a candidate that differ from the production default, in words for the history table."""
    default = control.RuleBasedConfig()
    parts = [f"{SETTING_LABELS.get(f.name, f.name)} {_setting_text(f.name, getattr(cfg, f.name))}"
             for f in dataclasses.fields(cfg) if getattr(cfg, f.name) != getattr(default, f.name)
             and f.name not in ("rad_sun_K_per_kW", "rad_amb")]
    return "; ".join(parts) or "production default"
