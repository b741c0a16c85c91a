"""A solve that follows its neighbour's (``EgressSolver.solve(follow=...)``, ``doe --warm-start``): each NLP starts
from the neighbour's NLP on the same mesh, and the answer is the cold solve's (issue 30)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from hepsopt.doe.executors import execute
from hepsopt.egress import EgressSolver
from hepsopt.ocp.follow import FOLLOW_BREAKS, StartBook
from hepsopt.ocp.problem import Mesh
from hepsopt.problems import load_problem


def _chain(angles: list[float]) -> list[tuple[object, object]]:
    """(cold result, followed result) at each angle of ``paper_transition`` at mu 0.6, each followed solve from
    the previous followed one."""
    base = load_problem("paper_transition").with_values({"friction": 0.6})
    cold, warm = EgressSolver(base), EgressSolver(base)
    out, prev = [], None
    for angle in angles:
        problem = base.with_values({"slipway_angle_deg": angle})
        vehicle = problem.vehicle()
        c = cold.solve(vehicle, problem)
        prev = warm.solve(vehicle, problem, follow=prev)
        out.append((c, prev))
    return out


@pytest.fixture(scope="module")
def chain() -> list[tuple[object, object]]:
    return _chain([8.0, 8.25, 8.5])


def test_a_followed_solve_is_the_cold_solve_in_fewer_iterations(chain):
    """Along 8 -> 8.25 -> 8.5 deg the followed solves start some of their NLPs from the neighbour's and end on
    the cold solves' optima (measured 1.4e-8 s apart, the cold solve's own IPOPT tolerance) in fewer IPOPT
    iterations (measured 83 against 200); the first has no neighbour and is the cold solve, bitwise."""
    (c0, w0), *rest = chain
    assert w0.final_time_s == c0.final_time_s and w0.extras["start_book"].followed == 0
    for c, w in rest:
        book = w.extras["start_book"]
        assert book.followed >= 1 and book.solved >= 2
        assert book.neighbour is None  # let go after the solve: a chain of books would keep every point alive
        assert w.objective == pytest.approx(c.objective, rel=1e-7)
        assert w.verification["max_rel_error"] < 1e-4
    assert sum(w.iterations for _, w in rest) < sum(c.iterations for c, _ in rest)


def test_a_start_is_the_neighbours_solution_in_si_and_only_on_a_near_mesh(chain):
    """The start of an NLP is the neighbour's solution on that NLP's mesh, its variables rescaled to this NLP's
    scales (the same SI values); an NLP whose breaks are further than FOLLOW_BREAKS from every one of the
    neighbour's, or of another shape, gets none."""
    _, done = chain[0]
    tr = done.extras["transcription"]
    book = StartBook(done.extras["start_book"])
    same = book.start(tr)
    assert same is not None
    np.testing.assert_allclose(same.w, np.clip(done.nlp.w, tr.lbw, tr.ubw), rtol=1e-15, atol=0)
    assert same.lam_g is done.nlp.lam_g
    rescaled = tr.with_scales([(2.0 * x, 1.5 * t) for x, t in tr.scales], tr.objective_scale)
    start = book.start(rescaled)
    si_before, si_after = done.nlp.w * tr._w_scale(), start.w * rescaled._w_scale()
    inside = (start.w > rescaled.lbw) & (start.w < rescaled.ubw)
    assert inside.mean() > 0.5
    np.testing.assert_allclose(si_after[inside], si_before[inside], rtol=1e-12)

    def moved(shift: float) -> list[Mesh]:
        meshes = [Mesh(m.fractions.copy(), m.degree) for m in tr.meshes]
        breaks = meshes[0].breaks.copy()
        i = int(np.argmax(np.diff(breaks[:-1]) + np.diff(breaks[1:])))  # the break between the longest pair
        breaks[i + 1] += shift
        meshes[0] = Mesh(np.diff(breaks), meshes[0].degree)
        return meshes

    assert book.start(tr.on(moved(0.5 * FOLLOW_BREAKS))) is not None
    assert book.start(tr.on(moved(1.5 * FOLLOW_BREAKS))) is None
    assert StartBook().start(tr) is None


def _where(task: int) -> tuple[int, int]:
    return task, os.getpid()


def test_a_path_runs_in_one_stretch_per_worker_in_order():
    """``execute(chains=True)``: the path cut into one contiguous stretch per process, each run in order there
    (a process that is done takes the last tasks of the longest stretch left, walking it backwards)."""
    tasks = [(i,) for i in range(12)]
    done = list(execute(_where, tasks, workers=2, chains=True))
    assert sorted(t for t, _ in done) == list(range(12))
    by_pid: dict[int, list[int]] = {}
    for t, pid in done:
        by_pid.setdefault(pid, []).append(t)
    assert len(by_pid) == 2
    for order in by_pid.values():
        assert order[0] in (0, 6)  # the start of its own stretch
        k = 1
        while k < len(order) and order[k] == order[k - 1] + 1:
            k += 1
        stolen = order[k:]  # after its own stretch, the other's last tasks, backwards
        assert stolen == sorted(stolen, reverse=True) and all(t > order[0] + 5 or t < order[0] for t in stolen)
