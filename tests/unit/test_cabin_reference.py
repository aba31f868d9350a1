import numpy as np
import pytest

from openev import plant
from openev.params import PlantParams
from openev.physics import body
from openev.validation import cabin_reference as rc
from openev.vocabulary import DISTURBANCES

P = PlantParams()


def _d(n, t_amb=305.0, sol=700.0, occ=2.0, t_sky=None, q_glaz=300.0, q_body=1500.0, v_air=0.0, w_amb=0.012):
    row = {"p_trac_W": 0.0, "t_amb_K": t_amb, "i_sol_W_m2": sol, "n_occ": occ, "t_sky_K": t_amb if t_sky is None else t_sky,
           "q_glaz_W": q_glaz, "q_body_W": q_body, "v_air_m_s": v_air, "w_amb": w_amb, "p_amb_Pa": 101325.0}
    return np.tile([row[k] for k in DISTURBANCES], (n, 1))


def _case(u, n=600, t0=(318.0, 325.0, 330.0), **kw):
    return rc.Case("t", "t", np.tile(u, (n, 1)), _d(n, **kw), *t0)


def test_scalar_plant_cabin_is_the_plant():
    c = _case((0.7, 0.8, 0.0, 0.3, 0.2), t_sky=290.0, v_air=12.0)
    three = rc.simulate_plant_cabin(c.u, c.d, c.t0_air_K, c.t0_trim_K, c.t0_env_K, P)
    x = np.array([[0.8, 300.0, 300.0, c.t0_air_K, c.t0_trim_K, 420.0, c.t0_env_K, 0.012]])
    latent = 0.0
    for k in range(len(c.u)):
        x, f = plant.step(x, c.u[k:k + 1], c.d[k:k + 1], P, with_flows=True)
        latent += f["q_lat_W"][0]
    assert latent > 0.0  # a wet coil: the sensible heat the cabin sees is what the condensate leaves
    # the same balance functions in the same order: equal to rounding
    np.testing.assert_allclose(three[-1], x[0, [3, 4, 6]], rtol=0, atol=1e-9)


def test_reference_carries_the_plants_water_balance():
    """The 8-node reference's humidity ratio (one well-mixed volume) against the plant's on a wet-coil pull-down."""
    c = _case((0.7, 0.8, 0.0, 0.3, 0.2), n=900, w_amb=0.016)
    _, w_ref = rc.simulate_8node(c.u, c.d, c.t0_air_K, c.t0_trim_K, P, t0_env_K=c.t0_env_K, w0=0.016, water=True)
    x = np.array([[0.8, 300.0, 300.0, c.t0_air_K, c.t0_trim_K, 420.0, c.t0_env_K, 0.016]])
    for k in range(len(c.u)):
        x = plant.step(x, c.u[k:k + 1], c.d[k:k + 1], P)
    assert w_ref[-1] < 0.0155 and x[0, 7] < 0.0155  # both dried by the coil
    assert abs(w_ref[-1] - x[0, 7]) < 5e-4  # the cabins differ in temperature (and so in the coil), not in the balance


def test_reference_totals_symmetry_and_outside_faces():
    r = P.reference
    ref = rc.build(r)
    assert ref.c_J_K[:2].sum() == pytest.approx(r.cab_c_air_J_K)
    assert ref.c_J_K[2:].sum() == pytest.approx(r.cab_c_surf_J_K)
    assert sum(rc.capacities(r).values()) == pytest.approx(r.cab_c_air_J_K + r.cab_c_surf_J_K)
    assert ref.g_as_W_K.sum() == pytest.approx(r.cab_h_as_W_K)
    assert ref.solar_surf.sum() + ref.solar_air == pytest.approx(1.0)
    assert ref.body_sun.sum() == pytest.approx(1.0)
    # the outside faces are the body's surfaces, each once; dashboard and seats have none
    whole = body.exterior_areas(P.body)
    for k in ("a_ext_m2", "a_sky_m2", "a_gnd_m2"):
        assert getattr(ref, k).sum() == pytest.approx(whole[k])
    for n in rc.INTERIOR:
        j = rc.SURFACES.index(n)
        assert ref.a_ext_m2[j] == 0.0 and ref.body_sun[j] == 0.0
    assert ref.a_sky_m2[rc.SURFACES.index("floor")] == 0.0  # it faces the road
    assert ref.body_sun[rc.SURFACES.index("glazing")] == 0.0  # windows transmit; the body is opaque
    np.testing.assert_allclose(ref.g_rad_W_K, ref.g_rad_W_K.T)
    lap, g_amb = rc._conductances(np.array([0.5, 0.6, 0.0, 0.4, 0.0]), ref, P)
    np.testing.assert_allclose(lap, lap.T)  # reciprocity
    np.testing.assert_allclose(lap.sum(axis=1), g_amb, atol=1e-9)  # a uniform field only exchanges with ambient


def test_reference_passive_steady_state_closes_the_energy_balance():
    # HVAC off, constant sun, sky at ambient, one occupant: at steady state every watt leaves to ambient
    c = _case(np.zeros(5), n=30000, t0=(305.0, 305.0, 305.0), occ=1.0, v_air=3.0)
    ref = rc.build()
    t = rc.simulate_8node(c.u, c.d, 305.0, 305.0, P, ref=ref, t0_env_K=305.0)[-1]
    _, g_amb = rc._conductances(np.zeros(5), ref, P)
    out = (g_amb * (t - 305.0)).sum() - rc.exterior_W(t[2:], c.d[0], ref).sum()
    gains = 300.0 + P.body.alpha_body * 1500.0 + P.cabin.q_occ_W
    assert out == pytest.approx(gains, rel=1e-6)
    assert t[rc.NODES.index("dashboard")] == t[2:].max()  # the sunlit dashboard is hottest
    # a clear night sky pulls the roof (which sees it all) below the floor (which sees the road)
    night = _case(np.zeros(5), n=20000, t0=(290.0, 290.0, 290.0), occ=0.0, t_amb=290.0, t_sky=265.0,
                  q_glaz=0.0, q_body=0.0, sol=0.0)
    tn = rc.simulate_8node(night.u, night.d, 290.0, 290.0, P, t0_env_K=290.0)[-1]
    assert tn[rc.NODES.index("roof")] < tn[rc.NODES.index("floor")] < 290.0


def test_one_node_and_errors():
    c = _case(np.zeros(5), n=20000, sol=0.0, occ=0.0, q_glaz=0.0, q_body=0.0, t0=(310.0, 310.0, 310.0))
    one = rc.simulate_one_node(c.u, c.d, 310.0, P, c_J_K=5e4, ua_W_K=40.0, f_body=0.5)
    tau = 5e4 / (40.0 + P.cabin.m_inf_kg_s * P.cabin.cp_air_J_kgK)
    assert one[1000] - 305.0 == pytest.approx(5.0 * (1 - 1 / tau) ** 1000, rel=1e-9)
    with pytest.raises(ValueError, match="divide"):
        rc.simulate_8node(c.u[:5], c.d[:5], 300.0, 300.0, P, dt_s=0.3)
    with pytest.raises(ValueError, match="one row per second"):
        rc.simulate_8node(c.u[:5], c.d[:4], 300.0, 300.0, P)
    with pytest.raises(ValueError, match="columns"):
        rc.simulate_8node(c.u[:5], c.d[:5, :4], 300.0, 300.0, P)
