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
from ..vocabulary import CONTROL_DT_S, N_U, N_X, TEMPS
from .base import broadcast
from .mlp import MLP, Inference, Scaler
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
        self._forward = Inference(net, z_scaler)

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = broadcast(x, u, d)
        dx = self.y_scaler.inverse(self._forward(features(x, u, d)))
        out = x + dx
        np.clip(out[:, 0], 0.0, 1.0, out=out[:, 0])
        return out


_TEMPS = np.array(TEMPS)
_NO_BIAS = np.zeros((1, N_X))


@numba.njit(cache=True)
def _correct_rows(out, y, q_cab, q_bat, sig, mu, k_surf, k_air, bias):
    """Sci-ML's correction of the prior's step ``out[B, 8]`` in place: ``y[:, :NT]`` (standardised)
    on the temperatures, the effective-COP factors ``y[:, NT]``, ``y[:, NT + 1]`` along the HVAC
    heats ``q_cab``, ``q_bat`` [W] of the cabin air and the pack surface, then ``bias`` (``[B, 8]``,
    or one row for every row: the offset-free MPC's disturbance estimate)."""
    one = bias.shape[0] == 1
    for r in range(out.shape[0]):
        for j in range(NT):
            out[r, _TEMPS[j]] += y[r, j] * sig[j] + mu[j]
        out[r, 2] += y[r, NT + 1] * q_bat[r] * k_surf
        out[r, 3] += y[r, NT] * q_cab[r] * k_air
        b = 0 if one else r
        for j in range(out.shape[1]):
            out[r, j] += bias[b, j]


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

    def _correct(self, out, y, q_cab, q_bat, bias=None):
        """Add the network's outputs ``y[B, NT + 2]`` to the prior's step ``out[B, 8]`` in place
        (:func:`_correct_rows`; one function for :meth:`predict` and :meth:`rollout`)."""
        _correct_rows(out, y, q_cab, q_bat, self._sig, self.y_scaler.mean, self._k_surf, self._k_air,
                      _NO_BIAS if bias is None else bias)
        return out

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """:func:`rollout`, with the prior's state-independent terms computed once for the whole
        horizon.  Each step is :meth:`predict`'s: the compiled prior (:func:`_advance_rows`), the
        network (:class:`~openev.models.mlp.Inference`: BLAS products and numpy's vectorised
        ``tanh``, several times faster than the scalar one compiled code calls) and
        :meth:`_correct`; equal to stepping :meth:`predict` to round-off."""
        nom, n = self.nominal, N_X
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        pre = nom._packed_inputs(u_t, d_t)  # [H, B, F]
        x = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(x0, dtype=float)), (pre.shape[1], n)))
        z = np.empty((len(x), n + u_t.shape[2] + d_t.shape[2]))  # the network's input [x, u, d]
        bias = None if bias is None else np.atleast_2d(np.asarray(bias, dtype=float))  # one row, or one per row
        pv, q_first = compiled_params(nom.params), np.empty((2, len(x)))
        xs = np.empty((len(x), u_seq.shape[1] + 1, n))
        xs[:, 0] = x
        for k in range(u_seq.shape[1]):
            z[:, :n], z[:, n:n + N_U], z[:, n + N_U:] = x, u_t[k], d_t[k]
            x_next = np.empty_like(x)
            _advance_rows(x, pre[k], pv, nom.LIMIT, nom.substeps, nom.dt, nom._w_charge, x_next, q_first)
            x = self._correct(x_next, self._forward(z), q_first[0], q_first[1], bias)
            xs[:, k + 1] = x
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
        return self._correct(out, self._forward(np.concatenate([x, u, d], axis=1)), q_cab, q_bat)
