"""Optimal egress: a problem and a vehicle -> a multiphase OCP, solved, verified and diagnosed.

:class:`EgressSolver` builds the parametric NLP once (``build_s``) and re-solves it at any vehicle or
problem parameter values, warm-started from a previous solution; it owns the three pieces around the
NLP: the initial guess (a forward simulation of the full-envelope control law), the verification
(the optimal controls replayed through the adaptive simulator) and the diagnosis of a problem
without a solution.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import interrupt
from ..errors import InfeasibleError, SolverError
from ..ocp import linear_solver
from ..ocp.follow import StartBook
from ..ocp.multiphase import Mesh, NLPResult, Transcription
from ..ocp.refine import (
    RefinementPass,
    TranscriptionCache,
    after_retry,
    solve_refined,
)
from ..ocp.replay import IntervalIntegrator
from ..ocp.solution import Solution
from ..physics import slipway_mesh, thermal, validity
from ..physics.model_vehicle import effective_vehicle
from ..physics.options import ModelOptions
from ..physics.powertrain import propeller_motor
from ..problems import Problem
from ..vehicle import Vehicle
from . import phases as egress_phases
from .envelope import EnvelopeMixin
from .formulation import FormulationMixin
from .result import (
    INFEASIBLE_STATUSES,
    EnvelopeRun,
    SolveResult,
    _with_winding,
    add_winding,
    limits_exceeded,
    pack_balance,
    parameter_vector,
)
from .split import SplitMixin
from .verify import VerifyMixin


class EgressSolver(FormulationMixin, EnvelopeMixin, VerifyMixin, SplitMixin):
    """A problem's NLP, built once and re-solved at many parameter values."""

    def __init__(self, problem: Problem, options: ModelOptions | None = None, time_limit_s: float | None = None,
                 thermal_bound: bool = False, split: tuple[int, int] | None = None):
        """``time_limit_s``: IPOPT's wall-clock limit for each NLP solve (None: no limit). ``thermal_bound``:
        the phases carry the winding temperature as a state, bounded by 1 (with ``motor_thermal =
        winding``, a solve whose horizon is long enough for the limit to bind is handed to such a solver,
        see :meth:`solve`). ``split`` = (k, m): the problem's phase k is m + 1 phases, their boundaries free
        (``slip_switch = free``: the twin a solve hands a point to whose envelope law's slip jumps m times there)."""
        self.problem = problem
        self.split = split
        #: where the envelope law's slip jumps at the point being solved (the split twin's first guess of the cuts)
        self.split_s: list[float] = []
        names = list(problem.phases)
        if split is not None:
            names = [*names[:split[0]], *[names[split[0]]] * (split[1] + 1), *names[split[0] + 1:]]
        self.phase_names = tuple(names)
        self.time_limit_s = time_limit_s
        self.options = options if options is not None else problem.options()
        if self.options.hull == "mesh" and not self.options.hull_vehicle:  # until a solve names its vehicle
            self.options = slipway_mesh.bind(self.options, effective_vehicle(problem.vehicle(), self.options))
        self.eps = float(problem.solver["smoothing"])
        self.thermal_bound = thermal_bound
        self.phases = [egress_phases.egress_phase(name, self.options, self.eps, thermal_bound)
                       for name in self.phase_names]
        self.states = self.phases[0].states
        self._bounded: EgressSolver | None = None
        self._splitters: dict[tuple[int, int], EgressSolver] = {}
        self.transcription: Transcription | None = None
        self._last: SolveResult | None = None
        self._scales: list[tuple[float, np.ndarray]] = []
        self._objective_scale = 1.0
        self._cache: TranscriptionCache | None = None
        self._replayers: dict[tuple[int, int], IntervalIntegrator] = {}

    def _bind_hull(self, vehicle: Vehicle) -> None:
        """With ``hull = mesh``, the models balance the pitch-up for the vehicle solved
        (:func:`hepsopt.physics.slipway_mesh.bind`): another mass or CG than the last builds the NLP anew."""
        if self.options.hull != "mesh":
            return
        bound = slipway_mesh.bind(self.options, effective_vehicle(vehicle, self.options))
        if bound is not self.options:
            EgressSolver.__init__(self, self.problem, bound, self.time_limit_s, self.thermal_bound, self.split)

    # --- solve --------------------------------------------------------------------------------------
    def solve(self, vehicle: Vehicle, problem: Problem | None = None, warm: bool = False, verify: bool = True,
              refine: bool = True, start: SolveResult | None = None, envelope: bool | None = None,
              guess: Solution | None = None,
              on_outputs: Callable[[list[dict[str, np.ndarray]]], None] | None = None,
              follow: SolveResult | None = None) -> SolveResult:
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
        verification (``solve`` starts drawing its figures there). ``follow``: a neighbouring point's result (of
        this solver) to follow: this point is solved as a cold solve is, from its own envelope law and through its
        own refinement, but each NLP starts from ``follow``'s NLP on the same mesh where it ran one
        (:class:`hepsopt.ocp.follow.StartBook`; a sweep's ``--warm-start``). The twins of the winding limit and of a
        free slip switch solve cold.
        """
        with interrupt.guard():
            return self._solve(vehicle, problem, warm, verify, refine, start, envelope, guess, on_outputs,
                               follow=follow)

    def _solve(self, vehicle: Vehicle, problem: Problem | None, warm: bool, verify: bool, refine: bool,
               start: SolveResult | None, envelope: bool | None, guess: Solution | None = None,
               on_outputs: Callable[[list[dict[str, np.ndarray]]], None] | None = None, *,
               follow: SolveResult | None = None) -> SolveResult:
        problem = problem or self.problem
        book = StartBook(follow.extras.get("start_book") if follow is not None else None)
        p = parameter_vector(vehicle, problem)
        timing = {"build_s": 0.0, "solve_s": 0.0, "guess_s": 0.0, "verify_s": 0.0, "refine_s": 0.0,
                  "iterations": 0}
        t_start = time.perf_counter()
        self._bind_hull(vehicle)
        self.check_geometry(vehicle, problem)
        if self.split is None and self.options.slip_switch == "free" and self.options.drivetrain == "single_motor":
            start, warm = None, False  # the free switch is found from this point's own envelope law (SplitMixin)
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
        if self.options.motor_thermal == "winding" and not self.thermal_bound and self.split is None:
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
        if (run is not None and guess is None and start is None and self.split is None
                and self.options.slip_switch == "free" and self.options.drivetrain == "single_motor"):
            jumps = self.slip_jumps(run, p)
            if jumps and len({k for k, _ in jumps}) == 1:  # the switches as free phase boundaries (SplitMixin)
                return self._split_solve(vehicle, problem, p, verify, refine, on_outputs, jumps[0][0],
                                         [s for _, s in jumps], timing, t_start)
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
        r_final, r_homotopy = self.regularization_weights(problem)
        self.transcription = self.transcription.with_regularization(r_homotopy)
        res, run = self._first_solve(p, start, run, timing, guess, book)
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
        t1 = time.perf_counter()
        if refine:
            assert self.transcription is not None
            final_tr, res, passes = self._refined(self.transcription, res, p, problem, book=book)
        if r_homotopy != r_final:  # the homotopy's last step: the problem's own regularisation on the final mesh
            assert final_tr is not None
            final_tr, res, passes = self._lower_regularization(final_tr, res, p, problem, passes, r_final, refine,
                                                               book)
        if passes:
            later = passes[1:]
            timing["build_s"] += sum(ps.build_s for ps in later)
            timing["solve_s"] += sum(ps.solve_s for ps in later)
            timing["iterations"] += sum(ps.iterations for ps in later)
            timing["refine_s"] = time.perf_counter() - t1 - sum(ps.build_s + ps.solve_s for ps in later)
            col_err = passes[-1].max_error
        result = self._finish(vehicle, problem, p, res, res.solution, run, passes, timing, col_err, final_tr, base,
                              verify, on_outputs, t_start, {"start_book": book})
        book.neighbour = None  # its starts are taken: a sweep's chain of books would otherwise keep every point alive
        return result

    def _finish(self, vehicle: Vehicle, problem: Problem, p: np.ndarray, res: NLPResult, sol: Solution,
                run: EnvelopeRun | None, passes: list[RefinementPass], timing: dict[str, Any], col_err: float,
                final_tr: Transcription | None, base: NLPResult,
                verify: bool, on_outputs: Callable[[list[dict[str, np.ndarray]]], None] | None, t_start: float,
                extras: dict[str, Any] | None = None) -> SolveResult:
        """The solved NLP ``res`` (its solution ``sol`` on this solver's phases) checked against the time bound,
        its outputs, verified, recorded: the :class:`SolveResult`."""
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
        result.limits_exceeded = limits_exceeded(outputs, self.phase_names, self.options)
        result.battery = pack_balance(sol, self.states, p)
        result.solver = linear_solver.record([ps.attempts for ps in passes] if passes else [res.attempts])
        result.extras.update({"envelope": run, "transcription": final_tr, "base_nlp": base,
                              "base_transcription": self.transcription, "solver": self, **(extras or {})})
        self._last = result
        return result

    def _lower_regularization(self, tr: Transcription, res: NLPResult, p: np.ndarray, problem: Problem,
                              passes: list[RefinementPass], weight: float, refine: bool, book: StartBook | None = None
                              ) -> tuple[Transcription, NLPResult, list[RefinementPass]]:
        """The homotopy's last step: the solution ``res`` of ``tr`` (solved at the homotopy's regularisation) solved
        again at the problem's own ``weight``, from its variables and multipliers (IPOPT's warm start; a failed
        warm start once more from its variables alone), then refined further if the lower weight asks for it.
        Returns the final transcription, its result and every pass (the earlier ``passes`` first; without
        ``refine`` the first solve counts as pass 0)."""
        low = tr.with_regularization(weight)
        out = low.solve(p, None, warm_from=res)
        if not out.success:
            out = after_retry(out, low.solve(p, res.solution, primal=True),
                              f"retry from the primal point: {out.status}")
        if not out.success:
            raise SolverError(f"IPOPT did not converge when the regularisation was lowered to {weight:g}: {out.status}")
        if book is not None:
            book.record(low, out)
        if not passes:  # no refinement: the first solve is pass 0
            passes = [RefinementPass(0, [m.intervals for m in tr.meshes], float("nan"), [], res.iterations,
                                     res.status, 0.0, res.solve_s, regularization=tr.regularization)]
        final_tr, out, more = self._refined(low, out, p, problem, refine, book)
        for k, ps in enumerate(more):
            ps.index = len(passes) + k
        return final_tr, out, [*passes, *more]

    def _refined(self, tr: Transcription, res: NLPResult, p: np.ndarray, problem: Problem, refine: bool = True,
                 book: StartBook | None = None) -> tuple[Transcription, NLPResult, list[RefinementPass]]:
        """``res`` (solved on ``tr``) refined by the problem's ``[mesh]`` (:func:`solve_refined`; without ``refine``
        only its collocation error measured, as one pass): the final transcription, its result and the passes.
        Raises :class:`SolverError` if a pass fails."""
        mesh_cfg = problem.mesh
        final_tr, res, passes, _ = solve_refined(
            tr.ocp, tr.meshes, p, None, tol=float(mesh_cfg["tolerance"]),
            max_passes=int(mesh_cfg["max_passes"]) if refine else 0, max_intervals=int(mesh_cfg["max_intervals"]),
            ipopt_options=self._ipopt(), transcription=tr, result=res, cache=self._cache,
            corner_resolution=float(mesh_cfg["corner_resolution"]) if refine else 0.0,
            limit_tolerance=float(mesh_cfg["limit_tolerance"]) if refine else 0.0, book=book)
        if not res.success:
            raise SolverError(f"IPOPT did not converge on the refined mesh: {res.status}")
        return final_tr, res, passes

    def _set_scales(self, scales: list[tuple[float, np.ndarray]], objective: float) -> None:
        """The phases' (duration, state magnitudes) and the objective's magnitude (a time, or an energy
        floored at 1 J) a solve starts from, applied to the kept NLP (its scales are NLP parameters)."""
        self._scales = scales
        self._objective_scale = objective if self.problem.objective == "time" else max(objective, 1.0)
        if self.transcription is not None:
            self.transcription = self.transcription.with_scales(
                [egress_phases.phase_scales(t, mag) for t, mag in self._scales], self._objective_scale)

    def _build(self, meshes: list[Mesh]) -> float:
        """Build the NLP on ``meshes``; returns the seconds it took."""
        t0 = time.perf_counter()
        self.transcription = Transcription(self._ocp(), meshes, self._ipopt())
        return time.perf_counter() - t0
