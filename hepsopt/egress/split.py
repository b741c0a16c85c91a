"""The one motor's slip switch as a free phase boundary (``slip_switch = free``): the split twin's part of
:class:`~hepsopt.egress.solver.EgressSolver`.

With one motor the optimal wheel-clutch slip jumps where the propeller's push at its own speed falls below the push
at the envelope's corner (tests/test_pointwise_optimum.py): the control is discontinuous at a time the optimiser
should choose. On one phase the collocation keeps the branch each interval starts on, so the jump sits on a mesh
break and the answer depends on which; the first mesh puts a break at the envelope law's jump (``slip_switch =
mesh``). Here the phase is two phases instead, their boundary a free distance, each part's control smooth: the
optimiser places the switch, and the answer converges with the mesh. The solution is handed back as one phase
(the two parts' meshes joined), so everything downstream sees the problem's phases.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..ocp.solution import PhaseSolution, Solution
from .result import SLIP_JUMP_RAD_S, EnvelopeRun, SolveResult


def join_phases(a: PhaseSolution, b: PhaseSolution) -> PhaseSolution:
    """Two consecutive phases of the same states as one: the meshes joined at their boundary (b's first node is a's
    last, by the linkage), the controls as they are (each interval keeps its own)."""
    duration = a.duration + b.duration
    fractions = np.concatenate([a.fractions * a.duration, b.fractions * b.duration]) / duration
    return PhaseSolution(a.name, a.state_names, a.control_names, fractions, a.degree, a.t_start, duration,
                         np.hstack([a.x, b.x[:, 1:]]), np.hstack([a.u, b.u]))


def joined(sol: Solution, k: int, cuts: int) -> Solution:
    """``sol`` with its phases ``k`` to ``k + cuts`` joined into one (:func:`join_phases`)."""
    phases = list(sol.phases)
    one = phases[k]
    for part in phases[k + 1:k + cuts + 1]:
        one = join_phases(one, part)
    return Solution([*phases[:k], one, *phases[k + cuts + 1:]])


class SplitMixin:
    """The split twin's part of the solver (``self`` is an :class:`~hepsopt.egress.solver.EgressSolver`)."""

    def slip_jumps(self: Any, run: EnvelopeRun, p: np.ndarray) -> list[tuple[int, float]]:
        """Where the envelope law's wheel-clutch slip jumps (more than :data:`SLIP_JUMP_RAD_S` between two
        samples): (phase index, distance s in m) of each jump."""
        jumps = []
        for k, traj in enumerate(run.trajectories):
            if traj.t.size < 2:
                continue
            x = np.vstack([traj.states[n] for n in self.states])
            slip = np.asarray(self.phases[k].policy(x, p))[2]
            for j in np.flatnonzero(np.abs(np.diff(slip)) > SLIP_JUMP_RAD_S):
                jumps.append((k, float(0.5 * (traj.s[j] + traj.s[j + 1]))))
        return jumps

    def _split_solve(self: Any, vehicle: Any, problem: Any, p: np.ndarray, verify: bool, refine: bool,
                     on_outputs: Callable[[list[dict[str, np.ndarray]]], None] | None, k: int, s_jumps: list[float],
                     timing: dict[str, Any], t_start: float) -> SolveResult:
        """Solve on the twin whose phase ``k`` is split at free boundaries (starting at the envelope law's jumps
        ``s_jumps``), and finish on this solver's phases with the parts joined (outputs, verification, record)."""
        key = (k, len(s_jumps))
        twin = self._splitters.get(key)
        if twin is None:
            twin = type(self)(self.problem, self.options, self.time_limit_s, self.thermal_bound, split=key)
            self._splitters[key] = twin
        twin.split_s = list(s_jumps)
        res = twin._solve(vehicle, problem, False, False, refine, None, None, None, None)
        for name in ("build_s", "solve_s", "refine_s", "guess_s"):  # the twin's work added to this solve's
            timing[name] = timing.get(name, 0.0) + res.timing.get(name, 0.0)
        timing["iterations"] = res.iterations
        sol = joined(res.solution, k, len(s_jumps))
        parts = res.solution.phases[k:k + len(s_jumps)]
        extras = {"split": {"phase": self.phase_names[k], "switch_s_m": [float(ph.x[0, -1]) for ph in parts],
                            "switch_t_s": [float(ph.t_start + ph.duration) for ph in parts],
                            "envelope_jump_s_m": list(s_jumps)},
                  "split_result": res}
        result = self._finish(vehicle, problem, p, res.nlp, sol, res.extras.get("envelope"), res.passes, timing,
                              res.collocation_error, res.extras.get("transcription"), res.extras.get("base_nlp"),
                              verify, on_outputs, t_start, extras)
        result.solver = res.solver
        return result
