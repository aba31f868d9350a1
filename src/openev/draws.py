"""Random draws with the same bits on every machine.

A run's randomness comes from ``numpy.random.Generator`` streams seeded by (experiment, scenario,
seed).  Its integer and uniform draws are exact (bit arithmetic and one multiplication), but
``standard_normal`` samples the ziggurat's tail through the C library's ``log1p``, whose last bit
differs between CPUs and libm builds (measured: ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``
changes ``numpy.log1p`` on some of 2e6 arguments).  :func:`normal` therefore draws standard
normals by the Box-Muller transform of the Generator's uniform doubles, evaluated with
:mod:`openev.elementary`: the same stream gives the same bits everywhere.
"""

from __future__ import annotations

import numba
import numpy as np

from . import elementary as em


def normal(rng: np.random.Generator, size=None):
    """Standard normal draws (a float for ``size=None``, else an array of that shape).

    Box and Muller (1958): from uniform pairs ``(u1, u2)`` on (0, 1] x [0, 1),
    ``sqrt(-2 ln u1) cos(2 pi u2)`` and ``sqrt(-2 ln u1) sin(2 pi u2)`` are independent standard
    normals.  ``n`` draws consume ``2 ceil(n / 2)`` uniforms, in order.
    """
    n = 1 if size is None else int(np.prod(size, dtype=np.int64))
    pairs = rng.random((-(-n // 2), 2))
    r = np.sqrt(-2.0 * em.log(1.0 - pairs[:, 0]))
    a = (2.0 * em.PI) * pairs[:, 1]
    z = np.stack([r * em.cos(a), r * em.sin(a)], axis=1).reshape(-1)[:n]
    return float(z[0]) if size is None else z.reshape(size)


@numba.njit(cache=True)
def ar1(e, a):
    """The recursion ``y[0] = e[0]``, ``y[k] = a y[k-1] + e[k]`` (a first-order autoregressive filter)."""
    y = np.empty_like(e)
    acc = 0.0
    for k in range(len(e)):
        acc = a * acc + e[k]
        y[k] = acc
    return y
