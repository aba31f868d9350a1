"""Koopman prediction model: EDMD with inputs, on a polynomial or radial-basis dictionary."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..vocabulary import N_X
from .base import broadcast
from .mlp import Scaler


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

    def _step(self, psi, u, d):
        v = np.concatenate([u, self.d_scaler(d)], axis=1)
        return self.regressors(psi, v, self.bilinear) @ self.K

    def _project(self, psi):
        return self.dictionary.scaler.inverse(psi[:, :N_X])

    def predict(self, x, u, d) -> np.ndarray:
        x, u, d = broadcast(x, u, d)
        return self._project(self._step(self.dictionary(x), u, d))

    def rollout(self, x0, u_seq, d_seq, bias=None) -> np.ndarray:
        """Propagation in the lifted space; a ``bias`` shifts the lifted state's linear part (the
        standardised state) each step, the higher observables keep their prediction."""
        x0 = np.atleast_2d(np.asarray(x0, dtype=float))
        psi = self.dictionary(x0)
        xs = np.empty((len(x0), u_seq.shape[1] + 1, N_X))
        xs[:, 0] = x0
        b = None if bias is None else np.asarray(bias, dtype=float) / self.dictionary.scaler.std
        for k in range(u_seq.shape[1]):
            psi = self._step(psi, u_seq[:, k], d_seq[:, k])
            if b is not None:
                psi[:, :N_X] += b
            xs[:, k + 1] = self._project(psi)
        return xs

    @property
    def label(self) -> str:
        return f"{self.dictionary.family}-{self.dictionary.size}{'-bilinear' if self.bilinear else ''}"


