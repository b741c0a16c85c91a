"""Phases, linkages and an objective transcribed by LGR collocation into one parametric IPOPT NLP.

A :class:`Phase` is an ODE ``xdot = f(x, u, p)`` with bounds, scales and path constraints
``g_lb <= g(x, u, p) <= g_ub`` (CasADi Functions; the phase knows nothing of a vehicle). A
:class:`MultiphaseOCP` strings phases together: each has a free duration, states are continuous
across phase boundaries (linkages by state name), boundary conditions are a Function of the initial
and final states of every phase, the durations and the parameters, and so is the (Mayer) objective.
:class:`Transcription` builds the NLP once for a mesh; the parameter vector ``p`` (slipway angle,
friction, mass, ...) is an NLP parameter, so one built solver is re-solved at many parameter values,
warm-started from a previous solution.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .. import interrupt
from . import linear_solver
from .collocation import interpolation_matrix, radau_scheme
from .derivatives import KernelRows, derivative_functions, structured_options
from .solution import PhaseSolution, Solution


@dataclass
class Phase:
    """One phase of an optimal control problem (SI units, any meaning).

    ``dynamics(x, u, p) -> xdot``; ``path(x, u, p) -> g`` (optional) with bounds ``path_lb``,
    ``path_ub`` enforced at every collocation point. ``state_scale``/``control_scale`` are typical
    magnitudes (the NLP variables are the values divided by them); ``duration_bounds`` in seconds.
    """

    name: str
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    dynamics: ca.Function
    state_lb: np.ndarray
    state_ub: np.ndarray
    control_lb: np.ndarray
    control_ub: np.ndarray
    state_scale: np.ndarray
    control_scale: np.ndarray
    path: ca.Function | None = None
    path_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_names: tuple[str, ...] = ()
    duration_bounds: tuple[float, float] = (1e-3, 1e4)
    duration_scale: float = 1.0

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def nu(self) -> int:
        """Number of controls."""
        return len(self.control_names)


@dataclass
class Mesh:
    """Mesh of one phase: interval lengths as fractions of the phase duration, and the LGR degree."""

    fractions: np.ndarray
    degree: int

    @classmethod
    def uniform(cls, intervals: int, degree: int) -> Mesh:
        """``intervals`` equal intervals of degree ``degree``."""
        if intervals < 1:
            raise ValueError(f"mesh intervals {intervals}: allowed >= 1")
        return cls(np.full(intervals, 1.0 / intervals), degree)

    @property
    def intervals(self) -> int:
        """Number of mesh intervals."""
        return int(self.fractions.size)

    @property
    def breaks(self) -> np.ndarray:
        """Interval boundaries on [0, 1] (intervals + 1 values)."""
        b = np.concatenate([[0.0], np.cumsum(self.fractions)])
        b[-1] = 1.0
        return b

    def state_nodes(self) -> np.ndarray:
        """Normalised times of the state nodes: every interval's start and its K Radau points."""
        tau = radau_scheme(self.degree).tau
        b = self.breaks
        nodes = [b[i] + self.fractions[i] * tau[1:] for i in range(self.intervals)]
        return np.concatenate([[0.0], *nodes])

    def collocation_nodes(self) -> np.ndarray:
        """Normalised times of the collocation points (where controls and path constraints live)."""
        return self.state_nodes()[1:]


@dataclass
class MultiphaseOCP:
    """Phases in sequence, a Mayer objective and boundary conditions.

    ``objective(x0, xf, T, p)`` and ``boundary(x0, xf, T, p)``: ``x0``/``xf`` are the initial/final
    states of all phases stacked, ``T`` the durations. ``links``: per consecutive pair, the state
    names made continuous (default: every state the two phases share). ``control_regularization``
    r adds r * (1/T) * integral of sum (u/u_scale)^2 over each phase to the scaled objective, which
    picks one of several equal optima (a control that does nothing where it cannot act).
    """

    phases: list[Phase]
    n_params: int
    objective: ca.Function
    boundary: ca.Function | None = None
    boundary_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    boundary_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    boundary_names: tuple[str, ...] = ()
    objective_scale: float = 1.0
    links: list[tuple[str, ...]] | None = None
    control_regularization: float = 0.0
    #: the interval kernels and their derivatives, kept between the NLPs of other mesh shapes of this OCP
    derivative_cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def link_names(self, k: int) -> tuple[str, ...]:
        """States continuous from phase ``k`` to phase ``k + 1``."""
        if self.links is not None:
            return self.links[k]
        a, b = self.phases[k], self.phases[k + 1]
        return tuple(n for n in a.state_names if n in b.state_names)


@dataclass
class Guess:
    """An initial guess per phase: states at the state nodes, controls at the collocation nodes, T."""

    states: list[np.ndarray]
    controls: list[np.ndarray]
    durations: np.ndarray


@dataclass
class NLPResult:
    """What IPOPT returned for one solve."""

    status: str
    success: bool
    iterations: int
    objective: float
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    solve_s: float
    solution: Solution
    #: every IPOPT attempt this result took, in order (:func:`attempt_record`): the linear solver, the
    #: start mode, the status, the iterations and why it ran
    attempts: list[dict[str, Any]] = field(default_factory=list)


#: IPOPT defaults: a tight tolerance, and "acceptable" once the objective has stopped moving with the
#: constraints met (degenerate multipliers where two limits bind together stall the dual residual)
DEFAULT_IPOPT = {"tol": 1e-9, "acceptable_tol": 1e-5, "acceptable_iter": 5, "acceptable_constr_viol_tol": 1e-9,
                 "acceptable_obj_change_tol": 1e-10, "max_iter": 1000, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}
#: a start from a good primal guess without multipliers (a refined mesh, a nearby parameter)
PRIMAL_IPOPT = {"mu_init": 1e-5, "bound_push": 1e-8, "bound_frac": 1e-8, "slack_bound_push": 1e-8,
                "slack_bound_frac": 1e-8}
#: the retry of a failed start: the same start without IPOPT's gradient-based scaling of the NLP (the
#: third refinement pass of min_time_egress at 10 deg, mu = 0.6, which ends in IPOPT's restoration phase
#: from a start near the optimum, converges so in 44 iterations)
UNSCALED_IPOPT = {"nlp_scaling_method": "none"}
#: a start from a previous solution with its multipliers (same mesh)
WARM_IPOPT = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9, "warm_start_bound_frac": 1e-9,
              "warm_start_slack_bound_push": 1e-9, "warm_start_slack_bound_frac": 1e-9,
              "warm_start_mult_bound_push": 1e-9, "mu_init": 1e-6}


def ipopt_solver(name: str, nlp: dict[str, Any], ipopt_options: dict[str, Any], mode: str,
                 derivatives: dict[str, ca.Function] | None = None) -> ca.Function:
    """An IPOPT instance of ``nlp`` for a start ``mode``: ``cold``, ``primal`` (a good guess:
    :data:`PRIMAL_IPOPT`), ``warm`` (with multipliers: :data:`WARM_IPOPT`) or ``unscaled`` (the retry of a
    failed cold start: :data:`UNSCALED_IPOPT`). The KKT systems go to hepsopt's own LDL^T unless
    ``ipopt_options`` name a ``linear_solver`` (:mod:`hepsopt.ocp.linear_solver`), or the mode ends in
    :data:`MUMPS_FALLBACK` (:func:`run_ipopt`'s retry on MUMPS). ``derivatives``: IPOPT's
    ``grad_f``, ``jac_g`` and ``hess_lag`` (:func:`hepsopt.ocp.derivatives.derivative_functions`);
    without them the NLP is expanded to SX and CasADi differentiates it."""
    ipopt = ipopt_for_mode(ipopt_options, mode)
    opts: dict[str, Any] = {"ipopt": ipopt, "print_time": False, "error_on_fail": False, "expand": True}
    if derivatives is not None:
        opts.update(structured_options(derivatives))
    return ca.nlpsol(name, "ipopt", nlp, opts)


#: the suffix of a start mode that solves on MUMPS (:func:`run_ipopt`)
MUMPS_FALLBACK = "+mumps"


def ipopt_for_mode(ipopt_options: dict[str, Any], mode: str) -> dict[str, Any]:
    """The IPOPT options of :func:`ipopt_solver`'s instance for ``mode``: the linear solver's, the
    caller's, then the start mode's."""
    base = mode.removesuffix(MUMPS_FALLBACK)
    if mode != base:  # the retry of a start that failed on hepsopt's solver
        ipopt = {**ipopt_options, "linear_solver": "mumps"}
    elif linear_solver.serves(ipopt_options):
        ipopt = {**linear_solver.ipopt_options(), **ipopt_options}
    else:
        ipopt = dict(ipopt_options)
    ipopt.update({"cold": {}, "primal": PRIMAL_IPOPT, "warm": WARM_IPOPT, "unscaled": UNSCALED_IPOPT}[base])
    return ipopt


def attempt_record(ipopt_options: dict[str, Any], mode: str, stats: dict[str, Any], reason: str) -> dict[str, Any]:
    """One IPOPT attempt as recorded with a solve: its start mode, linear solver, status, iterations
    and why it ran (``first`` or the retry's cause)."""
    return {"mode": mode.removesuffix(MUMPS_FALLBACK),
            "linear_solver": linear_solver.name_for(ipopt_for_mode(ipopt_options, mode)),
            "status": str(stats.get("return_status", "unknown")), "iterations": int(stats.get("iter_count", 0)),
            "reason": reason}
#: IPOPT's statuses of a solve a Ctrl-C (:mod:`hepsopt.interrupt`) or its wall-time limit (a sweep's
#: ``--timeout``) stopped: never solved again
INTERRUPTED_STATUSES = ("NonIpopt_Exception_Thrown", "User_Requested_Stop", "Maximum_WallTime_Exceeded",
                        "Maximum_CpuTime_Exceeded")


def run_ipopt(solver_for: Callable[[str], ca.Function], mode: str, ipopt_options: dict[str, Any],
              args: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any], float, np.ndarray]:
    """Solve from ``args`` on the IPOPT instance ``solver_for(mode)``: (its result, its stats with
    ``iter_count`` summed over the attempts and its ``attempts``, each an :func:`attempt_record`; the
    seconds; the primal solution). A solve that fails on
    hepsopt's KKT solver is solved once more from the same start on MUMPS (``mode`` +
    :data:`MUMPS_FALLBACK`): IPOPT's path differs with the solver, and over a 100-point sweep of
    ``paper_transition`` two points that converge on MUMPS failed on hepsopt's solver. A solve a Ctrl-C
    or the time limit stopped is not solved again (:data:`INTERRUPTED_STATUSES`)."""
    t0 = time.perf_counter()
    solver = solver_for(mode)
    with interrupt.quiet_solver_warning():
        res = solver(**args)
    interrupt.check()
    stats = dict(solver.stats())
    attempts = [attempt_record(ipopt_options, mode, stats, "first")]
    if (not stats.get("success") and stats.get("return_status") not in INTERRUPTED_STATUSES
            and linear_solver.serves(ipopt_options)):
        iterations = int(stats.get("iter_count", 0))
        failed = str(stats.get("return_status", "unknown"))
        solver = solver_for(mode + MUMPS_FALLBACK)
        with interrupt.quiet_solver_warning():
            res = solver(**args)
        interrupt.check()
        stats = dict(solver.stats())
        attempts.append(attempt_record(ipopt_options, mode + MUMPS_FALLBACK, stats,
                                       f"retry on MUMPS: {failed} on hepsopt's LDL^T"))
        stats["iter_count"] = int(stats.get("iter_count", 0)) + iterations
    stats["attempts"] = attempts
    elapsed = time.perf_counter() - t0
    return res, stats, elapsed, np.asarray(res["x"]).ravel()


def _interval_kernel(ph: Phase, scheme: Any, m_x: ca.DM, m_u: ca.DM, rows_u: list[int], n_params: int
                     ) -> ca.Function:
    """The rows of one interval of a phase, as one SX function of (x at its K + 1 state nodes, u at its
    K collocation points, its length h, the parameters p, the state scale): the scaled collocation
    defects (nx K), the path rows at the collocation points (K each) and the control-dependent path
    rows ``rows_u`` at the points between (``m_x``/``m_u``: the interpolation to them)."""
    k = scheme.tau.size - 1
    xi = ca.SX.sym("x", ph.nx, k + 1)
    ui = ca.SX.sym("u", ph.nu, k)
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", n_params)
    xsc = ca.SX.sym("xscale", ph.nx)
    defects, path, between = [], [], []
    for j in range(1, k + 1):
        slope = ca.mtimes(xi, ca.DM(scheme.derivative[:, j]))
        defects.append((slope - h * ph.dynamics(xi[:, j], ui[:, j - 1], p)) / xsc)
        if ph.path is not None and ph.path.size1_out(0) > 0:
            path.append(ph.path(xi[:, j], ui[:, j - 1], p))
    if rows_u:
        xb, ub = ca.mtimes(xi, m_x), ca.mtimes(ui, m_u)
        between = [ph.path(xb[:, m], ub[:, m], p)[rows_u] for m in range(xb.shape[1])]
    out = ca.cse(ca.vertcat(*defects, *path, *between))
    n_d, n_p = ph.nx * k, sum(e.numel() for e in path)
    return ca.Function(f"interval_{ph.name}", [xi, ui, h, p, xsc],
                       [out[:n_d], out[n_d:n_d + n_p], out[n_d + n_p:]])


def _control_dependent_rows(phase: Phase) -> list[int]:
    """The rows of a phase's path constraints that depend on its controls."""
    if phase.path is None:
        return []
    x = ca.SX.sym("x", phase.nx)
    u = ca.SX.sym("u", phase.nu)
    g = phase.path(x, u, ca.SX.sym("p", phase.path.size1_in(2)))
    return [i for i in range(g.numel()) if ca.depends_on(g[i], u)]


@dataclass
class Block:
    """One OCP transcribed on its meshes at a parameter expression ``p`` (an MX symbol, or an expression
    of the co-design's design variables): its variables from ``offset`` on, its rows, its Mayer
    objective and regularisation. :class:`Transcription` is one block; the co-design NLP
    (:mod:`hepsopt.ocp.codesign`) strings several together, sharing the design."""

    w: ca.MX
    lbw_si: np.ndarray
    ubw_si: np.ndarray
    slices: list[dict[str, slice]]
    g: list[ca.MX]
    lbg: list[np.ndarray]
    ubg: list[np.ndarray]
    blocks: list[tuple[str, int, int]]
    fractions: list[ca.MX]
    scale_syms: list[ca.MX]
    x0: ca.MX
    xf: ca.MX
    durations: ca.MX
    metric: ca.MX
    regularization: ca.MX
    #: per phase, where its interval kernel's rows and variables sit (:mod:`hepsopt.ocp.derivatives`)
    kernels: list[KernelRows] = field(default_factory=list)


def transcribe(ocp: MultiphaseOCP, meshes: list[Mesh], p: ca.MX, offset: int = 0) -> Block:
    """The LGR transcription of ``ocp`` on ``meshes`` with the OCP's parameters ``p``: see :class:`Block`.
    The interval fractions and the scales (per phase the states' and the duration's) are new MX symbols,
    NLP parameters (:meth:`Transcription.nlp_parameters`)."""
    if len(meshes) != len(ocp.phases):
        raise ValueError("one mesh per phase")
    fraction_syms: list[ca.MX] = []
    scale_syms: list[ca.MX] = []
    w_parts: list[ca.MX] = []
    lbw: list[np.ndarray] = []
    ubw: list[np.ndarray] = []
    g_parts: list[ca.MX] = []
    lbg: list[np.ndarray] = []
    ubg: list[np.ndarray] = []
    slices: list[dict[str, slice]] = []
    constraint_blocks: list[tuple[str, int, int]] = []
    xs, us, ts = [], [], []
    kernels: list[KernelRows] = []

    def add_g(name: str, expr: ca.MX, lo: np.ndarray, hi: np.ndarray) -> int:
        start = sum(part.numel() for part in g_parts)
        g_parts.append(expr)
        lbg.append(np.broadcast_to(lo, (expr.numel(),)).astype(float))
        ubg.append(np.broadcast_to(hi, (expr.numel(),)).astype(float))
        constraint_blocks.append((name, start, start + expr.numel()))
        return start

    for ph, mesh in zip(ocp.phases, meshes, strict=True):
        k = mesh.degree
        n_nodes = mesh.intervals * k + 1
        xsc = ca.MX.sym(f"xscale_{ph.name}", ph.nx)  # NLP parameters: see Transcription.with_scales
        tsc = ca.MX.sym(f"tscale_{ph.name}")
        scale_syms += [xsc, tsc]
        usc = np.asarray(ph.control_scale, dtype=float)
        xv = ca.MX.sym(f"X_{ph.name}", ph.nx, n_nodes)
        uv = ca.MX.sym(f"U_{ph.name}", ph.nu, n_nodes - 1)
        tv = ca.MX.sym(f"T_{ph.name}")
        sl = {}
        for key, sym in (("X", xv), ("U", uv), ("T", tv)):
            sl[key] = slice(offset, offset + sym.numel())
            offset += sym.numel()
            w_parts.append(ca.vec(sym))
        slices.append(sl)
        fractions = ca.MX.sym(f"h_{ph.name}", mesh.intervals)
        fraction_syms.append(fractions)
        # the bounds in SI: divided by the scales at each solve
        lbw += [np.tile(np.asarray(ph.state_lb, float), n_nodes), np.tile(np.asarray(ph.control_lb, float),
                                                                         n_nodes - 1),
                np.array([ph.duration_bounds[0]])]
        ubw += [np.tile(np.asarray(ph.state_ub, float), n_nodes), np.tile(np.asarray(ph.control_ub, float),
                                                                         n_nodes - 1),
                np.array([ph.duration_bounds[1]])]
        x = xv * ca.repmat(xsc, 1, n_nodes)
        u = uv * ca.repmat(ca.DM(usc), 1, n_nodes - 1)
        duration = tv * tsc
        xs.append(x)
        us.append(u)
        ts.append(duration)
        # every row of an interval from one kernel (an SX function with its own common subexpressions),
        # mapped over the intervals; IPOPT's derivatives come from the kernel's own (ocp/derivatives.py),
        # so the NLP is never expanded or differentiated whole (the co-design's still is)
        scheme = radau_scheme(k)
        n = mesh.intervals
        # the points between: the interval's start and the midpoints of its collocation points
        t_c = scheme.tau[1:]
        between = np.concatenate([[0.0], 0.5 * (t_c[:-1] + t_c[1:])])
        m_u = ca.DM(interpolation_matrix(t_c, between).T)
        m_x = ca.DM(interpolation_matrix(scheme.tau, between).T)
        has_path = ph.path is not None and ph.path.size1_out(0) > 0
        # only the rows that depend on the controls between the points: the state polynomial is smooth
        # between the nodes (to the collocation error), so a state-only row (an axle load, the wheel
        # speed) holds there too
        key = ("kernel", ph.name, k)
        if key not in ocp.derivative_cache:  # the kernel depends on the phase and the degree only
            rows_u = _control_dependent_rows(ph) if has_path and k >= 2 else []
            ocp.derivative_cache[key] = (_interval_kernel(ph, scheme, m_x, m_u, rows_u, ocp.n_params), rows_u)
        kernel, rows_u = ocp.derivative_cache[key]
        blocks = ca.horzcat(*[x[:, i * k:i * k + k + 1] for i in range(n)])
        defects, g_path, g_between = kernel.map(n)(blocks, u, (fractions * duration).T, ca.repmat(p, 1, n),
                                                   ca.repmat(xsc, 1, n))
        row_starts: list[int | None] = [add_g(f"{ph.name}.collocation", ca.vec(defects), 0.0, 0.0), None, None]
        # the control polynomial between the collocation points (and extrapolated to the interval's
        # start) within the control bounds too: otherwise the optimiser exploits its overshoot
        lo_u, hi_u = np.asarray(ph.control_lb, float), np.asarray(ph.control_ub, float)
        bounded = [i for i in range(ph.nu)
                   if (np.isfinite(lo_u[i]) or np.isfinite(hi_u[i])) and lo_u[i] < hi_u[i]]
        if k >= 2 and bounded:
            rows = [ca.vec(ca.mtimes(uv[bounded, i * k:i * k + k], m_u)) for i in range(n)]
            reps = between.size * n
            add_g(f"{ph.name}.control_between", ca.vertcat(*rows), np.tile(lo_u[bounded] / usc[bounded], reps),
                  np.tile(hi_u[bounded] / usc[bounded], reps))
        if has_path:
            row_starts[1] = add_g(f"{ph.name}.path", ca.vec(g_path), np.tile(ph.path_lb, n_nodes - 1),
                                  np.tile(ph.path_ub, n_nodes - 1))
            if rows_u:
                # and between the collocation points, on the state and control polynomials: else the
                # optimiser hides a jump of the control inside an interval, where the polynomial's
                # excursion breaks the torque and power limits unseen
                reps = between.size * n
                row_starts[2] = add_g(f"{ph.name}.path_between", ca.vec(g_between),
                                      np.tile(np.asarray(ph.path_lb)[rows_u], reps),
                                      np.tile(np.asarray(ph.path_ub)[rows_u], reps))
        kernels.append(KernelRows(kernel, n, k, ph.nx, ph.nu, sl["X"].start, sl["U"].start, sl["T"].start,
                                  (row_starts[0], row_starts[1], row_starts[2]), usc, xsc, tsc, fractions))
    for kk in range(len(ocp.phases) - 1):
        a, b = ocp.phases[kk], ocp.phases[kk + 1]
        names = ocp.link_names(kk)
        if names:
            ia = [a.state_names.index(n) for n in names]
            ib = [b.state_names.index(n) for n in names]
            scale = scale_syms[2 * kk][ia]
            gap = (xs[kk + 1][ib, 0] - xs[kk][ia, -1]) / scale
            add_g(f"link.{a.name}.{b.name}", gap, 0.0, 0.0)
    x0 = ca.vertcat(*[x[:, 0] for x in xs])
    xf = ca.vertcat(*[x[:, -1] for x in xs])
    durations = ca.vertcat(*ts)
    if ocp.boundary is not None:
        add_g("boundary", ocp.boundary(x0, xf, durations, p), ocp.boundary_lb, ocp.boundary_ub)
    regularization = ca.MX(0.0)
    if ocp.control_regularization > 0.0:
        # r * sum over phases of the quadrature of (u/u_scale)^2 dt / T: picks one of equal optima
        for ph, mesh, u, fractions in zip(ocp.phases, meshes, us, fraction_syms, strict=True):
            weights = ca.kron(fractions, ca.DM(radau_scheme(mesh.degree).quadrature))
            usc = np.asarray(ph.control_scale, dtype=float)
            regularization += ocp.control_regularization * ca.sum2(
                ca.sum1((u / ca.repmat(ca.DM(usc), 1, u.shape[1])) ** 2) * weights.T)
    return Block(w=ca.vertcat(*w_parts), lbw_si=np.concatenate(lbw), ubw_si=np.concatenate(ubw), slices=slices,
                 g=g_parts, lbg=lbg, ubg=ubg, blocks=constraint_blocks, fractions=fraction_syms,
                 scale_syms=scale_syms, x0=x0, xf=xf, durations=durations,
                 metric=ocp.objective(x0, xf, durations, p), regularization=regularization, kernels=kernels)


def w_scale(phases: list[Phase], meshes: list[Mesh], scales: tuple) -> np.ndarray:
    """The scale of every NLP variable of a block (SI = scaled x scale)."""
    parts = []
    for ph, mesh, (xsc, tsc) in zip(phases, meshes, scales, strict=True):
        n_nodes = mesh.intervals * mesh.degree + 1
        parts += [np.tile(xsc, n_nodes), np.tile(np.asarray(ph.control_scale, float), n_nodes - 1), [tsc]]
    return np.concatenate(parts)


def scale_values(scales: tuple) -> list[np.ndarray]:
    """The values of a block's scale parameters (per phase the states' then the duration's)."""
    return [np.concatenate([xsc, [tsc]]) for xsc, tsc in scales]


def pack_guess(phases: list[Phase], slices: list[dict[str, slice]], scales: tuple, guess: Guess,
               w: np.ndarray) -> None:
    """Write a guess (SI) into the scaled NLP vector ``w`` at a block's slices."""
    for ph, sl, x, u, t, (xsc, tsc) in zip(phases, slices, guess.states, guess.controls, guess.durations, scales,
                                           strict=True):
        w[sl["X"]] = (np.asarray(x, float) / xsc[:, None]).ravel(order="F")
        w[sl["U"]] = (np.asarray(u, float) / np.asarray(ph.control_scale, float)[:, None]).ravel(order="F")
        w[sl["T"]] = float(t) / tsc


def unpack_solution(phases: list[Phase], meshes: list[Mesh], slices: list[dict[str, slice]], scales: tuple,
                    w: np.ndarray) -> Solution:
    """The :class:`Solution` (SI units) of a block's part of a scaled NLP vector."""
    out = []
    t_start = 0.0
    for ph, mesh, sl, (xsc, tsc) in zip(phases, meshes, slices, scales, strict=True):
        n_nodes = mesh.intervals * mesh.degree + 1
        x = np.asarray(w[sl["X"]]).reshape((ph.nx, n_nodes), order="F") * xsc[:, None]
        u = np.asarray(w[sl["U"]]).reshape((ph.nu, n_nodes - 1), order="F") * np.asarray(
            ph.control_scale)[:, None]
        duration = float(w[sl["T"]][0]) * tsc
        out.append(PhaseSolution(ph.name, ph.state_names, ph.control_names, mesh.fractions.copy(),
                                 mesh.degree, t_start, duration, x, u))
        t_start += duration
    return Solution(out)


def guess_on(meshes: list[Mesh], solution: Solution) -> Guess:
    """Interpolate a solution (possibly on another mesh) onto the nodes of ``meshes``."""
    states, controls, durations = [], [], []
    for ph_sol, mesh in zip(solution.phases, meshes, strict=True):
        tau = mesh.state_nodes()
        states.append(ph_sol.states_at(tau * ph_sol.duration))
        controls.append(ph_sol.controls_at(tau[1:] * ph_sol.duration))
        durations.append(ph_sol.duration)
    return Guess(states, controls, np.array(durations))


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
        self.g = ca.vertcat(*block.g)
        self.lbg, self.ubg = np.concatenate(block.lbg), np.concatenate(block.ubg)
        p_all = ca.vertcat(p, *block.fractions, *block.scale_syms, osc)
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
        scales (per phase the states' and the duration's, then the objective's)."""
        return np.concatenate([np.asarray(params, float).ravel(), *[m.fractions for m in self.meshes],
                               *scale_values(self.scales), [self.objective_scale]])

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
