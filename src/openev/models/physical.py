"""The physics prediction models: the plant's balances, fused over one control step.

:class:`PhysicsModel` advances the seven states over one control step by calling the
balances of :mod:`openev.physics` (the same functions as :mod:`openev.plant`), with every
term that depends only on the held commands and disturbances computed once per step (or
once for a whole horizon in :meth:`PhysicsModel.rollout`).  Two closures are hooks:

============  ===============================  =======================================
model         COP (:meth:`~PhysicsModel.cop`)  approach limit (:meth:`~PhysicsModel.limit`)
============  ===============================  =======================================
``oracle``    the plant's COP law              the plant's smooth ``tanh`` saturation
``nominal``   constant (affine per mode for    ideal: the request up to the limit
              Sci-ML's prior)
============  ===============================  =======================================

``oracle`` takes ten 1 s Euler steps (the plant's; a unit test holds it equal to
:func:`openev.plant.step` to 1e-12), ``nominal`` one 10 s step (the fastest time constant,
the cabin air at full blower, is ~80 s, and Sci-ML's residual absorbs the discretisation
error with the closure error).  In both the charge balance integrates the plant's ten 1 s
currents, reconstructed by linear interpolation between the substep currents
(:func:`charge_weights`; with one substep the current is held), and the CO2 balance,
linear under held commands, is advanced by the closed form of the plant's ten Euler steps
(:func:`openev.physics.air.co2_after_euler_steps`, exact to round-off).  The water balance is
advanced the same way (:func:`openev.physics.moisture.humidity_after_euler_steps`) with the
evaporator's condensate of each substep held over it: exact to round-off wherever the coil is dry
(heating, or cooling above the dew point), and with one substep an explicit estimate of the
condensate where it is wet.  In cooling the cabin duty is split into sensible and latent heat at
the evaporator, as in the plant.
"""

from __future__ import annotations

import numba
import numpy as np

from ..params import PlantParams
from ..physics import air, battery, cabin, heatpump, moisture
from ..physics.kernel import compiled_params, kernel, where
from ..vocabulary import CONTROL_DT_S, DT_S, N_D, N_U, N_X, SUBSTEPS, TEMPS
from .base import broadcast

NOMINAL_SUBSTEPS = 1  # Euler steps of the nominal model per control step
COP_FLOOR = 0.5  # lowest effective cooling COP a fitted affine law may reach


def charge_weights(substeps: int) -> np.ndarray:
    """Weights ``w`` with ``sum_j I(j s) ~= sum_m w_m I_m`` over the plant's 1 s steps of a control step.

    ``I_m`` are the currents at the substep starts ``m * dt``; between them the current is
    interpolated linearly, and extrapolated over the last substep from the last two.
    """
    n, dt = int(substeps), CONTROL_DT_S / int(substeps)
    w = np.zeros(n)
    for j in range(SUBSTEPS):
        t = j * DT_S
        if n == 1:
            w[0] += 1.0
            continue
        m = min(int(t // dt), n - 2)  # the segment (m, m + 1), the last one extended
        a = (t - m * dt) / dt
        w[m] += 1.0 - a
        w[m + 1] += a
    return w


IDEAL_LIMIT, TANH_LIMIT = 0, 1  # the approach limit: the request up to the limit, or the plant's tanh
# the state-independent terms of a step (PhysicsModel._inputs), in the compiled step's layout
H_FIELDS = ("q_cab", "q_bat", "cooling", "sign", "f_fresh", "m_blow", "u_pump", "p_blow", "p_pump", "p_demand",
            "g_cs", "m_fresh", "q_tr", "q_abs", "t_sky", "v_air", "q_occ", "g_air", "t_amb", "n_occ", "w_amb",
            "p_amb", "water_gen")
(Q_CAB, Q_BAT, COOLING, SIGN, F_FRESH, M_BLOW, U_PUMP, P_BLOW, P_PUMP, P_DEMAND, G_CS, M_FRESH, Q_TR, Q_ABS, T_SKY,
 V_AIR, Q_OCC, G_AIR, T_AMB, N_OCC, W_AMB, P_AMB, WATER_GEN) = range(len(H_FIELDS))


@kernel
def limited_W(q_request_W, q_max_W, kind):
    """Heat delivered [W] against the approach limit ``q_max_W``: the ideal limit (``IDEAL_LIMIT``,
    :func:`openev.physics.heatpump.ideal_limit`) or the plant's ``tanh`` (``TANH_LIMIT``,
    :func:`openev.physics.heatpump.saturate`)."""
    if kind == TANH_LIMIT:
        return heatpump.saturate(q_request_W, q_max_W)
    return heatpump.ideal_limit(q_request_W, q_max_W)


@kernel
def delivered_W(q_cab_req, q_bat_req, sign, f_fresh, m_blow, u_pump, cooling, t_amb, t_air, t_surf, p, kind):
    """Cabin and battery HVAC heat [W] (signed) under the approach-temperature limits."""
    hp = p.heat_pump
    t_mix = heatpump.mixed_air_K(f_fresh, t_amb, t_air)
    q_cab_max = heatpump.supply_limit_W(m_blow, t_mix, cooling, hp, p.cabin.cp_air_J_kgK)
    q_bat_max = heatpump.loop_limit_W(u_pump, t_surf, cooling, hp)
    return sign * limited_W(q_cab_req, q_cab_max, kind), sign * limited_W(q_bat_req, q_bat_max, kind)


@kernel
def latent_W(cooling, f_fresh, m_blow, t_amb, t_air, w, w_amb, p_amb, q_cab, p):
    """The evaporator's latent heat [W] and condensate [kg/s] (cooling: the cabin duty ``-q_cab``
    split at the coil, :func:`openev.physics.moisture.coil_apparatus_K`)."""
    hp, cab = p.heat_pump, p.cabin
    t_mix = heatpump.mixed_air_K(f_fresh, t_amb, t_air)
    w_mix = moisture.mixed_humidity(w, w_amb, f_fresh)
    t_adp = moisture.coil_apparatus_K(where(cooling, -q_cab, 0.0), t_mix, w_mix, m_blow, p_amb, hp.coil_bypass,
                                      cab.cp_air_J_kgK)
    w_sup = where(cooling, moisture.coil_leaving_humidity(w_mix, t_adp, p_amb, hp.coil_bypass), w_mix)
    m_cond = moisture.condensate_kg_s(m_blow, w_mix, w_sup)
    return moisture.latent_heat_W(m_cond), m_cond


@numba.njit(cache=True)
def _advance_row(x, hr, p, kind, substeps, dt, w_charge, out):
    """One control step of one state ``x[8]`` (``substeps`` Euler steps of ``dt``) with the step's packed
    inputs ``hr`` into ``out[8]``; returns the first substep's HVAC heats ``(q_cab, q_bat)``."""
    b, cab = p.battery, p.cabin
    m_a = cabin.dry_air_kg(cab)
    n_euler = SUBSTEPS // substeps  # the plant's 1 s steps per substep
    cooling = hr[COOLING] > 0.5
    t_amb = hr[T_AMB]
    soc, t_core, t_surf, t_air, t_trim = x[0], x[1], x[2], x[3], x[4]
    t_env, w = x[6], x[7]
    charge = 0.0  # the plant's sum of 1 s currents, from the substep currents
    q_cab_first, q_bat_first = 0.0, 0.0
    for m in range(substeps):
        pack = battery.pack_current(soc, t_core, hr[P_DEMAND], b)
        i = pack.i_A
        q_cab, q_bat = delivered_W(hr[Q_CAB], hr[Q_BAT], hr[SIGN], hr[F_FRESH], hr[M_BLOW], hr[U_PUMP], cooling,
                                   t_amb, t_air, t_surf, p, kind)
        q_lat, m_cond = latent_W(cooling, hr[F_FRESH], hr[M_BLOW], t_amb, t_air, w, hr[W_AMB], hr[P_AMB], q_cab, p)
        if m == 0:
            q_cab_first, q_bat_first = q_cab, q_bat
        q_cab = q_cab + q_lat  # the sensible part reaches the air
        w = moisture.humidity_after_euler_steps(w, hr[W_AMB], hr[M_FRESH], hr[WATER_GEN] - m_cond, n_euler,
                                                DT_S, m_a)
        charge += w_charge[m] * i
        q_cs = hr[G_CS] * (t_core - t_surf)
        soc = soc + dt * battery.soc_rate(i, b)
        t_core_n = t_core + dt * battery.core_heat_W(pack.q_gen_W, q_cs) / b.c_core_J_K
        t_surf = t_surf + dt * battery.surface_heat_W(q_cs, q_bat, hr[P_PUMP], t_surf, t_amb,
                                                      b.ha_W_K) / b.c_surf_J_K
        t_air_n = t_air + dt * cabin.air_heat_W(t_air, t_trim, t_env, t_amb, q_cab, hr[P_BLOW], hr[Q_OCC],
                                                hr[Q_TR], hr[G_AIR], cab) / cab.c_air_J_K
        t_trim_n = t_trim + dt * cabin.trim_heat_W(t_air, t_trim, t_env, hr[Q_TR], cab) / cab.c_trim_J_K
        q_ext = cabin.envelope_exterior_W(t_env, t_amb, hr[T_SKY], hr[V_AIR], cab, p.body)
        t_env = t_env + dt * cabin.envelope_heat_W(t_air, t_trim, t_env, hr[Q_ABS], q_ext, cab) / cab.c_env_J_K
        t_core, t_air, t_trim = t_core_n, t_air_n, t_trim_n
    co2 = air.co2_after_euler_steps(x[5], hr[M_FRESH], hr[N_OCC], SUBSTEPS, DT_S, cab, p.air)
    out[0] = min(max(x[0] + DT_S * battery.soc_rate(charge, b), 0.0), 1.0)
    out[1], out[2], out[3], out[4], out[6] = t_core, t_surf, t_air, t_trim, t_env
    out[7] = w
    out[5] = co2
    return q_cab_first, q_bat_first


@numba.njit(cache=True)
def _advance_rows(x, h, pv, kind, substeps, dt, w_charge, out, q_first):
    """One control step of every row of ``x`` (:func:`_advance_row`) into ``out``, and the first substep's
    HVAC heats into ``q_first``."""
    p = pv[0]
    for r in range(x.shape[0]):
        q_first[0, r], q_first[1, r] = _advance_row(x[r], h[r], p, kind, substeps, dt, w_charge, out[r])


@numba.njit(cache=True)
def _rollout_rows(x0, pre, pv, kind, substeps, dt, w_charge, bias, xs):
    """The open-loop rollout ``xs[B, H + 1, 8]`` from ``x0[B, 8]`` over the packed inputs ``pre[H, B, F]``,
    ``bias`` (``[B, 8]``, or one row for every row) added after every step; row by row, so a row's
    rollout does not depend on the batch it is in."""
    p = pv[0]
    one = bias.shape[0] == 1
    x = np.empty(x0.shape[1])
    for r in range(x0.shape[0]):
        xs[r, 0] = x0[r]
        x[:] = x0[r]
        br = 0 if one else r
        for k in range(pre.shape[0]):
            _advance_row(x, pre[k, r], p, kind, substeps, dt, w_charge, xs[r, k + 1])
            for j in range(x.shape[0]):
                xs[r, k + 1, j] += bias[br, j]
                x[j] = xs[r, k + 1, j]


_NO_BIAS = np.zeros((1, N_X))


class PhysicsModel:
    """The plant's balances over one control step of ``substeps`` Euler steps; closures are hooks.

    Subclasses define :meth:`cop` and :meth:`limit`.
    """

    name = "physics"

    def __init__(self, params: PlantParams | None = None, substeps: int = 1):
        self.params = params or PlantParams()
        self.substeps = int(substeps)
        self.dt = CONTROL_DT_S / self.substeps
        self._w_charge = charge_weights(self.substeps)

    # ------------------------------------------------------------------ closures (hooks)
    def cop(self, t_amb_K, cooling):
        """Effective COP of the circuit [1]."""
        raise NotImplementedError

    LIMIT = -1  # the approach limit's closure: IDEAL_LIMIT or TANH_LIMIT (see :func:`limited_W`)

    def limit(self, q_request_W, q_max_W):
        """Heat delivered [W] against the approach-temperature limit (:func:`limited_W` with :attr:`LIMIT`)."""
        return limited_W(q_request_W, q_max_W, self.LIMIT)

    # ------------------------------------------------------------------ one step
    def _hvac(self, u, d):
        """Every term fixed by the held commands ``u[N, 5]`` and disturbances ``d[N, 8]``."""
        p = self.params
        hp, cab = p.heat_pump, p.cabin
        cooling = heatpump.is_cooling(d[:, 1], hp)
        p_comp, p_blow, p_pump = heatpump.electrical_power_W(u[:, 0], u[:, 1], u[:, 2], cooling, hp)
        q_cab, q_bat = heatpump.split_request_W(self.cop(d[:, 1], cooling) * p_comp, u[:, 4], hp)
        m_blow = heatpump.blower_flow_kg_s(u[:, 1], hp)
        return {"q_cab": q_cab, "q_bat": q_bat, "cooling": cooling, "sign": heatpump.heat_sign(cooling),
                "f_fresh": u[:, 3], "m_blow": m_blow, "u_pump": u[:, 2], "p_blow": p_blow, "p_pump": p_pump,
                "p_demand": d[:, 0] + p.vehicle.p_aux_W + (p_comp + p_blow + p_pump),
                "g_cs": battery.core_surface_conductance(u[:, 2], p.battery),
                "m_fresh": cabin.outside_air_kg_s(u[:, 3], m_blow, cab)}

    def _inputs(self, u, d):
        """:meth:`_hvac` plus the other state-independent terms of a step, for any leading shape
        ``[..., 5]``, ``[..., 8]`` (a rollout computes them for its whole horizon at once)."""
        cab = self.params.cabin
        lead = u.shape[:-1]
        h = self._hvac(u.reshape(-1, N_U), d.reshape(-1, N_D))
        h["q_tr"] = d[..., 5].ravel().copy()
        h["q_abs"] = cabin.body_absorbed_W(d[..., 6].ravel(), self.params.body)
        h["t_sky"], h["v_air"] = d[..., 4].ravel(), d[..., 7].ravel()
        h["q_occ"] = cabin.occupant_heat_W(d[..., 3].ravel(), cab)
        h["g_air"] = cabin.air_to_ambient_W_K(h["m_fresh"], cab)
        h["t_amb"], h["n_occ"] = d[..., 1].ravel(), d[..., 3].ravel()
        h["w_amb"], h["p_amb"] = d[..., 8].ravel(), d[..., 9].ravel()
        h["water_gen"] = h["n_occ"] * self.params.air.water_gen_kg_s
        return {k: v.reshape(lead) for k, v in h.items()}

    def _packed_inputs(self, u, d) -> np.ndarray:
        """:meth:`_inputs` as one array ``[..., len(H_FIELDS)]`` (the compiled step's layout; a view of
        fields stacked first, which is several times faster to build than stacking them last)."""
        h = self._inputs(u, d)
        return np.moveaxis(np.stack([np.asarray(h[k], dtype=float) for k in H_FIELDS]), 0, -1)

    def _delivered(self, h, t_amb, t_air, t_surf):
        """Cabin and battery HVAC heat [W] (signed) under the approach-temperature limits (:func:`delivered_W`)."""
        return delivered_W(h["q_cab"], h["q_bat"], h["sign"], h["f_fresh"], h["m_blow"], h["u_pump"], h["cooling"],
                           t_amb, t_air, t_surf, self.params, self.LIMIT)

    def _advance(self, x, h):
        """One control step from ``x[B, 8]`` with the step's packed inputs ``h[B, len(H_FIELDS)]``
        (:meth:`_packed_inputs`), by the compiled :func:`_advance_rows`.

        Returns the next state and the HVAC heats of the first substep (the directions of
        Sci-ML's effective-COP factors).
        """
        x = np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (len(h), N_X)))
        out, q_first = np.empty_like(x), np.empty((2, len(x)))
        # the packed inputs as they come (a fields-first view; the compiled loop reads any layout)
        _advance_rows(x, np.asarray(h, dtype=float), compiled_params(self.params), self.LIMIT, self.substeps, self.dt,
                      self._w_charge, out, q_first)
        return out, (q_first[0], q_first[1])

    # ------------------------------------------------------------------ PredictionModel
    def predict(self, x, u, d) -> np.ndarray:
        """State one control step ahead, ``[B, 7]``."""
        x, u, d = broadcast(x, u, d)
        return self._advance(x, self._packed_inputs(u, d))[0]

    def predict_with_hvac(self, x, u, d):
        """:meth:`predict` and the first substep's HVAC heats ``(q_cab_W, q_batt_W)``."""
        return self._advance(x, self._packed_inputs(u, d))

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """:func:`openev.models.rollout` with the state-independent terms computed once for the horizon."""
        pre = self._packed_inputs(np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1))  # [H, B, F]
        x = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(x0, dtype=float)), (pre.shape[1], N_X)))
        xs = np.empty((len(x), u_seq.shape[1] + 1, N_X))
        bias = _NO_BIAS if bias is None else np.atleast_2d(np.asarray(bias, dtype=float))
        _rollout_rows(x, pre, compiled_params(self.params), self.LIMIT, self.substeps, self.dt, self._w_charge, bias, xs)
        return xs

    def closure_directions(self, x, u, d) -> np.ndarray:
        """Temperature increments over one control step that the HVAC heat alone would cause,
        ``[N, len(TEMPS)]`` on the temperature states (:data:`openev.vocabulary.TEMPS`): the directions
        along which Sci-ML's effective-COP factors act (non-zero on the pack surface and the cabin air)."""
        x, u, d = broadcast(x, u, d)
        q_cab, q_bat = self._delivered(self._hvac(u, d), d[:, 1], x[:, 3], x[:, 2])
        e = np.zeros((len(x), len(TEMPS)))
        e[:, TEMPS.index(2)] = CONTROL_DT_S * q_bat / self.params.battery.c_surf_J_K
        e[:, TEMPS.index(3)] = CONTROL_DT_S * q_cab / self.params.cabin.c_air_J_K
        return e


class Nominal(PhysicsModel):
    """The plant's balances with the closures a designer starts from: a COP constant at its
    reference per mode (or affine in ambient, ``cop_coeffs``: Sci-ML's fitted prior) and the
    ideal approach limit; one 10 s Euler step by default."""

    name = "nominal"

    def __init__(self, params: PlantParams | None = None, substeps: int = NOMINAL_SUBSTEPS,
                 cop_coeffs: tuple[float, float, float, float] | None = None):
        super().__init__(params, substeps)
        hp = self.params.heat_pump
        # effective COP = a + b (T_amb - T_ref) per mode; the nominal model's is constant
        self.cop_coeffs = tuple(float(c) for c in (cop_coeffs or (hp.cop_cool_ref, 0.0, hp.cop_heat_ref, 0.0)))

    def cop(self, t_amb_K, cooling):
        """Affine in ambient per mode, floored at :data:`COP_FLOOR` (cooling) and 1 (heating)."""
        a_c, b_c, a_h, b_h = self.cop_coeffs
        dt_amb = t_amb_K - self.params.heat_pump.t_cop_ref_K
        return np.where(cooling, np.maximum(a_c + b_c * dt_amb, COP_FLOOR), np.maximum(a_h + b_h * dt_amb, 1.0))

    LIMIT = IDEAL_LIMIT


class Oracle(PhysicsModel):
    """The true plant: its COP law, its ``tanh`` saturation and its ten 1 s Euler steps per control step."""

    name = "oracle"

    def __init__(self, params: PlantParams | None = None):
        super().__init__(params, substeps=SUBSTEPS)

    def cop(self, t_amb_K, cooling):
        return heatpump.cop(t_amb_K, self.params.heat_pump)

    LIMIT = TANH_LIMIT
