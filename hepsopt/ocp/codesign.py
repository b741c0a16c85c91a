"""Co-design: static design variables shared by several trajectories (scenarios) in one NLP.

A :class:`Scenario` is a :class:`~hepsopt.ocp.multiphase.MultiphaseOCP` on its meshes whose parameter
vector is a function of the design ``z`` and of the scenario's own fixed parameters ``q``
(``parameters(z, q) -> p``): the design enters every phase's dynamics, path rows and boundary
conditions exactly as a parameter does in a single solve. The NLP's variables are the design (scaled)
followed by every scenario's transcription (:func:`~hepsopt.ocp.transcribe.transcribe`); its objective
and its design constraints are functions of the design and of every scenario's Mayer value ``m``
(its OCP objective: a final time, an energy). Like :class:`~hepsopt.ocp.multiphase.Transcription` it
knows no vehicle: what the design means is the caller's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .ipopt import DEFAULT_IPOPT, ipopt_solver, run_ipopt
from .problem import Mesh, MultiphaseOCP
from .solution import Solution
from .transcribe import guess_on, pack_guess, scale_values, transcribe, unpack_solution, w_scale


@dataclass
class DesignVariables:
    """Static decision variables: names, bounds and typical magnitudes (the NLP sees z / scale)."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    scale: np.ndarray

    @property
    def n(self) -> int:
        """Number of design variables."""
        return len(self.names)


@dataclass
class Scenario:
    """One trajectory of a co-design: an OCP on meshes and the map ``parameters(z, q) -> p``."""

    name: str
    ocp: MultiphaseOCP
    meshes: list[Mesh]
    parameters: ca.Function
    #: weight of this scenario's Mayer value (scaled by its own ``ocp.objective_scale``) added to the
    #: objective: a small one makes the trajectory the best one at the design (a tie-break)
    weight: float = 0.0

    @property
    def n_q(self) -> int:
        """Length of the scenario's fixed parameter vector ``q``."""
        return int(self.parameters.size1_in(1))


@dataclass
class CoDesignResult:
    """What IPOPT returned for one co-design solve (SI units)."""

    status: str
    success: bool
    iterations: int
    objective: float
    design: np.ndarray
    metrics: np.ndarray
    constraints: np.ndarray
    constraint_multipliers: np.ndarray
    solutions: list[Solution]
    solve_s: float
    w: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    lam_x: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    lam_g: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    #: every IPOPT attempt of the solve (:func:`hepsopt.ocp.ipopt.attempt_record`)
    attempts: list[dict] = field(default_factory=list)


class CoDesignNLP:
    """Design variables and scenarios in one parametric NLP, built once and re-solved.

    ``objective(z, m) -> f`` and ``constraints(z, m) -> c`` (its bounds are given at each solve, so an
    epsilon-constraint sweep re-solves one built NLP); ``m`` stacks every scenario's Mayer value.
    The scenarios' fixed parameters ``q``, their interval fractions and scales, the objective's
    scale and weights on the Mayer values added to the objective (``f + metric_weights . m``, zero by
    default: a Pareto front's fastest end is this NLP with one time weighted, not a second NLP whose
    Hessian takes 8-13 s to derive) are NLP parameters.
    """

    def __init__(self, design: DesignVariables, scenarios: list[Scenario], objective: ca.Function,
                 constraints: ca.Function, ipopt_options: dict[str, Any] | None = None,
                 constraint_lb: np.ndarray | None = None, constraint_ub: np.ndarray | None = None):
        t0 = time.perf_counter()
        self.design, self.scenarios = design, scenarios
        self.ipopt_options = {**DEFAULT_IPOPT, **(ipopt_options or {})}
        zs = ca.MX.sym("z", design.n)
        z = zs * ca.DM(design.scale)
        offset = design.n
        w_parts: list[ca.MX] = [zs]
        lbw, ubw = [design.lower / design.scale], [design.upper / design.scale]
        g_parts: list[ca.MX] = []
        self.lbg_rows: list[np.ndarray] = []
        self.ubg_rows: list[np.ndarray] = []
        p_parts: list[ca.MX] = []
        metrics: list[ca.MX] = []
        tie_break = ca.MX(0.0)
        regularization = ca.MX(0.0)
        self._blocks = []
        for sc in scenarios:
            q = ca.MX.sym(f"q_{sc.name}", sc.n_q)
            block = transcribe(sc.ocp, sc.meshes, sc.parameters(z, q), offset)
            offset += int(block.w.numel())
            w_parts.append(block.w)
            lbw.append(block.lbw_si)  # divided by the scales at each solve
            ubw.append(block.ubw_si)
            g_parts += block.g
            self.lbg_rows += block.lbg
            self.ubg_rows += block.ubg
            p_parts += [q, *block.fractions, *block.scale_syms, block.regularization_weight]
            metrics.append(block.metric)
            self._blocks.append(block)
            msc = ca.MX.sym(f"mscale_{sc.name}")
            p_parts.append(msc)
            if sc.weight > 0.0:
                tie_break += sc.weight * block.metric / msc
            regularization += block.regularization
        self.n_trajectory_rows = int(sum(g.numel() for g in g_parts))
        m = ca.vertcat(*metrics)
        c = constraints(z, m)
        self.n_design_rows = int(c.numel())
        #: the design rows' bounds when a solve gives none
        self.constraint_lb = np.full(self.n_design_rows, -np.inf) if constraint_lb is None else np.asarray(
            constraint_lb, float)
        self.constraint_ub = np.full(self.n_design_rows, np.inf) if constraint_ub is None else np.asarray(
            constraint_ub, float)
        g_parts.append(c)
        mw = ca.MX.sym("metric_weights", len(scenarios))
        osc = ca.MX.sym("objective_scale")
        p_parts += [mw, osc]
        f = (objective(z, m) + ca.dot(mw, m)) / osc + tie_break + regularization
        self.w = ca.vertcat(*w_parts)
        self._lbw_parts, self._ubw_parts = lbw, ubw
        self.g = ca.vertcat(*g_parts)
        self._p = ca.vertcat(*p_parts)
        self._nlp = {"x": self.w, "p": self._p, "f": f, "g": self.g}
        self._metric_function = ca.Function("metrics", [self.w, self._p], [m, c, objective(z, m)]).expand()
        self._solvers: dict[str, ca.Function] = {}
        self._solver("cold")
        self.build_s = time.perf_counter() - t0

    @property
    def n_variables(self) -> int:
        """Number of NLP variables."""
        return int(self.w.numel())

    def _solver(self, mode: str) -> ca.Function:
        if mode not in self._solvers:  # every mode's instance shares the first one's derivatives
            sibling = next(iter(self._solvers.values()), None)
            self._solvers[mode] = ipopt_solver("codesign", self._nlp, self.ipopt_options, mode, sibling=sibling)
        return self._solvers[mode]

    def _scales(self) -> list[tuple]:
        return [tuple((np.asarray(ph.state_scale, float), float(ph.duration_scale)) for ph in sc.ocp.phases)
                for sc in self.scenarios]

    def _w_scale(self) -> np.ndarray:
        parts = [self.design.scale]
        for sc, scales in zip(self.scenarios, self._scales(), strict=True):
            parts.append(w_scale(sc.ocp.phases, sc.meshes, scales))
        return np.concatenate(parts)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the scaled NLP variables."""
        lo, hi = np.concatenate(self._lbw_parts), np.concatenate(self._ubw_parts)
        sc = self._w_scale()
        sc[:self.design.n] = 1.0  # the design's bounds are scaled already
        return lo / sc, hi / sc

    def nlp_parameters(self, q: list[np.ndarray], objective_scale: float,
                       metric_weights: np.ndarray | None = None) -> np.ndarray:
        """The NLP parameter vector for the scenarios' fixed parameters ``q``, an objective scale and the
        weights of the scenarios' Mayer values in the objective (default none)."""
        parts: list[np.ndarray] = []
        for sc, qi, scales in zip(self.scenarios, q, self._scales(), strict=True):
            parts += [np.asarray(qi, float).ravel(), *[m.fractions for m in sc.meshes], *scale_values(scales),
                      [float(sc.ocp.control_regularization), float(sc.ocp.objective_scale)]]
        weights = np.zeros(len(self.scenarios)) if metric_weights is None else np.asarray(metric_weights, float)
        return np.concatenate([*parts, weights, [float(objective_scale)]])

    def pack(self, z: np.ndarray, solutions: list[Solution]) -> np.ndarray:
        """The scaled NLP vector of a design and one (interpolated) solution per scenario."""
        w = np.zeros(self.n_variables)
        w[:self.design.n] = np.asarray(z, float) / self.design.scale
        for sc, block, sol, scales in zip(self.scenarios, self._blocks, solutions, self._scales(), strict=True):
            pack_guess(sc.ocp.phases, block.slices, scales, guess_on(sc.meshes, sol), w)
        lo, hi = self.bounds()
        return np.clip(w, lo, hi)

    def solve(self, q: list[np.ndarray], z0: np.ndarray, solutions: list[Solution],
              constraint_lb: np.ndarray | None = None, constraint_ub: np.ndarray | None = None,
              objective_scale: float = 1.0, warm_from: CoDesignResult | None = None,
              primal: bool = True, metric_weights: np.ndarray | None = None) -> CoDesignResult:
        """Solve from a design and a solution per scenario (or warm from a result of this NLP, with its
        multipliers). ``constraint_lb/ub``: the bounds of the design constraints (default: the NLP's);
        ``metric_weights``: added to the objective times the Mayer values (the result's ``objective`` is
        still the objective Function's alone)."""
        constraint_lb = self.constraint_lb if constraint_lb is None else constraint_lb
        constraint_ub = self.constraint_ub if constraint_ub is None else constraint_ub
        lo, hi = self.bounds()
        p = self.nlp_parameters(q, objective_scale, metric_weights)
        lbg = np.concatenate([*self.lbg_rows, np.asarray(constraint_lb, float)])
        ubg = np.concatenate([*self.ubg_rows, np.asarray(constraint_ub, float)])
        args: dict[str, Any] = {"p": p, "lbx": lo, "ubx": hi, "lbg": lbg, "ubg": ubg}
        if warm_from is not None:
            args.update(x0=warm_from.w, lam_x0=warm_from.lam_x, lam_g0=warm_from.lam_g)
            mode = "warm"
        else:
            args["x0"] = self.pack(z0, solutions)
            mode = "primal" if primal else "cold"
        res, stats, elapsed, w = run_ipopt(self._solver, mode, self.ipopt_options, args)
        m, c, f_value = self._metric_function(w, p)
        lam_g = np.asarray(res["lam_g"]).ravel()
        sols = [unpack_solution(sc.ocp.phases, sc.meshes, block.slices, scales, w)
                for sc, block, scales in zip(self.scenarios, self._blocks, self._scales(), strict=True)]
        return CoDesignResult(status=str(stats.get("return_status", "unknown")), success=bool(stats.get("success")),
                              iterations=int(stats.get("iter_count", -1)),
                              objective=float(f_value),
                              design=w[:self.design.n] * self.design.scale, metrics=np.asarray(m).ravel(),
                              constraints=np.asarray(c).ravel(), constraint_multipliers=lam_g[self.n_trajectory_rows:],
                              solutions=sols, solve_s=elapsed, w=w, lam_x=np.asarray(res["lam_x"]).ravel(),
                              lam_g=lam_g, attempts=list(stats.get("attempts", [])))
