"""Water-to-land transition on a slipway, eqs (22)-(26): geometry, buoyancy, hydrodynamic drag.

The immersed hull on the slipway is the paper's wedge: draft d(s) = max(0, d_max - s sin(theta)),
waterline length L_wl = d/tan(theta) (printed: d/sin(theta)), beam B_wl(d) = B + 2 (d - d_TK) tan(beta),
displaced volume V_c = C_B B_wl L_wl d, wetted surface S = L_wl (2 d + C_M B_wl) sqrt(1 + C_WP/2),
midship (deep-end) section A_M = C_M B_wl d. Floats or CasADi symbols; SI units.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from .options import ModelOptions
from .smooth import smax
from .water import froude_number, hull_afloat, transom_c6, wave_speed_factor

#: eq (25)'s S_BH beam term as printed (the other terms use C_M*B = 1.701)
PRINTED_SBH_BEAM_M = 1.5043
#: the paper's reference case for its toe-draft law
PAPER_REFERENCE_MASS_KG = 860.0
PAPER_REFERENCE_ANGLE_RAD = math.radians(20.0)
#: draft floor that keeps d^-0.7 finite at full emergence (m)
_D_FLOOR = 1e-9


def transition_density(vehicle: Any, options: ModelOptions) -> Any:
    """Water density of the transition model (kg/m3): the paper's 1000 or the vehicle's 1025."""
    return vehicle.paper_density_kg_m3 if options.transition_density == "printed" else vehicle.water_density_kg_m3


def waterline_length(draft_m: Any, slipway_angle_rad: Any, options: ModelOptions) -> Any:
    """Waterline length of the wedge (m): d/tan(theta), or d/sin(theta) as printed."""
    if options.waterline_length == "printed":
        return draft_m / ca.sin(slipway_angle_rad)
    return draft_m / ca.tan(slipway_angle_rad)


def waterline_beam(draft_m: Any, vehicle: Any) -> Any:
    """B_wl(d) = B + 2 (d - d_TK) tan(beta), d_TK the level floating draft (m)."""
    design_draft = hull_afloat(vehicle, vehicle.hull_design_mass_kg).draft_m
    return smax(vehicle.hull_beam_m + 2.0 * (draft_m - design_draft) * ca.tan(vehicle.side_flare_rad),
                0.05 * vehicle.hull_beam_m)


def displaced_volume(draft_m: Any, slipway_angle_rad: Any, vehicle: Any, options: ModelOptions) -> Any:
    """V_c = C_B B_wl L_wl d (m3); with the paper's constants 1.18048 d^2 / sin(theta)."""
    return (vehicle.block_coefficient * waterline_beam(draft_m, vehicle)
            * waterline_length(draft_m, slipway_angle_rad, options) * draft_m)


def toe_draft(slipway_angle_rad: Any, vehicle: Any, options: ModelOptions, iterations: int = 8) -> Any:
    """Draft at the slipway toe d_max (m), eq (22) with phi = 0.

    ``fitted``: the paper's values, d_ref (m/860)^a (sin(theta)/sin 20)^b (0.685 m quoted at 860 kg, 20 deg);
    ``archimedes``: rho V_c(d) = m solved for d (Newton on the flared wedge; closed form for beta = 0).
    """
    if options.toe_draft == "fitted":
        return (vehicle.paper_toe_draft_m
                * (vehicle.mass_kg / PAPER_REFERENCE_MASS_KG) ** vehicle.paper_toe_draft_mass_exponent
                * (ca.sin(slipway_angle_rad) / math.sin(PAPER_REFERENCE_ANGLE_RAD))
                ** vehicle.paper_toe_draft_angle_exponent)
    rho = transition_density(vehicle, options)
    k = waterline_length(1.0, slipway_angle_rad, options)  # L_wl per metre of draft
    cb, b0, tb = vehicle.block_coefficient, vehicle.hull_beam_m, ca.tan(vehicle.side_flare_rad)
    d_design = hull_afloat(vehicle, vehicle.hull_design_mass_kg).draft_m
    target = vehicle.mass_kg / (rho * cb * k)  # = B_wl(d) d^2
    d = ca.sqrt(target / b0)  # exact for vertical sides (beta = 0)
    for _ in range(iterations):
        beam = b0 + 2.0 * (d - d_design) * tb
        d = d - (beam * d**2 - target) / (2.0 * tb * d**2 + 2.0 * beam * d)
    return d


def draft(distance_m: Any, draft_at_toe_m: Any, slipway_angle_rad: Any, eps: float = 0.0) -> Any:
    """d(s) = max(0, d_max - s sin(theta)) (m); smoothed by ``eps`` (m) in an NLP."""
    return smax(draft_at_toe_m - distance_m * ca.sin(slipway_angle_rad), 0.0, eps)


def transition_hydrodynamics(speed: Any, draft_m: Any, slipway_angle_rad: Any, vehicle: Any,
                             options: ModelOptions) -> dict[str, Any]:
    """Buoyancy and hydrodynamic resistance on the slipway, eqs (24)-(25), with the errata options.

    Returns geometry (``L_wl``, ``B_wl``, ``V_c``, ``S``, ``A_M``), ``buoyancy`` (N), the resistance
    components ``R_F`` (with form factor), ``R_W``, ``R_TR``, ``R_A`` and their sum ``R`` (N).
    With the paper options and the packaged constants this is eq (25):
    ``V^2 d [850.5 + (2.34 d + 1.99)/sin(theta) (1.702 + 2.343 sin^0.8/d^0.7)] + 267 d^2/sin(theta)``.
    """
    d = draft_m + _D_FLOOR
    rho = transition_density(vehicle, options)
    g = vehicle.gravity_m_s2
    L = waterline_length(d, slipway_angle_rad, options)
    B = waterline_beam(d, vehicle)
    volume = vehicle.block_coefficient * B * L * d
    beam_term = PRINTED_SBH_BEAM_M if options.wetted_surface_beam == "printed" else vehicle.midship_coefficient * B
    S = L * (2.0 * d + beam_term) * ca.sqrt(1.0 + 0.5 * vehicle.waterplane_coefficient)
    area_m = vehicle.midship_coefficient * B * d
    v2 = speed**2
    form = 0.93 + vehicle.transition_form_factor_coeff * (B / L) ** 1.06806 * (d / L) ** 0.46106 * (
        L**3 / volume) ** 0.36486
    r_f = 0.5 * rho * vehicle.transition_friction_cf * S * v2 * form
    r_a = 0.5 * rho * vehicle.transition_correlation_ca * S * v2
    if options.wave_resistance == "frozen":
        wave = vehicle.transition_wave_factor
    else:
        hull = hull_afloat(vehicle)
        wave = wave_speed_factor(hull, froude_number(speed, hull.length_m, g))
    r_w = rho * g * volume * wave
    c6 = 1.0 if options.transom == "paper" else transom_c6(speed, area_m, B, vehicle.waterplane_coefficient)
    r_tr = 0.5 * rho * c6 * area_m * v2
    return {"L_wl": L, "B_wl": B, "V_c": volume, "S": S, "A_M": area_m, "buoyancy": rho * g * volume,
            "R_F": r_f, "R_W": r_w, "R_TR": r_tr, "R_A": r_a, "R": r_f + r_w + r_tr + r_a}
