"""Water-to-land transition on a slipway, eqs (22)-(26): geometry, buoyancy, axle loads, hydrodynamic drag.

The distance ``s`` (m) runs along the slipway; ``s = 0`` is the toe, where the rear (driven) wheels touch
the ramp and the vehicle lies parallel to it. From there the immersed hull is the paper's wedge: stern
draft d(s) = max(0, d_max - s sin(theta)), waterline length L_wl = d/tan(theta) (printed: d/sin(theta)),
beam B_wl(d) = B + 2 (d - d_TK) tan(beta). Model options (:mod:`hepsopt.physics.options`):

- ``wedge_volume``: ``paper`` V = C_B B_wl L_wl d (the level hull's C_B); ``prism`` V = 1/2 B_wl L_wl d,
  the triangular prism of depth d and waterline length d/tan(theta) (C_B = 0.5 on its box).
- ``buoyancy_centre``: ``cg`` (the buoyancy acts through the centre of gravity and only scales the axle
  loads); ``centroid`` (it acts at the wedge's centroid, L_wl/3 forward of the stern, behind the CG, and the
  axle loads follow from moments about the rear contact).
- ``toe_draft``: the paper's fitted d_max, Archimedes (buoyancy = weight), or ``touchdown``: the stern
  draft at which the moment balance puts zero load on the rear axle, so the rear wheels just touch.
- ``toe_contact``: ``none`` (the transition starts on the wedge) or ``first_contact``: before the toe the
  front wheels meet the ramp while the hull floats level (s = -s_p, the water phase's end), and over the
  pitch-up -s_p < s < 0 the front wheels climb while the rear floats (no load on the driven axle) and
  the hull trims from level to theta. The immersed geometry (stern draft, volume, waterline length,
  wetted area, sections) and the trim pass from the floating hull's to the toe wedge's by a C2 smoothstep in s
  (so the grade force, which follows the trim's rate, is C1 where the pitch-up meets the water and the wedge), and
  the hydrodynamics are the water phase's resistance model on that immersed hull, so draft, buoyancy,
  every resistance term and the propeller's immersion are continuous where the phases meet.

Floats or CasADi symbols; SI units.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from ..vehicle import NAMES, Vehicle
from . import land, slipway_mesh, water
from .options import ModelOptions
from .ranges import Range, outputs
from .smooth import select, smax

#: eq (25)'s S_BH beam term as printed (the other terms use C_M*B = 1.701)
PRINTED_SBH_BEAM_M = 1.5043
#: the paper's reference case for its toe-draft law
PAPER_REFERENCE_MASS_KG = 860.0
PAPER_REFERENCE_ANGLE_RAD = math.radians(20.0)
#: draft floor that keeps d^-0.7 finite at full emergence (m)
_D_FLOOR = 1e-9

#: The wedge model: a flat bottom lying on the ramp and a still, level water surface; the paper studies
#: 10-20 deg and calls 20 deg "the maximum practical slipway angle" (sec. 3.1); the wedge must fit the hull.
SLIPWAY_RANGES: tuple[Range, ...] = (
    Range("slipway_wedge", "angle_deg", 1.0, 20.0, "paper sec. 3.1/3.3: 10-20 deg studied, 20 deg the practical "
          "maximum; steeper ramps meet the bow and the approach angle first"),
    Range("slipway_wedge", "L_wl/L_hull", 0.0, 1.0, "the wedge's waterline d/tan(theta) must fit the hull's length"),
)


def transition_density(vehicle: Any, options: ModelOptions) -> Any:
    """Water density of the transition model (kg/m3): the paper's 1000 or the vehicle's 1025."""
    if options.transition_density == "printed" and options.toe_contact == "none":
        return vehicle.paper_density_kg_m3
    return vehicle.water_density_kg_m3


def waterline_length(draft_m: Any, slipway_angle_rad: Any, options: ModelOptions) -> Any:
    """Waterline length of the wedge (m): d/tan(theta), or d/sin(theta) as printed."""
    if options.waterline_length == "printed" and options.toe_contact == "none":
        return draft_m / ca.sin(slipway_angle_rad)
    return draft_m / ca.tan(slipway_angle_rad)


def waterline_beam(draft_m: Any, vehicle: Any) -> Any:
    """B_wl(d) = B + 2 (d - d_TK) tan(beta), d_TK the level floating draft at the design mass (m)."""
    return smax(vehicle.hull_beam_m + 2.0 * (draft_m - water.design_draft_m(vehicle)) * ca.tan(vehicle.side_flare_rad),
                0.05 * vehicle.hull_beam_m)


def _volume_factor(vehicle: Any, options: ModelOptions) -> Any:
    """V_c / (B_wl L_wl d): the level hull's C_B (paper) or 1/2 (a triangular prism)."""
    return 0.5 if options.wedge_volume == "prism" else vehicle.block_coefficient


def displaced_volume(draft_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions) -> Any:
    """V_c of the wedge (m3): C_B B_wl L_wl d (the paper: 1.18048 d^2/sin(theta)) or 1/2 B_wl L_wl d."""
    return (_volume_factor(vehicle, options) * waterline_beam(draft_m, vehicle)
            * waterline_length(draft_m, slipway_angle_rad, options) * draft_m)


def rear_overhang_arm(slipway_angle_rad: Any, vehicle: Any) -> Any:
    """Horizontal distance (m) from the rear wheels' contact to the stern's keel, on the ramp (positive aft).

    The stern's keel sits ``rear_overhang_m`` behind the rear axle and ``ground_clearance_m`` above the ramp.
    """
    return (vehicle.rear_overhang_m * ca.cos(slipway_angle_rad)
            + vehicle.ground_clearance_m * ca.sin(slipway_angle_rad))


def buoyancy_arm(draft_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions) -> Any:
    """Horizontal lever arm (m, forward of the rear contact) of the wedge's centre of buoyancy.

    The wedge is a triangle of depth d at the stern and waterline length L_wl: its centroid lies L_wl/3
    forward of the stern.
    """
    return waterline_length(draft_m, slipway_angle_rad, options) / 3.0 - rear_overhang_arm(slipway_angle_rad,
                                                                                            vehicle)


def _cg_arm(slipway_angle_rad: Any, vehicle: Any) -> Any:
    """Horizontal lever arm (m) of the weight about the rear contact on the ramp: x_G cos - h sin."""
    x_g = vehicle.front_axle_fraction * vehicle.wheelbase_m
    return x_g * ca.cos(slipway_angle_rad) - vehicle.cg_height_m * ca.sin(slipway_angle_rad)


def axle_loads(weight_N: Any, buoyancy_N: Any, draft_m: Any, slipway_angle_rad: Any, vehicle: Any,  # noqa: N803
               options: ModelOptions, eps: float = 0.0) -> tuple[Any, Any]:
    """(front, rear) normal loads (N) on the ramp with the buoyancy ``buoyancy_N``.

    ``cg``: the buoyancy acts through the CG, ``N = (W - B)`` split as on a dry grade
    (:func:`hepsopt.physics.land.axle_loads`). ``centroid``: moments about the rear contact,
    ``N_f L = W (x_G cos - h sin) - B a_B`` (a_B the wedge centroid's arm), ``N_r = (W - B) cos - N_f``.
    """
    on_wheels = smax(weight_N - buoyancy_N, 0.0, eps)
    if options.buoyancy_centre == "cg":
        return land.axle_loads(on_wheels, slipway_angle_rad, vehicle.front_axle_fraction, vehicle.cg_height_m,
                               vehicle.wheelbase_m)
    a_b = buoyancy_arm(draft_m, slipway_angle_rad, vehicle, options)
    front = (weight_N * _cg_arm(slipway_angle_rad, vehicle) - buoyancy_N * a_b) / vehicle.wheelbase_m
    return front, on_wheels * ca.cos(slipway_angle_rad) - front


def toe_draft(slipway_angle_rad: Any, vehicle: Any, options: ModelOptions, iterations: int = 8) -> Any:
    """Stern draft at the slipway toe d_max (m), eq (22) with phi = 0: :func:`toe_draft_expression`, which a
    symbolic angle or vehicle gets through one CasADi Function per model (built once: its unrolled Newton steps cost
    0.04 s of Python a time, and building the egress phases asks for it 15 times)."""
    fields = [getattr(vehicle, n) for n in NAMES]
    if not any(isinstance(v, ca.SX | ca.MX) for v in [slipway_angle_rad, *fields]):
        return toe_draft_expression(slipway_angle_rad, vehicle, options, iterations)
    return _toe_draft_function(options, iterations)(slipway_angle_rad, ca.vertcat(*fields))


@functools.lru_cache(maxsize=32)
def _toe_draft_function(options: ModelOptions, iterations: int) -> ca.Function:
    """:func:`toe_draft_expression` as a Function of (angle rad, the vehicle's fields in schema order)."""
    angle, q = ca.SX.sym("slipway_angle_rad"), ca.SX.sym("vehicle", len(NAMES))
    return ca.Function("toe_draft", [angle, q], [toe_draft_expression(angle, Vehicle.from_vector(q), options,
                                                                      iterations)])


def toe_draft_expression(slipway_angle_rad: Any, vehicle: Any, options: ModelOptions, iterations: int = 8) -> Any:
    """Stern draft at the slipway toe d_max (m), eq (22) with phi = 0.

    ``fitted``: the paper's values, d_ref (m/860)^a (sin(theta)/sin 20)^b (0.685 m quoted at 860 kg, 20 deg);
    ``archimedes``: rho g V_c(d) = m g (Newton on the flared wedge; closed form for beta = 0);
    ``touchdown``: the rear axle's load is zero, ``B(d) (cos - a_B(d)/L) = W (cos - a_G/L)`` (Newton from the
    draft whose buoyancy carries the static rear share; with ``buoyancy_centre = cg`` it is Archimedes').
    ``iterations`` Newton steps for touchdown (half as many for Archimedes): converged to round-off wherever the
    toe wedge fits the hull (checked for 3-45 deg, 300-3000 kg, 0-20 deg flare); an NLP evaluates them symbolically.
    """
    if options.toe_draft == "fitted":
        return (vehicle.paper_toe_draft_m
                * (vehicle.mass_kg / PAPER_REFERENCE_MASS_KG) ** vehicle.paper_toe_draft_mass_exponent
                * (ca.sin(slipway_angle_rad) / math.sin(PAPER_REFERENCE_ANGLE_RAD))
                ** vehicle.paper_toe_draft_angle_exponent)
    rho = transition_density(vehicle, options)
    k = waterline_length(1.0, slipway_angle_rad, options)  # L_wl per metre of draft
    kappa, b0, tb = _volume_factor(vehicle, options), vehicle.hull_beam_m, ca.tan(vehicle.side_flare_rad)
    d_design = water.design_draft_m(vehicle)
    target = vehicle.mass_kg / (rho * kappa * k)  # = B_wl(d) d^2 at Archimedes
    d = ca.sqrt(target / b0)  # exact for vertical sides (beta = 0)
    for _ in range(iterations // 2):
        beam = b0 + 2.0 * (d - d_design) * tb
        d = d - (beam * d**2 - target) / (2.0 * tb * d**2 + 2.0 * beam * d)
    if options.toe_draft == "archimedes" or options.buoyancy_centre == "cg":
        return d
    c, lwb = ca.cos(slipway_angle_rad), vehicle.wheelbase_m
    weight = vehicle.mass_kg * vehicle.gravity_m_s2
    rhs = weight * (c - _cg_arm(slipway_angle_rad, vehicle) / lwb)
    g = vehicle.gravity_m_s2
    back = rear_overhang_arm(slipway_angle_rad, vehicle)
    d = d * ca.sqrt(smax(1.0 - _cg_arm(slipway_angle_rad, vehicle) / (lwb * c), 0.05))
    for _ in range(iterations):
        beam = b0 + 2.0 * (d - d_design) * tb
        buoy = rho * g * kappa * beam * k * d**2
        lever = c - (k * d / 3.0 - back) / lwb
        f = buoy * lever - rhs
        df = rho * g * kappa * k * (beam * 2.0 * d + 2.0 * tb * d**2) * lever - buoy * k / (3.0 * lwb)
        d = d - f / df
    return d


def pitch_up_distance(slipway_angle_rad: Any, vehicle: Any, options: ModelOptions, draft_at_toe_m: Any = None) -> Any:
    """s_p (m): how far the front wheels climb from first contact (hull level, afloat) to the toe.

    At first contact the front wheels touch the ramp ``ground_clearance_m`` below the floating keel (draft
    T0); at the toe the vehicle lies on the ramp with the stern's keel at depth d_max, the front contact
    ``rear_overhang_m + wheelbase_m`` further up: s_p = (T0 - d_max + c (1 - cos))/sin + x_r + L_wb.
    Zero without ``first_contact``. ``draft_at_toe_m``: d_max when already known.
    """
    if options.toe_contact != "first_contact":
        return 0.0 * slipway_angle_rad
    t0 = water.hull_afloat(vehicle).draft_m
    d_toe = toe_draft(slipway_angle_rad, vehicle, options) if draft_at_toe_m is None else draft_at_toe_m
    c = vehicle.ground_clearance_m
    return ((t0 - d_toe + c * (1.0 - ca.cos(slipway_angle_rad))) / ca.sin(slipway_angle_rad)
            + vehicle.rear_overhang_m + vehicle.wheelbase_m)


@dataclass(frozen=True)
class Toe:
    """What a slipway's toe fixes, for one angle, vehicle and model: the stern draft there (m), the pitch-up
    distance before it (m, 0 without ``first_contact``) and the level floating draft (m). Computed once
    (:func:`toe`) and passed to the functions of a point on the slipway, so an NLP evaluates it once."""

    draft_m: Any
    pitch_up_m: Any
    floating_draft_m: Any


def toe(slipway_angle_rad: Any, vehicle: Any, options: ModelOptions) -> Toe:
    """The :class:`Toe` of a slipway."""
    d_toe = toe_draft(slipway_angle_rad, vehicle, options)
    return Toe(d_toe, pitch_up_distance(slipway_angle_rad, vehicle, options, d_toe),
               water.hull_afloat(vehicle).draft_m)


def draft(distance_m: Any, draft_at_toe_m: Any, slipway_angle_rad: Any, eps: float = 0.0) -> Any:
    """d(s) = max(0, d_max - s sin(theta)) (m) on the wedge (s >= 0); smoothed by ``eps`` (m) in an NLP."""
    return smax(draft_at_toe_m - distance_m * ca.sin(slipway_angle_rad), 0.0, eps)


def _smoothstep(w: Any) -> Any:
    """The C2 smoothstep 10 w^3 - 15 w^4 + 6 w^5 (0 and 1 with zero first and second derivatives at the ends)."""
    return w**3 * (10.0 + w * (6.0 * w - 15.0))


def pitch_up_weight(distance_m: Any, at_toe: Toe, options: ModelOptions) -> Any:
    """Share (0 to 1, C2 smoothstep) of the way from the floating hull to the toe wedge at ``distance_m`` (m).

    1 at and after the toe (s >= 0), 0 at first contact s = -s_p and before.
    """
    if options.toe_contact != "first_contact":
        return 1.0 + 0.0 * distance_m
    s_p = smax(at_toe.pitch_up_m, 1e-3)
    w = (distance_m + s_p) / s_p
    return select(w >= 1.0, 1.0 + 0.0 * w, select(w <= 0.0, 0.0 * w, _smoothstep(w)))


def _pitch_up_weight_rate(distance_m: Any, at_toe: Toe, options: ModelOptions) -> Any:
    """d(w)/ds (1/m) of :func:`pitch_up_weight`: 30 w^2 (1 - w)^2 / s_p inside the pitch-up, 0 outside."""
    if options.toe_contact != "first_contact":
        return 0.0 * distance_m
    s_p = smax(at_toe.pitch_up_m, 1e-3)
    w = (distance_m + s_p) / s_p
    return select(w >= 1.0, 0.0 * w, select(w <= 0.0, 0.0 * w, 30.0 * (w * (1.0 - w)) ** 2 / s_p))


def trim(distance_m: Any, slipway_angle_rad: Any, at_toe: Toe, options: ModelOptions) -> Any:
    """The hull's trim (rad, bow up) at ``distance_m``: level at first contact, theta from the toe on, and
    theta w(s) over the pitch-up (the share the immersed geometry passes from the floating hull to the wedge)."""
    return slipway_angle_rad * pitch_up_weight(distance_m, at_toe, options)


def body_point_height(distance_m: Any, x_m: Any, z_m: Any, slipway_angle_rad: Any, vehicle: Any, at_toe: Toe,
                      options: ModelOptions) -> Any:
    """Height (m, above the toe's rear contact) of the point of the rigid vehicle ``x_m`` forward of the rear
    axle's contact and ``z_m`` above the wheels' ground line, at ``distance_m`` along the slipway.

    The front wheels are on the ramp ``s + L_wb`` up from the toe and the body trims by :func:`trim` about them:
    ``z = (s + L_wb) sin(theta) - (L_wb - x) sin(phi) + z cos(phi)``; from the toe on (phi = theta) the point
    rises with the ramp, ``sin(theta)`` a metre."""
    phi = trim(distance_m, slipway_angle_rad, at_toe, options)
    wb = vehicle.wheelbase_m
    return (distance_m + wb) * ca.sin(slipway_angle_rad) - (wb - x_m) * ca.sin(phi) + z_m * ca.cos(phi)


def body_point_rise_rate(distance_m: Any, x_m: Any, z_m: Any, slipway_angle_rad: Any, vehicle: Any, at_toe: Toe,
                         options: ModelOptions) -> Any:
    """d/ds of :func:`body_point_height` (m/m): ``sin(theta) - ((L_wb - x) cos(phi) + z sin(phi)) theta dw/ds``."""
    phi = trim(distance_m, slipway_angle_rad, at_toe, options)
    dphi = slipway_angle_rad * _pitch_up_weight_rate(distance_m, at_toe, options)
    return ca.sin(slipway_angle_rad) - ((vehicle.wheelbase_m - x_m) * ca.cos(phi) + z_m * ca.sin(phi)) * dphi


def cg_body_position(vehicle: Any) -> tuple[Any, Any]:
    """(x, z) of the centre of gravity (m): ``front_axle_fraction`` of the wheelbase forward of the rear axle
    (the static axle loads), ``cg_height_m`` above the ground line."""
    return vehicle.front_axle_fraction * vehicle.wheelbase_m, vehicle.cg_height_m


def buoyancy_body_position(distance_m: Any, draft_m: Any, slipway_angle_rad: Any, vehicle: Any, at_toe: Toe,
                           options: ModelOptions) -> tuple[Any, Any]:
    """(x, z) of the centre of buoyancy in the vehicle's frame (m, as :func:`body_point_height`).

    ``buoyancy_centre = cg``: the CG. ``centroid``: on the wedge the triangle's centroid, ``L_wl/3`` forward of
    the stern and a third of the stern draft above the keel; afloat level, under the CG (the floating
    equilibrium) at Morrish's ``KB = T (5/6 - C_B/(3 C_WP))`` above the keel; over the pitch-up the two blended
    with the immersed geometry's share ``w(s)``."""
    x_g, z_g = cg_body_position(vehicle)
    if options.buoyancy_centre == "cg":
        return x_g + 0.0 * distance_m, z_g + 0.0 * distance_m
    keel = vehicle.ground_clearance_m
    draft_m = select(distance_m >= 0.0, draft_m, at_toe.draft_m)  # over the pitch-up, the wedge it passes to
    x_wedge = waterline_length(draft_m, slipway_angle_rad, options) / 3.0 - vehicle.rear_overhang_m
    z_wedge = keel + draft_m * ca.cos(slipway_angle_rad) / 3.0
    t0 = at_toe.floating_draft_m
    z_float = keel + t0 * (5.0 / 6.0 - vehicle.block_coefficient / (3.0 * vehicle.waterplane_coefficient))
    w = pitch_up_weight(distance_m, at_toe, options)
    return (1.0 - w) * x_g + w * x_wedge, (1.0 - w) * z_float + w * z_wedge


def stern_depth(distance_m: Any, slipway_angle_rad: Any, at_toe: Toe, options: ModelOptions) -> Any:
    """Signed depth of the stern's keel below the water (m) at ``distance_m`` along the slipway.

    Negative once the hull has left the water (the propeller, which may hang below the keel, can still dip).
    """
    on_wedge = at_toe.draft_m - distance_m * ca.sin(slipway_angle_rad)
    if options.toe_contact != "first_contact":
        return on_wedge
    w = pitch_up_weight(distance_m, at_toe, options)
    return select(distance_m >= 0.0, on_wedge, (1.0 - w) * at_toe.floating_draft_m + w * at_toe.draft_m)


def _paper_hydrodynamics(speed: Any, draft_m: Any, slipway_angle_rad: Any, vehicle: Any,
                         options: ModelOptions) -> dict[str, Any]:
    """Eqs (24)-(25) with the errata options (the transition's own resistance formulas)."""
    d = draft_m + _D_FLOOR
    rho = transition_density(vehicle, options)
    g = vehicle.gravity_m_s2
    L = waterline_length(d, slipway_angle_rad, options)
    B = waterline_beam(d, vehicle)
    volume = _volume_factor(vehicle, options) * B * L * d
    beam_term = PRINTED_SBH_BEAM_M if options.wetted_surface_beam == "printed" else vehicle.midship_coefficient * B
    S = L * (2.0 * d + beam_term) * ca.sqrt(1.0 + 0.5 * vehicle.waterplane_coefficient)
    area_m = vehicle.midship_coefficient * B * d
    v2 = speed**2
    form = 0.93 + vehicle.transition_form_factor_coeff * (B / L) ** 1.06806 * (d / L) ** 0.46106 * (
        L**3 / (vehicle.block_coefficient * B * L * d)) ** 0.36486
    r_f = 0.5 * rho * vehicle.transition_friction_cf * S * v2 * form
    r_a = 0.5 * rho * vehicle.transition_correlation_ca * S * v2
    if options.wave_resistance == "frozen":
        wave = vehicle.transition_wave_factor
    else:
        hull = water.hull_afloat(vehicle)
        wave = water.wave_speed_factor(hull, water.froude_number(speed, hull.length_m, g), options.holtrop_version)
    r_w = rho * g * volume * wave
    c6 = 1.0 if options.transom == "paper" else water.transom_c6(speed, area_m, B, vehicle.waterplane_coefficient)
    r_tr = 0.5 * rho * c6 * area_m * v2
    return {"L_wl": L, "B_wl": B, "V_c": volume, "S": S, "A_M": area_m, "buoyancy": rho * g * volume,
            "R_F": r_f, "R_W": r_w, "R_TR": r_tr, "R_A": r_a, "R": r_f + r_w + r_tr + r_a}


def wedge_hull(draft_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions) -> water.ImmersedHull:
    """The immersed wedge at stern draft ``draft_m`` as an :class:`~hepsopt.physics.water.ImmersedHull`.

    Waterline L_wl = d/tan(theta); volume per ``wedge_volume``; wetted area the bottom L_wl B_wl plus the two
    triangular sides L_wl d; the deepest section (the stern) C_M B_wl d faces the flow; the immersed transom
    area scales with the stern draft, A_T d / T_design. The level hull's regressions (1 + k1, C_A, the
    wave factor) serve it.
    """
    d = draft_m + _D_FLOOR
    L = waterline_length(d, slipway_angle_rad, options)
    B = waterline_beam(d, vehicle)
    return water.ImmersedHull(
        length_m=L, beam_m=B, draft_m=d, volume_m3=_volume_factor(vehicle, options) * B * L * d,
        wetted_area_m2=L * (B + d), section_area_m2=vehicle.midship_coefficient * B * d,
        transom_area_m2=vehicle.transom_area_m2 * d / water.design_draft_m(vehicle),
        form=water.level_hull(vehicle, options).form)


def transition_hydrodynamics(speed: Any, draft_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions,
                             distance_m: Any = 0.0, at_toe: Toe | None = None) -> dict[str, Any]:
    """Buoyancy and hydrodynamic resistance on the slipway at ``distance_m`` (m), per ``toe_contact``.

    Returns geometry (``L_wl``, ``B_wl``, ``V_c``, ``S``, ``A_M``), ``buoyancy`` (N), the resistance
    components (``R_F`` with form factor, ``R_W``, ``R_TR``, ``R_A``, and with ``first_contact`` every term of
    the water model) and their sum ``R`` (N). With ``toe_contact = none`` and the paper options this is eq (25):
    ``V^2 d [850.5 + (2.34 d + 1.99)/sin(theta) (1.702 + 2.343 sin^0.8/d^0.7)] + 267 d^2/sin(theta)``.
    """
    if options.toe_contact != "first_contact":
        return _paper_hydrodynamics(speed, draft_m, slipway_angle_rad, vehicle, options)
    at_toe = toe(slipway_angle_rad, vehicle, options) if at_toe is None else at_toe
    toe_hull = wedge_hull(at_toe.draft_m, slipway_angle_rad, vehicle, options)
    floating = water.level_hull(vehicle, options)
    w = pitch_up_weight(distance_m, at_toe, options)
    pitching = water.ImmersedHull.blend(floating, toe_hull, w)
    hull = water.ImmersedHull.choose(distance_m >= 0.0, wedge_hull(draft_m, slipway_angle_rad, vehicle, options),
                                     pitching)
    rho, g = vehicle.water_density_kg_m3, vehicle.gravity_m_s2
    out = water.hull_resistance(hull, speed, vehicle, options)
    out.update({"L_wl": hull.length_m, "B_wl": hull.beam_m, "V_c": hull.volume_m3, "S": hull.wetted_area_m2,
                "A_M": hull.section_area_m2, "buoyancy": rho * g * hull.volume_m3, "R": out["R_T"]})
    return out


def toe_wedge_ratio(draft_at_toe_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions) -> Any:
    """The toe wedge's waterline length over the hull's (the wedge model needs it <= 1)."""
    return waterline_length(draft_at_toe_m, slipway_angle_rad, options) / vehicle.hull_waterline_length_m


def validity_quantities(distance_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions,
                        draft_at_toe_m: Any) -> dict:
    """The slipway model's validity outputs: the angle (deg) and the toe wedge's waterline over the hull length."""
    ratio = toe_wedge_ratio(draft_at_toe_m, slipway_angle_rad, vehicle, options)
    return outputs(SLIPWAY_RANGES, {"angle_deg": slipway_angle_rad * (180.0 / math.pi) + 0.0 * distance_m,
                                    "L_wl/L_hull": ratio + 0.0 * distance_m})


def hull_toe_draft(slipway_angle_rad: Any, vehicle: Any, options: Any) -> Any:
    """The deepest draft at the toe (m) of either hull: the mesh's or the wedge's d_max."""
    if options.hull == "mesh":
        return slipway_mesh.mesh_toe(slipway_angle_rad, slipway_mesh.options_hull(options)).draft_m
    return toe_draft(slipway_angle_rad, vehicle, options)


def hull_stern_depth(distance_m: Any, slipway_angle_rad: Any, vehicle: Any, options: Any) -> Any:
    """The stern keel's depth (m) at ``distance_m`` along the slipway with either hull (the propeller's reference)."""
    if options.hull == "mesh":
        hull = slipway_mesh.options_hull(options)
        return slipway_mesh.stern_depth(distance_m, slipway_angle_rad, vehicle, hull,
                                        slipway_mesh.mesh_toe(slipway_angle_rad, hull))
    return stern_depth(distance_m, slipway_angle_rad, toe(slipway_angle_rad, vehicle, options), options)
