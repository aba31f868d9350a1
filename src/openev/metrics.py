"""KPIs of an episode: pure functions of its per-step (1 s) frame.

=================  =====  ===========================================================
name               unit   definition
=================  =====  ===========================================================
``energy_kWh``     kWh    HVAC electrical energy: compressor (+PTC) + blower + pump
``comfort_rmse``   --     RMS of PMV over the trip, PMV clipped to the scale [-3, 3]
``co2_max_ppm``    ppm    peak cabin CO2
``grad_mean_K``    K      time-mean core-to-surface cell gradient |T_core - T_surf|
``health_pct``     %      Wells–Riley/Rudnick–Milton infection probability of one
                          susceptible occupant over the trip (relative ranking)
``aging_h``        h      integral of the Arrhenius aging severity, in equivalent hours
                          at 25 degC and zero current (relative SOH-stress proxy)
``e_trac_kWh``     kWh    battery-side traction energy the drive cycle asks for (regeneration
                          negative)
``distance_km``    km     distance driven
``wh_per_km``      Wh/km  energy out of the pack per km: traction (less what the pack cannot
                          deliver, plus regeneration it refuses), 12 V loads and HVAC
``violation_s``    s      time outside a hard limit of :class:`~openev.params.GuardParams`:
                          pack above its maximum (always) or below its minimum, CO2 above
                          its maximum (always), cabin outside [min, max], a fogged
                          windshield; the low-pack and cabin limits count only after the
                          ``pulldown_s`` allowance (a soaked car cannot be inside them at
                          once), fog only after the ``demist_s`` a demisting test allows
``fog_s``          s      time the windshield is fogged (fog margin below 0), from the start
``fog_margin_min_K`` K    smallest fog margin (windshield above the cabin air's dew point)
                          after the demisting allowance
=================  =====  ===========================================================

The first five are the paper's gain metrics; a gain is the percentage by which a
controller improves on the rule-based controller (lower is better for every KPI).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .params import PlantParams
from .physics import air, comfort
from .units import J_PER_KWH, S_PER_H

GAIN_METRICS = ("energy_kWh", "comfort_rmse", "co2_max_ppm", "grad_mean_K", "health_pct")
ALL_METRICS = GAIN_METRICS + ("aging_h", "violation_s", "e_trac_kWh", "distance_km", "wh_per_km", "fog_s",
                              "fog_margin_min_K")
LABELS = {"energy_kWh": "Energy", "comfort_rmse": "Comfort RMSE", "co2_max_ppm": "CO$_2$ max",
          "grad_mean_K": "Battery gradient", "health_pct": "Health proxy", "aging_h": "Aging proxy"}


def _dt(frame: pd.DataFrame) -> np.ndarray:
    t = frame["time_s"].to_numpy()
    return np.diff(t, append=t[-1] + (t[-1] - t[-2] if len(t) > 1 else 1.0))


def energy_kWh(frame: pd.DataFrame) -> float:
    """HVAC electrical energy of the trip [kWh]: compressor (+ PTC), blower and pump."""
    return float(np.sum(frame["p_hvac_W"].to_numpy() * _dt(frame)) / J_PER_KWH)


def e_trac_kWh(frame: pd.DataFrame) -> float:
    """Battery-side traction energy of the trip [kWh] (regeneration counts negative)."""
    return float(np.sum(frame["p_trac_W"].to_numpy() * _dt(frame)) / J_PER_KWH)


def distance_km(frame: pd.DataFrame) -> float:
    """Distance driven [km] (the speed samples times their intervals)."""
    return float(np.sum(frame["speed_m_s"].to_numpy() * _dt(frame)) / 1e3)


def wh_per_km(frame: pd.DataFrame, p: PlantParams) -> float:
    """Energy out of the pack per km [Wh/km]: traction as delivered, the 12 V loads and the HVAC."""
    p_load = (frame["p_trac_W"].to_numpy() + p.vehicle.p_aux_W + frame["p_hvac_W"].to_numpy()
              - frame["p_unmet_W"].to_numpy() + frame["p_brake_W"].to_numpy())
    d = distance_km(frame)
    return float(np.sum(p_load * _dt(frame)) / S_PER_H / d) if d > 0 else float("nan")


def comfort_rmse(frame: pd.DataFrame) -> float:
    """RMS of PMV over the trip [1], PMV clipped to the sensation scale [-3, 3]."""
    return float(np.sqrt(np.mean(comfort.pmv_clipped(frame["pmv"].to_numpy()) ** 2)))


def co2_max_ppm(frame: pd.DataFrame) -> float:
    """Peak cabin CO2 of the trip [ppm]."""
    return float(frame["co2_ppm"].max())


def grad_mean_K(frame: pd.DataFrame) -> float:
    """Time-mean core-to-surface cell gradient |T_core - T_surf| [K]."""
    return float(np.mean(np.abs(frame["t_core_K"].to_numpy() - frame["t_surf_K"].to_numpy())))


def health_pct(frame: pd.DataFrame, p: PlantParams) -> float:
    """Wells–Riley infection probability of one susceptible occupant over the trip [%] (relative ranking)."""
    f = air.rebreathed_fraction(frame["co2_ppm"].to_numpy(), p.air)
    dose = float(np.sum(f * _dt(frame)))
    return float(100.0 * air.infection_probability(dose, frame["n_occ"].iloc[0], p.air))


def aging_h(frame: pd.DataFrame) -> float:
    """Integral of the Arrhenius aging severity [h of equivalent ageing at 25 degC and zero current]."""
    return float(np.sum(frame["severity"].to_numpy() * _dt(frame)) / S_PER_H)


def violations(frame: pd.DataFrame, p: PlantParams) -> pd.DataFrame:
    """Per-instant booleans of each hard limit (columns ``pack_max, pack_min, co2, cabin, fog``)."""
    g = p.guards
    t = frame["time_s"].to_numpy()
    late = t >= g.pulldown_s
    tb, tc = frame["t_batt_K"].to_numpy(), frame["t_air_K"].to_numpy()
    return pd.DataFrame({"pack_max": tb > g.t_batt_max_K, "pack_min": late & (tb < g.t_batt_min_K),
                         "co2": frame["co2_ppm"].to_numpy() > g.co2_max_ppm,
                         "cabin": late & ((tc > g.t_cab_max_K) | (tc < g.t_cab_min_K)),
                         "fog": (t >= g.demist_s) & (frame["fog_margin_K"].to_numpy() < 0.0)})


def fog_s(frame: pd.DataFrame) -> float:
    """Time the windshield is fogged [s] (fog margin below 0), the demisting allowance included."""
    return float(np.sum((frame["fog_margin_K"].to_numpy() < 0.0) * _dt(frame)))


def fog_margin_min_K(frame: pd.DataFrame, p: PlantParams) -> float:
    """Smallest fog margin [K] after the demisting allowance (the whole trip if it is shorter)."""
    m = frame["fog_margin_K"].to_numpy()
    late = frame["time_s"].to_numpy() >= p.guards.demist_s
    return float(m[late].min() if late.any() else m.min())


def violation_s(frame: pd.DataFrame, p: PlantParams) -> float:
    """Time outside any hard limit of :func:`violations` [s]."""
    return float(np.sum(violations(frame, p).any(axis=1).to_numpy() * _dt(frame)))


def compute(frame: pd.DataFrame, p: PlantParams) -> dict[str, float]:
    """All KPIs of one episode frame."""
    return {"energy_kWh": energy_kWh(frame), "comfort_rmse": comfort_rmse(frame),
            "co2_max_ppm": co2_max_ppm(frame), "grad_mean_K": grad_mean_K(frame),
            "health_pct": health_pct(frame, p), "aging_h": aging_h(frame),
            "violation_s": violation_s(frame, p), "e_trac_kWh": e_trac_kWh(frame),
            "distance_km": distance_km(frame), "wh_per_km": wh_per_km(frame, p), "fog_s": fog_s(frame),
            "fog_margin_min_K": fog_margin_min_K(frame, p)}


def gain_pct(baseline: float, candidate: float) -> float:
    """Percentage improvement of ``candidate`` over ``baseline`` (positive = better, lower KPI)."""
    return float(100.0 * (baseline - candidate) / baseline) if baseline != 0 else float("nan")
