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
