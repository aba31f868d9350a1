"""Elementary functions with the same bits on every machine: exp, log, trigonometry, tanh, cbrt.

Why this module exists: the C library's ``exp``, ``log``, ``pow``, ``sin``... and numpy's vectorised
versions of them are *not* the same function on every x86-64 CPU.  glibc picks an FMA or a
non-FMA build of each at load time, numpy dispatches its own AVX2 / AVX-512 loops, and another
machine's libm is another implementation again; each is accurate to about an ulp, but they
disagree in the last bit on some inputs (measured here: hashes of ``exp`` over 2e7 arguments
differ between ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`` and the default).  A closed-loop MPC
turns such ulps into other choices, so everything a run computes goes through this module instead:
each function is written in IEEE-754 operations only (``+ - * /``, ``sqrt``, comparisons, exact
scaling by powers of two), which every x86-64 CPU rounds identically, compiled by numba without
fast-math (so no contraction into fused multiply-adds either).

Each function is a scalar kernel (``_exp``, ... callable from compiled code) and a numpy ufunc of
the same arithmetic (``exp``, ...) for arrays and scalars from Python; both give the same bits.
Accuracy, checked by ``tests/unit/test_elementary.py`` against correctly rounded references
(Python's ``decimal``): within 1 ulp for ``exp``, ``expm1``, ``log``, ``cbrt``, ``sin``, ``cos``,
within 2 ulp for ``tan``, ``arctan``, ``arctan2``, ``arcsin``, ``arccos`` and ``tanh``.  ``power``
(``exp(y log x)``) has the relative error of its product, about ``|y log x| * 2**-53``.

The algorithms are the textbook ones (Muller, *Elementary Functions*, 3rd ed., Birkhaeuser 2016):
additive range reduction by a constant split into exactly representable parts (Cody and Waite),
then Taylor polynomials of enough degree on the reduced interval (their truncation error is below
1e-18 relative, far under rounding), evaluated by Horner's rule.

``tanh32`` is the single-precision activation of the surrogate networks
(:mod:`openev.models.mlp`): a rational approximation, branch-free so that compiled loops over a
layer's units vectorise, within 8 float32 ulp of tanh (the network's own float32 rounding is of
the same order).
"""

from __future__ import annotations

import math
from decimal import Decimal, getcontext
from fractions import Fraction

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from . import kernel  # noqa: F401  (places the compiled-code cache first)

# ------------------------------------------------------------------ constants, derived exactly
getcontext().prec = 60
_PI = Decimal("3.14159265358979323846264338327950288419716939937510582097494459")
_LN2 = Decimal(2).ln()


def _split(value: Decimal, bits: int) -> tuple[float, Decimal]:
    """``value`` truncated to ``bits`` significant bits (exact as a float), and the remainder."""
    f = Fraction(value)
    e = math.floor(math.log2(f))
    scale = Fraction(2) ** (bits - 1 - e)
    head = Fraction(math.floor(f * scale)) / scale
    return float(head), value - Decimal(head.numerator) / Decimal(head.denominator)


LN2_HI, _r = _split(_LN2, 32)  # k * LN2_HI is exact for |k| < 2**21
LN2_LO = float(_r)
INV_LN2 = float(1 / _LN2)
PIO2_1, _r = _split(_PI / 2, 33)  # k * PIO2_n exact for |k| < 2**20
PIO2_2, _r = _split(_r, 33)
PIO2_3 = float(_r)
TWO_OVER_PI = float(2 / _PI)
PI = float(_PI)
PI_2 = float(_PI / 2)
PI_4 = float(_PI / 4)
PI_6 = float(_PI / 6)
SQRT2 = float(Decimal(2).sqrt())
SQRT3 = float(Decimal(3).sqrt())
TAN_PI_12 = float(2 - Decimal(3).sqrt())
del _r

EXP_MAX = 709.782712893384  # exp overflows above (ln of the largest double)
EXP_MIN = -745.1332191019412  # exp underflows to 0 below (ln of half the smallest subnormal)
MAX_REDUCE = float(2 ** 19) * PI_2  # sin/cos/tan: beyond it the reduction loses accuracy (still deterministic)

# Taylor coefficients (Python's int/int division is correctly rounded)
_INV_FACT = tuple(1 / math.factorial(n) for n in range(26))
_ATANH_ODD = tuple(2 / (2 * k + 1) for k in range(1, 12))  # log: 2 s^(2k) / (2k + 1), k = 1..11
_ATAN_ODD = tuple((-1) ** k / (2 * k + 1) for k in range(1, 15))  # arctan: u^(2k+1) terms, k = 1..14


def _quadratic_through(points) -> tuple[float, float, float]:
    """(a, b, c) of the parabola a + b m + c m**2 through three points, solved in exact rationals."""
    (x0, y0), (x1, y1), (x2, y2) = [(Fraction(x), Fraction(y)) for x, y in points]
    c = ((y2 - y0) / (x2 - x0) - (y1 - y0) / (x1 - x0)) / (x2 - x1)
    b = (y1 - y0) / (x1 - x0) - c * (x1 + x0)
    return float(y0 - b * x0 - c * x0 * x0), float(b), float(c)


# cbrt's first guess on [1, 8): the parabola through the exact cube roots at 1, 27/8 and 8
_CBRT_G = _quadratic_through([(1, 1), (Fraction(27, 8), Fraction(3, 2)), (8, 2)])


# ------------------------------------------------------------------ bit access (compiled code only)
@intrinsic
def _bits(typingctx, x):
    """The IEEE-754 bit pattern of a float64 as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose IEEE-754 bit pattern is the int64 ``i``."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@numba.njit(cache=True)
def _pow2(k):
    """2**k for an integer -1022 <= k <= 1023, exactly."""
    return _from_bits(np.int64(k + 1023) << np.int64(52))


@numba.njit(cache=True)
def _scale(y, k):
    """y * 2**k (exact unless the result is subnormal, then rounded once), for y near 1."""
    if k > 1023:
        return y * _pow2(1023) * _pow2(k - 1023)
    if k < -1021:
        return y * _pow2(k + 54) * _pow2(-54)
    return y * _pow2(k)


# ------------------------------------------------------------------ exp, expm1, log, power
@numba.njit(cache=True)
def _expm1_reduced(r):
    """exp(r) - 1 for |r| <= ln(2)/2 + tiny: the Taylor series to degree 13 (truncation < 5e-18)."""
    c = _INV_FACT
    q = c[13]
    q = c[12] + r * q
    q = c[11] + r * q
    q = c[10] + r * q
    q = c[9] + r * q
    q = c[8] + r * q
    q = c[7] + r * q
    q = c[6] + r * q
    q = c[5] + r * q
    q = c[4] + r * q
    q = c[3] + r * q
    q = c[2] + r * q
    return r + r * r * q


@numba.njit(cache=True)
def _reduce_ln2(x):
    """x = k ln 2 + r with |r| <= ln(2)/2: returns (k as an int, r)."""
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    return int(k), r


@numba.njit(cache=True)
def _exp(x):
    """e**x [1] of a float64, within 1 ulp, the same bits on every machine."""
    if x != x:
        return x
    if x > EXP_MAX:
        return math.inf
    if x < EXP_MIN:
        return 0.0
    k, r = _reduce_ln2(x)
    return _scale(1.0 + _expm1_reduced(r), k)


@numba.njit(cache=True)
def _expm1(x):
    """e**x - 1 [1], accurate near 0 as well (within 1 ulp)."""
    if x != x:
        return x
    if abs(x) <= 0.34657359027997264:
        return _expm1_reduced(x)
    if x > 40.0 or x < -40.0:
        return _exp(x) - 1.0
    k, r = _reduce_ln2(x)
    # 2^k (e^r - 1) + (2^k - 1): both parts exact, one rounding in the sum
    return _scale(_expm1_reduced(r), k) + (_pow2(k) - 1.0)


@numba.njit(cache=True)
def _log(x):
    """Natural logarithm [1] of a float64 (NaN below 0, -inf at 0), within 1 ulp.

    x = m 2**e with m in [sqrt(1/2), sqrt(2)); with f = m - 1 and s = f / (2 + f),
    log m = 2 atanh s = f - (f**2/2 - s (f**2/2 + R(s**2))), R the atanh series' tail."""
    if x != x or x < 0.0:
        return math.nan
    if x == 0.0:
        return -math.inf
    if x == math.inf:
        return x
    e = 0
    if x < 2.2250738585072014e-308:  # subnormal: scale into the normal range first
        x *= 18014398509481984.0  # 2**54
        e = -54
    b = _bits(x)
    e += int((b >> np.int64(52)) & np.int64(0x7FF)) - 1023
    m = _from_bits((b & np.int64(0x000FFFFFFFFFFFFF)) | np.int64(0x3FF0000000000000))
    if m > SQRT2:
        m *= 0.5
        e += 1
    f = m - 1.0  # exact (Sterbenz)
    s = f / (2.0 + f)
    z = s * s
    c = _ATANH_ODD
    r = c[10]
    r = c[9] + z * r
    r = c[8] + z * r
    r = c[7] + z * r
    r = c[6] + z * r
    r = c[5] + z * r
    r = c[4] + z * r
    r = c[3] + z * r
    r = c[2] + z * r
    r = c[1] + z * r
    r = c[0] + z * r
    r = z * r
    hfsq = 0.5 * f * f
    de = float(e)
    return de * LN2_HI - ((hfsq - (s * (hfsq + r) + de * LN2_LO)) - f)


@numba.njit(cache=True)
def _power(x, y):
    """x**y for x > 0 (and 0**y = 0 for y > 0): exp(y log x), relative error ~ |y log x| 2**-53."""
    if x == 0.0 and y > 0.0:
        return 0.0
    return _exp(y * _log(x))


@numba.njit(cache=True)
def _cbrt(x):
    """Real cube root [1] (odd), within 1 ulp: an exponent-split first guess and Newton's iteration."""
    if x == 0.0 or x != x or x == math.inf or x == -math.inf:
        return x
    a = abs(x)
    e = 0
    if a < 2.2250738585072014e-308:
        a *= 18014398509481984.0  # 2**54
        e = -54
    b = _bits(a)
    e += int((b >> np.int64(52)) & np.int64(0x7FF)) - 1023
    m = _from_bits((b & np.int64(0x000FFFFFFFFFFFFF)) | np.int64(0x3FF0000000000000))  # [1, 2)
    q = e // 3
    m = m * _pow2(e - 3 * q)  # [1, 8): a = m 2**(3q)
    y = _CBRT_G[0] + m * (_CBRT_G[1] + m * _CBRT_G[2])  # first guess of m**(1/3), within 3 %
    for _ in range(3):  # Newton: the relative error squares each step (3e-2 -> 1e-3 -> 1e-6 -> 1e-12)
        y = y - (y * y * y - m) / (3.0 * y * y)
    # y cut to 17 significant bits makes y**3 exact (51 bits) and m - y**3 exact (Sterbenz); then
    # (1 + d)**3 = m / y**3 = 1 + rho gives d = rho/3 - rho**2/9 + 5 rho**3/81 (|rho| < 2**-15)
    y = _from_bits(_bits(y) & np.int64(-68719476736))  # -2**36: clear the low 36 mantissa bits
    y3 = y * y * y
    rho = (m - y3) / y3
    y = y + y * (rho * (1.0 / 3.0 - rho * (1.0 / 9.0 - rho * (5.0 / 81.0))))
    y = y * _pow2(q)
    return y if x > 0.0 else -y


# ------------------------------------------------------------------ trigonometry
@numba.njit(cache=True)
def _sin_reduced(r):
    """sin r for |r| <= pi/4 + tiny: Taylor to degree 17 (truncation < 1e-19)."""
    c = _INV_FACT
    z = r * r
    p = c[17]
    p = -c[15] + z * p
    p = c[13] + z * p
    p = -c[11] + z * p
    p = c[9] + z * p
    p = -c[7] + z * p
    p = c[5] + z * p
    p = -c[3] + z * p
    return r + r * z * p


@numba.njit(cache=True)
def _cos_reduced(r):
    """cos r for |r| <= pi/4 + tiny: Taylor to degree 16 (truncation < 3e-18)."""
    c = _INV_FACT
    z = r * r
    p = c[16]
    p = -c[14] + z * p
    p = c[12] + z * p
    p = -c[10] + z * p
    p = c[8] + z * p
    p = -c[6] + z * p
    p = c[4] + z * p
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + z * z * p)


@numba.njit(cache=True)
def _reduce_pio2(x):
    """x = n pi/2 + r with |r| <= pi/4 (three-part Cody-Waite): returns (n mod 4, r)."""
    k = math.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3
    n = int(k) % 4
    return n, r


@numba.njit(cache=True)
def _sin(x):
    """sin x [1] (x in radians), within 1 ulp for |x| < 2**19 pi/2."""
    if x != x or x == math.inf or x == -math.inf:
        return math.nan
    if abs(x) <= PI_4:
        return _sin_reduced(x)
    n, r = _reduce_pio2(x)
    if n == 0:
        return _sin_reduced(r)
    if n == 1:
        return _cos_reduced(r)
    if n == 2:
        return -_sin_reduced(r)
    return -_cos_reduced(r)


@numba.njit(cache=True)
def _cos(x):
    """cos x [1] (x in radians), within 1 ulp for |x| < 2**19 pi/2."""
    if x != x or x == math.inf or x == -math.inf:
        return math.nan
    if abs(x) <= PI_4:
        return _cos_reduced(x)
    n, r = _reduce_pio2(x)
    if n == 0:
        return _cos_reduced(r)
    if n == 1:
        return -_sin_reduced(r)
    if n == 2:
        return -_cos_reduced(r)
    return _sin_reduced(r)


@numba.njit(cache=True)
def _tan(x):
    """tan x [1] (x in radians), within 2 ulp: the reduced sine over the reduced cosine."""
    if x != x or x == math.inf or x == -math.inf:
        return math.nan
    n, r = _reduce_pio2(x)
    s, c = _sin_reduced(r), _cos_reduced(r)
    return s / c if n % 2 == 0 else -c / s


@numba.njit(cache=True)
def _atan_reduced(u):
    """arctan u for |u| <= tan(pi/12): Taylor to degree 29 (truncation < 1e-19 relative)."""
    c = _ATAN_ODD
    z = u * u
    p = c[13]
    p = c[12] + z * p
    p = c[11] + z * p
    p = c[10] + z * p
    p = c[9] + z * p
    p = c[8] + z * p
    p = c[7] + z * p
    p = c[6] + z * p
    p = c[5] + z * p
    p = c[4] + z * p
    p = c[3] + z * p
    p = c[2] + z * p
    p = c[1] + z * p
    p = c[0] + z * p
    return u + u * z * p


@numba.njit(cache=True)
def _arctan(x):
    """arctan x [rad] in (-pi/2, pi/2), within 2 ulp.

    |x| > 1 folds to pi/2 - arctan(1/|x|); above tan(pi/12), arctan t = pi/6 + arctan((sqrt3 t - 1)/(sqrt3 + t))."""
    if x != x:
        return x
    a = abs(x)
    if a == math.inf:
        y = PI_2
    else:
        inv = a > 1.0
        t = 1.0 / a if inv else a
        if t > TAN_PI_12:
            y = PI_6 + _atan_reduced((SQRT3 * t - 1.0) / (SQRT3 + t))
        else:
            y = _atan_reduced(t)
        if inv:
            y = PI_2 - y
    return y if x >= 0.0 else -y


@numba.njit(cache=True)
def _arctan2(y, x):
    """The angle of the point (x, y) [rad] in [-pi, pi], within 2 ulp (signed zeros as C's atan2)."""
    if x != x or y != y:
        return math.nan
    if y == 0.0:
        if x > 0.0 or (x == 0.0 and _bits(x) >= 0):
            return y  # +-0
        return PI if _bits(y) >= 0 else -PI
    if x == 0.0:
        return PI_2 if y > 0.0 else -PI_2
    if abs(x) == math.inf or abs(y) == math.inf:
        if abs(x) == math.inf and abs(y) == math.inf:
            a = PI_4 if x > 0.0 else 3.0 * PI_4
        elif abs(y) == math.inf:
            a = PI_2
        else:
            a = 0.0 if x > 0.0 else PI
        return a if y > 0.0 else -a
    ay, ax = abs(y), abs(x)
    if ay <= ax:
        a = _arctan(ay / ax)
    else:
        a = PI_2 - _arctan(ax / ay)
    if x < 0.0:
        a = PI - a
    return a if y > 0.0 else -a


@numba.njit(cache=True)
def _arcsin(x):
    """arcsin x [rad] for |x| <= 1 (NaN outside), within 2 ulp: arctan2(x, sqrt((1 - x)(1 + x)))."""
    if not abs(x) <= 1.0:
        return math.nan
    return _arctan2(x, math.sqrt((1.0 - x) * (1.0 + x)))


@numba.njit(cache=True)
def _arccos(x):
    """arccos x [rad] in [0, pi] for |x| <= 1 (NaN outside), within 2 ulp."""
    if not abs(x) <= 1.0:
        return math.nan
    return _arctan2(math.sqrt((1.0 - x) * (1.0 + x)), x)


# ------------------------------------------------------------------ hyperbolic
@numba.njit(cache=True)
def _tanh(x):
    """tanh x [1], within 2 ulp: expm1(2|x|) / (expm1(2|x|) + 2), 1 beyond |x| = 22."""
    if x != x:
        return x
    a = abs(x)
    if a > 22.0:
        t = 1.0
    else:
        e = _expm1(2.0 * a)
        t = e / (e + 2.0)
    return t if x >= 0.0 else -t


# tanh in float32 for the networks: x P(x^2) / Q(x^2) on |x| <= TANH32_CLIP, clipped to [-1, 1]
# beyond it (tanh(9) = 1 to float32).  Coefficients fitted by linearised least squares
# (Sanathanan-Koerner iterations) on the relative error; a unit test checks the float32 error
# bound over the whole range, so the fit itself need not be rerun to trust them.
TANH32_CLIP = 9.0
_TP = (1.0, 0.13688096404075623, 0.0038785827346146107, 2.821446287271101e-05, 3.108285540065481e-08,
       -1.2572354615714154e-11)
_TQ = (1.0, 0.470214307308197, 0.027283363044261932, 0.0003956715518143028, 1.3018316167290322e-06)
TANH32_P = tuple(np.float32(c) for c in _TP)
TANH32_Q = tuple(np.float32(c) for c in _TQ)


@numba.njit(cache=True)
def tanh32(x):
    """tanh of a float32 [1] in float32 arithmetic, branch-free (compiled loops vectorise it).
    Within 8 float32 ulp of tanh."""
    p, q = TANH32_P, TANH32_Q
    lim = np.float32(TANH32_CLIP)
    one = np.float32(1.0)
    xc = min(max(x, -lim), lim)
    z = xc * xc
    num = p[5]
    num = p[4] + z * num
    num = p[3] + z * num
    num = p[2] + z * num
    num = p[1] + z * num
    num = p[0] + z * num
    den = q[4]
    den = q[3] + z * den
    den = q[2] + z * den
    den = q[1] + z * den
    den = q[0] + z * den
    return min(max(xc * num / den, -one), one)


# ------------------------------------------------------------------ the ufuncs (Python, arrays)
@numba.vectorize(["float64(float64)"], cache=True)
def exp(x):
    """e**x, elementwise (:func:`_exp`)."""
    return _exp(x)


@numba.vectorize(["float64(float64)"], cache=True)
def expm1(x):
    """e**x - 1, elementwise (:func:`_expm1`)."""
    return _expm1(x)


@numba.vectorize(["float64(float64)"], cache=True)
def log(x):
    """Natural logarithm, elementwise (:func:`_log`)."""
    return _log(x)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def power(x, y):
    """x**y for x >= 0, elementwise (:func:`_power`; integer powers are better written as products)."""
    return _power(x, y)


@numba.vectorize(["float64(float64)"], cache=True)
def cbrt(x):
    """Real cube root, elementwise (:func:`_cbrt`)."""
    return _cbrt(x)


@numba.vectorize(["float64(float64)"], cache=True)
def sin(x):
    """Sine of radians, elementwise (:func:`_sin`)."""
    return _sin(x)


@numba.vectorize(["float64(float64)"], cache=True)
def cos(x):
    """Cosine of radians, elementwise (:func:`_cos`)."""
    return _cos(x)


@numba.vectorize(["float64(float64)"], cache=True)
def tan(x):
    """Tangent of radians, elementwise (:func:`_tan`)."""
    return _tan(x)


@numba.vectorize(["float64(float64)"], cache=True)
def arctan(x):
    """Inverse tangent [rad], elementwise (:func:`_arctan`)."""
    return _arctan(x)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def arctan2(y, x):
    """The angle of (x, y) [rad], elementwise (:func:`_arctan2`)."""
    return _arctan2(y, x)


@numba.vectorize(["float64(float64)"], cache=True)
def arcsin(x):
    """Inverse sine [rad], elementwise (:func:`_arcsin`)."""
    return _arcsin(x)


@numba.vectorize(["float64(float64)"], cache=True)
def arccos(x):
    """Inverse cosine [rad], elementwise (:func:`_arccos`)."""
    return _arccos(x)


@numba.vectorize(["float64(float64)"], cache=True)
def tanh(x):
    """Hyperbolic tangent, elementwise (:func:`_tanh`)."""
    return _tanh(x)


@numba.vectorize(["float32(float32)"], cache=True)
def tanh_f32(x):
    """:func:`tanh32` elementwise on float32 arrays."""
    return tanh32(x)


def radians(deg):
    """Degrees to radians (one correctly rounded multiplication: the same everywhere)."""
    return np.multiply(deg, PI / 180.0)


def degrees(rad):
    """Radians to degrees (one correctly rounded multiplication)."""
    return np.multiply(rad, 180.0 / PI)


def hypot(a, b):
    """sqrt(a**2 + b**2) [same unit] (for the magnitudes of physics: no overflow guard needed)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.sqrt(a * a + b * b)


@numba.vectorize(["float64(float64, int64)"], cache=True)
def ipow(a, n):
    """a**n for an integer n >= 0 by repeated squaring (what numba compiles ``a ** n`` to, so compiled
    and numpy code agree; numpy's ``a ** n`` calls the C library's pow)."""
    r = 1.0
    while n > 0:
        if n & 1:
            r *= a
        n >>= 1
        a *= a
    return r
