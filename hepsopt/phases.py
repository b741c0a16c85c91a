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

from .physics import land, propeller, slipway, slipway_mesh, validity, water
from .physics.options import ModelOptions
from .physics.powertrain import envelope_wheel_force
from .physics.smooth import select, smax, smin

PHASES = ("land", "water", "transition")
#: width (N) of the smoothed max(N_rear, 0) in the slipway's traction limit: 0.1 % of the weight, so an
#: unloaded rear axle still "transmits" mu x 5 N, a negligible force that keeps the traction row of an NLP
#: apart from the wheel torque's zero bound where the rear wheels touch down (two active rows on one
#: variable make IPOPT's step singular)
TRACTION_ONSET_N = 10.0


def land_forces(v: Any, wheel_force: Any, vehicle: Any, grade_rad: Any, options: ModelOptions,
                thrust: Any = 0.0) -> dict[str, Any]:
    """Eqs (1)-(5): rolling, aerodynamic, grade and inertial resistance; axle loads; traction limit.

    ``thrust`` (N): the propeller's push while it still dips at the foot of a ramp (0 on the road).
    """
    weight = vehicle.weight_N
    f_f = land.rolling_resistance(weight, vehicle.rolling_coefficient, grade_rad)
    f_w = land.aerodynamic_drag(v, vehicle.air_density_kg_m3, vehicle.drag_area_m2)
    f_i = land.grade_resistance(weight, grade_rad)
    n_f, n_r = land.axle_loads(weight, grade_rad, vehicle.front_axle_fraction, vehicle.cg_height_m,
                               vehicle.wheelbase_m)
    m_eff = vehicle.rotating_mass_factor * vehicle.mass_kg
    accel = (wheel_force + thrust - f_f - f_w - f_i) / m_eff
    return {"F_wheel": wheel_force, "thrust": thrust, "F_f": f_f, "F_w": f_w, "F_i": f_i, "N_front": n_f,
            "N_rear": n_r, "F_traction_max": land.traction_limit(n_r, vehicle.friction), "accel": accel,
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


def _propeller_validity(v: Any, thrust: Any, immersion: Any, vehicle: Any, options: ModelOptions,
                        stern_draft_m: Any = None) -> dict[str, Any]:
    """The open-water propeller's J / J_T0 at the operating point of a net ``thrust`` (N) at speed ``v``, and with
    ``propeller_immersion = ventilation`` the shaft's h/R at ``stern_draft_m`` (m)."""
    if options.propeller_thrust != "open_water":
        return {}
    out = {}
    if options.propeller_immersion == "ventilation" and stern_draft_m is not None:
        out = validity.outputs(propeller.VENTILATION_RANGES,
                               {"h/R": propeller.ventilation_validity(stern_draft_m, vehicle) + 0.0 * v})
    D = vehicle.propeller_diameter_m
    b = propeller.advance_speed(v, vehicle.wake_fraction) / (D * vehicle.kt_zero_j)
    gross = smax(thrust, 0.0) / ((1.0 - vehicle.thrust_deduction) * smax(immersion, 1e-3)
                                 * vehicle.water_density_kg_m3 * D**4 * vehicle.kt0)
    n = 0.5 * (b + ca.sqrt(b**2 + 4.0 * gross))
    return {**out, **validity.outputs(propeller.PROPELLER_RANGES,
                                      {"J/J_T0": propeller.advance_ratio_share(n, v, vehicle)})}


def water_immersion(vehicle: Any, options: ModelOptions) -> Any:
    """Share of the open-water thrust afloat: 1 (paper) or the immersed share of the disc at the level draft."""
    if options.propeller_immersion == "afloat_full":
        return 1.0
    return propeller.thrust_share(water.level_hull(vehicle, options).draft_m, vehicle, options.propeller_immersion)


def water_forces(v: Any, thrust: Any, vehicle: Any, options: ModelOptions) -> dict[str, Any]:
    """Eqs (8)-(11), (18): the resistance of the level floating hull (``water_resistance``) against the thrust."""
    hull = water.level_hull(vehicle, options)
    r = water.hull_resistance(hull, v, vehicle, options)
    accel = (thrust - r["R_T"]) / (vehicle.rotating_mass_factor * vehicle.mass_kg)
    out = {"thrust": thrust, "accel": accel, "draft": hull.draft_m, "stern_depth": hull.draft_m,
           "buoyancy": vehicle.water_density_kg_m3 * vehicle.gravity_m_s2 * hull.volume_m3,
           "P_thrust": thrust * v, "P_dissipated": r["R_T"] * v}
    out.update(r)
    out.update(_propeller_validity(v, thrust, water_immersion(vehicle, options), vehicle, options, hull.draft_m))
    return out


def water_envelope(v: Any, vehicle: Any, options: ModelOptions, eps: float = 0.0) -> dict[str, Any]:
    """Full-envelope propeller thrust (N) and shaft power (W) in water, per the thrust option."""
    if options.propeller_thrust == "open_water":
        env = propeller.open_water_envelope(v, vehicle, vehicle.peak_power_W, eps)
        return {**env, "thrust": env["thrust"] * water_immersion(vehicle, options)}
    factor = (propeller.printed_ratio_factor(vehicle) if options.propeller_thrust == "printed"
              else vehicle.paper_water_thrust_factor)
    return propeller.ratio_thrust(v, vehicle, vehicle.rated_power_W, factor, eps)


def transition_forces(s: Any, v: Any, wheel_force: Any, thrust: Any, vehicle: Any, slipway_angle_rad: Any,
                      options: ModelOptions, eps: float = 0.0) -> dict[str, Any]:
    """Eqs (22)-(26) on a slipway of angle theta at distance ``s`` from the toe.

    Mechanical resistance F_c = F_f + F_i + 1.05 m a (rolling, buoyancy-corrected grade, inertia, eq 23), the
    hydrodynamic resistance R, the axle loads (per ``buoyancy_centre``; none on the rear axle while it floats
    during the pitch-up of ``first_contact``) and the traction limit, the acceleration (eq 26: with
    ``inertia="literal"`` the 1.05 m a inside F_res makes the effective mass (1 + k) m, k =
    ``paper_inertia_factor``, about 1.05) and the required power P_req = (F_c + R) v.
    """
    if options.hull == "mesh":
        return _mesh_transition_forces(s, v, wheel_force, thrust, vehicle, slipway_angle_rad, options, eps)
    at_toe = slipway.toe(slipway_angle_rad, vehicle, options)
    d_max = at_toe.draft_m
    depth = slipway.stern_depth(s, slipway_angle_rad, at_toe, options)
    d = smax(depth, 0.0, eps)
    hydro = slipway.transition_hydrodynamics(v, d, slipway_angle_rad, vehicle, options, s, at_toe)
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
    extra: dict[str, Any] = {}
    if options.toe_contact == "first_contact":
        # gravity and buoyancy by their virtual work: the weight at the CG, the buoyancy at its centre, each times
        # the rise rate of its point of the pitching body (the weight's force is the derivative of m g z_CG(s));
        # from the toe on both rise at sin(theta) and this is (W - B) sin(theta) again
        x_g, z_g = slipway.cg_body_position(vehicle)
        x_b, z_b = slipway.buoyancy_body_position(s, d, slipway_angle_rad, vehicle, at_toe, options)
        rate_g = slipway.body_point_rise_rate(s, x_g, z_g, slipway_angle_rad, vehicle, at_toe, options)
        rate_b = slipway.body_point_rise_rate(s, x_b, z_b, slipway_angle_rad, vehicle, at_toe, options)
        f_i = weight * rate_g - buoy * rate_b
        extra = {"z_CG": slipway.body_point_height(s, x_g, z_g, slipway_angle_rad, vehicle, at_toe, options),
                 "F_i_weight": weight * rate_g, "trim": slipway.trim(s, slipway_angle_rad, at_toe, options)}
    n_f, n_r = slipway.axle_loads(weight, buoy, d, slipway_angle_rad, vehicle, options, eps)
    if options.toe_contact == "first_contact":
        # the pitch-up: the front wheels on the ramp carry what the buoyancy does not; the rear floats
        n_f = select(s >= 0.0, n_f, on_wheels * ca.cos(slipway_angle_rad))
        n_r = select(s >= 0.0, n_r, 0.0 * n_r)
    m = vehicle.mass_kg
    if options.inertia == "literal":
        m_eff = (1.0 + vehicle.paper_inertia_factor) * m
    else:
        m_eff = vehicle.rotating_mass_factor * m
    accel = (wheel_force + thrust - f_f - f_i - hydro["R"]) / m_eff
    # F_c as eq (23) prints it, with 1.05 m a (the rotating-mass factor); the literal eq (26) also divides the
    # net force by the effective mass (1 + k) m, k fitted (REPRODUCTION.md sec. 1: about 2.05 m)
    f_c = f_f + f_i + vehicle.rotating_mass_factor * m * accel
    r_parts = sum(val for key, val in hydro.items() if key.startswith("R_") and key != "R_T")
    out = {"draft": d, "d_max": d_max, "stern_depth": depth, "F_wheel": wheel_force, "thrust": thrust, "F_f": f_f,
           "F_i": f_i, "F_c": f_c, "N_front": n_f, "N_rear": n_r,
           # a wheel that carries no load transmits nothing: at the touchdown toe N_r is zero, and the traction
           # limit's onset is smoothed over TRACTION_ONSET_N (so the limit and the zero torque bound never meet)
           "F_traction_max": land.traction_limit(smax(n_r, 0.0, TRACTION_ONSET_N), vehicle.friction),
           "accel": accel,
           "P_req": (f_c + hydro["R"]) * v, "P_wheel": wheel_force * v,
           "P_dissipated": (f_f + r_parts) * v, "P_grade": f_i * v}
    out.update(hydro)
    out.update(extra)
    out.update(slipway.validity_quantities(s, slipway_angle_rad, vehicle, options, d_max))
    if options.propeller_immersion != "afloat_full":
        out.update(_propeller_validity(v, thrust, propeller.thrust_share(depth, vehicle, options.propeller_immersion),
                                       vehicle, options, depth))
    return out


def _mesh_transition_forces(s: Any, v: Any, wheel_force: Any, thrust: Any, vehicle: Any, slipway_angle_rad: Any,
                            options: ModelOptions, eps: float = 0.0) -> dict[str, Any]:
    """:func:`transition_forces` with ``hull = mesh``: the attitude, buoyancy, loads and immersed hull from the mesh
    (:mod:`hepsopt.physics.slipway_mesh`), the rolling resistance on what the wheels carry, the water model's
    resistance on the immersed hull."""
    hull_mesh = slipway_mesh.options_hull(options)
    at_toe = slipway_mesh.mesh_toe(slipway_angle_rad, hull_mesh)
    st = slipway_mesh.slipway_state(s, slipway_angle_rad, vehicle, hull_mesh, at_toe)
    d = smax(st["draft_m"], 0.0, eps)  # the deepest draft
    hull = water.ImmersedHull(
        length_m=st["waterline_length_m"], beam_m=st["waterline_beam_m"], draft_m=d + 1e-9, volume_m3=st["volume_m3"],
        wetted_area_m2=st["wetted_surface_m2"], section_area_m2=st["frontal_area_m2"],
        transom_area_m2=st["transom_area_m2"], form=water.level_hull(vehicle, options).form)
    hydro = water.hull_resistance(hull, v, vehicle, options)
    weight, buoy = vehicle.weight_N, st["buoyancy"]
    on_wheels = smax(weight - buoy, 0.0, eps)
    f_f = land.rolling_resistance(on_wheels, vehicle.slipway_rolling_coefficient, slipway_angle_rad)
    f_i = st["F_i"]
    m_eff = vehicle.rotating_mass_factor * vehicle.mass_kg
    accel = (wheel_force + thrust - f_f - f_i - hydro["R_T"]) / m_eff
    f_c = f_f + f_i + m_eff * accel
    r_parts = sum(val for key, val in hydro.items() if key.startswith("R_") and key != "R_T")
    depth = st["stern_depth"]
    out = {"draft": d, "d_max": at_toe.draft_m, "stern_depth": depth, "F_wheel": wheel_force, "thrust": thrust,
           "F_f": f_f, "F_i": f_i, "F_c": f_c, "N_front": st["N_front"], "N_rear": st["N_rear"],
           "F_traction_max": land.traction_limit(smax(st["N_rear"], 0.0, TRACTION_ONSET_N), vehicle.friction),
           "accel": accel, "P_req": (f_c + hydro["R_T"]) * v, "P_wheel": wheel_force * v,
           "P_dissipated": (f_f + r_parts) * v, "P_grade": f_i * v, "z_CG": st["z_CG"], "trim": st["trim"]}
    out.update(hydro)
    out.update({"L_wl": hull.length_m, "B_wl": hull.beam_m, "V_c": hull.volume_m3, "S": hull.wetted_area_m2,
                "A_M": hull.section_area_m2, "buoyancy": buoy, "R": hydro["R_T"]})
    out.update({k: val for k, val in st.items() if k.startswith(validity.PREFIX)})
    out.update(validity.outputs(slipway.SLIPWAY_RANGES[:1],
                                {"angle_deg": slipway_angle_rad * (180.0 / math.pi) + 0.0 * s}))
    if options.propeller_immersion != "afloat_full":
        out.update(_propeller_validity(v, thrust, propeller.thrust_share(depth, vehicle, options.propeller_immersion),
                                       vehicle, options, depth))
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

