"""A second method for the minimum-time egress: the pointwise maximum-acceleration allocation.

Along a one-dimensional path with s' = v, v' = a(s, v, u) and static limits on u, the control that
maximises a at every (s, v) reaches every s at the highest speed any control can (comparison of the
ODEs v dv/ds = a), so integrating it forward gives the minimum time. At each right-hand side the
propeller torque is searched on a grid (with a parabola through the best three), the wheel torque set
to the largest the torque, power and traction limits leave; the optimiser must come out no faster and
not much slower.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.problems import load_problem

GRID, ZOOMS = 41, 5


def _allocations(mp, x, t_p, p, veh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per T_prop: the controls [T_wheel, T_prop] with the largest wheel torque the limits leave, the
    acceleration (-inf where a limit is broken) and xdot."""
    xs = np.tile(np.asarray(x, float)[:, None], t_p.size)
    y = dict(zip(mp.output_names, np.asarray(mp.outputs(xs, np.vstack([0 * t_p, t_p]), p)), strict=True))
    cap = np.minimum(veh.max_torque_nm - t_p, (veh.peak_power_W - t_p * y["omega_prop"]) / y["omega_wheel"])
    if mp.name == "water":
        cap = 0.0 * t_p
    else:
        cap = np.minimum(cap, y["F_traction_max"] * veh.wheel_radius_m
                         / (veh.wheel_gear_ratio * veh.driveline_efficiency))
    u = np.vstack([np.maximum(cap, 0.0), t_p])
    xdot = np.asarray(mp.ocp.dynamics(xs, u, p))
    tol = 1 + 1e-12
    feasible = ((u[0] + t_p <= veh.max_torque_nm * tol)
                & (u[0] * y["omega_wheel"] + t_p * y["omega_prop"] <= veh.peak_power_W * tol)
                & (y["omega_prop"] <= veh.max_speed_rad_s * tol) & (y["omega_wheel"] <= veh.max_speed_rad_s * tol))
    return u, np.where(feasible, xdot[1], -np.inf), xdot


def _best_acceleration(mp, x, p, veh) -> np.ndarray:
    """xdot under the best allocation at state x: the propeller torque by a grid zoomed 5 times
    (resolution 63 N*m / 40^5), since the best is often at a kink where the binding limit changes; on the ramp
    too, where the propeller still dips until it is clear of the water."""
    lo, hi = 0.0, veh.max_torque_nm
    best = None
    for _ in range(ZOOMS):
        t_p = np.linspace(lo, hi, GRID)
        _, acc, xdot = _allocations(mp, x, t_p, p, veh)
        i = int(np.argmax(acc))
        best = xdot[:, i]
        step = t_p[1] - t_p[0]
        lo, hi = max(t_p[i] - step, 0.0), min(t_p[i] + step, veh.max_torque_nm)
    return best


def pointwise_min_time(problem) -> float:
    solver = EgressSolver(problem)
    veh = problem.vehicle()
    p = parameter_vector(veh, problem)
    start, ends = solver._start_end(p)
    x0 = np.array([float(start), problem.parameters["start_speed_m_s"], 0.0])
    total = 0.0
    for mp, s_end in zip(solver.phases, ends, strict=True):
        def f(t, x, mp=mp):
            return _best_acceleration(mp, np.array([x[0], max(x[1], 1e-6), x[2]]), p, veh)

        def reach(t, x, s_end=float(s_end)):
            return x[0] - s_end
        reach.terminal = True
        sol = solve_ivp(f, (0.0, 100.0), x0, method="RK45", rtol=1e-10, atol=1e-12, events=reach, max_step=0.01)
        total += float(sol.t_events[0][0])
        x0 = sol.y_events[0][0]
    return total


@pytest.fixture(scope="module")
def reference() -> float:
    return pointwise_min_time(load_problem("paper_transition"))


@pytest.mark.slow
def test_min_time_transition_is_within_2e4_of_the_pointwise_optimum(reference):
    problem = load_problem("paper_transition")
    res = EgressSolver(problem).solve(problem.vehicle())
    # no faster than the best any control can do; slower by what the control polynomials lose at the two
    # corners of the optimal control (traction handing over to power, the switch to wheels only): 5e-5
    assert res.final_time_s >= reference * (1 - 2e-6)
    assert res.final_time_s == pytest.approx(reference, rel=2e-4)
    assert reference < res.envelope_time_s * (1 - 0.01)  # the paper's envelope law is 1.8 % slower


@pytest.mark.slow
def test_refining_the_corners_of_the_control_closes_the_gap(reference, tmp_path):
    """With ``corner_resolution`` the intervals where a limit starts or stops binding are halved until
    they are shorter than 0.5 % of the phase: the optimiser comes within 5e-6 of the pointwise optimum
    (measured 1.0e-6, against 3.4e-5 without), and still not below it; the last of the 6 passes may still mark
    corners (the traction limit's onset at the toe moves with every mesh)."""
    text = (Path(__file__).parents[1] / "problems" / "paper_transition.toml").read_text()
    assert "max_intervals = 80" in text
    path = tmp_path / "corners.toml"
    path.write_text(text.replace("max_intervals = 80", "max_intervals = 160\ncorner_resolution = 5e-3"))
    problem = load_problem(str(path))
    res = EgressSolver(problem).solve(problem.vehicle())
    assert res.passes[0].corners > 0 and len(res.passes) > 2
    assert res.verification["max_rel_error"] < 1e-4
    assert res.final_time_s >= reference * (1 - 2e-6)
    assert res.final_time_s == pytest.approx(reference, rel=5e-6)
