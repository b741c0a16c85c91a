"""What an egress solve returns and the helpers around it: the envelope law's run, the result, the pack's
balance, the limits a preset leaves unenforced, the temperatures and SOC along a guess, the NLP's parameter vector
and the wedge's geometric check."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..ocp.multiphase import NLPResult
from ..ocp.refine import (
    RefinementPass,
)
from ..ocp.solution import Solution
from ..physics import battery, slipway, thermal, validity
from ..physics.model_vehicle import effective_vehicle
from ..physics.options import ModelOptions
from ..physics.powertrain import propeller_motor
from ..problems import Problem
from ..simulate import Trajectory
from ..vehicle import Vehicle
from . import phases as egress_phases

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


def _with_winding(guess: Solution | None, solver: Any, vehicle: Vehicle, p: np.ndarray) -> Solution | None:
    """A guess without the temperatures, given them (integrated along it) for a solver (an
    :class:`~hepsopt.egress.solver.EgressSolver`) whose phases carry them (inserted after
    :data:`hepsopt.egress.phases.STATES`, before the SOC)."""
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

