"""Building the independent FMU plant: FMI 2.0 co-simulation in C (``fmu/src/model.c``).

The FMU re-implements the coupled plant at higher fidelity and with its own integrator:
an 8-node cabin (the reference cabin's network and its per-surface exterior), an N-layer battery (the reference
battery's slab), the heat pump with the capacity split and approach-temperature
saturation and the evaporator's dehumidification, the Thevenin pack and the CO2 and water
balances, all advanced by classic fourth-order
Runge-Kutta (``n_substeps`` per communication step).  Only the equations are shared with
the Python plant, written again in C; the two are compared open loop
(:func:`openev.experiments.cases.fmu_cross_check`) and closed loop (notebook 12).

One variable table, :func:`variables`, defines the FMU's interface in the Python signal
vocabulary (states, commands and disturbances of :mod:`openev.vocabulary`, the flows an episode
records, and every parameter with its unit).  :func:`write_sources` generates from it the C
header of value references and ``modelDescription.xml``; the GUID is the sha256 of the
table.  :func:`build` compiles with gcc and zips with fixed timestamps, so every build has
the same bytes.  :class:`openev.fmu.plant.FMUPlant` has the ``reset``/``advance`` interface
of :class:`openev.plant.PythonPlant`, so :func:`openev.episode.run_episode` accepts either.

Units follow FMI's convention (``1`` for dimensionless, ``W/m2``, ``J/(kg.K)``), and every
unit of the model description carries its SI ``BaseUnit`` (:data:`BASE_UNITS`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

from .. import paths
from ..params import PlantParams
from ..units import R_GAS_J_MOL_K, SIGMA_W_M2K4
from ..validation import cabin_reference as rc
from ..vocabulary import DISTURBANCE_RANGE, DISTURBANCES, INPUTS, STATE_RANGE, STATES

MODEL_NAME = "openev_plant"
FMU_DIR = paths.ROOT / "fmu"
BUILD_DIR = paths.ROOT / "build" / "fmu"
FMU_PATH = BUILD_DIR / f"{MODEL_NAME}.fmu"
N_LAYERS = 8  # battery layers of the FMU (the converged reference needs ~8, notebook 03)


@dataclass(frozen=True)
class Var:
    """One variable of the FMU: name, causality (parameter | input | output), unit, start value,
    meaning and the admissible range the FMU enforces (``None``: unbounded)."""

    name: str
    causality: str  # parameter | input | output
    unit: str
    start: float | None
    description: str
    min: float | None = None
    max: float | None = None

    @property
    def variability(self) -> str:
        return "fixed" if self.causality == "parameter" else "continuous"


def _param_vars(p: PlantParams) -> list[Var]:
    """Every plant parameter the FMU uses, named ``<subsystem>.<field>`` as in the paper's table."""
    out = []
    used = {
        "vehicle": ["p_aux_W"],
        "battery": ["capacity_Ah", "n_series", "ocv_0_V", "ocv_slope_V", "r0_ref_ohm", "r0_ea_J_mol", "c_core_J_K",
                    "c_surf_J_K", "g_cs_W_K", "g_cs_pump_W_K", "ha_W_K", "i_max_A", "bms_loss_frac_max", "t_ref_K",
                    "i_chg_max_A", "t_chg_zero_K", "t_chg_full_K", "soc_chg_taper"],
        "heat_pump": ["p_comp_max_W", "p_heat_max_W", "cop_cool_ref", "cop_cool_slope_per_K", "cop_cool_min",
                      "cop_heat_ref", "cop_heat_t_half_K", "cop_heat_width_K", "t_cop_ref_K", "t_mode_switch_K",
                      "eta_cab", "eta_batt", "t_evap_min_K", "t_cond_max_K", "t_chiller_min_K", "t_coolant_max_K",
                      "m_blow_max_kg_s", "p_blow_max_W", "g_loop_max_W_K", "p_pump_max_W", "coil_bypass"],
        "cabin": ["volume_m3", "m_inf_kg_s", "cp_air_J_kgK", "rho_air_kg_m3", "q_occ_W"],
        "body": ["alpha_body", "emissivity", "h_natural_W_m2K43"],
        "air": ["co2_gen_m3_s", "co2_amb_ppm", "water_gen_kg_s"],
    }
    for sub, names in used.items():
        part = getattr(p, sub)
        for f in dataclasses.fields(part):
            if f.name in names:
                lo, hi = f.metadata["bounds"]
                out.append(Var(f"{sub}.{f.name}", "parameter", f.metadata["unit"], float(getattr(part, f.name)),
                               f.metadata["doc"], float(lo), float(hi)))
    return out


def _reference_vars(p: PlantParams) -> list[Var]:
    """The 8-node cabin's network and the battery slab (from ``PlantParams.reference``)."""
    r = p.reference
    ref = rc.build(r)
    v = [Var("ref.g_int_W_K", "parameter", "W/K", r.batt_g_int_W_K, "battery internal conduction, mean to surface"),
         Var("ref.m_mix_base_kg_s", "parameter", "kg/s", r.cab_m_mix_base_kg_s, "front/rear exchange, blower off"),
         Var("ref.m_mix_blow", "parameter", "1", r.cab_m_mix_blow, "front/rear exchange per kg/s of blower flow"),
         Var("ref.supply_front", "parameter", "1", r.cab_supply_front, "share of supply and fresh air to the front zone"),
         Var("ref.occ_front", "parameter", "1", r.cab_occ_front, "share of occupant heat in the front zone"),
         Var("ref.air_front_share", "parameter", "1", r.cab_air_front_share, "capacity share of the front air zone"),
         Var("ref.ua_direct_W_K", "parameter", "W/K", r.cab_ua_direct_W_K, "air to ambient not through a surface"),
         Var("ref.solar_air", "parameter", "1", ref.solar_air, "share of the transmitted sun into the air zones"),
         Var("ref.h_forced_W_m2K_per_m_s", "parameter", "W/(m2.K)/(m/s)", r.cab_h_forced_W_m2K_per_m_s,
             "forced outside convection per m/s of air speed over the body")]
    for i, n in enumerate(rc.NODES):
        v.append(Var(f"ref.c_{n}_J_K", "parameter", "J/K", float(ref.c_J_K[i]), f"heat capacity of node {n}"))
    for j, s in enumerate(rc.SURFACES):  # SURFACE_VARS per surface, contiguous (the C code strides over them)
        v += [Var(f"ref.g_front_{s}_W_K", "parameter", "W/K", float(ref.g_as_W_K[0, j]), f"front air to {s}"),
              Var(f"ref.g_rear_{s}_W_K", "parameter", "W/K", float(ref.g_as_W_K[1, j]), f"rear air to {s}"),
              Var(f"ref.a_ext_{s}_m2", "parameter", "m2", float(ref.a_ext_m2[j]), f"outside area of {s}"),
              Var(f"ref.a_sky_{s}_m2", "parameter", "m2", float(ref.a_sky_m2[j]), f"long-wave area of {s} seeing the sky"),
              Var(f"ref.a_gnd_{s}_m2", "parameter", "m2", float(ref.a_gnd_m2[j]),
                  f"long-wave area of {s} seeing ground and air"),
              Var(f"ref.solar_{s}", "parameter", "1", float(ref.solar_surf[j]), f"share of the transmitted sun on {s}"),
              Var(f"ref.body_sun_{s}", "parameter", "1", float(ref.body_sun[j]),
                  f"share of the sun the opaque body absorbs on {s}")]
    area = rc.view_weights()
    v.append(Var("ref.h_rad_W_K", "parameter", "W/K", r.cab_h_rad_W_K, "total long-wave exchange among surfaces"))
    for j, s in enumerate(rc.SURFACES):
        v.append(Var(f"ref.area_{s}", "parameter", "1", float(area[j]), f"radiative view weight of {s}"))
    return [dataclasses.replace(x, min=lo, max=hi) for x in v for lo, hi in [_reference_range(x, r)]]


# the ReferenceParams field behind each directly copied reference variable (its bounds are the range)
_REF_FIELDS = {"ref.g_int_W_K": "batt_g_int_W_K", "ref.m_mix_base_kg_s": "cab_m_mix_base_kg_s",
               "ref.m_mix_blow": "cab_m_mix_blow", "ref.supply_front": "cab_supply_front",
               "ref.occ_front": "cab_occ_front", "ref.air_front_share": "cab_air_front_share",
               "ref.ua_direct_W_K": "cab_ua_direct_W_K", "ref.solar_air": "cab_solar_air",
               "ref.h_rad_W_K": "cab_h_rad_W_K", "ref.h_forced_W_m2K_per_m_s": "cab_h_forced_W_m2K_per_m_s"}
SURFACE_VARS = 7  # reference variables per surface: g_front, g_rear, a_ext, a_sky, a_gnd, solar, body_sun


def _reference_range(v: Var, r) -> tuple[float, float | None]:
    """Admissible range of a reference variable: its parameter's bounds, else by kind (capacities
    positive, conductances non-negative, shares in [0, 1])."""
    if v.name in _REF_FIELDS:
        lo, hi = next(f.metadata["bounds"] for f in dataclasses.fields(r) if f.name == _REF_FIELDS[v.name])
        return float(lo), float(hi)
    return {"J/K": (1.0, None), "W/K": (0.0, None), "m2": (0.0, None), "1": (0.0, 1.0)}[v.unit]


FLOW_OUTPUTS = (("p_comp_W", "W"), ("p_blow_W", "W"), ("p_pump_W", "W"), ("p_hvac_W", "W"), ("p_unmet_W", "W"),
                ("p_brake_W", "W"), ("i_A", "A"), ("q_gen_W", "W"), ("q_cab_hvac_W", "W"), ("q_batt_hvac_W", "W"), ("cop", "1"),
                ("q_lat_W", "W"), ("m_cond_kg_s", "kg/s"))
UNITS = {"soc": "1", "co2_ppm": "ppm", "p_trac_W": "W", "i_sol_W_m2": "W/m2", "n_occ": "1", "q_glaz_W": "W",
         "q_body_W": "W", "v_air_m_s": "m/s", "w_cab": "1", "w_amb": "1", "p_amb_Pa": "Pa"}
# SI base-unit exponents (and factor) of every unit string the FMU uses (FMI 2.0 BaseUnit)
BASE_UNITS = {
    "1": {}, "K": {"K": 1}, "W": {"kg": 1, "m": 2, "s": -3}, "W/K": {"kg": 1, "m": 2, "s": -3, "K": -1},
    "J/K": {"kg": 1, "m": 2, "s": -2, "K": -1}, "J/(kg.K)": {"m": 2, "s": -2, "K": -1},
    "J/mol": {"kg": 1, "m": 2, "s": -2, "mol": -1}, "1/K": {"K": -1}, "kg/s": {"kg": 1, "s": -1},
    "kg/m3": {"kg": 1, "m": -3}, "m2": {"m": 2}, "m3": {"m": 3}, "m3/s": {"m": 3, "s": -1},
    "W/m2": {"kg": 1, "s": -3}, "V": {"kg": 1, "m": 2, "s": -3, "A": -1}, "A": {"A": 1},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2}, "A.h": {"A": 1, "s": 1, "factor": 3600.0},
    "ppm": {"factor": 1e-6}, "m/s": {"m": 1, "s": -1}, "Pa": {"kg": 1, "m": -1, "s": -2},
    "W/(m2.K)/(m/s)": {"kg": 1, "m": -1, "s": -2, "K": -1},
    "W/(m2.K^(4/3))": None,  # K^(-4/3): no integer SI exponents, so no BaseUnit (optional in FMI 2.0)
}


def _base_unit(unit: str) -> str:
    if unit not in BASE_UNITS:
        raise KeyError(f"unit {unit!r} has no entry in openev.fmu.build.BASE_UNITS")
    if BASE_UNITS[unit] is None:
        return ""
    attrs = " ".join(f'{k}="{v!r}"' if k == "factor" else f'{k}="{v}"' for k, v in BASE_UNITS[unit].items())
    return f"<BaseUnit {attrs}/>"


def variables(p: PlantParams | None = None) -> list[Var]:
    """The FMU's variable table, in value-reference order."""
    p = p or PlantParams()
    v = [Var("n_substeps", "parameter", "1", 2.0, "Runge-Kutta steps per communication step (at least; "
             "more when the step is longer than the stable internal step)", 1.0, 1000.0)]
    v += [Var(f"x0.{s}", "parameter", UNITS.get(s, "K"), None, f"initial {s}", *STATE_RANGE[s]) for s in STATES]
    v += _param_vars(p) + _reference_vars(p)
    v += [Var(u, "input", "1", 0.0, f"command {u}", 0.0, 1.0) for u in INPUTS]
    v += [Var(d, "input", UNITS.get(d, "K"), None, f"disturbance {d}", *DISTURBANCE_RANGE[d]) for d in DISTURBANCES]
    v += [Var(s, "output", UNITS.get(s, "K"), None, f"state {s} (the plant's vocabulary)", *STATE_RANGE[s])
          for s in STATES]
    v += [Var("t_air_front_K", "output", "K", None, "front air zone"),
          Var("t_air_rear_K", "output", "K", None, "rear air zone"),
          Var("t_core_max_K", "output", "K", None, "hottest battery layer")]
    v += [Var(n, "output", u, None, f"flow {n} during the coming step") for n, u in FLOW_OUTPUTS]
    return v


X0_DEFAULTS = {"soc": 0.8, "t_core_K": 298.15, "t_surf_K": 298.15, "t_air_K": 298.15, "t_trim_K": 298.15,
               "co2_ppm": 420.0, "t_env_K": 298.15, "w_cab": 0.008}
D_DEFAULTS = {"p_trac_W": 0.0, "t_amb_K": 298.15, "i_sol_W_m2": 0.0, "n_occ": 1.0, "t_sky_K": 298.15, "q_glaz_W": 0.0,
              "q_body_W": 0.0, "v_air_m_s": 0.0, "w_amb": 0.008, "p_amb_Pa": 101325.0}


def _start(v: Var) -> float:
    if v.start is not None:
        return v.start
    key = v.name.removeprefix("x0.")
    return X0_DEFAULTS.get(key, D_DEFAULTS.get(key, 0.0))


def guid(vars_: list[Var]) -> str:
    """The FMU's GUID: the sha256 of the variable table (names, causalities, units, start values) as a UUID."""
    h = hashlib.sha256("\n".join(f"{i}|{v.name}|{v.causality}|{v.unit}|{_start(v)!r}|{v.min!r}|{v.max!r}"
                                  for i, v in enumerate(vars_))
                       .encode()).hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def _c_name(name: str) -> str:
    return "VR_" + name.replace(".", "_").upper()


def header(vars_: list[Var]) -> str:
    """The generated C header ``model_vars.h``: value references, start values, constants."""
    lines = ["/* generated by openev.fmu.build.write_sources from openev.fmu.build.variables() -- do not edit */",
             "#ifndef OPENEV_VARS_H", "#define OPENEV_VARS_H", f"#define N_VARS {len(vars_)}",
             f"#define N_LAYERS {N_LAYERS}", f'#define MODEL_GUID "{guid(vars_)}"',
             f"#define R_GAS_J_MOL_K {R_GAS_J_MOL_K!r}  /* openev.units */",
             f"#define SIGMA_W_M2K4 {SIGMA_W_M2K4!r}  /* openev.units */",
             f"#define SURFACE_VARS {SURFACE_VARS}"]
    lines += [f"#define {_c_name(v.name)} {i}" for i, v in enumerate(vars_)]
    lines.append("static const double VAR_START[N_VARS] = {")
    lines += [f"    {_start(v)!r},  /* {v.name} */" for v in vars_]
    lines += ["};", "static const double VAR_MIN[N_VARS] = {"]
    lines += [f"    {'-HUGE_VAL' if v.min is None else repr(v.min)},  /* {v.name} */" for v in vars_]
    lines += ["};", "static const double VAR_MAX[N_VARS] = {"]
    lines += [f"    {'HUGE_VAL' if v.max is None else repr(v.max)},  /* {v.name} */" for v in vars_]
    lines += ["};", "/* 0 parameter (fixed after initialisation), 1 input, 2 output */",
              "static const int VAR_KIND[N_VARS] = {"]
    lines += [f"    {('parameter', 'input', 'output').index(v.causality)},  /* {v.name} */" for v in vars_]
    lines += ["};", "static const char *const VAR_NAME[N_VARS] = {"]
    lines += [f'    "{v.name}",' for v in vars_]
    lines += ["};"]
    lines += elementary_tables()
    lines += ["#endif", ""]
    return "\n".join(lines)


def elementary_tables() -> list[str]:
    """The tables and constants of :mod:`openev.elementary` as C (hexadecimal floats, exact), for
    the FMU's own deterministic ``det_exp``/``det_log``/``det_tanh``/``det_cbrt``."""
    from .. import elementary as em

    hx = float.hex
    out = ["/* openev.elementary: the same bits on every machine (model.c's det_* functions) */"]
    for name in ("LN2_HI", "LN2_LO", "LN2_N_HI", "LN2_N_LO", "INV_LN2_N", "SQRT2", "EXP_MAX", "EXP_MIN", "ROUND_SHIFT"):
        out.append(f"#define EM_{name} {hx(float(getattr(em, name)))}")
    out.append(f"#define EM_EXP_N {em.EXP_N}")
    out.append(f"#define EM_LOG_N {em.LOG_N}")
    out.append(f"#define EM_SQRT2_MANTISSA {em.SQRT2_MANTISSA}LL")
    for name in ("EXP_T_HI", "EXP_T_LO", "LOG_F_HI", "LOG_F_LO", "LOG_INV_F", "_ICBRT_2"):
        arr = getattr(em, name)
        out.append(f"static const double EM{'' if name.startswith('_') else '_'}{name}[{len(arr)}] = {{")
        out += [f"    {hx(float(v))}," for v in arr]
        out.append("};")
    out.append("static const double EM_ICBRT_G[3] = {" + ", ".join(hx(float(v)) for v in em._ICBRT_G) + "};")
    out.append("static const double EM_INV_FACT[7] = {" + ", ".join(hx(float(v)) for v in em._INV_FACT[:7]) + "};")
    return out


def model_description(vars_: list[Var]) -> str:
    """The generated FMI 2.0 ``modelDescription.xml`` (units with their SI base units)."""
    units = sorted({v.unit for v in vars_})
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_NAME}" guid="{guid(vars_)}"',
           '  description="OpenEV-ThermoSciML plant: 8-node cabin with its exterior, N-layer battery, '
           'heat pump with capacity split, CO2"',
           '  generationTool="openev.fmu" variableNamingConvention="structured" numberOfEventIndicators="0">',
           f'  <CoSimulation modelIdentifier="{MODEL_NAME}" canHandleVariableCommunicationStepSize="true"'
           ' canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>',
           "  <UnitDefinitions>"]
    out += [f'    <Unit name="{escape(u)}">{_base_unit(u)}</Unit>' for u in units]
    out += ["  </UnitDefinitions>", "  <DefaultExperiment startTime=\"0\" stepSize=\"1\"/>", "  <ModelVariables>"]
    for i, v in enumerate(vars_):
        attrs = f'name="{v.name}" valueReference="{i}" causality="{v.causality}" variability="{v.variability}"'
        if v.causality == "parameter":
            attrs += ' initial="exact"'
        start = f' start="{_start(v)!r}"' if v.causality in ("parameter", "input") else ""
        rng = (f' min="{v.min!r}"' if v.min is not None else "") + (f' max="{v.max!r}"' if v.max is not None else "")
        out.append(f'    <ScalarVariable {attrs} description="{escape(v.description, {chr(34): "&quot;"})}">'
                   f'<Real unit="{escape(v.unit)}"{rng}{start}/></ScalarVariable>')
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f'      <Unknown index="{i + 1}"/>' for i, v in enumerate(vars_) if v.causality == "output"]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f'      <Unknown index="{i + 1}"/>' for i, v in enumerate(vars_) if v.causality == "output"]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


# --------------------------------------------------------------------------- build
# -ffp-contract=off: no fused multiply-adds (a CPU with FMA would round differently); -fno-fast-math
# is gcc's default and stays it; the transcendental functions are model.c's own (det_*), not libm's
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", "-fno-ident",
          "-ffp-contract=off", "-ffile-prefix-map=/=/")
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
    """Hex sha256 of a file (the built FMU)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def validate(fmu: Path = FMU_PATH) -> list[str]:
    """Problems FMPy's validator finds (an empty list when the FMU is valid)."""
    from fmpy.validation import validate_fmu

    _require(fmu)
    return validate_fmu(str(fmu))


def _require(fmu: Path) -> None:
    if not Path(fmu).is_file():
        raise FileNotFoundError(f"{fmu} is missing: build it with `make fmu` (gcc and the FMI headers in fmu/)")


def main(argv=None) -> int:
    """``python -m openev.fmu build|validate``: build (optionally) and validate with FMPy; exit 1 on problems."""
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

