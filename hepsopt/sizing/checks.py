"""The checks of a sized design that do not trust the NLP: every requirement by the ordinary solve and by
simulation, the grid, and the diagnosis of an infeasible sizing (:class:`ChecksMixin`, a part of
:class:`hepsopt.sizing.sizer.Sizer`)."""

from __future__ import annotations

import itertools
import math
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from .. import phases
from ..egress import SolveResult
from ..errors import InfeasibleError, InputError, SolverError
from ..ocp.codesign import CoDesignResult
from ..ocp.solution import Solution
from ..physics import thermal
from ..simulate import simulate
from .result import (
    _KMH,
    BINDING_MARGIN,
    RequirementResult,
)
from .spec import Requirement


class ChecksMixin:
    """The checks' part of :class:`~hepsopt.sizing.sizer.Sizer`."""

    # --- checks -------------------------------------------------------------------------------------
    def steady_value(self, z: np.ndarray, req: Requirement) -> tuple[float, float, str, str]:
        """(value, limit, unit, sense) of a steady requirement at ``z``, by simulation."""
        veh = self.vehicle(z, req)
        powered = self._powered(veh, req)
        opts = self.options
        if req.kind == "top_speed_land":
            v_limit = float(req.values["min_speed_kmh"]) * _KMH
            tr = simulate("land", powered, opts, v0=0.5 * v_limit, t_end=900.0, n_out=50)
            v_motor = veh.max_speed_rad_s * veh.wheel_radius_m / veh.wheel_gear_ratio
            return min(float(tr.v[-1]), v_motor) / _KMH, float(req.values["min_speed_kmh"]), "km/h", "min"
        if req.kind == "top_speed_water":
            v_limit = float(req.values["min_speed_kmh"]) * _KMH
            tr = simulate("water", powered, opts, v0=0.5 * v_limit, t_end=900.0, n_out=50)
            return float(tr.v[-1]) / _KMH, float(req.values["min_speed_kmh"]), "km/h", "min"
        if req.kind == "acceleration":
            v_end = float(req.values["to_speed_kmh"]) * _KMH
            tr = simulate("land", powered, opts, v0=0.0, t_end=600.0, v_target=v_end, n_out=50)
            value = float(tr.t[-1]) if tr.status == "target_speed" else math.inf
            return value, self.limit(req), "s", "max"
        # gradeability: the steepest grade held at the speed (bisection of the net force), checked by
        # simulating the required grade from that speed
        v = float(req.values["speed_kmh"]) * _KMH

        def net(grade: float) -> float:
            f = phases.land_forces(v, 0.0, veh, grade, opts)
            return float(phases.land_envelope(v, powered, grade, opts) - f["F_f"] - f["F_w"] - f["F_i"])
        grade_max = brentq(net, 0.0, math.radians(60.0)) if net(0.0) > 0 and net(math.radians(60.0)) < 0 else 0.0
        return 100.0 * math.tan(grade_max), float(req.values["grade_percent"]), "%", "min"

    def verify(self, z: np.ndarray, transient: list[Requirement], results: list[SolveResult],
               res: CoDesignResult, owners: list[str]) -> tuple[list[RequirementResult], dict[str, Any]]:
        """Every requirement at the sized design by the ordinary solve and by simulation."""
        out: list[RequirementResult] = []
        checks: dict[str, Any] = {}
        for k, (req, r) in enumerate(zip(transient, results, strict=True)):
            limit = self.limit(req)
            margin = (limit - r.final_time_s) / limit if math.isfinite(limit) else math.inf
            ver = r.verification.get("max_rel_error", float("nan"))
            out.append(RequirementResult(req.name, req.kind, r.final_time_s, limit, "s", margin,
                                         margin <= BINDING_MARGIN, "max", float(res.metrics[k]),
                                         f"re-solved ({r.collocation_error:.1e} collocation error), replayed "
                                         f"({ver:.1e})"))
            checks[req.name] = {"resolved_time_s": r.final_time_s, "codesign_time_s": float(res.metrics[k]),
                                "replay_rel_error": ver, "collocation_error": r.collocation_error,
                                "replayed_time_s": r.verification.get("replayed_final_time_s")}
        for req in self.spec.requirements:
            if req.kind == "transient":
                continue
            value, limit, unit, sense = self.steady_value(z, req)
            margin = (value - limit) / limit if sense == "min" else (limit - value) / limit
            row = [i for i, o in enumerate(owners) if o == req.name]
            nlp_value = float("nan")
            if req.kind == "acceleration" and row:
                nlp_value = float(res.constraints[row[0]])
            check = "simulated" if req.kind != "gradeability" else "net force bisected"
            if req.kind == "gradeability":
                veh = self.vehicle(z, req)
                v = float(req.values["speed_kmh"]) * _KMH
                grade = math.atan(limit / 100.0)
                tr = simulate("land", self._powered(veh, req), self.options, angle_rad=grade, v0=v, t_end=30.0,
                              n_out=20)
                drop = max(0.0, 1.0 - float(tr.v[-1]) / v)
                held = drop <= 1e-4
                check += (f"; simulated 30 s on {limit:g} % from {req.values['speed_kmh']:g} km/h: "
                          + ("holds the speed" if held else "slows down") + f" (speed lost {100 * drop:.2g} %)")
                checks[req.name] = {"held_in_simulation": held, "speed_lost_rel": drop}
            out.append(RequirementResult(req.name, req.kind, value, limit, unit, margin, margin <= BINDING_MARGIN,
                                         sense, nlp_value, check))
        worst = min((r.margin for r in out), default=math.inf)
        checks["worst_margin"] = worst
        checks["all_met"] = bool(worst >= -1e-4)
        checks["binding"] = [r.name for r in out if r.binding]
        return out, checks

    def feasible(self, z: np.ndarray, transient: list[Requirement], guesses: list[Solution] | None = None
                 ) -> tuple[bool, str]:
        """Whether design ``z`` meets every requirement, by the ordinary solves (from the envelope law, then
        from ``guesses`` when it stalls) and simulation."""
        for req in self.spec.requirements:
            if req.kind == "transient":
                continue
            value, limit, _, sense = self.steady_value(z, req)
            margin = (value - limit) / limit if sense == "min" else (limit - value) / limit
            if margin < -1e-6:
                return False, f"{req.name} ({value:.4g} against {limit:.4g})"
        vals = dict(zip(self.names, z, strict=True))
        if "peak_power_kw" in vals or "rated_power_kw" in vals:
            peak = vals.get("peak_power_kw", self.base.peak_power_kw)
            rated = vals.get("rated_power_kw", self.base.rated_power_kw)
            if peak < rated or peak > self.spec.mass_model["overload_ratio_max"] * rated * (1 + 1e-9):
                return False, "motor peak/rated ratio"
            if self.options.motor_thermal == "winding":
                veh = self.vehicle(z)
                lasts = thermal.peak_duration(veh, level=thermal.FULL_PEAK)
                if lasts < self.spec.mass_model["peak_duration_s"] * (1 - 1e-9):
                    return False, f"motor peak lasts {lasts:.3g} s"
        if self.two_motors:
            values, owners = self.machine_rows(ca.DM(np.asarray(z, float)), "propeller_motor_", "propeller motor")
            for value, owner in zip(values, owners, strict=True):
                if float(value) < -1e-9:
                    return False, owner
        for k, req in enumerate(transient):
            # with --warm-start, each requirement's solve follows its last one (the sized design's re-solve first)
            follow = self.resolved.get(req.name) if self.warm_start else None
            try:
                self._solver(req).check_geometry(self.vehicle(z, req), req.problem)
                try:
                    r = self.resolve(req, z, follow=follow)
                except (InfeasibleError, SolverError):
                    if guesses is None:
                        raise
                    r = self.resolve(req, z, guesses[k])
            except (InfeasibleError, SolverError, InputError) as exc:
                return False, f"{req.name}: {exc}"
            self.resolved[req.name] = r
            book = r.extras.get("start_book")
            self.solve_log.append((book.followed, book.solved) if book is not None else (0, 0))
            if r.final_time_s > self.limit(req) * (1.0 + 1e-6):
                return False, f"{req.name} ({r.final_time_s:.4g} s)"
        return True, ""

    def grid_check(self, z: np.ndarray, objective: float, transient: list[Requirement],
                   guesses: list[Solution] | None = None) -> dict[str, Any]:
        """A coarse grid over the spec's two design variables (the others at the sized values): the best
        feasible grid design, by the ordinary solves and simulation, evaluated in order of objective."""
        grid = self.spec.grid
        idx = [self.names.index(g) for g in grid]
        n = self.spec.grid_points
        axes = [np.linspace(self.design.lower[i], self.design.upper[i], n) for i in idx]
        # the peak power costs no mass: with the rating on the grid, it takes its largest allowed value
        tie_peak = "rated_power_kw" in grid and "peak_power_kw" in self.names and "peak_power_kw" not in grid
        ratio = self.spec.mass_model["overload_ratio_max"]
        if self.options.motor_thermal == "winding":
            ratio = min(ratio, thermal.peak_ratio_for(self.spec.mass_model["peak_duration_s"], self.base))
        cands = []
        for point in itertools.product(*axes):
            zz = np.array(z, float).copy()
            zz[idx] = point
            if tie_peak:
                k = self.names.index("peak_power_kw")
                rated = zz[self.names.index("rated_power_kw")]
                zz[k] = min(self.design.upper[k], ratio * rated * (1.0 - 1e-9))
            f = self.objective_value(zz, np.zeros(len(transient)), transient)
            cands.append((f, zz))
        cands.sort(key=lambda c: c[0])
        evaluated, best, best_z, reasons = 0, math.inf, None, {}
        self.solve_log = []
        for f, zz in cands:
            f_true = f
            evaluated += 1
            ok, why = self.feasible(zz, transient, guesses)
            if ok:
                if self.spec.objective == "weighted":
                    k = [r.name for r in transient].index(self.spec.weighted_requirement)
                    # the time feasible() just solved at this design
                    f_true = f + self.spec.time_weight_kg_per_s * self.resolved[transient[k].name].final_time_s
                best, best_z = f_true, zz
                if self.spec.objective != "weighted":
                    break
            else:
                reasons[why.split(" ")[0].rstrip(":")] = reasons.get(why.split(" ")[0].rstrip(":"), 0) + 1
            if self.spec.objective == "weighted" and evaluated >= 12:
                break
        return {"variables": list(grid), "points": n, "evaluated": evaluated, "of": len(cands),
                "best_objective": best, "best_design": dict(zip(self.names, map(float, best_z), strict=True))
                if best_z is not None else None, "sized_objective": objective,
                "sized_no_worse": bool(objective <= best + 1e-6 * max(abs(best), 1.0)) if math.isfinite(best)
                else True, "infeasible_by": reasons, "transient_solves": len(self.solve_log),
                # with warm_start: how many of those solves' NLPs started from the last solve's (and how many ran)
                "nlps_from_neighbour": sum(f for f, _ in self.solve_log), "nlps": sum(n for _, n in self.solve_log)}

    # --- failure as information -------------------------------------------------------------------
    def diagnose(self, transient: list[Requirement], results: list[SolveResult], z0: np.ndarray) -> str:
        """Relax each requirement in turn: those whose removal makes the sizing feasible conflict with the
        rest. Returns a one-paragraph diagnosis."""
        fixes = []
        for req in self.spec.requirements:
            if req.kind == "transient":
                keep = [r for r in transient if r.name != req.name]
                keep_res = [s for r, s in zip(transient, results, strict=True) if r.name != req.name]
                nlp, _ = self.build(keep, keep_res)
                res = self.solve_design(nlp, keep, z0, keep_res)
            else:
                nlp, _ = self.build(transient, results, relaxed=(req.name,))
                res = self.solve_design(nlp, transient, z0, results)
            if res.success:
                fixes.append(f"without '{req.name}' the best design ({self.spec.objective} {res.objective:.4g}) "
                             + self._shortfall(req, res.design))
        if not fixes:
            return ("infeasible: no single requirement's removal makes the sizing feasible; the bounds of the "
                    "design cannot meet several requirements together")
        names = [f.split("'")[1] for f in fixes]
        return (f"infeasible: {' and '.join(repr(n) for n in names)} conflict within the design bounds: "
                + "; ".join(fixes))

    def _shortfall(self, req: Requirement, z: np.ndarray) -> str:
        """What a requirement's value is at a design (that was sized without it), against its limit."""
        bounds = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, z, strict=True)
                           if math.isclose(v, self.design.upper[self.names.index(n)], rel_tol=1e-6)
                           or math.isclose(v, self.design.lower[self.names.index(n)], rel_tol=1e-6))
        at = f" ({bounds} at {'its bound' if bounds.count('=') == 1 else 'their bounds'})" if bounds else ""
        if req.kind == "transient":
            try:
                value = f"takes {self.resolve(req, z).final_time_s:.4g} s"
            except (InfeasibleError, SolverError) as exc:
                value = f"fails it ({str(exc).removeprefix('infeasible: ')})"
            return f"{value}{at}; needed within {self.limit(req):g} s"
        value, limit, unit, sense = self.steady_value(z, req)
        word = "reaches" if sense == "min" else "takes"
        return f"{word} {value:.4g} {unit}{at}; needed {'>=' if sense == 'min' else '<='} {limit:g} {unit}"
