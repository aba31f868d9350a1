"""The benchmark scenarios, as data: one TOML file each.

A scenario names its drive cycles (played back to back), its weather (TMY3 window or the
fixed conditions of a regulatory test), its initial state, occupancy, cabin setpoint,
clothing and metabolic rate, and its per-seed noise.  The six paper scenarios are the files
in ``openev/scenario_files/`` (:data:`SCENARIOS`); :func:`get` also takes the path of any
scenario file of the same format (:func:`from_file`, which names the field a bad file gets
wrong), so a new scenario needs no code.  The format::

    key = "mine"                         # the scenario's name in tables and run keys
    label = "My trip"                    # optional: a reader's name (default: the key)
    description = "..."                  # optional
    cycles = ["udds", "trip.csv"]        # bundled EPA cycles, or CSV files (time_s, speed_m_s[, grade]) at 1 Hz
    heading_deg = 90.0                   # optional: where the car's front faces; default: averaged over headings

    [weather]                            # either fixed conditions ...
    t_amb_C = 35.0
    i_sol_W_m2 = 850.0
    rh_pct = 40.0                        # the test's humidity; optional: p_kPa (default 101.325)
    # ... or a window of a TMY3 year: a bundled site, the path of any EPW or TMY3 CSV file, or a
    # file an installed package ships
    # site = "tampa" | "weather/my_city.epw" | "package:pvlib/data/723170TYA.CSV";  month = 7; ...

    [initial]                            # soc, t_batt_C, t_air_C, t_trim_C, co2_ppm, t_env_C (optional)
    [cabin]                              # n_occ, t_set_C, met, clo (the cabin's humidity is a state)
    [noise]                              # optional: the fields of Noise
    [family]                             # optional: what a seed draws (the fields of Family), e.g.
    # day_window_d = 15; start_hour = [7.0, 17.0]; n_cycles = [1, 3]; n_occ = [1, 3]; soc = [0.4, 0.95]

Relative paths are relative to the scenario file.  :meth:`Scenario.disturbances` and
:meth:`Scenario.initial_state` turn (scenario, seed) into the exact inputs of a run; every
random draw comes from a Generator seeded by (scenario key, seed), so a pair of controllers
compared on the same seed sees the same disturbances.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from . import data, draws
from . import elementary as em
from .params import BodyParams, VehicleParams
from .physics import body, exterior, psychro, roadload, solar
from .units import c_to_k
from .vocabulary import STATES


@dataclass(frozen=True)
class FixedWeather:
    """Constant ambient, humidity and solar load (e.g. the SC03 test: 35 degC, 40 % RH, 850 W/m^2)."""

    t_amb_K: float
    i_sol_W_m2: float
    rh_pct: float = 40.0
    p_Pa: float = 101325.0


@dataclass(frozen=True)
class TMYWeather:
    """A window of a TMY3 year, interpolated to 1 s (local standard time)."""

    site: str
    month: int
    day: int
    start_hour: float


@dataclass(frozen=True)
class Noise:
    """Per-seed disturbance noise (standard deviations).

    ``t_amb_offset_K``  constant ambient offset over the run (forecast-scale weather error)
    ``t_amb_ou_K``      Ornstein–Uhlenbeck ambient fluctuation, time constant ``tau_s``
    ``solar_rel``       OU multiplicative fluctuation of the irradiance (passing clouds)
    ``speed_rel``       constant scaling of the speed trace (driver variability)
    ``x0_cabin_K``      initial cabin-air and trim temperature offset
    ``x0_batt_K``       initial pack temperature offset
    """

    t_amb_offset_K: float = 0.5
    t_amb_ou_K: float = 0.3
    solar_rel: float = 0.05
    tau_s: float = 600.0
    speed_rel: float = 0.02
    x0_cabin_K: float = 0.5
    x0_batt_K: float = 0.3


TRIP_DRAWS = 200  # draws of a family's day and hour before its t_start_C band is declared unreachable


@dataclass(frozen=True)
class Family:
    """What a seed draws: a genuinely different trip of the same kind (uniform within each band).

    ``day_window_d``  TMY weather: the day within +-this many days of the scenario's date (same year)
    ``start_hour``    TMY weather: the trip's start hour (local standard time)
    ``t_start_C``     TMY weather: only days and hours whose ambient at the start lies in this band
                      (a cold morning, a hot afternoon); redrawn until one does
    ``t_amb_C``, ``i_sol_W_m2``, ``rh_pct``  fixed weather: the test's tolerance band (or the design
                      condition's) of each
    ``cycles``, ``n_cycles``  the trip: ``n_cycles`` cycles drawn from ``cycles`` (with replacement, in
                      the order drawn)
    ``traffic``       a scaling of the whole speed trace (traffic: a slower or faster run of the route)
    ``n_occ``         occupants (integers, both ends included)
    ``soc``           initial state of charge
    ``soak_K``        initial cabin (air, trim, envelope) soak: an offset added to the scenario's
    ``batt_K``        initial pack temperature offset

    The initial temperatures follow the drawn weather: a seed's trip starts with the scenario's
    soak relative to the ambient at its start (its cabin and pack are as far above or below the
    air as the scenario's), plus the drawn offsets.  ``None``: that field is the scenario's.
    """

    day_window_d: int | None = None
    start_hour: tuple[float, float] | None = None
    t_start_C: tuple[float, float] | None = None
    t_amb_C: tuple[float, float] | None = None
    i_sol_W_m2: tuple[float, float] | None = None
    rh_pct: tuple[float, float] | None = None
    cycles: tuple[str, ...] | None = None
    n_cycles: tuple[int, int] | None = None
    traffic: tuple[float, float] | None = None
    n_occ: tuple[int, int] | None = None
    soc: tuple[float, float] | None = None
    soak_K: tuple[float, float] | None = None
    batt_K: tuple[float, float] | None = None


@dataclass(frozen=True)
class Scenario:
    key: str
    label: str
    description: str
    cycles: tuple[str, ...]
    weather: FixedWeather | TMYWeather
    soc0: float
    t_batt0_K: float
    t_air0_K: float
    t_trim0_K: float
    co2_0_ppm: float
    n_occ: int
    t_set_K: float
    met: float
    clo: float
    noise: Noise = field(default_factory=Noise)
    heading_deg: float | None = None  # where the car's front faces (clockwise from north); None: averaged
    t_env0_K: float | None = None  # initial outer envelope; None: the interior's
    speed_scale: float = 1.0  # the trace's speeds times this (a family's traffic draw)
    family: Family | None = None  # what a seed draws (None: every seed drives this one trip)

    # ------------------------------------------------------------------ draws
    def rng(self, seed: int, stream: str = "disturbance") -> np.random.Generator:
        """The Generator of (scenario, seed, stream): stable across runs and machines."""
        digest = hashlib.sha256(f"{self.key}|{stream}".encode()).digest()
        return np.random.default_rng(np.random.SeedSequence([int.from_bytes(digest[:8], "little"), int(seed)]))

    def trip(self, seed: int) -> "Scenario":
        """The trip seed ``seed`` drives: the scenario itself without a :class:`Family`, else a concrete
        scenario (same key, no family) drawn from the stream ``"trip"`` of (scenario, seed)."""
        fam = self.family
        if fam is None:
            return self
        rng = self.rng(seed, "trip")
        band = lambda b: float(rng.uniform(b[0], b[1]))  # noqa: E731
        w, changes = self.weather, {}
        t_amb0_nom = _start_ambient_K(w)
        if isinstance(w, TMYWeather):
            nominal = w
            for _ in range(TRIP_DRAWS):
                day, hour = (nominal.month, nominal.day), nominal.start_hour
                if fam.day_window_d is not None:
                    doy = pd.Timestamp(2001, nominal.month, nominal.day).day_of_year + int(
                        rng.integers(-fam.day_window_d, fam.day_window_d + 1))
                    date = pd.Timestamp(2001, 1, 1) + pd.Timedelta(days=(doy - 1) % 365)
                    day = (date.month, date.day)
                if fam.start_hour is not None:
                    hour = band(fam.start_hour)
                w = TMYWeather(nominal.site, day[0], day[1], hour)
                if fam.t_start_C is None or fam.t_start_C[0] <= _start_ambient_K(w) - 273.15 <= fam.t_start_C[1]:
                    break
            else:
                raise ValueError(f"scenario {self.key!r}, seed {seed}: no day in {TRIP_DRAWS} draws of its family "
                                 f"starts within t_start_C = {fam.t_start_C} degC; widen the window or the band")
        else:
            w = FixedWeather(c_to_k(band(fam.t_amb_C)).item() if fam.t_amb_C else w.t_amb_K,
                             band(fam.i_sol_W_m2) if fam.i_sol_W_m2 else w.i_sol_W_m2,
                             band(fam.rh_pct) if fam.rh_pct else w.rh_pct, w.p_Pa)
        changes["weather"] = w
        if fam.n_cycles is not None:
            pool = fam.cycles or self.cycles
            n = int(rng.integers(fam.n_cycles[0], fam.n_cycles[1] + 1))
            changes["cycles"] = tuple(pool[i] for i in rng.integers(0, len(pool), n))
        if fam.traffic is not None:
            changes["speed_scale"] = band(fam.traffic)
        if fam.n_occ is not None:
            changes["n_occ"] = int(rng.integers(fam.n_occ[0], fam.n_occ[1] + 1))
        if fam.soc is not None:
            changes["soc0"] = band(fam.soc)
        # the soak follows the weather: as far from the trip's starting ambient as the scenario's
        shift = _start_ambient_K(w) - t_amb0_nom
        soak = shift + (band(fam.soak_K) if fam.soak_K else 0.0)
        changes["t_batt0_K"] = self.t_batt0_K + shift + (band(fam.batt_K) if fam.batt_K else 0.0)
        changes["t_air0_K"], changes["t_trim0_K"] = self.t_air0_K + soak, self.t_trim0_K + soak
        if self.t_env0_K is not None:
            changes["t_env0_K"] = self.t_env0_K + soak
        return dataclasses.replace(self, family=None, **changes)

    def speed_trace(self) -> pd.DataFrame:
        """The cycles back to back at 1 Hz (each later cycle drops its first idle sample)."""
        parts = []
        for k, name in enumerate(self.cycles):
            c = data.load_cycle(name)
            parts.append(c if k == 0 else c.iloc[1:])
        trace = pd.concat(parts, ignore_index=True)
        trace["time_s"] = np.arange(len(trace), dtype=float)
        return trace

    @property
    def duration_s(self) -> float:
        """The trip's length [s] (a family's: the scenario's own cycles; a seed's is ``trip(seed).duration_s``)."""
        return float(len(self.speed_trace()) - 1)

    def disturbances(self, seed: int, vehicle: VehicleParams | None = None,
                     body_params: BodyParams | None = None) -> pd.DataFrame:
        """1 Hz disturbance frame: ``time_s, speed_m_s, p_trac_W, t_amb_K, i_sol_W_m2, n_occ`` and the
        exterior the body sees: ``t_sky_K``, ``q_glaz_W`` (solar power the glazing transmits),
        ``q_body_W`` (irradiance times area on the sunlit opaque body), ``v_air_m_s`` (air speed over
        the body: wind and the vehicle's own speed), ``w_amb`` (the outside air's humidity ratio,
        from the weather file's dew point and pressure, or a fixed test's humidity) and ``p_amb_Pa``.

        The passing clouds of a seed scale the global irradiance and both solar sums alike; the
        sky temperature comes from the weather file's horizontal infrared radiation (a fixed-weather
        test cell: its walls at the cell's air temperature, the lamps overhead, no wind).
        """
        if self.family is not None:
            return self.trip(seed).disturbances(seed, vehicle, body_params)
        vehicle = vehicle or VehicleParams()
        rng = self.rng(seed)
        trace = self.speed_trace()
        n = len(trace)
        nz = self.noise
        scale = 1.0 + nz.speed_rel * float(np.clip(draws.normal(rng), -2.5, 2.5))
        v = trace["speed_m_s"].to_numpy() * (self.speed_scale * scale)
        p_trac = roadload.trace_traction_power(v, trace["grade"].to_numpy(), vehicle)
        ext = exterior_base(self.weather, n, self.heading_deg, body_params or BodyParams())
        t_amb, i_sol = ext["t_amb_K"], ext["i_sol_W_m2"]
        offset = nz.t_amb_offset_K * draws.normal(rng)
        t_amb = t_amb + offset + nz.t_amb_ou_K * _ou(rng, n, nz.tau_s)
        clouds = 1.0 + nz.solar_rel * _ou(rng, n, nz.tau_s / 2)
        i_sol = np.maximum(i_sol * clouds, 0.0)
        t_sky = t_amb if isinstance(self.weather, FixedWeather) else ext["t_sky_K"]
        w_amb, p_amb = ambient_humidity(self.weather, n)
        # a seed's warmer or colder air keeps the file's dew point, capped at saturation
        w_amb = np.minimum(w_amb, psychro.saturation_humidity_ratio(t_amb, p_amb)[0])
        v_seg, _ = roadload.segment_kinematics(v)
        return pd.DataFrame({"time_s": trace["time_s"].to_numpy(), "speed_m_s": v, "p_trac_W": p_trac,
                             "t_amb_K": t_amb, "i_sol_W_m2": i_sol, "n_occ": np.full(n, float(self.n_occ)),
                             "t_sky_K": t_sky, "q_glaz_W": np.maximum(ext["q_glaz_W"] * clouds, 0.0),
                             "q_body_W": np.maximum(ext["q_body_W"] * clouds, 0.0),
                             "v_air_m_s": em.hypot(v_seg, ext["wind_m_s"]), "w_amb": w_amb, "p_amb_Pa": p_amb})

    def initial_state(self, seed: int) -> np.ndarray:
        """Initial plant state ``x0`` (core = surface: a pack at rest is isothermal; the soaked cabin's
        air holds the outside air's water, capped at saturation at its own temperature)."""
        if self.family is not None:
            return self.trip(seed).initial_state(seed)
        rng = self.rng(seed, "initial")
        nz = self.noise
        dc, db = nz.x0_cabin_K * draws.normal(rng), nz.x0_batt_K * draws.normal(rng)
        t_env0 = self.t_trim0_K if self.t_env0_K is None else self.t_env0_K
        x0 = np.array([self.soc0, self.t_batt0_K + db, self.t_batt0_K + db, self.t_air0_K + dc,
                       self.t_trim0_K + dc, self.co2_0_ppm, t_env0 + dc, 0.0])
        w_amb, p_amb = ambient_humidity(self.weather, 1)
        x0[7] = min(float(w_amb[0]), float(psychro.saturation_humidity_ratio(x0[3], p_amb[0])[0]))
        assert len(x0) == len(STATES)
        return x0


HEADINGS_DEG = tuple(range(0, 360, 45))  # the headings a heading-averaged trip is averaged over
SOLAR_DT_S = 60.0  # sun position and transposition every minute, interpolated to the 1 s steps


@lru_cache(maxsize=64)
def exterior_base(weather, n: int, heading_deg, body_params: BodyParams) -> dict[str, np.ndarray]:
    """The seed-independent exterior of a trip of ``n`` samples: ambient, irradiance, sky, wind and the
    sun on glazing and body (pvlib: sun position, Perez transposition) for ``heading_deg`` or averaged
    over :data:`HEADINGS_DEG`."""
    headings = HEADINGS_DEG if heading_deg is None else (float(heading_deg),)
    t = np.arange(n, dtype=float)
    if isinstance(weather, FixedWeather):  # a test cell: lamps overhead, walls at the cell's temperature
        q_glaz, q_body = _lamp_gains_per_W_m2(headings, body_params)
        return {"t_amb_K": np.full(n, weather.t_amb_K), "i_sol_W_m2": np.full(n, weather.i_sol_W_m2),
                "t_sky_K": np.full(n, weather.t_amb_K), "wind_m_s": np.zeros(n),
                "q_glaz_W": np.full(n, q_glaz * weather.i_sol_W_m2), "q_body_W": np.full(n, q_body * weather.i_sol_W_m2)}
    w = data.weather_window(weather.site, weather.month, weather.day, weather.start_hour, float(n - 1))
    site = data.epw_site(weather.site)
    coarse = np.arange(0.0, n - 1 + SOLAR_DT_S, SOLAR_DT_S)
    stamp = pd.Timestamp(2001, weather.month, weather.day, tz=f"Etc/GMT{-int(site['tz_hours']):+d}")
    times = stamp + pd.to_timedelta(weather.start_hour * 3600.0 + coarse, unit="s")
    sun = exterior.solar_position(times, site["latitude"], site["longitude"], site["altitude_m"])
    pick = lambda col: np.interp(coarse, w["time_s"].to_numpy(), w[col].to_numpy())  # noqa: E731
    q_glaz, q_body = body.solar_gains_W(sun["zenith"], sun["azimuth"], pick("dni_W_m2"), pick("i_sol_W_m2"),
                                        pick("dhi_W_m2"), body_params, body_params.tau_glazing, headings,
                                        dni_extra_W_m2=solar.extraterrestrial_W_m2(solar.day_of_year(times)),
                                        airmass=solar.relative_airmass(sun["zenith"]))
    return {"t_amb_K": w["t_amb_K"].to_numpy(), "i_sol_W_m2": w["i_sol_W_m2"].to_numpy(),
            "t_sky_K": exterior.sky_temperature_K(w["ir_horiz_W_m2"].to_numpy()), "wind_m_s": w["wind_m_s"].to_numpy(),
            "q_glaz_W": np.interp(t, coarse, q_glaz), "q_body_W": np.interp(t, coarse, q_body)}


@lru_cache(maxsize=16)
def _lamp_gains_per_W_m2(headings, body_params: BodyParams) -> tuple[float, float]:
    """A test cell's sun per W/m2 of its lamps, straight overhead (no diffuse light): what the glazing
    transmits and what reaches the opaque body [W per W/m2].  Linear in the lamps' irradiance."""
    one = np.ones(1)
    q_glaz, q_body = body.solar_gains_W(0.0 * one, 180.0 * one, one, one, 0.0 * one, body_params,
                                        body_params.tau_glazing, headings)
    return float(q_glaz[0]), float(q_body[0])


@lru_cache(maxsize=64)
def ambient_humidity(weather, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The outside air's humidity ratio [kg/kg] and the barometric pressure [Pa] over ``n`` 1 s samples:
    a fixed test's relative humidity at its temperature, or the weather file's dew point and pressure."""
    if isinstance(weather, FixedWeather):
        p = np.full(n, weather.p_Pa)
        p_w = weather.rh_pct / 100.0 * psychro.saturation_pressure_Pa(weather.t_amb_K)
        return np.full(n, float(psychro.humidity_ratio(p_w, weather.p_Pa))), p
    w = data.weather_window(weather.site, weather.month, weather.day, weather.start_hour, float(max(n - 1, 1)))
    p = w["p_Pa"].to_numpy()[:n]
    return psychro.humidity_ratio(psychro.saturation_pressure_Pa(w["t_dew_K"].to_numpy()[:n]), p), p


def _start_ambient_K(weather) -> float:
    """The outside air's temperature [K] at a trip's start."""
    if isinstance(weather, FixedWeather):
        return float(weather.t_amb_K)
    return float(data.weather_window(weather.site, weather.month, weather.day, weather.start_hour, 1.0)["t_amb_K"].iloc[0])


def _ou(rng: np.random.Generator, n: int, tau_s: float) -> np.ndarray:
    """Unit-variance Ornstein–Uhlenbeck path at 1 s steps, started from its stationary law."""
    a = float(em.exp(-1.0 / tau_s))
    e = draws.normal(rng, n) * np.sqrt(1.0 - a * a)
    e[0] = draws.normal(rng)
    return draws.ar1(e, a)


class ScenarioFileError(ValueError):
    """A scenario file is malformed; the message names the file and the field."""


SCENARIO_DIR = Path(__file__).resolve().parent / "scenario_files"
PAPER_KEYS = ("A", "C", "D", "E", "REAL_hot", "REAL_cold")  # the paper's order

_TOP = {"key": str, "label": str, "description": str, "cycles": list, "heading_deg": (int, float), "weather": dict,
        "initial": dict, "cabin": dict, "noise": dict, "family": dict}
_INITIAL = {"soc": (0.0, 1.0), "t_batt_C": (-60.0, 90.0), "t_air_C": (-60.0, 90.0), "t_trim_C": (-60.0, 100.0),
            "co2_ppm": (300.0, 5000.0), "t_env_C": (-60.0, 110.0)}
_CABIN = {"n_occ": (0, 9), "t_set_C": (10.0, 35.0), "met": (0.8, 4.0), "clo": (0.0, 2.0)}
_FIXED = {"t_amb_C": (-60.0, 60.0), "i_sol_W_m2": (0.0, 1400.0), "rh_pct": (0.0, 100.0), "p_kPa": (50.0, 110.0)}
_TMY = {"site": None, "month": (1, 12), "day": (1, 31), "start_hour": (0.0, 24.0)}
# [family]: a band [lo, hi] per field within these limits (day_window_d: one integer; cycles: a list)
_FAMILY_BANDS = {"start_hour": (0.0, 23.99), "t_start_C": _FIXED["t_amb_C"], "t_amb_C": _FIXED["t_amb_C"],
                 "i_sol_W_m2": _FIXED["i_sol_W_m2"],
                 "rh_pct": _FIXED["rh_pct"], "n_cycles": (1, 20), "traffic": (0.5, 1.5), "n_occ": _CABIN["n_occ"],
                 "soc": (0.05, 1.0), "soak_K": (-30.0, 30.0), "batt_K": (-30.0, 30.0)}
_FAMILY_INTEGER = ("n_cycles", "n_occ")
_FAMILY_TMY, _FAMILY_FIXED = ("day_window_d", "start_hour", "t_start_C"), ("t_amb_C", "i_sol_W_m2", "rh_pct")


def _number(path: Path, name: str, value, bounds, integer: bool = False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        kind = "an integer" if integer else "a number"
        raise ScenarioFileError(f"{path}: field {name!r} must be {kind}, got {value!r}")
    lo, hi = bounds
    if not (lo <= value <= hi) or value != value:
        raise ScenarioFileError(f"{path}: field {name!r} = {value!r} is outside [{lo:g}, {hi:g}]")
    return value


def _table(path: Path, raw: dict, section: str, spec: dict, optional=()) -> dict:
    got = raw.get(section)
    if not isinstance(got, dict):
        raise ScenarioFileError(f"{path}: missing table [{section}]")
    unknown = sorted(set(got) - set(spec))
    if unknown:
        raise ScenarioFileError(f"{path}: unknown field {section}.{unknown[0]!r} (expected {sorted(spec)})")
    missing = [k for k in spec if k not in got and k not in optional]
    if missing:
        raise ScenarioFileError(f"{path}: missing field {section}.{missing[0]!r}")
    return got


def _resolve(path: Path, name: str) -> str:
    """A bundled name stays a name; anything that looks like a file is resolved against the scenario's folder."""
    if name.startswith("package:"):  # a file an installed package ships
        return name
    if "/" in name or "\\" in name or name.lower().endswith((".csv", ".epw")):
        p = (path.parent / name).resolve()
        if not p.is_file():
            raise ScenarioFileError(f"{path}: {name!r} is not a file ({p})")
        return str(p)
    return name


def _family(path: Path, raw: dict, tmy: bool) -> Family | None:
    """The optional ``[family]`` table (:class:`Family`), checked field by field."""
    got = raw.get("family")
    if got is None:
        return None
    names = [f.name for f in dataclasses.fields(Family)]
    unknown = sorted(set(got) - set(names))
    if unknown:
        raise ScenarioFileError(f"{path}: unknown field family.{unknown[0]!r} (expected {names})")
    wrong = [k for k in got if k in (_FAMILY_FIXED if tmy else _FAMILY_TMY)]
    if wrong:
        kind = "a TMY3 window" if tmy else "fixed weather"
        raise ScenarioFileError(f"{path}: field family.{wrong[0]!r} does not apply to {kind}")
    out = {}
    for k, v in got.items():
        if k == "day_window_d":
            out[k] = _number(path, f"family.{k}", v, (0, 60), integer=True)
        elif k == "cycles":
            if not isinstance(v, list) or not v or not all(isinstance(c, str) for c in v):
                raise ScenarioFileError(f"{path}: field 'family.cycles' must be a non-empty list of cycle names")
            pool = tuple(_resolve(path, c) for c in v)
            bad = [c for c in pool if "/" not in c and c.lower() not in data.CYCLES]
            if bad:
                raise ScenarioFileError(f"{path}: field 'family.cycles': unknown cycle {bad[0]!r} "
                                        f"(bundled: {list(data.CYCLES)}, or the path of a CSV file)")
            out[k] = pool
        else:
            if not isinstance(v, list) or len(v) != 2:
                raise ScenarioFileError(f"{path}: field 'family.{k}' must be a band [low, high], got {v!r}")
            lo, hi = (_number(path, f"family.{k}", e, _FAMILY_BANDS[k], integer=k in _FAMILY_INTEGER) for e in v)
            if lo > hi:
                raise ScenarioFileError(f"{path}: field 'family.{k}' = {v!r}: the low end exceeds the high end")
            out[k] = (lo, hi) if k in _FAMILY_INTEGER else (float(lo), float(hi))
    if "cycles" in out and "n_cycles" not in out:
        raise ScenarioFileError(f"{path}: field 'family.cycles' needs 'family.n_cycles' (how many a trip draws)")
    return Family(**out)


def from_file(path) -> Scenario:
    """Read a scenario file (format in the module docstring).

    Raises
    ------
    ScenarioFileError
        naming the file and the field: unknown or missing fields, wrong types, values outside
        their range, unknown cycles or sites, files that do not exist.
    """
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioFileError(f"scenario file {path} does not exist") from None
    except tomllib.TOMLDecodeError as e:
        raise ScenarioFileError(f"{path}: not valid TOML: {e}") from None
    unknown = sorted(set(raw) - set(_TOP))
    if unknown:
        raise ScenarioFileError(f"{path}: unknown field {unknown[0]!r} (expected {sorted(_TOP)})")
    for name in ("key", "cycles"):
        if name not in raw:
            raise ScenarioFileError(f"{path}: missing field {name!r}")
    for name, kind in _TOP.items():
        if name in raw and (not isinstance(raw[name], kind) or isinstance(raw[name], bool)):
            what = "number" if isinstance(kind, tuple) else kind.__name__
            raise ScenarioFileError(f"{path}: field {name!r} must be a {what}, got {raw[name]!r}")
    if not raw["cycles"] or not all(isinstance(c, str) for c in raw["cycles"]):
        raise ScenarioFileError(f"{path}: field 'cycles' must be a non-empty list of cycle names or CSV paths")
    cycles = tuple(_resolve(path, c) for c in raw["cycles"])
    bad = [c for c in cycles if "/" not in c and c.lower() not in data.CYCLES]
    if bad:
        raise ScenarioFileError(f"{path}: field 'cycles': unknown cycle {bad[0]!r} (bundled: {list(data.CYCLES)}, "
                                "or the path of a CSV file)")
    w = raw.get("weather")
    if not isinstance(w, dict):
        raise ScenarioFileError(f"{path}: missing table [weather]")
    if "site" in w:
        w = _table(path, raw, "weather", _TMY)
        site = w["site"]
        if not isinstance(site, str):
            raise ScenarioFileError(f"{path}: field 'weather.site' must be a site name or a weather file's path")
        site = _resolve(path, site)
        if "/" not in site and not site.startswith("package:") and site not in data.WEATHER_SITES:
            raise ScenarioFileError(f"{path}: field 'weather.site': unknown site {site!r} "
                                    f"(bundled: {sorted(data.WEATHER_SITES)}, or the path of an EPW or TMY3 CSV file)")
        weather = TMYWeather(site, _number(path, "weather.month", w["month"], _TMY["month"], integer=True),
                             _number(path, "weather.day", w["day"], _TMY["day"], integer=True),
                             float(_number(path, "weather.start_hour", w["start_hour"], _TMY["start_hour"])))
    else:
        w = _table(path, raw, "weather", _FIXED, optional=("p_kPa",))
        num = lambda k: float(_number(path, f"weather.{k}", w[k], _FIXED[k]))  # noqa: E731
        weather = FixedWeather(c_to_k(num("t_amb_C")).item(), num("i_sol_W_m2"), num("rh_pct"),
                               1e3 * num("p_kPa") if "p_kPa" in w else 101325.0)
    ini = _table(path, raw, "initial", _INITIAL, optional=("t_env_C",))
    if isinstance(raw.get("cabin"), dict) and "rh_pct" in raw["cabin"]:
        raise ScenarioFileError(f"{path}: field 'cabin.rh_pct' is gone: the cabin's humidity is a state of the plant "
                                "now; give the outside air's as 'weather.rh_pct' (fixed weather) or use a weather file")
    cab = _table(path, raw, "cabin", _CABIN)
    val = {f"initial.{k}": _number(path, f"initial.{k}", ini[k], b) for k, b in _INITIAL.items() if k in ini}
    val |= {f"cabin.{k}": _number(path, f"cabin.{k}", cab[k], b, integer=(k == "n_occ"))
            for k, b in _CABIN.items() if k in cab}
    noise = Noise()
    if "noise" in raw:
        names = [f.name for f in dataclasses.fields(Noise)]
        unknown = sorted(set(raw["noise"]) - set(names))
        if unknown:
            raise ScenarioFileError(f"{path}: unknown field noise.{unknown[0]!r} (expected {names})")
        bounds = {n: (1e-9, 1e7) if n == "tau_s" else (0.0, 100.0) for n in names}
        noise = Noise(**{k: float(_number(path, f"noise.{k}", v, bounds[k])) for k, v in raw["noise"].items()})
    heading = None
    if "heading_deg" in raw:
        heading = float(_number(path, "heading_deg", raw["heading_deg"], (0.0, 360.0)))
    key = raw["key"]
    if not key or any(ch.isspace() for ch in key):
        raise ScenarioFileError(f"{path}: field 'key' must be a non-empty name without spaces, got {key!r}")
    return Scenario(key, raw.get("label", key), raw.get("description", ""), cycles, weather,
                    soc0=float(val["initial.soc"]), t_batt0_K=c_to_k(float(val["initial.t_batt_C"])).item(),
                    t_air0_K=c_to_k(float(val["initial.t_air_C"])).item(),
                    t_trim0_K=c_to_k(float(val["initial.t_trim_C"])).item(), co2_0_ppm=float(val["initial.co2_ppm"]),
                    n_occ=int(val["cabin.n_occ"]), t_set_K=c_to_k(float(val["cabin.t_set_C"])).item(),
                    met=float(val["cabin.met"]), clo=float(val["cabin.clo"]),
                    noise=noise,
                    heading_deg=heading,
                    t_env0_K=c_to_k(float(val["initial.t_env_C"])).item() if "initial.t_env_C" in val else None,
                    family=_family(path, raw, isinstance(weather, TMYWeather)))


SCENARIOS: dict[str, Scenario] = {k: from_file(SCENARIO_DIR / f"{k}.toml") for k in PAPER_KEYS}
# the held-out families (issue 23): other TMY3 sites, a humid site, a single short cycle and a long
# trip; no design step of either controller sees them (scored once, with the frozen designs)
HELDOUT_DIR = SCENARIO_DIR / "heldout"
HELDOUT_FILES: tuple[str, ...] = tuple(str(f) for f in sorted(HELDOUT_DIR.glob("*.toml")))
HELDOUT: dict[str, Scenario] = {sc.key: sc for sc in map(from_file, HELDOUT_FILES)}


def is_file_spec(spec: str) -> bool:
    """Whether a scenario argument names a file rather than a bundled key."""
    return str(spec).endswith(".toml") or "/" in str(spec)


def get(spec: str) -> Scenario:
    """The scenario named ``spec``: a key of :data:`SCENARIOS` or :data:`HELDOUT`, or the path of a scenario file."""
    if isinstance(spec, Scenario):
        return spec
    if is_file_spec(spec):
        return from_file(spec)
    try:
        return SCENARIOS[spec] if spec in SCENARIOS else HELDOUT[spec]
    except KeyError:
        raise KeyError(f"unknown scenario {spec!r}; choose one of {list(SCENARIOS)}, a held-out family of "
                       f"{list(HELDOUT)}, or give the path of a scenario file (*.toml)") from None


def definition_digest(spec: str) -> str:
    """sha256 of a scenario's full definition (every field, weather and noise included) and of the
    content of every file it reads that is not a bundled, manifest-checked input (an EPW or cycle CSV
    given by path).

    Part of each run's cache key, so a scenario redefined under the same key, or a weather file
    edited in place, is rerun rather than served from the cache."""
    sc = get(spec)
    blob = json.dumps(asdict(sc), sort_keys=True, default=repr)
    files = [Path(c) for c in sc.cycles if "/" in c]
    if isinstance(sc.weather, TMYWeather) and ("/" in sc.weather.site or sc.weather.site.startswith("package:")):
        files.append(data.epw_path(sc.weather.site))
    for f in files:
        blob += "|" + hashlib.sha256(f.read_bytes()).hexdigest()
    return hashlib.sha256(blob.encode()).hexdigest()


def table() -> pd.DataFrame:
    """One row per scenario (for the paper's scenario table)."""
    rows = []
    for s in SCENARIOS.values():
        w = s.weather
        weather = (f"{w.t_amb_K - 273.15:.0f} degC, {w.i_sol_W_m2:.0f} W/m2" if isinstance(w, FixedWeather)
                   else f"TMY3 {w.site} {w.month:02d}-{w.day:02d} {w.start_hour:04.1f} h")
        rows.append({"key": s.key, "label": s.label, "cycles": "+".join(c.upper() for c in s.cycles),
                     "duration_s": s.duration_s, "weather": weather, "n_occ": s.n_occ,
                     "t_air0_C": s.t_air0_K - 273.15, "t_batt0_C": s.t_batt0_K - 273.15,
                     "t_set_C": s.t_set_K - 273.15, "clo": s.clo, "met": s.met})
    return pd.DataFrame(rows)
