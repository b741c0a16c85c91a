"""Phase dynamics built from physics/: land, water and the slipway transition.

Each ``*_forces`` function maps a state (distance ``s`` m, speed ``v`` m/s) and the propulsive
forces (wheel force N, net propeller thrust N) to every named force, the acceleration ``accel``
(m/s2) and the powers; each ``*_envelope`` function gives the propulsive forces of the full motor
envelope (the paper's control law). Floats or CasADi symbols; the optimiser and the simulator
both use these, so what is optimised is what is replayed.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from .physics import land, propeller, slipway, water
from .physics.options import ModelOptions
from .physics.powertrain import envelope_wheel_force
from .physics.smooth import smax, smin

PHASES = ("land", "water", "transition")


def land_forces(v: Any, wheel_force: Any, vehicle: Any, grade_rad: Any, options: ModelOptions) -> dict[str, Any]:
    """Eqs (1)-(5): rolling, aerodynamic, grade and inertial resistance; axle loads; traction limit."""
    weight = vehicle.weight_N
    f_f = land.rolling_resistance(weight, vehicle.rolling_coefficient, grade_rad)
    f_w = land.aerodynamic_drag(v, vehicle.air_density_kg_m3, vehicle.drag_area_m2)
    f_i = land.grade_resistance(weight, grade_rad)
    n_f, n_r = land.axle_loads(weight, grade_rad, vehicle.front_axle_fraction, vehicle.cg_height_m,
                               vehicle.wheelbase_m)
    m_eff = vehicle.rotating_mass_factor * vehicle.mass_kg
    accel = (wheel_force - f_f - f_w - f_i) / m_eff
    return {"F_wheel": wheel_force, "F_f": f_f, "F_w": f_w, "F_i": f_i, "N_front": n_f, "N_rear": n_r,
            "F_traction_max": land.traction_limit(n_r, vehicle.friction), "accel": accel,
            "P_wheel": wheel_force * v, "P_dissipated": (f_f + f_w) * v}


def land_envelope(v: Any, vehicle: Any, grade_rad: Any, options: ModelOptions, eps: float = 0.0,
                  torque_cap: bool = True) -> Any:
    """Full-envelope wheel force (N) on land with peak power, capped by adhesion when it is on."""
    force = envelope_wheel_force(v, vehicle, vehicle.peak_power_W, torque_cap=torque_cap, eps=eps)
    if options.traction_limit == "on":
        _, n_r = land.axle_loads(vehicle.weight_N, grade_rad, vehicle.front_axle_fraction, vehicle.cg_height_m,
                                 vehicle.wheelbase_m)
        force = smin(force, land.traction_limit(n_r, vehicle.friction), eps)
    return force


def water_forces(v: Any, thrust: Any, vehicle: Any, options: ModelOptions) -> dict[str, Any]:
    """Eqs (8)-(11), (18): Holtrop-Mennen resistance of the level floating hull against the thrust."""
    hull = water.hull_afloat(vehicle, vehicle.hull_design_mass_kg if options.water_draft == "fixed" else None)
    transom = "paper" if options.transom == "paper" else "holtrop"
    r = water.holtrop_mennen(hull, v, vehicle.water_density_kg_m3, vehicle.kinematic_viscosity_m2_s,
                             vehicle.gravity_m_s2, transom=transom)
    accel = (thrust - r["R_T"]) / (vehicle.rotating_mass_factor * vehicle.mass_kg)
    out = {"thrust": thrust, "accel": accel, "draft": hull.draft_m, "P_thrust": thrust * v,
           "P_dissipated": r["R_T"] * v}
    out.update({k: r[k] for k in ("R_F", "R_W", "R_TR", "R_A", "R_T", "S")})
    return out


def water_envelope(v: Any, vehicle: Any, options: ModelOptions, eps: float = 0.0) -> dict[str, Any]:
    """Full-envelope propeller thrust (N) and shaft power (W) in water, per the thrust option."""
    if options.propeller_thrust == "open_water":
        return propeller.open_water_envelope(v, vehicle, vehicle.peak_power_W, eps)
    factor = (propeller.printed_ratio_factor(vehicle) if options.propeller_thrust == "printed"
              else vehicle.paper_water_thrust_factor)
    return propeller.ratio_thrust(v, vehicle, vehicle.rated_power_W, factor, eps)


def transition_forces(s: Any, v: Any, wheel_force: Any, thrust: Any, vehicle: Any, slipway_angle_rad: Any,
                      options: ModelOptions, eps: float = 0.0) -> dict[str, Any]:
    """Eqs (22)-(26) on a slipway of angle theta at distance ``s`` from the toe.

    Mechanical resistance F_c = F_f + F_i + k m a (rolling, buoyancy-corrected grade, inertia), the
    hydrodynamic resistance R, the axle loads and the traction limit, the acceleration (eq 26: with
    ``inertia="literal"`` the 1.05 m a inside F_res makes the effective mass (1 + 1.05) m) and the
    required power P_req = (F_c + R) v.
    """
    d_max = slipway.toe_draft(slipway_angle_rad, vehicle, options)
    d = slipway.draft(s, d_max, slipway_angle_rad, eps)
    hydro = slipway.transition_hydrodynamics(v, d, slipway_angle_rad, vehicle, options)
    weight = vehicle.weight_N
    buoy = hydro["buoyancy"]
    eq23 = math.radians(20.0) if options.eq23_angle == "printed" else slipway_angle_rad
    g = vehicle.gravity_m_s2
    on_wheels = smax(weight - buoy, 0.0, eps)
    if options.transition_rolling == "printed":
        f_f = vehicle.front_axle_fraction * g * vehicle.slipway_rolling_coefficient * ca.cos(eq23)
    elif options.transition_rolling == "implemented":
        f_f = land.rolling_resistance(vehicle.front_axle_fraction * weight, vehicle.slipway_rolling_coefficient,
                                      eq23)
    else:
        f_f = land.rolling_resistance(on_wheels, vehicle.slipway_rolling_coefficient, slipway_angle_rad)
    grade_angle = eq23 if options.transition_rolling != "consistent" else slipway_angle_rad
    f_i = land.grade_resistance(weight - buoy, grade_angle)
    n_f, n_r = land.axle_loads(on_wheels, slipway_angle_rad, vehicle.front_axle_fraction, vehicle.cg_height_m,
                               vehicle.wheelbase_m)
    m = vehicle.mass_kg
    if options.inertia == "literal":
        k = vehicle.paper_inertia_factor
        m_eff = (1.0 + k) * m
    else:
        k = vehicle.rotating_mass_factor
        m_eff = k * m
    accel = (wheel_force + thrust - f_f - f_i - hydro["R"]) / m_eff
    f_c = f_f + f_i + k * m * accel
    out = {"draft": d, "d_max": d_max, "F_wheel": wheel_force, "thrust": thrust, "F_f": f_f, "F_i": f_i,
           "F_c": f_c, "N_front": n_f, "N_rear": n_r, "F_traction_max": land.traction_limit(n_r, vehicle.friction),
           "accel": accel, "P_req": (f_c + hydro["R"]) * v, "P_wheel": wheel_force * v,
           "P_dissipated": (f_f + hydro["R_F"] + hydro["R_W"] + hydro["R_TR"] + hydro["R_A"]) * v,
           "P_grade": f_i * v}
    out.update(hydro)
    return out


def transition_envelope(s: Any, v: Any, vehicle: Any, slipway_angle_rad: Any, options: ModelOptions,
                        eps: float = 0.0) -> Any:
    """Full-envelope wheel force (N) on the slipway.

    ``power_hyperbola`` (the paper's tables): n_t P_rated / u with no torque cap; ``envelope``: the
    motor envelope at peak power, capped by mu N_rear when the traction limit is on.
    """
    if options.transition_traction == "power_hyperbola":
        force = envelope_wheel_force(v, vehicle, vehicle.rated_power_W, torque_cap=False)
    else:
        force = envelope_wheel_force(v, vehicle, vehicle.peak_power_W, torque_cap=True, eps=eps)
    if options.traction_limit == "on":
        f = transition_forces(s, v, 0.0, 0.0, vehicle, slipway_angle_rad, options, eps)
        force = smin(force, f["F_traction_max"], eps)
    return force

