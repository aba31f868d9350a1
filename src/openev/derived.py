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

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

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


def scenario_table() -> pd.DataFrame:
    """The paper's scenario table with reader names (the cycles counted, the weather in words and units)."""
    tab = scenarios.table()
    rows = []
    for s in scenarios.SCENARIOS.values():
        w = s.weather
        if isinstance(w, scenarios.FixedWeather):
            weather = f"fixed {k_to_c(w.t_amb_K):.0f} $^\\circ$C, {w.i_sol_W_m2:.0f} W/m$^2$"
        else:
            h, m = divmod(round(60 * w.start_hour), 60)
            weather = f"TMY3 {site_label(w.site)}, {w.day} {MONTHS[w.month - 1]} {h:02d}:{m:02d}"
        runs = [(c, len(list(g))) for c, g in itertools.groupby(s.cycles)]  # consecutive repeats, in driving order
        rows.append({"cycles": " + ".join(f"{n}$\\times${c.upper()}" if n > 1 else c.upper() for c, n in runs),
                     "weather": weather})
    return tab.assign(cycles=[r["cycles"] for r in rows], weather=[r["weather"] for r in rows])


# the gain metrics as they appear in macro names
METRIC_MACROS = {"energy_kWh": "Energy", "comfort_rmse": "Comfort", "co2_max_ppm": "Co", "grad_mean_K": "Grad",
                 "health_pct": "Health"}
GAIN_TEX_COLUMNS = {m: metrics.LABELS[m] + " [\\%]" for m in metrics.GAIN_METRICS}


# --------------------------------------------------------------------------- notebook 09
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
    for c, tag in (("mpc", "Mpc"), ("rule_based", "Rb")):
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
    out.values("closed_loop", vals)
    return out


def design_gains(rb: pd.DataFrame, mpc_runs: pd.DataFrame, variant: str) -> pd.DataFrame:
    """Per-seed gains of the MPC design ``variant`` over the rule-based runs ``rb`` (paired by seed)."""
    cand = mpc_runs[(mpc_runs.controller == "mpc") & (mpc_runs.variant == variant)].assign(variant="nominal")
    return ex.gains(pd.concat([rb, cand]))


def heldout(runs: pd.DataFrame, held: pd.DataFrame) -> Derived:
    """The design before the last step and the paper's MPC on the evaluation seeds and on fresh seeds 200-229."""
    out = Derived()
    scen, prior, metric = ex.HELDOUT_SCENARIO, f"design:{ex.HELDOUT_PRIOR}", "energy_kWh"
    g = ex.gains(runs)
    rb_eval = runs[(runs.scenario == scen) & (runs.controller == "rule_based")]
    rb_held = held[held.controller == "rule_based"]
    sets = {("heat_floor", "evaluation"): design_gains(rb_eval, held[held.seed.isin(ex.MAIN_SEEDS)], prior),
            ("selected", "evaluation"): g[g.scenario == scen],
            ("heat_floor", "held-out"): design_gains(rb_held, held, prior),
            ("selected", "held-out"): design_gains(rb_held, held, "nominal")}
    rows = []
    for (design, seed_set), gd in sets.items():
        for m, grp in gd.groupby("metric", sort=False):
            rows.append({"design": design, "seeds": seed_set, "n": len(grp), "metric": m, "label": metrics.LABELS[m],
                         "mean_gain_pct": grp.gain_pct.mean(), "min_gain_pct": grp.gain_pct.min(),
                         "not_positive": int((grp.gain_pct <= 0).sum())})
    ho = pd.DataFrame(rows)
    reader = {"heat_floor": "before the baseline proposal", "selected": "the paper's MPC"}
    out.table(ho, "tab10e_heldout", display=ho.assign(design=ho.design.map(reader))[
                  ["design", "seeds", "n", "label", "mean_gain_pct", "min_gain_pct", "not_positive"]],
              formats={"mean_gain_pct": ".1f", "min_gain_pct": ".1f"},
              tex_columns={"design": "design", "seeds": "seeds", "n": "n", "label": "metric",
                           "mean_gain_pct": "mean gain [\\%]", "min_gain_pct": "min gain [\\%]",
                           "not_positive": "seeds $\\le 0$"}, raw_latex=("label",))
    ho_i = ho.set_index(["design", "seeds", "metric"])
    prior_gain = sets[("heat_floor", "evaluation")].query("metric == @metric").set_index("seed").gain_pct
    sel_gain = sets[("selected", "evaluation")].query("metric == @metric").set_index("seed").gain_pct
    out.frames["prior_gain"], out.frames["selected_gain"] = prior_gain.to_frame(), sel_gain.to_frame()
    loss_seed = int(prior_gain.idxmin())

    def cell(design, seed_set, col):
        return float(ho_i.loc[(design, seed_set, metric), col])

    def not_positive(design):
        return int(ho[(ho.design == design) & (ho.seeds == "held-out")].not_positive.sum())

    out.values("heldout", {
        "PriorLossSeed": (loss_seed, "d"), "PriorLossGain": (float(prior_gain.min()), ".1f"),
        "PriorNotPositive": (int((prior_gain <= 0).sum()), "d"),
        "SelectedLossSeedGain": (float(sel_gain[loss_seed]), ".1f"),
        "HeldoutSeeds": (len(ex.HELDOUT_SEEDS), "d"), "HeldoutSeedFirst": (min(ex.HELDOUT_SEEDS), "d"),
        "HeldoutSeedLast": (max(ex.HELDOUT_SEEDS), "d"),
        "HeldoutSelectedNotPositive": (not_positive("selected"), "d"),
        "HeldoutPriorNotPositive": (not_positive("heat_floor"), "d"),
        "HeldoutSelectedEnergyMin": (cell("selected", "held-out", "min_gain_pct"), ".1f"),
        "HeldoutPriorEnergyMin": (cell("heat_floor", "held-out", "min_gain_pct"), ".1f"),
        "HeldoutSelectedEnergyMean": (cell("selected", "held-out", "mean_gain_pct"), ".1f"),
        "HeldoutPriorEnergyMean": (cell("heat_floor", "held-out", "mean_gain_pct"), ".1f"),
        "HeldoutCells": (int(((ho.design == "selected") & (ho.seeds == "held-out")).sum()), "d")})
    return out


# --------------------------------------------------------------------------- notebook 10
def ablation(abl: pd.DataFrame, runs: pd.DataFrame) -> Derived:
    """The MPC with each of the five prediction models against the same rule-based runs (seeds 0-2)."""
    out = Derived()
    rb = runs[(runs.controller == "rule_based") & runs.seed.isin(ex.ABLATION_SEEDS)]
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
    return out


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
    out.values("sensitivity", {"SensVariants": (g.variant.nunique(), "d"),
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
        gd = ex.gains(pd.concat([rb, cand]))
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
        gc = ex.gains(pd.concat([rb, cand]), by=("variant", "scenario"))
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
    "heldout": (("main", "heldout"), lambda main, held: heldout(main, held)),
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
