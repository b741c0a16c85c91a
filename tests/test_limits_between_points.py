"""The verification's check of the path limits along the polynomials, between the NLP's points."""

import numpy as np
import pytest

from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.ocp.collocation import radau_scheme
from hepsopt.ocp.refine import LIMIT_CHECK_POINTS
from hepsopt.ocp.solution import PhaseSolution, Solution
from hepsopt.problems import load_problem


def _one_interval(solver: EgressSolver, p: np.ndarray, wheel_torque: np.ndarray) -> Solution:
    """The ramp phase of ``paper_transition`` as one interval of degree 3 crawling up at 0.2 m/s, with
    the wheel torque given at the three Radau points, the propeller idle and the wheel clutch locked."""
    tau = radau_scheme(3).tau
    duration = 0.5
    x = np.vstack([1.0 + 0.2 * duration * tau, np.full(4, 0.2), 100.0 * tau])
    u = np.vstack([wheel_torque, np.zeros(3), np.zeros(3)])
    land = PhaseSolution("land", solver.states, ("T_wheel", "T_prop", "omega_slip"), np.array([1.0]), 3, 0.0,
                         duration, x, u)
    return Solution([land])


def test_a_torque_parabola_over_the_limit_between_the_points_is_found_to_its_peak():
    """T_wheel(tau) = T_max + A - B (tau - 0.5)^2 at the Radau points: the degree-2 control polynomial is
    that parabola, at the limit or below it at every Radau point but A over it at tau = 0.5 (one of the
    41 check times); the check reports A N*m at t = 0.25 s, relative A / T_max."""
    problem = load_problem("paper_transition")
    vehicle = problem.vehicle()
    solver = EgressSolver(problem)
    solver.phases = solver.phases[1:]  # the ramp alone
    p = parameter_vector(vehicle, problem)
    t_max, a, b = vehicle.max_torque_nm, 1.0, 60.0
    tau = radau_scheme(3).tau[1:]
    torque = t_max + a - b * (tau - 0.5) ** 2
    assert np.all(torque <= t_max + 1e-9) and 0.5 in np.linspace(0, 1, LIMIT_CHECK_POINTS)
    entries = {e["limit"]: e for e in solver.limits_between_points(_one_interval(solver, p, torque), p)}
    # (the freewheeling propeller adds at most 1e-7 N*m to the motor's torque: the smoothing of max(n_m, n_0))
    assert entries["torque"]["excess"] == pytest.approx(a, abs=1e-6)
    assert entries["torque"]["unit"] == "N*m"
    assert entries["torque"]["relative"] == pytest.approx(a / t_max, rel=1e-6)
    assert entries["torque"]["t_s"] == pytest.approx(0.25, abs=1e-12)
    # the power at 0.2 m/s stays far below the peak: a margin, negative, of P_max - T omega
    omega = 0.2 * vehicle.wheel_gear_ratio / vehicle.wheel_radius_m
    assert entries["power"]["excess"] == pytest.approx((t_max + a) * omega - vehicle.peak_power_W, rel=1e-6)
    # a torque within the limit everywhere: the least margin, negative, at the parabola's peak
    inside = t_max - 1.0 - b * (tau - 0.5) ** 2
    entries = {e["limit"]: e for e in solver.limits_between_points(_one_interval(solver, p, inside), p)}
    assert entries["torque"]["excess"] == pytest.approx(-1.0, abs=1e-6)
