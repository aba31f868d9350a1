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
# # 07 — Prediction models: nominal, black-box, Koopman, Sci-ML, oracle
# Training data come from exciting the true plant (open-loop APRBS and randomised closed-loop
# thermostats) in distribution (-25 to 32 degC, UDDS/HWFET); the test out of distribution is
# hotter (36-45 degC, strong sun) with the aggressive US06 cycle. Every model is scored on
# 40-step (400 s) open-loop rollouts.  The trained weights are a design output, frozen in
# `results/models/` (sha256 in its `MANIFEST.json`, the training's record in `training.json`):
# `make design` trains them (`openev train`), this notebook evaluates them, and `openev train --check`
# re-trains to compare.
#
# Outputs: `results/tables/tab08_surrogates.{csv,tex}`, `results/tables/tab08b_koopman_search.{csv,tex}`,
# `results/figures/fig07_surrogates.{pdf,png}`, `results/values/surrogates.tex`.

# %%
import numpy as np
import pandas as pd

from openev import derived, models, plant, report
from openev.models import training as st
from openev.params import PlantParams
from openev.units import k_to_c

P = PlantParams()
record = st.training_record()
predictors = models.load_all(P)  # the frozen weights: what the MPC and the gate use
sets = st.datasets(params=P)  # the same data the training drew (the same bits on every machine)
pd.Series(record["timing_s"])

# %% [markdown]
# ## Koopman dictionary search (selected on in-distribution validation rollouts)

# %%
search = record["koopman_search"]
report.save_table(search, "tab08b_koopman_search", formats={"val_rmse_norm": ".3f"},
                  tex_columns={"family": "dictionary", "size": "size", "bilinear": "bilinear",
                               "n_lift": "lifted dim.", "val_rmse_norm": "val. RMSE (norm.)"})
search

# %% [markdown]
# ## 40-step rollouts in and out of distribution

# %%
ev = st.evaluate(predictors, sets, P)
cols = ["split", "model", "rmse_soc", "rmse_t_batt_K", "rmse_t_cab_K", "rmse_co2_ppm", "overall",
        "soc_vs_law_rel", "co2_vs_law_rel", "co2_below_ambient", "soc_wrong_sign"]
disp = ev[cols[:7]].copy()
disp["rmse_soc"] = disp["rmse_soc"] * 100  # percentage points
disp["split"] = disp.split.map({"id": "in distribution", "ood": "out of distribution"})
disp["model"] = disp.model.map(derived.MODEL_LABELS)
report.save_table(ev[cols], "tab08_surrogates", display=disp,
                  formats={"rmse_soc": ".2g", "rmse_t_batt_K": ".3f", "rmse_t_cab_K": ".3f",
                           "rmse_co2_ppm": ".3g", "overall": ".4f"},
                  tex_columns={"split": "test", "model": "model", "rmse_soc": "SOC [pp]",
                               "rmse_t_batt_K": "$T_{batt}$ [K]", "rmse_t_cab_K": "$T_{cab}$ [K]",
                               "rmse_co2_ppm": "CO$_2$ [ppm]", "overall": "overall (norm.)"})
ev[cols]

# %% [markdown]
# ## Rollouts of one out-of-distribution window

# %%
x0, u, d, xt = sets["test_ood"].windows()
j = int(np.argmax(np.abs(xt[:, -1, 3] - xt[:, 0, 3])))  # the window with the largest cabin swing
t = np.arange(st.HORIZON + 1) * 10 / 60
fig, axes = report.figure(2, 2, height_in=4.4, sharex=True)
axes = axes.ravel()
truth = plant.observe(xt[j], P)
styles = {"nominal": ("C7", "--"), "blackbox": ("C1", "-"), "koopman": ("C2", "-"), "sciml": ("C0", "-"),
          "oracle": ("k", ":")}
for name, m in predictors.items():
    y = plant.observe(models.rollout(m, x0[j:j + 1], u[j:j + 1], d[j:j + 1])[0], P)
    c, ls = styles[name]
    for k, ax in enumerate(axes):
        yk = k_to_c(y[:, k]) if k in (1, 2) else y[:, k]
        ax.plot(t, yk, color=c, ls=ls, label=derived.MODEL_LABELS[name])
for k, (ax, lab) in enumerate(zip(axes, ["SOC [-]", r"$T_{batt}$ [$^\circ$C]", r"$T_{cab}$ [$^\circ$C]",
                                          "CO$_2$ [ppm]"])):
    yk = k_to_c(truth[:, k]) if k in (1, 2) else truth[:, k]
    ax.plot(t, yk, "k.", ms=3, label="plant")
    ax.set(xlabel="time [min]" if k >= 2 else "", ylabel=lab)
    ax.grid(alpha=0.3)
axes[2].legend(loc="lower left")
fig.suptitle(f"40-step open-loop rollout, out of distribution "
             f"(ambient {k_to_c(d[j, 0, 1]):.0f} $^\\circ$C, US06)")
fig.tight_layout()
report.save_figure(fig, "fig07_surrogates")

# %%
o = ev[ev.split == "ood"].set_index("model")
i = ev[ev.split == "id"].set_index("model")
ratio = lambda a, s: o.loc[a, s] / o.loc["sciml", s]  # noqa: E731
report.write_values("surrogates", {
    "SurTrainPairs": (int(np.prod(sets["train"].u.shape[:2])), "d"),
    "SurTrainSeconds": (record["timing_s"]["total_s"], ".0f"),
    "SurHorizon": (st.HORIZON, "d"),
    "SurOodSciml": (o.loc["sciml", "overall"], ".3f"),
    "SurOodBlackbox": (o.loc["blackbox", "overall"], ".3f"),
    "SurOodKoopman": (o.loc["koopman", "overall"], ".3f"),
    "SurOodNominal": (o.loc["nominal", "overall"], ".3f"),
    "SurIdSciml": (i.loc["sciml", "overall"], ".4f"),
    "SurIdBlackbox": (i.loc["blackbox", "overall"], ".3f"),
    "SurIdKoopman": (i.loc["koopman", "overall"], ".3f"),
    "SurOodTbattSciml": (o.loc["sciml", "rmse_t_batt_K"], ".3f"),
    "SurOodTcabSciml": (o.loc["sciml", "rmse_t_cab_K"], ".3f"),
    # exact on SOC and CO2 against the nominal balances; against the plant, what is left:
    "SurOodSocScimlPp": (100 * o.loc["sciml", "rmse_soc"], ".4f"),
    "SurOodCoScimlPpm": (o.loc["sciml", "rmse_co2_ppm"], ".2g"),
    "SurOodTbattRatioBlackbox": (ratio("blackbox", "rmse_t_batt_K"), ".1f"),
    "SurOodTcabRatioBlackbox": (ratio("blackbox", "rmse_t_cab_K"), ".1f"),
    "SurOodTbattRatioKoopman": (ratio("koopman", "rmse_t_batt_K"), ".1f"),
    "SurOodTcabRatioKoopman": (ratio("koopman", "rmse_t_cab_K"), ".1f"),
    "SurKoopmanBest": predictors["koopman"].label,
    "SurCopCool": (predictors["sciml"].nominal.cop_coeffs[0], ".2f"),
    "SurCopCoolSlope": (predictors["sciml"].nominal.cop_coeffs[1], ".3f"),
})
