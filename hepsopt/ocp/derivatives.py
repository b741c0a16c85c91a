"""The NLP's first and second derivatives assembled from per-interval kernel derivatives.

Every collocation defect and path row of a phase comes from one small SX kernel, mapped over the
mesh intervals (:func:`hepsopt.ocp.transcribe.transcribe`). Asking CasADi for the Jacobian and the
Hessian of the Lagrangian of the whole NLP means expanding it to one SX graph of about 10^5
instructions and differentiating that graph twice: 1.6 s per mesh shape for ``min_time_egress``'s
final mesh, most of the cost of a solve. The derivatives of one interval are the same function at
every interval, so here they are computed once per phase and degree, as SX functions of the
interval's own variables (its states, controls and the phase duration) and mapped over the
intervals; a constant scatter (a permutation for the Jacobian, a sparse sum for the Hessian, where
intervals share a boundary state or the duration) puts their nonzeros where the NLP's are. The rows
that are not kernel rows (the control polynomial's bounds, the linkages, the boundary conditions)
and the objective are few and small: they are expanded and differentiated as one SX function.

The result is the same Jacobian and Hessian (tested against CasADi's own to rounding) built in a
few tens of milliseconds, independent of the number of intervals; IPOPT gets them as its
``jac_g``, ``grad_f`` and ``hess_lag`` functions. The interval functions are evaluated compiled
when the kernel cache holds them (:mod:`hepsopt.ocp.compiled`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from . import compiled


@dataclass
class KernelRows:
    """Where one phase's interval kernel sits in an NLP.

    ``kernel(x, u, h, p, xsc) -> (defects, path, between)`` (SI states ``x`` (nx, K+1), controls ``u``
    (nu, K), interval length ``h`` s, OCP parameters, state scales); ``intervals`` copies. The NLP's
    variables: the scaled states of node ``c`` at ``x_start + c nx``, the scaled controls of point ``c``
    at ``u_start + c nu``, the scaled duration at ``t_index``; ``row_starts``: the first NLP row of each
    of the kernel's three outputs (None where the output is empty). ``xsc``, ``tsc``, ``fractions``:
    the NLP parameter symbols of the state scales, the duration scale and the interval fractions."""

    kernel: ca.Function
    intervals: int
    degree: int
    nx: int
    nu: int
    x_start: int
    u_start: int
    t_index: int
    row_starts: tuple[int | None, int | None, int | None]
    control_scale: np.ndarray
    xsc: ca.MX
    tsc: ca.MX
    fractions: ca.MX

    @property
    def n_local(self) -> int:
        """Variables of one interval: states at K + 1 nodes, controls at K points, the duration."""
        return self.nx * (self.degree + 1) + self.nu * self.degree + 1

    def local_variables(self) -> np.ndarray:
        """NLP variable indices of every interval's local variables, shape (n_local, intervals)."""
        k, nx, nu = self.degree, self.nx, self.nu
        cols = []
        for i in range(self.intervals):
            xi = self.x_start + np.arange(i * k * nx, (i * k + k + 1) * nx)
            ui = self.u_start + np.arange(i * k * nu, (i * k + k) * nu)
            cols.append(np.concatenate([xi, ui, [self.t_index]]))
        return np.stack(cols, axis=1)

    def output_sizes(self) -> list[int]:
        """Rows of one interval in each of the kernel's three outputs."""
        return [int(self.kernel.size1_out(j)) for j in range(3)]

    def local_rows(self) -> np.ndarray:
        """NLP row indices of every interval's rows (the three outputs stacked), shape (rows, intervals)."""
        parts = []
        for start, size in zip(self.row_starts, self.output_sizes(), strict=True):
            if size == 0:
                continue
            assert start is not None
            parts.append(start + np.arange(size)[:, None] + size * np.arange(self.intervals)[None, :])
        return np.vstack(parts) if parts else np.zeros((0, self.intervals), dtype=int)


@dataclass
class _LocalDerivatives:
    """A kernel's Jacobian and Hessian-of-Lagrangian nonzeros as SX functions of (z, q[, lam])."""

    jacobian: ca.Function
    hessian: ca.Function
    jac_rows: np.ndarray
    jac_cols: np.ndarray
    hess_rows: np.ndarray
    hess_cols: np.ndarray


#: this module's own source, in every kernel-cache key: a change to how the derivatives are built
#: (their variables' order, their nonzeros) makes new files instead of loading stale ones
_SOURCE_DIGEST = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


def _nonzeros(expr: ca.SX) -> ca.SX:
    """The nonzeros of a sparse SX matrix as a column, in CasADi's (column-major) order."""
    nz = expr.nonzeros()
    return ca.vertcat(*nz) if nz else ca.SX(0, 1)


def local_derivatives(use: KernelRows, n_params: int) -> _LocalDerivatives:
    """The derivatives of one interval's rows with respect to its scaled local variables ``z``, with the
    parameters ``q = (p, xsc, tsc, fraction)``: compiled from the kernel cache when it holds them
    (:mod:`hepsopt.ocp.compiled`), else built as SX functions and queued for compiling."""
    name = use.kernel.name()
    key = None if compiled.cache_dir() is None else compiled.cache_key(
        _SOURCE_DIGEST, use.kernel.serialize(), str(n_params), repr(tuple(float(c) for c in use.control_scale)),
        str(use.nx), str(use.nu), str(use.degree))
    jac_f, hess_f, arrays = (compiled.load(f"{name}_jac", key), compiled.load(f"{name}_hess", key),
                             compiled.load_arrays(key))
    if jac_f is not None and hess_f is not None and arrays is not None:
        return _LocalDerivatives(jac_f, hess_f, arrays["jac_rows"], arrays["jac_cols"], arrays["hess_rows"],
                                 arrays["hess_cols"])
    k, nx, nu = use.degree, use.nx, use.nu
    z = ca.SX.sym("z", use.n_local)
    q = ca.SX.sym("q", n_params + nx + 2)
    p, xsc, tsc, frac = q[:n_params], q[n_params:n_params + nx], q[n_params + nx], q[n_params + nx + 1]
    x = ca.reshape(z[:nx * (k + 1)], nx, k + 1) * ca.repmat(xsc, 1, k + 1)
    u = ca.reshape(z[nx * (k + 1):nx * (k + 1) + nu * k], nu, k) * ca.repmat(ca.DM(use.control_scale), 1, k)
    h = frac * z[-1] * tsc
    rows = ca.vertcat(*use.kernel(x, u, h, p, xsc))
    lam = ca.SX.sym("lam", rows.numel())
    jac = ca.jacobian(rows, z)
    hess = ca.triu(ca.hessian(ca.dot(lam, rows), z)[0])
    jr, jc = jac.sparsity().get_triplet()
    hr, hc = hess.sparsity().get_triplet()
    # no ca.cse here: CasADi's AD already shares the subexpressions (cse removes 2.5 % of the
    # instructions, and costs 0.1 s of the first build of min_time_egress)
    local = _LocalDerivatives(
        ca.Function(f"{name}_jac", [z, q], [_nonzeros(jac)]),
        ca.Function(f"{name}_hess", [z, q, lam], [_nonzeros(hess)]),
        np.asarray(jr, int), np.asarray(jc, int), np.asarray(hr, int), np.asarray(hc, int))
    compiled.save_arrays(key, jac_rows=local.jac_rows, jac_cols=local.jac_cols, hess_rows=local.hess_rows,
                         hess_cols=local.hess_cols)
    compiled.schedule(local.jacobian, key)
    compiled.schedule(local.hessian, key)
    return local


def _sparse(nrow: int, ncol: int, rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, np.ndarray]:
    """The sparsity of triplets (duplicates merged) and, per triplet, the index of its nonzero."""
    keys = cols.astype(np.int64) * nrow + rows.astype(np.int64)
    unique, position = np.unique(keys, return_inverse=True)
    sp = ca.Sparsity.triplet(nrow, ncol, (unique % nrow).astype(int).tolist(), (unique // nrow).astype(int).tolist())
    return sp, position


def derivative_functions(w: ca.MX, p_all: ca.MX, p: ca.MX, f: ca.MX, g_parts: list[ca.MX], uses: list[KernelRows],
                         n_params: int, cache: dict | None = None) -> dict[str, ca.Function]:
    """IPOPT's ``grad_f``, ``jac_g`` and ``hess_lag`` for the NLP ``min f(w, p_all) s.t. g(w, p_all)``,
    ``g`` the blocks ``g_parts`` stacked, whose kernel rows are ``uses`` (``p``: the OCP parameters
    inside ``p_all``); every block is all kernel rows or none. ``cache``: kernel derivatives by (kernel
    name, degree), kept between NLPs of other mesh shapes."""
    g = ca.vertcat(*g_parts)
    nw, ng = int(w.numel()), int(g.numel())
    kernel_rows = np.zeros(ng, dtype=bool)
    jac_parts: list[ca.MX] = []
    hess_parts: list[ca.MX] = []
    jr: list[np.ndarray] = []
    jc: list[np.ndarray] = []
    hr: list[np.ndarray] = []
    hc: list[np.ndarray] = []
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    for use in uses:
        key = (use.kernel.name(), use.degree, use.nu, tuple(use.control_scale))
        if cache is not None and key in cache:
            local = cache[key]
        else:
            local = local_derivatives(use, n_params)
            if cache is not None:
                cache[key] = local
        n = use.intervals
        zi = use.local_variables()
        ri = use.local_rows()
        kernel_rows[ri.ravel()] = True
        z = ca.reshape(w[zi.ravel(order="F").tolist()], use.n_local, n)
        q = ca.vertcat(ca.repmat(p, 1, n), ca.repmat(use.xsc, 1, n), ca.repmat(use.tsc, 1, n), use.fractions.T)
        lam = ca.reshape(lam_g[ri.ravel(order="F").tolist()], ri.shape[0], n)
        jac_parts.append(ca.vec(local.jacobian.map(n)(z, q)))
        hess_parts.append(ca.vec(local.hessian.map(n)(z, q, lam)))
        jr.append(ri[local.jac_rows].ravel(order="F"))
        jc.append(zi[local.jac_cols].ravel(order="F"))
        a, b = zi[local.hess_rows], zi[local.hess_cols]
        hr.append(np.minimum(a, b).ravel(order="F"))
        hc.append(np.maximum(a, b).ravel(order="F"))
    # the rest: small, expanded and differentiated as one SX function
    rest = np.flatnonzero(~kernel_rows)
    starts = np.cumsum([0] + [int(part.numel()) for part in g_parts])
    rest_parts = []
    for part, a, b in zip(g_parts, starts[:-1], starts[1:], strict=True):
        if not kernel_rows[a:b].any():
            rest_parts.append(part)  # the block itself: slicing g would expand the kernels' graph too
        elif not kernel_rows[a:b].all():
            raise ValueError("a constraint block mixes kernel rows and others")
    g_rest = ca.vertcat(*rest_parts) if rest_parts else ca.MX(0, 1)
    ws, ps = ca.SX.sym("w", nw), ca.SX.sym("p", int(p_all.numel()))
    f_s, g_s = ca.Function("rest", [w, p_all], [f, g_rest]).expand()(ws, ps)
    lam_rest = ca.SX.sym("lam", rest.size)
    grad_s = ca.gradient(f_s, ws)
    jac_s = ca.jacobian(g_s, ws)
    lf = ca.SX.sym("lam_f")
    hess_s = ca.triu(ca.hessian(lf * f_s + ca.dot(lam_rest, g_s), ws)[0])
    jac_rest = ca.Function("rest_jac", [ws, ps], [_nonzeros(jac_s)])(w, p_all)
    hess_rest = ca.Function("rest_hess", [ws, ps, lf, lam_rest], [_nonzeros(hess_s)])(
        w, p_all, lam_f, lam_g[rest.tolist()] if rest.size else ca.MX(0, 1))
    r, c = jac_s.sparsity().get_triplet()
    jr.append(rest[np.asarray(r, int)])
    jc.append(np.asarray(c, int))
    r, c = hess_s.sparsity().get_triplet()
    hr.append(np.asarray(r, int))
    hc.append(np.asarray(c, int))
    jac_parts.append(jac_rest)
    hess_parts.append(hess_rest)
    # the Jacobian: every (row, column) belongs to one interval or to the rest, so a permutation
    jsp, jpos = _sparse(ng, nw, np.concatenate(jr), np.concatenate(jc))
    if jsp.nnz() != jpos.size:
        raise RuntimeError("kernel Jacobian entries overlap: a row counted twice")
    order = np.empty_like(jpos)
    order[jpos] = np.arange(jpos.size)
    jac_nz = ca.vertcat(*jac_parts)[order.tolist()]
    # the Hessian: intervals share boundary states and the duration, so a sum
    hsp, hpos = _sparse(nw, nw, np.concatenate(hr), np.concatenate(hc))
    scatter = ca.DM(ca.Sparsity.triplet(hsp.nnz(), hpos.size, hpos.tolist(), list(range(hpos.size))), 1.0)
    hess_nz = ca.mtimes(scatter, ca.vertcat(*hess_parts))
    grad_f = ca.Function("grad_f", [ws, ps], [f_s, grad_s], ["x", "p"], ["f", "grad_f_x"])
    return {
        "grad_f": grad_f,
        "jac_g": ca.Function("jac_g", [w, p_all], [g, ca.MX(jsp, jac_nz)], ["x", "p"], ["g", "jac_g_x"]),
        "hess_lag": ca.Function("hess_lag", [w, p_all, lam_f, lam_g], [ca.MX(hsp, hess_nz)],
                                ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
    }


def structured_options(derivatives: dict[str, Any]) -> dict[str, Any]:
    """nlpsol options that hand IPOPT these derivatives (the NLP itself stays MX: not expanded)."""
    return {**derivatives, "expand": False, "calc_lam_p": False}
