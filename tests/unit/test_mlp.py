import numpy as np
import pytest

from openev.models.mlp import MLP, Scaler, train


def test_analytic_gradients_match_finite_differences():
    rng = np.random.default_rng(3)
    net = MLP((4, 7, 5, 3), seed=1)
    z, t = rng.standard_normal((11, 4)), rng.standard_normal((11, 3))
    w = np.array([1.0, 0.5, 2.0])
    _, grads = net.loss_and_grads(z, t, w, l2_out=0.3)
    h = 1e-6
    for p, g in zip(net.params(), grads):
        for idx in [tuple(rng.integers(0, s) for s in p.shape) for _ in range(6)]:
            old = p[idx]
            p[idx] = old + h
            lp = net.loss_and_grads(z, t, w, l2_out=0.3)[0]
            p[idx] = old - h
            lm = net.loss_and_grads(z, t, w, l2_out=0.3)[0]
            p[idx] = old
            assert g[idx] == pytest.approx((lp - lm) / (2 * h), rel=1e-5, abs=1e-9)


def test_training_is_seeded_and_learns_a_smooth_map(tmp_path):
    rng = np.random.default_rng(0)
    x = rng.uniform(-2, 2, (2000, 2))
    y = np.column_stack([np.sin(x[:, 0]) * x[:, 1], x[:, 0] ** 2])
    sx, sy = Scaler.fit(x), Scaler.fit(y)
    runs = []
    for _ in range(2):
        net = MLP((2, 32, 32, 2), seed=5)
        hist = train(net, sx(x), sy(y), epochs=60, seed=7)
        runs.append((net, hist))
    assert runs[0][1]["val"] == runs[1][1]["val"]  # bit-identical from the same seeds
    net, hist = runs[0]
    # standardised MSE summed over the 2 outputs: > 98 % of the variance explained, held out
    assert hist["best_val"] < 0.04
    assert hist["best_val"] < 0.2 * hist["val"][0]
    path = tmp_path / "m.npz"
    digest = net.save(path)
    assert len(digest) == 64
    again = MLP.load(path)
    np.testing.assert_array_equal(again.forward(sx(x[:5])), net.forward(sx(x[:5])))


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="sizes"):
        MLP((3,))
    with pytest.raises(ValueError, match="length"):
        train(MLP((2, 3, 1)), np.zeros((5, 2)), np.zeros((4, 1)))


def test_structured_sciml_loss_gradients_match_finite_differences():
    from openev.models.training import sciml_head

    rng = np.random.default_rng(4)
    from openev.models.learned import NT

    net = MLP((5, 6, NT + 2), seed=2, skip=True)
    net.skip_w += 0.1 * rng.standard_normal(net.skip_w.shape)
    z, t, e = rng.standard_normal((9, 5)), rng.standard_normal((9, NT)), rng.standard_normal((9, NT))
    head, rows = sciml_head(t, e, 0.2), np.arange(9)
    _, grads = net.head_loss_and_grads(z, head, rows)
    h = 1e-6
    for p, g in zip(net.params(), grads):
        for idx in [tuple(rng.integers(0, s) for s in p.shape) for _ in range(5)]:
            old = p[idx]
            p[idx] = old + h
            lp = net.head_loss_and_grads(z, head, rows)[0]
            p[idx] = old - h
            lm = net.head_loss_and_grads(z, head, rows)[0]
            p[idx] = old
            assert g[idx] == pytest.approx((lp - lm) / (2 * h), rel=1e-5, abs=1e-9)


def test_inference_folds_the_scaler_and_stays_within_single_precision_of_forward():
    """:class:`Inference` (the scaler folded into the first layer, the skip path fused with it, float32)
    against :meth:`MLP.forward` on standardised inputs: within a few 1e-7 of the outputs' scale; one-layer
    nets (no hidden layer, no tanh) too; a row's output is the same bits alone and in any batch."""
    from openev.models.mlp import Inference

    rng = np.random.default_rng(5)
    for sizes, skip in (((23, 64, 64, 7), True), ((6, 9, 4), False), ((5, 3), True)):
        net = MLP(sizes, seed=2, skip=skip)
        if skip:
            net.skip_w = rng.standard_normal(net.skip_w.shape) * 0.3
        raw = rng.normal(50.0, 20.0, (300, sizes[0]))  # raw inputs far from unit scale
        sc = Scaler(raw.mean(axis=0), raw.std(axis=0))
        ref = net.forward(sc(raw))
        y32 = Inference(net, sc)(raw)
        assert y32.dtype == np.float64
        err = np.abs(y32 - ref).max() / np.abs(ref).max()
        assert 0.0 < err < 2e-6  # single precision: not bit-equal, and close
        alone = np.vstack([Inference(net, sc)(raw[i:i + 1]) for i in range(0, 300, 37)])
        assert np.array_equal(alone, y32[::37])
