"""What every prediction model shares: batch broadcasting and the open-loop rollout."""

from __future__ import annotations

import numpy as np

from ..vocabulary import N_D, N_U, N_X


def broadcast(x, u, d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``x, u, d`` as float arrays ``[B, 6], [B, 5], [B, 4]`` with one common batch size ``B``."""
    x, u, d = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (x, u, d))
    b = max(len(x), len(u), len(d))
    return np.broadcast_to(x, (b, N_X)), np.broadcast_to(u, (b, N_U)), np.broadcast_to(d, (b, N_D))


def rollout(model, x0, u_seq, d_seq, bias=None) -> np.ndarray:
    """Open-loop states ``[B, H + 1, 6]`` of any prediction model.

    Parameters
    ----------
    model : PredictionModel
        Uses its own ``rollout`` when it has one (the fused physics models, Sci-ML and
        Koopman compute the horizon's input terms once), else steps ``predict``.
    x0 : numpy.ndarray, shape (B, 6)
    u_seq : numpy.ndarray, shape (B, H, 5)
    d_seq : numpy.ndarray, shape (B, H, 4)
    bias : numpy.ndarray, shape (6,) or (B, 6), optional
        Added to every predicted step: the disturbance estimate of an offset-free MPC
        (``x' = f(x, u, d) + bias``).
    """
    if bias is not None and not np.any(bias):
        bias = None
    if hasattr(model, "rollout"):
        return model.rollout(x0, u_seq, d_seq) if bias is None else model.rollout(x0, u_seq, d_seq, bias=bias)
    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    h = u_seq.shape[1]
    xs = np.empty((len(x0), h + 1, N_X))
    xs[:, 0] = x0
    for k in range(h):
        xs[:, k + 1] = model.predict(xs[:, k], u_seq[:, k], d_seq[:, k])
        if bias is not None:
            xs[:, k + 1] += bias
    return xs
