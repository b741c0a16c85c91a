"""Vehicle parameters: one typed, validated, documented set with units and provenance.

Every field lives in exactly one TOML section, has an SI-or-edge unit in its name, a physical range
and a provenance: ``Table 1`` / an equation of the paper, ``calibrated`` (identified by
``python -m hepsopt calibrate`` against the paper's reported results) or ``assumed`` (with the reason).
Field names are unique across sections so that ``--set NAME=VALUE`` can address any of them.

Inside the library everything is SI; the only edge units in names are ``_kw``, ``_deg`` and
``_rpm``, converted by the accessor properties of :class:`Vehicle` (``peak_power_W`` ...).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import InputError


@dataclass(frozen=True)
class FieldSpec:
    """Schema of one vehicle parameter."""

    name: str
    section: str
    unit: str
    low: float
    high: float
    provenance: str
    doc: str


#: The schema: (name, section, unit, low, high, provenance, doc).  Defaults live in the packaged
#: TOML (``hepsopt/data/paper_vehicle.toml``), the calibrated vehicle of the paper.
SCHEMA: tuple[FieldSpec, ...] = tuple(
    FieldSpec(*row)
    for row in [
        # --- chassis ---------------------------------------------------------------------------
        ("mass_kg", "chassis", "kg", 100.0, 5000.0, "Table 1", "gross vehicle mass"),
        ("curb_mass_kg", "chassis", "kg", 50.0, 5000.0, "Table 1", "curb mass (payload = mass - curb)"),
        ("front_axle_fraction", "chassis", "-", 0.2, 0.8, "Table 1 (412.8/860)",
         "static share of the weight on the front (non-driven) axle"),
        ("wheelbase_m", "chassis", "m", 1.0, 5.0, "Table 1", "wheelbase; also the paper's transition length"),
        ("length_m", "chassis", "m", 2.0, 10.0, "Table 1", "overall length"),
        ("width_m", "chassis", "m", 1.0, 4.0, "Table 1", "overall width"),
        ("ground_clearance_m", "chassis", "m", 0.0, 1.0, "Table 1",
         "height of the keel above the ground (wheels on it)"),
        ("rear_overhang_m", "chassis", "m", 0.0, 3.0, "assumed: (overall length - wheelbase)/2 = (4.432 - 2.391)/2",
         "stern (aft end of the waterline) behind the rear axle"),
        ("cg_height_m", "chassis", "m", 0.2, 2.0, "assumed: about 0.4 x overall height of 1.361 m",
         "centre-of-gravity height above the ground, for the load transfer on a grade"),
        ("rotating_mass_factor", "chassis", "-", 1.0, 1.5, "paper sec. 2.2 (+5 %)",
         "effective-mass factor for the rotating parts"),
        ("rolling_coefficient", "chassis", "-", 0.005, 0.1, "calibrated (land, Figs 9-10)",
         "rolling-resistance coefficient f on the road"),
        ("drag_area_m2", "chassis", "m2", 0.2, 5.0, "calibrated (land top speed)",
         "aerodynamic drag area C_d*A"),
        ("air_density_kg_m3", "chassis", "kg/m3", 0.9, 1.5, "paper sec. 2.2", "air density"),
        ("gravity_m_s2", "chassis", "m/s2", 9.7, 9.9, "paper (9.81)", "gravitational acceleration"),
        # --- motor -----------------------------------------------------------------------------
        ("rated_power_kw", "motor", "kW", 0.5, 500.0, "paper sec. 2.1", "continuous (nominal) motor power"),
        ("peak_power_kw", "motor", "kW", 0.5, 1000.0, "calibrated (land acceleration)",
         "short-time peak motor power (the land runs need ~1.4 x rated)"),
        ("max_torque_nm", "motor", "N*m", 1.0, 5000.0, "calibrated (land 0-15 km/h, peak acceleration)",
         "maximum motor torque (constant-torque region)"),
        ("max_speed_rpm", "motor", "rpm", 500.0, 30000.0, "assumed: typical PMSM of this rating",
         "maximum motor speed"),
        ("motor_efficiency", "motor", "-", 0.5, 1.0, "assumed: motor + inverter (the paper's 0.9)",
         "battery-to-shaft efficiency of motor_losses = constant"),
        ("motor_corner_efficiency", "motor", "-", 0.5, 0.99,
         "assumed: 0.89 at full torque and base speed, which with the loss shares gives a small traction PMSM "
         "drive's best point of 95 % (93-96 %) and no-load losses of a few per cent (physics/motor.py)",
         "motor-inverter efficiency at the envelope's corner, T_max at P_peak/T_max (motor_losses = map)"),
        ("motor_copper_loss_share", "motor", "-", 0.0, 1.0,
         "assumed: copper dominates a PMSM's loss at full torque (Roshandel et al., Energies 14, 2021)",
         "share of the copper loss k_c T^2 in the motor-inverter loss at the envelope's corner (motor_losses = map)"),
        ("motor_iron_loss_share", "motor", "-", 0.0, 1.0,
         "assumed: 8 % of the corner's loss (with the constant: a no-load loss at the top speed of 5.9 % of the peak)",
         "share of the iron loss k_i omega at the corner"),
        ("motor_windage_loss_share", "motor", "-", 0.0, 1.0,
         "assumed: friction and windage about 1 % of the peak at the top speed",
         "share of the windage loss k_w omega^3 at the corner (the constant inverter loss takes the rest)"),
        ("winding_time_constant_s", "motor", "s", 5.0, 3600.0,
         "assumed: the winding of a small traction PMSM on its housing, 30-120 s; with the temperatures below, "
         "the packaged peak (1.31 x rated at the corner) lasts 30 s, the peak rating of traction-motor data sheets",
         "R_wh C_w: the winding's time constant against its housing (motor_thermal = winding, physics/thermal.py)"),
        ("housing_time_constant_s", "motor", "s", 10.0, 36000.0,
         "assumed: the stator core and housing of a small liquid-cooled machine, 10-30 min",
         "R_ha C_h: the housing's time constant against the coolant (motor_thermal = winding)"),
        ("winding_resistance_share", "motor", "-", 0.05, 0.95,
         "assumed: in a liquid-cooled machine the slot liner and impregnation are the largest thermal "
         "resistance (Boglietti et al., IEEE Trans. Ind. Electron. 56(3), 2009)",
         "R_wh / (R_wh + R_ha): the winding-to-housing share of the winding's resistance to the coolant"),
        ("initial_winding_temperature", "motor", "-", 0.0, 1.0,
         "assumed: a warm motor, half the allowed rise",
         "winding temperature rise at the start of a run, as a share of the allowed rise"),
        ("initial_housing_temperature", "motor", "-", 0.0, 1.0,
         "assumed: the housing of that warm motor in its steady state under copper loss (0.5 x 0.225, the "
         "housing's share of the rise at the rating)",
         "housing temperature rise at the start of a run, as a share of the winding's allowed rise"),
        # --- propeller motor (drivetrain = two_motors only: the propeller's own machine on the DC bus) -------
        ("propeller_motor_rated_power_kw", "propeller_motor", "kW", 0.5, 500.0,
         "assumed: the packaged motor's continuous rating (the water top speed of 8.7 km/h needs it)",
         "continuous power of the propeller motor (drivetrain = two_motors)"),
        ("propeller_motor_peak_power_kw", "propeller_motor", "kW", 0.5, 1000.0,
         "assumed: the packaged motor's peak", "short-time peak power of the propeller motor (two_motors)"),
        ("propeller_motor_max_torque_nm", "propeller_motor", "N*m", 1.0, 5000.0,
         "assumed: its peak from 3,760 rpm, the propeller's speed at full power at the paper's gearing",
         "maximum torque of the propeller motor (two_motors; constant-torque region)"),
        ("propeller_motor_max_speed_rpm", "propeller_motor", "rpm", 500.0, 30000.0,
         "assumed: typical PMSM of this rating", "maximum speed of the propeller motor (two_motors)"),
        # --- battery (series hybrid; not used by the egress, which counts the shaft energy) -------
        ("battery_capacity_kwh", "battery", "kWh", 0.5, 200.0,
         "assumed: a small series hybrid's pack, 26 NMC cells of 100 Ah in series (about 10 kWh)",
         "usable-window-independent energy of the pack at its mean open-circuit voltage"),
        ("battery_ocv_empty_v", "battery", "V", 10.0, 1000.0, "assumed: 26 NMC cells at 3.3 V (SOC 0, linearised)",
         "open-circuit voltage at SOC 0 (linear in SOC up to the full value)"),
        ("battery_ocv_full_v", "battery", "V", 10.0, 1000.0, "assumed: 26 NMC cells at 4.15 V (SOC 1)",
         "open-circuit voltage at SOC 1"),
        ("battery_resistance_ohm", "battery", "ohm", 1e-3, 2.0,
         "assumed: 26 cells of about 2 mOhm DC resistance (100 Ah pouch cells) in series",
         "internal resistance R (losses R I^2)"),
        ("battery_discharge_power_kw", "battery", "kW", 0.5, 500.0, "assumed: 2C discharge of a 10 kWh pack",
         "largest terminal power drawn"),
        ("battery_charge_power_kw", "battery", "kW", 0.1, 500.0, "assumed: 0.6C charge of a 10 kWh pack",
         "largest terminal power charged (regeneration and the generator together)"),
        ("soc_min", "battery", "-", 0.0, 1.0, "assumed: the usable window of NMC cells, 15-95 %",
         "lowest state of charge allowed"),
        ("soc_max", "battery", "-", 0.0, 1.0, "assumed: the usable window of NMC cells, 15-95 %",
         "highest state of charge allowed"),
        ("soc_initial", "battery", "-", 0.0, 1.0, "assumed: a pack charged overnight to 80 %",
         "state of charge at the start of a mission"),
        # --- engine-generator -----------------------------------------------------------------
        ("generator_power_kw", "generator", "kW", 0.5, 200.0,
         "assumed: the paper's constant-power generator, above the water crossing's demand",
         "rated electrical power of the engine-generator"),
        ("generator_best_power_fraction", "generator", "-", 0.2, 1.0,
         "assumed: a small engine's best BSFC near 80 % of its rating", "share of the rating at the best BSFC"),
        ("generator_best_bsfc_g_kwh", "generator", "g/kWh", 150.0, 1000.0,
         "assumed: a small single-cylinder petrol engine (250-270 g/kWh of shaft) and a 90 % generator",
         "fuel per electrical energy at the best point"),
        ("generator_bsfc_curvature", "generator", "-", 0.0, 20.0,
         "assumed: BSFC 25 % above its best at 30 % load", "k of BSFC = best x (1 + k (P/P_rated - best share)^2)"),
        ("fuel_density_kg_l", "generator", "kg/l", 0.6, 1.0, "standard: EN 228 petrol, 0.720-0.775 kg/l at 15 C",
         "fuel density"),
        ("fuel_lhv_mj_kg", "generator", "MJ/kg", 30.0, 50.0, "assumed: petrol's usual 43 MJ/kg",
         "lower heating value of the fuel"),
        ("fuel_tank_l", "generator", "l", 1.0, 500.0, "assumed: a small car's tank", "fuel tank volume"),
        ("generator_min_on_s", "generator", "s", 0.0, 3600.0, "assumed: one warm-up of a small engine",
         "least running time once started"),
        ("thermostat_soc_low", "generator", "-", 0.0, 1.0, "assumed (paper sec. 2.1 gives no values)",
         "the thermostat starts the generator at this SOC"),
        ("thermostat_soc_high", "generator", "-", 0.0, 1.0, "assumed (paper sec. 2.1 gives no values)",
         "the thermostat stops the generator at this SOC"),
        # --- driveline -------------------------------------------------------------------------
        ("wheel_gear_ratio", "driveline", "-", 1.0, 40.0, "assumed: single reduction of a small EV",
         "motor-to-wheel reduction G_l"),
        ("wheel_radius_m", "driveline", "m", 0.15, 0.8, "assumed: 14-15 inch wheel", "dynamic wheel radius r"),
        ("driveline_efficiency", "driveline", "-", 0.5, 1.0, "calibrated (Tables 2-6: wheel power of the transition)",
         "shaft-to-wheel (and shaft-to-propeller) efficiency n_t the paper's tables need (driveline_losses = "
         "fitted, paper mode; 0.9995 is a fit, not a gear train)"),
        ("propeller_gear_ratio", "driveline", "-", 0.2, 10.0, "calibrated (water acceleration)",
         "motor-to-propeller reduction G_w"),
        ("gear_mesh_efficiency", "driveline", "-", 0.9, 1.0,
         "assumed: one spur or helical gear stage with its bearings and oil churning, 0.97-0.98 (the loss parts of "
         "ISO/TR 14179-1; 95-98 % per stage is the usual range)",
         "efficiency of one gear mesh (driveline_losses = meshes)"),
        ("driveline_gear_meshes", "driveline", "-", 0.0, 6.0,
         "assumed: the wheels' single reduction and the differential's crown wheel; the propeller's power take-off "
         "stage and its angle drive to the stern shaft (two each)",
         "gear meshes between the motor and the wheels, and between the motor and the propeller "
         "(driveline_losses = meshes: efficiency gear_mesh_efficiency ** meshes)"),
        # --- tyre ------------------------------------------------------------------------------
        ("friction", "tyre", "-", 0.05, 1.5, "assumed: wet concrete slipway",
         "tyre-ground adhesion coefficient mu"),
        ("slipway_rolling_coefficient", "tyre", "-", 0.005, 0.1, "eq. (23): 0.094176 = 0.48 x 9.81 x 0.02",
         "rolling-resistance coefficient on the slipway"),
        # --- hull ------------------------------------------------------------------------------
        ("hull_design_mass_kg", "hull", "kg", 100.0, 5000.0, "Table 1 (gross mass: the CAD waterline)",
         "displacement the hull lines and its design draft d_TK are drawn for"),
        ("hull_waterline_length_m", "hull", "m", 1.0, 20.0, "assumed: 0.9 x overall length",
         "design waterline length L_WL (afloat, level)"),
        ("hull_beam_m", "hull", "m", 0.5, 6.0, "eq. (25) with B = overall width", "waterline beam B_WL"),
        ("block_coefficient", "hull", "-", 0.3, 0.95, "eq. (25): B*C_B = 1.18048", "block coefficient C_B"),
        ("midship_coefficient", "hull", "-", 0.5, 1.0, "eq. (25): C_M*B = 1.701", "midship coefficient C_M"),
        ("waterplane_coefficient", "hull", "-", 0.5, 1.0, "eq. (25): sqrt(1 + C_WP/2) = sqrt(1.37)",
         "waterplane coefficient C_WP"),
        ("lcb_percent", "hull", "%", -6.0, 6.0, "assumed: slightly aft, typical of a barge-like bow",
         "longitudinal centre of buoyancy, % of L_WL forward of midship"),
        ("stern_shape_coefficient", "hull", "-", -25.0, 10.0, "assumed: normal sections (Holtrop)",
         "Holtrop-Mennen C_stern"),
        ("transom_area_m2", "hull", "m2", 0.0, 5.0, "assumed: flat transom, 0.6 of the midship area afloat",
         "immersed transom area A_T afloat (Holtrop-Mennen)"),
        ("bluff_drag_coefficient", "hull", "-", 0.0, 3.0,
         "calibrated (water: 8.7 km/h at 860 kg on the rated 7.5 kW, consistent model)",
         "separated-flow drag coefficient C_D of the bow, wheel wells and wheels on the immersed midship area"),
        ("side_flare_deg", "hull", "deg", 0.0, 45.0, "assumed: vertical sides (paper sec. 2.4)",
         "side-flare angle beta of the hull cross-section"),
        ("water_density_kg_m3", "hull", "kg/m3", 990.0, 1035.0, "paper sec. 2.3", "water density"),
        ("kinematic_viscosity_m2_s", "hull", "m2/s", 5e-7, 2e-6, "ITTC fresh water at 15 C",
         "kinematic viscosity of water"),
        # --- transition (the constants of eqs (24)-(25)) ---------------------------------------
        ("transition_friction_cf", "transition", "-", 0.0005, 0.01, "eq. (25): 1.4 = 0.5 x 1000 x C_F",
         "frictional coefficient C_F frozen over the transition"),
        ("transition_correlation_ca", "transition", "-", 0.0, 0.005, "eq. (25): 0.4 = 0.5 x 1000 x C_A",
         "correlation allowance C_A over the transition"),
        ("transition_form_factor_coeff", "transition", "-", 0.0, 10.0,
         "eq. (25): reproduces 1.67354 sin^0.7994/d^0.7032",
         "coefficient of the Holtrop-Mennen form factor on the wedge-shaped immersed hull"),
        ("transition_wave_factor", "transition", "-", 0.0, 1.0,
         "eq. (25): 267 = 1000 x 9.81 x 1.18048 x factor",
         "frozen c1*c2*c5*exp(...) of the wave resistance (paper mode)"),
        ("paper_density_kg_m3", "transition", "kg/m3", 990.0, 1035.0, "eq. (25): 11578.5 = rho g 1.18048",
         "water density the paper's transition constants evidently use"),
        # --- propeller -------------------------------------------------------------------------
        ("propeller_diameter_m", "propeller", "m", 0.1, 2.0, "assumed: fits under the hull", "diameter D"),
        ("kt0", "propeller", "-", 0.05, 1.0, "assumed: B4-55, P/D = 1, linearised", "K_T at J = 0"),
        ("kt_zero_j", "propeller", "-", 0.3, 2.0, "assumed: B4-55, P/D = 1", "advance ratio where K_T = 0"),
        ("kq0", "propeller", "-", 0.005, 0.2, "assumed: B4-55, P/D = 1, linearised", "K_Q at J = 0"),
        ("kq_zero_j", "propeller", "-", 0.3, 2.5, "assumed: B4-55, P/D = 1", "advance ratio where K_Q = 0"),
        ("wake_fraction", "propeller", "-", 0.0, 0.5, "assumed: typical small craft", "Taylor wake fraction w"),
        ("thrust_deduction", "propeller", "-", 0.0, 0.5, "assumed: typical small craft", "thrust deduction t"),
        ("propeller_depth_m", "propeller", "m", -1.0, 2.0,
         "assumed: the 0.35 m disc fills the space under the stern between the ground line (0.184 m below the "
         "keel) and the design waterline (0.178 m above it)",
         "height of the propeller's lower blade tip above the keel: the disc is out of the water at a stern draft "
         "below it and fully immersed one diameter above"),
        # --- the paper's implementation (identified by calibration) ----------------------------
        ("paper_toe_draft_m", "paper", "m", 0.1, 2.0, "calibrated (Table 3; text: 0.685 m)",
         "draft at the slipway toe the paper used, at 860 kg and 20 deg"),
        ("paper_toe_draft_mass_exponent", "paper", "-", -2.0, 2.0, "calibrated (Table 3)",
         "exponent of (m/860 kg) in the paper's toe draft"),
        ("paper_toe_draft_angle_exponent", "paper", "-", -2.0, 2.0, "calibrated (Table 3)",
         "exponent of (sin(theta)/sin 20 deg) in the paper's toe draft"),
        ("paper_inertia_factor", "paper", "-", 0.8, 1.5, "calibrated (Tables 2-6; nominal 1.05)",
         "k of the effective mass (1 + k) m of eq (26) solved literally (the 1.05 m a inside F_res; F_c itself "
         "reports eq (23)'s 1.05 m a)"),
        ("paper_water_thrust_factor", "paper", "-", 0.01, 10.0, "calibrated (water top speed)",
         "effective n_g*K_T/K_Q of eqs (19)-(20) as the paper evidently implemented them"),
    ]
)

FIELDS: dict[str, FieldSpec] = {f.name: f for f in SCHEMA}
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(f.section for f in SCHEMA))
NAMES: tuple[str, ...] = tuple(f.name for f in SCHEMA)

_VehicleBase = dataclasses.make_dataclass("_VehicleBase", [(f.name, Any) for f in SCHEMA], frozen=True)


class Vehicle(_VehicleBase):  # type: ignore[misc, valid-type]
    """All vehicle parameters.  Values are floats, or CasADi symbols inside an NLP/simulator.

    Units are those in the field names; the properties below give SI views of the edge units.
    """

    # SI views of the edge-unit fields --------------------------------------------------------
    @property
    def peak_power_W(self) -> Any:  # noqa: N802
        """Peak motor power, W."""
        return self.peak_power_kw * 1000.0

    @property
    def rated_power_W(self) -> Any:  # noqa: N802
        """Rated motor power, W."""
        return self.rated_power_kw * 1000.0

    @property
    def max_speed_rad_s(self) -> Any:
        """Maximum motor speed, rad/s."""
        return self.max_speed_rpm * (2.0 * math.pi / 60.0)

    @property
    def side_flare_rad(self) -> Any:
        """Side-flare angle, rad."""
        return self.side_flare_deg * (math.pi / 180.0)

    @property
    def weight_N(self) -> Any:  # noqa: N802
        """Weight m*g, N."""
        return self.mass_kg * self.gravity_m_s2

    def replace(self, **changes: Any) -> Vehicle:
        """A copy with some fields changed (values are validated when they are numbers)."""
        for name, value in changes.items():
            if name not in FIELDS:
                raise InputError(f"unknown vehicle parameter '{name}' (known: {', '.join(NAMES)})")
            if isinstance(value, int | float):
                check_value(name, value)
        return dataclasses.replace(self, **changes)

    def to_vector(self) -> list[float]:
        """All fields in schema order (the simulator's parameter vector)."""
        return [float(getattr(self, n)) for n in NAMES]

    @classmethod
    def from_vector(cls, values: Any) -> Vehicle:
        """Inverse of :meth:`to_vector`; ``values`` may be a CasADi vector (symbolic vehicle)."""
        return cls(**{n: values[i] for i, n in enumerate(NAMES)})

    def as_sections(self) -> dict[str, dict[str, float]]:
        """Nested ``{section: {name: value}}`` as in the TOML file."""
        out: dict[str, dict[str, float]] = {s: {} for s in SECTIONS}
        for f in SCHEMA:
            out[f.section][f.name] = float(getattr(self, f.name))
        return out


def check_value(name: str, value: Any, where: str = "") -> float:
    """Validate one numeric value against its schema range; return it as a float."""
    spec = FIELDS[name]
    prefix = f"{where}: " if where else ""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{prefix}{name} must be a number ({spec.unit}), got {value!r}")
    v = float(value)
    if not math.isfinite(v) or not (spec.low <= v <= spec.high):
        raise InputError(
            f"{prefix}{name} = {value!r} is out of range: allowed {spec.low:g} to {spec.high:g} {spec.unit}"
        )
    return v


def _cross_check(values: dict[str, float], where: str) -> None:
    prefix = f"{where}: " if where else ""
    if values["curb_mass_kg"] > values["mass_kg"]:
        raise InputError(f"{prefix}curb_mass_kg = {values['curb_mass_kg']:g} exceeds mass_kg = "
                         f"{values['mass_kg']:g}: allowed curb_mass_kg <= mass_kg")
    checks = [("battery_ocv_empty_v", "battery_ocv_full_v"), ("soc_min", "soc_initial"), ("soc_initial", "soc_max"),
              ("soc_min", "thermostat_soc_low"), ("thermostat_soc_low", "thermostat_soc_high"),
              ("thermostat_soc_high", "soc_max")]
    shares = values["motor_copper_loss_share"] + values["motor_iron_loss_share"] + values["motor_windage_loss_share"]
    if shares > 1.0:
        raise InputError(f"{prefix}motor_copper_loss_share + motor_iron_loss_share + motor_windage_loss_share = "
                         f"{shares:g}: allowed at most 1 (the constant inverter loss takes the rest)")
    for low, high in checks:
        if values[low] > values[high]:
            raise InputError(f"{prefix}{low} = {values[low]:g} exceeds {high} = {values[high]:g}: allowed "
                             f"{low} <= {high}")
    for pre in ("", "propeller_motor_"):
        peak, rated = f"{pre}peak_power_kw", f"{pre}rated_power_kw"
        if values[peak] < values[rated]:
            raise InputError(f"{prefix}{peak} = {values[peak]:g} is below {rated} = {values[rated]:g}: allowed "
                             f"{peak} >= {rated}")


def vehicle_from_dict(data: dict[str, Any], where: str = "vehicle", base: Vehicle | None = None) -> Vehicle:
    """Build a validated vehicle from ``{section: {name: value}}``.

    Missing fields are taken from ``base`` (default: the packaged paper vehicle); an unknown
    section or key, a wrong type or an out-of-range value raises :class:`InputError`.
    """
    values: dict[str, float] = {}
    if base is not None:
        values.update({n: float(getattr(base, n)) for n in NAMES})
    for section, table in data.items():
        if section in ("name", "description"):
            continue
        if section not in SECTIONS:
            raise InputError(f"{where}: unknown section [{section}] (allowed: {', '.join(SECTIONS)})")
        if not isinstance(table, dict):
            raise InputError(f"{where}: [{section}] must be a table of parameters")
        for key, value in table.items():
            spec = FIELDS.get(key)
            if spec is None or spec.section != section:
                known = ", ".join(f.name for f in SCHEMA if f.section == section)
                raise InputError(f"{where}: unknown key '{key}' in [{section}] (allowed: {known})")
            values[key] = check_value(key, value, where)
    missing = [n for n in NAMES if n not in values]
    if missing:
        raise InputError(f"{where}: missing parameters: {', '.join(missing)}")
    _cross_check(values, where)
    return Vehicle(**values)


def default_vehicle_path() -> Path:
    """Path of the packaged, calibrated paper vehicle."""
    return Path(str(resources.files("hepsopt") / "data" / "paper_vehicle.toml"))


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Read a TOML file with one-line errors for a missing or malformed file."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what} file not found: {p}")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{what} file {p}: cannot read ({exc.strerror or exc})") from None
    try:
        text = raw.removeprefix(b"\xef\xbb\xbf").decode("utf-8")  # a byte-order mark some editors write
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise InputError(f"{what} file {p} is not UTF-8 text (byte 0x{raw[exc.start]:02x} on line {line}): "
                         "save it as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what} file {p} is not valid TOML: {exc}") from None


def load_vehicle(path: str | Path | None = None, overrides: dict[str, float] | None = None) -> Vehicle:
    """Load and validate a vehicle TOML (default: the packaged paper vehicle), then apply overrides.

    A file need not give every parameter: those it leaves out are the packaged vehicle's, so a file of
    a few lines describes a variant (:func:`vehicle_file_changes` says which parameters it changes)."""
    default = vehicle_from_dict(read_toml(default_vehicle_path(), "vehicle"), "paper_vehicle.toml")
    if path is None:
        vehicle = default
    else:
        vehicle = vehicle_from_dict(read_toml(path, "vehicle"), str(path), base=default)
    if overrides:
        vehicle = vehicle.replace(**overrides)
        _cross_check({n: float(getattr(vehicle, n)) for n in NAMES}, "--set")
    return vehicle


def vehicle_file_changes(path: str | Path) -> str:
    """One line naming what a vehicle file changes against the packaged vehicle (value and packaged value)."""
    default = load_vehicle()
    mine = load_vehicle(path)
    changed = [f"{n} = {getattr(mine, n):g} (packaged {getattr(default, n):g})" for n in NAMES
               if getattr(mine, n) != getattr(default, n)]
    given = sum(len(t) for t in read_toml(path, "vehicle").values() if isinstance(t, dict))
    if not changed:
        return f"{path}: the packaged vehicle unchanged ({given} of {len(NAMES)} parameters given)"
    return (f"{path}: the packaged vehicle with {len(changed)} of {len(NAMES)} parameters changed"
            f"{' (the rest as packaged)' if given < len(NAMES) else ''}: {', '.join(changed)}")


def vehicle_to_toml(vehicle: Vehicle, header: str = "") -> str:
    """Serialise a vehicle as TOML, with unit and provenance comments."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for section in SECTIONS:
        lines.append(f"\n[{section}]")
        for f in SCHEMA:
            if f.section == section:
                value = float(getattr(vehicle, f.name))
                lines.append(f"{f.name} = {value!r}  # {f.unit}; {f.provenance}")
    return "\n".join(lines).lstrip("\n") + "\n"
