"""One source per equation, two ways to run it: numpy on arrays, numba on scalars.

The physics functions are written once, in numpy's array style, and marked with :func:`kernel`
(numba's ``register_jitable``): called from Python they are the plain functions, vectorised by
numpy over any batch shape; called from compiled code (the plant step of :mod:`openev.plant`,
the physics priors of :mod:`openev.models.physical`) numba compiles the same source for scalar
arguments.  The three numpy calls that have no scalar form in numba are written through the
helpers here, which are numpy's own functions from Python and plain scalar expressions when
compiled: :func:`where`, :func:`clip`, :func:`alltrue` and :func:`asfloat`.

Compiled code is cached on disk where :mod:`openev.jit` puts it.

Parameter dataclasses cannot enter compiled code; :func:`compiled_params` mirrors a
:class:`~openev.params.PlantParams` as a nested numpy record with the same attribute names (every
field and property, as floats), so ``p.battery.c_core_J_K`` reads the same in both worlds.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
from numba.core import types
from numba.extending import overload, register_jitable

from .. import jit  # noqa: F401  (first: it places the compiled-code cache before any kernel is cached)


def kernel(fn):
    """Mark a physics function as callable from compiled code too (numba compiles its source there)."""
    return register_jitable(fn)


def where(condition, a, b):
    """``numpy.where`` (``a if condition else b`` for scalars in compiled code)."""
    return np.where(condition, a, b)


def clip(x, lo, hi):
    """``numpy.clip`` (``min(max(x, lo), hi)`` for scalars in compiled code)."""
    return np.clip(x, lo, hi)


def asfloat(x):
    """``numpy.asarray(x, dtype=float)`` (``float(x)`` for scalars in compiled code)."""
    return np.asarray(x, dtype=float)


def alltrue(condition):
    """``numpy.all`` (the condition itself for a scalar in compiled code)."""
    return np.all(condition)


def _scalar(*ts) -> bool:
    return all(isinstance(t, (types.Number, types.Boolean)) for t in ts)


@overload(where)
def _where(condition, a, b):
    if _scalar(condition, a, b):
        return lambda condition, a, b: a if condition else b
    return lambda condition, a, b: np.where(condition, a, b)


@overload(clip)
def _clip(x, lo, hi):
    if _scalar(x, lo, hi):
        return lambda x, lo, hi: min(max(x, lo), hi)
    return lambda x, lo, hi: np.minimum(np.maximum(x, lo), hi)


@overload(alltrue)
def _alltrue(condition):
    if _scalar(condition):
        return lambda condition: bool(condition)
    return lambda condition: np.all(condition)


@overload(asfloat)
def _asfloat(x):
    if _scalar(x):
        return lambda x: float(x)
    return lambda x: np.asarray(x, dtype=np.float64)


def _derived(cls) -> dict:
    """Quantities the compiled code reads from a parameter record besides the class's fields and
    properties: the envelope's outside areas (:func:`openev.physics.body.envelope_areas`) and the
    windshield's long-wave views (:func:`openev.physics.cabin.window_views`)."""
    if cls.__name__ == "BodyParams":
        from . import body, cabin

        out = {n: (lambda bp, k=k: body.envelope_areas(bp)[k]) for k, n in enumerate(("a_ext_m2", "a_sky_m2", "a_gnd_m2"))}
        out |= {n: (lambda bp, k=k: cabin.window_views(bp)[k]) for k, n in enumerate(("windshield_sky", "windshield_gnd"))}
        return out
    return {}


def _attributes(cls) -> tuple[str, ...]:
    """A parameter class's fields, then its properties and derived quantities, by name."""
    props = sorted(n for n in dir(cls) if isinstance(getattr(cls, n), property))
    return tuple(f.name for f in dataclasses.fields(cls)) + tuple(props) + tuple(_derived(cls))


@lru_cache(maxsize=None)
def _record_dtype(cls) -> np.dtype:
    return np.dtype([(n, np.float64) for n in _attributes(cls)])


@lru_cache(maxsize=None)
def _plant_dtype(cls) -> np.dtype:
    return np.dtype([(f.name, _record_dtype(f.type if isinstance(f.type, type) else type(f.default_factory())))
                     for f in dataclasses.fields(cls)])


def compiled_params(p) -> np.ndarray:
    """``PlantParams`` as a numpy record (a length-1 structured array, read-only) whose nested fields
    carry every field and property of each parameter class as a float, under the same names:
    compiled code takes ``pv`` and reads ``pv[0].battery.c_core_J_K``.  One dtype per parameter
    class, so a perturbed parameter set reuses the compiled code.  Built once per parameter set
    (kept on the frozen instance: hashing it on every plant step would cost more than the step)."""
    pv = p.__dict__.get("_compiled_record")
    if pv is not None:
        return pv
    pv = np.zeros(1, dtype=_plant_dtype(type(p)))
    for f in dataclasses.fields(p):
        pv[0][f.name] = compiled_record(getattr(p, f.name))[0]
    pv.flags.writeable = False
    object.__setattr__(p, "_compiled_record", pv)
    return pv


def compiled_record(obj) -> np.ndarray:
    """One frozen parameter dataclass (a member of ``PlantParams``, or e.g. the MPC's cost weights) as
    a read-only numpy record of length 1 with its fields, properties and derived quantities as floats
    (:func:`compiled_params` is one of these per member); kept on the instance."""
    rec = obj.__dict__.get("_compiled_record")
    if rec is not None:
        return rec
    rec = np.zeros(1, dtype=_record_dtype(type(obj)))
    derived = _derived(type(obj))
    for n in _attributes(type(obj)):
        rec[0][n] = float(derived[n](obj) if n in derived else getattr(obj, n))
    rec.flags.writeable = False
    object.__setattr__(obj, "_compiled_record", rec)
    return rec
