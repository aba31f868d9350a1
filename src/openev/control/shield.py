"""The auditable safety shield applied to every proposed MPC command."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import plant
from ..physics import cabin, heatpump, moisture
from ..vocabulary import DT_S, SUBSTEPS, Observation


@dataclass(frozen=True)
class ShieldConfig:
    """State-triggered guards applied to every proposed command (thresholds in GuardParams)."""

    fresh_min_guard: float = 0.6  # G1: fresh-air fraction above the CO2 guard
    blow_min_guard: float = 0.4
    comp_min_batt: float = 0.6  # G3: pack above its guard: compressor, pump and share floors
    share_min_batt: float = 0.5
    share_min_batt_cold: float = 0.3
    share_min_batt_cold_late: float = 0.5  # G3 in the last comfort_lead_s of the allowance, pack still too cold
    comfort_margin_K: float = 2.0  # G2: within this of a hard cabin limit (one control step of headroom)
    comp_min_comfort: float = 0.9
    blow_min_comfort: float = 0.6
    share_max_comfort: float = 0.5  # G2 caps the battery share unless G3 fires
    fresh_max_comfort: float = 0.3
    comfort_lead_s: float = 300.0  # G2 acts this long before the pull-down allowance ends
    fresh_min_fog: float = 1.0  # G4: windshield within fog_guard_K of the dew point: outside air, defrost blower
    blow_min_fog: float = 0.6
    comp_min_fog: float = 0.3  # G4 in cooling: the evaporator dries the air (A/C dehumidification)


class Shield:
    """Auditable guards; :meth:`apply` returns the safe command and a bitmask of guards fired.

    G1 CO2      CO2 >= guard: fresh air >= 0.6 and blower >= 0.4
    G2 comfort  from 300 s before the end of the pull-down allowance (so that the cabin is
                inside its limits when they start to count), cabin within 2 K of a hard limit on the wrong
                side: compressor >= 0.9, blower >= 0.6, fresh air <= 0.3 (unless G1 fires)
                and the battery share capped at 0.5 (unless G3 fires)
    G3 pack     pack >= guard in cooling: compressor >= 0.6, pump = 1, battery share >= 0.5;
                pack <= its low limit in heating: compressor >= 0.6, pump = 1, share >= 0.3, and
                from 300 s before the end of the pull-down allowance (when the low limit starts
                to count) full compressor and share >= 0.5, so that the pack is above the limit in time
    G4 fog      windshield within ``fog_guard_K`` of the cabin air's dew point one control step
                ahead under the proposed command, or within half of it under the defog command
                (:meth:`fog_margin_ahead_K`, at the fastest air over the glass of the preview's next
                two steps; now, it is what a production car's windshield humidity sensor reports):
                fresh air = 1 and blower >= 0.6 (defog), in cooling also compressor >= 0.3 (the
                evaporator dries the air); it overrides G2's fresh-air cap
    """

    BITS = {"co2": 1, "comfort": 2, "pack": 4, "fog": 8}

    def __init__(self, config: ShieldConfig | None = None):
        self.cfg = config or ShieldConfig()

    @staticmethod
    def fog_margin_ahead_K(u: np.ndarray, obs: Observation, u_glass: np.ndarray | None = None,
                           v_air_m_s: float | None = None) -> float:
        """The windshield's fog margin one control step ahead under command ``u`` [K]: the cabin air's
        water advanced by the occupants and the outside air ``u`` brings (the condensate, which only
        dries it, left out), the glass at the film that ``u_glass`` (default ``u``) gives and at the
        air speed ``v_air_m_s`` (default: now) (:func:`openev.plant.fog_margin_K`)."""
        p = obs.params
        cab = p.cabin
        m_out = cabin.outside_air_kg_s(u[3], heatpump.blower_flow_kg_s(u[1], p.heat_pump), cab)
        x = np.array(obs.x, dtype=float)
        x[7] = moisture.humidity_after_euler_steps(x[7], obs.d[8], m_out, obs.d[3] * p.air.water_gen_kg_s, SUBSTEPS,
                                                   DT_S, cabin.dry_air_kg(cab))
        d = np.array(obs.d, dtype=float)
        if v_air_m_s is not None:
            d[7] = v_air_m_s
        return float(plant.fog_margin_K(x, u if u_glass is None else u_glass, d, p))

    def defog(self, u: np.ndarray, cooling: bool) -> np.ndarray:
        """G4's command: outside air, the defrost blower and, in cooling, the evaporator."""
        c = self.cfg
        u = np.array(u, dtype=float)
        u[3] = max(u[3], c.fresh_min_fog)
        u[1] = max(u[1], c.blow_min_fog)
        if cooling:
            u[0] = max(u[0], c.comp_min_fog)
        return u

    def apply(self, u: np.ndarray, obs: Observation, forecast=None) -> tuple[np.ndarray, int]:
        c, g = self.cfg, obs.params.guards
        u = np.array(u, dtype=float)
        if u.shape != (5,) or not np.isfinite(u).all():
            raise ValueError(f"the shield needs 5 finite commands, got {u!r} at t = {obs.time_s:g} s")
        t_batt, t_cab, co2 = obs.t_batt_K, obs.t_cab_K, obs.co2_ppm
        cooling = bool(heatpump.is_cooling(obs.t_amb_K, obs.params.heat_pump))
        fired = 0
        # G4 fires when the proposal brings the glass within the guard, or when defogging one step
        # later would leave less than half of it (switching to outside air cools the defrost jet)
        # at the fastest air over the glass of this step and the next (a preview's, when there is one)
        v = float(obs.d[7]) if forecast is None else float(max(obs.d[7], np.max(np.asarray(forecast)[:2, 7])))
        fog = (self.fog_margin_ahead_K(u, obs, v_air_m_s=v) < g.fog_guard_K
               or self.fog_margin_ahead_K(u, obs, self.defog(u, cooling), v_air_m_s=v) < 0.5 * g.fog_guard_K)
        if co2 >= g.co2_guard_ppm:
            u[3] = max(u[3], c.fresh_min_guard)
            u[1] = max(u[1], c.blow_min_guard)
            fired |= self.BITS["co2"]
        pack = (cooling and t_batt >= g.t_batt_guard_K) or (not cooling and t_batt <= g.t_batt_min_K)
        if obs.time_s >= g.pulldown_s - c.comfort_lead_s and ((cooling and t_cab >= g.t_cab_max_K - c.comfort_margin_K)
                                          or (not cooling and t_cab <= g.t_cab_min_K + c.comfort_margin_K)):
            u[0] = max(u[0], c.comp_min_comfort)
            u[1] = max(u[1], c.blow_min_comfort)
            if not fired & self.BITS["co2"] and not fog:
                u[3] = min(u[3], c.fresh_max_comfort)
            if not pack:
                u[4] = min(u[4], c.share_max_comfort)
            fired |= self.BITS["comfort"]
        if pack:
            late_cold = not cooling and obs.time_s >= g.pulldown_s - c.comfort_lead_s
            u[0] = 1.0 if late_cold else max(u[0], c.comp_min_batt)
            u[2] = 1.0
            u[4] = max(u[4], c.share_min_batt if cooling else
                       (c.share_min_batt_cold_late if late_cold else c.share_min_batt_cold))
            fired |= self.BITS["pack"]
        if fog:
            u = self.defog(u, cooling)
            fired |= self.BITS["fog"]
        return np.clip(u, 0.0, 1.0), fired
