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
from numba.typed import List

from ..physics.kernel import compiled_params
from ..vocabulary import CONTROL_DT_S, N_X, TEMPS
from .base import broadcast
from .mlp import MLP, Scaler
from .physical import Nominal, _advance_rows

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

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = broadcast(x, u, d)
        dx = self.y_scaler.inverse(self.net.forward(self.z_scaler(features(x, u, d))))
        out = x + dx
        np.clip(out[:, 0], 0.0, 1.0, out=out[:, 0])
        return out


_TEMPS = np.array(TEMPS)


@numba.njit(cache=True)
def _rollout_rows(x, pre, a_ud, s_ud, w0x, wsx, hidden_w, hidden_b, w_out, b_out, sig, mu, k_surf, k_air, bias, pv,
                  kind, substeps, dt, w_charge, xs):
    """Sci-ML's open loop over the horizon of ``pre`` (the prior's packed inputs ``[H, B, F]``):
    per step the compiled prior (:func:`openev.models.physical._advance_rows`), the network on the
    state and its precomputed input terms ``a_ud``, ``s_ud``, and the residual on the temperatures
    and along the HVAC heats; the states into ``xs[B, H + 1, 8]``."""
    n_b, n_h = x.shape[0], pre.shape[0]
    out, q_first = np.empty_like(x), np.empty((2, n_b))
    xs[:, 0] = x
    for k in range(n_h):
        _advance_rows(x, pre[k], pv, kind, substeps, dt, w_charge, out, q_first)
        h = np.tanh(x @ w0x + a_ud[k])
        for layer in range(len(hidden_w)):
            h = np.tanh(h @ hidden_w[layer] + hidden_b[layer])
        y = h @ w_out + b_out
        if wsx.shape[1] > 0:
            y += x @ wsx + s_ud[k]
        for r in range(n_b):
            for j in range(NT):
                out[r, _TEMPS[j]] += y[r, j] * sig[j] + mu[j]
            out[r, 2] += y[r, NT + 1] * q_first[1, r] * k_surf
            out[r, 3] += y[r, NT] * q_first[0, r] * k_air
            for j in range(out.shape[1]):
                out[r, j] += bias[r, j]
        xs[:, k + 1] = out
        x = out.copy()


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
        the whole horizon, and the horizon's steps (prior, network, residual) in one compiled
        loop, :func:`_rollout_rows` (equal to stepping :meth:`predict` to round-off)."""
        nom, net, n = self.nominal, self.net, N_X
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        pre = nom._packed_inputs(u_t, d_t)  # [H, B, F]
        b = pre.shape[1]
        x = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(x0, dtype=float)), (b, n)))
        ud = np.concatenate([u_t, d_t], axis=2)
        a_ud = ud @ self._w0[n:] + self._b0
        s_ud = ud @ self._ws[n:] + self._bs if net.skip else np.zeros(a_ud.shape[:2] + (0,))
        bias = np.zeros((b, n)) if bias is None else np.ascontiguousarray(np.broadcast_to(bias, (b, n)), dtype=float)
        xs = np.empty((b, u_seq.shape[1] + 1, n))
        _rollout_rows(x, pre, a_ud, s_ud, np.ascontiguousarray(self._w0[:n]),
                      np.ascontiguousarray(self._ws[:n]) if net.skip else np.zeros((n, 0)),
                      *self._hidden_layers(),
                      np.ascontiguousarray(net.weights[-1]), net.biases[-1], self._sig, self.y_scaler.mean,
                      self._k_surf, self._k_air, bias, compiled_params(nom.params), nom.LIMIT, nom.substeps, nom.dt,
                      nom._w_charge, xs)
        return xs

    def __getstate__(self):  # the compiled layers' lists are rebuilt on demand, not pickled
        return {k: v for k, v in self.__dict__.items() if k != "_hidden"}

    def _hidden_layers(self):
        """The network's hidden layers as numba lists of weights and biases (built once)."""
        if getattr(self, "_hidden", None) is None:
            ws, bs = List.empty_list(numba.float64[:, ::1]), List.empty_list(numba.float64[::1])
            for w, b in zip(self.net.weights[1:-1], self.net.biases[1:-1]):
                ws.append(np.ascontiguousarray(w, dtype=float))
                bs.append(np.ascontiguousarray(b, dtype=float))
            self._hidden = (ws, bs)
        return self._hidden

    @staticmethod
    def combine(y: np.ndarray, e_scaled: np.ndarray) -> np.ndarray:
        """Standardised residual from the network outputs ``y[N, NT + 2]`` and directions ``e / sigma``."""
        res = y[:, :NT].copy()
        res[:, I_SURF] += y[:, NT + 1] * e_scaled[:, I_SURF]
        res[:, I_AIR] += y[:, NT] * e_scaled[:, I_AIR]
        return res

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = broadcast(x, u, d)
        out, (q_cab, q_bat) = self.nominal.predict_with_hvac(x, u, d)
        y = self._forward(np.concatenate([x, u, d], axis=1))
        sig = self._sig
        out[:, TEMPS] += y[:, :NT] * sig + self.y_scaler.mean
        out[:, 2] += y[:, NT + 1] * q_bat * self._k_surf
        out[:, 3] += y[:, NT] * q_cab * self._k_air
        return out


