"""The learned prediction models: a black-box MLP and the physics-informed Sci-ML model.

Sci-ML keeps the conserved quantities exact *by construction*: the residual network has
no output on SOC and CO2, whose updates are the nominal charge and CO2 balances (which do
not involve the heat-pump closures the nominal model gets wrong).  The physics penalties
of the overview's training loss (CO2 below ambient, SOC rising on discharge) are therefore
zero for every weight vector; :func:`openev.models.checks.physics_penalties` evaluates them
on any model's rollouts, where they measure the black-box and Koopman models' violations.
"""

from __future__ import annotations

import numba
import numpy as np

from ..physics.kernel import compiled_params
from ..vocabulary import CONTROL_DT_S, N_X, TEMPS
from .base import broadcast
from .mlp import MLP, Inference, Scaler, forward_row
from .physical import Nominal, _advance_row

NT = len(TEMPS)  # the temperatures the residual corrects
I_SURF, I_AIR = TEMPS.index(2), TEMPS.index(3)  # where the pack surface and the cabin air sit among them


def features(x, u, d) -> np.ndarray:
    """Network input ``[x, u, d]`` (23 columns)."""
    return np.concatenate([x, u, d], axis=1)


class BlackBox:
    """An MLP predicting the whole increment ``x' - x`` (standardised) from ``[x, u, d]``."""

    name = "blackbox"

    def __init__(self, net: MLP, z_scaler: Scaler, y_scaler: Scaler):
        self.net, self.z_scaler, self.y_scaler = net, z_scaler, y_scaler
        self._forward = Inference(net, z_scaler)

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """:func:`openev.models.rollout` in one compiled loop (:func:`_blackbox_rows`): row by row, so a
        row's rollout does not depend on the batch it is in; each step is :meth:`predict`'s."""
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        x = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(x0, dtype=float)), (u_t.shape[1], N_X)))
        xs = np.empty((len(x), u_t.shape[0] + 1, N_X))
        bias = _NO_BIAS if bias is None else np.atleast_2d(np.asarray(bias, dtype=float))
        f = self._forward
        _blackbox_rows(x, np.asarray(u_t, dtype=float), np.asarray(d_t, dtype=float), *f.weights, f.width,
                       self.y_scaler.mean, self.y_scaler.std, bias, xs)
        return xs

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = broadcast(x, u, d)
        return self.rollout(x, u[:, None], d[:, None])[:, 1]


_TEMPS = np.array(TEMPS)
_NO_BIAS = np.zeros((1, N_X))


@numba.njit(cache=True)
def _blackbox_rows(x0, u_t, d_t, w0, b0, w1, b1, w2, b2, n_layers, n_hidden, skip, width, mu, sig, bias, xs):
    """The black box's rollout ``xs[B, H + 1, 8]``: ``x' = x + mu + sig * NN([x, u, d])`` (SOC clipped to
    [0, 1]), then ``bias`` (``[B, 8]`` or one row for all), row by row."""
    n_x, n_u, n_d = x0.shape[1], u_t.shape[2], d_t.shape[2]
    z = np.empty(n_x + n_u + n_d)
    y = np.empty(n_x)
    a = np.empty(w0.shape[1], dtype=np.float32)
    h1 = np.empty(width, dtype=np.float32)
    h2 = np.empty(width, dtype=np.float32)
    one = bias.shape[0] == 1
    for r in range(x0.shape[0]):
        br = 0 if one else r
        for j in range(n_x):
            xs[r, 0, j] = x0[r, j]
        for k in range(u_t.shape[0]):
            for j in range(n_x):
                z[j] = xs[r, k, j]
            for j in range(n_u):
                z[n_x + j] = u_t[k, r, j]
            for j in range(n_d):
                z[n_x + n_u + j] = d_t[k, r, j]
            forward_row(z, w0, b0, w1, b1, w2, b2, n_layers, n_hidden, skip, a, h1, h2, y)
            for j in range(n_x):
                v = xs[r, k, j] + (y[j] * sig[j] + mu[j])
                if j == 0:
                    v = min(max(v, 0.0), 1.0)
                xs[r, k + 1, j] = v + bias[br, j]


@numba.njit(cache=True, inline="always")
def _correct_row(out, y, q_cab, q_bat, sig, mu, k_surf, k_air, bias, br):
    """Sci-ML's correction of the prior's step ``out[8]`` in place: ``y[:NT]`` (standardised) on the
    temperatures, the effective-COP factors ``y[NT]``, ``y[NT + 1]`` along the HVAC heats ``q_cab``,
    ``q_bat`` [W] of the cabin air and the pack surface, then the row ``br`` of ``bias`` (the offset-free
    MPC's disturbance estimate)."""
    for j in range(NT):
        out[_TEMPS[j]] += y[j] * sig[j] + mu[j]
    out[2] += y[NT + 1] * q_bat * k_surf
    out[3] += y[NT] * q_cab * k_air
    for j in range(out.shape[0]):
        out[j] += bias[br, j]


@numba.njit(cache=True)
def _sciml_rows(x0, pre, u_t, d_t, pv, kind, substeps, dt, w_charge, w0, b0, w1, b1, w2, b2, n_layers, n_hidden,
                skip, width, sig, mu, k_surf, k_air, bias, xs):
    """Sci-ML's rollout ``xs[B, H + 1, 8]``: each step the compiled prior (:func:`_advance_row`) on the
    packed inputs ``pre[H, B, F]``, the network on ``[x, u, d]`` (:func:`~openev.models.mlp.forward_row`)
    and :func:`_correct_row`; row by row, so a row's rollout does not depend on the batch it is in."""
    p = pv[0]
    n_x, n_u, n_d = x0.shape[1], u_t.shape[2], d_t.shape[2]
    z = np.empty(n_x + n_u + n_d)
    y = np.empty(NT + 2)
    a = np.empty(w0.shape[1], dtype=np.float32)
    h1 = np.empty(width, dtype=np.float32)
    h2 = np.empty(width, dtype=np.float32)
    one = bias.shape[0] == 1
    for r in range(x0.shape[0]):
        br = 0 if one else r
        for j in range(n_x):
            xs[r, 0, j] = x0[r, j]
        for k in range(pre.shape[0]):
            x, out = xs[r, k], xs[r, k + 1]
            q_cab, q_bat = _advance_row(x, pre[k, r], p, kind, substeps, dt, w_charge, out)
            for j in range(n_x):
                z[j] = x[j]
            for j in range(n_u):
                z[n_x + j] = u_t[k, r, j]
            for j in range(n_d):
                z[n_x + n_u + j] = d_t[k, r, j]
            forward_row(z, w0, b0, w1, b1, w2, b2, n_layers, n_hidden, skip, a, h1, h2, y)
            _correct_row(out, y, q_cab, q_bat, sig, mu, k_surf, k_air, bias, br)


class SciML:
    """A physics prior plus a learned correction of the five temperatures.

    The prior is :class:`Nominal` with an effective COP affine in ambient per mode (the
    form the refrigerant cycle gives: the COP falls as the lift grows), its four
    coefficients fitted to the training data first (:func:`openev.models.training.fit_cop`).

    The network ``NN(x, u, d)`` has seven outputs: an additive residual ``r`` on the five
    temperatures (:data:`openev.vocabulary.TEMPS`) and two effective-COP factors ``g_cab, g_bat``
    that rescale the nominal HVAC heat
    (:meth:`~openev.models.physical.PhysicsModel.closure_directions` ``e``)::

        T' = nominal(x, u, d)_T + sigma * (r + [0, g_bat e_surf, g_cab e_air, 0, 0] / sigma)

    (``sigma``: the residual's training scale).  The factors carry the closure the nominal
    model gets wrong (COP falling with ambient, approach-temperature roll-off) in the form
    the physics gives it, proportional to the heat the HVAC moves; SOC, CO2 and water are
    the nominal balances, untouched.
    """

    name = "sciml"

    def __init__(self, nominal: Nominal, net: MLP, z_scaler: Scaler, y_scaler: Scaler):
        self.nominal, self.net, self.z_scaler, self.y_scaler = nominal, net, z_scaler, y_scaler
        self._forward = Inference(net, z_scaler)  # the network on raw [x, u, d]
        sig = y_scaler.std
        self._k_air = CONTROL_DT_S / nominal.params.cabin.c_air_J_K
        self._k_surf = CONTROL_DT_S / nominal.params.battery.c_surf_J_K
        self._sig = sig

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """:func:`openev.models.rollout` in one compiled loop (:func:`_sciml_rows`), with the prior's
        state-independent terms computed once for the whole horizon; each step is :meth:`predict`'s."""
        nom = self.nominal
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        pre = nom._packed_inputs(u_t, d_t)  # [H, B, F]
        x = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(x0, dtype=float)), (pre.shape[1], N_X)))
        xs = np.empty((len(x), pre.shape[0] + 1, N_X))
        bias = _NO_BIAS if bias is None else np.atleast_2d(np.asarray(bias, dtype=float))  # one row, or one per row
        f = self._forward
        _sciml_rows(x, pre, np.asarray(u_t, dtype=float), np.asarray(d_t, dtype=float), compiled_params(nom.params),
                    nom.LIMIT, nom.substeps, nom.dt, nom._w_charge, *f.weights, f.width, self._sig, self.y_scaler.mean,
                    self._k_surf, self._k_air, bias, xs)
        return xs

    @staticmethod
    def combine(y: np.ndarray, e_scaled: np.ndarray) -> np.ndarray:
        """Standardised residual from the network outputs ``y[N, NT + 2]`` and directions ``e / sigma``."""
        res = y[:, :NT].copy()
        res[:, I_SURF] += y[:, NT + 1] * e_scaled[:, I_SURF]
        res[:, I_AIR] += y[:, NT] * e_scaled[:, I_AIR]
        return res

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = broadcast(x, u, d)
        return self.rollout(x, u[:, None], d[:, None])[:, 1]
