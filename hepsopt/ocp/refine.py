"""Collocation error and mesh refinement.

The error of an interval is the largest difference between its state polynomial and the integral
of the dynamics along the state and control polynomials from the interval's start state (Gauss
quadrature of a higher degree than the collocation's), relative to the largest magnitude the state
takes in the phase.
Refinement splits each interval whose error exceeds the tolerance into
``ceil((error/tol)^(1/(K+1)))`` (2 to 4) equal parts, since the error of degree-K collocation falls as
h^(K+1); the NLP is rebuilt on the new mesh and warm-started from the interpolated solution.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .collocation import lagrange_basis
from .multiphase import Mesh, MultiphaseOCP, NLPResult, Phase, Transcription
from .solution import PhaseSolution, Solution

if TYPE_CHECKING:
    from .follow import StartBook


@functools.lru_cache(maxsize=16)
def _gauss_integration(points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes g on [0, 1], weights w, and Q with ``integral_0^g_q f = sum_m Q[q, m] f(g_m)``
    (exact for polynomials of degree < ``points``)."""
    x, w = np.polynomial.legendre.leggauss(points)
    g, w = 0.5 * (x + 1.0), 0.5 * w
    q = np.zeros((points, points))
    for m in range(points):
        integral = lagrange_basis(g, m).integ()
        q[:, m] = integral(g) - integral(0.0)
    return g, w, q


def phase_errors(dynamics: Callable[[np.ndarray, np.ndarray], np.ndarray], sol: PhaseSolution,
                 state_floor: np.ndarray, extra_points: int = 3) -> np.ndarray:
    """Relative collocation error of every interval of a solved phase.

    On each interval the dynamics are evaluated along the state and control polynomials at K + 3
    Gauss-Legendre points and integrated from the interval's start state by Gauss quadrature (exact
    to a degree three above the collocation's); the error is the largest difference between that
    integral and the state polynomial, at the Gauss points and at the interval's end, relative to the
    largest magnitude the state takes in the phase (at least ``state_floor``). All intervals are
    evaluated in one batched call of ``dynamics(X, U) -> Xdot`` (arrays of shape (n, points)).
    """
    denom = np.maximum(np.abs(sol.x).max(axis=1), state_floor)
    b = sol.breaks
    h = np.diff(b)
    n_int = h.size
    g, w, q = _gauss_integration(sol.degree + extra_points)
    t = (b[:-1, None] + h[:, None] * g[None, :]).ravel()
    x_at = sol.states_at(t)
    x_poly = x_at.reshape(-1, n_int, g.size)
    f = np.asarray(dynamics(x_at, sol.controls_at(t)), float).reshape(-1, n_int, g.size)
    x0 = sol.x[:, ::sol.degree][:, :n_int]
    x_int = x0[:, :, None] + h[None, :, None] * np.einsum("inm,qm->inq", f, q)
    x_end = x0 + h[None, :] * np.einsum("inm,m->in", f, w)
    poly_end = sol.x[:, sol.degree::sol.degree][:, :n_int]
    err = np.maximum(np.max(np.abs(x_int - x_poly), axis=2), np.abs(x_end - poly_end)) / denom[:, None]
    err = np.where(np.isfinite(err), err, np.inf)
    return np.where(h > 0.0, err.max(axis=0), 0.0)


#: growth of the interval counts a refinement may arrive at (each count the last times 1.5, rounded up)
LADDER_GROWTH = 1.5


def ladder_count(needed: int, base: int, cap: int) -> int:
    """The smallest count of the ladder ``base, ceil(1.5 base), ...`` that holds ``needed`` intervals,
    at most ``cap``. Refinement pads every mesh to such a count, so the meshes of a sweep have only a
    few shapes and each shape's NLP is built once (the interval lengths are NLP parameters)."""
    count = max(int(base), 1)
    while count < needed and count < cap:
        count = max(count + 1, math.ceil(LADDER_GROWTH * count))
    return int(min(max(count, needed), cap))


def refined_mesh(mesh: Mesh, errors: np.ndarray, tol: float, max_intervals: int, base: int | None = None,
                 split: np.ndarray | None = None) -> Mesh:
    """Split every interval whose error exceeds ``tol``, and halve those ``split`` marks; at most
    ``max_intervals`` intervals.

    An interval is split into ``ceil((error/tol)^(1/(K+1)))`` (2 to 4) equal parts. With ``base`` (the
    phase's initial count) the total is then padded up to :func:`ladder_count`: one more part at a
    time goes to the interval whose parts have the largest predicted error, error / parts^(K+1). The
    marked intervals (corners of the control, see :func:`corner_intervals`) are split in two on top,
    unpadded: padding them would spread parts where the error does not ask for them.
    """
    budget = max_intervals - mesh.intervals
    order = np.argsort(-errors)
    splits = np.ones(mesh.intervals, dtype=int)
    finite = np.where(np.isfinite(errors), errors, 1e6 * tol)
    for i in order:
        if errors[i] <= tol or budget <= 0:
            continue
        n = int(min(4, max(2, math.ceil((finite[i] / tol) ** (1.0 / (mesh.degree + 1))))))
        n = min(n, budget + 1)
        splits[i] = n
        budget -= n - 1
    if base is not None and splits.sum() > mesh.intervals:
        target = ladder_count(int(splits.sum()), base, max(max_intervals, mesh.intervals))
        while splits.sum() < target:
            predicted = finite / splits.astype(float) ** (mesh.degree + 1)
            splits[int(np.argmax(predicted))] += 1
    if split is not None:
        for i in np.flatnonzero(np.asarray(split, dtype=bool) & (splits == 1)):
            if splits.sum() < max_intervals:
                splits[i] = 2
    parts: list[float] = []
    for frac, n in zip(mesh.fractions, splits, strict=True):
        parts += [frac / n] * n
    return Mesh(np.array(parts), mesh.degree)


@dataclass
class RefinementPass:
    """What one pass of mesh refinement did."""

    index: int
    intervals: list[int]
    max_error: float
    phase_errors: list[float]
    iterations: int
    status: str
    build_s: float
    solve_s: float
    corners: int = 0
    #: intervals whose polynomials pass a path bound between the NLP's points (:func:`limit_intervals`)
    over_limits: int = 0
    #: the IPOPT attempts of the pass (:func:`hepsopt.ocp.ipopt.attempt_record`), retries included
    attempts: list[dict] = field(default_factory=list)
    #: the weight of the control regularisation the pass solved at (:meth:`Transcription.with_regularization`)
    regularization: float = 0.0


#: the times per interval at which the path rows are checked along the polynomials, between the NLP's
#: points (both ends included)
LIMIT_CHECK_POINTS = 41


def path_excess(phase: Phase, sol: PhaseSolution, params: np.ndarray, points: int = LIMIT_CHECK_POINTS
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How far each path row of a solved phase goes past its bounds along every interval's own state and
    control polynomials (:meth:`PhaseSolution.on_intervals`), where the NLP enforces them only at its
    points: the excess over the upper bound or under the lower one, in the row's own (scaled) units,
    negative where the row keeps within (its margin), of shape (rows, intervals, points); with the local
    times (intervals, points) and the states (nx, intervals, points) it was sampled at."""
    t, x, u = sol.on_intervals(points)
    if phase.path is None or phase.path.size1_out(0) == 0:
        return np.zeros((0, *t.shape)), t, x
    g = np.asarray(phase.path(x.reshape(x.shape[0], -1), u.reshape(u.shape[0], -1), params))
    lo, hi = np.asarray(phase.path_lb, float)[:, None], np.asarray(phase.path_ub, float)[:, None]
    with np.errstate(invalid="ignore"):
        excess = np.fmax(np.where(np.isfinite(hi), g - hi, -np.inf), np.where(np.isfinite(lo), lo - g, -np.inf))
    return excess.reshape(-1, *t.shape), t, x


def limit_intervals(transcription: Transcription, result: NLPResult, params: np.ndarray, tolerance: float
                    ) -> list[np.ndarray]:
    """Per phase, the intervals where a path row passes its bound by more than ``tolerance`` (scaled
    row units) between the NLP's points (:func:`path_excess`): there the optimiser has used the
    polynomials' excursion, which a shorter interval, following the control more closely, leaves
    less room for."""
    out = []
    for ph, sol in zip(transcription.ocp.phases, result.solution.phases, strict=True):
        excess, _, _ = path_excess(ph, sol, params)
        out.append(excess.max(axis=(0, 2)) > tolerance if excess.size else np.zeros(sol.fractions.size, bool))
    return out


#: a path constraint or control bound counts as active within this much of its limit (scaled units)
ACTIVE_TOL = 1e-6


def corner_intervals(transcription: Transcription, result: NLPResult, params: np.ndarray,
                     resolution: float) -> list[np.ndarray]:
    """Per phase, the intervals longer than ``resolution`` (a fraction of the phase) that hold a
    corner of the optimal control: a path constraint or a control bound active at some of their
    collocation points and not at others, or active on one side of a break and not the other.

    The collocation error does not see a corner (the integration is right where the control is not
    quite optimal): a degree-(K-1) control polynomial cannot turn it, and a jump of the control must
    sit on a break, so these are what mesh refinement leaves of the optimality gap.
    """
    g = transcription.constraint_values(result.w, params)
    out = []
    for ph, mesh, sol in zip(transcription.ocp.phases, transcription.meshes, result.solution.phases, strict=True):
        k, n = mesh.degree, mesh.intervals
        active = []
        if f"{ph.name}.path" in g:
            values = g[f"{ph.name}.path"].reshape((len(ph.path_ub), n * k), order="F")
            active.append(values > np.asarray(ph.path_ub, float)[:, None] - ACTIVE_TOL)
        lo, hi = np.asarray(ph.control_lb, float), np.asarray(ph.control_ub, float)
        free = lo < hi
        scale = np.asarray(ph.control_scale, float)[:, None]
        active.append(((sol.u - lo[:, None]) / scale < ACTIVE_TOL)[free])
        active.append(((hi[:, None] - sol.u) / scale < ACTIVE_TOL)[free])
        act = np.vstack(active).reshape(-1, n, k)
        flag = (act.any(axis=2) & ~act.all(axis=2)).any(axis=0)
        across = (act[:, :-1, -1] != act[:, 1:, 0]).any(axis=0)
        flag[:-1] |= across
        flag[1:] |= across
        out.append(flag & (mesh.fractions > resolution))
    return out


class TranscriptionCache:
    """Built NLPs by mesh shape, least recently used first out.

    The interval lengths are NLP parameters (:meth:`Transcription.on`), so a refinement that arrives
    at a shape seen before (at this parameter value or a neighbouring one) reuses its NLP instead of
    rebuilding it.
    """

    def __init__(self, ocp: MultiphaseOCP, ipopt_options: dict | None = None, size: int = 24):
        self.ocp, self.ipopt_options, self.size = ocp, ipopt_options, size
        self._items: dict[tuple, Transcription] = {}
        self.hits = self.misses = 0

    def add(self, transcription: Transcription) -> None:
        """Keep an NLP built elsewhere (the initial mesh's)."""
        self._items[Transcription.shape(transcription.meshes)] = transcription

    def get(self, meshes: list[Mesh]) -> tuple[Transcription, float]:
        """The NLP on ``meshes`` and the seconds spent building it (0 when its shape was cached)."""
        k = Transcription.shape(meshes)
        if k in self._items:
            self.hits += 1
            self._items[k] = self._items.pop(k)  # most recently used last
            return self._items[k].on(meshes), 0.0
        self.misses += 1
        tr = Transcription(self.ocp, meshes, self.ipopt_options)
        self._items[k] = tr
        while len(self._items) > self.size:
            old = next(iter(self._items))
            del self._items[old]
        return tr, tr.build_s


def solve_refined(ocp: MultiphaseOCP, meshes: list[Mesh], params: np.ndarray, guess: object,
                  tol: float = 1e-6, max_passes: int = 6, max_intervals: int = 120,
                  ipopt_options: dict | None = None, transcription: Transcription | None = None,
                  result: NLPResult | None = None, cache: TranscriptionCache | None = None,
                  corner_resolution: float = 0.0, limit_tolerance: float = 0.0, book: StartBook | None = None,
                  ) -> tuple[Transcription, NLPResult, list[RefinementPass], list[np.ndarray]]:
    """Solve, estimate the collocation error, refine and re-solve until the error is below ``tol``.

    ``corner_resolution`` > 0: also split the intervals that hold a corner of the control
    (:func:`corner_intervals`) until they are shorter than that fraction of their phase.
    ``limit_tolerance`` > 0: also halve the intervals whose polynomials pass a path bound by more than
    that (scaled row units) between the NLP's points (:func:`limit_intervals`).

    ``transcription``: an NLP already built on ``meshes`` (reused); ``result``: its solution at
    ``params`` (then the first solve is skipped). ``cache``: reuse the NLPs of mesh shapes met before
    (the base counts are ``meshes``' intervals: every refined mesh is padded to a ladder count, so a
    sweep meets only a few shapes). Each new mesh starts from the previous pass's solution interpolated
    onto it, in IPOPT's default mode: fewer iterations than the small-barrier primal mode (25 against
    313 from the optimum of ``paper_transition``), and fewer than from the last solution on the same
    shape at a neighbouring parameter with its multipliers (7.4 s against 11.7 s of IPOPT over 12 points
    of a sweep). A pass whose solve fails is solved once more from the same start without IPOPT's NLP
    scaling (``unscaled``; its iterations and time include the failed attempt's). The meshes depend only
    on the solutions, so the same problem at the same parameters refines the same way whatever the start
    (where the NLP has one optimum). Returns the final transcription (its solver reusable), the final
    result, the passes and the final interval errors. Stops early if a solve fails (the caller inspects
    ``result.success``). ``book``: record every pass's NLP there, and start each new mesh from its neighbour's
    NLP on that mesh where it has one (:meth:`StartBook.start`; a failed start solved once more the default way).
    """
    passes: list[RefinementPass] = []
    if cache is None:  # a cache for this call only: every new mesh is built
        cache = TranscriptionCache(ocp, ipopt_options)
    current = transcription if transcription is not None else Transcription(ocp, meshes, ipopt_options)
    build_s = current.build_s if transcription is None else 0.0
    if result is None:
        result = current.solve(params, guess)  # type: ignore[arg-type]
    errs: list[np.ndarray] = []
    for index in range(max_passes + 1):
        errs = [interval_errors(ocp, k, ph, params, current.scales[k][0])
                for k, ph in enumerate(result.solution.phases)]
        worst = [float(e.max()) for e in errs]
        corners = (corner_intervals(current, result, params, corner_resolution) if corner_resolution > 0
                   and result.success else [np.zeros(m.intervals, dtype=bool) for m in current.meshes])
        n_corners = int(sum(c.sum() for c in corners))
        over = (limit_intervals(current, result, params, limit_tolerance) if limit_tolerance > 0 and result.success
                else [np.zeros(m.intervals, dtype=bool) for m in current.meshes])
        n_over = int(sum(o.sum() for o in over))
        passes.append(RefinementPass(index, [m.intervals for m in current.meshes], max(worst), worst,
                                     result.iterations, result.status, build_s, result.solve_s, n_corners, n_over,
                                     list(result.attempts), current.regularization))
        if not result.success or (max(worst) <= tol and n_corners == 0 and n_over == 0) or index == max_passes:
            break
        new_meshes = [refined_mesh(m, e, tol, max_intervals, base.intervals, c | o)
                      for m, e, base, c, o in zip(current.meshes, errs, meshes, corners, over, strict=True)]
        if all(n.intervals == m.intervals for n, m in zip(new_meshes, current.meshes, strict=True)):
            break
        previous: Solution = result.solution
        scaled, build_s = cache.get(new_meshes)
        # the point's scales and regularisation weight, not the cache's
        current = scaled.with_scales(current.scales, current.objective_scale).with_regularization(
            current.regularization)
        start = book.start(current) if book is not None else None
        if start is not None:
            result = current.solve(params, None, warm_from=start)
            if result.success:
                book.followed += 1  # type: ignore[union-attr]
            else:
                result = after_retry(result, current.solve(params, previous),
                                     f"retry from the previous pass: {result.status}")
        else:
            result = current.solve(params, previous)
        if not result.success:
            # IPOPT's path from a start this close to the optimum is fragile (a difference of 1e-9 in the
            # start decides between 48 iterations and its restoration phase failing): once more, unscaled
            failed = result
            result = after_retry(failed, current.solve(params, previous, mode="unscaled"),
                                 f"retry unscaled: {failed.status}")
        if book is not None:
            book.record(current, result)
    return current, result, passes, errs


def retried(attempts: list[dict], reason: str) -> list[dict]:
    """``attempts`` of a retry, the first marked with the retry's ``reason``."""
    return [{**a, "reason": reason} if i == 0 else a for i, a in enumerate(attempts)]


def after_retry(failed: NLPResult, result: NLPResult, reason: str) -> NLPResult:
    """``result``, the solve that retried ``failed``, counting both: their iterations and seconds, and every attempt
    (the retry's first marked with its ``reason``)."""
    result.iterations += failed.iterations
    result.solve_s += failed.solve_s
    result.attempts = [*failed.attempts, *retried(result.attempts, reason)]
    return result


def interval_errors(ocp: MultiphaseOCP, k: int, sol: PhaseSolution, params: np.ndarray,
                    state_scale: np.ndarray | None = None) -> np.ndarray:
    """:func:`phase_errors` of phase ``k`` of ``ocp`` at the parameters ``params``; the error is relative
    to the state's size, floored at 1e-3 ``state_scale`` (default: the phase's)."""
    ph = ocp.phases[k]
    scale = np.asarray(ph.state_scale if state_scale is None else state_scale, float)
    return phase_errors(lambda x, u: ph.dynamics(x, u, params), sol, scale * 1e-3)
