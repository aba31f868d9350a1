"""Koopman prediction model: EDMD with inputs, on a polynomial or radial-basis dictionary."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numba
import numpy as np

from .. import elementary as em
from ..vocabulary import N_X
from .base import broadcast
from .mlp import Scaler

POLY, RBF = 0, 1  # the dictionary families, as the compiled lift knows them
_NO_BIAS = np.zeros((1, N_X))


@numba.njit(cache=True, inline="always")
def _lift_row(x, mean, std, family, centers, monomials, psi):
    """The lifted observables of one state ``x[8]`` into ``psi``: the standardised state, then the
    monomials (rows of indices into it, -1 padded) or the thin-plate functions ``r^2 log r`` of the
    centres, each sum in index order."""
    n = x.shape[0]
    for j in range(n):
        psi[j] = (x[j] - mean[j]) / std[j]
    if family == RBF:
        for c in range(centers.shape[0]):
            r2 = 0.0
            for j in range(n):
                dlt = psi[j] - centers[c, j]
                r2 += dlt * dlt
            psi[n + c] = 0.5 * r2 * em.log(r2 + 1e-12)
    else:
        for c in range(monomials.shape[0]):
            v = 1.0
            for i in range(monomials.shape[1]):
                if monomials[c, i] >= 0:
                    v *= psi[monomials[c, i]]
            psi[n + c] = v


@numba.njit(cache=True)
def _koopman_rows(x0, u_t, d_t, mean, std, family, centers, monomials, d_mean, d_std, bilinear, K, bias, lift_every,
                  xs):
    """Koopman rollouts ``xs[B, H + 1, 8]``: ``psi' = [psi, v, 1, (v_i psi_j)] K`` with ``v = [u, standardised d]``,
    ``x = psi[:8] std + mean``; ``bias[B or 1, 8]`` (in standardised units) added to the lifted state's linear
    part each step; ``lift_every``: lift the projected state again each step (``predict``'s one step).
    Row by row, every sum in index order: a row does not depend on its batch or the CPU."""
    n_lift, n_out = K.shape[0], K.shape[1]
    n_x, n_u, n_d = x0.shape[1], u_t.shape[2], d_t.shape[2]
    n_v = n_u + n_d
    reg = np.empty(n_lift)
    psi = np.empty(n_out)
    nxt = np.empty(n_out)
    one = bias.shape[0] == 1
    for r in range(x0.shape[0]):
        br = 0 if one else r
        for j in range(n_x):
            xs[r, 0, j] = x0[r, j]
        _lift_row(x0[r], mean, std, family, centers, monomials, psi)
        for k in range(u_t.shape[0]):
            if lift_every and k > 0:
                _lift_row(xs[r, k], mean, std, family, centers, monomials, psi)
            for j in range(n_out):
                reg[j] = psi[j]
            for j in range(n_u):
                reg[n_out + j] = u_t[k, r, j]
            for j in range(n_d):
                reg[n_out + n_u + j] = (d_t[k, r, j] - d_mean[j]) / d_std[j]
            reg[n_out + n_v] = 1.0
            if bilinear:
                o = n_out + n_v + 1
                for i in range(n_v):
                    for j in range(n_x):
                        reg[o + i * n_x + j] = reg[n_out + i] * psi[j]
            for j in range(n_out):
                nxt[j] = 0.0
            for i in range(n_lift):
                ri = reg[i]
                for j in range(n_out):
                    nxt[j] += ri * K[i, j]
            for j in range(n_out):
                psi[j] = nxt[j]
            for j in range(n_x):
                psi[j] += bias[br, j]
                xs[r, k + 1, j] = psi[j] * std[j] + mean[j]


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
            n = N_X
            self.monomials = [c for deg in range(2, self.size + 1)
                              for c in itertools.combinations_with_replacement(range(n), deg)]

    @property
    def n_lift(self) -> int:
        return N_X + (len(self.monomials) if self.family == "poly" else len(self.centers))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        s = self.scaler(x)
        if self.family == "poly":
            extra = np.stack([np.prod(s[:, list(c)], axis=1) for c in self.monomials], axis=1)
        else:
            r2 = ((s[:, None, :] - self.centers[None]) ** 2).sum(axis=2)
            extra = 0.5 * r2 * em.log(r2 + 1e-12)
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
            cols.append((v[:, :, None] * psi[:, None, :N_X]).reshape(len(psi), -1))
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

    def _run(self, x0, u_seq, d_seq, bias, lift_every: bool) -> np.ndarray:
        dct = self.dictionary
        u_t, d_t = np.swapaxes(u_seq, 0, 1), np.swapaxes(d_seq, 0, 1)  # [H, B, .]
        x = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(np.asarray(x0, dtype=float)), (u_t.shape[1], N_X)))
        xs = np.empty((len(x), u_t.shape[0] + 1, N_X))
        b = _NO_BIAS if bias is None else np.atleast_2d(np.asarray(bias, dtype=float) / dct.scaler.std)
        if dct.family == "rbf":
            family, centers, monomials = RBF, np.asarray(dct.centers, dtype=float), np.full((0, 1), -1, np.int64)
        else:
            family, centers = POLY, np.zeros((0, N_X))
            monomials = np.full((len(dct.monomials), dct.size), -1, np.int64)
            for c, mono in enumerate(dct.monomials):
                monomials[c, :len(mono)] = mono
        _koopman_rows(x, np.asarray(u_t, dtype=float), np.asarray(d_t, dtype=float), dct.scaler.mean, dct.scaler.std,
                      family, centers, monomials, self.d_scaler.mean, self.d_scaler.std, self.bilinear,
                      np.ascontiguousarray(self.K, dtype=float), b, lift_every, xs)
        return xs

    def predict(self, x, u, d) -> np.ndarray:
        """Lift, step once and project (compiled, :func:`_koopman_rows`)."""
        x, u, d = broadcast(x, u, d)
        return self._run(x, u[:, None], d[:, None], None, True)[:, 1]

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """Propagation in the lifted space (compiled, :func:`_koopman_rows`); a ``bias`` shifts the lifted
        state's linear part (the standardised state) each step, the higher observables keep their prediction."""
        return self._run(x0, u_seq, d_seq, bias, False)

    @property
    def label(self) -> str:
        return f"{self.dictionary.family}-{self.dictionary.size}{'-bilinear' if self.bilinear else ''}"


