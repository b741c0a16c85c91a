"""LGR collocation of a :class:`~hepsopt.ocp.problem.MultiphaseOCP` on its meshes: the interval kernels, the NLP's
variables, constraints and bounds (:func:`transcribe`), and the scaled packing of a guess and unpacking of a
solution."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .collocation import interpolation_matrix, radau_scheme
from .derivatives import KernelRows
from .problem import Guess, Mesh, MultiphaseOCP, Phase
from .solution import PhaseSolution, Solution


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
    #: the NLP parameter that weighs the control regularisation (its value is the weight itself, default the
    #: OCP's ``control_regularization``: :meth:`Transcription.with_regularization`)
    regularization_weight: ca.MX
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
    weight = ca.MX.sym("regularization_weight")  # an NLP parameter: the solve's homotopy lowers it on one NLP
    if ocp.control_regularization > 0.0:
        # r * sum over phases of the quadrature of (u/u_scale)^2 dt / T: picks one of equal optima
        for ph, mesh, u, fractions in zip(ocp.phases, meshes, us, fraction_syms, strict=True):
            weights = ca.kron(fractions, ca.DM(radau_scheme(mesh.degree).quadrature))
            usc = np.asarray(ph.control_scale, dtype=float)
            regularization += weight * ca.sum2(
                ca.sum1((u / ca.repmat(ca.DM(usc), 1, u.shape[1])) ** 2) * weights.T)
    return Block(w=ca.vertcat(*w_parts), lbw_si=np.concatenate(lbw), ubw_si=np.concatenate(ubw), slices=slices,
                 g=g_parts, lbg=lbg, ubg=ubg, blocks=constraint_blocks, fractions=fraction_syms,
                 scale_syms=scale_syms, x0=x0, xf=xf, durations=durations,
                 metric=ocp.objective(x0, xf, durations, p), regularization=regularization, kernels=kernels,
                 regularization_weight=weight)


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
