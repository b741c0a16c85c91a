"""Optimal egress: a problem and a vehicle -> a multiphase OCP, solved, verified and diagnosed.

:class:`EgressSolver` builds the parametric NLP once (``build_s``) and re-solves it at any vehicle or
problem parameter values, warm-started from a previous solution; it owns the three pieces around the
NLP: the initial guess (a forward simulation of the full-envelope control law), the verification
(the optimal controls replayed through the adaptive simulator) and the diagnosis of a problem
without a solution.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from . import egress_phases, interrupt
from .errors import InfeasibleError, InputError, SolverError
from .ocp import linear_solver
from .ocp.multiphase import Mesh, MultiphaseOCP, NLPResult, Transcription
from .ocp.refine import (
    LIMIT_CHECK_POINTS,
    RefinementPass,
    TranscriptionCache,
    path_excess,
    retried,
    solve_refined,
)
from .ocp.replay import IntervalIntegrator, hermite_crossing, replay_phase
from .ocp.solution import PhaseSolution, Solution
from .physics import battery, slipway, thermal, validity
from .physics.model_vehicle import effective_vehicle
from .physics.options import ModelOptions
from .physics.powertrain import propeller_motor, wheel_force_from_torque
from .problems import Problem
from .simulate import ControlLaw, Trajectory, simulate
from .vehicle import NAMES, Vehicle

INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility")


#: the weight (s/J) of the battery energy in the time objective of one motor: it picks, among equal least times, the
#: one of least energy (a wheel clutch could slip where the wheels are at their grip anyway); 1e-9 s/J adds
#: 1e-4 s to the objective of a 100 kJ egress (the time reported is the arrival time alone). Larger weights were
#: tried (docs/performance.md): 1e-8 s/J lost min_time_egress with the pack (1000 iterations), 1e-7 s/J a co-design
#: front (Error_In_Step_Computation); the flat direction of equal times leaves IPOPT's path sensitive to the guess
TIME_ENERGY_TIE_S_PER_J = 1e-9
#: a jump of the envelope law's wheel-clutch slip (rad/s between two samples) that the first mesh puts a boundary on
SLIP_JUMP_RAD_S = 50.0


@dataclass
class EnvelopeRun:
    """Forward simulation of the full-envelope law through the phases (the paper's policy, traction-limited)."""

    trajectories: list[Trajectory]
    final_time_s: float
    stalled: bool
    diagnosis: str = ""

    def validity(self) -> list[dict[str, Any]]:
        """Where the run left an empirical model's range (worst per quantity over the phases)."""
        return validity.merge(e for tr in self.trajectories for e in tr.validity())


@dataclass
class SolveResult:
    """Everything a solve produced (SI units)."""

    status: str
    objective: float
    final_time_s: float
    energy_J: float  # noqa: N815
    solution: Solution | None
    outputs: list[dict[str, np.ndarray]]
    verification: dict[str, Any]
    passes: list[RefinementPass]
    timing: dict[str, float]
    iterations: int
    ipopt_status: str
    envelope_time_s: float
    parameters: np.ndarray
    nlp: NLPResult | None = None
    diagnosis: str = ""
    collocation_error: float = float("nan")
    extras: dict[str, Any] = field(default_factory=dict)
    #: where the solution left an empirical model's range of validity (:mod:`hepsopt.physics.validity`)
    validity: list[dict[str, Any]] = field(default_factory=list)
    #: the linear solvers and every retry of the solve (:func:`hepsopt.ocp.linear_solver.record`)
    solver: dict[str, Any] = field(default_factory=dict)
    #: the physical limits the model preset leaves unenforced that the solution exceeds (:func:`limits_exceeded`)
    limits_exceeded: list[dict[str, Any]] = field(default_factory=list)
    #: with ``egress_battery = rint``, the pack over the climb (:func:`pack_balance`); else empty
    battery: dict[str, float] = field(default_factory=dict)


def pack_balance(sol: Solution, states: tuple[str, ...], p: np.ndarray) -> dict[str, float]:
    """The pack over a solved egress with its SOC as a state (J, -): the SOC at the start and the end, the
    chemical energy it gave up (:func:`hepsopt.physics.battery.chemical_energy_J`), the terminal energy (the
    bus's, the state E_batt, less the generator's constant output times the time), the generator's energy and
    the R I^2 loss, their difference (so chemical = terminal + loss by construction; the loss is checked
    against the integral of R I^2 in the tests). Empty without the SOC."""
    if egress_phases.SOC not in states:
        return {}
    i = states.index(egress_phases.SOC)
    veh, _, prob = egress_phases.split_parameters(p)
    gen_w = float(prob["generator_output_W"])
    soc0, soc1 = float(sol.phases[0].x[i, 0]), float(sol.phases[-1].x[i, -1])
    chem = float(battery.chemical_energy_J(soc0, soc1, veh))
    generator_j = gen_w * sol.final_time
    terminal = float(sol.phases[-1].x[2, -1]) - generator_j
    return {"soc_start": soc0, "soc_end": soc1, "chemical_J": chem, "terminal_J": terminal,
            "generator_J": generator_j, "loss_J": chem - terminal}


def limits_exceeded(outputs: list[dict[str, np.ndarray]], phase_names: tuple[str, ...], options: ModelOptions
                    ) -> list[dict[str, Any]]:
    """The physical limits a model preset does not enforce that the solution goes past: today the tyre
    adhesion limit (``traction_limit = off``, the paper's choice). One entry per limit: its name, the
    largest excess ``excess_N`` (wheel force - mu*N_rear, N) and where (phase, t, s), and the peak use
    (as ``peak_traction_use``); empty when every limit is enforced or kept."""
    if options.traction_limit == "on":
        return []
    worst: tuple[float, str, float, float] | None = None
    peak_use = 0.0
    for name, o in zip(phase_names, outputs, strict=True):
        if "F_traction_max" not in o or o["t"].size < 2:
            continue
        excess = np.asarray(o["F_wheel"], float) - np.asarray(o["F_traction_max"], float)
        i = int(np.argmax(excess))
        if worst is None or excess[i] > worst[0]:
            worst = (float(excess[i]), name, float(o["t"][i]), float(o["s"][i]))
        peak_use = max(peak_use, float(np.max(o["traction_use"][1:])))
    if worst is None or worst[0] <= 0.0:
        return []
    excess_n, phase, t, s_m = worst
    return [{"limit": "tyre adhesion: wheel force <= mu*N_rear", "option": "traction_limit = off",
             "excess_N": excess_n, "peak_use": peak_use, "where": {"phase": phase, "t_s": t, "s_m": s_m}}]


def add_winding(outputs: list[dict[str, np.ndarray]], vehicle: Vehicle) -> None:
    """Add the winding and housing temperatures ``theta``, ``theta_h`` along the phases' outputs (from the heat of
    their motor torque and speed), phase after phase from the vehicle's initial temperatures
    (:func:`hepsopt.physics.thermal.integrate`); where the outputs have a propeller motor (``T_prop_motor``,
    ``drivetrain = two_motors``), its ``theta_p``, ``theta_ph`` too."""
    x0 = (float(vehicle.initial_winding_temperature), float(vehicle.initial_housing_temperature))
    motors = [("theta", "theta_h", "T_motor", "omega_motor", vehicle)]
    if outputs and "T_prop_motor" in outputs[0]:
        motors.append(("theta_p", "theta_ph", "T_prop_motor", "omega_prop_motor", propeller_motor(vehicle)))
    for th, th_h, torque, omega, machine in motors:
        x = x0
        for o in outputs:
            o[th], o[th_h] = thermal.integrate(o["t"], o[torque], o[omega], *x, machine)
            x = (float(o[th][-1]), float(o[th_h][-1]))


def _with_winding(guess: Solution | None, solver: EgressSolver, vehicle: Vehicle, p: np.ndarray) -> Solution | None:
    """A guess without the temperatures, given them (integrated along it) for a solver whose phases carry them
    (inserted after :data:`hepsopt.egress_phases.STATES`, before the SOC)."""
    if guess is None or guess.phases[0].x.shape[0] == len(solver.states):
        return guess
    states = guess.phases[0].state_names
    outputs = [solver.phase_outputs(k, guess, p, states=states) for k in range(len(guess.phases))]
    add_winding(outputs, vehicle)
    n = len(egress_phases.STATES)
    temps = [k for k in solver.states if k.startswith("theta")]
    return Solution([dataclasses.replace(ph, x=np.vstack([ph.x[:n], *[o[k] for k in temps], ph.x[n:]]),
                                         state_names=solver.states)
                     for ph, o in zip(guess.phases, outputs, strict=True)])


def add_battery_states(trajectories: list[Trajectory], p: np.ndarray, soc0: float) -> None:
    """Give simulated egress phases the pack's state of charge ``soc`` (``egress_battery = rint``) from ``soc0``:
    each sample step at its mean bus power (the E_batt difference over the step, exact) less the generator's output,
    stepped by :func:`hepsopt.physics.battery.step` (the mission simulator's pack). A guess and a check, not a
    solution: the OCP integrates the SOC with its collocation."""
    veh, _, prob = egress_phases.split_parameters(p)
    gen = float(prob["generator_output_W"])
    soc = float(soc0)
    for traj in trajectories:
        t, e = traj.t, traj.states["E_batt"]
        out = np.empty(t.size)
        out[0] = soc
        for i in range(t.size - 1):
            dt = float(t[i + 1] - t[i])
            if dt > 0.0:
                soc = battery.step(float(e[i + 1] - e[i]) / dt - gen, soc, dt, veh)[0]
            out[i + 1] = soc
        traj.states[egress_phases.SOC] = out


def parameter_vector(vehicle: Vehicle, problem: Problem) -> np.ndarray:
    """The NLP parameter vector: vehicle fields then :data:`hepsopt.egress_phases.PROBLEM_NAMES` (SI)."""
    si = problem.si()
    return np.array([*vehicle.to_vector(), *[si[n] for n in egress_phases.PROBLEM_NAMES]])


def _wedge_ratio(vehicle: Vehicle, angle_rad: float, options: ModelOptions) -> float:
    vehicle = effective_vehicle(vehicle, options)
    return float(slipway.toe_wedge_ratio(slipway.toe_draft(angle_rad, vehicle, options), angle_rad, vehicle, options))


def _check_wedge_fits(vehicle: Vehicle, problem: Problem, options: ModelOptions) -> None:
    """The wedge model needs the immersed wedge at the toe to fit the hull: an InputError naming the least angle."""
    angle = math.radians(problem.parameters["slipway_angle_deg"])
    if _wedge_ratio(vehicle, angle, options) <= 1.0:
        return
    lo, hi = angle, math.radians(45.0)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _wedge_ratio(vehicle, mid, options) > 1.0 else (lo, mid)
    raise InputError(f"slipway_angle_deg = {problem.parameters['slipway_angle_deg']:g} is too shallow for the slipway "
                     f"wedge model: the immersed wedge at the toe would be longer than the hull "
                     f"({vehicle.hull_waterline_length_m:g} m); allowed >= {math.degrees(hi):.2f} deg at this mass")


class EgressSolver:
    """A problem's NLP, built once and re-solved at many parameter values."""

    def __init__(self, problem: Problem, options: ModelOptions | None = None, time_limit_s: float | None = None,
                 thermal_bound: bool = False):
        """``time_limit_s``: IPOPT's wall-clock limit for each NLP solve (None: no limit). ``thermal_bound``:
        the phases carry the winding temperature as a state, bounded by 1 (with ``motor_thermal =
        winding``, a solve whose horizon is long enough for the limit to bind is handed to such a solver,
        see :meth:`solve`)."""
        self.problem = problem
        self.time_limit_s = time_limit_s
        self.options = options if options is not None else problem.options()
        self.eps = float(problem.solver["smoothing"])
        self.thermal_bound = thermal_bound
        self.phases = [egress_phases.egress_phase(name, self.options, self.eps, thermal_bound)
                       for name in problem.phases]
        self.states = self.phases[0].states
        self._bounded: EgressSolver | None = None
        self.transcription: Transcription | None = None
        self._last: SolveResult | None = None
        self._scales: list[tuple[float, np.ndarray]] = []
        self._objective_scale = 1.0
        self._cache: TranscriptionCache | None = None
        self._replayers: dict[tuple[int, int], IntervalIntegrator] = {}

    # --- the OCP ----------------------------------------------------------------------------------
    def _start_end(self, p: Any) -> tuple[Any, list[Any]]:
        names = self.problem.phases
        _, _, prob = egress_phases.split_parameters(p)
        start = -prob["start_distance_m"] if names[0] == "water" else 0.0 * prob["end_distance_m"]
        ends = []
        for k, name in enumerate(names):
            last = k == len(names) - 1
            if name == "water":
                ends.append(0.0 * prob["end_distance_m"])
            elif name == "transition" and not last:
                ends.append(egress_phases.emergence_distance(p, self.options))
            else:
                ends.append(prob["end_distance_m"])
        return start, ends

    def _ocp(self) -> MultiphaseOCP:
        """The OCP of the problem's phases, scaled from the envelope law's trajectory."""
        n = len(self.phases)
        nx = len(self.states)
        x0 = ca.SX.sym("x0", nx * n)
        xf = ca.SX.sym("xf", nx * n)
        durations = ca.SX.sym("T", n)
        p = ca.SX.sym("p", len(egress_phases.PARAMETER_NAMES))
        _, _, prob = egress_phases.split_parameters(p)
        start, ends = self._start_end(p)
        veh, _, _ = egress_phases.split_parameters(p)
        e = [x0[0] - start, x0[1] - prob["start_speed_m_s"], x0[2]]
        names = ["s0", "v0", "E0"]
        if self.thermal_bound:
            e += [x0[3] - veh.initial_winding_temperature, x0[4] - veh.initial_housing_temperature]
            names += ["theta0", "theta_h0"]
            if "theta_p" in self.states:  # the propeller motor starts at the same temperatures
                e += [x0[5] - veh.initial_winding_temperature, x0[6] - veh.initial_housing_temperature]
                names += ["theta_p0", "theta_ph0"]
        i_soc = self.states.index(egress_phases.SOC) if egress_phases.SOC in self.states else -1
        if i_soc >= 0:
            e.append(x0[i_soc] - veh.soc_initial)
            names.append("soc0")
        e += [(xf[nx * k] - ends[k]) for k in range(n)]
        lb, ub = [0.0] * len(e), [0.0] * len(e)
        names += [f"s_end.{ph}" for ph in self.problem.phases]
        if self.problem.objective == "energy":
            e.append(ca.sum1(durations) - prob["max_time_s"])
            lb.append(-np.inf)
            ub.append(0.0)
            names.append("arrival_time")
            objective = xf[nx * (n - 1) + 2]
            if i_soc >= 0:  # the chemical energy the pack gives up, its R I^2 losses included
                objective = battery.chemical_energy_J(x0[i_soc], xf[nx * (n - 1) + i_soc], veh)
        else:
            objective = ca.sum1(durations)
            if self.options.drivetrain in ("single_motor", "two_motors"):
                # equal least times (a clutch that slips where the wheels are at their grip anyway; a propeller motor
                # turning a propeller out of the water): the least energy
                objective = objective + TIME_ENERGY_TIE_S_PER_J * xf[nx * (n - 1) + 2]
        phases = [egress_phases.with_scales(mp.ocp, t, sc)
                  for mp, (t, sc) in zip(self.phases, self._scales, strict=True)]
        return MultiphaseOCP(
            phases=phases, n_params=len(egress_phases.PARAMETER_NAMES),
            objective=ca.Function("objective", [x0, xf, durations, p], [objective]),
            boundary=ca.Function("boundary", [x0, xf, durations, p], [ca.vertcat(*e)]),
            boundary_lb=np.array(lb), boundary_ub=np.array(ub), boundary_names=tuple(names),
            objective_scale=self._objective_scale,
            control_regularization=float(self.problem.solver["regularization"]))

    def _ipopt(self) -> dict[str, Any]:
        solver = self.problem.solver
        opts: dict[str, Any] = {"max_iter": int(solver["max_iter"]), "tol": float(solver["tol"])}
        if self.time_limit_s is not None:
            opts["max_wall_time"] = float(self.time_limit_s)
        return opts

    # --- the envelope law: guess, bound and feasibility check --------------------------------------
    def envelope(self, p: np.ndarray, rtol: float = 1e-8) -> EnvelopeRun:
        """Simulate the full-envelope law phase by phase (to ``rtol``, and an absolute tolerance a tenth
        of it); a stall names the binding limit."""
        start, ends = self._start_end(p)
        s0, v0, e0 = float(start), float(p[len(NAMES) + egress_phases.PROBLEM_NAMES.index("start_speed_m_s")]), 0.0
        th0 = float(p[NAMES.index("initial_winding_temperature")])
        thh0 = float(p[NAMES.index("initial_housing_temperature")])
        prop_th = (th0, thh0)
        trajs: list[Trajectory] = []
        t_total = 0.0
        for mp, s_end in zip(self.phases, ends, strict=True):
            v_start = max(v0, 1e-6) if mp.name == "water" else max(v0, 0.02)
            traj = simulate(mp.simulator_phase, egress_phases.phase_vehicle(mp.name, p), self.options,
                            angle_rad=float(p[len(NAMES)]), s0=s0, v0=v_start, t_end=600.0,
                            s_end=float(s_end), control=ControlLaw(mp.envelope_law, p), n_out=200, eps=self.eps,
                            rtol=rtol, atol=0.1 * rtol, theta0=th0, theta_h0=thh0, prop_temperatures=prop_th)
            traj.states["E_batt"] = traj.states["E_batt"] + e0
            traj.t = traj.t + t_total
            trajs.append(traj)
            if traj.status != "distance":
                return EnvelopeRun(trajs, math.inf, True, self._stall_diagnosis(mp, traj, p))
            t_total = float(traj.t[-1])
            s0, v0, e0 = float(s_end), float(traj.v[-1]), float(traj.states["E_batt"][-1])
            th0, thh0 = float(traj.states["theta"][-1]), float(traj.states["theta_h"][-1])
            if "theta_p" in traj.states:
                prop_th = (float(traj.states["theta_p"][-1]), float(traj.states["theta_ph"][-1]))
        if egress_phases.SOC in self.states:
            add_battery_states(trajs, p, float(p[NAMES.index("soc_initial")]))
        return EnvelopeRun(trajs, t_total, False)

    def _pack_diagnosis(self, run: EnvelopeRun, p: np.ndarray) -> str:
        """Which of the pack's limits the envelope law's climb passes (``egress_battery = rint``): the SOC window
        or the discharge limit, with the numbers; "" when it keeps both (or without the SOC)."""
        if egress_phases.SOC not in self.states or run.stalled:
            return ""
        veh, _, prob = egress_phases.split_parameters(p)
        gen = float(prob["generator_output_W"])
        soc_end = float(run.trajectories[-1].states[egress_phases.SOC][-1])
        t = np.concatenate([tr.t for tr in run.trajectories])
        e = np.concatenate([tr.states["E_batt"] for tr in run.trajectories])
        keep = np.concatenate([[True], np.diff(t) > 1e-9])
        peak = float(np.max(np.diff(e[keep]) / np.diff(t[keep]))) - gen
        limit_w = 1e3 * veh.battery_discharge_power_kw
        if peak > limit_w:
            return (f"no climb within battery_discharge_power_kw = {veh.battery_discharge_power_kw:g} (IPOPT); the "
                    f"full-envelope law draws up to {peak / 1e3:.2f} kW from the pack (generator {gen / 1e3:g} kW)")
        if soc_end < veh.soc_min:
            return (f"no climb within the SOC window from soc_initial = {veh.soc_initial:g} (IPOPT); the "
                    f"full-envelope law ends at SOC {soc_end:.4f}, below soc_min = {veh.soc_min:g} (generator "
                    f"{gen / 1e3:g} kW)")
        return ""

    def _stall_diagnosis(self, mp: egress_phases.EgressPhase, traj: Trajectory, p: np.ndarray) -> str:
        s_stall = float(traj.s[-1])
        at = {"s": s_stall, "v": 1e-3, "E_batt": 0.0, "theta": float(traj.states["theta"][-1]),
              "theta_h": float(traj.states["theta_h"][-1]),
              **{k: float(traj.states[k][-1]) for k in ("theta_p", "theta_ph") if k in traj.states},
              egress_phases.SOC: float(p[NAMES.index("soc_initial")])}
        x = np.array([at[n] for n in self.states])
        u = np.asarray(mp.policy(x, p)).ravel()
        y = dict(zip(mp.output_names, np.asarray(mp.outputs(x, u, p)).ravel(), strict=True))
        resist = y.get("F_i", 0.0) + y.get("F_f", 0.0) + y.get("R", 0.0)
        veh = effective_vehicle(Vehicle.from_vector(p[:len(NAMES)]), self.options)
        torque_cap = wheel_force_from_torque(veh.max_torque_nm, veh.wheel_gear_ratio, veh.wheel_radius_m,
                                             veh.driveline_efficiency)
        adhesion = y.get("F_traction_max", math.inf) if self.options.traction_limit == "on" else math.inf
        thrust = y.get("thrust", 0.0)
        theta, theta_h = at["theta"], at["theta_h"]
        hot_torque = float(thermal.available_torque(theta, theta_h, veh)) if (
            self.options.motor_thermal == "winding") else veh.max_torque_nm
        if hot_torque < veh.max_torque_nm * (1 - 1e-6) and hot_torque <= adhesion * veh.wheel_radius_m / (
                veh.driveline_efficiency * veh.wheel_gear_ratio):
            torque_cap = wheel_force_from_torque(hot_torque, veh.wheel_gear_ratio, veh.wheel_radius_m,
                                                 veh.driveline_efficiency)
            limit = (f"the winding's temperature (motor_thermal = winding): at theta = {theta:.3f} (housing "
                     f"{theta_h:.3f}) the motor holds {hot_torque:.1f} N*m, a wheel force of {torque_cap:.0f} N, "
                     f"below its peak {veh.max_torque_nm:.1f} N*m; its continuous torque is "
                     f"{float(thermal.continuous_torque(0.0, veh)):.1f} N*m at low speed")
        elif adhesion < torque_cap:
            limit = (f"tyre adhesion: mu*N_rear = {adhesion:.0f} N (mu = {veh.friction:g}) is below the motor's "
                     f"torque-limited wheel force {torque_cap:.0f} N")
        else:
            limit = (f"motor torque: the wheel force is capped at {torque_cap:.0f} N "
                     f"(T_max = {veh.max_torque_nm:.1f} N*m)")
        return (f"the vehicle stalls in the {mp.name} phase at s = {s_stall:.2f} m: grade + rolling + drag "
                f"{resist:.0f} N against {min(adhesion, torque_cap):.0f} N at the wheels + {thrust:.0f} N thrust; "
                f"binding limit: {limit}")

    # --- solve --------------------------------------------------------------------------------------
    def check_geometry(self, vehicle: Vehicle, problem: Problem | None = None) -> None:
        """Raise an :class:`InputError` when the problem's geometry does not hold at this vehicle: the
        wedge does not fit the slipway, or the egress ends before the hull has left the water."""
        problem = problem or self.problem
        if "transition" in problem.phases:
            _check_wedge_fits(vehicle, problem, self.options)
        if "land" in problem.phases and "transition" in problem.phases:
            s_em = float(egress_phases.emergence_distance(parameter_vector(vehicle, problem), self.options))
            if problem.parameters["end_distance_m"] <= s_em + 0.05:
                raise InputError(f"end_distance_m = {problem.parameters['end_distance_m']:g} must exceed the point "
                                 f"where the hull leaves the water, s = {s_em:.2f} m (+0.05 m), at this angle and mass")

    def solve(self, vehicle: Vehicle, problem: Problem | None = None, warm: bool = False, verify: bool = True,
              refine: bool = True, start: SolveResult | None = None, envelope: bool | None = None,
              guess: Solution | None = None,
              on_outputs: Callable[[list[dict[str, np.ndarray]]], None] | None = None) -> SolveResult:
        """Solve at a vehicle and problem parameter values (the NLP is built on the first call).

        By default every call starts like ``hepsopt solve``, from the full-envelope law, so its answer
        does not depend on what this solver solved before. ``warm``: start from this solver's last
        result instead (fewer iterations near it; on this non-convex NLP the answer may then depend on
        the history); ``start``: the result to warm-start from. On the NLP a start was solved on, its
        multipliers are reused. ``envelope``: also simulate the full-envelope law (the bound
        ``envelope_time_s``); default only when there is no start. ``guess``: a trajectory (a
        :class:`Solution` of these phases, on any mesh) to start from instead of the envelope law, which
        then need not get up (near the edge of feasibility an optimal control climbs where the envelope
        law, a sub-optimal one, stalls); the scales are then the guess's. Raises :class:`InfeasibleError`
        (with the binding limit) or :class:`SolverError`; Ctrl-C raises :class:`KeyboardInterrupt`,
        never a solver failure (:func:`hepsopt.interrupt.guard`). ``on_outputs``: called with the optimal
        solution's output series (:attr:`SolveResult.outputs`) as soon as they exist, before the
        verification (``solve`` starts drawing its figures there).
        """
        with interrupt.guard():
            return self._solve(vehicle, problem, warm, verify, refine, start, envelope, guess, on_outputs)

    def _solve(self, vehicle: Vehicle, problem: Problem | None, warm: bool, verify: bool, refine: bool,
               start: SolveResult | None, envelope: bool | None, guess: Solution | None = None,
               on_outputs: Callable[[list[dict[str, np.ndarray]]], None] | None = None) -> SolveResult:
        problem = problem or self.problem
        p = parameter_vector(vehicle, problem)
        timing = {"build_s": 0.0, "solve_s": 0.0, "guess_s": 0.0, "verify_s": 0.0, "refine_s": 0.0,
                  "iterations": 0}
        t_start = time.perf_counter()
        self.check_geometry(vehicle, problem)
        if start is None and warm:
            start = self._last
        run = None
        if guess is not None:
            # scaled from the guess: its phases' durations and largest states
            self._set_scales([(ph.duration, np.abs(ph.x).max(axis=1)) for ph in guess.phases],
                             guess.final_time if problem.objective == "time" else float(guess.phases[-1].x[2, -1]))
        elif envelope or start is None or self.transcription is None:
            run = self.envelope(p)
            if run.stalled:
                raise InfeasibleError(f"infeasible: {run.diagnosis}")
        timing["guess_s"] = time.perf_counter() - t_start
        if self.options.motor_thermal == "winding" and not self.thermal_bound:
            horizon = run.final_time_s if run is not None else 1.05 * (
                guess.final_time if guess is not None else start.final_time_s)  # type: ignore[union-attr]
            if problem.objective == "energy":
                horizon = max(horizon, problem.si()["max_time_s"])
            machines = [vehicle, *([propeller_motor(vehicle)] if self.options.drivetrain == "two_motors" else [])]
            if any(thermal.can_reach_limit(horizon, machine) for machine in machines):
                # long enough for the winding limit to act: the phases with the winding temperature, bounded
                # (kept out of the others: an extra state that cannot bind only makes IPOPT's path fragile,
                # measured at mu = 0.35 and at 10 deg, mu = 0.6)
                if self._bounded is None:
                    self._bounded = EgressSolver(self.problem, self.options, self.time_limit_s, thermal_bound=True)
                return self._bounded._solve(vehicle, problem, warm, verify, refine, None, envelope,
                                            _with_winding(guess, self._bounded, vehicle, p), on_outputs)
        if run is not None:
            # scaled from this point's envelope run, every time: the scales are NLP parameters, so a kept
            # NLP solves this point as a fresh one would, whatever it was built at
            self._set_scales([(float(traj.t[-1] - traj.t[0]),
                               np.array([np.abs(traj.states[n]).max() for n in self.states]))
                              for traj in run.trajectories],
                             run.final_time_s if problem.objective == "time"
                             else float(run.trajectories[-1].states["E_batt"][-1]))
        if self.transcription is None:
            timing["build_s"] += self._build(self._initial_meshes(problem))
            assert self.transcription is not None
            self._cache = TranscriptionCache(self.transcription.ocp, self._ipopt())
            self._cache.add(self.transcription)
        if guess is None and self.options.drivetrain == "single_motor":
            # the first mesh with a boundary where this point's envelope law's slip jumps (same shape, so the same
            # NLP), warm or cold alike: a control is continuous inside an interval, and the refinement keeps the
            # branch each interval starts on, so the answer depends on where the first mesh puts the jump
            run = run if run is not None else self.envelope(p)
            if not run.stalled:
                self.transcription = self.transcription.on(self._aligned_meshes(run, p))
        res, run = self._first_solve(p, start, run, timing, guess)
        if not res.success:
            run = run if run is not None else self.envelope(p)
            if run.stalled:
                raise InfeasibleError(f"infeasible: {run.diagnosis}")
            if res.status in INFEASIBLE_STATUSES:
                pack = self._pack_diagnosis(run, p)
                if pack:
                    raise InfeasibleError(f"infeasible: {pack}")
                raise InfeasibleError(f"infeasible: IPOPT {res.status} although the envelope law gets up in "
                                      f"{run.final_time_s:.2f} s; check the arrival-time bound and the end conditions")
            raise SolverError(f"IPOPT did not converge: {res.status} after {res.iterations} iterations")
        base = res
        passes: list[RefinementPass] = []
        col_err = float("nan")
        final_tr = self.transcription
        if refine:
            tr = self.transcription
            assert tr is not None
            t1 = time.perf_counter()
            mesh_cfg = problem.mesh
            final_tr, res, passes, _ = solve_refined(
                tr.ocp, tr.meshes, p, None, tol=float(mesh_cfg["tolerance"]), max_passes=int(mesh_cfg["max_passes"]),
                max_intervals=int(mesh_cfg["max_intervals"]), ipopt_options=self._ipopt(), transcription=tr,
                result=res, cache=self._cache, corner_resolution=float(mesh_cfg["corner_resolution"]),
                limit_tolerance=float(mesh_cfg["limit_tolerance"]))
            later = passes[1:]
            timing["build_s"] += sum(ps.build_s for ps in later)
            timing["solve_s"] += sum(ps.solve_s for ps in later)
            timing["iterations"] += sum(ps.iterations for ps in later)
            timing["refine_s"] = time.perf_counter() - t1 - sum(ps.build_s + ps.solve_s for ps in later)
            col_err = passes[-1].max_error
            if not res.success:
                raise SolverError(f"IPOPT did not converge on the refined mesh: {res.status}")
        sol = res.solution
        limit = float(problem.si()["max_time_s"])
        if problem.objective == "time" and sol.final_time > limit * (1 + 1e-9):
            # the least time exceeds the bound, so no climb meets it (the energy objective has it as a row)
            raise InfeasibleError(f"infeasible: the fastest climb takes {sol.final_time:.4g} s, more than "
                                  f"max_time_s = {limit:g} s")
        outputs = [self.phase_outputs(k, sol, p) for k in range(len(self.phases))]
        if "theta" not in self.states:  # reported: the winding temperature along the solution
            add_winding(outputs, vehicle)
        if on_outputs is not None:
            on_outputs(outputs)
        verification: dict[str, Any] = {}
        if verify:
            t2 = time.perf_counter()
            verification = self.verify(sol, p, outputs)
            timing["verify_s"] = time.perf_counter() - t2
        iterations = int(timing.pop("iterations"))
        timing["total_s"] = time.perf_counter() - t_start
        objective = sol.final_time if problem.objective == "time" else res.objective  # the time without its tie-break
        result = SolveResult(status="optimal", objective=objective, final_time_s=sol.final_time,
                             energy_J=float(sol.phases[-1].x[2, -1]), solution=sol, outputs=outputs,
                             verification=verification, passes=passes, timing=timing, iterations=iterations,
                             ipopt_status=res.status,
                             envelope_time_s=run.final_time_s if run is not None else float("nan"), parameters=p,
                             nlp=res, collocation_error=col_err,
                             validity=validity.merge(e for mp, out in zip(self.phases, outputs, strict=True)
                                                     for e in validity.assess(mp.name, out, out["t"], out["s"])))
        result.limits_exceeded = limits_exceeded(outputs, problem.phases, self.options)
        result.battery = pack_balance(sol, self.states, p)
        result.solver = linear_solver.record([ps.attempts for ps in passes] if passes else [res.attempts])
        result.extras.update({"envelope": run, "transcription": final_tr, "base_nlp": base,
                              "base_transcription": self.transcription, "solver": self})
        self._last = result
        return result

    def _set_scales(self, scales: list[tuple[float, np.ndarray]], objective: float) -> None:
        """The phases' (duration, state magnitudes) and the objective's magnitude (a time, or an energy
        floored at 1 J) a solve starts from, applied to the kept NLP (its scales are NLP parameters)."""
        self._scales = scales
        self._objective_scale = objective if self.problem.objective == "time" else max(objective, 1.0)
        if self.transcription is not None:
            self.transcription = self.transcription.with_scales(
                [egress_phases.phase_scales(t, mag) for t, mag in self._scales], self._objective_scale)

    def _first_solve(self, p: np.ndarray, start: SolveResult | None, run: EnvelopeRun | None,
                     timing: dict[str, float], trajectory: Solution | None = None
                     ) -> tuple[NLPResult, EnvelopeRun | None]:
        """Solve on the current NLP from ``trajectory``, ``start`` or the envelope law; if a warm start fails,
        retry cold from the envelope law. Returns the result and the envelope run (if one was simulated)."""
        assert self.transcription is not None
        if trajectory is not None:
            guess, warm_from = trajectory, None
        else:
            guess, warm_from = self._start_guess(start, p, run)
        res = self.transcription.solve(p, guess, warm_from=warm_from,
                                       primal=start is not None or trajectory is not None)
        timing["solve_s"] += res.solve_s
        timing["iterations"] += res.iterations
        if not res.success and start is not None:
            run = run if run is not None else self.envelope(p)
            if not run.stalled:
                guess, _ = self._start_guess(None, p, run)
                failed = res
                res = self.transcription.solve(p, guess)
                res.attempts = [*failed.attempts,
                                *retried(res.attempts, f"retry cold from the envelope law: {failed.status}")]
                timing["solve_s"] += res.solve_s
                timing["iterations"] += res.iterations
        return res, run

    def _build(self, meshes: list[Mesh]) -> float:
        """Build the NLP on ``meshes``; returns the seconds it took."""
        t0 = time.perf_counter()
        self.transcription = Transcription(self._ocp(), meshes, self._ipopt())
        return time.perf_counter() - t0

    def _start_guess(self, start: SolveResult | None, p: np.ndarray, run: EnvelopeRun | None,
                     ) -> tuple[Solution | None, NLPResult | None]:
        """The start of a solve: the previous result with its multipliers on the NLP it was solved on, its
        solution (interpolated) on another, or the envelope law."""
        if start is not None and start.solution is not None:
            base = start.extras.get("base_nlp")
            if base is not None and start.extras.get("base_transcription") is self.transcription:
                return None, base
            return start.solution, None
        assert run is not None
        return Solution([self._phase_from_guess(k, run, p) for k in range(len(self.phases))]), None

    def _initial_meshes(self, problem: Problem | None = None) -> list[Mesh]:
        """A problem's first meshes (default this solver's): uniform, ``[mesh] intervals`` per phase of ``degree``."""
        problem = problem or self.problem
        degree = int(problem.mesh["degree"])
        return [Mesh.uniform(int(n), degree) for n in problem.mesh["intervals"]]

    def _aligned_meshes(self, run: EnvelopeRun, p: np.ndarray) -> list[Mesh]:
        """The problem's initial meshes with, in each phase, the interior boundary nearest to each jump of the
        envelope law's wheel-clutch slip (more than :data:`SLIP_JUMP_RAD_S` between two samples) moved onto it.
        One motor's optimal slip jumps where the propeller's push at its own speed falls below the push at the
        envelope's corner; the collocation keeps the branch each interval starts on (tests/test_pointwise_optimum)."""
        meshes = []
        for k, (mesh, traj) in enumerate(zip(self._initial_meshes(), run.trajectories, strict=True)):
            t = traj.t - traj.t[0]
            if mesh.intervals < 2 or t[-1] <= 0.0:
                meshes.append(mesh)
                continue
            x = np.vstack([traj.states[n] for n in self.states])
            slip = np.asarray(self.phases[k].policy(x, p))[2]
            breaks = mesh.breaks.copy()
            for j in np.flatnonzero(np.abs(np.diff(slip)) > SLIP_JUMP_RAD_S):
                tau = 0.5 * (t[j] + t[j + 1]) / t[-1]
                i = 1 + int(np.argmin(np.abs(breaks[1:-1] - tau)))
                if breaks[i - 1] + 1e-3 < tau < breaks[i + 1] - 1e-3:
                    breaks[i] = tau
            meshes.append(Mesh(np.diff(breaks), mesh.degree))
        return meshes

    def _phase_from_guess(self, k: int, run: EnvelopeRun, p: np.ndarray) -> PhaseSolution:
        """Mission phase ``k`` of the envelope law as a solution on the NLP's initial mesh."""
        assert self.transcription is not None
        mesh = self.transcription.meshes[k]
        traj = run.trajectories[k]
        t = traj.t - traj.t[0]
        duration = max(float(t[-1]), 1e-2)
        tau = mesh.state_nodes() * duration
        x = np.vstack([np.interp(tau, t, traj.states[n]) for n in self.states])
        u = np.asarray(self.phases[k].policy(x[:, 1:], p))
        return PhaseSolution(self.phases[k].name, self.states, egress_phases.CONTROLS, mesh.fractions, mesh.degree,
                             float(traj.t[0]), duration, x, u)

    def phase_outputs(self, k: int, sol: Solution, p: np.ndarray, states: tuple[str, ...] | None = None
                      ) -> dict[str, np.ndarray]:
        """Every named output of phase ``k`` at its state nodes (controls extrapolated to the first node).
        ``states``: the solution's states, when they are not this solver's (a guess without the winding
        temperature)."""
        ph = sol.phases[k]
        states = states or self.states
        mp = self.phases[k] if states == self.states else egress_phases.egress_phase(
            self.phases[k].name, self.options, self.eps, "theta" in states)
        t = ph.t_nodes
        u = ph.controls_at(t)
        out = np.asarray(mp.outputs(ph.x, u, p))
        series = {n: out[i] for i, n in enumerate(mp.output_names)}
        series.update({"t": ph.t_start + t, **{n: ph.x[i] for i, n in enumerate(states)}})
        return series

    def limits_between_points(self, sol: Solution, p: np.ndarray, points: int = LIMIT_CHECK_POINTS,
                              outputs: list[dict[str, np.ndarray]] | None = None) -> list[dict[str, Any]]:
        """Every path limit of every phase checked along the solution's own polynomials, where the NLP
        does not look: at ``points`` equally spaced times of each interval, its start (the control
        polynomial extrapolated) and its end included (:func:`hepsopt.ocp.refine.path_excess`). One
        entry per phase and limit: ``excess`` (the quantity minus its limit at the worst point, in
        ``unit``; negative, the least margin), ``relative`` (that over the limit's largest size in the
        phase: T_max, P_max, the top speed, mu*N_rear at the nodes, the weight for the front axle's
        load) and where (``t_s``, ``s_m``). ``outputs``: the solution's :meth:`phase_outputs`, when the
        caller has them."""
        entries: list[dict[str, Any]] = []
        for k, ph in enumerate(sol.phases):
            mp = self.phases[k]
            if mp.ocp.path is None or not mp.ocp.path_names:
                continue
            excess, t, x = path_excess(mp.ocp, ph, p, points)
            out = outputs[k] if outputs is not None else self.phase_outputs(k, sol, p)  # the limits' sizes
            veh = egress_phases.phase_vehicle(mp.name, p)
            size = {"torque": float(np.max(out["T_max"])), "power": float(np.max(out["P_max"])),
                    "prop_speed": veh.max_speed_rad_s, "wheel_speed": veh.max_speed_rad_s,
                    "traction": max(float(np.max(out.get("F_traction_max", 0.0))), 1.0),
                    "front_load": veh.weight_N, "battery_discharge": 1e3 * veh.battery_discharge_power_kw,
                    "battery_charge": 1e3 * veh.battery_charge_power_kw, "soc_low": 1.0, "soc_high": 1.0,
                    "bus_power": 1e3 * veh.battery_discharge_power_kw}
            if "T_max_prop_motor" in out:  # the propeller motor's (drivetrain = two_motors)
                pm = propeller_motor(veh)
                size.update({"prop_torque": pm.max_torque_nm, "prop_power": pm.peak_power_W,
                             "prop_speed": pm.max_speed_rad_s})
            for r, name in enumerate(mp.ocp.path_names):
                unit, factor = egress_phases.PATH_UNITS[name]
                value = excess[r].ravel() * factor
                i = int(np.argmax(value))
                entries.append({"phase": ph.name, "limit": name, "unit": unit, "excess": float(value[i]),
                                "relative": float(value[i]) / size[name], "t_s": ph.t_start + float(t.ravel()[i]),
                                "s_m": float(x[0].ravel()[i])})
        return entries

    def verify(self, sol: Solution, p: np.ndarray, outputs: list[dict[str, np.ndarray]] | None = None
               ) -> dict[str, Any]:
        """Replay the optimal controls through an adaptive integrator (CVODES, rtol 1e-10, see
        :mod:`hepsopt.ocp.replay`), phase after phase from the replayed end of the previous one, and
        compare the states at every node and the arrival time at the end distance; check the path limits
        between the points (:meth:`limits_between_points`, given the solution's ``outputs`` if there)."""
        scale = np.max([np.abs(ph.x).max(axis=1) for ph in sol.phases], axis=0)
        floor = np.full(scale.size, 0.1)  # 0.1 for the speed, the temperatures and the SOC
        floor[[0, 2]] = 1.0  # 1 m, 1 J
        scale = np.maximum(scale, floor)
        x0 = sol.phases[0].x[:, 0].copy()
        worst = 0.0
        per_phase = []
        _, ends = self._start_end(p)
        t_arrive = float("nan")
        for k, ph in enumerate(sol.phases):
            key = (k, ph.degree)
            if key not in self._replayers:
                self._replayers[key] = IntervalIntegrator(self.phases[k].ocp, ph.degree,
                                                          len(egress_phases.PARAMETER_NAMES))
            sim_x = replay_phase(self._replayers[key], ph, p, x0)
            err = float(np.max(np.abs(sim_x - ph.x) / scale[:, None]))
            per_phase.append({"phase": ph.name, "max_rel_error": err, "end_state_sim": sim_x[:, -1].tolist()})
            worst = max(worst, err)
            if k == len(sol.phases) - 1:
                t_arrive = ph.t_start + hermite_crossing(ph.t_nodes, sim_x[0], sim_x[1], float(ends[k]))
            x0 = sim_x[:, -1]
        t_err = abs(t_arrive - sol.final_time) / sol.final_time if math.isfinite(t_arrive) else float("inf")
        between = self.limits_between_points(sol, p, outputs=outputs)
        return {"max_rel_error": max(worst, t_err), "state_rel_error": worst, "final_time_rel_error": t_err,
                "replayed_final_time_s": t_arrive, "phases": per_phase, "limits_between_points": between,
                "limits_between_points_per_interval": LIMIT_CHECK_POINTS,
                "worst_limit_excess_rel": max((e["relative"] for e in between), default=0.0)}
