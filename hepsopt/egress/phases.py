"""The vehicle's phases as optimal-control phases: water approach, slipway transition, ramp climb.

States ``x = [s (m), v (m/s), E_batt (J)]``, and ``theta``, ``theta_h`` (-), the winding and housing
temperatures of :mod:`hepsopt.physics.thermal`, in the phases built with ``thermal=True`` (the winding's bounded
by 1: the solver uses them where the limit can bind, see :meth:`hepsopt.egress.EgressSolver.solve`), and
``soc`` (-), the pack's state of charge, last with ``egress_battery = rint`` (:func:`battery_rates`); controls
``u = [T_wheel, T_prop, omega_slip]``: the motor torque (N*m) sent to the wheels and to the propeller and the
wheel clutch's slip (rad/s). With ``drivetrain = single_motor`` (:func:`propulsion`) one motor turns at one speed:
the propeller's while afloat, the wheels' plus the clutch's slip on the ground, where the propeller's torque
follows from that speed. The forces come from :mod:`hepsopt.phases` through the simulator's CasADi Functions
(:func:`hepsopt.simulate.phase_functions`), so the optimiser integrates exactly what the simulator replays. This
module turns the controls into the simulator's propulsion ``[F_wheel, thrust, P_shaft, T_motor, omega_motor]``
and states the path constraints: motor torque <= T_max, shaft power <= P_max (together the one envelope at the
one speed), motor speed <= its maximum, wheel force <= mu N_rear (the driven axle's load falls with buoyancy),
non-negative axle loads.

The NLP parameter vector is the vehicle's fields followed by :data:`PROBLEM_NAMES` (SI units).
The propeller is always the open-water K_T(J)/K_Q(J) model here: the paper's ratio thrust (eqs
19-20) has no torque-speed relation, so it cannot say what torque the motor must give.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .. import phases
from ..ocp.multiphase import Phase
from ..physics import battery, motor, propeller, slipway
from ..physics.model_vehicle import effective_vehicle
from ..physics.options import ModelOptions
from ..physics.powertrain import (
    DRIVETRAIN_RANGES,
    envelope_torque,
    propeller_motor,
    wheel_force_from_torque,
    wheel_motor_speed,
)
from ..physics.smooth import smax, smin
from ..simulate import CONTROL_NAMES as CONTROL_NAMES_SIM
from ..simulate import LAW_STATES, phase_functions, state_names, thermal_vehicle
from ..vehicle import NAMES, Vehicle

STATES = ("s", "v", "E_batt")
#: the states of a phase that carries the winding temperature
THERMAL_STATES = (*STATES, "theta", "theta_h")
#: the propeller motor's winding and housing temperatures (-), after the motor's with ``drivetrain = two_motors``
PROP_MOTOR_TEMPERATURES = ("theta_p", "theta_ph")
#: the pack's state of charge (-), the last state of a phase with ``egress_battery = rint``
SOC = "soc"
#: the motor torques (N*m) to the wheels and to the propeller, and the slip of the wheel clutch (rad/s, motor side:
#: the motor's speed above the wheels'; ``drivetrain = single_motor`` on the ground, else held at zero)
CONTROLS = ("T_wheel", "T_prop", "omega_slip")
#: problem parameters after the vehicle fields in the NLP parameter vector (SI)
PROBLEM_NAMES = ("slipway_angle_rad", "start_distance_m", "end_distance_m", "start_speed_m_s", "max_time_s",
                 "generator_output_W")
PARAMETER_NAMES = (*NAMES, *PROBLEM_NAMES)
N_VEHICLE = len(NAMES)
#: default smoothing of the max() the NLP sees (m for the draft, N for the wheel load, W for power)
DEFAULT_EPS = 1e-3
#: the smoothing of max(Q, 0) in the propeller speed (N*m)
TORQUE_EPS = 1e-6

_TORQUE, _POWER, _SPEED, _FORCE = 100.0, 1.0e4, 1.0e3, 1.0e3
#: per path row of a phase (:func:`egress_phase`): its unit and the factor from the NLP's scaled row to it
PATH_UNITS = {"torque": ("N*m", _TORQUE), "power": ("W", _POWER), "prop_speed": ("rad/s", _SPEED),
              "prop_torque": ("N*m", _TORQUE), "prop_power": ("W", _POWER), "bus_power": ("W", _POWER),
              "wheel_speed": ("rad/s", _SPEED), "traction": ("N", _FORCE), "front_load": ("N", _FORCE),
              "battery_discharge": ("W", _POWER), "battery_charge": ("W", _POWER), "soc_low": ("-", 1.0),
              "soc_high": ("-", 1.0)}
_RC = NAMES.index("rolling_coefficient")
_SRC = NAMES.index("slipway_rolling_coefficient")


def law_states(thermal: bool, options: ModelOptions) -> tuple[str, ...]:
    """The states a phase's control law and the simulator see: :data:`STATES`, with ``thermal`` the winding and
    housing temperatures ``theta``, ``theta_h`` (and the propeller motor's, :data:`PROP_MOTOR_TEMPERATURES`, with
    ``drivetrain = two_motors``)."""
    if not thermal:
        return STATES
    return (*THERMAL_STATES, *PROP_MOTOR_TEMPERATURES) if options.drivetrain == "two_motors" else THERMAL_STATES


def phase_states(thermal: bool, options: ModelOptions) -> tuple[str, ...]:
    """The states of an egress phase: :func:`law_states`, and the pack's state of charge :data:`SOC` last with
    ``egress_battery = rint``."""
    states = law_states(thermal, options)
    return (*states, SOC) if options.egress_battery == "rint" else states


def split_parameters(p: Any, options: ModelOptions | None = None) -> tuple[Vehicle, Any, dict[str, Any]]:
    """(vehicle, slipway angle rad, problem parameters) of an NLP parameter vector; with ``options``, the vehicle
    as the model sees it (:func:`hepsopt.physics.model_vehicle.effective_vehicle`)."""
    veh = Vehicle.from_vector(p)
    if options is not None:
        veh = effective_vehicle(veh, options)
    prob = {n: p[N_VEHICLE + i] for i, n in enumerate(PROBLEM_NAMES)}
    return veh, prob["slipway_angle_rad"], prob


def simulator_parameters(phase: str, p: Any) -> Any:
    """The simulator's parameter vector [vehicle, angle] for a phase of the egress.

    On the ramp (``land``) the rolling coefficient is the slipway's, not the road's.
    """
    if isinstance(p, np.ndarray):
        q = np.array(p[:N_VEHICLE + 1], dtype=float)
    else:
        q = ca.vertcat(*[p[i] for i in range(N_VEHICLE + 1)])
    if phase == "land":
        q[_RC] = p[_SRC]
    return q


def phase_vehicle(phase: str, p: np.ndarray) -> Vehicle:
    """The (numeric) vehicle the simulator sees in a phase: :func:`simulator_parameters` as a Vehicle."""
    return Vehicle.from_vector(simulator_parameters(phase, np.asarray(p, dtype=float))[:N_VEHICLE])


def toe_draft(p: Any, options: ModelOptions) -> Any:
    """Draft at the slipway toe (m) for an NLP parameter vector."""
    veh, angle, _ = split_parameters(p, options)
    return slipway.hull_toe_draft(angle, veh, options)


def emergence_distance(p: Any, options: ModelOptions) -> Any:
    """Distance from the toe (m) where the hull leaves the water: d_max / sin(theta)."""
    _, angle, _ = split_parameters(p)
    return toe_draft(p, options) / ca.sin(angle)


def simulator_phase(phase: str, options: ModelOptions) -> str:
    """The simulator's phase that gives an egress phase its forces.

    With ``toe_contact = first_contact`` the water approach is the slipway model before its toe: the level
    floating hull until the front wheels touch the ramp at s = -s_p, then the pitch-up (front wheels on the
    ramp, the rear afloat), so the water phase ends where the rear wheels touch, at the toe, with the same
    hull the transition starts with.
    """
    return "transition" if phase == "water" and options.toe_contact == "first_contact" else phase


def immersion(phase: str, s: Any, veh: Any, angle: Any, options: ModelOptions, eps: float = DEFAULT_EPS) -> Any:
    """Share of the propeller's open-water thrust in a phase at distance ``s`` (m), per ``propeller_immersion``."""
    if options.propeller_immersion != "afloat_full":
        if simulator_phase(phase, options) == "water":
            return phases.water_immersion(veh, options)
        return propeller.thrust_share(slipway.hull_stern_depth(s, angle, veh, options), veh,
                                      options.propeller_immersion)
    if phase == "water":
        return 1.0
    if phase == "transition":
        d_toe = slipway.hull_toe_draft(angle, veh, options)
        return propeller.immersion_fraction(slipway.draft(s, d_toe, angle, eps), veh)
    return 0.0


def bus_limit_W(veh: Any, prob: dict[str, Any]) -> Any:  # noqa: N802
    """The most the DC bus can give the motors (W): the pack's discharge limit and the generator's output
    (``generator_output_kw``, with ``egress_battery = rint``; else 0). With ``drivetrain = two_motors`` their
    electrical powers together stay within it."""
    return 1e3 * veh.battery_discharge_power_kw + prob["generator_output_W"]


#: the smoothing (rev/s) of max(n_motor, n_freewheel) in the propeller's speed on the ground (one motor)
FREEWHEEL_EPS = 1e-3


def ground_propeller_speed(v: Any, omega_motor: Any, veh: Any) -> Any:
    """The propeller's speed n (rev/s) on the ground with one motor: the motor's (n = omega_motor / (2 pi G_w),
    its clutch locked) wherever that is faster than the speed at which it freewheels at zero torque
    (n_0 = v_a / (D J_Q0)), else n_0 (the clutch open; a friction clutch passes torque only from its faster
    side to its slower one). So the propeller's torque Q(n) >= 0 follows from the motor's speed, and the wheel
    clutch's slip is what sets it."""
    n_motor = omega_motor / (2.0 * math.pi * veh.propeller_gear_ratio)
    n_free = propeller.speed_from_torque(0.0, v, veh)
    return smax(n_motor, n_free, FREEWHEEL_EPS)


def propulsion(phase: str, x: Any, u: Any, veh: Any, angle: Any, options: ModelOptions,
               eps: float = DEFAULT_EPS) -> dict[str, Any]:
    """Wheel force, net thrust, shaft power and the motor quantities of the controls (SI).

    ``drivetrain = single_motor``: one rotor at one speed ``omega_motor``, geared to the wheels through a
    friction clutch and to the propeller through another. Afloat (``water``) the wheel clutch is open and the
    motor turns with the propeller (control ``T_prop``). On the ground (``transition``, ``land``) the wheels grip
    and the motor turns at their motor-side speed plus the wheel clutch's slip ``omega_slip`` (0: locked); the
    propeller's clutch is locked where the motor would drive it and open where it would brake it
    (:func:`ground_propeller_speed`), so its torque ``T_prop`` follows from the motor's speed (the control
    ``T_prop`` is held at zero there). ``P_shaft = (T_wheel + T_prop) omega_motor``; the wheel clutch turns
    ``T_wheel omega_slip`` into heat (``P_clutch_loss``). ``paper``: each torque at its own motor-side speed
    (``P_shaft = T_wheel omega_wheel + T_prop omega_prop``; not one machine), ``omega_motor`` reported as the
    wheels' on the ground and the propeller's afloat. ``two_motors``: two machines, two shafts: the wheel motor
    (``T_motor = T_wheel`` at ``omega_motor``, the wheels' motor-side speed; standing afloat) and the propeller motor
    (``T_prop_motor = T_prop`` at ``omega_prop_motor = omega_prop``), ``P_shaft`` the sum of their shaft powers."""
    s, v = x[0], x[1]
    t_wheel, t_prop, slip = u[0], u[1], u[2]
    eta, g_w = veh.driveline_efficiency, veh.propeller_gear_ratio
    omega_w = wheel_motor_speed(v, veh.wheel_gear_ratio, veh.wheel_radius_m)
    f_wheel = wheel_force_from_torque(t_wheel, veh.wheel_gear_ratio, veh.wheel_radius_m, eta)
    one_shaft_ground = options.drivetrain == "single_motor" and phase != "water"
    two = options.drivetrain == "two_motors"
    if one_shaft_ground:
        omega_m = omega_w + slip
        n = ground_propeller_speed(v, omega_m, veh)
        t_prop = propeller.torque_from_speed(n, v, veh) / (eta * g_w)
    else:
        n = propeller.speed_from_torque(eta * g_w * t_prop, v, veh, TORQUE_EPS)
    omega_p = 2.0 * math.pi * g_w * n
    share = immersion(phase, s, veh, angle, options, eps)
    thrust = share * propeller.open_water_thrust(n, v, veh)
    if phase == "water":
        f_wheel = 0.0 * v
    prop_motor: dict[str, Any] = {"T_prop_motor": 0.0 * v, "omega_prop_motor": 0.0 * v}
    if two:
        omega_m = omega_w if phase != "water" else 0.0 * v  # afloat the wheel motor stands
        power, clutch_loss = t_wheel * omega_m + t_prop * omega_p, 0.0 * v
        prop_motor = {"T_prop_motor": t_prop + 0.0 * v, "omega_prop_motor": omega_p + 0.0 * v,
                      "P_shaft_wheel_motor": t_wheel * omega_m, "P_shaft_prop_motor": t_prop * omega_p}
    elif one_shaft_ground:
        power = (t_wheel + t_prop) * omega_m
        clutch_loss = t_wheel * slip
    elif options.drivetrain == "single_motor":
        omega_m, power, clutch_loss = omega_p, t_prop * omega_p, 0.0 * v
    else:
        omega_m = omega_p if phase == "water" else omega_w
        power = t_wheel * omega_w + t_prop * omega_p
        clutch_loss = 0.0 * v
    return {"F_wheel": f_wheel, "thrust": thrust, "P_shaft": power, "omega_wheel": omega_w, "omega_prop": omega_p,
            "omega_motor": omega_m, "n_prop": n, "immersion": share + 0.0 * v,
            "T_motor": t_wheel + (0.0 if two else t_prop), "T_prop": t_prop + 0.0 * v, "P_clutch_loss": clutch_loss,
            **prop_motor}


@dataclass
class EgressPhase:
    """An egress phase: the generic OCP phase plus the Functions that report and replay it.

    ``to_simulator(x, u, p) -> [F_wheel, thrust, P_shaft, T_motor, omega_motor]`` (the simulator's controls);
    ``policy(x, p) -> u``: the full-envelope control law (traction-limited); ``envelope_law(x, p)``:
    that law as the simulator's controls; ``outputs(x, u, p)`` every named force and power
    (``output_names``).
    """

    name: str
    ocp: Phase
    to_simulator: ca.Function
    policy: ca.Function
    outputs: ca.Function
    output_names: tuple[str, ...]
    eps: float
    envelope_law: ca.Function
    #: the simulator's phase that gives this phase its forces (:func:`simulator_phase`)
    simulator_phase: str = ""
    #: the OCP states (:func:`phase_states`: :data:`STATES`, the winding temperature, the SOC)
    states: tuple[str, ...] = STATES


def _prop_envelope(v: Any, veh: Any, torque_nm: Any, power_W: Any, n_max: Any = None) -> Any:  # noqa: N803
    """Largest propeller torque (motor side, N*m) within a torque and a power budget and the top speed (or the
    propeller speed ``n_max``, rev/s: the motor's, through a clutch)."""
    eta, g_w = veh.driveline_efficiency, veh.propeller_gear_ratio
    n_torque = propeller.speed_from_torque(eta * g_w * torque_nm, v, veh)
    n_power = propeller.speed_from_power(eta * power_W, v, veh)
    if n_max is None:
        n_max = veh.max_speed_rad_s / (2.0 * math.pi * g_w)
    n = smin(smin(n_torque, n_power), n_max)
    return smax(propeller.torque_from_speed(n, v, veh) / (eta * g_w), 0.0)


def _envelope_torques(phase: str, x: Any, p: Any, options: ModelOptions, eps: float) -> Any:
    """The full-envelope law: the torque split (wheels first or propeller first) of the larger push, and (one
    motor) the wheel clutch's slip that lets the motor turn the propeller faster than the wheels. ``x``: the
    law's states (:data:`STATES`, or :data:`THERMAL_STATES`: the winding temperature derates the torque)."""
    veh, angle, prob = split_parameters(p, options)
    if x.numel() > len(STATES):  # the torque the controller allows at these temperatures
        veh = thermal_vehicle(veh, x[3], x[4], options, *([x[5], x[6]] if x.numel() > len(THERMAL_STATES) else []))
    v = x[1]
    eta = veh.driveline_efficiency
    t_max, p_max = veh.max_torque_nm, veh.peak_power_W
    omega_w = wheel_motor_speed(smax(v, 1e-3), veh.wheel_gear_ratio, veh.wheel_radius_m)
    two = options.drivetrain == "two_motors"
    pm = propeller_motor(veh)
    if phase == "water":
        motor_ = pm if two else veh
        return ca.vertcat(0.0, _prop_envelope(v, veh, motor_.max_torque_nm, motor_.peak_power_W,
                                              motor_.max_speed_rad_s / (2.0 * math.pi * veh.propeller_gear_ratio)),
                          0.0)
    t_grip = 1e9 * t_max
    if options.traction_limit == "on":
        f = _simulated(phase, x, ca.DM.zeros(len(CONTROL_NAMES_SIM)), p, options, eps)
        t_grip = smax(f["F_traction_max"] * veh.wheel_radius_m / (eta * veh.wheel_gear_ratio), 0.0)
    t_cap = smin(smin(t_max, p_max / omega_w), t_grip)
    if phase == "land":
        return ca.vertcat(t_cap, 0.0, 0.0)
    if two:
        # the wheel motor at its envelope, the propeller motor at its own within what the bus has left (its loss
        # taken as 15 % of its shaft power) while the propeller is in the water
        wheel_el = (t_cap * omega_w + motor.loss_W(t_cap, omega_w, veh) if options.motor_losses == "map"
                    else t_cap * omega_w / veh.motor_efficiency)
        budget = smax(0.85 * (bus_limit_W(veh, prob) - wheel_el), 0.0)
        t_prop = _prop_envelope(v, veh, pm.max_torque_nm, smin(pm.peak_power_W, budget),
                                pm.max_speed_rad_s / (2.0 * math.pi * veh.propeller_gear_ratio))
        share = propulsion(phase, x, ca.vertcat(t_cap, t_prop, 0.0), veh, angle, options, eps)["immersion"]
        return ca.vertcat(t_cap, ca.if_else(share > 1e-9, t_prop, 0.0), 0.0)
    if options.drivetrain == "single_motor":
        return _single_motor_split(phase, x, veh, angle, options, eps, omega_w, t_grip)
    wheels_first = ca.vertcat(t_cap, _prop_envelope(v, veh, smax(t_max - t_cap, 0.0),
                                                    smax(p_max - t_cap * omega_w, 0.0)))
    t_prop = _prop_envelope(v, veh, t_max, p_max)
    n = propeller.speed_from_torque(eta * veh.propeller_gear_ratio * t_prop, v, veh)
    p_prop = t_prop * 2.0 * math.pi * veh.propeller_gear_ratio * n
    prop_first = ca.vertcat(smin(t_cap, smin(t_max - t_prop, smax(p_max - p_prop, 0.0) / omega_w)), t_prop)

    def push(u: Any) -> Any:
        pr = propulsion(phase, x, ca.vertcat(u, 0.0), veh, angle, options, eps)
        return pr["F_wheel"] + pr["thrust"]
    share = propulsion(phase, x, ca.vertcat(wheels_first, 0.0), veh, angle, options, eps)["immersion"]
    best = ca.if_else(push(prop_first) > push(wheels_first), prop_first, wheels_first)
    return ca.vertcat(ca.if_else(share > 1e-9, best, ca.vertcat(t_cap, 0.0)), 0.0)


#: the shares of the way from the wheels' motor-side speed to the propeller's fastest (its speed at the whole
#: envelope) at which the one-motor envelope law tries a slipping wheel clutch (0: locked)
SLIP_SHARES = (0.0, 0.25, 0.5, 0.75, 1.0)


def _single_motor_split(phase: str, x: Any, veh: Any, angle: Any, options: ModelOptions, eps: float, omega_w: Any,
                        t_grip: Any) -> Any:
    """The envelope law of one motor on the slipway: the largest push of a few motor speeds between the wheels'
    own (the wheel clutch locked) and the propeller's fastest (:data:`SLIP_SHARES`), and the envelope's corner
    (where the motor gives its full torque and its full power at once); at each the propeller takes what it
    absorbs at that speed and the wheels the rest of the one envelope, at most ``t_grip`` (the traction limit)."""
    v = x[1]
    g_w, eta = veh.propeller_gear_ratio, veh.driveline_efficiency
    t_full = _prop_envelope(v, veh, veh.max_torque_nm, veh.peak_power_W)
    omega_full = 2.0 * math.pi * g_w * propeller.speed_from_torque(eta * g_w * t_full, v, veh)
    best = None
    corner = veh.peak_power_W / veh.max_torque_nm  # full torque and full power at once
    speeds = [smax(omega_w + share * (omega_full - omega_w), omega_w) for share in SLIP_SHARES]
    for omega_m in (*speeds, smax(corner, omega_w)):
        t_prop = propeller.torque_from_speed(ground_propeller_speed(v, omega_m, veh), v, veh) / (eta * g_w)
        t_w = smax(smin(t_grip, envelope_torque(omega_m, veh.max_torque_nm, veh.peak_power_W) - t_prop), 0.0)
        u = ca.vertcat(t_w, 0.0, omega_m - omega_w)
        if best is None:
            best = u
            continue
        pr, pb = (propulsion(phase, x, c, veh, angle, options, eps) for c in (u, best))
        best = ca.if_else(pr["F_wheel"] + pr["thrust"] > pb["F_wheel"] + pb["thrust"], u, best)
    return best


def _simulated(phase: str, x: Any, u_sim: Any, p: Any, options: ModelOptions, eps: float) -> dict[str, Any]:
    """The simulator's forces at (x, u_sim): the one place the phase physics is evaluated. ``x``: the law's
    states (:data:`STATES` or :data:`THERMAL_STATES`)."""
    rhs, _, _, _, names = phase_functions(simulator_phase(phase, options), options, eps)
    n = x.numel()
    x_sim = [0.0] * len(state_names(options))
    for k in range(n):
        x_sim[LAW_STATES[k]] = x[k]
    xdot, outs = rhs(ca.vertcat(*x_sim), u_sim, simulator_parameters(phase, p))
    out = {name: outs[i] for i, name in enumerate(names)}
    out["xdot"] = ca.vertcat(*[xdot[i] for i in LAW_STATES[:n]])
    return out


@functools.lru_cache(maxsize=32)
def egress_phase(phase: str, options: ModelOptions, eps: float = DEFAULT_EPS, thermal: bool = False) -> EgressPhase:
    """Build the OCP phase ``water``, ``transition`` or ``land`` (ramp climb) of the egress.

    With ``egress_battery = rint`` the pack's state of charge is the last state (:func:`battery_rates`): the
    control law and the simulator see the others (``law_states``)."""
    states = phase_states(thermal, options)
    law = law_states(thermal, options)
    x = ca.SX.sym("x", len(states))
    x_law = x[:len(law)]
    u = ca.SX.sym("u", len(CONTROLS))
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    veh, angle, prob = split_parameters(p, options)
    prop = propulsion(phase, x_law, u, veh, angle, options, eps)
    u_sim = ca.vertcat(prop["F_wheel"], prop["thrust"], prop["P_shaft"], prop["T_motor"], prop["omega_motor"],
                       prop["T_prop_motor"], prop["omega_prop_motor"])
    forces = _simulated(phase, x_law, u_sim, p, options, eps)
    xdot = forces["xdot"]
    battery_out: dict[str, Any] = {}
    if SOC in states:
        battery_out = battery_rates(xdot[2], x[len(law)], prob["generator_output_W"], veh)
        xdot = ca.vertcat(xdot, battery_out.pop("soc_rate"))
    dynamics = ca.Function(f"{phase}_dynamics", [x, u, p], [xdot])
    t_max, p_max, w_max = veh.max_torque_nm, veh.peak_power_W, veh.max_speed_rad_s
    two = options.drivetrain == "two_motors"
    pm = propeller_motor(veh)
    wheel_power = prop["P_shaft_wheel_motor"] if two else prop["P_shaft"]
    g: list[tuple[str, Any, float]] = [("torque", (prop["T_motor"] - t_max) / _TORQUE, -np.inf),
                                       ("power", (wheel_power - p_max) / _POWER, -np.inf)]
    prop_on_land = options.propeller_immersion != "afloat_full"
    one_shaft = options.drivetrain == "single_motor"
    prop_driven = phase != "land" or prop_on_land
    if two and prop_driven:  # the propeller motor's own envelope
        g += [("prop_torque", (prop["T_prop_motor"] - pm.max_torque_nm) / _TORQUE, -np.inf),
              ("prop_power", (prop["P_shaft_prop_motor"] - pm.peak_power_W) / _POWER, -np.inf)]
    if prop_driven and (phase == "water" or not one_shaft):
        g.append(("prop_speed", (prop["omega_prop"] - (pm.max_speed_rad_s if two else w_max)) / _SPEED, -np.inf))
    if phase != "water":
        g.append(("wheel_speed", (prop["omega_motor"] - w_max) / _SPEED, -np.inf))
        if options.traction_limit == "on":
            g.append(("traction", (prop["F_wheel"] - forces["F_traction_max"]) / _FORCE, -np.inf))
        g.append(("front_load", -forces["N_front"] / _FORCE, -np.inf))
    if two and SOC not in states:  # both motors on one bus (with the SOC, its discharge row below)
        g.append(("bus_power", (forces["P_electric"] - bus_limit_W(veh, prob)) / _POWER, -np.inf))
    if SOC in states:
        soc = x[len(law)]
        g += [("battery_discharge", (battery_out["P_battery"] - 1e3 * veh.battery_discharge_power_kw) / _POWER,
               -np.inf),
              ("battery_charge", (-battery_out["P_battery"] - 1e3 * veh.battery_charge_power_kw) / _POWER, -np.inf),
              ("soc_low", veh.soc_min - soc, -np.inf), ("soc_high", soc - veh.soc_max, -np.inf)]
    path = ca.Function(f"{phase}_path", [x, u, p], [ca.vertcat(*[e for _, e, _ in g])])
    names = [k for k in forces if k != "xdot"]
    extra = {"T_wheel": u[0], "omega_slip": u[2],
             **{k: prop[k] for k in ("T_prop", "T_motor", "omega_motor", "omega_wheel", "omega_prop", "n_prop",
                                     "immersion", "P_clutch_loss")},
             "thrust_net": prop["thrust"], "P_shaft": prop["P_shaft"],
             "T_max": envelope_torque(prop["omega_motor"], t_max, p_max) if one_shaft or two else t_max,
             "P_max": p_max, "P_batt": smax(forces["P_electric"], 0.0, eps), **battery_out}
    if two:
        extra.update({k: prop[k] for k in ("T_prop_motor", "omega_prop_motor", "P_shaft_wheel_motor",
                                           "P_shaft_prop_motor")})
        extra["T_max_prop_motor"] = envelope_torque(prop["omega_prop_motor"], pm.max_torque_nm, pm.peak_power_W)
    if phase != "water" and options.drivetrain == "paper" and prop_driven:
        # the paper's two speeds: where the propeller takes torque, its motor-side speed over the wheels'
        ratio = prop["omega_prop"] / smax(prop["omega_motor"], 1e-3)
        extra[DRIVETRAIN_RANGES[0].output_name] = ca.if_else(u[1] > 1e-3, ratio, 0.0)
    if phase != "water":
        # floored at 10 N: at the toe the wheels carry (almost) nothing and the ratio means nothing
        extra["traction_use"] = prop["F_wheel"] / smax(forces["F_traction_max"], 10.0)
    output_names = tuple(dict.fromkeys([*names, *extra]))
    values = [extra[k] if k in extra else forces[k] for k in output_names]
    outputs = ca.Function(f"{phase}_outputs", [x, u, p], [ca.vertcat(*[ca.SX(v) if not isinstance(v, ca.SX)
                                                                       else v for v in values])])
    policy = ca.Function(f"{phase}_policy", [x, p], [_envelope_torques(phase, x_law, p, options, eps)])
    to_sim = ca.Function(f"{phase}_to_simulator", [x, u, p], [u_sim])
    inf = np.inf
    slips = one_shaft and phase != "water" and prop_driven  # the wheel clutch slips only to turn the propeller
    u_ub = np.array([0.0 if phase == "water" else inf,
                     0.0 if (phase == "land" and not prop_on_land) or (one_shaft and phase != "water") else inf,
                     inf if slips else 0.0])
    lb = {"s": -inf, "v": 0.0, "E_batt": 0.0, "theta": 0.0, "theta_h": 0.0, "theta_p": 0.0, "theta_ph": 0.0, SOC: 0.0}
    ub = {"s": inf, "v": inf, "E_batt": inf, "theta": 1.0, "theta_h": inf, "theta_p": 1.0, "theta_ph": inf, SOC: 1.0}
    scale = {"s": 10.0, "v": 2.0, "E_batt": 1.0e4, "theta": 1.0, "theta_h": 1.0, "theta_p": 1.0, "theta_ph": 1.0,
             SOC: 1.0}
    ocp_phase = Phase(
        name=phase, state_names=states, control_names=CONTROLS, dynamics=dynamics,
        state_lb=np.array([lb[n] for n in states]), state_ub=np.array([ub[n] for n in states]),
        control_lb=np.zeros(3), control_ub=u_ub,
        state_scale=np.array([scale[n] for n in states]), control_scale=np.array([50.0, 20.0, 100.0]),
        path=path, path_lb=np.array([lo for _, _, lo in g]), path_ub=np.zeros(len(g)),
        path_names=tuple(n for n, _, _ in g), duration_bounds=(1e-2, 1e3), duration_scale=5.0)
    xl = ca.SX.sym("x_law", len(law))
    x_of_law = ca.vertcat(xl, ca.DM.zeros(len(states) - len(law)))
    envelope_law = ca.Function(f"{phase}_envelope_law", [xl, p], [to_sim(x_of_law, policy(x_of_law, p), p)])
    return EgressPhase(phase, ocp_phase, to_sim, policy, outputs, output_names, eps, envelope_law,
                       simulator_phase(phase, options), states)


def battery_rates(bus_power_W: Any, soc: Any, generator_output_W: Any, veh: Any) -> dict[str, Any]:  # noqa: N803
    """The R-int pack under the egress's bus (``egress_battery = rint``): the terminal power ``P_battery`` (W) is
    the bus's draw less the generator's constant output, the current ``I_battery`` (A) the smaller root of
    ``V_oc I - R I^2 = P`` (:func:`hepsopt.physics.battery.smooth_current`), ``P_battery_loss = R I^2``,
    ``P_chemical = V_oc I`` (W) and ``soc_rate = -I / Q`` (1/s): the same pack the mission simulator steps."""
    terminal = bus_power_W - generator_output_W
    current = battery.smooth_current(terminal, soc, veh)
    return {"P_battery": terminal, "I_battery": current, "P_battery_loss": veh.battery_resistance_ohm * current ** 2,
            "P_chemical": battery.open_circuit_voltage(soc, veh) * current,
            "soc_rate": -current / battery.charge_capacity_C(veh)}


def phase_scales(duration_s: float, state_magnitude: np.ndarray) -> tuple[np.ndarray, float]:
    """The (state scale, duration scale) of a phase from a guess: its states' largest magnitudes and its
    duration, floored (0.1 m, 0.1 m/s, 10 J, 0.1 for the temperatures and the SOC; 0.01 s)."""
    mag = np.asarray(state_magnitude, float)
    floor = np.full(mag.size, 0.1)
    floor[2:3] = 10.0
    return np.maximum(mag, floor), max(float(duration_s), 1e-2)


def with_scales(phase: Phase, duration_s: float, state_scale: np.ndarray) -> Phase:
    """A copy of a phase with its duration and state scales set from a guess (:func:`phase_scales`)."""
    x_scale, t_scale = phase_scales(duration_s, state_scale)
    return dataclasses.replace(phase, duration_scale=t_scale, state_scale=x_scale)
