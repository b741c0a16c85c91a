"""A second method for the minimum-time egress: the pointwise maximum-acceleration allocation.

Along a one-dimensional path with s' = v, v' = a(s, v, u) and static limits on u, the control that
maximises a at every (s, v) reaches every s at the highest speed any control can (comparison of the
ODEs v dv/ds = a), so integrating it forward gives the minimum time. At each right-hand side the
free control is searched on a grid zoomed five times (afloat the propeller's torque; aground, with one
motor, the wheel clutch's slip, which sets the motor's speed and the propeller's torque), the wheel torque
set to the largest the one envelope and the traction limit leave; the optimiser must come out no faster
and not much slower.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.physics.model_vehicle import effective_vehicle
from hepsopt.problems import load_problem

GRID, ZOOMS = 41, 5


def _allocations(mp, x, knob, p, veh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per value of the free knob, the controls with the largest push the limits leave, the acceleration (-inf
    where a limit is broken) and xdot. One motor: afloat the knob is the propeller's torque (the wheels are
    declutched); aground it is the wheel clutch's slip, which sets the motor's speed and with it the propeller's
    torque, and the wheels take the largest torque the one envelope at that speed and the traction limit leave."""
    xs = np.tile(np.asarray(x, float)[:, None], knob.size)
    zero = 0.0 * knob
    tol = 1 + 1e-12
    if mp.name == "water":
        u = np.vstack([zero, knob, zero])
        y = dict(zip(mp.output_names, np.asarray(mp.outputs(xs, u, p)), strict=True))
        feasible = ((knob <= veh.max_torque_nm * tol) & (knob * y["omega_motor"] <= veh.peak_power_W * tol)
                    & (y["omega_motor"] <= veh.max_speed_rad_s * tol))
    else:
        y = dict(zip(mp.output_names, np.asarray(mp.outputs(xs, np.vstack([zero, zero, knob]), p)), strict=True))
        omega, t_prop = y["omega_motor"], y["T_prop"]
        envelope = np.minimum(veh.max_torque_nm, veh.peak_power_W / np.maximum(omega, 1e-3))
        grip = y["F_traction_max"] * veh.wheel_radius_m / (veh.wheel_gear_ratio * veh.driveline_efficiency)
        t_wheel = np.minimum(envelope - t_prop, grip)
        feasible = (t_wheel >= 0.0) & (omega <= veh.max_speed_rad_s * tol)
        u = np.vstack([np.maximum(t_wheel, 0.0), zero, knob])
    xdot = np.asarray(mp.ocp.dynamics(xs, u, p))
    return u, np.where(feasible, xdot[1], -np.inf), xdot


def _best_acceleration(mp, x, p, veh) -> np.ndarray:
    """xdot under the best allocation at state x: the knob by a grid zoomed 5 times, since the best is often at
    a kink where the binding limit changes (afloat the propeller's torque up to T_max; aground the slip up to
    the top speed, on the ramp too, where the propeller still dips until it is clear of the water)."""
    lo = 0.0
    if mp.name == "water":
        hi = veh.max_torque_nm
    else:
        hi = max(veh.max_speed_rad_s - x[1] * veh.wheel_gear_ratio / veh.wheel_radius_m, 0.0)
    top = hi
    best = None
    for _ in range(ZOOMS):
        knob = np.linspace(lo, hi, GRID)
        _, acc, xdot = _allocations(mp, x, knob, p, veh)
        i = int(np.argmax(acc))
        best = xdot[:, i]
        step = knob[1] - knob[0]
        lo, hi = max(knob[i] - step, 0.0), min(knob[i] + step, top)
    return best


def pointwise_min_time(problem) -> float:
    solver = EgressSolver(problem)
    p = parameter_vector(problem.vehicle(), problem)
    veh = effective_vehicle(problem.vehicle(), solver.options)  # the consistent model's gears and water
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
def test_min_time_transition_is_near_the_pointwise_optimum(reference):
    """One motor: on the slipway the best slip of the wheel clutch jumps, where the propeller's push at its own
    speed falls below the push at the envelope's corner (full torque and full power at once), from the
    propeller's speed to the corner's. A collocation control is continuous inside an interval, so the jump sits
    at an interval boundary, which the first mesh puts where the envelope law's slip jumps and the refinement,
    warm-started, keeps: on the shipped [10, 4] mesh the optimiser is 1.1e-3 slower than the pointwise optimum
    (measured; 2.2e-3 with a uniform first mesh), never faster, and never slower than the envelope law."""
    problem = load_problem("paper_transition")
    res = EgressSolver(problem).solve(problem.vehicle())
    assert res.final_time_s >= reference * (1 - 2e-6)
    assert res.final_time_s <= reference * (1 + 1.5e-3)
    assert res.final_time_s <= res.envelope_time_s * (1 + 1e-6)
    assert reference < res.envelope_time_s  # the law tries a few motor speeds; the pointwise search all of them


@pytest.mark.slow
def test_a_first_mesh_that_resolves_the_slip_jump_closes_the_gap(reference, tmp_path):
    """From a first mesh of [40, 6] intervals and with ``corner_resolution`` (the intervals where a limit or a
    control bound starts or stops binding halved down to 0.5 % of the phase) the optimiser still sits 1.0e-3
    above the pointwise optimum (measured), never below it: the jump stays where the first mesh put it, at the
    envelope law's jump, and no refinement moves a boundary (a free switching time, a phase of its own, does: the
    last test)."""
    text = (Path(__file__).parents[1] / "problems" / "paper_transition.toml").read_text()
    assert "max_intervals = 80" in text and "intervals = [10, 4]" in text
    path = tmp_path / "corners.toml"
    path.write_text(text.replace("max_intervals = 80", "max_intervals = 160\ncorner_resolution = 5e-3")
                    .replace("intervals = [10, 4]", "intervals = [40, 6]"))
    problem = load_problem(str(path))
    res = EgressSolver(problem).solve(problem.vehicle())
    assert res.passes[0].corners > 0 and len(res.passes) > 1
    assert res.verification["max_rel_error"] < 1e-4
    assert res.final_time_s >= reference * (1 - 2e-6)
    assert res.final_time_s <= reference * (1 + 1.5e-3)


@pytest.mark.slow
def test_a_free_slip_switch_closes_the_gap(reference):
    """``slip_switch = free``: the transition split at each jump of the envelope law's slip into phases whose
    boundaries the optimiser places. The optimum comes within 1.7e-5 of the pointwise optimum (measured; the pinned
    switch's 1.1e-3, above), never below it, verified by simulation; the switch moves from the envelope law's jump
    (0.377 m up the ramp) to 0.342 m."""
    problem = load_problem("paper_transition")
    solver = EgressSolver(problem, problem.options().replace(slip_switch="free"))
    res = solver.solve(problem.vehicle())
    assert res.final_time_s >= reference * (1 - 2e-6)
    assert res.final_time_s <= reference * (1 + 5e-5)
    assert res.verification["max_rel_error"] < 1e-5
    split = res.extras["split"]
    assert split["switch_s_m"][0] < split["envelope_jump_s_m"][0]
