"""G08 surrogate: out of distribution (36-45 degC, US06), the committed Sci-ML model's CO2,
SOC and water rollouts obey the nominal conservation laws exactly (<= 1e-9 relative) and its 40-step
rollout RMSE beats black-box and Koopman on every observed state."""

import numpy as np
import pytest

from openev import models, vocabulary
from openev.models import training as st
from openev.params import PlantParams

CLAIM = "Sci-ML exact on CO2/SOC/water and better than black-box and Koopman on every state (OOD, 40 steps)"
TOL_REL = 1e-9
P = PlantParams()


@pytest.fixture(scope="module")
def scores():
    predictors = models.load_all(P)  # the committed weights, sha256-checked
    sets = {"train": st.generate("id", st.N_TRAIN_TRAJ, st.N_STEPS, st.SEED, P),
            "test_id": st.generate("id", 8, 40, st.SEED + 2, P),
            "test_ood": st.generate("ood", 64, st.N_STEPS, st.SEED + 3, P)}
    ev = st.evaluate({k: predictors[k] for k in ("blackbox", "koopman", "sciml")}, sets, P)
    return ev[ev.split == "ood"].set_index("model")


def test_sciml_is_exact_on_the_conserved_quantities(gate, scores):
    s = scores.loc["sciml"]
    worst = max(s["soc_vs_law_rel"], s["co2_vs_law_rel"], s["water_vs_law_rel"])
    ok = gate("G08", "Sci-ML SOC/CO2/water vs nominal charge, CO2 and water balances, max relative", CLAIM,
              f"SOC {s['soc_vs_law_rel']:.1e}, CO2 {s['co2_vs_law_rel']:.1e}, water {s['water_vs_law_rel']:.1e} "
              f"(vs plant: SOC {s['soc_vs_plant_rel']:.1e}, CO2 {s['co2_vs_plant_rel']:.1e}, water "
              f"{s['water_vs_plant_rel']:.1e})", f"<= {TOL_REL:g}", worst <= TOL_REL)
    assert ok


def test_sciml_beats_blackbox_and_koopman_on_every_state(gate, scores, printed):
    s = scores  # what the paper prints from the out-of-distribution test (notebook 07) is what G08 measures
    for macro, value in (("SurOodSciml", s.loc["sciml", "overall"]), ("SurOodBlackbox", s.loc["blackbox", "overall"]),
                         ("SurOodKoopman", s.loc["koopman", "overall"]),
                         ("SurOodTbattSciml", s.loc["sciml", "rmse_t_batt_K"]),
                         ("SurOodTcabSciml", s.loc["sciml", "rmse_t_cab_K"]),
                         ("SurOodSocScimlPp", 100 * s.loc["sciml", "rmse_soc"])):
        printed("surrogates", macro, value)
    for m in ("blackbox", "koopman"):
        for col, name in (("rmse_t_batt_K", "Tbatt"), ("rmse_t_cab_K", "Tcab")):
            printed("surrogates", f"SurOod{name}Ratio{m.capitalize()}", s.loc[m, col] / s.loc["sciml", col])
    cols = [f"rmse_{n}" for n in vocabulary.OBSERVED]
    best = {c: min(scores.loc[m, c] for m in ("blackbox", "koopman")) for c in cols}
    margins = {c: best[c] / scores.loc["sciml", c] if scores.loc["sciml", c] > 0 else float("inf") for c in cols}
    detail = ", ".join(f"{c.removeprefix('rmse_')} x{margins[c]:.3g}" if np.isfinite(margins[c])
                       else f"{c.removeprefix('rmse_')} exact (best baseline {best[c]:.3g})" for c in cols)
    ok = gate("G08", "OOD 40-step RMSE: best baseline / Sci-ML per state", CLAIM,
              f"{detail}; overall {scores.loc['sciml', 'overall']:.4f} vs {scores.loc['blackbox', 'overall']:.3f} "
              f"(black-box), {scores.loc['koopman', 'overall']:.3f} (Koopman)", "> 1 on every state",
              all(v > 1.0 for v in margins.values()))
    assert ok, f"worst {min(margins, key=margins.get)}"
