"""Model options: each erratum of the paper is a named choice (see README, "Errata as options").

Presets: ``paper`` (the paper as evidently implemented; what its tables were computed with),
``printed`` (the equations exactly as printed) and ``consistent`` (every erratum fixed; default
for optimisation).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..errors import InputError
from .water import load_resistance_table

#: option -> (allowed choices, one-line description)
CHOICES: dict[str, tuple[tuple[str, ...], str]] = {
    "transition_rolling": (("printed", "implemented", "consistent"),
                           "eq (23): printed 0.094176*cos(theta) N without the mass; implemented "
                           "0.48*m*g*f*cos(theta) (front axle, no buoyancy); consistent f*(m g - B)*cos(theta)"),
    "eq23_angle": (("printed", "theta"), "eq (23) hard-codes 20 deg; 'theta' uses the slipway angle"),
    "transition_density": (("printed", "consistent"),
                           "eqs (24)-(25) use rho = 1000 kg/m3 (11578.5 = 1000 g 1.18048); consistent: 1025"),
    "waterline_length": (("printed", "consistent"),
                         "V_c, S_BH, R_F, R_A use L_wl = d/sin(theta); the text derives d/tan(theta)"),
    "wetted_surface_beam": (("printed", "consistent"),
                            "S_BH printed with 1.5043; R_F and R_A use C_M*B = 1.701"),
    "transom": (("paper", "holtrop"),
                "R_TR = 1/2 rho A_M V^2 (C_6 = 1 on the midship area: physically a bluff-body drag with C_D = 1, "
                "not a transom term) or Holtrop-Mennen c6 on the immersed transom"),
    "wave_resistance": (("frozen", "speed_dependent"),
                        "R_W = 267 d^2/sin(theta) acts at zero speed; Holtrop-Mennen speed factor instead"),
    "inertia": (("literal", "once"),
                "eq (26) with 1.05 m a inside F_res (effective mass 2.05 m) or counted once (1.05 m)"),
    "toe_draft": (("fitted", "archimedes", "touchdown"),
                  "stern draft at the slipway toe: the paper's (fitted law, 0.685 m at 860 kg, 20 deg), Archimedes "
                  "(buoyancy = weight), or touchdown (the rear axle's load just zero by the moment balance)"),
    "water_draft": (("fixed", "archimedes"),
                    "water phase hull at its design draft for every load (the paper: 8.7 km/h at all "
                    "loads) or at the Archimedes draft of the actual mass"),
    "propeller_thrust": (("printed", "implemented", "open_water"),
                         "eq (20) n_g K_T/K_Q P/v as printed; with the effective factor the paper evidently "
                         "used; or a K_T(J)/K_Q(J) open-water propeller (n in rev/s)"),
    "transition_traction": (("power_hyperbola", "envelope"),
                            "transition wheel force P/u with no torque cap (as the tables) or the motor envelope"),
    "gradeability_traction": (("power_hyperbola", "envelope"),
                              "gradeability (Fig 11) from P/v with no torque cap, or the motor envelope"),
    "traction_limit": (("off", "on"), "tyre adhesion limit mu*N_driven on the wheel force (paper: off)"),
    "motor_thermal": (("unlimited", "winding"),
                      "the peak: unlimited in time (paper) or limited by the winding temperature of a two-body "
                      "(winding-housing) network heated by the loss map's copper, iron and windage losses, the "
                      "torque derated at the limit to what the winding passes to its housing (physics/thermal.py)"),
    "motor_losses": (("constant", "map"),
                     "motor-inverter losses in missions: a constant battery-to-shaft efficiency (the paper's, "
                     "motor_efficiency) or a loss map over torque and speed whose best point is that efficiency "
                     "(physics/motor.py); the egress phases count the battery energy with the constant"),
    "water_resistance": (("holtrop_mennen", "holtrop_bluff", "table"),
                         "hull resistance: Holtrop-Mennen as published; its viscous part plus the bluff drag "
                         "1/2 rho C_D A_x V^2 of a wheeled hull (no wave regression); or a towing-tank "
                         "table R(V) (resistance_table = CSV path)"),
    "holtrop_version": (("1982", "1984"), "Holtrop-Mennen form factor and wave exponent: the 1982 paper "
                        "(its worked example) or the 1984 re-analysis"),
    "wedge_volume": (("paper", "prism"), "immersed wedge volume C_B B L_wl d with the level hull's C_B (paper) "
                     "or the triangular prism 1/2 B L_wl d"),
    "buoyancy_centre": (("cg", "centroid"), "slipway axle loads with the buoyancy through the CG (paper) or at "
                        "the wedge's centroid, L_wl/3 forward of the stern (moments about the rear contact)"),
    "propeller_immersion": (("afloat_full", "stern_draft", "ventilation"),
                            "propeller fully immersed at any floating draft and faded on the slipway (paper "
                            "transition), or one rule everywhere from the stern draft: the immersed share of the disc "
                            "(stern_draft) or Minsaas et al.'s (1983) thrust loss against the shaft's submergence h/R "
                            "(ventilation)"),
    "toe_contact": (("none", "first_contact"),
                    "the slipway starts on the wedge (paper) or with the first contact: front wheels on the ramp, "
                    "the hull trimming from level to theta, one resistance model for the floating and the "
                    "grounded hull (continuous at the toe)"),
    "driveline_losses": (("fitted", "meshes"),
                         "driveline efficiency: the paper's fit (driveline_efficiency, 0.9995: what Tables 2-6 need) "
                         "or gear parts, gear_mesh_efficiency ** driveline_gear_meshes (0.975^2 = 0.951)"),
    "water": (("paper", "fresh", "sea"),
              "density and viscosity of the water: the paper's (1025 kg/m3 of sea water with fresh water's "
              "1.139e-6 m2/s, the vehicle fields) or ITTC 2011 at 15 C, fresh (999.1 kg/m3, 1.1386e-6 m2/s) or "
              "sea (1026.0 kg/m3, 1.1892e-6 m2/s)"),
    "drivetrain": (("paper", "single_motor", "two_motors"),
                   "the paper's two torques summed at two speeds (wheels and propeller each at its own motor-side "
                   "speed: not one machine); one motor, one shaft speed: the wheels through a friction clutch "
                   "(open afloat, slipping or locked aground), the propeller locked where the motor drives it and "
                   "freewheeling where it would brake; or two motors on the DC bus, the wheel motor geared to the "
                   "wheels and the propeller motor (propeller_motor_* fields) to the propeller, each with its own "
                   "envelope, loss map and winding, their electrical powers within the bus's (docs/drivetrain.md)"),
    "slip_switch": (("mesh", "free"),
                    "where one motor's wheel-clutch slip jumps (the pointwise optimum switching between the "
                    "propeller's speed and the envelope's corner): at the first mesh's break moved onto the envelope "
                    "law's jump (mesh), or at a free phase boundary the optimiser places (free: the phase is split "
                    "there, each part's control smooth; a better optimum that converges with the mesh)"),
    "egress_battery": (("bus", "rint"),
                       "what an egress OCP counts as its energy: the motor's electrical energy at the DC bus (E_batt; "
                       "no battery state) or, besides it, the pack's state of charge as a state (R-int pack, the "
                       "generator's constant output generator_output_kw on the bus), the energy objective then the "
                       "chemical energy drawn, R I^2 losses included (docs/egress_battery.md)"),
    "hull": (("coefficients", "mesh"),
             "the slipway's hull: the wedge of the hull's coefficients, or a triangle mesh (hull_mesh; default the "
             "shipped paper hull) cut exactly, through a C2 surrogate, afloat, over the balanced pitch-up and "
             "grounded (docs/physics.md, 'The hull from a mesh'; needs the consistent transition: toe_contact = "
             "first_contact, buoyancy_centre = centroid, transition_rolling = consistent, inertia = once)"),
}
#: options that take a free value rather than one of a list: name -> description
FREE: dict[str, str] = {"resistance_table": "CSV of speed_m_s (or speed_kmh) and resistance_N at the design "
                        "displacement, for water_resistance = table",
                        "hull_mesh": "STL, OBJ or PLY of the hull in the vehicle frame (m; origin at the rear wheels' "
                        "ground contact, x forward, z up), for hull = mesh; empty: the shipped paper hull",
                        "hull_mesh_scale": "the factor from the mesh's units to metres (0.001 for mm; default 1)"}


@dataclass(frozen=True)
class ModelOptions:
    """A choice for every erratum; see :data:`CHOICES`."""

    transition_rolling: str = "consistent"
    eq23_angle: str = "theta"
    transition_density: str = "consistent"
    waterline_length: str = "consistent"
    wetted_surface_beam: str = "consistent"
    transom: str = "holtrop"
    wave_resistance: str = "speed_dependent"
    inertia: str = "once"
    toe_draft: str = "touchdown"
    water_draft: str = "archimedes"
    propeller_thrust: str = "open_water"
    transition_traction: str = "envelope"
    gradeability_traction: str = "envelope"
    traction_limit: str = "on"
    motor_thermal: str = "winding"
    motor_losses: str = "map"
    water_resistance: str = "holtrop_bluff"
    holtrop_version: str = "1984"
    wedge_volume: str = "prism"
    buoyancy_centre: str = "centroid"
    propeller_immersion: str = "ventilation"
    toe_contact: str = "first_contact"
    drivetrain: str = "single_motor"
    driveline_losses: str = "meshes"
    water: str = "sea"
    egress_battery: str = "bus"
    slip_switch: str = "mesh"
    hull: str = "coefficients"
    resistance_table: str = ""
    hull_mesh: str = ""
    hull_mesh_scale: str = ""
    #: with hull = mesh, the vehicle the pitch-up is balanced for (set by slipway_mesh.bind, not by a user)
    hull_vehicle: str = ""

    def __post_init__(self) -> None:
        for name, (allowed, _) in CHOICES.items():
            value = getattr(self, name)
            if value not in allowed:
                raise InputError(f"model option {name} = {value!r}: allowed {', '.join(allowed)}")
        if self.water_resistance == "table":
            if not self.resistance_table:
                raise InputError("model option water_resistance = table needs resistance_table = a CSV path")
            load_resistance_table(self.resistance_table)
        self._check_hull()
        if self.buoyancy_centre == "centroid" and self.toe_draft != "touchdown":
            raise InputError(f"model option buoyancy_centre = centroid needs toe_draft = touchdown (got "
                             f"{self.toe_draft}): with the buoyancy behind the CG the rear axle would carry a "
                             "negative load at an Archimedes toe")

    def _check_hull(self) -> None:
        """``hull = mesh``: the options it needs, and the mesh read and checked (one-line errors)."""
        if self.hull != "mesh":
            if self.hull_mesh or self.hull_mesh_scale:
                raise InputError("model option hull_mesh/hull_mesh_scale is set but hull = coefficients: "
                                 "set hull = mesh")
            return
        for name, need in (("toe_contact", "first_contact"), ("buoyancy_centre", "centroid"),
                           ("transition_rolling", "consistent"), ("inertia", "once")):
            if getattr(self, name) != need:
                raise InputError(f"model option hull = mesh needs {name} = {need} (got {getattr(self, name)}): the "
                                 "mesh's slipway is built on the consistent model's transition")
        try:
            scale = float(self.hull_mesh_scale or 1.0)
        except ValueError:
            raise InputError(f"model option hull_mesh_scale = {self.hull_mesh_scale!r}: allowed a number in "
                             "(0, 1000]") from None
        if not 0.0 < scale <= 1e3:
            raise InputError(f"model option hull_mesh_scale = {scale:g}: allowed (0, 1000]")
        from .hull_mesh import HullMeshError
        from .slipway_mesh import options_hull, options_table

        try:
            options_table(self)
            if self.hull_vehicle:
                options_hull(self)
        except HullMeshError as exc:
            raise InputError(str(exc)) from None

    def replace(self, **changes: str) -> ModelOptions:
        """A copy with some options changed (validated)."""
        unknown = set(changes) - set(CHOICES) - set(FREE) - {"hull_vehicle"}
        if unknown:
            raise InputError(f"unknown model option(s) {', '.join(sorted(unknown))} "
                             f"(known: {', '.join([*CHOICES, *FREE])})")
        return dataclasses.replace(self, **changes)


CONSISTENT = ModelOptions()
PAPER = ModelOptions(
    transition_rolling="implemented", eq23_angle="theta", transition_density="printed",
    waterline_length="printed", wetted_surface_beam="consistent", transom="paper", wave_resistance="frozen",
    inertia="literal", toe_draft="fitted", water_draft="fixed", propeller_thrust="implemented",
    transition_traction="power_hyperbola", gradeability_traction="power_hyperbola", traction_limit="off",
    water_resistance="holtrop_mennen", holtrop_version="1984", wedge_volume="paper", buoyancy_centre="cg",
    propeller_immersion="afloat_full", toe_contact="none", motor_thermal="unlimited",
    motor_losses="constant", drivetrain="paper", driveline_losses="fitted",
    water="paper",
)
PRINTED = PAPER.replace(transition_rolling="printed", eq23_angle="printed", wetted_surface_beam="printed",
                        propeller_thrust="printed")
PRESETS: dict[str, ModelOptions] = {"consistent": CONSISTENT, "paper": PAPER, "printed": PRINTED}


def model_options(name: str) -> ModelOptions:
    """The preset called ``name`` (consistent, paper, printed)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise InputError(f"unknown model '{name}' (allowed: {', '.join(PRESETS)})") from None
