import numpy as np
import pytest

from openev import plant
from openev.params import PlantParams
from openev.validation import cabin_reference as rc

P = PlantParams()


def _case(u, n=600, t_amb=305.0, sol=700.0, occ=2.0, t0=(318.0, 325.0)):
    d = np.tile([0.0, t_amb, sol, occ], (n, 1))
    return rc.Case("t", "t", np.tile(u, (n, 1)), d, *t0)


def test_scalar_two_node_is_the_plant_cabin():
    c = _case((0.7, 0.8, 0.0, 0.3, 0.2))
    two = rc.simulate_two_node(c.u, c.d, c.t0_air_K, c.t0_trim_K, P)
    x = np.array([[0.8, 300.0, 300.0, c.t0_air_K, c.t0_trim_K, 420.0]])
    for k in range(len(c.u)):
        x = plant.step(x, c.u[k:k + 1], c.d[k:k + 1], P)
    # the same balance functions in the same order: equal to the last bit
    np.testing.assert_array_equal(two[-1], x[0, 3:5])


def test_reference_totals_and_symmetry():
    r = P.reference
    ref = rc.build(r)
    assert ref.c_J_K[:2].sum() == pytest.approx(r.cab_c_air_J_K)
    assert ref.c_J_K[2:].sum() == pytest.approx(r.cab_c_surf_J_K)
    assert ref.g_as_W_K.sum() == pytest.approx(r.cab_h_as_W_K)
    assert ref.g_out_W_K.sum() == pytest.approx(r.cab_ua_shell_W_K)
    assert ref.solar_surf.sum() + ref.solar_air == pytest.approx(1.0)
    np.testing.assert_allclose(ref.g_rad_W_K, ref.g_rad_W_K.T)
    lap, g_amb = rc._conductances(np.array([0.5, 0.6, 0.0, 0.4, 0.0]), ref, P)
    np.testing.assert_allclose(lap, lap.T)  # reciprocity
    np.testing.assert_allclose(lap.sum(axis=1), g_amb)  # a uniform field only exchanges with ambient


def test_reference_passive_steady_state_closes_the_energy_balance():
    # HVAC off, constant sun and one occupant: at steady state every watt leaves to ambient
    c = _case(np.zeros(5), n=40000, t0=(305.0, 305.0), occ=1.0)
    ref = rc.build()
    t = rc.simulate_8node(c.u, c.d, 305.0, 305.0, P, ref=ref)[-1]
    _, g_amb = rc._conductances(np.zeros(5), ref, P)
    gains = P.cabin.solar_aperture_m2 * 700.0 + P.cabin.q_occ_W
    assert (g_amb * (t - 305.0)).sum() == pytest.approx(gains, rel=1e-6)
    assert t[rc.NODES.index("dashboard")] == t[2:].max()  # the sunlit dashboard is hottest


def test_one_node_and_errors():
    c = _case((0.0, 0.0, 0.0, 0.0, 0.0), n=20000, sol=0.0, occ=0.0, t0=(310.0, 310.0))
    one = rc.simulate_one_node(c.u, c.d, 310.0, P, c_J_K=5e4, ua_W_K=40.0)
    tau = 5e4 / (40.0 + P.cabin.m_inf_kg_s * P.cabin.cp_air_J_kgK)
    assert one[1000] - 305.0 == pytest.approx(5.0 * (1 - 1 / tau) ** 1000, rel=1e-9)
    with pytest.raises(ValueError, match="divide"):
        rc.simulate_8node(c.u[:5], c.d[:5], 300.0, 300.0, P, dt_s=0.3)
    with pytest.raises(ValueError, match="one row per second"):
        rc.simulate_8node(c.u[:5], c.d[:4], 300.0, 300.0, P)
