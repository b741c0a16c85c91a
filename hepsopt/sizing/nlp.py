"""The co-design NLP of a sizing: its limits, objective and rows, the start solves and the reachability
checks before it, and its build and solve (:class:`CoDesignMixin`, a part of
:class:`hepsopt.sizing.sizer.Sizer`)."""

from __future__ import annotations

import math
import time
from typing import Any

import casadi as ca
import numpy as np

from ..egress import EgressSolver, SolveResult, parameter_vector
from ..errors import HepsoptError, InfeasibleError, InputError, SolverError
from ..ocp.codesign import CoDesignNLP, CoDesignResult, Scenario
from ..ocp.solution import Solution
from ..physics import thermal
from ..physics.powertrain import propeller_motor
from ..vehicle import Vehicle
from .result import (
    _IPOPT,
    TIE_BREAK,
)
from .spec import Requirement


class CoDesignMixin:
    """The co-design NLP's part of :class:`~hepsopt.sizing.sizer.Sizer`."""

    # --- the NLP ----------------------------------------------------------------------------------
    def limit(self, req: Requirement) -> float:
        """The bound of a transient or acceleration requirement's time (s): its own, and the peak duration
        where nothing else limits the peak (the acceleration's quadrature; a transient one without the
        winding temperature, ``motor_thermal = unlimited``)."""
        own = float(req.values.get("max_time_s", math.inf))
        uses_peak = req.kind == "acceleration" or (req.kind == "transient" and self.options.motor_thermal != "winding")
        return min(own, self.spec.mass_model["peak_duration_s"]) if uses_peak else own

    def _objective(self, z: Any, m: Any, transient: list[Requirement]) -> Any:
        spec = self.spec
        if spec.objective == "rated_power":
            return self.value(z, "rated_power_kw")
        f = self.motor_mass(z)
        if spec.objective == "weighted":
            k = [r.name for r in transient].index(spec.weighted_requirement)
            f = f + spec.time_weight_kg_per_s * m[k]
        return f

    def objective_value(self, z: np.ndarray, times: Any, transient: list[Requirement]) -> float:
        """The objective at a numeric design and the transient requirements' times (s)."""
        return float(self._objective(ca.DM(np.asarray(z, float)), ca.DM(np.asarray(times, float)), transient))

    def _rows(self, z: Any, m: Any, transient: list[Requirement], relaxed: tuple[str, ...] = ()
              ) -> tuple[list[Any], list[float], list[float], list[str]]:
        """The design rows: per requirement, and each motor's own (:meth:`machine_rows`)."""
        exprs, lo, hi, owners = [], [], [], []
        for k, req in enumerate(transient):
            exprs.append(m[k])
            lo.append(-np.inf)
            hi.append(self.limit(req))
            owners.append(req.name)
        for req in self.spec.requirements:
            if req.kind == "transient":
                continue
            for _label, expr, _ in self.steady_rows(z, req):
                exprs.append(expr)
                if req.kind == "acceleration":
                    lo.append(-np.inf)
                    hi.append(self.limit(req))
                else:
                    lo.append(0.0)
                    hi.append(np.inf)
                owners.append(req.name)
        machines = [("", "motor")] if "peak_power_kw" in self.names or "rated_power_kw" in self.names else []
        if self.two_motors:
            machines.append(("propeller_motor_", "propeller motor"))
        for prefix, label in machines:  # each motor's own rows
            rows, names = self.machine_rows(z, prefix, label)
            exprs, owners = exprs + rows, owners + names
            lo += [0.0] * len(rows)
            hi += [np.inf] * len(rows)
        for i, owner in enumerate(owners):
            if owner in relaxed:
                lo[i], hi[i] = -np.inf, np.inf
        return exprs, lo, hi, owners

    def machine_rows(self, z: Any, prefix: str = "", label: str = "motor") -> tuple[list[Any], list[str]]:
        """A motor's own rows (>= 0 when met) and their owners: peak >= rated, the overload ratio and, with the
        winding model, the full peak lasting ``peak_duration_s`` from the initial temperatures. ``prefix``: ""
        for the (wheel) motor, ``propeller_motor_`` for the propeller motor of ``two_motors``."""
        mm = self.spec.mass_model
        peak, rated = self.value(z, f"{prefix}peak_power_kw"), self.value(z, f"{prefix}rated_power_kw")
        exprs = [(peak - rated) / 10.0, (mm["overload_ratio_max"] * rated - peak) / 10.0]
        owners = [f"{label}: peak >= rated", f"{label}: peak <= overload ratio x rated"]
        if self.options.motor_thermal == "winding":
            veh = Vehicle.from_vector(self.vehicle_vector(z, None))
            exprs.append(thermal.peak_margin(mm["peak_duration_s"], propeller_motor(veh) if prefix else veh))
            owners.append(f"{label}: peak lasts peak_duration_s (winding temperature)")
        return exprs, owners

    def _solver(self, req: Requirement) -> EgressSolver:
        if req.name not in self._solvers:
            assert req.problem is not None
            self._solvers[req.name] = EgressSolver(req.problem, self.options)
        return self._solvers[req.name]

    def resolve(self, req: Requirement, z: np.ndarray, guess: Solution | None = None,
                follow: SolveResult | None = None) -> SolveResult:
        """The ordinary minimum-time solve (refined and verified) of a transient requirement at design ``z``,
        from the envelope law or from ``guess`` (a trajectory of the co-design: near the edge of feasibility
        the optimal control climbs where the envelope law stalls). ``follow``: a solve of the same requirement
        at a neighbouring design whose NLPs this one's start from (``EgressSolver.solve``'s ``follow``)."""
        return self._solver(req).solve(self.vehicle(z, req), req.problem, guess=guess, follow=follow)

    def _guess(self, transient: list[Requirement]) -> tuple[np.ndarray, list[SolveResult]]:
        """Solve every transient requirement at the start design, else at the most capable one (every
        design variable at its upper bound); an InfeasibleError names the one no design can meet."""
        tried = [self.start, self.design.upper.copy()]
        results: list[SolveResult] = []
        z_used = self.start
        for req in transient:
            last: HepsoptError | None = None
            for z in tried:
                try:
                    self._solver(req).check_geometry(self.vehicle(z, req), req.problem)
                    results.append(self.resolve(req, z))
                    if z is not tried[0]:
                        z_used = tried[1]
                    break
                except (InfeasibleError, SolverError, InputError) as exc:
                    last = exc
            else:
                if isinstance(last, InputError):
                    raise last
                up = ", ".join(f"{n} = {u:g}" for n, u in zip(self.names, self.design.upper, strict=True))
                raise InfeasibleError(f"infeasible: requirement '{req.name}' fails even at the most capable design "
                                      f"within the bounds ({up}): {str(last).removeprefix('infeasible: ')}")
        return z_used, results

    def unreachable_steady(self, say: Any = None) -> str | None:
        """Before the co-design NLP: for each steady requirement (a top speed, a gradeability) the start
        design misses, the design within the bounds that meets its rows best (max t s.t. every row >= t: a
        small NLP of the design alone, well under a second). The rows are the co-design NLP's own, so where
        even that design leaves one below zero (by more than 1 % of its scale) no design meets the
        requirement: a diagnosis naming it and that row's best value; else None."""
        for req in self.spec.requirements:
            if req.kind in ("transient", "acceleration"):
                continue
            value, limit, unit, sense = self.steady_value(self.start, req)
            if sense != "min" or value >= limit:
                continue
            zs, t = ca.MX.sym("z", len(self.names)), ca.MX.sym("t")
            rows = self.steady_rows(zs * ca.DM(self.design.scale), req)
            if not rows:
                continue
            exprs = ca.vertcat(*[expr for _, expr, _ in rows])
            solver = ca.nlpsol("steady_best", "ipopt", {"x": ca.vertcat(zs, t), "f": -t, "g": exprs - t},
                               {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": 500}, "print_time": False,
                                "error_on_fail": False})
            scale = self.design.scale
            res = solver(x0=np.append(self.start / scale, 0.0), lbx=np.append(self.design.lower / scale, -np.inf),
                         ubx=np.append(self.design.upper / scale, np.inf), lbg=0.0, ubg=np.inf)
            if not solver.stats().get("success"):
                continue
            x = np.asarray(res["x"]).ravel()
            best, worst = x[:-1] * scale, float(x[-1])
            if say:
                say(f"requirement '{req.name}': {value:.4g} {unit} at the start design; its rows within the bounds "
                    f"at best {worst:+.3g} (>= 0 to meet it)")
            if worst < -1e-2:
                values = np.asarray(ca.Function("rows", [zs], [exprs])(best / scale)).ravel()
                k = int(np.argmin(values))
                label, _, row_scale = rows[k]
                row_unit = ("N" if ("force" in label or "thrust" in label) else "N*m" if "torque" in label
                            else "W" if "power" in label else "rad/s")
                at = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, best, strict=True))
                return (f"infeasible: requirement '{req.name}' needs {limit:g} {unit}, but no design within the "
                        f"bounds meets it: at best {label} = {values[k] * row_scale:.4g} {row_unit} there (at {at}); "
                        "widen the design bounds or relax the requirement")
        return None

    def unreachable(self, transient: list[Requirement], results: list[SolveResult], z0: np.ndarray,
                    say: Any = None) -> str | None:
        """Before the co-design NLP: for each transient requirement the start design misses, the least time
        any design within the bounds reaches (the requirement's own time as the objective of one co-design
        scenario, no other row: seconds); a diagnosis naming the first whose least time is more than 1 % above
        its limit, or None. (Without it the co-design NLP spent up to 3000 iterations, 16 minutes, finding that out.)"""
        for req, res in zip(transient, results, strict=True):
            limit = self.limit(req)
            if not math.isfinite(limit) or res.final_time_s <= limit:
                continue
            t1 = time.perf_counter()
            solver = res.extras.get("solver") or self._solver(req)
            scenario = Scenario(req.name, solver._ocp(), res.extras["transcription"].meshes,
                                self.parameter_function(req), weight=0.0)
            z, m = ca.MX.sym("z", len(self.names)), ca.MX.sym("m", 1)
            nlp = CoDesignNLP(self.design, [scenario], ca.Function("least_time", [z, m], [m[0]]),
                              ca.Function("none", [z, m], [ca.MX(0, 1)]), _IPOPT, np.zeros(0), np.zeros(0))
            best = nlp.solve(self._q([req]), z0, [res.solution], objective_scale=max(res.final_time_s, 1e-3))
            self._rounds.append(best.attempts)
            least = float(best.metrics[0]) if best.success else float("nan")
            if say:
                say(f"requirement '{req.name}': {res.final_time_s:.4g} s at the start design, least time within "
                    f"the bounds {least:.4g} s ({best.status}, {time.perf_counter() - t1:.1f} s); limit {limit:g} s")
            # a margin of 1 %: the least time is on the start design's mesh, not refined for its own design
            if best.success and least > limit * 1.01:
                at = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, best.design, strict=True))
                return (f"infeasible: requirement '{req.name}' needs {limit:g} s, but the least time any design "
                        f"within the bounds reaches is {least:.4g} s (IPOPT's optimum from the start design, at "
                        f"{at}): widen the design bounds or relax the requirement")
        return None

    def build(self, transient: list[Requirement], results: list[SolveResult], relaxed: tuple[str, ...] = ()
              ) -> tuple[CoDesignNLP, list[str]]:
        """The co-design NLP on the meshes (and at the scales) of the solves ``results``."""
        scenarios = []
        for req, res in zip(transient, results, strict=True):
            solver = res.extras.get("solver") or self._solver(req)  # the one that solved it (thermal bound or not)
            ocp = solver._ocp()
            meshes = res.extras["transcription"].meshes
            scenarios.append(Scenario(req.name, ocp, meshes, self.parameter_function(req), weight=TIE_BREAK))
        z = ca.MX.sym("z", len(self.names))
        m = ca.MX.sym("m", len(transient))
        exprs, lo, hi, owners = self._rows(z, m, transient, relaxed)
        objective = ca.Function("objective", [z, m], [self._objective(z, m, transient)])
        rows = ca.Function("rows", [z, m], [ca.vertcat(*exprs)])
        return CoDesignNLP(self.design, scenarios, objective, rows, _IPOPT, np.array(lo), np.array(hi)), owners

    def _q(self, transient: list[Requirement]) -> list[np.ndarray]:
        return [parameter_vector(self.scenario_base(r), r.problem) for r in transient]

    def solve_design(self, nlp: CoDesignNLP, transient: list[Requirement], z0: np.ndarray,
                     results: list[SolveResult], upper_override: dict[int, float] | None = None,
                     warm_from: CoDesignResult | None = None, scale: float | None = None,
                     metric_weights: np.ndarray | None = None) -> CoDesignResult:
        """Solve the co-design NLP from a design and a solution per scenario (or warm from a result);
        ``metric_weights``: kg/s on each transient requirement's time, added to the objective."""
        hi = nlp.constraint_ub.copy()
        for i, v in (upper_override or {}).items():
            hi[i] = v
        f0 = scale if scale is not None else max(abs(self.objective_value(
            z0, [r.final_time_s for r in results], transient)), 1e-3)
        return nlp.solve(self._q(transient), z0, [r.solution for r in results], nlp.constraint_lb, hi, f0,
                         warm_from=warm_from, metric_weights=metric_weights)
