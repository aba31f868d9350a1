"""A small NumPy multilayer perceptron: tanh hidden layers, linear output, Adam, early stopping.

No deep-learning framework: the surrogates are small (a few thousand weights) and NumPy
keeps them inspectable, exactly reproducible from a seed and fast to evaluate batched.

``MLP.loss_and_grads`` returns the mean-squared error on standardised targets (plus an
optional L2 penalty on the outputs, the Sci-ML residual regulariser) and its analytic
gradients; a unit test checks them against central finite differences.
"""

from __future__ import annotations

import hashlib
import io
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from .. import elementary as em


@dataclass
class Scaler:
    """Per-column standardisation fitted on training data (unit scale for constant columns)."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, a: np.ndarray) -> "Scaler":
        std = a.std(axis=0)
        return cls(a.mean(axis=0), np.where(std > 1e-12, std, 1.0))

    def __call__(self, a):
        return (a - self.mean) / self.std

    def inverse(self, z):
        return z * self.std + self.mean


@dataclass
class MLP:
    """``sizes = (n_in, h1, ..., n_out)``; weights initialised (Glorot-uniform) from ``seed``.

    ``skip=True`` adds a linear path from the inputs to the outputs (initialised at zero):
    far outside the training data the network then extrapolates linearly instead of
    flattening with its saturated tanh units.
    """

    sizes: tuple[int, ...]
    seed: int = 0
    weights: list[np.ndarray] = field(default_factory=list)
    biases: list[np.ndarray] = field(default_factory=list)
    skip: bool = False
    skip_w: np.ndarray | None = None

    def __post_init__(self):
        if len(self.sizes) < 2 or min(self.sizes) < 1:
            raise ValueError(f"sizes must list at least an input and an output width, got {self.sizes}")
        if not self.weights:
            rng = np.random.default_rng(self.seed)
            for a, b in zip(self.sizes[:-1], self.sizes[1:]):
                lim = np.sqrt(6.0 / (a + b))
                self.weights.append(rng.uniform(-lim, lim, (a, b)))
                self.biases.append(np.zeros(b))
        if self.skip and self.skip_w is None:
            self.skip_w = np.zeros((self.sizes[0], self.sizes[-1]))

    def params(self) -> list[np.ndarray]:
        out = [p for pair in zip(self.weights, self.biases) for p in pair]
        return out + [self.skip_w] if self.skip else out

    def forward(self, z: np.ndarray, cache: bool = False):
        acts = [z]
        h = z
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ w + b
            if i < last:
                h = np.tanh(h)
            acts.append(h)
        if self.skip:
            h = h + z @ self.skip_w
        return (h, acts) if cache else h

    def backward(self, acts: list[np.ndarray], g: np.ndarray) -> list[np.ndarray]:
        """Gradients of a loss w.r.t. :meth:`params`, given ``g = dloss/doutput``."""
        grads_w, grads_b = [None] * len(self.weights), [None] * len(self.weights)
        g_out = g
        for i in range(len(self.weights) - 1, -1, -1):
            grads_w[i] = acts[i].T @ g
            grads_b[i] = g.sum(axis=0)
            if i > 0:
                g = (g @ self.weights[i].T) * (1.0 - acts[i] ** 2)
        out = [p for pair in zip(grads_w, grads_b) for p in pair]
        return out + [acts[0].T @ g_out] if self.skip else out

    def loss_and_grads(self, z: np.ndarray, target: np.ndarray, weight: np.ndarray | None = None,
                       l2_out: float = 0.0) -> tuple[float, list[np.ndarray]]:
        """Mean over rows of ``sum_j w_j (y_j - t_j)^2 + l2_out * sum_j y_j^2``, and its gradients."""
        y, acts = self.forward(z, cache=True)
        w = np.ones(y.shape[1]) if weight is None else weight
        n = len(z)
        err = y - target
        loss = float(((err ** 2) * w).sum() / n + l2_out * (y ** 2).sum() / n)
        g = (2.0 * err * w + 2.0 * l2_out * y) / n
        return loss, self.backward(acts, g)

    def head_loss_and_grads(self, z: np.ndarray, head, rows: np.ndarray) -> tuple[float, list[np.ndarray]]:
        """Loss of a structured output ``head(y, rows) -> (loss, dloss/dy)`` and its gradients."""
        y, acts = self.forward(z, cache=True)
        loss, g = head(y, rows)
        return float(loss), self.backward(acts, g)

    # ------------------------------------------------------------------ persistence
    def to_bytes(self) -> bytes:
        buf = io.BytesIO()
        arrays = {f"w{i}": w for i, w in enumerate(self.weights)} | {f"b{i}": b for i, b in enumerate(self.biases)}
        if self.skip:
            arrays["skip_w"] = self.skip_w
        np.savez(buf, sizes=np.array(self.sizes), seed=np.array(self.seed), **arrays)
        return buf.getvalue()

    def save(self, path: Path) -> str:
        """Write the weights (``.npz``) and return their sha256."""
        data = self.to_bytes()
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_bytes(data)
        return hashlib.sha256(data).hexdigest()

    @classmethod
    def load(cls, path: Path) -> "MLP":
        with np.load(path) as f:
            n = len(f["sizes"]) - 1
            skip = "skip_w" in f.files
            return cls(tuple(int(s) for s in f["sizes"]), int(f["seed"]),
                       [f[f"w{i}"] for i in range(n)], [f[f"b{i}"] for i in range(n)],
                       skip, f["skip_w"] if skip else None)

    @classmethod
    def from_bytes(cls, data: bytes) -> "MLP":
        return cls.load(io.BytesIO(data))


MAX_LAYERS = 3  # weight matrices :class:`Inference` evaluates (two hidden layers; the surrogates have two)


@numba.njit(cache=True, inline="always")
def _dense(src, n_src, w, b, dst):
    """``dst[j] = b[j] + sum_k src[k] w[k, j]`` over ``k = 0 .. n_src - 1`` (float32), in a fixed order:
    the inputs in groups of four, ``dst += (s0 w0 + s1 w1) + (s2 w2 + s3 w3)``, then one at a time.

    The loop over the outputs ``j`` is innermost, so it vectorises without reordering any sum:
    every output is the same sequence of roundings on every CPU and at any SIMD width (the
    grouping, one load and store of ``dst`` per four inputs, is for speed)."""
    n_out = w.shape[1]
    for j in range(n_out):
        dst[j] = b[j]
    k = 0
    while k + 4 <= n_src:
        s0, s1, s2, s3 = src[k], src[k + 1], src[k + 2], src[k + 3]
        for j in range(n_out):
            dst[j] += (s0 * w[k, j] + s1 * w[k + 1, j]) + (s2 * w[k + 2, j] + s3 * w[k + 3, j])
        k += 4
    while k < n_src:
        s = src[k]
        for j in range(n_out):
            dst[j] += s * w[k, j]
        k += 1


@numba.njit(cache=True, inline="always")
def _tanh_layer(src, n, dst):
    for j in range(n):
        dst[j] = em.tanh32(src[j])


@numba.njit(cache=True, inline="always")
def forward_row(z, w0, b0, w1, b1, w2, b2, n_layers, n_hidden, skip, a, h1, h2, y):
    """The network on one raw input row ``z[n_in]`` (float64) into ``y[n_out]`` (float64).

    ``n_layers`` (1 to :data:`MAX_LAYERS`) weight matrices ``w0[n_in, n_hidden (+ n_out)]``, ``w1``, ``w2``
    (unused ones are placeholders) with their biases; the first maps the input to the first hidden
    layer and the skip path together (``[W0 | S]``, :class:`Inference`), tanh
    (:func:`openev.elementary.tanh32`) between layers, the skip path added to the output.
    ``a``, ``h1``, ``h2`` are float32 scratch as wide as the first layer, and as the widest layer."""
    n_in, n_out = z.shape[0], y.shape[0]
    for k in range(n_in):  # the input in float32 (h1 is free until the first tanh)
        h1[k] = np.float32(z[k])
    _dense(h1, n_in, w0, b0, a)
    if n_layers == 1:
        for j in range(n_out):
            h2[j] = a[j]
    else:
        _tanh_layer(a, n_hidden, h1)
        _dense(h1, n_hidden, w1, b1, h2)
        if n_layers == 3:
            n2 = w1.shape[1]
            _tanh_layer(h2, n2, h1)
            _dense(h1, n2, w2, b2, h2)
    if skip:
        for j in range(n_out):
            y[j] = np.float64(h2[j] + a[n_hidden + j])
    else:
        for j in range(n_out):
            y[j] = np.float64(h2[j])


@numba.njit(cache=True)
def _forward_rows(z, w0, b0, w1, b1, w2, b2, n_layers, n_hidden, skip, width, y):
    a = np.empty(w0.shape[1], dtype=np.float32)
    h1 = np.empty(width, dtype=np.float32)
    h2 = np.empty(width, dtype=np.float32)
    for r in range(z.shape[0]):
        forward_row(z[r], w0, b0, w1, b1, w2, b2, n_layers, n_hidden, skip, a, h1, h2, y[r])


class Inference:
    """A trained :class:`MLP` for evaluation only: ``y = net((z - mean) / std)`` for raw inputs ``z``.

    The input standardisation is folded into the first layer and the skip path, and the two are
    one matrix (``[W0 | S]``).  The network is evaluated in single precision, row by row, by
    compiled loops with a fixed order of every sum and the branch-free ``tanh32``
    (:func:`forward_row`): the same bits on every x86-64 CPU and whatever batch a row is evaluated
    in (BLAS, which the project used before, picks its kernel, and so the order of its sums, by
    CPU and matrix shape).  The network was trained in float64; evaluated so, its outputs differ
    from :meth:`MLP.forward` by a few 1e-7 of their scale (a unit test bounds it), far below the
    residual's own training error.
    """

    def __init__(self, net: MLP, scaler: Scaler | None = None):
        if len(net.weights) > MAX_LAYERS:
            raise ValueError(f"Inference evaluates networks of at most {MAX_LAYERS - 1} hidden layers, got sizes {net.sizes}")
        mean = np.zeros(net.sizes[0]) if scaler is None else scaler.mean
        std = np.ones(net.sizes[0]) if scaler is None else scaler.std
        first = net.weights[0] / std[:, None]
        b0 = np.asarray(net.biases[0], dtype=float)
        self.n_hidden = first.shape[1]  # the first layer's own outputs (the output itself for a one-layer net)
        if net.skip:
            first = np.hstack([first, net.skip_w / std[:, None]])
            b0 = np.concatenate([b0, np.zeros(net.sizes[-1])])
        bias = b0 - _fixed_order_dot(mean, first)
        self.skip = bool(net.skip)
        self.n_layers = len(net.weights)
        cast = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
        self.w0, self.b0 = cast(first), cast(bias)
        rest = [(cast(w), cast(b)) for w, b in zip(net.weights[1:], net.biases[1:])]
        rest += [(np.zeros((1, 1), np.float32), np.zeros(1, np.float32))] * (MAX_LAYERS - 1 - len(rest))
        (self.w1, self.b1), (self.w2, self.b2) = rest
        self.n_out = net.sizes[-1]
        self.width = int(max(net.sizes))

    @property
    def weights(self) -> tuple:
        """The arguments :func:`forward_row` takes after the input row (for compiled callers)."""
        return (self.w0, self.b0, self.w1, self.b1, self.w2, self.b2, self.n_layers, self.n_hidden, self.skip)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """Outputs ``[B, n_out]`` (float64) of raw inputs ``z[B, n_in]``: tanh between layers, as :meth:`MLP.forward`."""
        z = np.ascontiguousarray(np.atleast_2d(np.asarray(z, dtype=float)))
        y = np.empty((len(z), self.n_out))
        _forward_rows(z, *self.weights, self.width, y)
        return y


def _fixed_order_dot(v: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``v @ m`` summed over the rows of ``m`` in order (numpy's ``@`` calls BLAS, whose order depends on the CPU)."""
    acc = np.zeros(m.shape[1])
    for k in range(m.shape[0]):
        acc = acc + v[k] * m[k]
    return acc


@dataclass
class Adam:
    lr: float = 3e-3
    beta1: float = 0.9
    beta2: float = 0.999
    eps: float = 1e-8
    t: int = 0
    m: list = field(default_factory=list)
    v: list = field(default_factory=list)

    def step(self, params: list[np.ndarray], grads: list[np.ndarray]) -> None:
        if not self.m:
            self.m = [np.zeros_like(p) for p in params]
            self.v = [np.zeros_like(p) for p in params]
        self.t += 1
        c1, c2 = 1.0 - self.beta1 ** self.t, 1.0 - self.beta2 ** self.t
        for p, g, m, v in zip(params, grads, self.m, self.v):
            m *= self.beta1
            m += (1.0 - self.beta1) * g
            v *= self.beta2
            v += (1.0 - self.beta2) * g * g
            p -= self.lr * (m / c1) / (np.sqrt(v / c2) + self.eps)


def train(net: MLP, z: np.ndarray, target: np.ndarray, *, val_fraction: float = 0.2, epochs: int = 200,
          batch: int = 256, lr: float = 3e-3, patience: int = 20, weight=None, l2_out: float = 0.0,
          seed: int = 0, progress=None, head=None) -> dict:
    """Mini-batch Adam with early stopping on a held-out validation split (rows chosen from ``seed``).

    ``head(y, rows) -> (loss, dloss/dy)`` replaces the weighted MSE against ``target``
    by a structured loss of the outputs (``rows`` index the samples of the batch; the
    target array is then only used for its length).  Restores the weights of the best
    validation epoch and returns the loss history.
    """
    if len(z) != len(target):
        raise ValueError(f"inputs and targets differ in length: {len(z)} vs {len(target)}")
    if not (0.0 < val_fraction < 1.0):
        raise ValueError("val_fraction must be in (0, 1)")
    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(z))
    n_val = max(1, int(round(val_fraction * len(z))))
    val, tr = idx[:n_val], idx[n_val:]
    opt = Adam(lr=lr)

    def lossf(rows):
        if head is not None:
            return net.head_loss_and_grads(z[rows], head, rows)
        return net.loss_and_grads(z[rows], target[rows], weight, l2_out)

    best, best_params, since = np.inf, [p.copy() for p in net.params()], 0
    hist = {"train": [], "val": []}
    for epoch in range(epochs):
        order = tr[rng.permutation(len(tr))]
        for s in range(0, len(order), batch):
            j = order[s:s + batch]
            _, grads = lossf(j)
            opt.step(net.params(), grads)
        tl, vl = lossf(tr)[0], lossf(val)[0]
        hist["train"].append(tl)
        hist["val"].append(vl)
        if progress is not None:
            progress(epoch, tl, vl)
        if vl < best - 1e-12:
            best, best_params, since = vl, [p.copy() for p in net.params()], 0
        else:
            since += 1
            if since >= patience:
                break
    for p, b in zip(net.params(), best_params):
        p[...] = b
    hist["best_val"] = float(best)
    hist["epochs"] = len(hist["val"])
    return hist
