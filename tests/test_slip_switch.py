"""The one motor's slip switch as a free phase boundary (``slip_switch = free``, issue 30): on one phase the switch
sits on a mesh break (the one moved onto the envelope law's jump) and the optimum depends on it; split at free
boundaries the optimiser places the switch, finds a faster climb of the same physics, and the answer converges with
the mesh."""

import dataclasses

import numpy as np
import pytest

from hepsopt.egress import EgressSolver
from hepsopt.egress.split import join_phases
from hepsopt.ocp.solution import PhaseSolution
from hepsopt.problems import load_problem

POINT = {"slipway_angle_deg": 8.0, "friction": 0.6}


def _solve(name, values, slip_switch, tolerance=None):
    base = load_problem(name)
    problem = base.with_values(values)
    if tolerance is not None:
        problem = dataclasses.replace(problem, mesh={**problem.mesh, "tolerance": tolerance})
    solver = EgressSolver(problem, problem.options().replace(slip_switch=slip_switch))
    return solver.solve(problem.vehicle(None), problem)


def test_joining_two_phases_keeps_each_ones_polynomials():
    rng = np.random.default_rng(3)
    k = 3

    def phase(t0, duration, n):
        x = rng.normal(size=(2, n * k + 1))
        return PhaseSolution("p", ("a", "b"), ("u",), np.full(n, 1.0 / n), k, t0, duration, x,
                             rng.normal(size=(1, n * k)))

    a = phase(0.0, 1.5, 3)
    b = phase(1.5, 0.7, 2)
    b.x[:, 0] = a.x[:, -1]  # the linkage
    j = join_phases(a, b)
    ta, tb = np.linspace(0.0, 1.5, 7), np.linspace(0.01, 0.7, 5)
    assert np.allclose(j.states_at(ta), a.states_at(ta), atol=1e-12)
    assert np.allclose(j.states_at(1.5 + tb), b.states_at(tb), atol=1e-12)
    assert np.allclose(j.controls_at(1.5 + tb), b.controls_at(tb), atol=1e-12)
    assert j.duration == pytest.approx(2.2) and j.fractions.size == 5


def test_a_free_switch_is_a_faster_verified_climb_on_the_problems_phases():
    """paper_transition at 8 deg, mu 0.6: the envelope law's slip jumps twice in the transition (the switch from the
    propeller's speed to the envelope's corner, and the clutch locking); with the switches free the optimum is 0.1 %
    faster than with them on the mesh breaks, verified by simulation, and handed back on the problem's two phases."""
    pinned = _solve("paper_transition", POINT, "mesh")
    free = _solve("paper_transition", POINT, "free")
    assert free.final_time_s < pinned.final_time_s * (1 - 5e-4)
    assert free.verification["max_rel_error"] < 1e-5
    assert [ph.name for ph in free.solution.phases] == ["transition", "land"] and len(free.outputs) == 2
    split = free.extras["split"]
    assert split["phase"] == "transition" and len(split["switch_s_m"]) == 2
    s_end = free.solution.phases[0].x[0, -1]
    assert all(0.0 < s < s_end for s in split["switch_s_m"])
    s = np.concatenate([o["s"] for o in free.outputs])
    assert np.all(np.diff(s) >= -1e-9)  # one climb, its distance monotone across the joined parts


def test_a_warm_start_takes_the_free_switch_too():
    """A warm start (``solve(warm=True)``, ``doe --warm-start``) would skip the envelope law the switches are found
    from and solve the pinned switch: with ``slip_switch = free`` every solve starts cold, so a warm solve is the
    cold one."""
    base = load_problem("paper_transition")
    problem = base.with_values(POINT)
    solver = EgressSolver(problem, problem.options().replace(slip_switch="free"))
    cold = solver.solve(problem.vehicle(None), problem)
    again = solver.solve(problem.vehicle(None), problem.with_values({"friction": 0.6}), warm=True)
    assert again.final_time_s == cold.final_time_s and "split" in again.extras


def test_without_a_jump_the_option_changes_nothing():
    """Two motors have no wheel clutch to switch: ``slip_switch = free`` leaves the solve as it is."""
    base = load_problem("paper_transition")
    problem = base.with_values(POINT)
    options = problem.options().replace(drivetrain="two_motors")
    a = EgressSolver(problem, options).solve(problem.vehicle(None), problem)
    b = EgressSolver(problem, options.replace(slip_switch="free")).solve(problem.vehicle(None), problem)
    assert a.final_time_s == b.final_time_s and "split" not in b.extras


@pytest.mark.slow
def test_the_free_switch_converges_with_the_mesh_and_the_pinned_one_does_not():
    """Refined to a collocation error of 1e-8 instead of 1e-6, the free switch's climb moves by 1.1e-5 of itself;
    the pinned switch's stays 0.1 % slower than the free one's at either tolerance: its bias is the switch's place,
    which no refinement moves, not the discretisation."""
    free6 = _solve("paper_transition", POINT, "free")
    free8 = _solve("paper_transition", POINT, "free", tolerance=1e-8)
    pinned8 = _solve("paper_transition", POINT, "mesh", tolerance=1e-8)
    assert abs(free8.final_time_s / free6.final_time_s - 1) < 3e-5
    assert pinned8.final_time_s > free8.final_time_s * (1 + 5e-4)
