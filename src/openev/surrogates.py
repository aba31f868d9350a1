"""Prediction models: (x, u, d) -> state one control step ahead, batched.

Every model maps the full plant state ``x[B, 6]`` (``soc, t_core, t_surf, t_air, t_trim,
co2``), commands ``u[B, 5]`` and disturbances ``d[B, 4]`` held over one control step of
:data:`openev.episode.CONTROL_DT_S` seconds to the state at its end.  The observed
``[SOC, T_batt, T_cab, CO2]`` follow by :func:`openev.plant.observe`; the core/surface split
of the pack and the cabin trim temperature are the internal states every model carries (a
vehicle estimates them from the BMS and a cabin observer).

=========== ==================================================================================
``oracle``   the true plant, ten 1 s steps (upper bound of any model-based controller)
``nominal``  the plant's balances with nominal closures (constant COP, ideal ``min``
             approach limit), one 10 s Euler step; CO2 in closed form (exact)
``blackbox`` an MLP predicting the whole increment ``x' - x`` from ``[x, u, d]``
``koopman``  EDMD: a lifted dictionary propagated linearly with linear or bilinear inputs
``sciml``    ``nominal + NN(x, u, d)``, the network correcting only the four temperatures
=========== ==================================================================================

Sci-ML keeps the conserved quantities exact *by construction*: the residual network has
no output on SOC and CO2, whose updates are the nominal charge and CO2 balances (which do
not involve the heat-pump closures the nominal model gets wrong).  The physics penalties
of the training loss (CO2 below ambient, SOC rising on discharge) are therefore zero for
every weight vector; :func:`physics_penalties` evaluates them on any model's rollouts,
where they measure the black-box and Koopman models' violations.

:func:`rollout` runs any model open loop over a horizon; a model may provide its own
``rollout`` (Koopman propagates in its lifted space).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from . import battery, heatpump, plant
from .episode import CONTROL_DT_S
from .mlp import MLP, Scaler
from .params import PlantParams

SUBSTEPS = int(round(CONTROL_DT_S / plant.DT_S))  # plant steps per control step (oracle)
NOMINAL_SUBSTEPS = 1  # Euler steps of the nominal model per control step
TEMPS = [1, 2, 3, 4]  # state columns the residual corrects (t_core, t_surf, t_air, t_trim)
CONSERVED = [0, 5]  # soc, co2: exact by construction in Sci-ML
COP_FLOOR = 0.5  # lowest effective cooling COP a fitted affine law may reach


@runtime_checkable
class PredictionModel(Protocol):
    """``predict(x[B, 6], u[B, 5], d[B, 4]) -> x_next[B, 6]`` one control step ahead."""

    name: str

    def predict(self, x: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray: ...


def _broadcast(x, u, d):
    x, u, d = np.atleast_2d(x), np.atleast_2d(u), np.atleast_2d(d)
    b = max(len(x), len(u), len(d))
    return (np.broadcast_to(x, (b, plant.N_X)), np.broadcast_to(u, (b, plant.N_U)),
            np.broadcast_to(d, (b, plant.N_D)))


def rollout(model, x0, u_seq, d_seq, bias=None) -> np.ndarray:
    """Open-loop states ``[B, H + 1, 6]`` from ``x0[B, 6]`` under ``u_seq, d_seq[B, H, .]``.

    ``bias`` (``[6]`` or ``[B, 6]``, default none) is added to every predicted step: the
    disturbance estimate of an offset-free MPC (``x' = f(x, u, d) + bias``).
    """
    if bias is not None and not np.any(bias):
        bias = None
    if hasattr(model, "rollout"):
        return model.rollout(x0, u_seq, d_seq) if bias is None else model.rollout(x0, u_seq, d_seq, bias=bias)
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    h = u_seq.shape[1]
    xs = np.empty((len(x0), h + 1, plant.N_X))
    xs[:, 0] = x0
    for k in range(h):
        xs[:, k + 1] = model.predict(xs[:, k], u_seq[:, k], d_seq[:, k])
        if bias is not None:
            xs[:, k + 1] += bias
    return xs


# --------------------------------------------------------------------------- nominal
class Nominal:
    """The plant's balances with nominal closures, in a fused, allocation-light form.

    Closures as ``plant.flows(..., closures="nominal")``: constant COP and HVAC heat as
    requested up to the approach-temperature limit (a hard ``min``).

    Per control step: ``substeps`` explicit-Euler steps (default one of 10 s: the fastest
    time constant, the cabin air at full blower, is ~80 s, and the Sci-ML residual absorbs
    the discretisation error along with the closure error) for the pack and cabin
    temperatures, the current from the exact Thevenin root at the start of each step.  The charge balance
    integrates the plant's ten 1 s currents, reconstructed by linear interpolation between
    the substep currents (:func:`charge_weights`; with one substep the current is held).  The CO2 balance, linear under held commands, is
    advanced by the closed form of the plant's ten 1 s Euler steps (exact to round-off).
    """

    name = "nominal"

    def __init__(self, params: PlantParams | None = None, substeps: int = NOMINAL_SUBSTEPS,
                 cop_coeffs: tuple[float, float, float, float] | None = None):
        self.params = p = params or PlantParams()
        self.substeps = int(substeps)
        hp0 = p.heat_pump
        # effective COP = a + b (T_amb - T_ref) per mode; the nominal model's is constant
        self.cop_coeffs = tuple(float(c) for c in (cop_coeffs or (hp0.cop_cool_ref, 0.0, hp0.cop_heat_ref, 0.0)))
        self.dt = CONTROL_DT_S / self.substeps
        b, hp, cab = p.battery, p.heat_pump, p.cabin
        self._k_soc = -1.0 / (3600.0 * b.capacity_Ah)
        self._r_coef = b.r0_ea_J_mol / battery.R_GAS
        self._ocv = (b.n_series * b.ocv_0_V, b.n_series * b.ocv_slope_V)
        self._w_charge = charge_weights(self.substeps)

    def _hvac(self, u, d):
        """Everything fixed by the held commands and disturbances."""
        p = self.params
        hp, cab = p.heat_pump, p.cabin
        cooling = d[:, 1] >= hp.t_mode_switch_K
        p_comp = u[:, 0] * np.where(cooling, hp.p_comp_max_W, hp.p_heat_max_W)
        q = np.where(cooling, -1.0, 1.0) * self._cop(d[:, 1], cooling) * p_comp
        p_blow = hp.p_blow_max_W * u[:, 1] ** 3
        p_pump = hp.p_pump_max_W * u[:, 2] ** 3
        m_fresh = u[:, 3] * u[:, 1] * hp.m_blow_max_kg_s + cab.m_inf_kg_s
        m_blow = u[:, 1] * hp.m_blow_max_kg_s
        return {"q_cab": (1.0 - u[:, 4]) * q * hp.eta_cab, "q_bat": u[:, 4] * q * hp.eta_batt,
                "cooling": cooling, "sign": np.where(cooling, -1.0, 1.0), "f_fresh": u[:, 3],
                "mcp_blow": m_blow * cab.cp_air_J_kgK, "g_loop": u[:, 2] * hp.g_loop_max_W_K,
                "t_sup_lim": np.where(cooling, hp.t_evap_min_K, hp.t_cond_max_K),
                "t_cool_lim": np.where(cooling, hp.t_chiller_min_K, hp.t_coolant_max_K),
                "p_blow": p_blow, "p_pump": p_pump, "p_demand": d[:, 0] + p.vehicle.p_aux_W + p_comp + p_blow + p_pump,
                "g_cs": battery.core_surface_conductance(u[:, 2], p.battery), "m_fresh": m_fresh}

    def _cop(self, t_amb, cooling):
        """Effective COP: affine in ambient per mode (constant for the nominal model)."""
        a_c, b_c, a_h, b_h = self.cop_coeffs
        dt_amb = t_amb - self.params.heat_pump.t_cop_ref_K
        return np.where(cooling, np.maximum(a_c + b_c * dt_amb, COP_FLOOR), np.maximum(a_h + b_h * dt_amb, 1.0))

    @staticmethod
    def _limit(q_req, q_max):
        """Ideal approach limit: the request, up to the limit."""
        return np.minimum(q_req, np.maximum(q_max, 0.0))

    def _delivered(self, h, t_amb, t_air, t_surf):
        """Cabin and battery HVAC heat [W] under the approach-temperature limit."""
        sgn = h["sign"]
        t_mix = h["f_fresh"] * t_amb + (1.0 - h["f_fresh"]) * t_air
        q_cab = sgn * self._limit(np.abs(h["q_cab"]), h["mcp_blow"] * sgn * (h["t_sup_lim"] - t_mix))
        q_bat = sgn * self._limit(np.abs(h["q_bat"]), h["g_loop"] * sgn * (h["t_cool_lim"] - t_surf))
        return q_cab, q_bat

    def closure_directions(self, x, u, d) -> np.ndarray:
        """Temperature increments over one control step that the nominal HVAC heat alone
        would cause, ``[N, 4]`` on (t_core, t_surf, t_air, t_trim): the directions along which
        Sci-ML's effective-COP factors act (zero on core and trim)."""
        x, u, d = _broadcast(np.asarray(x, float), np.asarray(u, float), np.asarray(d, float))
        q_cab, q_bat = self._delivered(self._hvac(u, d), d[:, 1], x[:, 3], x[:, 2])
        e = np.zeros((len(x), 4))
        e[:, 1] = CONTROL_DT_S * q_bat / self.params.battery.c_surf_J_K
        e[:, 2] = CONTROL_DT_S * q_cab / self.params.cabin.c_air_J_K
        return e

    def current(self, soc, t_core, p_demand):
        b = self.params.battery
        v_oc = self._ocv[0] + self._ocv[1] * soc
        r = b.r0_ref_ohm * np.exp(self._r_coef * (1.0 / t_core - 1.0 / b.t_ref_K))
        p_load = np.minimum(p_demand, battery.deliverable_power(v_oc, r, b.i_max_A))
        return battery.current(p_load, v_oc, r), r

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = _broadcast(np.asarray(x, float), np.asarray(u, float), np.asarray(d, float))
        return self._predict(x, u, d)[0]

    def _inputs(self, u, d):
        """:meth:`_hvac` plus the other state-independent terms of a step (any leading shape
        ``[..., 5]``, ``[..., 4]``: a rollout computes them for its whole horizon at once)."""
        cab = self.params.cabin
        lead = u.shape[:-1]
        h = self._hvac(u.reshape(-1, plant.N_U), d.reshape(-1, plant.N_D))
        q_sol, q_occ = cab.solar_aperture_m2 * d[..., 2].ravel(), d[..., 3].ravel() * cab.q_occ_W
        h["g_air"] = cab.ua_W_K + h["m_fresh"] * cab.cp_air_J_kgK
        h["gain_air"] = h["p_blow"] + q_occ + (1.0 - cab.beta_trim) * q_sol
        h["gain_trim"] = cab.beta_trim * q_sol
        h["t_amb"], h["n_occ"] = d[..., 1].ravel(), d[..., 3].ravel()
        return {k: v.reshape(lead) for k, v in h.items()}

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """:func:`rollout` with the state-independent terms computed once for the horizon."""
        x = np.atleast_2d(np.asarray(x0, dtype=float))
        pre = self._inputs(np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1))  # [H, B]
        xs = np.empty((len(x), u_seq.shape[1] + 1, plant.N_X))
        xs[:, 0] = x
        for k in range(u_seq.shape[1]):
            x = self._advance(x, {n: v[k] for n, v in pre.items()})[0]
            if bias is not None:
                x += bias
            xs[:, k + 1] = x
        return xs

    def _predict(self, x, u, d):
        """Next state and the HVAC heats of the first substep (Sci-ML's closure directions)."""
        return self._advance(x, self._inputs(u, d))

    def _advance(self, x, h):
        """One control step from ``x[B, 6]`` with the step's :meth:`_inputs` ``h``."""
        p = self.params
        b, cab = p.battery, p.cabin
        t_amb, g_air, gain_air, gain_trim = h["t_amb"], h["g_air"], h["gain_air"], h["gain_trim"]
        soc0 = x[:, 0]
        soc, t_core, t_surf, t_air, t_trim = (x[:, j].copy() for j in range(5))
        dt = self.dt
        charge = np.zeros(len(x))  # the plant's sum of 1 s currents, from the substep currents
        for m in range(self.substeps):
            i, r = self.current(soc, t_core, h["p_demand"])
            q_cab, q_bat = self._delivered(h, t_amb, t_air, t_surf)
            if m == 0:
                q_first = (q_cab, q_bat)
            charge += self._w_charge[m] * i
            q_cs = h["g_cs"] * (t_core - t_surf)
            q_at = cab.h_at_W_K * (t_air - t_trim)
            soc = soc + dt * self._k_soc * i
            t_core_n = t_core + dt * (i * i * r - q_cs) / b.c_core_J_K
            t_surf = t_surf + dt * (q_cs + q_bat + h["p_pump"] - b.ha_W_K * (t_surf - t_amb)) / b.c_surf_J_K
            t_air_n = t_air + dt * (q_cab + gain_air + g_air * (t_amb - t_air) - q_at) / cab.c_air_J_K
            t_trim = t_trim + dt * (gain_trim + q_at + cab.ua_trim_W_K * (t_amb - t_trim)) / cab.c_trim_J_K
            t_core, t_air = t_core_n, t_air_n
        soc = soc0 + plant.DT_S * self._k_soc * charge
        out = np.empty_like(x)
        out[:, 0] = np.clip(soc, 0.0, 1.0)
        out[:, 1], out[:, 2], out[:, 3], out[:, 4] = t_core, t_surf, t_air, t_trim
        out[:, 5] = self.co2(x[:, 5], h["m_fresh"], h["n_occ"])
        return out, q_first

    def co2(self, c0, m_fresh, n_occ):
        """The plant's ``SUBSTEPS`` Euler steps of the CO2 balance in closed form."""
        cab, air = self.params.cabin, self.params.air
        q = m_fresh / cab.rho_air_kg_m3  # m^3/s
        a = 1.0 - plant.DT_S * q / cab.volume_m3
        g = n_occ * air.co2_gen_m3_s * 1e6
        e_inf = g / q  # steady excess over ambient, ppm
        an = a ** SUBSTEPS
        return air.co2_amb_ppm + e_inf + an * (c0 - air.co2_amb_ppm - e_inf)


def charge_weights(substeps: int) -> np.ndarray:
    """Weights ``w`` with ``sum_j I(j s) ~= sum_m w_m I_m`` over the plant's 1 s steps.

    ``I_m`` are the currents at the substep starts ``m * dt``; between them the current is
    interpolated linearly, and extrapolated over the last substep from the last two.
    """
    n, dt = int(substeps), CONTROL_DT_S / int(substeps)
    w = np.zeros(n)
    for j in range(SUBSTEPS):
        t = j * plant.DT_S
        if n == 1:
            w[0] += 1.0
            continue
        m = min(int(t // dt), n - 2)  # the segment (m, m + 1), the last one extended
        a = (t - m * dt) / dt
        w[m] += 1.0 - a
        w[m + 1] += a
    return w


class Oracle(Nominal):
    """The true plant: its closures (COP law, ``tanh`` saturation) and ten 1 s Euler steps.

    The fused form of :class:`Nominal` with the plant's closures: the same arithmetic as ten
    calls of :func:`openev.plant.step` (a unit test holds them equal to 1e-12), at half the
    cost, since the MPC calls it at every sample of every horizon step.
    """

    name = "oracle"

    def __init__(self, params: PlantParams | None = None):
        super().__init__(params, substeps=SUBSTEPS)

    def _cop(self, t_amb, cooling):
        return heatpump.cop(t_amb, self.params.heat_pump)

    @staticmethod
    def _limit(q_req, q_max):
        return heatpump.saturate(q_req, q_max)


# --------------------------------------------------------------------------- learned models
def features(x, u, d) -> np.ndarray:
    """Network input ``[x, u, d]`` (15 columns)."""
    return np.concatenate([x, u, d], axis=1)


class BlackBox:
    """An MLP predicting the whole increment ``x' - x`` (standardised) from ``[x, u, d]``."""

    name = "blackbox"

    def __init__(self, net: MLP, z_scaler: Scaler, y_scaler: Scaler):
        self.net, self.z_scaler, self.y_scaler = net, z_scaler, y_scaler

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = _broadcast(np.asarray(x, float), np.asarray(u, float), np.asarray(d, float))
        dx = self.y_scaler.inverse(self.net.forward(self.z_scaler(features(x, u, d))))
        out = x + dx
        np.clip(out[:, 0], 0.0, 1.0, out=out[:, 0])
        return out


class SciML:
    """A physics prior plus a learned correction of the four temperatures.

    The prior is :class:`Nominal` with an effective COP affine in ambient per mode (the
    form the refrigerant cycle gives: the COP falls as the lift grows), its four
    coefficients fitted to the training data first (:func:`openev.surrogate_train.fit_cop`).

    The network ``NN(x, u, d)`` has six outputs: an additive residual ``r`` on the four
    temperatures and two effective-COP factors ``g_cab, g_bat`` that rescale the nominal
    HVAC heat (:meth:`Nominal.closure_directions` ``e``)::

        T' = nominal(x, u, d)_T + sigma * (r + [0, g_bat e_surf, g_cab e_air, 0] / sigma)

    (``sigma``: the residual's training scale).  The factors carry the closure the nominal
    model gets wrong (COP falling with ambient, approach-temperature roll-off) in the form
    the physics gives it, proportional to the heat the HVAC moves; SOC and CO2 are the
    nominal balances, untouched.
    """

    name = "sciml"

    def __init__(self, nominal: Nominal, net: MLP, z_scaler: Scaler, y_scaler: Scaler):
        self.nominal, self.net, self.z_scaler, self.y_scaler = nominal, net, z_scaler, y_scaler
        # fold the input standardisation into the first layer and the skip path (speed)
        w0 = net.weights[0] / z_scaler.std[:, None]
        self._w0, self._b0 = w0, net.biases[0] - z_scaler.mean @ w0
        if net.skip:
            ws = net.skip_w / z_scaler.std[:, None]
            self._ws, self._bs = ws, -z_scaler.mean @ ws
        sig = y_scaler.std
        self._k_air = CONTROL_DT_S / nominal.params.cabin.c_air_J_K
        self._k_surf = CONTROL_DT_S / nominal.params.battery.c_surf_J_K
        self._sig = sig

    def _forward(self, z):
        net = self.net
        a0 = z @ self._w0 + self._b0
        return self._forward_rest(a0, z @ self._ws + self._bs if net.skip else None)

    def _forward_rest(self, a0, skip):
        """The network after its first layer's pre-activation ``a0`` (``skip``: the skip path's output)."""
        net = self.net
        h = np.tanh(a0)
        for w, b in zip(net.weights[1:-1], net.biases[1:-1]):
            h = np.tanh(h @ w + b)
        y = h @ net.weights[-1] + net.biases[-1]
        if skip is not None:
            y += skip
        return y

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """:func:`rollout`, with everything that depends only on ``u, d`` -- the prior's HVAC
        terms and the network's first-layer and skip-path input terms -- computed once for
        the whole horizon (equal to stepping :meth:`predict` to round-off)."""
        x = np.atleast_2d(np.asarray(x0, dtype=float))
        nom, net, n = self.nominal, self.net, plant.N_X
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        pre = nom._inputs(u_t, d_t)
        ud = np.concatenate([u_t, d_t], axis=2)
        a_ud = ud @ self._w0[n:] + self._b0
        s_ud = ud @ self._ws[n:] + self._bs if net.skip else None
        sig, mu = self._sig, self.y_scaler.mean
        xs = np.empty((len(x), u_seq.shape[1] + 1, n))
        xs[:, 0] = x
        for k in range(u_seq.shape[1]):
            out, (q_cab, q_bat) = nom._advance(x, {name: v[k] for name, v in pre.items()})
            y = self._forward_rest(x @ self._w0[:n] + a_ud[k], None if s_ud is None else x @ self._ws[:n] + s_ud[k])
            out[:, 1:5] += y[:, :4] * sig + mu
            out[:, 2] += y[:, 5] * q_bat * self._k_surf
            out[:, 3] += y[:, 4] * q_cab * self._k_air
            if bias is not None:
                out += bias
            xs[:, k + 1] = x = out
        return xs

    @staticmethod
    def combine(y: np.ndarray, e_scaled: np.ndarray) -> np.ndarray:
        """Standardised residual from the network outputs ``y[N, 6]`` and directions ``e / sigma``."""
        res = y[:, :4].copy()
        res[:, 1] += y[:, 5] * e_scaled[:, 1]
        res[:, 2] += y[:, 4] * e_scaled[:, 2]
        return res

    def residual(self, x, u, d) -> np.ndarray:
        y = self.net.forward(self.z_scaler(features(x, u, d)))
        e = self.nominal.closure_directions(x, u, d) / self.y_scaler.std
        return self.combine(y, e) * self.y_scaler.std + self.y_scaler.mean

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = _broadcast(np.asarray(x, float), np.asarray(u, float), np.asarray(d, float))
        out, (q_cab, q_bat) = self.nominal._predict(x, u, d)
        y = self._forward(np.concatenate([x, u, d], axis=1))
        sig = self._sig
        out[:, 1:5] += y[:, :4] * sig + self.y_scaler.mean
        out[:, 2] += y[:, 5] * q_bat * self._k_surf
        out[:, 3] += y[:, 4] * q_cab * self._k_air
        return out


# --------------------------------------------------------------------------- Koopman (EDMD)
@dataclass
class Dictionary:
    """Lifted observables of the standardised state ``s``: ``[s, extra(s)]``.

    ``family`` is ``"poly"`` (all monomials of degree 2..``size``) or ``"rbf"`` (``size``
    thin-plate radial basis functions ``r^2 log r`` centred on training states).
    """

    family: str
    size: int
    scaler: Scaler
    centers: np.ndarray | None = None

    def __post_init__(self):
        if self.family not in ("poly", "rbf"):
            raise ValueError(f"unknown dictionary family {self.family!r}")
        if self.family == "poly":
            import itertools

            n = plant.N_X
            self.monomials = [c for deg in range(2, self.size + 1)
                              for c in itertools.combinations_with_replacement(range(n), deg)]

    @property
    def n_lift(self) -> int:
        return plant.N_X + (len(self.monomials) if self.family == "poly" else len(self.centers))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        s = self.scaler(x)
        if self.family == "poly":
            extra = np.stack([np.prod(s[:, list(c)], axis=1) for c in self.monomials], axis=1)
        else:
            r2 = ((s[:, None, :] - self.centers[None]) ** 2).sum(axis=2)
            extra = 0.5 * r2 * np.log(r2 + 1e-12)
        return np.concatenate([s, extra], axis=1)


class Koopman:
    """EDMD with inputs: ``psi' = A psi + B v (+ sum_i v_i G_i psi)``, ``x = C psi``.

    ``v = [u, standardised d]``; ``bilinear`` adds the input-state products (Korda and
    Mezic's linear predictor is the ``bilinear=False`` case).  ``predict`` lifts, steps once
    and projects; :meth:`rollout` propagates in the lifted space over the horizon.
    """

    name = "koopman"

    def __init__(self, dictionary: Dictionary, d_scaler: Scaler, bilinear: bool, K: np.ndarray):
        self.dictionary, self.d_scaler, self.bilinear, self.K = dictionary, d_scaler, bilinear, K

    @staticmethod
    def regressors(psi, v, bilinear):
        cols = [psi, v, np.ones((len(psi), 1))]
        if bilinear:
            cols.append((v[:, :, None] * psi[:, None, :plant.N_X]).reshape(len(psi), -1))
        return np.concatenate(cols, axis=1)

    @classmethod
    def fit(cls, dictionary, d_scaler, bilinear, x, u, d, x_next, ridge=1e-6):
        psi, psi_n = dictionary(x), dictionary(x_next)
        v = np.concatenate([u, d_scaler(d)], axis=1)
        R = cls.regressors(psi, v, bilinear)
        gram = R.T @ R
        gram[np.diag_indices_from(gram)] += ridge * len(R)
        K = np.linalg.solve(gram, R.T @ psi_n)
        return cls(dictionary, d_scaler, bilinear, K)

    def _step(self, psi, u, d):
        v = np.concatenate([u, self.d_scaler(d)], axis=1)
        return self.regressors(psi, v, self.bilinear) @ self.K

    def _project(self, psi):
        return self.dictionary.scaler.inverse(psi[:, :plant.N_X])

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = _broadcast(np.asarray(x, float), np.asarray(u, float), np.asarray(d, float))
        return self._project(self._step(self.dictionary(x), u, d))

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """Propagation in the lifted space; a ``bias`` shifts the lifted state's linear part (the
        standardised state) each step, the higher observables keep their prediction."""
        x0 = np.atleast_2d(np.asarray(x0, dtype=float))
        psi = self.dictionary(x0)
        xs = np.empty((len(x0), u_seq.shape[1] + 1, plant.N_X))
        xs[:, 0] = x0
        b = None if bias is None else np.asarray(bias, dtype=float) / self.dictionary.scaler.std
        for k in range(u_seq.shape[1]):
            psi = self._step(psi, u_seq[:, k], d_seq[:, k])
            if b is not None:
                psi[:, :plant.N_X] += b
            xs[:, k + 1] = self._project(psi)
        return xs

    @property
    def label(self) -> str:
        return f"{self.dictionary.family}-{self.dictionary.size}{'-bilinear' if self.bilinear else ''}"


# --------------------------------------------------------------------------- physics checks
def physics_penalties(model_xs: np.ndarray, u_seq, d_seq, params: PlantParams) -> dict[str, float]:
    """Mean squared violations of the overview's physics terms along rollouts ``[B, H+1, 6]``.

    ``co2_below_ambient``  relu(C_amb - CO2)^2 [ppm^2]
    ``soc_wrong_sign``     relu(sgn(I) dSOC)^2: SOC rising while the pack discharges (or
                           falling while it charges), with I the plant's current at the
                           model's state and commands
    """
    b, h = model_xs.shape[0], model_xs.shape[1] - 1
    co2 = model_xs[:, 1:, 5]
    xs = model_xs[:, :-1].reshape(-1, plant.N_X)
    f = plant.flows(np.clip(xs, [0, 150, 150, 150, 150, 0], None), u_seq.reshape(-1, plant.N_U),
                    d_seq.reshape(-1, plant.N_D), params)
    dsoc = (model_xs[:, 1:, 0] - model_xs[:, :-1, 0]).reshape(-1)
    return {"co2_below_ambient": float(np.mean(np.maximum(params.air.co2_amb_ppm - co2, 0.0) ** 2)),
            "soc_wrong_sign": float(np.mean(np.maximum(np.sign(f["i_A"]) * dsoc, 0.0) ** 2))}


# --------------------------------------------------------------------------- persistence
def save(model, directory: Path) -> dict[str, str]:
    """Write a learned model's arrays to ``directory/<name>.npz``; return file -> sha256."""
    import hashlib
    import io

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    meta: dict = {"name": model.name}
    if isinstance(model, (BlackBox, SciML)):
        arrays["net"] = np.frombuffer(model.net.to_bytes(), dtype=np.uint8)
        for k, s in (("z", model.z_scaler), ("y", model.y_scaler)):
            arrays[f"{k}_mean"], arrays[f"{k}_std"] = s.mean, s.std
        if isinstance(model, SciML):
            meta["nominal_substeps"] = model.nominal.substeps
            meta["cop_coeffs"] = list(model.nominal.cop_coeffs)
    elif isinstance(model, Koopman):
        dct = model.dictionary
        arrays |= {"K": model.K, "x_mean": dct.scaler.mean, "x_std": dct.scaler.std,
                   "d_mean": model.d_scaler.mean, "d_std": model.d_scaler.std}
        if dct.centers is not None:
            arrays["centers"] = dct.centers
        meta |= {"family": dct.family, "size": dct.size, "bilinear": model.bilinear}
    else:
        raise TypeError(f"{model.name!r} has no learned parameters to save")
    arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path = directory / f"{model.name}.npz"
    path.write_bytes(buf.getvalue())
    return {path.name: hashlib.sha256(buf.getvalue()).hexdigest()}


def load(path: Path, params: PlantParams | None = None):
    """Inverse of :func:`save`."""
    params = params or PlantParams()
    with np.load(path) as f:
        a = {k: f[k] for k in f.files}
    meta = json.loads(a["meta"].tobytes().decode())
    if meta["name"] in ("blackbox", "sciml"):
        net = MLP.from_bytes(a["net"].tobytes())
        zs, ys = Scaler(a["z_mean"], a["z_std"]), Scaler(a["y_mean"], a["y_std"])
        if meta["name"] == "blackbox":
            return BlackBox(net, zs, ys)
        return SciML(Nominal(params, meta["nominal_substeps"], tuple(meta["cop_coeffs"])), net, zs, ys)
    if meta["name"] == "koopman":
        dct = Dictionary(meta["family"], int(meta["size"]), Scaler(a["x_mean"], a["x_std"]), a.get("centers"))
        return Koopman(dct, Scaler(a["d_mean"], a["d_std"]), bool(meta["bilinear"]), a["K"])
    raise ValueError(f"{path}: unknown model {meta['name']!r}")
