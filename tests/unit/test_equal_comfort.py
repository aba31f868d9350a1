"""The comparison at equal comfort and the mechanism summary, on constructed data with known answers."""

import numpy as np
import pandas as pd
import pytest

from openev import derived, mechanism


def _front(sc, rb_pts, mpc_pts):
    rows = [{"scenario": sc, "controller": "rule_based_tuned", "knob": k, "energy_kWh": e, "comfort_rmse": c}
            for k, (c, e) in rb_pts.items()]
    rows += [{"scenario": sc, "controller": "mpc", "knob": k, "energy_kWh": e, "comfort_rmse": c}
             for k, (c, e) in mpc_pts.items()]
    return pd.DataFrame(rows)


def test_energy_saved_at_equal_comfort_interpolates_the_baselines_front():
    # the baseline's front: energy 3 - 2 * PMV RMS between PMV RMS 0.5 and 1.0; the MPC at 0.6 with 1.5 kWh
    fr = _front("X", {-1.0: (0.5, 2.0), 0.0: (0.75, 1.5), 1.0: (1.0, 1.0)}, {1.0: (0.6, 1.5), 2.0: (0.4, 2.2)})
    eq = derived.equal_comfort(fr).iloc[0]
    assert eq.energy_how == "on the baseline's front"
    assert eq.energy_saved_kWh == pytest.approx(3.0 - 2.0 * 0.6 - 1.5)
    assert eq.energy_saved_pct == pytest.approx(100 * 0.3 / 1.8)
    # at the MPC's 1.5 kWh the front reaches PMV RMS 0.75: the MPC is 0.15 more comfortable
    assert eq.comfort_how == "on the baseline's front" and eq.comfort_gained == pytest.approx(0.15)


def test_the_mpcs_front_is_used_when_the_baseline_does_not_reach_the_mpcs_comfort():
    # the baseline's front spans PMV RMS 0.8-1.0; the MPC's spans 0.7-0.9 with energy 1.0 + (0.9 - c) * 2
    fr = _front("X", {0.0: (0.85, 2.0), 1.0: (1.0, 1.8)}, {1.0: (0.7, 1.4), 2.0: (0.9, 1.0)})
    eq = derived.equal_comfort(fr).iloc[0]
    assert eq.energy_how == "on the MPC's front"
    assert eq.energy_saved_kWh == pytest.approx(2.0 - (1.0 + 0.05 * 2.0))


def test_a_point_outside_both_fronts_is_not_extrapolated():
    # the MPC cheaper but less comfortable than every baseline point: no equal-comfort number
    fr = _front("X", {0.0: (0.8, 1.0), 1.0: (0.9, 0.8)}, {1.0: (1.3, 0.5), 2.0: (1.2, 0.6)})
    eq = derived.equal_comfort(fr).iloc[0]
    assert eq.energy_how == "fronts do not overlap" and np.isnan(eq.energy_saved_kWh)
    # better on both axes than every baseline point: dominance, with the difference to the nominal designs
    fr = _front("X", {0.0: (0.8, 1.0), 1.0: (0.9, 0.8)}, {1.0: (0.5, 0.5), 2.0: (0.4, 0.6)})
    eq = derived.equal_comfort(fr).iloc[0]
    assert eq.energy_how == "MPC dominates" and eq.energy_saved_kWh == pytest.approx(0.5)
    assert eq.comfort_how == "MPC dominates" and eq.comfort_gained == pytest.approx(0.3)


def test_mechanism_summary_of_a_constructed_trajectory():
    t = np.arange(0.0, 2000.0)
    after = t >= 900.0
    frame = pd.DataFrame({"time_s": t, "t_air_K": np.where(after, 297.15, 320.0), "pmv": np.where(after, 0.2, 2.0),
                          "u_comp": np.where(after, 0.5, 1.0), "u_blow": 0.6, "f_fresh": 0.3, "u_pump": 0.4,
                          "s_batt": 0.25, "q_cab_hvac_W": -3600.0, "q_batt_hvac_W": -360.0, "p_hvac_W": 1800.0})
    m = mechanism.summary(frame, pulldown_s=900.0)
    assert m["t_air_C"] == pytest.approx(24.0) and m["pmv_mean"] == pytest.approx(0.2) and m["u_comp"] == pytest.approx(0.5)
    assert (m["u_blow"], m["f_fresh"], m["u_pump"], m["s_batt"]) == pytest.approx((0.6, 0.3, 0.4, 0.25))
    # 2000 s at 3.6 kW, 0.36 kW and 1.8 kW
    assert m["q_cab_kWh"] == pytest.approx(2.0) and m["q_batt_kWh"] == pytest.approx(0.2)
    assert m["p_hvac_kWh"] == pytest.approx(1.0)
