"""openev.elementary: accuracy against correctly rounded references (Python's decimal), special values,
the compiled kernels equal to the ufuncs bit for bit, and the float32 tanh of the networks."""

import math
from decimal import Decimal, getcontext

import numba
import numpy as np
import pytest

from openev import elementary as em

getcontext().prec = 50
D = Decimal
PI = D("3.14159265358979323846264338327950288419716939937510582097494459")


def _sin(x):
    x = D(x)
    x -= (x / (2 * PI)).to_integral_value() * 2 * PI
    term = s = x
    n = 1
    while abs(term) > D(10) ** -45:
        term = -term * x * x / ((2 * n) * (2 * n + 1))
        s += term
        n += 1
    return s


def _atan(x):
    x = D(x)
    if x < 0:
        return -_atan(-x)
    if x > 1:
        return PI / 2 - _atan(1 / x)
    k = 0
    while x > D("0.1"):  # atan x = 2 atan(x / (1 + sqrt(1 + x^2)))
        x = x / (1 + (1 + x * x).sqrt())
        k += 1
    term = s = x
    n = 1
    while abs(term) > D(10) ** -48:
        term = -term * x * x
        s += term / (2 * n + 1)
        n += 1
    return s * 2 ** k


def _cbrt(x):
    x = D(x)
    a = abs(x)
    y = D(float(a) ** (1 / 3))
    for _ in range(8):
        y = y - (y ** 3 - a) / (3 * y * y)
    return y if x >= 0 else -y


def _tanh(x):
    e = (2 * D(x)).exp()
    return (e - 1) / (e + 1)


def _ulps(f, ref, xs) -> float:
    worst = 0.0
    for x in xs:
        r = ref(float(x))
        worst = max(worst, float(abs(D(float(f(float(x)))) - r) / D(float(np.spacing(abs(float(r)))))))
    return worst


RNG = np.random.default_rng(7)
CASES = {  # function, reference, arguments, bound [ulp] (as the module docstring states)
    "exp": (em.exp, lambda x: D(x).exp(), RNG.uniform(-700, 700, 600), 1.0),
    "exp near 0": (em.exp, lambda x: D(x).exp(), RNG.uniform(-1, 1, 300), 1.0),
    "expm1": (em.expm1, lambda x: D(x).exp() - 1, RNG.uniform(-3, 3, 600), 1.0),
    "log": (em.log, lambda x: D(x).ln(), np.exp(RNG.uniform(-700, 700, 600)), 1.0),
    "log near 1": (em.log, lambda x: D(x).ln(), RNG.uniform(0.7, 1.4, 600), 1.0),
    "cbrt": (em.cbrt, _cbrt, np.exp(RNG.uniform(-60, 60, 600)) * RNG.choice([-1, 1], 600), 1.0),
    "sin": (em.sin, _sin, RNG.uniform(-50, 50, 600), 1.5),
    "cos": (em.cos, lambda x: _sin(D(x) + PI / 2), RNG.uniform(-50, 50, 600), 1.5),
    "tan": (em.tan, lambda x: _sin(x) / _sin(D(x) + PI / 2), RNG.uniform(-5, 5, 600), 3.0),
    "arctan": (em.arctan, _atan, RNG.standard_cauchy(600), 3.0),
    "arcsin": (em.arcsin, lambda x: _atan(D(x) / (1 - D(x) ** 2).sqrt()), RNG.uniform(-0.999, 0.999, 600), 3.0),
    "arccos": (em.arccos, lambda x: PI / 2 - _atan(D(x) / (1 - D(x) ** 2).sqrt()), RNG.uniform(-0.999, 0.999, 600), 3.0),
    "tanh": (em.tanh, _tanh, RNG.uniform(-5, 5, 600), 3.0),
    "tanh near 0": (em.tanh, _tanh, RNG.uniform(-0.3, 0.3, 300), 3.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_within_its_stated_ulps_of_the_correctly_rounded_value(name):
    f, ref, xs, bound = CASES[name]
    assert _ulps(f, ref, xs) <= bound


def test_arctan2_is_the_angle_of_the_point_in_every_quadrant():
    y, x = RNG.standard_normal((2, 400))
    for yi, xi in zip(y, x):
        r = _atan(D(yi) / D(xi)) + (0 if xi > 0 else (PI if yi >= 0 else -PI))
        assert abs(D(float(em.arctan2(yi, xi))) - r) <= 3 * D(float(np.spacing(abs(float(r)))))
    # signed zeros and infinities as C's atan2
    assert em.arctan2(0.0, -0.0) == math.pi and em.arctan2(-0.0, -0.0) == -math.pi
    assert em.arctan2(0.0, 0.0) == 0.0 and math.copysign(1.0, em.arctan2(-0.0, 1.0)) == -1.0
    assert em.arctan2(np.inf, np.inf) == pytest.approx(math.pi / 4) and em.arctan2(1.0, -np.inf) == pytest.approx(math.pi)


def test_special_values():
    with np.errstate(all="ignore"):
        assert em.exp(np.inf) == np.inf and em.exp(-np.inf) == 0.0 and np.isnan(em.exp(np.nan))
        assert em.exp(709.78) < np.inf and em.exp(710.0) == np.inf and em.exp(-746.0) == 0.0
        assert 0.0 < em.exp(-740.0) < 1e-320  # a subnormal result
        assert em.log(0.0) == -np.inf and np.isnan(em.log(-1.0)) and em.log(np.inf) == np.inf
        assert em.log(1.0) == 0.0 and em.log(5e-324) == pytest.approx(math.log(5e-324), rel=1e-15)
        assert em.cbrt(-27.0) == -3.0 and em.cbrt(0.0) == 0.0 and em.cbrt(1e-310) == pytest.approx(1e-310 ** (1 / 3))
        assert em.tanh(30.0) == 1.0 and em.tanh(-30.0) == -1.0 and em.tanh(0.0) == 0.0
        assert np.isnan(em.arcsin(1.5)) and em.arcsin(1.0) == pytest.approx(math.pi / 2)
        assert em.power(0.0, 2.0) == 0.0 and em.power(2.0, 10.0) == pytest.approx(1024.0, rel=1e-15)
        assert em.ipow(1.5, 0) == 1.0 and em.ipow(1.5, 3) == 1.5 * 1.5 * 1.5


@numba.njit
def _compiled(x):
    out = np.empty((x.shape[0], 8))
    for i in range(x.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = em.exp(x[i]), em.log(abs(x[i])), em.tanh(x[i]), em.cbrt(x[i])
        out[i, 4], out[i, 5], out[i, 6], out[i, 7] = em.sin(x[i]), em.cos(x[i]), em.arctan(x[i]), em.expm1(x[i] / 9)
    return out


def test_compiled_calls_equal_the_ufuncs_bit_for_bit():
    x = RNG.uniform(-30, 30, 20000)
    with np.errstate(all="ignore"):
        ref = np.stack([em.exp(x), em.log(np.abs(x)), em.tanh(x), em.cbrt(x), em.sin(x), em.cos(x), em.arctan(x),
                        em.expm1(x / 9)], axis=1)
    assert np.array_equal(_compiled(x), ref)


def test_tanh32_within_8_float32_ulps_and_never_beyond_one():
    x = np.concatenate([np.linspace(-12, 12, 400001), np.geomspace(1e-30, 1, 20000)]).astype(np.float32)
    y = em.tanh_f32(x)
    assert y.dtype == np.float32 and np.all(np.abs(y) <= 1.0)
    ref = np.tanh(x.astype(np.float64))
    ulp = np.abs(y.astype(np.float64) - ref) / np.spacing(np.abs(ref).astype(np.float32)).astype(np.float64)
    assert ulp.max() <= 8.0
    assert np.array_equal(em.tanh_f32(-x), -y)  # odd


def test_the_split_constants_carry_their_values():
    assert D(em.LN2_HI) + D(em.LN2_LO) == pytest.approx(D(2).ln(), rel=D(10) ** -30)
    assert D(em.PIO2_1) + D(em.PIO2_2) + D(em.PIO2_3) == pytest.approx(PI / 2, rel=D(10) ** -30)
    assert all(float(k * D(em.LN2_HI)) == k * em.LN2_HI for k in (-1075, -3, 7, 1024))  # exact products
