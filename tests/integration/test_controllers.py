from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from openev import control, episode, experiments, metrics, models, plant, scenarios, vocabulary
from openev.experiments import runner
from openev.params import PlantParams
from openev.units import c_to_k
from openev.vocabulary import Observation

P = PlantParams()


def obs(t_batt=300.0, t_cab=296.0, co2=700.0, t_amb=303.15, time_s=1000.0, key="C", w_cab=None):
    w_amb = 0.008 if t_amb > 288.0 else 0.0015  # a humid summer day (dew point 10.6 degC) or dry winter air
    w_cab = w_amb if w_cab is None else w_cab
    x = np.array([0.7, t_batt, t_batt, t_cab, t_cab, co2, t_cab, w_cab])
    sc = scenarios.get(key)
    # disturbances: traction, ambient, sun, occupants, sky 15 K below ambient, sun through the glazing and on
    # the body, 15 m/s of air over it, the outside air's humidity at sea level
    d = np.array([10e3, t_amb, 500.0, 2.0, t_amb - 15.0, 250.0, 2000.0, 15.0, w_amb, 101325.0])
    return Observation(time_s, x, np.array([0.7, t_batt, t_cab, co2]), d, np.full(5, 0.3), sc, P)


def persistence(o, horizon=10):
    """The disturbances held over the horizon (a forecast an MPC test can pass explicitly)."""
    return np.repeat(o.d[None], horizon, axis=0)


@pytest.mark.parametrize("key", ["C", "D"])
def test_rule_based_is_competent_in_the_mild_scenarios(key):
    """After the pull-down it holds the cabin within +-1.5 K of the setpoint, the pack below
    its limit and CO2 below its limit."""
    sc = scenarios.get(key)
    frame, kpi = episode.run_episode(sc, control.RuleBased(), 0)
    after = frame[frame.time_s >= P.guards.pulldown_s]
    assert np.abs(after.t_air_K - sc.t_set_K).max() <= 1.5
    assert frame.t_batt_K.max() < P.guards.t_batt_max_K
    assert frame.co2_ppm.max() < P.guards.co2_max_ppm
    assert kpi["violation_s"] == 0.0


def test_rule_based_rules():
    rb = control.RuleBased()
    u = rb.act(obs(t_batt=c_to_k(36.0).item()), None)  # R4/R5: pack above 35 degC -> conditioned
    assert u[4] == rb.cfg.share_batt and u[2] == 1.0 and u[0] >= rb.cfg.comp_batt
    u = rb.act(obs(t_batt=c_to_k(39.0).item()), None)  # above the 38 degC guard: battery first
    assert u[4] == rb.cfg.share_batt_first
    rb.reset()
    u = rb.act(obs(co2=1200.0), None)  # R6: CO2 trigger with hysteresis
    assert u[3] == rb.cfg.fresh_co2
    assert rb.act(obs(co2=1000.0), None)[3] == rb.cfg.fresh_co2
    assert rb.act(obs(co2=850.0), None)[3] == rb.cfg.fresh_min
    rb.reset()
    cold = rb.act(obs(t_cab=c_to_k(10.0).item(), t_amb=c_to_k(0.0).item(), t_batt=c_to_k(20.0).item()), None)
    assert cold[0] == 1.0 and cold[1] == 1.0  # heating mode: full demand on a cold cabin


def test_shield_guards_fire_and_are_logged():
    sh = control.Shield()
    u0 = np.zeros(5)
    u, fired = sh.apply(u0, obs())
    assert fired == 0 and (u == u0).all()
    u, fired = sh.apply(u0, obs(co2=1500.0))
    assert fired == sh.BITS["co2"] and u[3] >= 0.6 and u[1] >= 0.4
    u, fired = sh.apply(u0, obs(t_batt=c_to_k(39.0).item()))
    assert fired == sh.BITS["pack"] and u[4] >= 0.5 and u[2] == 1.0
    u, fired = sh.apply(np.array([0, 0, 0, 0, 1.0]), obs(t_cab=c_to_k(31.5).item()))
    assert fired == sh.BITS["comfort"] and u[0] >= 0.8 and u[4] <= 0.5
    _, fired = sh.apply(u0, obs(t_cab=c_to_k(31.5).item(), time_s=100.0))  # still in the pull-down
    assert fired == 0
    _, fired = sh.apply(u0, obs(t_batt=c_to_k(-15.0).item(), t_amb=c_to_k(-10.0).item(), t_cab=c_to_k(20.0).item()))
    assert fired == sh.BITS["pack"]
    # a recirculated winter cabin as wet as the summer air: the windshield is below its dew point
    winter = obs(t_amb=c_to_k(-10.0).item(), t_cab=c_to_k(20.0).item(), w_cab=0.008)
    assert plant.fog_margin_K(winter.x, winter.u_prev, winter.d, P) < 0.0
    u, fired = sh.apply(u0, winter)
    assert fired == sh.BITS["fog"] and u[3] == 1.0 and u[1] >= 0.6


def test_forecaster_is_seeded_and_exact_on_the_current_step():
    sc = scenarios.get("D")
    dist = sc.disturbances(3)
    f1, f2 = control.Forecaster(), control.Forecaster()
    f1.reset(sc, 3, dist)
    f2.reset(sc, 3, dist)
    a, b = f1.forecast(600), f2.forecast(600)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (f1.horizon, vocabulary.N_D)
    np.testing.assert_allclose(a[0], dist.iloc[600:610][list(vocabulary.DISTURBANCES)].mean())
    end = f1.forecast(int(sc.trip(3).duration_s) - 10)  # past the end: last block held
    assert np.isfinite(end).all()
    held = control.Forecaster(persistence=True)  # the information-parity ablation: no preview
    held.reset(sc, 3, dist)
    p = held.forecast(600)
    assert p.shape == a.shape and (p == a[0]).all()
    with pytest.raises(RuntimeError, match="reset"):
        control.Forecaster().forecast(0)


def test_mpc_is_deterministic_admissible_and_prefers_cooling_a_hot_cabin():
    model = models.Nominal(P)
    cfg = control.MPCConfig(horizon=10, samples=32, iterations=2, first_iterations=3)
    sc = scenarios.get("A")
    out = []
    for _ in range(2):
        mpc = control.CEMMPC(model, cfg)
        mpc.reset(sc, 7)
        o = obs(t_cab=c_to_k(40.0).item(), t_amb=c_to_k(35.0).item(), time_s=0.0, key="A")
        persistence = np.repeat(o.d[None], cfg.horizon, axis=0)
        out.append(np.array([mpc.act(o, persistence) for _ in range(3)]))
    np.testing.assert_array_equal(out[0], out[1])
    assert ((out[0] >= 0) & (out[0] <= 1)).all()
    assert out[0][:, 0].mean() > 0.5  # a 40 degC cabin: the compressor runs
    assert set(mpc.step_info()) == {"shield", "cost", "offset_air_K"}


def test_cost_penalises_what_the_metrics_score():
    o = obs()
    h = 4
    xs = np.tile(o.x, (2, h + 1, 1))
    us = np.full((2, h, 5), 0.3)
    d = np.tile(o.d, (h, 1))
    w = control.CostWeights()
    base = control.stage_cost(xs, us, o.u_prev, d, o, w)
    assert base[0] == base[1]
    for j, delta in (([5], 600.0), ([3, 4], 12.0), ([1], 2.0)):  # CO2, a hot cabin, a cell gradient
        x2 = xs.copy()
        x2[1, 1:, j] += delta
        assert control.stage_cost(x2, us, o.u_prev, d, o, w)[1] > base[1]
    u2 = us.copy()
    u2[1, :, 0] = 0.9  # more compressor power
    assert control.stage_cost(xs, u2, o.u_prev, d, o, w)[1] > base[1]
    # a winter cabin: the same states, one of them with the breath of a recirculated trip (fogging glass)
    cold = obs(t_amb=c_to_k(-10.0).item(), t_cab=c_to_k(20.0).item())
    xw, dw = np.tile(cold.x, (2, h + 1, 1)), np.tile(cold.d, (h, 1))
    xw[1, 1:, 7] = 0.008
    assert plant.fog_margin_K(xw[1, 1:], us[1], dw, P).max() < 0.0
    j = control.stage_cost(xw, us, cold.u_prev, dw, cold, w)
    assert j[1] - j[0] > w.fog * P.guards.fog_guard_K ** 2  # the fog term, beyond what RH does to PMV


def test_violations_respect_the_pulldown_allowance():
    sc = scenarios.get("A")
    frame, kpi = episode.run_episode(sc, control.ConstantController([0, 0.2, 0, 0.2, 0]), 0)
    v = metrics.violations(frame, P)
    assert not v.cabin[frame.time_s < P.guards.pulldown_s].any()
    assert v.cabin.any() and kpi["violation_s"] > 0  # no cooling: the cabin stays above 32 degC


def test_outside_air_flow_floor_holds_in_every_plan():
    rng = np.random.default_rng(3)
    plans = rng.uniform(0.0, 1.0, (200, 7, 5))
    plans[:5, :, 1], plans[:5, :, 3] = 0.9, 0.5  # already above the floor: left alone
    before = plans.copy()
    out = control.fresh_flow_floor(plans, 0.22)
    assert out is plans
    assert (plans[..., 1] * plans[..., 3] >= 0.22 - 1e-12).all()
    assert (plans >= before).all() and (plans <= 1.0).all()
    np.testing.assert_array_equal(plans[:5], before[:5])
    np.testing.assert_array_equal(plans[..., [0, 2, 4]], before[..., [0, 2, 4]])
    # the MPC plans only inside the floor
    cfg = control.MPCConfig(horizon=10, samples=32, iterations=2, first_iterations=3, fresh_flow_min=0.22)
    mpc = control.CEMMPC(models.Nominal(P), cfg)
    mpc.reset(scenarios.get("E"), 1)
    o = obs(t_cab=c_to_k(30.0).item(), t_amb=c_to_k(42.0).item(), co2=760.0, key="E")
    mpc.act(o, persistence(o))
    assert (mpc.best[:, 1] * mpc.best[:, 3] >= 0.22 - 1e-12).all()


def test_flow_floor_per_step_and_by_hvac_mode():
    rng = np.random.default_rng(4)
    plans = rng.uniform(0.0, 1.0, (50, 4, 5))
    plans[:, 2, 1] = 0.0  # a blower at rest where the floor is 0: no division by zero
    q = np.array([0.22, 0.18, 0.0, 0.3])
    control.fresh_flow_floor(plans, q)
    assert np.isfinite(plans).all()
    assert (plans[..., 1] * plans[..., 3] >= q - 1e-12).all()
    assert (plans[:, 2, 1] == 0.0).all()
    # the MPC's floor follows the forecast's mode: 0.22 in cooling, 0.18 in heating
    cfg = control.MPCConfig(horizon=10, samples=32, iterations=2, first_iterations=3)
    mpc = control.CEMMPC(models.Nominal(P), cfg)
    d = np.tile(obs(t_amb=c_to_k(30.0).item()).d, (10, 1))
    d[6:, 1] = c_to_k(-10.0).item()
    np.testing.assert_array_equal(mpc.flow_floor(d, P), [0.22] * 6 + [0.18] * 4)
    same = control.CEMMPC(models.Nominal(P), replace(cfg, fresh_flow_min_heating=None))
    np.testing.assert_array_equal(same.flow_floor(d, P), np.full(10, 0.22))
    mpc.reset(scenarios.get("REAL_cold"), 1)
    o = obs(t_cab=c_to_k(15.0).item(), t_amb=c_to_k(-20.0).item(), t_batt=c_to_k(-10.0).item(), key="REAL_cold")
    mpc.act(o, persistence(o))
    q_plan = mpc.best[:, 1] * mpc.best[:, 3]
    assert (q_plan >= 0.18 - 1e-12).all()
    with pytest.raises(ValueError, match="fresh_flow_min_heating"):
        control.MPCConfig(fresh_flow_min_heating=1.5)


def test_mpcs_deciding_in_lock_step_equal_their_own_episodes():
    """run_episodes batches the MPCs' rollouts; each member must still be exactly its own run_episode."""

    model = runner._models()["sciml"]  # the trained network: its matrix products must be row-wise too
    cfg = control.MPCConfig(horizon=8, samples=32, iterations=1, first_iterations=2)
    sc = scenarios.get("A")
    variants = [(0, P, P), (1, P, P), (2, experiments.variant_params("cabin.c_air_J_K*1.2")[0], P),
                (2, P, experiments.variant_params("guards.co2_guard_ppm*0.8")[1])]

    def members():
        return ([control.CEMMPC(model, cfg) for _ in variants],
                [control.Forecaster(horizon=cfg.horizon) for _ in variants])

    mpcs, fcs = members()
    together = episode.run_episodes(sc, mpcs, [v[0] for v in variants], params=[v[1] for v in variants],
                                    controller_params=[v[2] for v in variants], forecasters=fcs)
    mpcs, fcs = members()
    for (seed, p, cp), m, f, (frame, kpi) in zip(variants, mpcs, fcs, together):
        alone, kpi_alone = episode.run_episode(sc, m, seed, params=p, controller_params=cp, forecaster=f)
        assert frame.equals(alone) and kpi == kpi_alone
    assert together[0][1] != together[1][1]  # the members did differ


def test_act_batch_refuses_members_that_cannot_share_a_rollout():
    cfg = control.MPCConfig(horizon=6, samples=32)
    a, b = control.CEMMPC(models.Nominal(P), cfg), control.CEMMPC(models.Nominal(P), cfg)
    for m in (a, b):
        m.reset(scenarios.get("A"), 0)
    with pytest.raises(ValueError, match="one prediction model"):
        control.CEMMPC.act_batch([a, b], [obs(key="A"), obs(key="A")], [None, None])
    b.model = a.model
    with pytest.raises(ValueError, match="same instant"):
        control.CEMMPC.act_batch([a, b], [obs(key="A"), obs(key="C")], [None, None])


def test_rollout_adds_the_disturbance_estimate_to_every_step():

    rng = np.random.default_rng(5)
    x0 = np.tile([0.7, 305.0, 304.0, 310.0, 312.0, 800.0, 315.0, 0.012], (6, 1))
    x0[:, :7] += rng.normal(0, 0.5, (6, 7))
    u = rng.uniform(0.1, 0.9, (6, 7, 5))
    d = np.tile([8e3, 308.0, 600.0, 2.0, 295.0, 250.0, 1500.0, 12.0, 0.014, 101325.0], (6, 7, 1))
    bias = np.array([0.0, 0.01, -0.02, 0.3, 0.1, 0.0, -0.1, 0.0])
    predictors = runner._models()
    for name in ("nominal", "sciml", "oracle", "blackbox"):
        m = predictors[name]
        xs = models.rollout(m, x0, u, d, bias=bias)
        x, ref = x0, [x0]
        for k in range(u.shape[1]):
            x = m.predict(x, u[:, k], d[:, k]) + bias
            ref.append(x)
        np.testing.assert_allclose(xs, np.stack(ref, axis=1), rtol=1e-12, atol=1e-9, err_msg=name)
        np.testing.assert_array_equal(models.rollout(m, x0, u, d, bias=np.zeros(vocabulary.N_X)), models.rollout(m, x0, u, d))
    k = predictors["koopman"]  # the lifted propagation shifts only the linear observables: exact on the first step
    np.testing.assert_allclose(models.rollout(k, x0, u, d, bias=bias)[:, 1], k.predict(x0, u[:, 0], d[:, 0]) + bias,
                               rtol=1e-12)


def test_offset_estimate_converges_to_a_constant_model_error():
    model = models.Nominal(P)
    cfg = control.MPCConfig(horizon=6, samples=32, iterations=1, first_iterations=1, offset_gain=0.3)
    mpc = control.CEMMPC(model, cfg)
    mpc.reset(scenarios.get("A"), 0)
    err = np.array([0.0, 0.02, -0.01, 0.5, 0.2, 0.0, 0.1, 0.0])  # the "plant" runs warmer than the model in the cabin
    o = obs(t_cab=c_to_k(30.0).item(), key="A", time_s=0.0)
    n = 12
    for k in range(n):
        u = mpc.act(o, persistence(o, cfg.horizon))
        x = model.predict(o.x[None], u[None], o.d[None])[0] + err
        o = Observation(o.time_s + 10.0, x, plant.observe(x, P), o.d, u, o.scenario, P)
    mpc._update_offset(o)  # the estimate after n observed steps
    np.testing.assert_allclose(mpc.offset, err * (1.0 - 0.7 ** n), rtol=1e-9, atol=1e-15)
    assert mpc.offset[[0, 5, 7]].tolist() == [0.0, 0.0, 0.0]  # SOC, CO2 and water are never offset
    # the last decision planned with the estimate of n - 1 observed steps
    assert mpc.step_info()["offset_air_K"] == pytest.approx(err[3] * (1.0 - 0.7 ** (n - 1)), rel=1e-9)
    with pytest.raises(ValueError, match="offset_gain"):
        control.MPCConfig(offset_gain=1.5)


def test_baseline_proposal_bounds_the_chosen_plans_model_cost():
    """With the baseline proposal the chosen plan never costs more, under the MPC's own model,
    than holding the shadow rule-based command over the horizon; without it a small sampler can."""

    model = runner._models()["sciml"]
    cfg = control.MPCConfig(horizon=10, samples=8, elites=2, iterations=1, first_iterations=1, sigma0=0.6,
                                bound_proposals=False, step_proposals=0.0)
    o = obs(t_cab=c_to_k(31.0).item(), t_amb=c_to_k(35.0).item(), t_batt=c_to_k(36.0).item(), key="C")
    d = np.tile(o.d, (cfg.horizon, 1))

    def baseline_cost(c):
        m = control.CEMMPC(model, c)
        plan = np.tile(control.RuleBased().act(o), (1, c.horizon, 1))
        plan = np.clip(plan, [0, 0, c.pump_min, c.fresh_min, 0], 1.0)
        control.fresh_flow_floor(plan, m.flow_floor(d, P))
        xs = models.rollout(model, o.x[None], plan, d[None], bias=np.zeros((1, vocabulary.N_X)))
        return float(control.stage_cost(xs, plan, o.u_prev, d[None], o, c.weights)[0])

    worse = 0
    for seed in range(12):
        for c in (cfg, replace(cfg, baseline_proposal=False)):
            mpc = control.CEMMPC(model, c)
            mpc.reset(scenarios.get("C"), seed)
            mpc.act(o, d)
            j_base = baseline_cost(c)
            if c.baseline_proposal:
                assert mpc.step_info()["cost"] <= j_base * (1 + 1e-12)
                assert mpc._baseline.batt_on  # the shadow controller saw the 36 degC pack (R4)
            else:
                worse += mpc.step_info()["cost"] > j_base
                assert mpc._baseline is None
    assert worse > 0  # the check above can fail: here the random plans alone do not always beat the baseline


def test_a_recirculated_winter_cabin_fogs_without_the_guard_and_not_with_it():
    """Full heat on recirculated air through REAL_cold: the occupants' breath fogs the windshield
    unless the shield's G4 brings outside air in (fog after the demisting allowance is a violation)."""
    class Recirculate:
        name, forecast_horizon = "recirculate", 3

        def __init__(self, shield=None):
            self.shield = shield

        def act(self, o, forecast=None):
            u = np.array([1.0, 0.5, 0.3, 0.0, 0.0])
            return u if self.shield is None else self.shield.apply(u, o, forecast)[0]

    sc = scenarios.get("REAL_cold")
    fogged = {}
    for label, shield in (("unguarded", None), ("guarded", control.Shield())):
        frame, k = episode.run_episode(sc, Recirculate(shield), 100)
        fogged[label] = float(metrics.violations(frame, P)["fog"].sum())
        assert k["fog_s"] >= fogged[label]
    assert fogged["unguarded"] > 1000.0 and fogged["guarded"] == 0.0, fogged


def test_the_comfort_target_replaces_the_set_point_and_its_radiant_model_is_calibrated():
    """R8: with ``comfort_target`` the thermostat tracks the PMV-neutral air temperature of its
    radiant estimate; calibrate_radiant recovers the coefficients of frames built from them."""
    cfg = control.RuleBasedConfig(comfort_target=True, rad_sun_K_per_kW=4.0, rad_amb=0.1)
    rb = control.RuleBased(cfg)
    o = obs(t_cab=c_to_k(22.0).item())
    target = rb.target_K(o)
    assert abs(target - o.scenario.t_set_K) > 0.3  # it is not the driver's 22 degC
    for t_cab, demand in ((target - 1.0, False), (target + 1.0, True)):  # cooling: demand only above the target
        rb.reset()
        u = rb.act(obs(t_cab=t_cab), None)
        assert (u[0] > 0.0) == demand
    rng = np.random.default_rng(0)
    frames = []
    for _ in range(3):
        n = 200
        t_air, t_amb, q = rng.uniform(290, 310, n), rng.uniform(260, 315, n), rng.uniform(0, 800, n)
        t_rad = t_air + 4.0 * q / 1e3 + 0.1 * (t_amb - t_air)
        frames.append(pd.DataFrame({"t_air_K": t_air, "t_trim_K": t_rad, "t_env_K": t_rad, "q_glaz_W": q,
                                    "t_amb_K": t_amb}))
    assert control.calibrate_radiant(frames) == pytest.approx((4.0, 0.1), rel=1e-9)


def test_the_frozen_radiant_estimate_is_its_calibration_on_the_development_trips():
    """R8's coefficients are what calibrate_radiant gives on the production default's development
    trips of the six families (a change of the plant must recalibrate them)."""
    from openev.control import rule_based
    from openev.experiments import baseline

    frames = [episode.run_episode(sc, control.RuleBased(), seed)[0] for sc in scenarios.SCENARIOS.values()
              for seed in baseline.DEVELOPMENT_SEEDS]
    a, b = control.calibrate_radiant(frames)
    assert a == pytest.approx(rule_based.RAD_SUN_K_PER_KW, rel=0.01) and b == pytest.approx(rule_based.RAD_AMB, rel=0.01)


def test_a_controller_on_measured_signals_gets_a_converging_state_estimate():
    """StateEstimated: the EKF on the nominal model, from the five noisy sensors, tracks the states
    no sensor reads (pack core and surface apart, interior, envelope) after the first minutes."""
    seen = []

    class Recording(control.RuleBased):
        def act(self, obs, forecast=None):
            seen.append(obs.x.copy())
            return super().act(obs, forecast)

    sc = scenarios.get("C")
    ctrl = control.StateEstimated(Recording(), models.Nominal(P))
    frame, _ = episode.run_episode(sc, ctrl, 100)  # a development seed
    est = np.array(seen)
    true = frame[list(vocabulary.STATES)].to_numpy()[::10][:len(est)]
    late = slice(60, None)  # after ten minutes
    err = np.abs(est[late] - true[late])
    assert err[:, 3].max() < 1.0 and err[:, 5].max() < 100.0  # measured: cabin air, CO2
    assert np.median(err[:, 1]) < 1.0 and np.median(err[:, 2]) < 1.0  # core and surface, apart
    assert np.median(err[:, 4]) < 2.0 and np.median(err[:, 6]) < 3.0  # interior and envelope: never measured
    assert np.abs(est[0, 4] - true[0, 4]) > np.median(err[:, 4])  # it did converge from its first guess


def test_the_compiled_cost_is_the_sum_of_its_terms_from_the_numpy_kernels():
    """:func:`control.stage_cost` (compiled, candidate by candidate) against its terms summed from the
    same physics functions called from numpy on whole arrays, on random plans of a winter and a
    summer instant, with PMV on every other step and the fog margin on the first three of those."""
    from openev.physics import air, battery, comfort, heatpump
    from openev.units import J_PER_KWH
    from openev.vocabulary import CONTROL_DT_S

    rng = np.random.default_rng(11)
    w = control.CostWeights()
    for t_amb, t_cab in ((-10.0, 18.0), (35.0, 30.0)):
        o = obs(t_amb=c_to_k(t_amb).item(), t_cab=c_to_k(t_cab).item())
        n, h = 7, 8
        xs = np.tile(o.x, (n, h + 1, 1)) + rng.normal(0.0, 1.0, (n, h + 1, len(o.x))) * [0, 2, 2, 3, 3, 200, 3, 0]
        xs[..., 7] = o.x[7] * rng.uniform(0.5, 2.0, (n, h + 1))
        us = rng.uniform(0.0, 1.0, (n, h, 5))
        d = np.tile(o.d, (h, 1))
        got = control.stage_cost(xs, us, o.u_prev, d, o, w, pmv_stride=2, fog_steps=6)
        p, x = o.params, xs[:, 1:]
        cool = heatpump.is_cooling(d[:, 1], p.heat_pump)
        e = sum(heatpump.electrical_power_W(us[..., 0], us[..., 1], us[..., 2], cool, p.heat_pump)) * CONTROL_DT_S / J_PER_KWH
        tb, grad = battery.mean_temperature(x[..., 1], x[..., 2], p.battery), np.abs(x[..., 1] - x[..., 2])
        j = (w.energy * e + w.t_batt * np.maximum(tb - w.t_batt_soft_K, 0) ** 2
             + w.t_batt_cold * np.maximum(w.t_batt_soft_min_K - tb, 0) ** 2
             + w.grad * grad + w.grad_viol * np.maximum(grad - w.grad_soft_K, 0) ** 2
             + w.soh * battery.aging_severity(x[..., 1], 0.0, p.battery)
             + w.co2 * air.rebreathed_fraction(x[..., 5], p.air)
             + w.co2_viol * (np.maximum(x[..., 5] - w.co2_soft_ppm, 0) / 100) ** 2
             + w.move * (np.diff(np.concatenate([np.tile(o.u_prev, (n, 1, 1)), us], axis=1), axis=1) ** 2).sum(-1))
        k = np.arange(1, h, 2)  # the PMV steps
        t_rad, v = comfort.cabin_comfort_inputs(x[:, k, 4], x[:, k, 6], us[:, k, 1], p.comfort)
        pmv = comfort.pmv_ppd(x[:, k, 3], t_rad, v, plant.relative_humidity_pct(x[:, k], d[k]), o.scenario.met,
                              o.scenario.clo)[0]
        jp = 2 * (w.pmv * pmv ** 2 + w.pmv_viol * np.maximum(np.abs(pmv) - p.guards.pmv_band, 0) ** 2)
        fog = np.maximum(p.guards.fog_guard_K - plant.fog_margin_K(x[:, k[:3]], us[:, k[:3]], d[k[:3]], p), 0) ** 2
        jp[:, :3] += 2 * w.fog * fog
        np.testing.assert_allclose(got, j.sum(axis=1) + jp.sum(axis=1), rtol=1e-12)


def test_the_compiled_rule_based_trip_equals_the_step_by_step_loop():
    """A production rule-based episode runs as one compiled loop (rule_based.trip); a subclass takes the
    step-by-step loop of observe/act/advance.  Both give the same frame bit for bit and the same KPIs, with
    the production default and with R8's comfort target, on fixed and TMY3 weather, and the same error for
    a command outside [0, 1]."""
    from openev.control.rule_based import RuleBased, RuleBasedConfig

    class StepByStep(RuleBased):
        pass

    target = RuleBasedConfig(comfort_target=True, rad_sun_K_per_kW=21.1, rad_amb=0.537, target_offset_K=0.5)
    for key, cfg in (("C", RuleBasedConfig()), ("REAL_cold", RuleBasedConfig()), ("E", target), ("HO_tampa_humid", target)):
        sc = scenarios.get(key)
        f1, k1 = episode.run_episode(sc, RuleBased(cfg), 2)
        f2, k2 = episode.run_episode(sc, StepByStep(cfg), 2)
        cols = f1.select_dtypes("number").columns
        assert list(cols) == list(f2.select_dtypes("number").columns)
        assert np.array_equal(f1[cols].to_numpy(), f2[cols].to_numpy(), equal_nan=True), key
        assert k1 == k2
    bad = RuleBasedConfig(blow_min=1.5)  # a blower command above 1
    for ctrl in (RuleBased(bad), StepByStep(bad)):
        with pytest.raises(ValueError, match=r"returned \[.*\] at t = 40 s: commands must be finite and in \[0, 1\]"):
            episode.run_episode(scenarios.get("C"), ctrl, 0)
