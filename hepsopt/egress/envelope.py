"""The envelope law of an egress solver: its forward simulation (the guess, the bound and the feasibility
check), the diagnosis of a stall or of a pack that cannot power the climb, the geometric check, and the
first guess and meshes built from the run (:class:`EnvelopeMixin`, a part of
:class:`hepsopt.egress.solver.EgressSolver`)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..ocp.follow import StartBook
from ..ocp.multiphase import Mesh, NLPResult
from ..ocp.refine import retried
from ..ocp.solution import PhaseSolution, Solution
from ..physics import slipway_mesh, thermal
from ..physics.model_vehicle import effective_vehicle
from ..physics.powertrain import wheel_force_from_torque
from ..problems import Problem
from ..simulate import ControlLaw, Trajectory, simulate
from ..vehicle import NAMES, Vehicle
from . import phases as egress_phases
from .result import (
    SLIP_JUMP_RAD_S,
    EnvelopeRun,
    SolveResult,
    _check_wedge_fits,
    add_battery_states,
    parameter_vector,
)


class EnvelopeMixin:
    """The envelope law's part of :class:`~hepsopt.egress.solver.EgressSolver`."""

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

    def check_geometry(self, vehicle: Vehicle, problem: Problem | None = None) -> None:
        """Raise an :class:`InputError` when the problem's geometry does not hold at this vehicle: the
        wedge does not fit the slipway, or the egress ends before the hull has left the water."""
        problem = problem or self.problem
        if "transition" in problem.phases and self.options.hull == "mesh":
            slipway_mesh.check(effective_vehicle(vehicle, self.options),
                               math.radians(problem.parameters["slipway_angle_deg"]),
                               slipway_mesh.options_hull(self.options))
        elif "transition" in problem.phases:
            _check_wedge_fits(vehicle, problem, self.options)
        if "land" in problem.phases and "transition" in problem.phases:
            s_em = float(egress_phases.emergence_distance(parameter_vector(vehicle, problem), self.options))
            if problem.parameters["end_distance_m"] <= s_em + 0.05:
                raise InputError(f"end_distance_m = {problem.parameters['end_distance_m']:g} must exceed the point "
                                 f"where the hull leaves the water, s = {s_em:.2f} m (+0.05 m), at this angle and mass")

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

    def _first_solve(self, p: np.ndarray, start: SolveResult | None, run: EnvelopeRun | None,
                     timing: dict[str, float], trajectory: Solution | None = None, book: StartBook | None = None
                     ) -> tuple[NLPResult, EnvelopeRun | None]:
        """Solve on the current NLP from ``trajectory``, ``start``, the ``book``'s neighbour (its NLP on this mesh)
        or the envelope law; if a warm start fails, retry cold from the envelope law. Returns the result and the
        envelope run (if one was simulated); the result is recorded in ``book``."""
        assert self.transcription is not None
        followed = (book.start(self.transcription) if book is not None and start is None and trajectory is None
                    else None)
        if trajectory is not None:
            guess, warm_from = trajectory, None
        elif followed is not None:
            guess, warm_from = None, followed
        else:
            guess, warm_from = self._start_guess(start, p, run)
        res = self.transcription.solve(p, guess, warm_from=warm_from,
                                       primal=start is not None or trajectory is not None)
        if followed is not None:
            book.followed += res.success  # type: ignore[union-attr]
        timing["solve_s"] += res.solve_s
        timing["iterations"] += res.iterations
        if not res.success and (start is not None or followed is not None):
            run = run if run is not None else self.envelope(p)
            if not run.stalled:
                guess, _ = self._start_guess(None, p, run)
                failed = res
                res = self.transcription.solve(p, guess)
                res.attempts = [*failed.attempts,
                                *retried(res.attempts, f"retry cold from the envelope law: {failed.status}")]
                timing["solve_s"] += res.solve_s
                timing["iterations"] += res.iterations
        if book is not None:
            book.record(self.transcription, res)
        return res, run

    def _initial_meshes(self, problem: Problem | None = None) -> list[Mesh]:
        """A problem's first meshes (default this solver's): uniform, ``[mesh] intervals`` per phase of ``degree``."""
        problem = problem or self.problem
        degree = int(problem.mesh["degree"])
        counts = [int(n) for n in problem.mesh["intervals"]]
        if self.split is not None:  # a split phase's intervals shared among its parts, two at least each
            k, cuts = self.split
            counts = [*counts[:k], *[max(2, round(counts[k] / (cuts + 1)))] * (cuts + 1), *counts[k + 1:]]
        return [Mesh.uniform(n, degree) for n in counts]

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

