"""Sizing by co-design: the lightest motor, gearing and propeller that meet every requirement.

The design ``z`` (vehicle fields in their file units, plus ``low_gear_ratio`` with a two-speed
reduction) is shared by every requirement of a :class:`~hepsopt.sizing.spec.SizingSpec` in one NLP
(:class:`hepsopt.ocp.codesign.CoDesignNLP`): each transient requirement is an egress OCP whose
parameter vector follows the design (:meth:`Sizer.parameter_function`), the steady-state ones are
algebraic rows of the design (:meth:`Sizer.steady_rows`), built from the same physics functions the
simulator integrates. The motor's mass follows its torque and continuous rating
(:meth:`Sizer.motor_mass`) and the difference to the packaged motor enters every scenario's mass,
draft and buoyancy.

Nothing the NLP says is taken on trust (:meth:`Sizer.verify`): the design is written as a vehicle,
every transient requirement is re-solved by the ordinary :class:`~hepsopt.egress.EgressSolver` and
verified by simulation, every steady one is evaluated by simulation, and a coarse grid over two
design variables looks for a better feasible design (:meth:`Sizer.grid_check`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from ..egress import INFEASIBLE_STATUSES, EgressSolver, SolveResult
from ..errors import InfeasibleError, SolverError
from ..ocp import linear_solver
from ..ocp.codesign import CoDesignNLP, CoDesignResult, DesignVariables
from ..physics.powertrain import PROPELLER_MOTOR_FIELDS
from ..vehicle import FIELDS, load_vehicle
from .checks import ChecksMixin
from .design import DesignMap
from .nlp import CoDesignMixin
from .result import (
    SizingResult,
)
from .spec import LOW_GEAR, Requirement, SizingSpec


class Sizer(DesignMap, CoDesignMixin, ChecksMixin):
    """A sizing problem: the design map, the mass model, the requirement rows, the NLP and its checks."""

    def __init__(self, spec: SizingSpec, model: str | None = None):
        self.spec = spec
        self.model = model or spec.model
        from ..physics.options import model_options

        self.options = model_options(self.model)
        if spec.drivetrain:
            self.options = self.options.replace(drivetrain=spec.drivetrain)
        self.two_motors = self.options.drivetrain == "two_motors"
        if not self.two_motors:  # the propeller motor's fields mean nothing to one motor: not design variables
            spec = dataclasses.replace(spec, design=tuple(b for b in spec.design
                                                          if b.name not in PROPELLER_MOTOR_FIELDS))
            self.spec = spec
        self.base = load_vehicle(spec.vehicle_path, spec.vehicle_overrides or None)
        self.names = spec.design_names
        lower = np.array([b.lower for b in spec.design])
        upper = np.array([b.upper for b in spec.design])
        scale = np.array([b.scale if math.isfinite(b.scale) else max(abs(b.lower), abs(b.upper)) for b in spec.design])
        self.design = DesignVariables(self.names, lower, upper, np.maximum(scale, 1e-6))
        self.start = np.array([b.start for b in spec.design])
        self.eps = 1e-3
        self._solvers: dict[str, EgressSolver] = {}
        self.warm_start = False
        self.resolved: dict[str, SolveResult] = {}
        #: the grid check's transient solves: (NLPs started from the followed solve's, NLPs run) each
        self.solve_log: list[tuple[int, int]] = []
        self.base_motor_mass_kg = float(self.motor_mass(self.start * 0.0, at_base=True))

    # --- the whole sizing ---------------------------------------------------------------------------
    def run(self, pareto: int = 0, grid: bool = True, progress: Any = None, warm_start: bool = False
            ) -> SizingResult:
        """Size, verify, check on a grid and (``pareto`` > 1) trace the front; see the module docstring.
        ``warm_start`` (``size --warm-start``): the front's points from the second on start from their
        neighbour's multipliers too, and the grid's solves follow the last solve of the same requirement
        (fewer IPOPT iterations; on a non-convex NLP some answers may be other local optima: docs/sizing.md)."""
        self._rounds: list[list[dict[str, Any]]] = []
        self.warm_start = warm_start
        result = self._run(pareto, grid, progress)
        result.solver = linear_solver.record(self._rounds)
        result.warm_start = warm_start
        return result

    def _run(self, pareto: int, grid: bool, progress: Any) -> SizingResult:
        say = progress or (lambda _msg: None)
        timing: dict[str, float] = {}
        t0 = time.perf_counter()
        transient = [r for r in self.spec.requirements if r.kind == "transient"]
        try:
            z0, results = self._guess(transient)
        except InfeasibleError as exc:
            timing["total_s"] = time.perf_counter() - t0
            return SizingResult(status="infeasible", objective=float("nan"), objective_name=self.spec.objective,
                                design={}, requirements=[], verification={}, timing=timing, iterations=0,
                                diagnosis=str(exc))
        timing["guess_s"] = time.perf_counter() - t0
        say(f"start design solved ({len(transient)} transient requirements) in {timing['guess_s']:.1f} s")
        unmet = self.unreachable_steady(say) or self.unreachable(transient, results, z0, say)
        if unmet:
            timing["total_s"] = time.perf_counter() - t0
            return SizingResult(status="infeasible", objective=float("nan"), objective_name=self.spec.objective,
                                design={}, requirements=[], verification={}, timing=timing, iterations=0,
                                diagnosis=unmet)
        build_s = solve_s = resolve_s = 0.0
        iterations = 0
        res: CoDesignResult | None = None
        nlp = owners = None
        for round_no in range(3):
            t1 = time.perf_counter()
            nlp, owners = self.build(transient, results)
            build_s += time.perf_counter() - t1
            res = self.solve_design(nlp, transient, z0, results)
            self._rounds.append(res.attempts)
            solve_s += res.solve_s
            iterations += res.iterations
            say(f"co-design round {round_no + 1}: {res.status} after {res.iterations} iterations, objective "
                f"{res.objective:.6g}")
            if not res.success:
                break
            z0 = res.design
            t_re = time.perf_counter()
            try:
                new = [self.resolve(r, z0, sol) for r, sol in zip(transient, res.solutions, strict=True)]
            except (InfeasibleError, SolverError) as exc:
                timing["total_s"] = time.perf_counter() - t0
                design = ", ".join(f"{n} = {v:.5g}" for n, v in zip(self.names, z0, strict=True))
                return SizingResult(status="failed", objective=res.objective, objective_name=self.spec.objective,
                                    design=dict(zip(self.names, map(float, z0), strict=True)), requirements=[],
                                    verification={"resolve_error": str(exc)}, timing=timing, iterations=iterations,
                                    diagnosis=f"the co-design optimum ({design}) fails the independent re-solve: "
                                              f"{exc}", codesign=res)
            resolve_s += time.perf_counter() - t_re
            # done when every transient requirement is re-solved to its co-design value, or is slack (its
            # trajectory then does not shape the design)
            close = all(abs(n.final_time_s - m) <= 1e-4 * max(m, 1.0) or n.final_time_s < 0.999 * self.limit(r)
                        for n, m, r in zip(new, res.metrics, transient, strict=True))
            same_mesh = all(n.extras["transcription"].meshes[0].intervals == r.extras["transcription"].meshes[0]
                            .intervals for n, r in zip(new, results, strict=True))
            results = new
            if close or (same_mesh and round_no > 0):
                break
        timing["build_s"], timing["solve_s"], timing["resolve_s"] = build_s, solve_s, resolve_s
        assert res is not None and nlp is not None and owners is not None
        if not res.success:
            infeasible = res.status in INFEASIBLE_STATUSES
            diagnosis = self.diagnose(transient, results, z0) if infeasible else (
                f"the co-design NLP did not converge: IPOPT {res.status} after {res.iterations} iterations")
            timing["total_s"] = time.perf_counter() - t0
            return SizingResult(status="infeasible" if infeasible else "failed", objective=float("nan"),
                                objective_name=self.spec.objective,
                                design={}, requirements=[], verification={}, timing=timing, iterations=iterations,
                                diagnosis=diagnosis, codesign=res)
        z = res.design
        t2 = time.perf_counter()
        reqs, verification = self.verify(z, transient, results, res, owners)
        timing["verify_s"] = time.perf_counter() - t2
        out = SizingResult(status="optimal", objective=res.objective, objective_name=self.spec.objective,
                           design=dict(zip(self.names, map(float, z), strict=True)), requirements=reqs,
                           verification=verification, timing=timing, iterations=iterations,
                           vehicle=self.vehicle(z), resolves=dict(zip([r.name for r in transient], results,
                                                                      strict=True)),
                           motor_mass_kg=float(self.motor_mass(z)), packaged_motor_mass_kg=self.base_motor_mass_kg,
                           codesign=res, drivetrain=self.options.drivetrain,
                           drivetrain_mass_kg=float(self.drivetrain_mass(z)), motors=self.machines(z))
        #: the last ordinary solve of each transient requirement (the grid check's follow it with warm_start)
        self.resolved = {r.name: s for r, s in zip(transient, results, strict=True)}
        if grid:
            t3 = time.perf_counter()
            out.grid = self.grid_check(z, res.objective, transient, [r.solution for r in results])
            timing["grid_s"] = time.perf_counter() - t3
            say(f"grid check: {out.grid['evaluated']} designs evaluated, best feasible objective "
                f"{out.grid['best_objective']:.6g} (sized {res.objective:.6g})")
        if pareto > 1:
            t4 = time.perf_counter()
            out.pareto = self.pareto(pareto, nlp, transient, results, res, owners)
            timing["pareto_s"] = time.perf_counter() - t4
        timing["total_s"] = time.perf_counter() - t0
        return out

    # --- the Pareto front ---------------------------------------------------------------------------
    def pareto(self, points: int, nlp: CoDesignNLP, transient: list[Requirement], results: list[SolveResult],
               best: CoDesignResult, owners: list[str]) -> list[dict[str, Any]]:
        """The motor mass against the pareto requirement's time by epsilon-constraint: from the sized design's
        time down to the fastest the bounds allow, each point warm-started from its neighbour."""
        name = self.spec.pareto_requirement
        k = [r.name for r in transient].index(name)
        t_slow = float(best.metrics[k])
        # the fastest end: the time weighted 1e4 kg/s in the same NLP's objective (its metric weights)
        weights = np.zeros(len(transient))
        weights[k] = 1e4
        sized_objective = self.objective_value(best.design, [r.final_time_s for r in results], transient)
        fast_scale = max(abs(sized_objective + 1e4 * results[k].final_time_s), 1e-3)
        fast = self.solve_design(nlp, transient, best.design, results, metric_weights=weights, scale=fast_scale)
        t_fast = float(fast.metrics[k]) if fast.success else t_slow

        def point(r: CoDesignResult, eps: float, start: str) -> dict[str, Any]:
            return {"time_s": float(r.metrics[k]), "motor_mass_kg": float(self.motor_mass(r.design)),
                    "status": r.status, "design": dict(zip(self.names, map(float, r.design), strict=True)),
                    "epsilon_s": eps, "iterations": r.iterations, "start": start}

        front = [point(best, math.inf, "sized")]
        row = owners.index(name)
        prev = best
        prev_solutions = [dataclasses.replace(r, solution=sol) for r, sol in zip(results, best.solutions, strict=True)]
        # with warm_start, one objective scale along the front, so that a neighbour's multipliers fit the next NLP
        scale = max(abs(sized_objective), 1e-3)
        for eps_t in np.linspace(t_slow, t_fast, points)[1:-1]:
            # each point from its neighbour: its design and trajectories (the primal start) and, with warm_start, from
            # the second point on (where the time row binds) its multipliers, at the one scale: IPOPT's warm start.
            # Measured (docs/sizing.md): on size_egress_motor's front a quarter of the primal start's iterations, the
            # same masses within 1e-8; on the slipway front of tests/test_sizing.py more iterations and other optima
            # 3e-5 and 6e-5 heavier; from the sized design, where the row is slack, 391 against 78 (so the first
            # point stays primal). A warm start that fails is solved again from the primal start.
            warm = prev if prev is not best and self.warm_start else None
            r = self.solve_design(nlp, transient, prev.design, prev_solutions, upper_override={row: float(eps_t)},
                                  warm_from=warm, scale=None if warm is None else scale)
            start = "neighbour (primal)" if warm is None else "neighbour (primal-dual)"
            if warm is not None and not r.success:
                failed = r.iterations
                r = self.solve_design(nlp, transient, prev.design, prev_solutions, upper_override={row: float(eps_t)})
                r.iterations += failed
                start = "neighbour (primal), after a failed primal-dual start"
            front.append(point(r, float(eps_t), start))
            if r.success:
                prev = r
                prev_solutions = [dataclasses.replace(s, solution=sol) for s, sol in zip(results, r.solutions,
                                                                                         strict=True)]
        # the fast end: the least mass within 0.1 % of the way above the fastest time, from the fastest design (its
        # own mass is only a tie-break of the time there: 47 kg where 35 kg was as fast); the fastest design itself
        # where that fails (an epsilon at its very time sits on the edge of feasibility)
        eps_t = t_fast + 1e-3 * (t_slow - t_fast)
        fast_solutions = [dataclasses.replace(s, solution=sol) for s, sol in zip(results, fast.solutions, strict=True)]
        end = self.solve_design(nlp, transient, fast.design, fast_solutions, upper_override={row: eps_t}) if (
            fast.success) else fast
        start = "fastest design (primal)"
        if not end.success:
            end, eps_t, start = fast, t_fast, "fastest design itself"
        front.append(point(end, eps_t, start))
        return front


def size(spec: SizingSpec, model: str | None = None, pareto: int = 0, grid: bool = True,
         progress: Any = None, warm_start: bool = False) -> SizingResult:
    """Size a :class:`~hepsopt.sizing.spec.SizingSpec` (see :class:`Sizer` and :meth:`Sizer.run`)."""
    return Sizer(spec, model).run(pareto=pareto, grid=grid, progress=progress, warm_start=warm_start)


def design_vehicle_toml(result: SizingResult, spec: SizingSpec) -> str:
    """The sized design as a vehicle TOML (the fields it changes against the packaged vehicle)."""
    assert result.vehicle is not None
    from ..vehicle import SECTIONS, load_vehicle

    packaged = load_vehicle()
    lines = [f"# sized by `hepsopt size {spec.name}`: {spec.objective} = {result.objective:.6g}",
             f"# motor mass {result.motor_mass_kg:.3f} kg (mass model of the sizing file); the gross and curb "
             "masses follow it"]
    if spec.two_speed:
        lines.append(f"# two-speed reduction: wheel_gear_ratio is the road (high) gear; the low gear is "
                     f"{result.design[LOW_GEAR]!r} (use it with --set wheel_gear_ratio=... on the slipway)")
    for section in SECTIONS:
        rows = [f"{f.name} = {float(getattr(result.vehicle, f.name))!r}  # {f.unit}" for f in FIELDS.values()
                if f.section == section and getattr(result.vehicle, f.name) != getattr(packaged, f.name)]
        if rows:
            lines += ["", f"[{section}]", *rows]
    return "\n".join(lines) + "\n"
