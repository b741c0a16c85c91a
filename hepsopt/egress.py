"""Optimal egress: a problem and a vehicle -> a multiphase OCP, solved, verified and diagnosed.

:class:`EgressSolver` builds the parametric NLP once (``build_s``) and re-solves it at any vehicle or
problem parameter values, warm-started from a previous solution; it owns the three pieces around the
NLP: the initial guess (a forward simulation of the full-envelope control law), the verification
(the optimal controls replayed through the adaptive simulator) and the diagnosis of a problem
without a solution.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from . import mission
from .errors import InfeasibleError, InputError, SolverError
from .ocp.multiphase import Guess, Mesh, MultiphaseOCP, NLPResult, Transcription
from .ocp.refine import RefinementPass, solve_refined
from .ocp.solution import Solution
from .physics.options import ModelOptions
from .physics.powertrain import wheel_force_from_torque
from .problems import Problem
from .simulate import Trajectory, simulate
from .vehicle import NAMES, Vehicle

INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility")


@dataclass
class EnvelopeRun:
    """Forward simulation of the full-envelope law through the phases (the paper's policy, traction-limited)."""

    trajectories: list[Trajectory]
    final_time_s: float
    stalled: bool
    diagnosis: str = ""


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


def parameter_vector(vehicle: Vehicle, problem: Problem) -> np.ndarray:
    """The NLP parameter vector: vehicle fields then :data:`hepsopt.mission.PROBLEM_NAMES` (SI)."""
    si = problem.si()
    return np.array([*vehicle.to_vector(), *[si[n] for n in mission.PROBLEM_NAMES]])


class EgressSolver:
    """A problem's NLP, built once and re-solved at many parameter values."""

    def __init__(self, problem: Problem, options: ModelOptions | None = None):
        self.problem = problem
        self.options = options if options is not None else problem.options()
        self.eps = float(problem.solver["smoothing"])
        self.phases = [mission.mission_phase(name, self.options, self.eps) for name in problem.phases]
        self.transcription: Transcription | None = None
        self._last: SolveResult | None = None

    # --- the OCP ----------------------------------------------------------------------------------
    def _start_end(self, p: Any) -> tuple[Any, list[Any]]:
        names = self.problem.phases
        _, _, prob = mission.split_parameters(p)
        start = -prob["start_distance_m"] if names[0] == "water" else 0.0 * prob["end_distance_m"]
        ends = []
        for k, name in enumerate(names):
            last = k == len(names) - 1
            if name == "water":
                ends.append(0.0 * prob["end_distance_m"])
            elif name == "transition" and not last:
                ends.append(mission.emergence_distance(p, self.options))
            else:
                ends.append(prob["end_distance_m"])
        return start, ends

    def _ocp(self, scales: list[tuple[float, np.ndarray]], objective_scale: float) -> MultiphaseOCP:
        n = len(self.phases)
        nx = len(mission.STATES)
        x0 = ca.SX.sym("x0", nx * n)
        xf = ca.SX.sym("xf", nx * n)
        durations = ca.SX.sym("T", n)
        p = ca.SX.sym("p", len(mission.PARAMETER_NAMES))
        _, _, prob = mission.split_parameters(p)
        start, ends = self._start_end(p)
        e = [x0[0] - start, x0[1] - prob["start_speed_m_s"], x0[2]]
        e += [(xf[nx * k] - ends[k]) for k in range(n)]
        lb, ub = [0.0] * len(e), [0.0] * len(e)
        names = ["s0", "v0", "E0", *[f"s_end.{ph}" for ph in self.problem.phases]]
        if self.problem.objective == "energy":
            e.append(ca.sum1(durations) - prob["max_time_s"])
            lb.append(-np.inf)
            ub.append(0.0)
            names.append("arrival_time")
            objective = xf[nx * (n - 1) + 2]
        else:
            objective = ca.sum1(durations)
        phases = [mission.with_scales(mp.ocp, t, sc) for mp, (t, sc) in zip(self.phases, scales, strict=True)]
        return MultiphaseOCP(
            phases=phases, n_params=len(mission.PARAMETER_NAMES),
            objective=ca.Function("objective", [x0, xf, durations, p], [objective]),
            boundary=ca.Function("boundary", [x0, xf, durations, p], [ca.vertcat(*e)]),
            boundary_lb=np.array(lb), boundary_ub=np.array(ub), boundary_names=tuple(names),
            objective_scale=objective_scale, control_regularization=float(self.problem.solver["regularization"]))

    def _ipopt(self) -> dict[str, Any]:
        return {"max_iter": int(self.problem.solver["max_iter"]), "tol": float(self.problem.solver["tol"])}

    # --- the envelope law: guess, bound and feasibility check --------------------------------------
    def envelope(self, p: np.ndarray) -> EnvelopeRun:
        """Simulate the full-envelope law phase by phase; a stall names the binding limit."""
        start, ends = self._start_end(p)
        s0, v0, e0 = float(start), float(p[len(NAMES) + mission.PROBLEM_NAMES.index("start_speed_m_s")]), 0.0
        trajs: list[Trajectory] = []
        t_total = 0.0
        for mp, s_end in zip(self.phases, ends, strict=True):
            pol, to_sim = mp.policy, mp.to_simulator

            def control(t: float, x: np.ndarray, pol: ca.Function = pol, to_sim: ca.Function = to_sim) -> np.ndarray:
                u = pol(x[:3], p)
                return np.asarray(to_sim(x[:3], u, p)).ravel()
            v_start = max(v0, 1e-6) if mp.name == "water" else max(v0, 0.02)
            traj = simulate(mp.name, mission.phase_vehicle(mp.name, p), self.options,
                            angle_rad=float(p[len(NAMES)]), s0=s0, v0=v_start, t_end=600.0,
                            s_end=float(s_end), control=control, n_out=200, eps=self.eps, rtol=1e-8, atol=1e-9)
            traj.states["E_batt"] = traj.states["E_batt"] + e0
            traj.t = traj.t + t_total
            trajs.append(traj)
            if traj.status != "distance":
                return EnvelopeRun(trajs, math.inf, True, self._stall_diagnosis(mp, traj, p))
            t_total = float(traj.t[-1])
            s0, v0, e0 = float(s_end), float(traj.v[-1]), float(traj.states["E_batt"][-1])
        return EnvelopeRun(trajs, t_total, False)

    def _stall_diagnosis(self, mp: mission.MissionPhase, traj: Trajectory, p: np.ndarray) -> str:
        s_stall = float(traj.s[-1])
        x = np.array([s_stall, 1e-3, 0.0])
        u = np.asarray(mp.policy(x, p)).ravel()
        y = dict(zip(mp.output_names, np.asarray(mp.outputs(x, u, p)).ravel(), strict=True))
        resist = y.get("F_i", 0.0) + y.get("F_f", 0.0) + y.get("R", 0.0)
        veh = Vehicle.from_vector(p[:len(NAMES)])
        torque_cap = wheel_force_from_torque(veh.max_torque_nm, veh.wheel_gear_ratio, veh.wheel_radius_m,
                                             veh.driveline_efficiency)
        adhesion = y.get("F_traction_max", math.inf) if self.options.traction_limit == "on" else math.inf
        thrust = y.get("thrust", 0.0)
        if adhesion < torque_cap:
            limit = (f"tyre adhesion: mu*N_rear = {adhesion:.0f} N (mu = {veh.friction:g}) is below the motor's "
                     f"torque-limited wheel force {torque_cap:.0f} N")
        else:
            limit = (f"motor torque: the wheel force is capped at {torque_cap:.0f} N "
                     f"(T_max = {veh.max_torque_nm:.1f} N*m)")
        return (f"the vehicle stalls in the {mp.name} phase at s = {s_stall:.2f} m: grade + rolling + drag "
                f"{resist:.0f} N against {min(adhesion, torque_cap):.0f} N at the wheels + {thrust:.0f} N thrust; "
                f"binding limit: {limit}")

    def _guess(self, run: EnvelopeRun, meshes: list[Mesh], p: np.ndarray) -> Guess:
        states, controls, durations = [], [], []
        for mp, mesh, traj in zip(self.phases, meshes, run.trajectories, strict=True):
            t = traj.t - traj.t[0]
            duration = max(float(t[-1]), 1e-2)
            tau = mesh.state_nodes() * duration
            x = np.vstack([np.interp(tau, t, traj.states[n]) for n in mission.STATES])
            u = np.column_stack([np.asarray(mp.policy(x[:, i], p)).ravel() for i in range(1, tau.size)])
            states.append(x)
            controls.append(u)
            durations.append(duration)
        return Guess(states, controls, np.array(durations))

    # --- solve --------------------------------------------------------------------------------------
    def solve(self, vehicle: Vehicle, problem: Problem | None = None, warm: bool = True,
              verify: bool = True, refine: bool = True) -> SolveResult:
        """Solve at a vehicle and problem parameter values (the NLP is built on the first call).

        ``warm``: start from the last solution of this solver when there is one. Raises
        :class:`InfeasibleError` (with the binding limit) or :class:`SolverError`.
        """
        problem = problem or self.problem
        p = parameter_vector(vehicle, problem)
        timing = {"build_s": 0.0, "solve_s": 0.0, "guess_s": 0.0, "verify_s": 0.0}
        t0 = time.perf_counter()
        if "land" in problem.phases and "transition" in problem.phases:
            s_em = float(mission.emergence_distance(p, self.options))
            if problem.parameters["end_distance_m"] <= s_em + 0.05:
                raise InputError(f"end_distance_m = {problem.parameters['end_distance_m']:g} must exceed the point "
                                 f"where the hull leaves the water, s = {s_em:.2f} m (+0.05 m), at this angle and mass")
        run = self.envelope(p)
        timing["guess_s"] = time.perf_counter() - t0
        if run.stalled:
            raise InfeasibleError(f"infeasible: {run.diagnosis}")
        mesh_cfg = problem.mesh
        meshes = [Mesh.uniform(int(n), int(mesh_cfg["degree"])) for n in mesh_cfg["intervals"]]
        warm_start = warm and self._last is not None and self._last.solution is not None
        guess: Guess | Solution = self._last.solution if warm_start else self._guess(run, meshes, p)  # type: ignore
        if self.transcription is None:
            scales = []
            for traj in run.trajectories:
                mag = np.array([np.abs(traj.states[n]).max() for n in mission.STATES])
                scales.append((float(traj.t[-1] - traj.t[0]), mag))
            obj_scale = run.final_time_s if problem.objective == "time" else max(
                float(run.trajectories[-1].states["E_batt"][-1]), 1.0)
            ocp = self._ocp(scales, obj_scale)
            self.transcription = Transcription(ocp, meshes, self._ipopt())
            timing["build_s"] = self.transcription.build_s
        tr = self.transcription

        def dynamics_for(k: int):  # noqa: ANN202
            f = tr.ocp.phases[k].dynamics
            return lambda x, u: np.asarray(f(x, u, p)).ravel()
        t1 = time.perf_counter()
        if refine:
            tr2, res, passes, errs = solve_refined(
                tr.ocp, tr.meshes, p, guess, dynamics_for, tol=float(mesh_cfg["tolerance"]),
                max_passes=int(mesh_cfg["max_passes"]), max_intervals=int(mesh_cfg["max_intervals"]),
                ipopt_options=self._ipopt(), transcription=tr)
            refine_builds = sum(ps.build_s for ps in passes[1:])
            timing["build_s"] += refine_builds
            self.transcription = tr2
            col_err = passes[-1].max_error
        else:
            res = tr.solve(p, guess)
            passes, col_err, refine_builds = [], float("nan"), 0.0
        timing["solve_s"] = sum(ps.solve_s for ps in passes) if passes else res.solve_s
        # the collocation-error estimates (integrations) of the refinement passes
        timing["refine_s"] = time.perf_counter() - t1 - timing["solve_s"] - refine_builds
        if not res.success:
            if res.status in INFEASIBLE_STATUSES:
                raise InfeasibleError(f"infeasible: IPOPT {res.status} although the envelope law gets up in "
                                      f"{run.final_time_s:.2f} s; check the arrival-time bound and the end conditions")
            raise SolverError(f"IPOPT did not converge: {res.status} after {res.iterations} iterations")
        sol = res.solution
        outputs = [self.phase_outputs(k, sol, p) for k in range(len(self.phases))]
        verification: dict[str, Any] = {}
        if verify:
            t2 = time.perf_counter()
            verification = self.verify(sol, p)
            timing["verify_s"] = time.perf_counter() - t2
        energy = float(sol.phases[-1].x[2, -1])
        result = SolveResult(status="optimal", objective=res.objective, final_time_s=sol.final_time, energy_J=energy,
                             solution=sol, outputs=outputs, verification=verification, passes=passes,
                             timing=timing, iterations=sum(ps.iterations for ps in passes) or res.iterations,
                             ipopt_status=res.status, envelope_time_s=run.final_time_s, parameters=p, nlp=res,
                             collocation_error=col_err)
        result.extras["envelope"] = run
        self._last = result
        return result

    def phase_outputs(self, k: int, sol: Solution, p: np.ndarray) -> dict[str, np.ndarray]:
        """Every named output of phase ``k`` at its state nodes (controls extrapolated to the first node)."""
        mp, ph = self.phases[k], sol.phases[k]
        t = ph.t_nodes
        u = ph.controls_at(t)
        out = np.asarray(mp.outputs.map(t.size)(ph.x, u, np.tile(p[:, None], t.size)))
        series = {n: out[i] for i, n in enumerate(mp.output_names)}
        series.update({"t": ph.t_start + t, **{n: ph.x[i] for i, n in enumerate(mission.STATES)}})
        return series

    def verify(self, sol: Solution, p: np.ndarray) -> dict[str, Any]:
        """Replay the optimal controls through the adaptive simulator (DOP853, rtol 1e-10), phase after phase
        from the replayed end of the previous one, and compare the states and the arrival time."""
        scale = np.max([np.abs(ph.x).max(axis=1) for ph in sol.phases], axis=0)
        scale = np.maximum(scale, np.array([1.0, 0.1, 1.0]))
        x0 = sol.phases[0].x[:, 0].copy()
        worst = 0.0
        per_phase = []
        _, ends = self._start_end(p)
        t_arrive = float("nan")
        for k, (mp, ph) in enumerate(zip(self.phases, sol.phases, strict=True)):
            last = k == len(sol.phases) - 1
            to_sim = mp.to_simulator

            def control(t: float, x: np.ndarray, ph: Any = ph, to_sim: ca.Function = to_sim) -> np.ndarray:
                u = ph.controls_at(np.array([t]))[:, 0]
                return np.asarray(to_sim(x[:3], u, p)).ravel()
            traj = simulate(mp.name, mission.phase_vehicle(mp.name, p), self.options, angle_rad=float(p[len(NAMES)]),
                            s0=float(x0[0]), v0=float(x0[1]), t_end=ph.duration * (1.5 if last else 1.0),
                            s_end=float(ends[k]) if last else None, control=control, n_out=400, eps=self.eps,
                            rtol=1e-10, atol=1e-11, stall_speed=-1.0)
            traj.states["E_batt"] = traj.states["E_batt"] + x0[2]
            t_nodes = ph.t_nodes
            inside = t_nodes <= traj.t[-1]
            sim_x = np.vstack([np.interp(t_nodes[inside], traj.t, traj.states[n]) for n in mission.STATES])
            err = float(np.max(np.abs(sim_x - ph.x[:, inside]) / scale[:, None]))
            per_phase.append({"phase": mp.name, "max_rel_error": err,
                              "end_state_sim": [float(traj.states[n][-1]) for n in mission.STATES]})
            worst = max(worst, err)
            if last:
                t_arrive = ph.t_start + float(traj.t[-1]) if traj.status == "distance" else float("nan")
            x0 = np.array([float(np.interp(ph.duration, traj.t, traj.states[n])) for n in mission.STATES])
        t_err = abs(t_arrive - sol.final_time) / sol.final_time if math.isfinite(t_arrive) else float("inf")
        return {"max_rel_error": max(worst, t_err), "state_rel_error": worst, "final_time_rel_error": t_err,
                "replayed_final_time_s": t_arrive, "phases": per_phase}
