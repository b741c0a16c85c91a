"""Phases, linkages and an objective transcribed by LGR collocation into one parametric IPOPT NLP.

A :class:`Phase` is an ODE ``xdot = f(x, u, p)`` with bounds, scales and path constraints
``g_lb <= g(x, u, p) <= g_ub`` (CasADi Functions; the phase knows nothing of a vehicle). A
:class:`MultiphaseOCP` strings phases together: each has a free duration, states are continuous
across phase boundaries (linkages by state name), boundary conditions are a Function of the initial
and final states of every phase, the durations and the parameters, and so is the (Mayer) objective.
:class:`Transcription` builds the NLP once for a mesh; the parameter vector ``p`` (slipway angle,
friction, mass, ...) is an NLP parameter, so one built solver is re-solved at many parameter values,
warm-started from a previous solution.

The parts: :mod:`~hepsopt.ocp.problem` (what the problem is), :mod:`~hepsopt.ocp.transcribe` (its collocation),
:mod:`~hepsopt.ocp.ipopt` (the solver runs); here the :class:`Transcription` that puts them together.
"""

from __future__ import annotations

import copy
import time
from typing import Any

import casadi as ca
import numpy as np

from .derivatives import derivative_functions
from .ipopt import DEFAULT_IPOPT, ipopt_solver, run_ipopt
from .problem import Guess, Mesh, MultiphaseOCP, NLPResult, Phase
from .solution import Solution
from .transcribe import guess_on, pack_guess, scale_values, transcribe, unpack_solution, w_scale

__all__ = ["Guess", "Mesh", "MultiphaseOCP", "NLPResult", "Phase", "Transcription"]


class Transcription:
    """The LGR transcription of a :class:`MultiphaseOCP` on given meshes: one parametric NLP.

    Build once (``build_s`` seconds), then :meth:`solve` at any parameter vector, cold or warm. The
    interval lengths are NLP parameters too, so the NLP depends only on the mesh's shape (intervals
    and degree per phase): :meth:`on` gives the same built NLP on other meshes of that shape, at no
    cost, which is what lets mesh refinement across a sweep reuse a few built NLPs. So are the
    scales of the states, the durations and the objective (:meth:`with_scales`): a built NLP solved
    at the scales a fresh one would take is that fresh NLP, so its answers do not depend on which
    point it was first built at.
    """

    def __init__(self, ocp: MultiphaseOCP, meshes: list[Mesh], ipopt_options: dict[str, Any] | None = None):
        if len(meshes) != len(ocp.phases):
            raise ValueError("one mesh per phase")
        t0 = time.perf_counter()
        self.ocp, self.meshes = ocp, meshes
        self.ipopt_options = {**DEFAULT_IPOPT, **(ipopt_options or {})}
        p = ca.MX.sym("p", ocp.n_params)
        block = transcribe(ocp, meshes, p)
        self._slices = block.slices
        self.constraint_blocks = block.blocks
        osc = ca.MX.sym("objective_scale")
        objective = block.metric / osc + block.regularization
        self.w = block.w
        self._lbw_si, self._ubw_si = block.lbw_si, block.ubw_si
        self.scales = tuple((np.asarray(ph.state_scale, float).copy(), float(ph.duration_scale)) for ph in ocp.phases)
        self.objective_scale = float(ocp.objective_scale)
        #: the weight of the control regularisation, an NLP parameter (:meth:`with_regularization`)
        self.regularization = float(ocp.control_regularization)
        self.g = ca.vertcat(*block.g)
        self.lbg, self.ubg = np.concatenate(block.lbg), np.concatenate(block.ubg)
        p_all = ca.vertcat(p, *block.fractions, *block.scale_syms, osc, block.regularization_weight)
        self._nlp = {"x": self.w, "p": p_all, "f": objective, "g": self.g}
        self._derivatives = derivative_functions(self.w, p_all, p, objective, block.g, block.kernels, ocp.n_params,
                                                 ocp.derivative_cache)
        self._solvers: dict[str, ca.Function] = {}
        self._solver("cold")
        self.constraint_function = ca.Function("g", [self.w, p_all], [self.g])
        self.build_s = time.perf_counter() - t0

    @staticmethod
    def shape(meshes: list[Mesh]) -> tuple[tuple[int, int], ...]:
        """What an NLP depends on: (intervals, degree) per phase."""
        return tuple((m.intervals, m.degree) for m in meshes)

    def on(self, meshes: list[Mesh]) -> Transcription:
        """This NLP (the same built solvers) on other meshes of the same :meth:`shape`."""
        if self.shape(meshes) != self.shape(self.meshes):
            raise ValueError(f"mesh shape {self.shape(meshes)} is not this NLP's {self.shape(self.meshes)}")
        view = copy.copy(self)
        view.meshes = [Mesh(np.asarray(m.fractions, float).copy(), m.degree) for m in meshes]
        return view

    def with_scales(self, scales: list[tuple[np.ndarray, float]] | tuple, objective_scale: float) -> Transcription:
        """This NLP (the same built solvers) at other scales: per phase (state scale, duration scale),
        and the objective's. The scales are NLP parameters: only IPOPT's path depends on them."""
        if len(scales) != len(self.ocp.phases):
            raise ValueError("one (state scale, duration scale) per phase")
        view = copy.copy(self)
        view.scales = tuple((np.asarray(x, float).copy(), float(t)) for x, t in scales)
        view.objective_scale = float(objective_scale)
        return view

    def with_regularization(self, weight: float) -> Transcription:
        """This NLP (the same built solvers) with another weight of the control regularisation (the OCP's
        ``control_regularization`` by default; a parameter, so that a homotopy lowers it on one NLP)."""
        if self.ocp.control_regularization <= 0.0 and weight > 0.0:
            raise ValueError("this OCP has no control regularisation to weigh")
        view = copy.copy(self)
        view.regularization = float(weight)
        return view

    def _w_scale(self) -> np.ndarray:
        """The scale of every NLP variable (SI = scaled x scale)."""
        return w_scale(self.ocp.phases, self.meshes, self.scales)

    @property
    def lbw(self) -> np.ndarray:
        """Lower bounds of the scaled NLP variables."""
        return self._lbw_si / self._w_scale()

    @property
    def ubw(self) -> np.ndarray:
        """Upper bounds of the scaled NLP variables."""
        return self._ubw_si / self._w_scale()

    def nlp_parameters(self, params: np.ndarray) -> np.ndarray:
        """The NLP's parameter vector: the OCP's parameters, every phase's interval fractions, then the
        scales (per phase the states' and the duration's, then the objective's), then the regularisation's
        weight."""
        return np.concatenate([np.asarray(params, float).ravel(), *[m.fractions for m in self.meshes],
                               *scale_values(self.scales), [self.objective_scale, self.regularization]])

    def _solver(self, mode: str) -> ca.Function:
        """The IPOPT instance for a start ``mode``: cold, primal (a good guess) or warm (with multipliers)."""
        if mode not in self._solvers:
            self._solvers[mode] = ipopt_solver("ocp", self._nlp, self.ipopt_options, mode, self._derivatives)
        return self._solvers[mode]

    @property
    def n_variables(self) -> int:
        """Number of NLP variables."""
        return int(self.w.numel())

    @property
    def n_constraints(self) -> int:
        """Number of NLP constraints."""
        return int(self.g.numel())

    # --- packing ----------------------------------------------------------------------------------
    def pack(self, guess: Guess) -> np.ndarray:
        """The scaled NLP vector of a guess (states/controls/durations in SI)."""
        w = np.zeros(self.n_variables)
        pack_guess(self.ocp.phases, self._slices, self.scales, guess, w)
        return np.clip(w, self.lbw, self.ubw)

    def unpack(self, w: np.ndarray) -> Solution:
        """The :class:`Solution` (SI units) of a scaled NLP vector."""
        return unpack_solution(self.ocp.phases, self.meshes, self._slices, self.scales, w)

    def guess_from_solution(self, solution: Solution) -> Guess:
        """Interpolate a solution (possibly on another mesh) onto this transcription's nodes."""
        return guess_on(self.meshes, solution)

    # --- solving ----------------------------------------------------------------------------------
    def solve(self, params: np.ndarray, guess: Guess | Solution | None, warm_from: NLPResult | None = None,
              primal: bool = False, mode: str | None = None) -> NLPResult:
        """Solve at parameter vector ``params`` from a guess.

        ``warm_from``: start with that result's multipliers (an NLP of the same shape), and from its
        variables when ``guess`` is None; ``primal``: the guess is close to the solution (small initial
        barrier, no push away from the bounds); ``mode``: an IPOPT start mode of :func:`ipopt_solver` by
        name instead. Each start mode has its own IPOPT instance, built on first use.
        """
        if guess is None and warm_from is None:
            raise ValueError("a guess or a result to warm-start from")
        if isinstance(guess, Solution):
            guess = self.guess_from_solution(guess)
        w0 = self.pack(guess) if guess is not None else warm_from.w  # type: ignore[union-attr]
        args: dict[str, Any] = {"x0": w0, "p": self.nlp_parameters(params), "lbx": self.lbw, "ubx": self.ubw,
                                "lbg": self.lbg, "ubg": self.ubg}
        mode = mode or ("primal" if primal else "cold")
        if warm_from is not None:
            args["lam_x0"], args["lam_g0"] = warm_from.lam_x, warm_from.lam_g
            mode = "warm"
        res, stats, elapsed, w = run_ipopt(self._solver, mode, self.ipopt_options, args)
        return NLPResult(status=str(stats.get("return_status", "unknown")), success=bool(stats.get("success")),
                         iterations=int(stats.get("iter_count", -1)),
                         objective=float(res["f"]) * self.objective_scale, w=w,
                         lam_x=np.asarray(res["lam_x"]).ravel(), lam_g=np.asarray(res["lam_g"]).ravel(),
                         solve_s=elapsed, solution=self.unpack(w), attempts=list(stats.get("attempts", [])))

    def constraint_values(self, w: np.ndarray, params: np.ndarray) -> dict[str, np.ndarray]:
        """The constraint rows (scaled units) at ``w``, by block name (``phase.path``, ``boundary``, ...)."""
        g = np.asarray(self.constraint_function(w, self.nlp_parameters(params))).ravel()
        return {name: g[a:b] for name, a, b in self.constraint_blocks}
