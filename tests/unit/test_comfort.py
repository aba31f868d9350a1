"""The benchmark's own PMV/PPD kernel against pythermalcomfort's ``pmv_ppd_iso`` (ISO 7730:2005),
the library it replaces on the hot paths only because it is measured faster (``make bench``)."""

import numpy as np
import pytest
from pythermalcomfort.models import pmv_ppd_iso

from openev.physics import comfort

# every input range the plant and the scenarios visit, and beyond: a hot-soaked or frozen cabin,
# still air to a 4 m/s jet, dry to saturated air, resting to walking, naked to winter clothing
GRID = dict(tdb=np.linspace(-30.0, 80.0, 23), tr=np.linspace(-40.0, 100.0, 15),
            vr=np.array([0.0, 0.05, 0.1, 0.3, 1.0, 2.0, 4.0]), rh=np.linspace(0.0, 100.0, 5),
            met=np.array([0.8, 1.0, 1.2, 2.0, 4.0]), clo=np.array([0.0, 0.3, 0.5, 1.0, 2.0]))


def test_pmv_ppd_equal_pythermalcomfort_over_the_whole_input_range():
    g = {k: v.ravel() for k, v in zip(GRID, np.meshgrid(*GRID.values(), indexing="ij"))}
    ref = pmv_ppd_iso(**g, model="7730-2005", limit_inputs=False, round_output=False)
    pmv, ppd = comfort.pmv_ppd(g["tdb"] + 273.15, g["tr"] + 273.15, g["vr"], g["rh"], g["met"], g["clo"])
    assert np.isfinite(pmv).all() and pmv.size == 23 * 15 * 7 * 5 * 5 * 5
    np.testing.assert_allclose(pmv, ref.pmv, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ppd, ref.ppd, rtol=0, atol=1e-9)


def test_pmv_ppd_broadcast_and_scalars():
    pmv, ppd = comfort.pmv_ppd(np.full((3, 4), 298.15), 298.15, 0.1, 50.0, 1.2, 0.5)
    assert pmv.shape == ppd.shape == (3, 4)
    one = comfort.pmv_ppd(298.15, 298.15, 0.1, 50.0, 1.2, 0.5)
    assert one[0].shape == (1,) and one[0][0] == pytest.approx(pmv[0, 0], abs=0)
    # a neutral point of ISO 7730's table D.1 (22 degC, 0.1 m/s, 60 %, 1.2 met, 0.5 clo: PMV -0.75)
    assert comfort.pmv_ppd(295.15, 295.15, 0.1, 60.0, 1.2, 0.5)[0][0] == pytest.approx(-0.75, abs=0.01)


def test_the_neutral_air_temperature_zeroes_pmv_and_moves_the_way_comfort_does():
    """R8's comfort-equivalent target: PMV is zero there, and it falls with sun on the occupant,
    heavier clothing and higher activity, and rises as the surfaces follow a colder outside."""
    def pmv_at(t, dtr0, k, t_amb, v=0.2, rh=40.0, met=1.2, clo=0.5):
        return comfort.pmv_ppd(t, t + dtr0 + k * (t_amb - t), v, rh, met, clo)[0][0]

    base = dict(dt_rad0_K=2.0, k_amb=0.2, t_amb_K=303.15, air_speed_m_s=0.2, rh_pct=40.0, met=1.2, clo=0.5)
    t0 = comfort.neutral_air_K(**base)
    assert abs(pmv_at(t0, 2.0, 0.2, 303.15)) < 1e-5 and 293.0 < t0 < 300.0
    assert comfort.neutral_air_K(**{**base, "dt_rad0_K": 6.0}) < t0  # more sun: cooler air for the same comfort
    assert comfort.neutral_air_K(**{**base, "clo": 1.0}) < t0
    assert comfort.neutral_air_K(**{**base, "met": 1.6}) < t0
    winter = {**base, "t_amb_K": 263.15, "clo": 1.0, "dt_rad0_K": 0.0}
    assert comfort.neutral_air_K(**winter) > comfort.neutral_air_K(**{**winter, "k_amb": 0.0})  # cold glass
    # beyond the bracket the target is its end, not an extrapolation
    lo, hi = comfort.NEUTRAL_BRACKET_C
    assert comfort.neutral_air_K(**{**base, "dt_rad0_K": 60.0}) == pytest.approx(lo + 273.15)
    assert comfort.neutral_air_K(**{**base, "dt_rad0_K": -60.0, "clo": 0.0}) == pytest.approx(hi + 273.15)
