"""G07 comfort: PMV/PPD match ISO 7730:2005 reference values (+-0.1 PMV, +-1 % PPD)."""

import numpy as np
import pytest

from openev.physics import comfort
from openev.units import c_to_k

CLAIM = "PMV/PPD match ISO 7730 reference values (+-0.1 PMV, +-1 % PPD)"

# ISO 7730:2005 Annex D, Table D.1 (t_a, t_r [degC], RH [%], v_ar [m/s], met, clo -> PMV, PPD [%])
ISO_ROWS = [
    (22.0, 22.0, 60.0, 0.1, 1.2, 0.5, -0.75, 17.0),
    (27.0, 27.0, 60.0, 0.1, 1.2, 0.5, 0.77, 17.0),
    (27.0, 27.0, 60.0, 0.3, 1.2, 0.5, 0.44, 9.0),
    (23.5, 25.5, 60.0, 0.1, 1.2, 0.5, -0.01, 5.0),
    (19.0, 19.0, 40.0, 0.1, 1.2, 1.0, -0.60, 13.0),
    (23.0, 21.0, 40.0, 0.3, 1.2, 1.0, -0.2, 6.0),
    (27.0, 27.0, 60.0, 0.1, 1.6, 0.5, 1.17, 34.0),
]


def test_pmv_ppd_match_iso_7730_table(gate):
    rows = np.array(ISO_ROWS)
    # vectorised: all rows in one call
    pmv, ppd = comfort.pmv_ppd(c_to_k(rows[:, 0]), c_to_k(rows[:, 1]), rows[:, 3], rows[:, 2], rows[:, 4], rows[:, 5])
    d_pmv = np.abs(pmv - rows[:, 6])
    d_ppd = np.abs(ppd - rows[:, 7])
    ok = gate("G07", f"{len(rows)} ISO 7730 Table D.1 rows", CLAIM,
              f"max |dPMV| {d_pmv.max():.3f}, max |dPPD| {d_ppd.max():.2f} %", "0.1 PMV, 1 % PPD",
              d_pmv.max() <= 0.1 and d_ppd.max() <= 1.0)
    assert ok, f"PMV {pmv} PPD {ppd}"


def test_pmv_is_monotone_in_temperature_and_symmetric_ppd():
    t = c_to_k(np.linspace(15, 35, 41))
    pmv, ppd = comfort.pmv_ppd(t, t, 0.1, 50.0, 1.2, 0.5)
    assert np.all(np.diff(pmv) > 0)
    assert ppd.min() >= 5.0 - 1e-9 and ppd.max() <= 100.0
    # PPD = 100 - 95 exp(-0.03353 PMV^4 - 0.2179 PMV^2) (ISO 7730 eq. 5)
    np.testing.assert_allclose(ppd, 100 - 95 * np.exp(-0.03353 * pmv**4 - 0.2179 * pmv**2), atol=1e-6)


def test_pmv_clipped_to_scale():
    pmv, _ = comfort.pmv_ppd(c_to_k([60.0, -20.0]), c_to_k([70.0, -20.0]), 0.1, 40.0, 1.2, 0.5)
    assert pmv[0] > 3 and pmv[1] < -3
    np.testing.assert_array_equal(comfort.pmv_clipped(pmv), [3.0, -3.0])


@pytest.mark.parametrize("shape", [(5,), (2, 3)])
def test_pmv_keeps_batch_shape(shape):
    pmv, ppd = comfort.pmv_ppd(np.full(shape, 298.15), 298.15, 0.1, 50.0, 1.2, 0.5)
    assert pmv.shape == shape and ppd.shape == shape
