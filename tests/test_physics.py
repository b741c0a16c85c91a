"""Each force model against hand calculations."""

import math

import pytest

from hepsopt.physics import land, propeller, slipway, water
from hepsopt.physics.options import CONSISTENT, PAPER
from hepsopt.physics.powertrain import envelope_wheel_force
from hepsopt.physics.smooth import smax, smin

DEG = math.pi / 180


def test_land_forces_by_hand():
    w = 860 * 9.81
    assert land.rolling_resistance(w, 0.02, 10 * DEG) == pytest.approx(8436.6 * 0.02 * math.cos(10 * DEG), rel=1e-9)
    assert land.aerodynamic_drag(10.0, 1.25, 1.6) == pytest.approx(0.5 * 1.25 * 1.6 * 100.0)
    assert land.grade_resistance(w, 30 * DEG) == pytest.approx(4218.3)
    front, rear = land.axle_loads(w, 0.0, 0.48, 0.55, 2.391)
    assert front == pytest.approx(0.48 * w) and rear == pytest.approx(0.52 * w)
    # uphill the CG height moves W sin(a) h / L to the rear; the loads still sum to W cos(a)
    front, rear = land.axle_loads(w, 20 * DEG, 0.48, 0.55, 2.391)
    assert front + rear == pytest.approx(w * math.cos(20 * DEG))
    assert rear == pytest.approx(w * (0.52 * math.cos(20 * DEG) + 0.55 / 2.391 * math.sin(20 * DEG)))
    assert land.traction_limit(rear, 0.7) == pytest.approx(0.7 * rear)


def test_smooth_functions_exact_at_zero_eps_and_bounded():
    assert smax(1.0, 3.0) == 3.0 and smin(1.0, 3.0) == 1.0
    assert 3.0 < smax(3.0, 3.0, 0.1) <= 3.05 + 1e-12
    assert 3.0 - 0.05 - 1e-12 <= smin(3.0, 3.0, 0.1) < 3.0


def test_envelope_wheel_force(vehicle):
    cap = vehicle.driveline_efficiency * vehicle.wheel_gear_ratio * vehicle.max_torque_nm / vehicle.wheel_radius_m
    assert envelope_wheel_force(1.0, vehicle, 10e3) == pytest.approx(cap)
    assert envelope_wheel_force(20.0, vehicle, 10e3) == pytest.approx(vehicle.driveline_efficiency * 10e3 / 20.0)
    # the paper's transition traction: no cap, 13.8 kN-class at 0.5 m/s
    assert envelope_wheel_force(0.5, vehicle, 7500.0, torque_cap=False) == pytest.approx(
        vehicle.driveline_efficiency * 15000.0)


def test_ittc57_and_holtrop_pieces():
    assert water.ittc57_cf(1e7) == pytest.approx(0.075 / 25.0, rel=1e-6)
    h = water.HullForm(4.0, 1.754, 0.18, 0.85, 0.97, 0.74, 0.0, 0.0, 0.1)
    cb = 0.85 / (4.0 * 1.754 * 0.18)
    s_hand = 4.0 * (2 * 0.18 + 1.754) * math.sqrt(0.97) * (
        0.453 + 0.4425 * cb - 0.2862 * 0.97 - 0.003467 * 1.754 / 0.18 + 0.3696 * 0.74)
    assert water.wetted_surface_m2(h) == pytest.approx(s_hand, rel=1e-12)
    # transom: c6 = 0.2 at rest, 0 beyond F_nT = 5
    assert water.transom_c6(0.0, 0.1, 1.754, 0.74) == pytest.approx(0.2)
    assert water.transom_c6(20.0, 0.1, 1.754, 0.74) == pytest.approx(0.0, abs=1e-12)
    # correlation allowance of a 4 m hull: the 0.4 V^2 S of eq (25) (C_A = 0.0008 at rho = 1000)
    assert water.correlation_allowance(4.0, 0.67, 0.18) == pytest.approx(0.0008, abs=1e-5)
    r = water.holtrop_mennen(h, 2.42, 1025.0, 1.139e-6)
    assert r["R_T"] == pytest.approx(r["R_F"] + r["R_W"] + r["R_TR"] + r["R_A"])
    assert 100 < r["R_T"] < 300  # ~170 N at 8.7 km/h (REPRODUCTION.md)
    assert water.wave_speed_factor(h, 0.05) < 1e-15  # no wave resistance at rest


@pytest.mark.parametrize("speed, d, theta_deg", [(0.5, 0.6, 20), (2.0, 0.3, 10), (1.2, 0.45, 15), (2.4, 0.05, 18)])
def test_transition_resistance_is_eq25_in_paper_mode(vehicle, speed, d, theta_deg):
    th = theta_deg * DEG
    st = math.sin(th)
    printed = speed**2 * d * (850.5 + (2.34 * d + 1.99) / st * (1.702 + 2.342956 * st**0.7994 / d**0.7032)) \
        + 267 * d * d / st
    r = slipway.transition_hydrodynamics(speed, d, th, vehicle, PAPER)
    assert r["R"] == pytest.approx(printed, rel=3e-3)  # eq (25) rounds 2.3409 -> 2.34, 1.991 -> 1.99
    # the (G - B) sin(theta) term of eq (25); its 11578.5088 is 1000 g 1.18048 to 2e-4
    assert r["buoyancy"] * st == pytest.approx(11578.5088 * d * d, rel=3e-4)


ARCHIMEDES = CONSISTENT.replace(toe_draft="archimedes", buoyancy_centre="cg")


@pytest.mark.parametrize("wedge", ["paper", "prism"])
def test_archimedes_toe_draft_floats_the_vehicle(vehicle, wedge):
    opts = ARCHIMEDES.replace(wedge_volume=wedge)
    for theta in (5, 10, 20, 30):
        th = theta * DEG
        d = slipway.toe_draft(th, vehicle, opts)
        r = slipway.transition_hydrodynamics(0.0, d, th, vehicle, opts)
        assert r["buoyancy"] == pytest.approx(vehicle.weight_N, rel=1e-7)
    # 860 kg, 20 deg: about 0.50 m with the level hull's C_B (REPRODUCTION.md), not the paper's 0.685 m; the
    # triangular prism (C_B = 0.5 on its box) floats at sqrt(0.673/0.5) = 1.16 x that
    expected = 0.5086 * (1.0 if wedge == "paper" else math.sqrt(vehicle.block_coefficient / 0.5))
    assert slipway.toe_draft(20 * DEG, vehicle, opts) == pytest.approx(expected, abs=2e-3)
    # a flared hull: Newton's solution still floats it
    flared = vehicle.replace(side_flare_deg=15.0)
    d = slipway.toe_draft(20 * DEG, flared, opts)
    assert slipway.transition_hydrodynamics(0.0, d, 20 * DEG, flared, opts)["buoyancy"] == pytest.approx(
        flared.weight_N, rel=1e-7)


def test_draft_law():
    assert slipway.draft(1.0, 0.6, 20 * DEG) == pytest.approx(0.6 - math.sin(20 * DEG))
    assert slipway.draft(3.0, 0.6, 20 * DEG) == 0.0
    assert slipway.draft(3.0, 0.6, 20 * DEG, eps=1e-3) == pytest.approx(0.0, abs=6e-4)


def test_open_water_propeller_consistency(vehicle):
    n, v = 20.0, 1.5
    q = propeller.torque_from_speed(n, v, vehicle)
    assert propeller.speed_from_torque(q, v, vehicle) == pytest.approx(n, rel=1e-12)
    assert propeller.speed_from_power(q * 2 * math.pi * n, v, vehicle) == pytest.approx(n, rel=1e-10)
    rho, d = vehicle.water_density_kg_m3, vehicle.propeller_diameter_m
    bollard = (1 - vehicle.thrust_deduction) * rho * n**2 * d**4 * vehicle.kt0
    assert propeller.open_water_thrust(n, 0.0, vehicle) == pytest.approx(bollard)
    # open-water efficiency J K_T / (2 pi K_Q) < 1 at any working point
    env = propeller.open_water_envelope(2.0, vehicle, vehicle.peak_power_W)
    thrust_power = env["thrust"] / (1 - vehicle.thrust_deduction) * 2.0 * (1 - vehicle.wake_fraction)
    assert 0 < thrust_power < env["shaft_power"] * vehicle.driveline_efficiency
    assert env["shaft_power"] <= vehicle.peak_power_W * (1 + 1e-9)
    assert env["torque"] <= vehicle.max_torque_nm * (1 + 1e-9)


@pytest.mark.parametrize("angle_deg", [4.0, 10.0, 22.0])
def test_the_toe_draft_function_is_the_expression(consistent_vehicle, angle_deg):
    """A symbolic angle and vehicle get the toe's draft through one cached CasADi Function: at numbers it is the
    numeric expression's value, and its rear load at touchdown is zero (touchdown's own condition, a second check)."""
    import casadi as ca

    from hepsopt.vehicle import NAMES, Vehicle

    a, q = ca.SX.sym("a"), ca.SX.sym("q", len(NAMES))
    symbolic = ca.Function("d", [a, q], [slipway.toe_draft(a, Vehicle.from_vector(q), CONSISTENT)])
    angle = math.radians(angle_deg)
    d_num = slipway.toe_draft(angle, consistent_vehicle, CONSISTENT)
    assert isinstance(d_num, float)
    assert float(symbolic(angle, consistent_vehicle.to_vector())) == pytest.approx(d_num, rel=1e-14)
    v = consistent_vehicle
    rho = slipway.transition_density(v, CONSISTENT)
    buoyancy = rho * v.gravity_m_s2 * slipway.displaced_volume(d_num, angle, v, CONSISTENT)
    _, rear = slipway.axle_loads(v.mass_kg * v.gravity_m_s2, buoyancy, d_num, angle, v, CONSISTENT)
    assert abs(float(rear)) < 1e-6 * v.mass_kg * v.gravity_m_s2
