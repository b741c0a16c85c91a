"""The simulator against closed forms and against energy conservation."""

import math

import numpy as np
import pytest

from hepsopt.physics.options import CONSISTENT
from hepsopt.simulate import simulate

DEG = math.pi / 180


def _trapz(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def test_constant_force_land_run_matches_tanh_solution(vehicle, consistent_vehicle):
    # below base speed the wheel force is the torque cap: dv/dt = (A - c v^2)/M, v = sqrt(A/c) tanh(t sqrt(A c)/M),
    # through the consistent model's gears (0.975 a stage, two stages)
    assert consistent_vehicle.driveline_efficiency == pytest.approx(0.975**2, rel=1e-15)
    tr = simulate("land", vehicle, CONSISTENT, t_end=1.5)
    vehicle = consistent_vehicle
    force = (vehicle.driveline_efficiency * vehicle.wheel_gear_ratio * vehicle.max_torque_nm / vehicle.wheel_radius_m)
    base_speed = vehicle.driveline_efficiency * vehicle.peak_power_W / force
    assert tr.v[-1] < base_speed
    a_net = force - vehicle.rolling_coefficient * vehicle.weight_N
    c = 0.5 * vehicle.air_density_kg_m3 * vehicle.drag_area_m2
    m_eff = vehicle.rotating_mass_factor * vehicle.mass_kg
    exact = math.sqrt(a_net / c) * np.tanh(tr.t * math.sqrt(a_net * c) / m_eff)
    assert np.max(np.abs(tr.v - exact)) < 1e-8


@pytest.mark.parametrize("grade_deg", [0.0, 8.0])
def test_land_energy_bookkeeping(vehicle, grade_deg):
    """Work done by traction = kinetic (with rotating masses) + potential energy gained + dissipated."""
    tr = simulate("land", vehicle, CONSISTENT, angle_rad=grade_deg * DEG, t_end=25.0, n_out=6000)
    work = tr.states["W_prop"][-1]
    kinetic = 0.5 * vehicle.rotating_mass_factor * vehicle.mass_kg * tr.v[-1] ** 2
    potential = vehicle.weight_N * math.sin(grade_deg * DEG) * tr.s[-1]
    dissipated = _trapz(tr.outputs["P_dissipated"], tr.t)
    assert work == pytest.approx(kinetic + potential + dissipated, rel=1e-6)


def test_transition_energy_bookkeeping(vehicle):
    """On the slipway the potential term is the work against (G - B) sin(theta); wheels and propeller push."""
    from hepsopt.paper import transition_law

    theta = 10 * DEG
    tr = simulate("transition", vehicle, CONSISTENT, angle_rad=theta, v0=0.5, s_end=2.391, t_end=30.0, n_out=8000,
                  control=transition_law(vehicle, CONSISTENT, theta))
    assert tr.outputs["thrust"].max() > 100.0 and tr.outputs["F_wheel"].max() > 100.0
    assert tr.status == "distance"
    work = tr.states["W_prop"][-1]
    kinetic = 0.5 * vehicle.rotating_mass_factor * vehicle.mass_kg * (tr.v[-1] ** 2 - 0.5**2)
    potential = _trapz(tr.outputs["P_grade"], tr.t)
    dissipated = _trapz(tr.outputs["P_dissipated"], tr.t)
    assert work == pytest.approx(kinetic + potential + dissipated, rel=1e-5)
    # with the hull out of the water the potential term is m g sin(theta) per metre
    assert tr.events["t_emerged"] < tr.t[-1]


def test_events_distance_speed_and_stall(vehicle):
    tr = simulate("land", vehicle, CONSISTENT, s_end=100.0, t_end=100.0)
    assert tr.status == "distance" and tr.s[-1] == pytest.approx(100.0, abs=1e-8)
    tr = simulate("land", vehicle, CONSISTENT, v_target=10.0, t_end=100.0)
    assert tr.status == "target_speed" and tr.v[-1] == pytest.approx(10.0, abs=1e-8)
    # consistent model: 860 kg cannot climb 20 deg with the ~1570 N wheel-force cap (1650 N with the paper's 0.9995
    # driveline; REPRODUCTION.md sec. 4), even with the propeller pushing while it is immersed: it stalls 0.30 m up
    from hepsopt.paper import transition_law

    tr = simulate("transition", vehicle, CONSISTENT, angle_rad=20 * DEG, v0=0.5, s_end=2.391, t_end=30.0,
                  control=transition_law(vehicle, CONSISTENT, 20 * DEG))
    assert tr.status == "stalled" and 0.2 < tr.s[-1] < 2.391
    grade_force = vehicle.weight_N * (math.sin(20 * DEG) + vehicle.slipway_rolling_coefficient * math.cos(20 * DEG))
    assert tr.outputs["F_wheel"].max() < grade_force


def test_replaying_a_control_function_equals_the_envelope(vehicle):
    env = simulate("land", vehicle, CONSISTENT, t_end=10.0)
    from hepsopt.simulate import parameter_vector, phase_functions

    _, env_f, _, _, _ = phase_functions("land", CONSISTENT)
    p = parameter_vector(vehicle, 0.0)
    # the envelope by hepsopt.integrate, the callback by scipy's DOP853: two methods to rtol 1e-9
    again = simulate("land", vehicle, CONSISTENT, t_end=10.0, control=lambda t, x: np.asarray(env_f(x, p)).ravel())
    assert again.v[-1] == pytest.approx(env.v[-1], rel=1e-8)


def test_a_casadi_control_law_equals_the_same_law_as_a_callback(vehicle):
    """The fused ControlLaw path (one CasADi call per Dormand-Prince step) integrates the same law as the
    Python callback (scipy's DOP853), on the slipway with its emergence event: two methods, tight
    tolerances, the same trajectory."""
    import casadi as ca

    from hepsopt.simulate import ControlLaw, parameter_vector, phase_functions

    _, env_f, _, _, _ = phase_functions("transition", CONSISTENT)
    p = parameter_vector(vehicle, 5 * DEG)
    x3 = ca.SX.sym("x", 3)
    q = ca.SX.sym("q", p.size)
    # 70 % of the envelope (of a cool winding: theta = 0.5)
    seventy = ca.Function("seventy", [x3, q], [0.7 * env_f(ca.vertcat(x3, 0.0, 0.5, 0.11), q)])
    kw = {"angle_rad": 5 * DEG, "v0": 0.5, "s_end": 2.0, "t_end": 30.0, "rtol": 1e-12, "atol": 1e-13}
    fused = simulate("transition", vehicle, CONSISTENT, control=ControlLaw(seventy, p), **kw)
    callback = simulate("transition", vehicle, CONSISTENT,
                        control=lambda t, x: np.asarray(seventy(x[:3], p)).ravel(), **kw)
    full = simulate("transition", vehicle, CONSISTENT, **kw)
    assert fused.status == callback.status == "distance"
    assert fused.t[-1] == pytest.approx(callback.t[-1], rel=1e-10)
    assert fused.events.keys() == callback.events.keys()
    for name in ("v", "E_batt", "W_prop"):
        assert fused.states[name][-1] == pytest.approx(callback.states[name][-1], rel=1e-9)
    assert fused.outputs["F_wheel"][-1] == pytest.approx(callback.outputs["F_wheel"][-1], rel=1e-9)
    assert fused.t[-1] > full.t[-1] * 1.1  # less push is slower: the law really was applied
