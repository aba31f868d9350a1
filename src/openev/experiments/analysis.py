"""Analysis of committed runs: paired gains and the statistics of the paper (the notebooks and the gates call these)."""

from __future__ import annotations

import pandas as pd

from .. import metrics


def gains(df: pd.DataFrame, by=("scenario",), candidate=("mpc", "sciml"), baseline="rule_based_tuned") -> pd.DataFrame:
    """Per-seed paired gains [%] of a candidate over a rule-based controller (by default the tuned
    baseline, the paper's comparison; ``baseline="rule_based"``: the production default)."""
    base = df[df.controller == baseline]
    cand = df[(df.controller == candidate[0]) & (df.model == candidate[1])]
    keys = list(by) + ["seed"]
    m = base.merge(cand, on=keys + ["variant"] if "variant" not in by else keys, suffixes=("_rb", "_c"))
    rows = []
    for _, r in m.iterrows():
        for k in metrics.GAIN_METRICS:
            rows.append({**{c: r[c] for c in keys}, "metric": k, "rb": r[f"{k}_rb"], "candidate": r[f"{k}_c"],
                         "gain_pct": metrics.gain_pct(r[f"{k}_rb"], r[f"{k}_c"])})
    return pd.DataFrame(rows)


def statistics(g: pd.DataFrame) -> pd.DataFrame:
    """Mean gain, paired Wilcoxon signed-rank, rank-biserial and Holm over all comparisons."""
    import pingouin as pg

    rows = []
    for (sc, k), grp in g.groupby(["scenario", "metric"], sort=False):
        w = pg.wilcoxon(grp["rb"].to_numpy(), grp["candidate"].to_numpy(), alternative="two-sided")
        rows.append({"scenario": sc, "metric": k, "n": len(grp), "mean_gain_pct": grp["gain_pct"].mean(),
                     "min_gain_pct": grp["gain_pct"].min(), "p": float(w["p_val"].iloc[0]),
                     "rbc": float(w["RBC"].iloc[0])})
    st = pd.DataFrame(rows)
    reject, p_holm = pg.multicomp(st["p"].to_numpy(), alpha=0.01, method="holm")
    st["p_holm"], st["significant"] = p_holm, reject
    return st


def sensitivity_cells(df: pd.DataFrame) -> pd.Series:
    """Mean gain [%] of every (variant, scenario, metric) cell of a sensitivity experiment (what G11 counts)."""
    return gains(df, by=("variant", "scenario")).groupby(["variant", "scenario", "metric"]).gain_pct.mean()


def seed_spread(df: pd.DataFrame, metrics_=metrics.GAIN_METRICS) -> pd.DataFrame:
    """Between-seed spread of every KPI per scenario (family) and controller: mean, standard
    deviation, coefficient of variation (std / |mean|, sample std with ``ddof=1``), min and max
    over the seeds of each (scenario, controller, model, variant) cell of a wide run table."""
    rows = []
    for (sc, ctrl, model, variant), g in df.groupby(["scenario", "controller", "model", "variant"], sort=False):
        for m in metrics_:
            v = g[m].to_numpy(dtype=float)
            mean, std = float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")
            rows.append({"scenario": sc, "controller": ctrl, "model": model, "variant": variant, "metric": m,
                         "n_seeds": len(v), "mean": mean, "std": std,
                         "cv": std / abs(mean) if mean != 0.0 else float("nan"), "min": float(v.min()),
                         "max": float(v.max())})
    return pd.DataFrame(rows)
