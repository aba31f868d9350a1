"""The production-like rule-based baseline (no preview), rule by rule.

R1  Mode: cooling at and above the plant's switch ambient (15 degC), heating below (the HVAC
    ECU's valve logic; the controller only commands magnitudes).
R2  Cabin: a PI thermostat on the cabin-air error to the setpoint (cooling: T - T_set,
    heating: T_set - T) gives a demand d_cab in [0, 1] (gain 0.25 /K, integral time 300 s,
    anti-windup by clamping).
R3  Blower: staged on the demand, u_blow = 0.25 + 0.75 d_cab (full blower in pull-down).
R4  Battery: hysteresis on the pack temperature.  Cooling on above 35 degC, off below
    32 degC; heating on below 5 degC, off above 10 degC.  Pump 1.0 while conditioning, 0.3
    otherwise (circulation keeps the cell gradient down).
R5  Shared capacity, fixed priority: the battery share is 0.3 when the pack asks for
    conditioning and 0.7 (battery first) above the 38 degC guard; 0 otherwise.  The
    compressor runs at max(d_cab, 0.6 while the pack is conditioned).
R6  Fresh air: a fixed minimum of 20 %, raised to 70 % by a CO2 trigger above 1100 ppm until
    CO2 falls below 900 ppm.
R8  Comfort target (``comfort_target``; off in the production default): instead of the driver's
    set-point, R2 tracks the comfort-equivalent set-point of an automatic climate control, the
    cabin-air temperature at which PMV is zero (:func:`openev.physics.comfort.neutral_air_K`) for the
    occupants' activity and clothing, the air speed of the current blower and the cabin humidity
    sensor's RH, with the mean radiant temperature estimated from the sun-load sensor and the
    ambient, ``t_rad = t_air + rad_sun_K_per_kW q_glaz + rad_amb (t_amb - t_air)`` (the coefficients
    calibrated on development trips, :func:`calibrate_radiant`), offset by ``target_offset_K``.
R7  Defog: the windshield humidity sensor's fog margin (:func:`openev.plant.fog_margin_K`) below
    3 K switches to full outside air with the blower at least 0.6 and, in cooling, the compressor
    at least 0.3 (A/C dehumidification), until the margin is back above 5 K.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numba
import numpy as np

from .. import plant
from ..physics import comfort, heatpump
from ..physics.battery import mean_temperature as battery_mean
from ..physics.kernel import compiled_params
from ..units import ZERO_C_K, c_to_k
from ..vocabulary import CONTROL_DT_S, DISTURBANCES, Observation

_Q_GLAZ = DISTURBANCES.index("q_glaz_W")

# R8's radiant estimate as calibrated (calibrate_radiant) on the production default's development
# trips (the six families, seeds 100-104): it takes the RMS of t_rad - t_air from 12.9 K to 3.3 K;
# an integration test recomputes it
RAD_SUN_K_PER_KW = 21.1
RAD_AMB = 0.537


@dataclass
class RuleBasedConfig:
    """Gains, thresholds and floors of rules R1-R6 (module docstring)."""

    kp_per_K: float = 0.25
    ti_s: float = 300.0
    blow_min: float = 0.25
    batt_cool_on_K: float = c_to_k(35.0).item()
    batt_cool_off_K: float = c_to_k(32.0).item()
    batt_heat_on_K: float = c_to_k(5.0).item()
    batt_heat_off_K: float = c_to_k(10.0).item()
    pump_idle: float = 0.3
    share_batt: float = 0.3
    share_batt_first: float = 0.7
    comp_batt: float = 0.6
    fresh_min: float = 0.2
    fresh_co2: float = 0.7
    co2_on_ppm: float = 1100.0
    co2_off_ppm: float = 900.0
    fog_on_K: float = 3.0
    fog_off_K: float = 5.0
    fresh_fog: float = 1.0
    blow_fog: float = 0.6
    comp_fog: float = 0.3
    comfort_target: bool = False  # R8: a PMV-neutral target instead of the driver's set-point
    rad_sun_K_per_kW: float = 0.0  # R8's radiant estimate: K of mean radiant excess per kW the glazing transmits
    rad_amb: float = 0.0  # ... and the share of the ambient-to-air difference the surfaces take
    target_offset_K: float = 0.0  # R8's target minus the PMV-neutral air temperature


# the controller's memory between decisions, in the order of the compiled state vector
STATE_FIELDS = ("integral", "batt_on", "co2_on", "fog_on")
CONFIG_FIELDS = tuple(f.name for f in dataclasses.fields(RuleBasedConfig))
_CONFIG_DTYPE = np.dtype([(n, np.float64) for n in CONFIG_FIELDS])


def config_record(c: RuleBasedConfig) -> np.ndarray:
    """The settings as a numpy record (length 1) for the compiled rules (:func:`decide`)."""
    rec = np.zeros(1, dtype=_CONFIG_DTYPE)
    for n in CONFIG_FIELDS:
        rec[0][n] = float(getattr(c, n))
    return rec


@numba.njit(cache=True)
def decide(state, c, x, t_batt, d, u_prev, t_set_K, met, clo, p, u):
    """Rules R1-R8 (the module docstring) at one control instant: the commands into ``u[5]``, the
    controller's memory ``state`` (:data:`STATE_FIELDS`) updated.  ``c`` is :func:`config_record`'s
    record, ``x`` the state, ``t_batt`` the pack temperature sensor, ``d`` the disturbances measured
    now, ``u_prev`` the last commands, ``p`` the parameter record the controller is told
    (:func:`openev.physics.kernel.compiled_params`).  Compiled: one implementation for
    :meth:`RuleBased.act` and a whole trip at once (:func:`trip`)."""
    t_cab, co2, t_amb = x[3], x[5], d[1]
    cooling = heatpump.is_cooling(t_amb, p.heat_pump)
    if c.comfort_target > 0.5:  # R8: the PMV-neutral target under the radiant estimate
        v = p.comfort.air_speed_min_m_s + p.comfort.air_speed_blow_m_s * u_prev[1]
        rh = plant.cabin_relative_humidity_pct(x[3], x[7], d[9])
        t_set = ZERO_C_K + comfort.neutral_air_scalar(c.rad_sun_K_per_kW * d[_Q_GLAZ] / 1e3, c.rad_amb,
                                                      t_amb - ZERO_C_K, v, rh, met, clo) + c.target_offset_K
    else:
        t_set = t_set_K
    err = (t_cab - t_set) if cooling else (t_set - t_cab)
    # R2: PI with clamping anti-windup
    raw = c.kp_per_K * (err + state[0] / c.ti_s)
    if 0.0 < raw < 1.0 or (raw >= 1.0 and err < 0) or (raw <= 0.0 and err > 0):
        state[0] += err * CONTROL_DT_S
    d_cab = min(max(c.kp_per_K * (err + state[0] / c.ti_s), 0.0), 1.0)
    # R4: battery hysteresis
    if cooling:
        if t_batt > c.batt_cool_on_K:
            state[1] = 1.0
        elif t_batt < c.batt_cool_off_K:
            state[1] = 0.0
    else:
        if t_batt < c.batt_heat_on_K:
            state[1] = 1.0
        elif t_batt > c.batt_heat_off_K:
            state[1] = 0.0
    # R5: fixed priority for the shared capacity
    if state[1] > 0.5:
        first = cooling and t_batt >= p.guards.t_batt_guard_K
        s_batt = c.share_batt_first if first else c.share_batt
        u_comp = max(d_cab, c.comp_batt)
        u_pump = 1.0
    else:
        s_batt, u_comp, u_pump = 0.0, d_cab, c.pump_idle
    # R6: fresh air with a CO2 trigger
    if co2 > c.co2_on_ppm:
        state[2] = 1.0
    elif co2 < c.co2_off_ppm:
        state[2] = 0.0
    f_fresh = c.fresh_co2 if state[2] > 0.5 else c.fresh_min
    u_blow = c.blow_min + (1.0 - c.blow_min) * d_cab  # R3
    # R7: defog on the windshield sensor, with hysteresis
    margin = plant.fog_margin(x, u_prev, d, p)
    if margin < c.fog_on_K:
        state[3] = 1.0
    elif margin > c.fog_off_K:
        state[3] = 0.0
    if state[3] > 0.5:
        f_fresh, u_blow = max(f_fresh, c.fresh_fog), max(u_blow, c.blow_fog)
        if cooling:
            u_comp = max(u_comp, c.comp_fog)
    u[0], u[1], u[2], u[3], u[4] = u_comp, u_blow, u_pump, f_fresh, s_batt


class RuleBased:
    """The production-like baseline (rules R1-R8 of the module docstring, compiled in :func:`decide`)."""

    name = "rule_based"

    def __init__(self, config: RuleBasedConfig | None = None):
        self.cfg = config or RuleBasedConfig()
        self.reset()

    def reset(self, scenario=None, seed=None):
        self.state = np.zeros(len(STATE_FIELDS))
        self._rec = config_record(self.cfg)

    @property
    def integral(self) -> float:
        """R2's integral of the cabin error [K s]."""
        return float(self.state[0])

    @property
    def batt_on(self) -> bool:
        """R4: the pack is being conditioned."""
        return bool(self.state[1] > 0.5)

    def target_K(self, obs: Observation) -> float:
        """R8's cabin-air target [K]: PMV-neutral under the radiant estimate, plus ``target_offset_K``."""
        c, p, s = self.cfg, obs.params, obs.scenario
        v = p.comfort.air_speed_min_m_s + p.comfort.air_speed_blow_m_s * float(obs.u_prev[1])
        rh = float(plant.relative_humidity_pct(obs.x, obs.d))
        q_glaz_kW = float(obs.d[_Q_GLAZ]) / 1e3
        return comfort.neutral_air_K(c.rad_sun_K_per_kW * q_glaz_kW, c.rad_amb, obs.t_amb_K, v, rh, s.met,
                                     s.clo) + c.target_offset_K

    def act(self, obs: Observation, forecast=None) -> np.ndarray:
        u = np.empty(5)
        s = obs.scenario
        decide(self.state, self._rec[0], np.asarray(obs.x, dtype=float), float(obs.t_batt_K),
               np.asarray(obs.d, dtype=float), np.asarray(obs.u_prev, dtype=float), float(s.t_set_K), float(s.met),
               float(s.clo), compiled_params(obs.params)[0], u)
        return u


TRIP_OK, TRIP_BAD_COMMAND, TRIP_OUTSIDE, TRIP_NON_FINITE = 0, 1, 2, 3  # what :func:`trip` returns


@numba.njit(cache=True)
def _inside(a, lo, hi):
    for j in range(a.shape[0]):
        if not (a[j] >= lo[j] and a[j] <= hi[j]):
            return False
    return True


@numba.njit(cache=True)
def trip(state, c, x0, d_all, t_set_K, met, clo, pc, pp, dt, x_lo, x_hi, d_lo, d_hi, xs, us, flows):
    """A whole episode of the rule-based controller on the Python plant in one compiled loop: what
    :class:`openev.episode.EpisodeLoop` does with :meth:`RuleBased.act` and
    :class:`openev.plant.PythonPlant`, the same operations in the same order (a test holds the two
    equal bit for bit).  Every control step: the pack sensor from the plant's parameters ``pp``,
    :func:`decide` on the controller's ``pc``, the admissible-box check of the state, the commands and
    the instant's disturbances, then ``plant._step_row`` through the step.  Fills the states ``xs``,
    commands ``us`` and flows ``flows``; returns ``(code, second)``: :data:`TRIP_OK`, or what failed
    where (the caller raises the plant's own error for it)."""
    n = d_all.shape[0] - 1
    k_ctrl = int(CONTROL_DT_S)
    x = x0.copy()
    xs[0] = x
    u = np.zeros(us.shape[1])
    u_prev = np.zeros(us.shape[1])
    lo_u, hi_u = np.zeros(us.shape[1]), np.ones(us.shape[1])
    b = pp.battery
    for k0 in range(0, n, k_ctrl):
        t_batt = battery_mean(x[1], x[2], b)
        decide(state, c, x, t_batt, d_all[k0], u_prev, t_set_K, met, clo, pc, u)
        us[k0] = u
        for j in range(u.shape[0]):
            if not (u[j] >= 0.0 and u[j] <= 1.0):
                return TRIP_BAD_COMMAND, k0
        if not (_inside(x, x_lo, x_hi) and _inside(d_all[k0], d_lo, d_hi) and _inside(u, lo_u, hi_u)):
            return TRIP_OUTSIDE, k0
        k1 = min(k0 + k_ctrl, n)
        for k in range(k0, k1):
            plant._step_row(x, u, d_all[k], pp, dt, xs[k + 1], flows[k])
            for j in range(x.shape[0]):
                x[j] = xs[k + 1, j]
            us[k] = u
        for k in range(k0, k1):
            for j in range(x.shape[0]):
                if not np.isfinite(xs[k + 1, j]):
                    return TRIP_NON_FINITE, k0
        u_prev[:] = u
    return TRIP_OK, n


def calibrate_radiant(frames, p=None) -> tuple[float, float]:
    """R8's radiant coefficients ``(rad_sun_K_per_kW, rad_amb)``: the least-squares fit of the
    occupant's mean radiant excess over the air, ``t_rad - t_air`` (:func:`openev.physics.comfort.
    cabin_comfort_inputs` of the cabin state), on the transmitted sun ``q_glaz`` [kW] and the
    ambient-to-air difference, over every 1 s sample of the episode ``frames`` given (development
    trips: what a climate-control team calibrates in a climatic wind tunnel)."""
    from ..params import PlantParams

    p = p or PlantParams()
    a, y = [], []
    for f in frames:
        t_rad, _ = comfort.cabin_comfort_inputs(f["t_trim_K"].to_numpy(), f["t_env_K"].to_numpy(), 0.0, p.comfort)
        t_air = f["t_air_K"].to_numpy()
        a.append(np.column_stack([f["q_glaz_W"].to_numpy() / 1e3, f["t_amb_K"].to_numpy() - t_air]))
        y.append(t_rad - t_air)
    coef, *_ = np.linalg.lstsq(np.concatenate(a), np.concatenate(y), rcond=None)
    return float(coef[0]), float(coef[1])
