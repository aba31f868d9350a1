"""The learned prediction models: a black-box MLP and the physics-informed Sci-ML model.

Sci-ML keeps the conserved quantities exact *by construction*: the residual network has
no output on SOC and CO2, whose updates are the nominal charge and CO2 balances (which do
not involve the heat-pump closures the nominal model gets wrong).  The physics penalties
of the overview's training loss (CO2 below ambient, SOC rising on discharge) are therefore
zero for every weight vector; :func:`openev.models.checks.physics_penalties` evaluates them
on any model's rollouts, where they measure the black-box and Koopman models' violations.
"""

from __future__ import annotations

import numpy as np

from ..vocabulary import CONTROL_DT_S, N_X, TEMPS
from .base import broadcast
from .mlp import MLP, Scaler
from .physical import Nominal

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
        the whole horizon (equal to stepping :meth:`predict` to round-off)."""
        x = np.atleast_2d(np.asarray(x0, dtype=float))
        nom, net, n = self.nominal, self.net, N_X
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        pre = nom._packed_inputs(u_t, d_t)  # [H, B, F]
        ud = np.concatenate([u_t, d_t], axis=2)
        a_ud = ud @ self._w0[n:] + self._b0
        s_ud = ud @ self._ws[n:] + self._bs if net.skip else None
        sig, mu = self._sig, self.y_scaler.mean
        xs = np.empty((len(x), u_seq.shape[1] + 1, n))
        xs[:, 0] = x
        for k in range(u_seq.shape[1]):
            out, (q_cab, q_bat) = nom._advance(x, pre[k])
            y = self._forward_rest(x @ self._w0[:n] + a_ud[k], None if s_ud is None else x @ self._ws[:n] + s_ud[k])
            out[:, TEMPS] += y[:, :NT] * sig + mu
            out[:, 2] += y[:, NT + 1] * q_bat * self._k_surf
            out[:, 3] += y[:, NT] * q_cab * self._k_air
            if bias is not None:
                out += bias
            xs[:, k + 1] = x = out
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
        out, (q_cab, q_bat) = self.nominal.predict_with_hvac(x, u, d)
        y = self._forward(np.concatenate([x, u, d], axis=1))
        sig = self._sig
        out[:, TEMPS] += y[:, :NT] * sig + self.y_scaler.mean
        out[:, 2] += y[:, NT + 1] * q_bat * self._k_surf
        out[:, 3] += y[:, NT] * q_cab * self._k_air
        return out


