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
(Python's ``decimal``): within 1 ulp for ``exp``, ``expm1``, ``log`` and ``cbrt``, 1.5 ulp for ``sin``
and ``cos``, 3 ulp for ``tan``, ``arctan``, ``arctan2``, ``arcsin``, ``arccos`` and ``tanh``.  ``power``
(``exp(y log x)``) has the relative error of its product, about ``|y log x| * 2**-53``.

The algorithms are the textbook ones (Muller, *Elementary Functions*, 3rd ed., Birkhaeuser 2016):
additive range reduction by a constant split into exactly representable parts (Cody and Waite),
table-driven reduction for ``exp`` and ``log`` (Tang), then Taylor polynomials of enough degree on
the reduced interval (their truncation error is below 1e-18 relative, far under rounding).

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
from numba.extending import intrinsic, overload

from . import jit  # noqa: F401  (places the compiled-code cache first)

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
_ATAN_ODD = tuple((-1) ** k / (2 * k + 1) for k in range(1, 15))  # arctan: u^(2k+1) terms, k = 1..14


def _quadratic_through(points) -> tuple[float, float, float]:
    """(a, b, c) of the parabola a + b m + c m**2 through three points, solved in exact rationals."""
    (x0, y0), (x1, y1), (x2, y2) = [(Fraction(x), Fraction(y)) for x, y in points]
    c = ((y2 - y0) / (x2 - x0) - (y1 - y0) / (x1 - x0)) / (x2 - x1)
    b = (y1 - y0) / (x1 - x0) - c * (x1 + x0)
    return float(y0 - b * x0 - c * x0 * x0), float(b), float(c)


# cbrt's first guess of m**(-1/3) on [1, 2): the parabola through exact values at 1, 1331/1000 and 125/64,
# and 2**(-r/3) for the exponent's remainder r
_ICBRT_G = _quadratic_through([(1, 1), (Fraction(1331, 1000), Fraction(10, 11)), (Fraction(125, 64), Fraction(4, 5))])
_ICBRT_2 = np.array([float(Decimal(2) ** (Decimal(-r) / 3)) for r in range(3)])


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


@numba.njit(cache=True, inline="always")
def _pow2(k):
    """2**k for an integer -1022 <= k <= 1023, exactly."""
    return _from_bits(np.int64(k + 1023) << np.int64(52))


@numba.njit(cache=True, inline="always")
def _scale(y, k):
    """y * 2**k (exact unless the result is subnormal, then rounded once), for y near 1."""
    if k > 1023:
        return y * _pow2(1023) * _pow2(k - 1023)
    if k < -1021:
        return y * _pow2(k + 54) * _pow2(-54)
    return y * _pow2(k)


# ------------------------------------------------------------------ exp, expm1, log, power
# Tang's table-driven method (Tang, ACM TOMS 15 (1989) 144-157 and 16 (1990) 378-400): with a table
# of 2**(j/64) (exp) or of ln(j/128) and 128/j (log), the polynomial on the reduced argument needs
# only degree 6 or 7.  The tables are correctly rounded values computed in decimal arithmetic at
# import, in two parts (hi + lo) where the sum must carry more than a double.
EXP_N = 64
_EXP_TAB = [Decimal(2) ** (Decimal(j) / EXP_N) for j in range(EXP_N)]
EXP_T_HI = np.array([float(t) for t in _EXP_TAB])
EXP_T_LO = np.array([float(t - Decimal(float(t))) for t in _EXP_TAB])
LN2_N_HI, _r = _split(_LN2 / EXP_N, 32)  # k * LN2_N_HI is exact for |k| < 2**21
LN2_N_LO = float(_r)
INV_LN2_N = float(EXP_N / _LN2)
LOG_N = 128
LOG_F_HI, LOG_F_LO, LOG_INV_F = np.zeros(183), np.zeros(183), np.zeros(183)
for _j in range(90, 183):  # j / 128 covers [sqrt(1/2), sqrt(2)] (j = 91 .. 181)
    _lf = (Decimal(_j) / LOG_N).ln()
    LOG_F_HI[_j] = float(_lf)
    LOG_F_LO[_j] = float(_lf - Decimal(float(_lf)))
    LOG_INV_F[_j] = float(Decimal(LOG_N) / _j)
del _r, _j, _lf


@numba.njit(cache=True, inline="always")
def _expm1_small(r):
    """exp(r) - 1 for |r| <= ln(2)/128: Taylor to degree 6 (truncation < 3e-20)."""
    c = _INV_FACT
    r2 = r * r  # Estrin's scheme: e^r - 1 = r + r^2 (c2 + c3 r + r^2 (c4 + c5 r + c6 r^2))
    return r + r2 * ((c[2] + r * c[3]) + r2 * ((c[4] + r * c[5]) + r2 * c[6]))


ROUND_SHIFT = 6755399441055744.0  # 1.5 * 2**52: y + SHIFT - SHIFT rounds y to the nearest integer (|y| < 2**51)


@numba.njit(cache=True, inline="always")
def _reduce_exp(x):
    """x = (64 k + j) ln(2)/64 + r with 0 <= j < 64 and |r| <= ln(2)/128 (+ an ulp): returns (k, j, r).
    The nearest integer to x 64/ln(2) by adding and subtracting 1.5 * 2**52, which also leaves it in
    the low bits of the sum (no conversion or rounding call)."""
    z = x * INV_LN2_N + ROUND_SHIFT
    kk = z - ROUND_SHIFT
    ki = _bits(z) - _bits(ROUND_SHIFT)
    r = (x - kk * LN2_N_HI) - kk * LN2_N_LO
    return int(ki >> np.int64(6)), int(ki & np.int64(EXP_N - 1)), r


@numba.njit(cache=True, inline="always")
def _exp(x):
    """e**x [1] of a float64, within 1 ulp, the same bits on every machine:
    2**k 2**(j/64) (1 + expm1(r)) (:func:`_reduce_exp`)."""
    if x != x:
        return x
    if x > EXP_MAX:
        return math.inf
    if x < EXP_MIN:
        return 0.0
    k, j, r = _reduce_exp(x)
    t = EXP_T_HI[j]
    return _scale(t + (EXP_T_LO[j] + t * _expm1_small(r)), k)


@numba.njit(cache=True)
def _expm1(x):
    """e**x - 1 [1], accurate near 0 as well (within 1 ulp): 2**k 2**(j/64) - 1 (exact for |x| < 0.69)
    plus 2**k 2**(j/64) expm1(r)."""
    if x != x:
        return x
    if abs(x) <= 0.005415212348111709:  # ln(2)/128: no reduction
        return _expm1_small(x)
    if x > EXP_MAX:
        return math.inf
    if x < -40.0:
        return -1.0
    k, j, r = _reduce_exp(x)
    s_hi = _scale(EXP_T_HI[j], k)
    s_lo = _scale(EXP_T_LO[j], k)
    return (s_hi - 1.0) + (s_lo + s_hi * _expm1_small(r))


SQRT2_MANTISSA = int(np.array([SQRT2]).view(np.int64)[0]) & 0x000FFFFFFFFFFFFF


@numba.njit(cache=True, inline="always")
def _log_normal(x):
    """:func:`_log` of a positive, normal, finite x, branch-free (a branch on the mantissa would be
    mispredicted half the time on varied data, and costs more than the rest together)."""
    b = _bits(x)
    mant = b & np.int64(0x000FFFFFFFFFFFFF)
    big = np.int64(mant > np.int64(SQRT2_MANTISSA))  # m > sqrt(2): halve it, one more in the exponent
    e = (b >> np.int64(52)) - np.int64(1023) + big
    m = _from_bits(mant | ((np.int64(0x3FF) - big) << np.int64(52)))
    j = np.int64(m * LOG_N + 0.5)
    f = m - np.float64(j) * (1.0 / LOG_N)  # exact (Sterbenz)
    u = f * LOG_INV_F[j]
    u2 = u * u  # Estrin's scheme (a shorter dependency chain than Horner's): ln(1 + u) = u - u^2 p(u)
    p = ((0.5 - u * (1.0 / 3.0)) + u2 * (0.25 - u * 0.2)) + (u2 * u2) * (1.0 / 6.0 - u * (1.0 / 7.0))
    q = u - u2 * p
    de = np.float64(e)
    return (de * LN2_HI + LOG_F_HI[j]) + (q + (de * LN2_LO + LOG_F_LO[j]))


@numba.njit(cache=True, inline="always")
def _log(x):
    """Natural logarithm [1] of a float64 (NaN below 0, -inf at 0), within 1 ulp.

    x = m 2**e with m in [sqrt(1/2), sqrt(2)); F = j/128 the nearest table point and u = (m - F)/F
    (m - F exact): ln x = e ln 2 + ln F + ln(1 + u), the last by Taylor to degree 7 (|u| <= 1/180)."""
    if x > 2.2250738585072014e-308 and x < math.inf:
        return _log_normal(x)
    if x != x or x < 0.0:
        return math.nan
    if x == 0.0:
        return -math.inf
    if x == math.inf:
        return x
    return _log_normal(x * 18014398509481984.0) - 54.0 * LN2_HI - 54.0 * LN2_LO  # subnormal: times 2**54


@numba.njit(cache=True)
def _power(x, y):
    """x**y for x > 0 (and 0**y = 0 for y > 0): exp(y log x), relative error ~ |y log x| 2**-53."""
    if x == 0.0 and y > 0.0:
        return 0.0
    return _exp(y * _log(x))


@numba.njit(cache=True)
def _cbrt(x):
    """Real cube root [1] (odd), within 1 ulp, without a division in the iteration.

    |x| = M 2**(3q) with M in [1, 8); a quadratic first guess of M**(-1/3) (within 0.3 %), two Newton
    steps of the inverse cube root ``y += y (1 - M y**3) / 3``, then c = M y**2 cut to 17 significant
    bits, so that c**3 and M - c**3 are exact, and (1 + d)**3 = M / c**3 = 1 + rho solved to third
    order, d = rho/3 - rho**2/9 + 5 rho**3/81."""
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
    r3 = e - 3 * q
    mm = m * _pow2(r3)  # [1, 8): a = mm 2**(3q)
    y = (_ICBRT_G[0] + m * (_ICBRT_G[1] + m * _ICBRT_G[2])) * _ICBRT_2[r3]
    y = y + y * (1.0 - mm * (y * y * y)) * (1.0 / 3.0)
    y = y + y * (1.0 - mm * (y * y * y)) * (1.0 / 3.0)
    c = _from_bits(_bits(mm * (y * y)) & np.int64(-68719476736))  # -2**36: clear the low 36 mantissa bits
    c3 = c * c * c
    rho = (mm - c3) / c3
    c = c + c * (rho * (1.0 / 3.0 - rho * (1.0 / 9.0 - rho * (5.0 / 81.0))))
    c = c * _pow2(q)
    return c if x > 0.0 else -c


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
    """sin x [1] (x in radians), within 1.5 ulp for |x| < 2**19 pi/2."""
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
    """cos x [1] (x in radians), within 1.5 ulp for |x| < 2**19 pi/2."""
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
    """tan x [1] (x in radians), within 3 ulp: the reduced sine over the reduced cosine."""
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
    """arctan x [rad] in (-pi/2, pi/2), within 3 ulp.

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
    """The angle of the point (x, y) [rad] in [-pi, pi], within 3 ulp (signed zeros as C's atan2)."""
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
    """arcsin x [rad] for |x| <= 1 (NaN outside), within 3 ulp: arctan2(x, sqrt((1 - x)(1 + x)))."""
    if not abs(x) <= 1.0:
        return math.nan
    return _arctan2(x, math.sqrt((1.0 - x) * (1.0 + x)))


@numba.njit(cache=True)
def _arccos(x):
    """arccos x [rad] in [0, pi] for |x| <= 1 (NaN outside), within 3 ulp."""
    if not abs(x) <= 1.0:
        return math.nan
    return _arctan2(math.sqrt((1.0 - x) * (1.0 + x)), x)


# ------------------------------------------------------------------ hyperbolic
@numba.njit(cache=True)
def _tanh(x):
    """tanh x [1], within 3 ulp: expm1(2|x|) / (expm1(2|x|) + 2), 1 beyond |x| = 22."""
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
    Within 8 float32 ulp of tanh (measured: 6.3), never beyond +-1."""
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
def _exp_ufunc(x):
    """e**x, elementwise (:func:`_exp`)."""
    return _exp(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _expm1_ufunc(x):
    """e**x - 1, elementwise (:func:`_expm1`)."""
    return _expm1(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _log_ufunc(x):
    """Natural logarithm, elementwise (:func:`_log`)."""
    return _log(x)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def _power_ufunc(x, y):
    """x**y for x >= 0, elementwise (:func:`_power`; integer powers are better written as products)."""
    return _power(x, y)


@numba.vectorize(["float64(float64)"], cache=True)
def _cbrt_ufunc(x):
    """Real cube root, elementwise (:func:`_cbrt`)."""
    return _cbrt(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _sin_ufunc(x):
    """Sine of radians, elementwise (:func:`_sin`)."""
    return _sin(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _cos_ufunc(x):
    """Cosine of radians, elementwise (:func:`_cos`)."""
    return _cos(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _tan_ufunc(x):
    """Tangent of radians, elementwise (:func:`_tan`)."""
    return _tan(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _arctan_ufunc(x):
    """Inverse tangent [rad], elementwise (:func:`_arctan`)."""
    return _arctan(x)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def _arctan2_ufunc(y, x):
    """The angle of (x, y) [rad], elementwise (:func:`_arctan2`)."""
    return _arctan2(y, x)


@numba.vectorize(["float64(float64)"], cache=True)
def _arcsin_ufunc(x):
    """Inverse sine [rad], elementwise (:func:`_arcsin`)."""
    return _arcsin(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _arccos_ufunc(x):
    """Inverse cosine [rad], elementwise (:func:`_arccos`)."""
    return _arccos(x)


@numba.vectorize(["float64(float64)"], cache=True)
def _tanh_ufunc(x):
    """Hyperbolic tangent, elementwise (:func:`_tanh`)."""
    return _tanh(x)


@numba.vectorize(["float32(float32)"], cache=True)
def _tanh_f32_ufunc(x):
    """:func:`tanh32` elementwise on float32 arrays."""
    return tanh32(x)




def _public(name, scalar, ufunc, nargs, doc):
    """The public function ``name``: the ufunc from Python (scalars and arrays), and in compiled code the
    scalar kernel inlined for scalar arguments (a ufunc called there is not inlined) or the ufunc."""
    if nargs == 1:
        def f(x):
            return ufunc(x)

        @overload(f)
        def _ov(x):
            if isinstance(x, (types.Number, types.Boolean)):
                return lambda x: scalar(x)
            return lambda x: ufunc(x)
    else:
        def f(x, y):
            return ufunc(x, y)

        @overload(f)
        def _ov(x, y):
            if isinstance(x, (types.Number, types.Boolean)) and isinstance(y, (types.Number, types.Boolean)):
                return lambda x, y: scalar(x, y)
            return lambda x, y: ufunc(x, y)
    f.__name__ = f.__qualname__ = name
    f.__doc__ = doc
    f.ufunc = ufunc
    return f


exp = _public("exp", _exp, _exp_ufunc, 1, """e**x, elementwise (:func:`_exp`).""")
expm1 = _public("expm1", _expm1, _expm1_ufunc, 1, """e**x - 1, elementwise (:func:`_expm1`).""")
log = _public("log", _log, _log_ufunc, 1, """Natural logarithm, elementwise (:func:`_log`).""")
power = _public("power", _power, _power_ufunc, 2, """x**y for x >= 0, elementwise (:func:`_power`; integer powers: products)""")
cbrt = _public("cbrt", _cbrt, _cbrt_ufunc, 1, """Real cube root, elementwise (:func:`_cbrt`).""")
sin = _public("sin", _sin, _sin_ufunc, 1, """Sine of radians, elementwise (:func:`_sin`).""")
cos = _public("cos", _cos, _cos_ufunc, 1, """Cosine of radians, elementwise (:func:`_cos`).""")
tan = _public("tan", _tan, _tan_ufunc, 1, """Tangent of radians, elementwise (:func:`_tan`).""")
arctan = _public("arctan", _arctan, _arctan_ufunc, 1, """Inverse tangent [rad], elementwise (:func:`_arctan`).""")
arctan2 = _public("arctan2", _arctan2, _arctan2_ufunc, 2, """The angle of (x, y) [rad], elementwise (:func:`_arctan2`).""")
arcsin = _public("arcsin", _arcsin, _arcsin_ufunc, 1, """Inverse sine [rad], elementwise (:func:`_arcsin`).""")
arccos = _public("arccos", _arccos, _arccos_ufunc, 1, """Inverse cosine [rad], elementwise (:func:`_arccos`).""")
tanh = _public("tanh", _tanh, _tanh_ufunc, 1, """Hyperbolic tangent, elementwise (:func:`_tanh`).""")
tanh_f32 = _public("tanh_f32", tanh32, _tanh_f32_ufunc, 1, """:func:`tanh32` elementwise on float32 arrays.""")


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


@numba.njit(cache=True, inline="always")
def _ipow(a, n):
    """a**n for an integer n >= 0 by repeated squaring (what numba compiles ``a ** n`` to, so compiled
    and numpy code agree; numpy's ``a ** n`` calls the C library's pow)."""
    r = 1.0
    while n > 0:
        if n & 1:
            r *= a
        n >>= 1
        a *= a
    return r


@numba.vectorize(["float64(float64, int64)"], cache=True)
def _ipow_ufunc(a, n):
    return _ipow(a, n)


ipow = _public("ipow", _ipow, _ipow_ufunc, 2, _ipow.__doc__)
