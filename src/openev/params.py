"""Physical parameters: one frozen dataclass per subsystem.

Every field carries, as :func:`dataclasses.field` metadata, its unit, its physical bounds
and its source: a citation key in ``paper/refs.bib``, ``assumed`` with the reason, or
``reduced`` for the cabin parameters identified from the 8-node reference cabin
(:func:`openev.validation.cabin_reference.identify_plant_cabin`; a gate re-derives them).
Constructing a set with a value outside its bounds raises :class:`ParameterError` naming
the field.  Variants are made with :func:`dataclasses.replace` or :func:`perturb`.

The vehicle is anchored to the **BMW i3 (60 Ah, 2013–2016)**: the car whose 70 real
trips (doi:10.21227/6jr9-5235) validate the battery thermal core and the cabin.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any

import pandas as pd


class ParameterError(ValueError):
    """A parameter is outside its documented physical bounds."""


def P(default: float, unit: str, lo: float, hi: float, source: str, doc: str) -> Any:
    """A documented parameter: value, unit, closed bounds [lo, hi], source and meaning."""
    return field(default=default, metadata={"unit": unit, "bounds": (lo, hi), "source": source, "doc": doc})


@dataclass(frozen=True)
class _Checked:
    """Base class: validates every field against its bounds on construction."""

    def __post_init__(self) -> None:
        for f in fields(self):
            if "bounds" not in f.metadata:
                continue
            v = getattr(self, f.name)
            lo, hi = f.metadata["bounds"]
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ParameterError(f"{type(self).__name__}.{f.name} must be a finite number, got {v!r}")
            if not (lo <= v <= hi):
                raise ParameterError(
                    f"{type(self).__name__}.{f.name} = {v!r} {f.metadata['unit']} is outside its "
                    f"physical bounds [{lo}, {hi}] (source: {f.metadata['source']})"
                )


# --------------------------------------------------------------------------- vehicle
@dataclass(frozen=True)
class VehicleParams(_Checked):
    """Road load and drivetrain of a BMW i3 (60 Ah)."""

    mass_kg: float = P(1331.0, "kg", 800.0, 3000.0, "bmw2013i3",
                       "test mass: 1195 kg DIN kerb mass + 136 kg (EPA test-weight allowance)")
    c_drag: float = P(0.29, "1", 0.15, 0.5, "bmw2013i3", "aerodynamic drag coefficient")
    frontal_area_m2: float = P(2.38, "m2", 1.5, 3.5, "bmw2013i3", "frontal area")
    c_rr: float = P(0.0085, "1", 0.005, 0.02, "assumed",
                    "rolling-resistance coefficient; typical of low-rolling-resistance tyres (gillespie1992)")
    rotating_mass_kg: float = P(40.0, "kg", 0.0, 200.0, "fastsim2015",
                                "equivalent mass of the rotating parts: four wheels of 0.815 kg m2 at 0.336 m "
                                "(FASTSim defaults, 28.9 kg) plus ~11 kg for rotor and gears (assumed)")
    eta_gear: float = P(0.97, "1", 0.9, 1.0, "assumed",
                        "single-speed reduction gear and half-shafts, both directions (gillespie1992 range 0.95-0.98)")
    regen_share_max: float = P(0.90, "1", 0.3, 1.0, "assumed",
                               "share of the braking power the rear-axle drive takes above the fade-out speed "
                               "(the i3's one-pedal driving; the rest is friction braking on the front axle)")
    v_regen_full_m_s: float = P(2.8, "m/s", 0.5, 10.0, "assumed",
                                "speed below which regeneration fades out linearly to standstill (10 km/h)")
    p_regen_max_W: float = P(50e3, "W", 0.0, 150e3, "bmw2013i3",
                             "motor's generating limit at the battery (the pack's own charge limit applies as well)")
    p_trac_max_W: float = P(125e3, "W", 50e3, 300e3, "bmw2013i3", "peak motor power (traction limit at the battery)")
    p_aux_W: float = P(250.0, "W", 0.0, 1500.0, "assumed", "12 V auxiliary load (electronics, lights)")
    rho_air_kg_m3: float = P(1.2, "kg/m3", 0.9, 1.4, "ashrae2021", "air density for the aerodynamic load")
    g_m_s2: float = P(9.80665, "m/s2", 9.78, 9.84, "iso80000", "standard gravitational acceleration")


# --------------------------------------------------------------------------- battery
@dataclass(frozen=True)
class BatteryParams(_Checked):
    """Two-state (core/surface) electro-thermal pack model and aging proxy (96s1p, 60 Ah)."""

    capacity_Ah: float = P(60.0, "A.h", 20.0, 200.0, "bmw2013i3", "nominal cell (= pack, 1p) capacity")
    n_series: float = P(96.0, "1", 50.0, 200.0, "bmw2013i3", "cells in series")
    ocv_0_V: float = P(3.527, "V", 3.0, 3.8, "steinstraeter2020data",
                       "cell open-circuit voltage at SOC 0, linear fit to the BMW i3 logs at |I| < 5 A")
    ocv_slope_V: float = P(0.641, "V", 0.2, 1.2, "steinstraeter2020data",
                           "cell OCV rise from SOC 0 to 1 (same fit)")
    r0_ref_ohm: float = P(0.0747, "Ohm", 0.02, 0.5, "steinstraeter2020data",
                          "pack ohmic resistance at 25 degC: the battery fit to all 70 BMW i3 trips "
                          "(validation.bmw.fit_battery, value BmwRzeroFit; ~0.8 mOhm per 60 Ah cell)")
    r0_ea_J_mol: float = P(43.4e3, "J/mol", 5e3, 60e3, "steinstraeter2020data",
                           "Arrhenius activation energy of R0 from the same fit (value BmwEaFit; R0 x4.9 "
                           "from 25 to 0 degC)")
    c_core_J_K: float = P(1.3e5, "J/K", 2e4, 5e5, "assumed",
                          "heat capacity of the cell cores (~130 kg of jelly roll at ~1000 J/(kg K))")
    c_surf_J_K: float = P(0.9e5, "J/K", 2e4, 5e5, "assumed",
                          "heat capacity of cans, module frames and cooling plates")
    g_cs_W_K: float = P(150.0, "W/K", 20.0, 2000.0, "assumed",
                        "core-to-surface conductance with the coolant pump off (lin2014 form)")
    g_cs_pump_W_K: float = P(250.0, "W/K", 0.0, 3000.0, "assumed",
                             "added core-to-surface conductance at full pump flow (plate convection)")
    ha_W_K: float = P(10.0, "W/K", 0.5, 100.0, "assumed",
                      "surface-to-ambient convection of the under-floor pack")
    i_max_A: float = P(400.0, "A", 100.0, 1000.0, "steinstraeter2020data",
                       "discharge current limit (the i3 logs peak at 398 A)")
    bms_loss_frac_max: float = P(0.45, "1", 0.05, 0.5, "assumed",
                                 "largest resistive loss R0 I / V_oc the BMS allows (terminal efficiency >= 55 %: "
                                 "the derating of a cold pack; <= 0.5 keeps the current real)")
    aging_ea_J_mol: float = P(31.5e3, "J/mol", 10e3, 80e3, "wang2011",
                              "activation energy of the Arrhenius aging severity (SEI growth branch)")
    aging_c_rate_coeff: float = P(0.3, "1", 0.0, 2.0, "wang2011", "C-rate factor of the severity (1 + k |C|)")
    plating_ea_J_mol: float = P(-55.5e3, "J/mol", -120e3, -10e3, "waldmann2014",
                                "apparent activation energy of the low-temperature (lithium-plating) aging branch, "
                                "negative: faster when colder")
    plating_coeff: float = P(2.6, "1", 0.0, 20.0, "waldmann2014",
                             "plating severity per unit charge C-rate at T_ref: 2 (1 + k), so that under 1C "
                             "cycling (half the time charging) both branches are equal at 25 degC, the crossover "
                             "waldmann2014 measured")
    i_chg_max_A: float = P(140.0, "A", 20.0, 500.0, "steinstraeter2020data",
                           "charge (regeneration) current limit of a warm pack: the largest charge current of the "
                           "70 BMW i3 trips (140.0 A; validation.bmw.charge_envelope)")
    t_chg_zero_K: float = P(270.65, "K", 253.15, 283.15, "steinstraeter2020data",
                            "pack temperature at which the charge limit reaches zero (-2.5 degC): the linear ramp "
                            "enveloping the charge currents of the i3 trips per 1 K bin (validation.bmw.charge_envelope)")
    t_chg_full_K: float = P(280.15, "K", 273.15, 303.15, "steinstraeter2020data",
                            "pack temperature above which the full charge current is allowed (7 degC, same envelope)")
    soc_chg_taper: float = P(0.90, "1", 0.7, 1.0, "assumed",
                             "SOC above which the charge limit tapers linearly to zero at SOC 1 (the constant-voltage "
                             "phase of CC-CV charging; the i3 logs reach SOC 0.885 and bound nothing above it)")
    t_ref_K: float = P(298.15, "K", 273.15, 323.15, "wang2011", "reference temperature of R0 and aging")

    @property
    def c_total_J_K(self) -> float:
        return self.c_core_J_K + self.c_surf_J_K


# --------------------------------------------------------------------------- heat pump
@dataclass(frozen=True)
class HeatPumpParams(_Checked):
    """Reversible heat pump: one compressor capacity split between cabin and battery."""

    p_comp_max_W: float = P(3500.0, "W", 500.0, 10e3, "steinstraeter2020data",
                            "compressor electrical power at u_comp = 1 (the i3 logs peak at 3.3 kW A/C power)")
    p_heat_max_W: float = P(6000.0, "W", 1000.0, 12e3, "steinstraeter2020data",
                            "heating-mode electrical power at u_comp = 1 (heat pump + PTC stage; i3 logs: 5.5-7 kW)")
    cop_cool_ref: float = P(3.0, "1", 1.5, 6.0, "assumed", "cooling COP at the reference ambient (R134a, 25 degC)")
    cop_cool_slope_per_K: float = P(0.08, "1/K", 0.0, 0.3, "assumed", "fall of the cooling COP per K of ambient")
    cop_cool_min: float = P(1.2, "1", 0.5, 3.0, "assumed", "floor of the cooling COP at very hot ambient")
    cop_heat_ref: float = P(3.0, "1", 1.5, 6.0, "assumed", "heating COP at mild ambient (R134a heat pump)")
    cop_heat_t_half_K: float = P(263.15, "K", 243.15, 283.15, "assumed",
                                 "ambient at which the heating COP is half-way to the resistive floor of 1")
    cop_heat_width_K: float = P(6.0, "K", 1.0, 20.0, "assumed", "width of the heating-COP roll-off")
    t_cop_ref_K: float = P(298.15, "K", 283.15, 313.15, "assumed", "reference ambient of the cooling COP")
    t_mode_switch_K: float = P(288.15, "K", 273.15, 298.15, "assumed",
                               "ambient at and above which the HVAC ECU runs the circuit in cooling mode")
    eta_cab: float = P(0.90, "1", 0.5, 1.0, "assumed", "fraction of the cabin share reaching the cabin air")
    eta_batt: float = P(0.85, "1", 0.5, 1.0, "assumed", "fraction of the battery share reaching the coolant")
    t_evap_min_K: float = P(278.15, "K", 271.15, 288.15, "assumed",
                            "coldest supply air the evaporator can deliver (approach limit)")
    t_cond_max_K: float = P(328.15, "K", 313.15, 343.15, "assumed",
                            "hottest supply air the condenser can deliver (approach limit)")
    t_chiller_min_K: float = P(283.15, "K", 273.15, 293.15, "assumed", "coldest coolant the chiller delivers")
    t_coolant_max_K: float = P(313.15, "K", 298.15, 333.15, "assumed", "hottest coolant for battery heating")
    m_blow_max_kg_s: float = P(0.15, "kg/s", 0.03, 0.3, "assumed", "blower air mass flow at u_blow = 1 (~450 m^3/h)")
    p_blow_max_W: float = P(350.0, "W", 50.0, 800.0, "assumed", "blower electrical power at u_blow = 1 (cubic law)")
    g_loop_max_W_K: float = P(400.0, "W/K", 50.0, 2000.0, "assumed",
                              "battery-loop conductance (plate to chiller) at full pump flow")
    p_pump_max_W: float = P(100.0, "W", 10.0, 400.0, "assumed", "coolant pump electrical power at u_pump = 1 (cubic)")
    coil_bypass: float = P(0.15, "1", 0.02, 0.4, "ashrae2020sys",
                           "evaporator bypass factor: the share of the air leaving at its entering state "
                           "(finned cooling coils of few rows: 0.05-0.3)")


# --------------------------------------------------------------------------- cabin
@dataclass(frozen=True)
class CabinParams(_Checked):
    """Three-node cabin: air (with the fast surfaces), interior (trim and internal mass), outer envelope."""

    volume_m3: float = P(2.6, "m3", 1.5, 6.0, "assumed", "cabin air volume of a compact four-seater")
    c_air_J_K: float = P(2.0e4, "J/K", 1.5e3, 1e5, "assumed",
                         "air node: 3 kg of air plus the fast surface layers coupled to it (marcos2014)")
    c_trim_J_K: float = P(3.2e4, "J/K", 2e4, 5e5, "reduced",
                          "interior surface layers (seats, dashboard) active on trip time scales: the reference's sum")
    c_env_J_K: float = P(4.8e4, "J/K", 1e4, 3e5, "reduced",
                         "outer envelope (glazing, roof, doors, floor): the reference's sum")
    h_at_W_K: float = P(38.2, "W/K", 5.0, 400.0, "reduced", "air-to-interior convection")
    h_ae_W_K: float = P(86.1, "W/K", 5.0, 400.0, "reduced", "air-to-envelope convection (inner faces of shell and glass)")
    h_ie_W_K: float = P(18.8, "W/K", 0.0, 400.0, "reduced",
                        "interior-to-envelope long-wave exchange (dashboard, seats to the inner faces of shell and glass)")
    h_forced_W_m2K_per_m_s: float = P(3.92, "W/(m2.K)/(m/s)", 0.5, 6.0, "reduced",
                                      "forced part of the outside convection per m/s of air speed over the body")
    beta_trim: float = P(1.0, "1", 0.0, 1.0, "reduced", "share of the transmitted sun absorbed by the interior")
    m_inf_kg_s: float = P(0.004, "kg/s", 0.0, 0.05, "assumed", "infiltration of outside air (~4 air changes/h)")
    cp_air_J_kgK: float = P(1006.0, "J/(kg.K)", 1000.0, 1010.0, "ashrae2021", "specific heat of air")
    rho_air_kg_m3: float = P(1.2, "kg/m3", 0.9, 1.4, "ashrae2021", "air density for the CO2 balance")
    q_occ_W: float = P(80.0, "W", 50.0, 150.0, "ashrae2021", "sensible heat per seated occupant")
    h_glass_in_W_m2K: float = P(7.7, "W/(m2.K)", 3.0, 15.0, "en673",
                                "inside film of the windshield, convection and long-wave to the cabin, blower off")
    h_glass_defrost_W_m2K: float = P(15.0, "W/(m2.K)", 0.0, 60.0, "assumed",
                                     "added inside film at full blower: the defrost vents blow along the glass")


# --------------------------------------------------------------------------- body
@dataclass(frozen=True)
class BodyParams(_Checked):
    """The car body the sun and the sky see (:mod:`openev.physics.body`), also the EnergyPlus zone's geometry."""

    length_m: float = P(1.9, "m", 1.2, 3.0, "assumed", "cabin length, dash to rear panel (a compact car's cabin)")
    width_m: float = P(1.4, "m", 1.0, 2.0, "assumed", "cabin width")
    height_m: float = P(1.0, "m", 0.8, 1.6, "assumed", "cabin height, floor to roof")
    belt_m: float = P(0.45, "m", 0.2, 0.8, "assumed", "height of the dash panel / belt line where the windshield starts")
    rake_deg: float = P(60.0, "deg", 40.0, 70.0, "assumed",
                        "windshield rake from vertical (passenger cars: 55-65 deg)")
    frame_m: float = P(0.1, "m", 0.02, 0.3, "assumed", "frame width around the windshield and the side windows")
    side_window_bottom_m: float = P(0.5, "m", 0.3, 0.8, "assumed", "lower edge of the side and rear windows")
    side_window_top_m: float = P(0.9, "m", 0.6, 1.2, "assumed", "upper edge of the side and rear windows")
    tau_glazing: float = P(0.396, "1", 0.1, 0.9, "eplus_eng",
                           "normal-incidence solar transmittance of the glass: EnergyPlus's simple-glazing "
                           "correlation for U 5.6 W/(m2 K), SHGC 0.55")
    alpha_body: float = P(0.6, "1", 0.2, 0.95, "assumed", "solar absorptance of the painted steel shell")
    emissivity: float = P(0.9, "1", 0.7, 0.95, "eplus_eng", "thermal emissivity of the shell and glazing (grey)")
    h_natural_W_m2K43: float = P(1.31, "W/(m2.K^(4/3))", 0.5, 2.0, "mowitt",
                                 "natural part of the outside convection, h_n |dT|^(1/3) (TARP/Walton)")


# --------------------------------------------------------------------------- air quality
@dataclass(frozen=True)
class AirQualityParams(_Checked):
    """CO2 balance and the Rudnick–Milton / Wells–Riley ventilation-health proxy."""

    co2_gen_m3_s: float = P(5.0e-6, "m3/s", 2e-6, 1.5e-5, "persily2017",
                            "CO2 generation per occupant at 1.2 met (adult, seated)")
    co2_amb_ppm: float = P(420.0, "ppm", 350.0, 600.0, "assumed", "outdoor CO2 (2020s background)")
    co2_exhaled_ppm: float = P(38000.0, "ppm", 30000.0, 50000.0, "rudnick2003",
                               "CO2 added to exhaled breath, C_a of the rebreathed fraction")
    quanta_per_s: float = P(25.0 / 3600.0, "quanta/s", 0.0, 0.1, "buonanno2020",
                            "quanta emission of one infector (relative ranking only)")
    n_infectors: float = P(1.0, "1", 0.0, 5.0, "assumed", "infectors among the occupants (proxy)")
    water_gen_kg_s: float = P(1.84e-5, "kg/s", 5e-6, 6e-5, "ashrae2021",
                              "water vapour released per occupant: 45 W latent heat (seated, very light work; "
                              "ch. 18, table 1) over h_fg 2.45 MJ/kg, 66 g/h")


# --------------------------------------------------------------------------- comfort
@dataclass(frozen=True)
class ComfortParams(_Checked):
    """PMV/PPD inputs (ISO 7730) that do not come from the cabin state (humidity, clothing and
    activity are the scenario's: :class:`openev.scenarios.Scenario`)."""

    air_speed_min_m_s: float = P(0.1, "m/s", 0.0, 0.5, "iso7730", "air speed at the occupant, blower off")
    air_speed_blow_m_s: float = P(0.4, "m/s", 0.0, 1.5, "assumed", "added air speed at full blower")
    trim_view_factor: float = P(0.7, "1", 0.0, 1.0, "assumed",
                                "share of the occupant's radiant view on the interior (rest: the envelope's inner faces, "
                                "glazing and roof lining)")


# --------------------------------------------------------------------------- guards and limits
@dataclass(frozen=True)
class GuardParams(_Checked):
    """Hard limits scored by the integrity gate and the thresholds of the safety shield."""

    t_batt_max_K: float = P(318.15, "K", 308.15, 333.15, "assumed", "hard pack-temperature limit (45 degC)")
    t_batt_guard_K: float = P(311.15, "K", 303.15, 328.15, "assumed", "shield: battery-first above 38 degC")
    t_batt_min_K: float = P(263.15, "K", 243.15, 283.15, "assumed", "hard low pack-temperature limit (-10 degC)")
    co2_max_ppm: float = P(2000.0, "ppm", 1000.0, 5000.0, "assumed",
                           "hard cabin CO2 limit (drowsiness range above ~2000 ppm)")
    co2_guard_ppm: float = P(1400.0, "ppm", 800.0, 4000.0, "assumed", "shield: forced fresh air above this")
    t_cab_max_K: float = P(305.15, "K", 298.15, 318.15, "assumed", "hard cabin upper limit after pull-down (32 degC)")
    t_cab_min_K: float = P(285.15, "K", 278.15, 295.15, "assumed", "hard cabin lower limit after warm-up (12 degC)")
    pulldown_s: float = P(900.0, "s", 0.0, 3600.0, "assumed", "time allowed to bring the cabin inside its limits")
    pmv_band: float = P(0.5, "1", 0.1, 1.5, "iso7730", "comfort band |PMV| <= 0.5 (ISO 7730 category B)")
    demist_s: float = P(600.0, "s", 0.0, 3600.0, "eu672_2010",
                        "time allowed to clear a fogged windshield at the start (the demisting test's 10 min)")
    fog_guard_K: float = P(2.0, "K", 0.0, 10.0, "assumed",
                           "shield: defog (outside air, blower) when the windshield is this close to the dew point")


# --------------------------------------------------------------------------- references
@dataclass(frozen=True)
class ReferenceParams(_Checked):
    """Totals of the 8-node reference cabin and the layered reference battery (the FMU's too).

    The per-surface distributions of the cabin totals are node tables in
    :mod:`openev.validation.cabin_reference`; the plant's three-node parameters are reduced
    from this reference (source ``reduced`` in :class:`CabinParams`), not the other way round.
    """

    cab_c_air_J_K: float = P(2.0e4, "J/K", 5e3, 1e5, "assumed", "air and the light layers coupled to it (marcos2014 scale)")
    cab_c_surf_J_K: float = P(8.0e4, "J/K", 2e4, 5e5, "assumed",
                              "interior and shell surface layers active on trip time scales")
    cab_h_as_W_K: float = P(100.0, "W/K", 20.0, 400.0, "assumed", "air-to-surface convection, ~10 m2 at 10 W/(m2.K)")
    cab_ua_direct_W_K: float = P(12.0, "W/K", 2.0, 60.0, "assumed", "air to ambient not through a surface (seals, vents)")
    cab_h_forced_W_m2K_per_m_s: float = P(1.8, "W/(m2.K)/(m/s)", 0.5, 6.0, "mowitt",
                                          "forced outside convection per m/s over the body: MoWiTT's windward "
                                          "2.38 V^0.89 W/(m2 K) as a slope over 5-25 m/s")
    cab_solar_air: float = P(0.2, "1", 0.0, 1.0, "assumed",
                             "share of the transmitted solar gain absorbed by air-coupled light layers")
    cab_air_front_share: float = P(0.55, "1", 0.3, 0.7, "assumed",
                                   "capacity (volume) share of the front air zone (dash, footwells)")
    cab_supply_front: float = P(0.7, "1", 0.3, 1.0, "assumed", "share of HVAC supply and fresh air to the front zone")
    cab_occ_front: float = P(0.6, "1", 0.3, 1.0, "assumed", "share of the occupants' heat in the front zone")
    cab_m_mix_base_kg_s: float = P(0.02, "kg/s", 0.0, 0.2, "assumed",
                                   "front/rear air exchange with the blower off (buoyancy, leakage)")
    cab_m_mix_blow: float = P(0.5, "1", 0.0, 2.0, "assumed", "added front/rear exchange per kg/s of blower flow")
    cab_h_rad_W_K: float = P(60.0, "W/K", 10.0, 200.0, "assumed",
                             "linearised long-wave exchange among the surfaces (~10 m2 x 6 W/(m2.K))")
    batt_g_int_W_K: float = P(1000.0, "W/K", 100.0, 1e4, "assumed",
                              "internal conduction of the 96 cells, mean to surface (~10 W/K per cell)")


@dataclass(frozen=True)
class PlantParams:
    """All subsystems together: the true plant's parameter set."""

    vehicle: VehicleParams = field(default_factory=VehicleParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    heat_pump: HeatPumpParams = field(default_factory=HeatPumpParams)
    cabin: CabinParams = field(default_factory=CabinParams)
    body: BodyParams = field(default_factory=BodyParams)
    air: AirQualityParams = field(default_factory=AirQualityParams)
    comfort: ComfortParams = field(default_factory=ComfortParams)
    guards: GuardParams = field(default_factory=GuardParams)
    reference: ReferenceParams = field(default_factory=ReferenceParams)


SUBSYSTEMS = tuple(f.name for f in fields(PlantParams))


def get(params: PlantParams, path: str) -> float:
    """Value of ``'subsystem.field'``."""
    sub, name = _split(params, path)
    return getattr(getattr(params, sub), name)


def perturb(params: PlantParams, path: str, factor: float) -> PlantParams:
    """A copy with ``'subsystem.field'`` multiplied by ``factor`` (bounds still enforced)."""
    sub, name = _split(params, path)
    part = getattr(params, sub)
    return dataclasses.replace(params, **{sub: dataclasses.replace(part, **{name: getattr(part, name) * factor})})


def _split(params: PlantParams, path: str) -> tuple[str, str]:
    sub, _, name = path.partition(".")
    if sub not in SUBSYSTEMS or name not in {f.name for f in fields(getattr(params, sub))}:
        raise KeyError(f"unknown parameter {path!r}; use 'subsystem.field' with subsystem in {SUBSYSTEMS}")
    return sub, name


def table(params: PlantParams | None = None) -> pd.DataFrame:
    """One row per parameter: subsystem, name, value, unit, bounds, source, meaning."""
    params = params or PlantParams()
    rows = []
    for sub in SUBSYSTEMS:
        part = getattr(params, sub)
        for f in fields(part):
            m = f.metadata
            rows.append({"subsystem": sub, "name": f.name, "value": getattr(part, f.name), "unit": m["unit"],
                         "lower": m["bounds"][0], "upper": m["bounds"][1], "source": m["source"],
                         "description": m["doc"]})
    return pd.DataFrame(rows)
