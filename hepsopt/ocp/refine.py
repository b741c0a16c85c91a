"""Collocation error and mesh refinement.

The error of an interval is the largest difference between its state polynomial and an accurate
integration (scipy DOP853, rtol 1e-11) of the dynamics from the interval's start state under the
interval's control polynomial, relative to the largest magnitude the state takes in the phase.
Refinement splits each interval whose error exceeds the tolerance into
``ceil((error/tol)^(1/(K+1)))`` (2 to 4) equal parts, since the error of degree-K collocation falls as
h^(K+1); the NLP is rebuilt on the new mesh and warm-started from the interpolated solution.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .multiphase import Mesh, MultiphaseOCP, NLPResult, Transcription
from .solution import PhaseSolution, Solution


def phase_errors(dynamics: Callable[[np.ndarray, np.ndarray], np.ndarray], sol: PhaseSolution,
                 state_floor: np.ndarray, samples: int = 6) -> np.ndarray:
    """Relative collocation error of every interval of a solved phase.

    ``dynamics(x, u) -> xdot`` with the parameters bound; ``state_floor`` the smallest magnitude used
    to make a state's error relative (its scale).
    """
    denom = np.maximum(np.abs(sol.x).max(axis=1), state_floor)
    b = sol.breaks
    errors = np.zeros(sol.fractions.size)
    for i in range(sol.fractions.size):
        t0, t1 = b[i], b[i + 1]
        if t1 <= t0:
            continue
        x0 = sol.x[:, i * sol.degree]

        def f(t: float, x: np.ndarray) -> np.ndarray:
            return dynamics(x, sol.controls_at(np.array([t]))[:, 0])

        t_eval = np.linspace(t0, t1, samples)
        res = solve_ivp(f, (t0, t1), x0, method="DOP853", rtol=1e-11, atol=1e-12 * denom, t_eval=t_eval)
        if not res.success or res.y.shape[1] != samples:
            errors[i] = np.inf
            continue
        poly = sol.states_at(t_eval)
        errors[i] = float(np.max(np.abs(res.y - poly) / denom[:, None]))
    return errors


def refined_mesh(mesh: Mesh, errors: np.ndarray, tol: float, max_intervals: int) -> Mesh:
    """Split every interval whose error exceeds ``tol``; at most ``max_intervals`` intervals."""
    parts: list[float] = []
    budget = max_intervals - mesh.intervals
    order = np.argsort(-errors)
    splits = np.ones(mesh.intervals, dtype=int)
    for i in order:
        if errors[i] <= tol or budget <= 0:
            continue
        ratio = errors[i] / tol if np.isfinite(errors[i]) else 1e6
        n = int(min(4, max(2, math.ceil(ratio ** (1.0 / (mesh.degree + 1))))))
        n = min(n, budget + 1)
        splits[i] = n
        budget -= n - 1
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


def solve_refined(ocp: MultiphaseOCP, meshes: list[Mesh], params: np.ndarray, guess: object,
                  dynamics_for: Callable[[int], Callable[[np.ndarray, np.ndarray], np.ndarray]],
                  tol: float = 1e-6, max_passes: int = 6, max_intervals: int = 120,
                  ipopt_options: dict | None = None,
                  transcription: Transcription | None = None
                  ) -> tuple[Transcription, NLPResult, list[RefinementPass], list[np.ndarray]]:
    """Solve, estimate the collocation error, refine and re-solve until the error is below ``tol``.

    ``dynamics_for(k)`` gives phase k's numeric ``xdot(x, u)`` at ``params``. Returns the final
    transcription (its solver reusable), the final result, the passes and the final interval errors.
    Stops early if a solve fails (the caller inspects ``result.success``).
    """
    passes: list[RefinementPass] = []
    current = transcription if transcription is not None else Transcription(ocp, meshes, ipopt_options)
    build_s = current.build_s if transcription is None else 0.0
    result = current.solve(params, guess)  # type: ignore[arg-type]
    errs: list[np.ndarray] = []
    for index in range(max_passes + 1):
        errs = [phase_errors(dynamics_for(k), ph, np.asarray(ocp.phases[k].state_scale, float) * 1e-3)
                for k, ph in enumerate(result.solution.phases)]
        worst = [float(e.max()) for e in errs]
        passes.append(RefinementPass(index, [m.intervals for m in current.meshes], max(worst), worst,
                                     result.iterations, result.status, build_s, result.solve_s))
        if not result.success or max(worst) <= tol or index == max_passes:
            break
        new_meshes = [refined_mesh(m, e, tol, max_intervals) for m, e in zip(current.meshes, errs, strict=True)]
        if all(n.intervals == m.intervals for n, m in zip(new_meshes, current.meshes, strict=True)):
            break
        previous: Solution = result.solution
        current = Transcription(ocp, new_meshes, ipopt_options)
        build_s = current.build_s
        result = current.solve(params, previous, primal=True)
    return current, result, passes, errs
