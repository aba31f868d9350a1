"""The FMU plant stepped with FMPy, with the ``reset``/``advance`` interface of :class:`openev.plant.PythonPlant`."""

from __future__ import annotations

import shutil
import weakref
from pathlib import Path

import numpy as np

from .. import plant
from ..params import PlantParams
from ..vocabulary import DISTURBANCES, FLOW_COLUMNS, INPUTS, N_D, N_U, N_X, STATES
from .build import D_DEFAULTS, FLOW_OUTPUTS, FMU_PATH, MODEL_NAME, _require, _start, guid, variables


class FMUPlant:
    """The FMU with the ``reset``/``advance`` interface of :class:`openev.plant.PythonPlant`.

    Inputs and outputs go through preallocated ctypes arrays (no per-call allocation); the
    plant parameters are written into the FMU at every ``reset``.
    """

    name = "fmu"

    def __init__(self, params: PlantParams | None = None, fmu: Path = FMU_PATH, n_substeps: int = 2):
        import ctypes
        import tempfile

        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        _require(fmu)
        self.params = params or PlantParams()
        self.n_substeps = int(n_substeps)
        md = read_model_description(str(fmu))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        # the GUID hashes the variable table with the default parameters it was built with (the
        # parameters of this plant are written at every reset, so they may differ from those)
        if md.guid != guid(variables()):
            raise ValueError(f"{fmu} was built from another variable table or other default parameters "
                             f"(GUID {md.guid} vs {guid(variables())}): rebuild it with `make fmu`")
        self._dir = tempfile.mkdtemp(prefix="openev_fmu_")
        # the unpacked FMU is removed when the plant is closed or garbage-collected, or at exit
        self._cleanup = weakref.finalize(self, shutil.rmtree, self._dir, True)
        unzip = extract(str(fmu), unzipdir=self._dir)
        self._slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=MODEL_NAME, instanceName="plant")
        self._slave.instantiate()
        self._vr = vr
        arr = lambda ct, n: (ct * n)()  # noqa: E731
        self._in_u = arr(ctypes.c_uint, N_U)
        self._in_u[:] = [vr[u] for u in INPUTS]
        self._in_d = arr(ctypes.c_uint, N_D)
        self._in_d[:] = [vr[d] for d in DISTURBANCES]
        outs = list(STATES) + [n for n, _ in FLOW_OUTPUTS]
        self._n_out = len(outs)
        self._out_vr = arr(ctypes.c_uint, len(outs))
        self._out_vr[:] = [vr[o] for o in outs]
        self._val_u = arr(ctypes.c_double, N_U)
        self._val_d = arr(ctypes.c_double, N_D)
        self._val_out = arr(ctypes.c_double, len(outs))
        self._out = np.ctypeslib.as_array(self._val_out)
        self._t = 0.0
        self._ready = False

    def _check(self, status, what):
        if status != 0:
            raise RuntimeError(f"FMU {what} failed with status {status} at t = {self._t} s")

    def _param_values(self, x0) -> dict[str, float]:
        vals = {v.name: _start(v) for v in variables(self.params) if v.causality == "parameter"}
        vals["n_substeps"] = float(self.n_substeps)
        for s, v in zip(STATES, x0):
            vals[f"x0.{s}"] = float(v)
        return vals

    def reset(self, x0) -> np.ndarray:
        x0 = np.asarray(x0, dtype=float).reshape(N_X)
        plant.validate(x0, np.zeros(N_U), np.array([D_DEFAULTS[k] for k in DISTURBANCES]))
        s = self._slave
        if self._ready:
            self._check(s.reset(), "reset")
        vals = self._param_values(x0)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([self._vr[k] for k in vals], list(vals.values()))
        s.exitInitializationMode()
        self._ready, self._t = True, 0.0
        return self._read()[:N_X].copy()

    def _read(self) -> np.ndarray:
        self._check(self._slave.fmi2GetReal(self._slave.component, self._out_vr, self._n_out, self._val_out), "getReal")
        return self._out

    def advance(self, u, d_block) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Hold ``u`` over the rows of ``d_block`` (1 s each); states after each step, flows during it."""
        if not self._ready:
            raise RuntimeError("call reset(x0) before advance()")
        u = np.asarray(u, dtype=float).reshape(N_U)
        d_block = np.asarray(d_block, dtype=float).reshape(-1, N_D)
        plant.validate(self._out[:N_X], u, d_block)  # the state the FMU reported last
        s, comp = self._slave, self._slave.component
        self._val_u[:] = u.tolist()
        self._check(s.fmi2SetReal(comp, self._in_u, N_U, self._val_u), "setReal")
        n = len(d_block)
        xs = np.empty((n, N_X))
        flows = np.empty((n, len(FLOW_OUTPUTS)))
        for k in range(n):
            self._val_d[:] = d_block[k].tolist()
            self._check(s.fmi2SetReal(comp, self._in_d, N_D, self._val_d), "setReal")
            flows[k] = self._read()[N_X:]
            self._check(s.fmi2DoStep(comp, self._t, 1.0, 1), "doStep")
            self._t += 1.0
            xs[k] = self._read()[:N_X]
        names = [c for c, _ in FLOW_OUTPUTS]
        return xs, {c: flows[:, names.index(c)] for c in FLOW_COLUMNS}

    def close(self) -> None:
        """Free the FMU instance and remove its unpacked folder (idempotent)."""
        try:
            self._slave.terminate()
            self._slave.freeInstance()
        except Exception:  # noqa: BLE001 (already freed)
            pass
        self._cleanup()
