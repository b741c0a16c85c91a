"""Forward simulation of a phase with an adaptive integrator and events.

The phase models of :mod:`hepsopt.phases` are turned once into CasADi Functions of the state
``x = [s, v, E_batt, W_prop, theta, theta_h, theta_p, theta_ph]`` (m, m/s, J, J, then -: the winding and housing
temperatures of :mod:`hepsopt.physics.thermal`, the motor's and, with ``drivetrain = two_motors``, the propeller
motor's), the propulsion ``u = [F_wheel, thrust, P_shaft, T_motor, omega_motor, T_prop_motor, omega_prop_motor]``
(N, N, W, N*m, rad/s, N*m, rad/s: the last two the propeller motor's, zero with one motor) and the parameters
``p = [vehicle fields..., angle_rad]``, then integrated by scipy's adaptive Runge-Kutta (DOP853) with events: a
distance reached, a speed reached, a stall.
The control law is the full motor envelope (the paper's) unless a control function is given.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from . import integrate, phases
from .errors import InputError
from .ocp import compiled
from .physics import motor, thermal, validity
from .physics.model_vehicle import effective_vehicle
from .physics.options import ModelOptions
from .physics.powertrain import propeller_motor, wheel_motor_speed
from .physics.smooth import smax
from .vehicle import NAMES, Vehicle

STATE_NAMES = ("s", "v", "E_batt", "W_prop", "theta", "theta_h")
#: the propeller motor's winding and housing temperatures, after :data:`STATE_NAMES` with two motors
PROP_MOTOR_STATES = ("theta_p", "theta_ph")
#: the states a control law (and the egress OCP) sees: s, v, E_batt, theta, theta_h (and theta_p, theta_ph with two
#: motors); a law takes the first as many as it has inputs
LAW_STATES = (0, 1, 2, 4, 5, 6, 7)
#: the propulsion: the wheels' force and the net thrust (N), the shaft power (W: both motors' with two), the motor's
#: torque (N*m) and speed (rad/s), and the propeller motor's (``drivetrain = two_motors``; else zero), from which
#: the loss map gives the electrical power (``motor_losses = map``) and the thermal network the heat
CONTROL_NAMES = ("F_wheel", "thrust", "P_shaft", "T_motor", "omega_motor", "T_prop_motor", "omega_prop_motor")


@dataclass
class Trajectory:
    """A simulated phase: time series of the states and of every named output (SI units)."""

    phase: str
    t: np.ndarray
    states: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    status: str
    events: dict[str, float] = field(default_factory=dict)

    @property
    def s(self) -> np.ndarray:
        """Distance along the path (m)."""
        return self.states["s"]

    @property
    def v(self) -> np.ndarray:
        """Speed (m/s)."""
        return self.states["v"]

    def time_at_speed(self, speed: float) -> float:
        """First time (s) the speed reaches ``speed`` (m/s), NaN if never."""
        return _first_crossing(self.t, self.v, speed)

    def validity(self) -> list[dict[str, Any]]:
        """Where this run left an empirical model's range (see :func:`hepsopt.physics.validity.assess`)."""
        return validity.assess(self.phase, self.outputs, self.t, self.s)

    def value_at(self, name: str, t: float) -> float:
        """Any state or output interpolated at time ``t`` (s)."""
        series = self.states.get(name, self.outputs.get(name))
        return float(np.interp(t, self.t, series))


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    idx = np.nonzero(y >= level)[0]
    if idx.size == 0:
        return float("nan")
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1]))


def _forces(phase: str, s: Any, v: Any, u: Any, veh: Any, angle: Any, options: ModelOptions,
            eps: float = 0.0) -> dict[str, Any]:
    if phase == "land":
        return phases.land_forces(v, u[0], veh, angle, options, thrust=u[1])
    if phase == "water":
        return phases.water_forces(v, u[1], veh, options)
    if phase == "transition":
        return phases.transition_forces(s, v, u[0], u[1], veh, angle, options, eps)
    raise InputError(f"unknown phase '{phase}' (allowed: {', '.join(phases.PHASES)})")


def state_names(options: ModelOptions) -> tuple[str, ...]:
    """The simulator's states: :data:`STATE_NAMES`, and the propeller motor's temperatures with ``drivetrain =
    two_motors`` (only then: a state that does not move still changes the integrator's first step)."""
    return (*STATE_NAMES, *PROP_MOTOR_STATES) if options.drivetrain == "two_motors" else STATE_NAMES


def thermal_vehicle(veh: Any, theta: Any, theta_h: Any, options: ModelOptions, theta_p: Any = None,
                    theta_ph: Any = None) -> Any:
    """The vehicle whose torque limit is what the controller allows at the winding and housing temperatures
    (``motor_thermal = winding``: derated at the winding's limit to the torque whose copper loss the winding
    passes to its housing, :func:`hepsopt.physics.thermal.available_torque`), else ``veh``; with two motors and
    ``theta_p``, ``theta_ph``, the propeller motor's too. For a control law only: the loss map is the vehicle's own
    (its constants are set at the T_max before derating)."""
    if options.motor_thermal != "winding":
        return veh
    changes = {"max_torque_nm": thermal.available_torque(theta, theta_h, veh)}
    if options.drivetrain == "two_motors" and theta_p is not None:
        changes["propeller_motor_max_torque_nm"] = thermal.available_torque(theta_p, theta_ph, propeller_motor(veh))
    return dataclasses.replace(veh, **changes)


def _envelope(phase: str, s: Any, v: Any, veh: Any, angle: Any, options: ModelOptions) -> list[Any]:
    """The full-envelope law as the simulator's controls (:data:`CONTROL_NAMES`)."""
    eta = veh.driveline_efficiency
    if phase == "water":
        two = options.drivetrain == "two_motors"
        env = phases.water_envelope(v, propeller_motor(veh) if two else veh, options)
        omega = env.get("omega", 0.0 * v)
        torque = env.get("torque", env["shaft_power"] / smax(omega, 1e-3))
        if two:  # the propeller motor alone; the wheel motor stands
            return [0.0, env["thrust"], env["shaft_power"], 0.0, 0.0, torque, omega]
        return [0.0, env["thrust"], env["shaft_power"], torque, omega, 0.0, 0.0]
    if phase == "land":
        force = phases.land_envelope(v, veh, angle, options)
    else:
        force = phases.transition_envelope(s, v, veh, angle, options)
    omega = wheel_motor_speed(smax(v, 0.0), veh.wheel_gear_ratio, veh.wheel_radius_m)
    torque = force * veh.wheel_radius_m / (eta * veh.wheel_gear_ratio)
    return [force, 0.0, force * smax(v, 0.0) / eta, torque, omega, 0.0, 0.0]


@functools.lru_cache(maxsize=64)
def phase_functions(phase: str, options: ModelOptions, eps: float = 0.0
                    ) -> tuple[ca.Function, ca.Function, ca.Function, ca.Function, tuple[str, ...]]:
    """CasADi Functions of one phase, and the output names.

    ``rhs(x, u, p) -> (xdot, outputs)``, ``envelope(x, p) -> u``, ``xdot(x, u, p)`` (the
    derivative only, cheap) and ``closed(x, p) -> xdot`` under the envelope law. ``eps`` smooths the
    max() of the draft (m), of the load on the wheels (N) and of the battery power (W): 0 (exact) for
    simulation; the optimiser uses a small value and replays with the same.
    """
    two = options.drivetrain == "two_motors"
    x = ca.SX.sym("x", len(state_names(options)))
    u = ca.SX.sym("u", len(CONTROL_NAMES))
    p = ca.SX.sym("p", len(NAMES) + 1)
    veh = effective_vehicle(Vehicle.from_vector(p), options)
    angle = p[len(NAMES)]
    out = _forces(phase, x[0], x[1], u, veh, angle, options, eps)
    out["P_shaft"] = u[2] + 0.0 * x[1]
    prop_motor = propeller_motor(veh)
    if options.motor_losses == "map":
        out["P_electric"] = u[2] + motor.loss_W(u[3], u[4], veh)  # motor and inverter losses at (T, omega)
        if two:  # and the propeller motor's (both inverters energised through an egress)
            out["P_electric"] = out["P_electric"] + motor.loss_W(u[5], u[6], prop_motor)
    else:
        out["P_electric"] = smax(u[2], 0.0, eps) / veh.motor_efficiency
    p_batt = smax(out["P_electric"], 0.0, eps)  # no regeneration credit on a climb
    names = tuple(sorted(k for k, val in out.items() if not isinstance(val, str)))
    theta_dot, theta_h_dot = thermal.rates(x[4], x[5], u[3], u[4], veh)  # the heat of the motor's torque and speed
    xdot = ca.vertcat(x[1], out["accel"], p_batt, (u[0] + u[1]) * x[1], theta_dot, theta_h_dot)
    if two:  # the propeller motor's winding and housing
        xdot = ca.vertcat(xdot, *thermal.rates(x[6], x[7], u[5], u[6], prop_motor))
    rhs = ca.Function(f"{phase}_rhs", [x, u, p], [xdot, ca.vertcat(*[out[k] for k in names])])
    u_env = ca.vertcat(*_envelope(phase, x[0], x[1], thermal_vehicle(veh, x[4], x[5], options,
                                                                     *([x[6], x[7]] if two else [])), angle, options))
    env = ca.Function(f"{phase}_envelope", [x, p], [u_env])
    xdot_f = ca.Function(f"{phase}_xdot", [x, u, p], [xdot])
    closed = ca.Function(f"{phase}_closed", [x, p], [ca.substitute(xdot, u, u_env)])
    return rhs, env, xdot_f, closed, names


@dataclass(frozen=True)
class ControlLaw:
    """A state-feedback law as a CasADi Function: ``function(x, q) -> [F_wheel, thrust, P_shaft, T_motor,
    omega_motor]`` of the
    states ``x = [s, v, E_batt]`` or ``[s, v, E_batt, theta, theta_h]`` (:data:`LAW_STATES`) and its own
    parameters ``q`` (``params``). The simulator
    fuses it with the dynamics into one Function, one call per right-hand side (a Python callback
    costs three)."""

    function: ca.Function
    params: np.ndarray


def _law_inputs(x: ca.SX, law: ca.Function) -> ca.SX:
    """The simulator's states a control law sees (:data:`LAW_STATES`, as many as it takes)."""
    return ca.vertcat(*[x[i] for i in LAW_STATES[:law.size1_in(0)]])


@functools.lru_cache(maxsize=64)
def _law_on_states(law: ca.Function, n_states: int) -> ca.Function:
    """``law`` as a function ``u(x, q)`` of the simulator's ``n_states`` states (for the outputs of a run)."""
    x = ca.SX.sym("x", n_states)
    q = ca.SX.sym("q", law.size1_in(1))
    return ca.Function(f"{law.name()}_on_states", [x, q], [law(_law_inputs(x, law), q)])


def _initial_temperatures(vehicle: Vehicle, theta0: float | None, theta_h0: float | None,
                          prop: tuple[float, float] | None = None) -> tuple[float, float, float, float]:
    """(theta, theta_h, theta_p, theta_ph) at the start: the given ones, else the vehicle's initial temperatures
    (both motors start at them)."""
    th = (float(vehicle.initial_winding_temperature) if theta0 is None else float(theta0),
          float(vehicle.initial_housing_temperature) if theta_h0 is None else float(theta_h0))
    return (*th, *(th if prop is None else (float(prop[0]), float(prop[1]))))


def parameter_vector(vehicle: Vehicle, angle_rad: float) -> np.ndarray:
    """The simulator's parameter vector for a vehicle and a road/slipway angle (rad)."""
    return np.array([*vehicle.to_vector(), float(angle_rad)])


@functools.lru_cache(maxsize=64)
def _stepper(phase: str, options: ModelOptions, eps: float, law: ca.Function | None
             ) -> tuple[ca.Function, ca.Function]:
    """The closed-loop right-hand side ``f(x, a)`` under ``law`` (None: the envelope law) and its
    Dormand-Prince step (:func:`hepsopt.integrate.step_function`). ``a`` stacks the simulator's
    parameters, the law's and the event levels [stall speed, end distance, target speed]; the events are
    [v - stall, s - s_end, v - v_target] and, on the slipway, the draft (m, less 1e-9)."""
    rhs, env, _, _, names = phase_functions(phase, options, eps)
    n_p, n_q = len(NAMES) + 1, (law.size1_in(1) if law is not None else 0)
    x = ca.SX.sym("x", len(state_names(options)))
    a = ca.SX.sym("a", n_p + n_q + 3)
    p, q, level = a[:n_p], a[n_p:n_p + n_q], a[n_p + n_q:]
    u = law(_law_inputs(x, law), q) if law is not None else env(x, p)
    xdot, outs = rhs(x, u, p)
    g = [x[1] - level[0], x[0] - level[1], x[1] - level[2]]
    if phase == "transition":
        g.append(outs[names.index("draft")] - 1e-9)
    tag = f"{phase}_envelope" if law is None else law.name()
    f = ca.Function(f"{tag}_closed", [x, a], [xdot])
    return f, integrate.step_function(f, ca.Function(f"{tag}_events", [x, a], [ca.vertcat(*g)]))


def simulate(phase: str, vehicle: Vehicle, options: ModelOptions, *, angle_rad: float = 0.0, s0: float = 0.0,
             v0: float = 0.0, t_end: float = 60.0, s_end: float | None = None, v_target: float | None = None,
             control: Callable[[float, np.ndarray], np.ndarray] | ControlLaw | None = None, n_out: int = 600,
             rtol: float = 1e-9, atol: float = 1e-10, stall_speed: float = 1e-3,
             max_step: float = np.inf, eps: float = 0.0, theta0: float | None = None,
             theta_h0: float | None = None, prop_temperatures: tuple[float, float] | None = None) -> Trajectory:
    """Integrate one phase from (s0, v0) until ``s_end``, ``v_target``, a stall or ``t_end``.

    ``theta0``, ``theta_h0``: the winding and housing temperatures at the start (default: the vehicle's
    ``initial_winding_temperature`` and ``initial_housing_temperature``); ``prop_temperatures``: the propeller
    motor's (``drivetrain = two_motors``; default: the motor's).

    ``control(t, x) -> [F_wheel, thrust, P_shaft, T_motor, omega_motor]`` (a callable, or a :class:`ControlLaw`;
    a callable may leave out the last two) replaces the
    envelope law (used to replay an optimal solution; ``eps`` is then the optimiser's smoothing).
    The envelope law and a :class:`ControlLaw` are integrated by :mod:`hepsopt.integrate` (Dormand-Prince
    5(4), one CasADi call per step), a Python callable by scipy's DOP853, both to ``rtol``/``atol``.
    Returns a :class:`Trajectory` sampled at ``n_out`` points plus the integrator's steps, with ``status``
    one of ``distance``, ``target_speed``, ``stalled``, ``time``, and the ``events`` (``t_emerged`` when
    the hull leaves the water on a slipway).
    """
    if options.hull == "mesh":  # the mesh hull's pitch-up is this vehicle's
        from .physics.slipway_mesh import bind

        options = bind(options, effective_vehicle(vehicle, options))
    if control is not None and not isinstance(control, ControlLaw):
        return _simulate_callable(phase, vehicle, options, angle_rad, s0, v0, t_end, s_end, v_target, control,
                                  n_out, rtol, atol, stall_speed, max_step, eps, theta0, theta_h0, prop_temperatures)
    rhs, env, _, _, names = phase_functions(phase, options, eps)
    rhs = compiled.cached(rhs)
    p = parameter_vector(vehicle, angle_rad)
    law = control.function if isinstance(control, ControlLaw) else None
    q = np.asarray(control.params, dtype=float) if isinstance(control, ControlLaw) else np.zeros(0)
    f, step = _stepper(phase, options, eps, law)
    f, step = compiled.cached(f), compiled.cached(step)
    levels = [stall_speed, 0.0 if s_end is None else s_end, 0.0 if v_target is None else v_target]
    events = [integrate.Event(0, -1)]
    labels = {0: "stalled"}
    if s_end is not None:
        events.append(integrate.Event(1, 1))
        labels[1] = "distance"
    if v_target is not None:
        events.append(integrate.Event(2, 1))
        labels[2] = "target_speed"
    if phase == "transition":
        events.append(integrate.Event(3, -1, terminal=False))
        labels[3] = "t_emerged"
    x0 = np.array([s0, v0, 0.0, 0.0, *_initial_temperatures(vehicle, theta0, theta_h0, prop_temperatures)])
    snames = state_names(options)
    x0 = x0[:len(snames)]
    try:
        run = integrate.integrate(step, f, x0, np.concatenate([p, q, levels]), t_end, rtol=rtol, atol=atol,
                                  max_step=max_step, events=tuple(events))
    except integrate.IntegrationError as exc:
        raise RuntimeError(f"integration of the {phase} phase failed: {exc}") from exc
    found = {labels[i]: float(times[0]) for i, times in run.event_times.items()}
    status = "time" if run.status == "time" else labels[int(run.status)]
    t_final = float(run.t[-1])
    t = np.unique(np.concatenate([np.linspace(0.0, t_final, n_out), run.t]))
    xs = run.at(t)
    xs[:, -1] = run.x[:, -1]
    if law is None:
        us = np.asarray(env.map(t.size)(xs, np.tile(p[:, None], t.size)))
    else:
        us = np.asarray(_law_on_states(law, len(snames))(xs, np.tile(q[:, None], t.size)))
    outs = np.asarray(rhs.map(t.size)(xs, us, np.tile(p[:, None], t.size))[1])
    return Trajectory(phase=phase, t=t, states={n: xs[i] for i, n in enumerate(snames)},
                      outputs={n: outs[i] for i, n in enumerate(names)}, status=status, events=found)


def _simulate_callable(phase: str, vehicle: Vehicle, options: ModelOptions, angle_rad: float, s0: float,
                       v0: float, t_end: float, s_end: float | None, v_target: float | None,
                       control: Callable[[float, np.ndarray], np.ndarray], n_out: int, rtol: float, atol: float,
                       stall_speed: float, max_step: float, eps: float, theta0: float | None,
                       theta_h0: float | None, prop_temperatures: tuple[float, float] | None = None) -> Trajectory:
    """:func:`simulate` under a Python control law, by scipy's DOP853 with events."""
    rhs, _, xdot_f, _, names = phase_functions(phase, options, eps)
    rhs = compiled.cached(rhs)
    p_dm = ca.DM(parameter_vector(vehicle, angle_rad))

    def law(t: float, x: np.ndarray) -> np.ndarray:
        u = np.asarray(control(t, x), dtype=float).ravel()
        # [F_wheel, thrust, P_shaft] alone: no torque and speed, so the map's loss is the inverter's constant
        return np.concatenate([u, np.zeros(len(CONTROL_NAMES) - u.size)]) if u.size < len(CONTROL_NAMES) else u

    def f(t: float, x: np.ndarray) -> np.ndarray:
        return np.asarray(xdot_f(x, law(t, x), p_dm)).ravel()

    events: list[Callable[..., float]] = []
    labels: list[str] = []

    def stall(t: float, x: np.ndarray) -> float:
        return x[1] - stall_speed
    stall.terminal, stall.direction = True, -1  # type: ignore[attr-defined]
    events.append(stall)
    labels.append("stalled")
    if s_end is not None:
        def reach_s(t: float, x: np.ndarray) -> float:
            return x[0] - s_end
        reach_s.terminal, reach_s.direction = True, 1  # type: ignore[attr-defined]
        events.append(reach_s)
        labels.append("distance")
    if v_target is not None:
        def reach_v(t: float, x: np.ndarray) -> float:
            return x[1] - v_target
        reach_v.terminal, reach_v.direction = True, 1  # type: ignore[attr-defined]
        events.append(reach_v)
        labels.append("target_speed")
    if phase == "transition":
        d_index = names.index("draft")

        def emerged(t: float, x: np.ndarray) -> float:
            return float(np.asarray(rhs(x, law(t, x), p_dm)[1])[d_index, 0]) - 1e-9
        emerged.terminal, emerged.direction = False, -1  # type: ignore[attr-defined]
        events.append(emerged)
        labels.append("t_emerged")

    x0 = np.array([s0, v0, 0.0, 0.0, *_initial_temperatures(vehicle, theta0, theta_h0, prop_temperatures)])
    snames = state_names(options)
    x0 = x0[:len(snames)]
    from scipy.integrate import solve_ivp  # here: 0.4 s of imports that `hepsopt list` does not need

    sol = solve_ivp(f, (0.0, t_end), x0, method="DOP853", rtol=rtol, atol=atol, events=events,
                    dense_output=True, max_step=max_step)
    if sol.status < 0:
        raise RuntimeError(f"integration of the {phase} phase failed: {sol.message}")
    status = "time"
    found: dict[str, float] = {}
    for label, times in zip(labels, sol.t_events, strict=True):
        if len(times):
            found[label] = float(times[0])
            if label != "t_emerged" and sol.status == 1 and np.isclose(times[0], sol.t[-1]):
                status = label
    t_final = float(sol.t[-1])
    t = np.unique(np.concatenate([np.linspace(0.0, t_final, n_out), sol.t]))
    xs = sol.sol(t)
    xs[:, -1] = sol.y[:, -1]
    us = np.column_stack([law(ti, xs[:, i]) for i, ti in enumerate(t)])
    outs = np.asarray(rhs.map(t.size)(xs, us, np.tile(np.asarray(p_dm), (1, t.size)))[1])
    return Trajectory(phase=phase, t=t, states={n: xs[i] for i, n in enumerate(snames)},
                      outputs={n: outs[i] for i, n in enumerate(names)}, status=status, events=found)
