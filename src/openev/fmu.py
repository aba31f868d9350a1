"""The independent FMU plant: FMI 2.0 co-simulation in C (``fmu/``), built, validated and
stepped with FMPy.

The FMU re-implements the coupled plant at higher fidelity and with its own integrator:
an 8-node cabin (the reference cabin's network), an N-layer battery (the reference
battery's slab), the heat pump with the capacity split and approach-temperature
saturation, the Thevenin pack and the CO2 balance, all advanced by classic fourth-order
Runge-Kutta (``n_substeps`` per communication step).  Only the equations are shared with
the Python plant, written again in C; the two are compared open loop
(:func:`cross_check`) and closed loop (notebook 12).

One variable table, :data:`VARIABLES`, defines the FMU's interface in the Python signal
vocabulary (states, commands and disturbances of :mod:`openev.plant`, the flows an episode
records, and every parameter with its unit).  :func:`write_sources` generates from it the C
header of value references and ``modelDescription.xml``; the GUID is the sha256 of the
table.  :func:`build` compiles with gcc and zips with fixed timestamps, so every build has
the same bytes.  :class:`FMUPlant` has the ``reset``/``advance`` interface of
:class:`openev.episode.PythonPlant`, so :func:`openev.episode.run_episode` accepts either.
"""

from __future__ import annotations

import dataclasses
import hashlib
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from . import paths, plant, reference_battery as rb, reference_cabin as rc
from .params import PlantParams

MODEL_NAME = "openev_plant"
FMU_DIR = paths.ROOT / "fmu"
BUILD_DIR = paths.ROOT / "build" / "fmu"
FMU_PATH = BUILD_DIR / f"{MODEL_NAME}.fmu"
N_LAYERS = 8  # battery layers of the FMU (the converged reference needs ~8, notebook 03)


@dataclass(frozen=True)
class Var:
    name: str
    causality: str  # parameter | input | output
    unit: str
    start: float | None
    description: str

    @property
    def variability(self) -> str:
        return "fixed" if self.causality == "parameter" else "continuous"


def _param_vars(p: PlantParams) -> list[Var]:
    """Every plant parameter the FMU uses, named ``<subsystem>.<field>`` as in the paper's table."""
    out = []
    used = {
        "vehicle": ["p_aux_W"],
        "battery": ["capacity_Ah", "n_series", "ocv_0_V", "ocv_slope_V", "r0_ref_ohm", "r0_ea_J_mol", "c_core_J_K",
                    "c_surf_J_K", "g_cs_W_K", "g_cs_pump_W_K", "ha_W_K", "i_max_A", "t_ref_K"],
        "heat_pump": ["p_comp_max_W", "p_heat_max_W", "cop_cool_ref", "cop_cool_slope_per_K", "cop_cool_min",
                      "cop_heat_ref", "cop_heat_t_half_K", "cop_heat_width_K", "t_cop_ref_K", "t_mode_switch_K",
                      "eta_cab", "eta_batt", "t_evap_min_K", "t_cond_max_K", "t_chiller_min_K", "t_coolant_max_K",
                      "m_blow_max_kg_s", "p_blow_max_W", "g_loop_max_W_K", "p_pump_max_W"],
        "cabin": ["volume_m3", "solar_aperture_m2", "m_inf_kg_s", "cp_air_J_kgK", "rho_air_kg_m3", "q_occ_W"],
        "air": ["co2_gen_m3_s", "co2_amb_ppm"],
    }
    for sub, names in used.items():
        part = getattr(p, sub)
        for f in dataclasses.fields(part):
            if f.name in names:
                out.append(Var(f"{sub}.{f.name}", "parameter", f.metadata["unit"], float(getattr(part, f.name)),
                               f.metadata["doc"]))
    return out


def _reference_vars() -> list[Var]:
    """The 8-node cabin's network and the battery slab (the reference modules' constants)."""
    ref = rc.build()
    v = [Var("ref.g_int_W_K", "parameter", "W/K", rb.G_INT_W_K, "battery internal conduction, mean to surface"),
         Var("ref.m_mix_base_kg_s", "parameter", "kg/s", rc.M_MIX_BASE_KG_S, "front/rear exchange, blower off"),
         Var("ref.m_mix_blow", "parameter", "1", rc.M_MIX_BLOW, "front/rear exchange per kg/s of blower flow"),
         Var("ref.supply_front", "parameter", "1", rc.SUPPLY_FRONT, "share of supply and fresh air to the front zone"),
         Var("ref.occ_front", "parameter", "1", rc.OCC_FRONT, "share of occupant heat in the front zone"),
         Var("ref.ua_direct_W_K", "parameter", "W/K", rc.UA_DIRECT_W_K, "air to ambient not through a surface"),
         Var("ref.solar_air", "parameter", "1", ref.solar_air, "share of the solar gain into the air zones")]
    for i, n in enumerate(rc.NODES):
        v.append(Var(f"ref.c_{n}_J_K", "parameter", "J/K", float(ref.c_J_K[i]), f"heat capacity of node {n}"))
    for j, s in enumerate(rc.SURFACES):
        v += [Var(f"ref.g_front_{s}_W_K", "parameter", "W/K", float(ref.g_as_W_K[0, j]), f"front air to {s}"),
              Var(f"ref.g_rear_{s}_W_K", "parameter", "W/K", float(ref.g_as_W_K[1, j]), f"rear air to {s}"),
              Var(f"ref.g_out_{s}_W_K", "parameter", "W/K", float(ref.g_out_W_K[j]), f"{s} to ambient"),
              Var(f"ref.solar_{s}", "parameter", "1", float(ref.solar_surf[j]), f"share of the solar gain on {s}")]
    area = rc.SURF_H_SHARE / rc.SURF_H_SHARE.sum()
    v.append(Var("ref.h_rad_W_K", "parameter", "W/K", rc.H_RAD_W_K, "total long-wave exchange among surfaces"))
    for j, s in enumerate(rc.SURFACES):
        v.append(Var(f"ref.area_{s}", "parameter", "1", float(area[j]), f"radiative view weight of {s}"))
    return v


FLOW_OUTPUTS = (("p_comp_W", "W"), ("p_blow_W", "W"), ("p_pump_W", "W"), ("p_hvac_W", "W"), ("p_unmet_W", "W"),
                ("i_A", "A"), ("q_gen_W", "W"), ("q_cab_hvac_W", "W"), ("q_batt_hvac_W", "W"), ("cop", "1"))
UNITS = {"soc": "1", "co2_ppm": "ppm", "p_trac_W": "W", "i_sol_W_m2": "W/m2", "n_occ": "1"}


def variables(p: PlantParams | None = None) -> list[Var]:
    """The FMU's variable table, in value-reference order."""
    p = p or PlantParams()
    v = [Var("n_substeps", "parameter", "1", 2.0, "Runge-Kutta steps per communication step")]
    v += [Var(f"x0.{s}", "parameter", UNITS.get(s, "K"), None, f"initial {s}") for s in plant.STATES]
    v += _param_vars(p) + _reference_vars()
    v += [Var(u, "input", "1", 0.0, f"command {u}") for u in plant.INPUTS]
    v += [Var(d, "input", UNITS.get(d, "K"), None, f"disturbance {d}") for d in plant.DISTURBANCES]
    v += [Var(s, "output", UNITS.get(s, "K"), None, f"state {s} (two-node vocabulary)") for s in plant.STATES]
    v += [Var("t_air_front_K", "output", "K", None, "front air zone"),
          Var("t_air_rear_K", "output", "K", None, "rear air zone"),
          Var("t_core_max_K", "output", "K", None, "hottest battery layer")]
    v += [Var(n, "output", u, None, f"flow {n} during the coming step") for n, u in FLOW_OUTPUTS]
    return v


X0_DEFAULTS = {"soc": 0.8, "t_core_K": 298.15, "t_surf_K": 298.15, "t_air_K": 298.15, "t_trim_K": 298.15,
               "co2_ppm": 420.0}
D_DEFAULTS = {"p_trac_W": 0.0, "t_amb_K": 298.15, "i_sol_W_m2": 0.0, "n_occ": 1.0}


def _start(v: Var) -> float:
    if v.start is not None:
        return v.start
    key = v.name.removeprefix("x0.")
    return X0_DEFAULTS.get(key, D_DEFAULTS.get(key, 0.0))


def guid(vars_: list[Var]) -> str:
    h = hashlib.sha256("\n".join(f"{i}|{v.name}|{v.causality}|{v.unit}|{_start(v)!r}" for i, v in enumerate(vars_))
                       .encode()).hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def _c_name(name: str) -> str:
    return "VR_" + name.replace(".", "_").upper()


def header(vars_: list[Var]) -> str:
    lines = ["/* generated by openev.fmu.write_sources from openev.fmu.VARIABLES -- do not edit */",
             "#ifndef OPENEV_VARS_H", "#define OPENEV_VARS_H", f"#define N_VARS {len(vars_)}",
             f"#define N_LAYERS {N_LAYERS}", f'#define MODEL_GUID "{guid(vars_)}"']
    lines += [f"#define {_c_name(v.name)} {i}" for i, v in enumerate(vars_)]
    lines.append("static const double VAR_START[N_VARS] = {")
    lines += [f"    {_start(v)!r},  /* {v.name} */" for v in vars_]
    lines += ["};", "#endif", ""]
    return "\n".join(lines)


def model_description(vars_: list[Var]) -> str:
    units = sorted({v.unit for v in vars_})
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_NAME}" guid="{guid(vars_)}"',
           '  description="OpenEV-ThermoSciML plant: 8-node cabin, N-layer battery, heat pump with capacity split, CO2"',
           '  generationTool="openev.fmu" variableNamingConvention="structured" numberOfEventIndicators="0">',
           f'  <CoSimulation modelIdentifier="{MODEL_NAME}" canHandleVariableCommunicationStepSize="true"'
           ' canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>',
           "  <UnitDefinitions>"]
    out += [f'    <Unit name="{escape(u)}"/>' for u in units]
    out += ["  </UnitDefinitions>", "  <DefaultExperiment startTime=\"0\" stepSize=\"1\"/>", "  <ModelVariables>"]
    for i, v in enumerate(vars_):
        attrs = f'name="{v.name}" valueReference="{i}" causality="{v.causality}" variability="{v.variability}"'
        if v.causality == "parameter":
            attrs += ' initial="exact"'
        start = f' start="{_start(v)!r}"' if v.causality in ("parameter", "input") else ""
        out.append(f'    <ScalarVariable {attrs} description="{escape(v.description, {chr(34): "&quot;"})}">'
                   f'<Real unit="{escape(v.unit)}"{start}/></ScalarVariable>')
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f'      <Unknown index="{i + 1}"/>' for i, v in enumerate(vars_) if v.causality == "output"]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f'      <Unknown index="{i + 1}"/>' for i, v in enumerate(vars_) if v.causality == "output"]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


# --------------------------------------------------------------------------- build
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", "-fno-ident",
          "-ffile-prefix-map=/=/")
_EPOCH = (1980, 1, 1, 0, 0, 0)


def write_sources(out: Path = BUILD_DIR, p: PlantParams | None = None) -> tuple[Path, Path]:
    """Generate ``model_vars.h`` and ``modelDescription.xml`` from :func:`variables`."""
    vars_ = variables(p)
    out.mkdir(parents=True, exist_ok=True)
    h, md = out / "model_vars.h", out / "modelDescription.xml"
    h.write_text(header(vars_))
    md.write_text(model_description(vars_))
    return h, md


def build(out: Path = BUILD_DIR, cc: str = "gcc", verbose: bool = True) -> Path:
    """Compile ``fmu/src/model.c`` and zip the FMU reproducibly; returns its path."""
    import shutil

    if shutil.which(cc) is None:
        raise RuntimeError(f"C compiler {cc!r} not found: the FMU is built from source (install gcc)")
    h, md = write_sources(out)
    so = out / "binaries" / "linux64" / f"{MODEL_NAME}.so"
    so.parent.mkdir(parents=True, exist_ok=True)
    src = FMU_DIR / "src" / "model.c"
    cmd = [cc, *CFLAGS, f"-I{FMU_DIR / 'include'}", f"-I{out}", str(src), "-o", str(so), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"building the FMU failed:\n{' '.join(cmd)}\n{res.stderr}")
    fmu = out / f"{MODEL_NAME}.fmu"
    members = {"modelDescription.xml": md.read_bytes(), f"binaries/linux64/{MODEL_NAME}.so": so.read_bytes(),
               "sources/model.c": src.read_bytes(), "sources/model_vars.h": h.read_bytes()}
    for f in sorted((FMU_DIR / "include").glob("*.h")):
        members[f"sources/{f.name}"] = f.read_bytes()
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w") as zf:
        for name in sorted(members):
            info = zipfile.ZipInfo(name, date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, members[name])
    tmp.replace(fmu)
    if verbose:
        print(f"built {fmu.relative_to(paths.ROOT)} ({fmu.stat().st_size} bytes, sha256 {sha256(fmu)[:16]}...)")
    return fmu


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def validate(fmu: Path = FMU_PATH) -> list[str]:
    """Problems FMPy's validator finds (an empty list when the FMU is valid)."""
    from fmpy.validation import validate_fmu

    _require(fmu)
    return validate_fmu(str(fmu))


def _require(fmu: Path) -> None:
    if not Path(fmu).is_file():
        raise FileNotFoundError(f"{fmu} is missing: build it with `make fmu` (gcc and the FMI headers in fmu/)")


# --------------------------------------------------------------------------- adapter
class FMUPlant:
    """The FMU with the ``reset``/``advance`` interface of :class:`openev.episode.PythonPlant`.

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
        expected = guid(variables(self.params))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        names = [v.name for v in variables(self.params)]
        if [v.name for v in md.modelVariables] != names:
            raise ValueError(f"{fmu} was built from another variable table: rebuild it with `make fmu`")
        self._dir = tempfile.mkdtemp(prefix="openev_fmu_")
        unzip = extract(str(fmu), unzipdir=self._dir)
        self._slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=MODEL_NAME, instanceName="plant")
        self._slave.instantiate()
        self._vr = vr
        self._md_guid = md.guid
        self._expected_guid = expected
        arr = lambda ct, n: (ct * n)()  # noqa: E731
        self._c = ctypes
        self._in_u = arr(ctypes.c_uint, plant.N_U)
        self._in_u[:] = [vr[u] for u in plant.INPUTS]
        self._in_d = arr(ctypes.c_uint, plant.N_D)
        self._in_d[:] = [vr[d] for d in plant.DISTURBANCES]
        outs = list(plant.STATES) + [n for n, _ in FLOW_OUTPUTS]
        self._n_out = len(outs)
        self._out_vr = arr(ctypes.c_uint, len(outs))
        self._out_vr[:] = [vr[o] for o in outs]
        self._val_u = arr(ctypes.c_double, plant.N_U)
        self._val_d = arr(ctypes.c_double, plant.N_D)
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
        for s, v in zip(plant.STATES, x0):
            vals[f"x0.{s}"] = float(v)
        return vals

    def reset(self, x0) -> np.ndarray:
        x0 = np.asarray(x0, dtype=float).reshape(plant.N_X)
        plant.validate(x0, np.zeros(plant.N_U), np.array([0.0, 293.15, 0.0, 1.0]))
        s = self._slave
        if self._ready:
            self._check(s.reset(), "reset")
        vals = self._param_values(x0)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([self._vr[k] for k in vals], list(vals.values()))
        s.exitInitializationMode()
        self._ready, self._t = True, 0.0
        return self._read()[:plant.N_X].copy()

    def _read(self) -> np.ndarray:
        self._check(self._slave.fmi2GetReal(self._slave.component, self._out_vr, self._n_out, self._val_out), "getReal")
        return self._out

    def advance(self, u, d_block) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Hold ``u`` over the rows of ``d_block`` (1 s each); states after each step, flows during it."""
        from .episode import FLOW_COLUMNS

        if not self._ready:
            raise RuntimeError("call reset(x0) before advance()")
        u = np.asarray(u, dtype=float).reshape(plant.N_U)
        d_block = np.asarray(d_block, dtype=float).reshape(-1, plant.N_D)
        plant.validate(self._out[:plant.N_X], u, d_block)  # the state the FMU reported last
        s, comp = self._slave, self._slave.component
        self._val_u[:] = u.tolist()
        self._check(s.fmi2SetReal(comp, self._in_u, plant.N_U, self._val_u), "setReal")
        n = len(d_block)
        xs = np.empty((n, plant.N_X))
        flows = np.empty((n, len(FLOW_OUTPUTS)))
        for k in range(n):
            self._val_d[:] = d_block[k].tolist()
            self._check(s.fmi2SetReal(comp, self._in_d, plant.N_D, self._val_d), "setReal")
            flows[k] = self._read()[plant.N_X:]
            self._check(s.fmi2DoStep(comp, self._t, 1.0, 1), "doStep")
            self._t += 1.0
            xs[k] = self._read()[:plant.N_X]
        names = [c for c, _ in FLOW_OUTPUTS]
        return xs, {c: flows[:, names.index(c)] for c in FLOW_COLUMNS}

    def close(self) -> None:
        import shutil

        try:
            self._slave.terminate()
            self._slave.freeInstance()
        except Exception:  # noqa: BLE001 (already freed)
            pass
        shutil.rmtree(self._dir, ignore_errors=True)


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="build and validate the FMU plant")
    ap.add_argument("command", choices=["build", "validate"])
    args = ap.parse_args(argv)
    if args.command == "build":
        build()
    problems = validate()
    for pr in problems:
        print("fmpy validate:", pr)
    print("fmpy validate: no problems" if not problems else f"fmpy validate: {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())


# --------------------------------------------------------------------------- cross-check
CROSS_U = (0.8, 0.9, 0.6, 0.3, 0.3)  # a pull-down with the pack conditioned


def cross_check(p: PlantParams | None = None, scenario_key: str = "A", seed: int = 0) -> "pd.DataFrame":
    """Open loop, same commands and disturbances: FMU vs the Python references.

    Cabin: the FMU's mean air against :func:`openev.reference_cabin.simulate_8node` (the same
    8-node network, stepped exactly; HVAC from the plant's closures).  Battery: the FMU's
    8-layer pack temperature against the Python plant's two-state pack (G03 holds the two
    within 0.01 K of the converged layered reference).
    """
    import pandas as pd

    from . import episode, scenarios

    p = p or PlantParams()
    sc = scenarios.get(scenario_key)
    u = np.asarray(CROSS_U, dtype=float)
    py_frame, _ = episode.run_episode(sc, episode.ConstantController(u), seed, params=p)
    f = FMUPlant(p)
    try:
        fmu_frame, _ = episode.run_episode(sc, episode.ConstantController(u), seed, params=p, plant_model=f)
    finally:
        f.close()
    d = py_frame[list(plant.DISTURBANCES)].to_numpy()[:-1]
    x0 = sc.initial_state(seed)
    ref = rc.simulate_8node(np.tile(u, (len(d), 1)), d, x0[3], x0[4], p)
    rows = []
    for check, a, b in (("cabin air vs 8-node reference", fmu_frame["t_air_K"].to_numpy(), rc.mean_air(ref)),
                        ("pack temperature vs two-state plant", fmu_frame["t_batt_K"].to_numpy(),
                         py_frame["t_batt_K"].to_numpy()),
                        ("CO2 vs plant", fmu_frame["co2_ppm"].to_numpy(), py_frame["co2_ppm"].to_numpy()),
                        ("cabin air vs two-node plant", fmu_frame["t_air_K"].to_numpy(), py_frame["t_air_K"].to_numpy())):
        e = a - b
        rows.append({"check": check, "unit": "ppm" if check.startswith("CO2") else "K",
                     "rmse": float(np.sqrt(np.mean(e ** 2))), "max_abs": float(np.abs(e).max())})
    return pd.DataFrame(rows)
