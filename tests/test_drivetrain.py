"""The drivetrain as one machine, and the physics issue 23 put beside it: the clutches' power balance, the
pitch-up's grade force as the derivative of the rigid body's potential energy, the propeller near the surface,
the water of one kind, gears as parts; each against a hand calculation."""

import math
import subprocess
import sys

import numpy as np
import pytest

from hepsopt.egress import parameter_vector
from hepsopt.egress import phases as egress_phases
from hepsopt.physics import propeller, slipway, validity, water
from hepsopt.physics.model_vehicle import effective_vehicle
from hepsopt.physics.options import CONSISTENT, PAPER
from hepsopt.problems import load_problem
from hepsopt.simulate import parameter_vector as sim_parameters
from hepsopt.simulate import phase_functions

DEG = math.pi / 180


def _propulsion(phase, x, u, opts=CONSISTENT):
    problem = load_problem("min_time_egress")
    p = parameter_vector(problem.vehicle(), problem)
    veh, angle, _ = egress_phases.split_parameters(p, opts)
    return {k: float(v) for k, v in egress_phases.propulsion(phase, x, u, veh, angle, opts).items()}, veh


def test_one_shaft_power_balance_and_the_clutches():
    """Aground with the wheel clutch slipping: the motor turns at the wheels' speed plus the slip, the propeller's
    clutch is locked (it turns with the motor, driven), and the shaft power is the wheels' and the propeller's
    mechanical power plus the clutch's heat, P = T_w w_w + T_p w_p + T_w w_slip (exact); with the clutch locked on
    the ramp the propeller, which would turn slower than it freewheels, is left to freewheel (no torque)."""
    x = [0.2, 1.5, 0.0]
    out, veh = _propulsion("transition", x, [30.0, 0.0, 300.0])
    assert out["omega_motor"] == pytest.approx(out["omega_wheel"] + 300.0, rel=1e-15)
    assert out["omega_wheel"] == pytest.approx(1.5 * veh.wheel_gear_ratio / veh.wheel_radius_m, rel=1e-15)
    # (to the smoothing of max(n_motor, n_free), 1e-3 rev/s wide)
    assert out["omega_prop"] == pytest.approx(out["omega_motor"], rel=1e-8) and out["T_prop"] > 5.0
    balance = 30.0 * out["omega_wheel"] + out["T_prop"] * out["omega_prop"] + out["P_clutch_loss"]
    assert out["P_shaft"] == pytest.approx(balance, rel=1e-9)
    assert out["P_shaft"] == pytest.approx(out["T_motor"] * out["omega_motor"], rel=1e-15)
    assert out["P_clutch_loss"] == pytest.approx(30.0 * 300.0, rel=1e-15)
    locked, _ = _propulsion("transition", x, [30.0, 0.0, 0.0])
    free = propeller.speed_from_torque(0.0, 1.5, veh)  # n where K_Q = 0
    assert 2 * math.pi * veh.propeller_gear_ratio * float(free) > locked["omega_motor"]  # it would brake
    assert locked["T_prop"] == pytest.approx(0.0, abs=1e-4)
    assert locked["n_prop"] == pytest.approx(float(free), rel=1e-4)
    # afloat the wheels are declutched and the motor turns with the propeller at the torque it is given
    afloat, _ = _propulsion("water", [-5.0, 1.5, 0.0], [0.0, 20.0, 0.0])
    assert afloat["omega_motor"] == afloat["omega_prop"] and afloat["T_motor"] == 20.0 and afloat["F_wheel"] == 0.0
    # the paper's drivetrain: two speeds summed, the shaft power not T_motor omega_motor
    paper, _ = _propulsion("transition", x, [30.0, 15.0, 0.0], CONSISTENT.replace(drivetrain="paper"))
    assert paper["P_shaft"] == pytest.approx(30.0 * paper["omega_wheel"] + 15.0 * paper["omega_prop"], rel=1e-12)
    assert paper["omega_prop"] > 5 * paper["omega_motor"]


def test_the_pitch_up_grade_force_is_the_derivative_of_the_cg_height():
    """Over the pitch-up (front wheels on the ramp, the hull trimming from level to theta) the weight's part of the
    grade force is W dz_CG/ds: its work is m g dz_CG, and dz_CG is the hand geometry
    T0 - d_toe + (x_r + x_G) sin(theta) - (h - c)(1 - cos(theta)) (the CG rises 0.226 m at 8 deg, 860 kg);
    from the toe on the grade force is (W - B) sin(theta) again, and it is continuous at both ends."""
    from scipy.integrate import quad

    from hepsopt.vehicle import load_vehicle

    vehicle = load_vehicle()
    theta = 8 * DEG
    rhs = phase_functions("transition", CONSISTENT, 0.0)[0]
    names = phase_functions("transition", CONSISTENT, 0.0)[4]
    p = sim_parameters(vehicle, theta)
    veh = effective_vehicle(vehicle, CONSISTENT)
    at = slipway.toe(theta, veh, CONSISTENT)
    s_p = float(at.pitch_up_m)

    def out(s):
        out = rhs([s, 1.0, 0.0, 0.0, 0.5, 0.11], [0] * 7, p)[1]
        return dict(zip(names, np.asarray(out).ravel(), strict=True))

    work = quad(lambda s: out(s)["F_i_weight"], -s_p, 0.0, limit=200, epsabs=1e-9, epsrel=1e-12)[0]
    rise = out(0.0)["z_CG"] - out(-s_p)["z_CG"]
    x_g = veh.front_axle_fraction * veh.wheelbase_m
    hand = (float(at.floating_draft_m) - float(at.draft_m) + (veh.rear_overhang_m + x_g) * math.sin(theta)
            - (veh.cg_height_m - veh.ground_clearance_m) * (1 - math.cos(theta)))
    assert rise == pytest.approx(hand, rel=1e-12) and rise == pytest.approx(0.226, abs=5e-4)
    assert work == pytest.approx(veh.weight_N * rise, rel=1e-8)
    on_wedge = out(0.7)
    assert on_wedge["F_i"] == pytest.approx((veh.weight_N - on_wedge["buoyancy"]) * math.sin(theta), rel=1e-12)
    for s in (-s_p, 0.0):  # continuous where the pitch-up meets the floating hull and the wedge
        assert out(s - 1e-9)["F_i"] == pytest.approx(out(s + 1e-9)["F_i"], abs=1e-3)


def test_minsaas_thrust_share_and_its_range():
    """beta = 1 - 0.675 (1 - 0.769 h/R)^1.72 (Minsaas et al. 1983): 0.325 with the shaft at the surface, 1 from
    h/R = 1.3 down, zero once the disc is out; a run that leans on it outside [0, 1.3] says so in validity."""
    from hepsopt.vehicle import load_vehicle

    veh = load_vehicle()
    radius = 0.5 * veh.propeller_diameter_m
    shaft = veh.propeller_depth_m + radius  # above the keel

    def share(h_over_r):
        return float(propeller.ventilation_share(shaft + h_over_r * radius, veh))

    for x in (0.0, 0.5, 1.0):
        assert share(x) == pytest.approx(1 - 0.675 * (1 - 0.769 * x) ** 1.72, rel=1e-6)
    assert share(0.0) == pytest.approx(0.325, rel=1e-6)
    assert share(1.3) == pytest.approx(1.0, abs=5e-6) and share(3.0) == pytest.approx(1.0, abs=1e-9)
    assert share(-1.0) == 0.0
    assert float(propeller.ventilation_validity(shaft - 0.2 * radius, veh)) == pytest.approx(-0.2, rel=1e-9)
    assert float(propeller.ventilation_validity(shaft + 2.0 * radius, veh)) == 1.3  # deep: in range
    entries = validity.assess("water", {"valid:propeller_ventilation:h/R": np.array([1.0, -0.2])})
    assert entries[0]["model"] == "propeller_ventilation" and entries[0]["value"] == pytest.approx(-0.2)
    # afloat at 860 kg (h/R = 1.04) the propeller keeps 95.8 % (the immersed share of the disc: 98.4 %)
    seen = effective_vehicle(veh, CONSISTENT)
    draft = float(water.level_hull(seen, CONSISTENT).draft_m)
    assert float(propeller.ventilation_share(draft, seen)) == pytest.approx(0.958, abs=1e-3)


def test_water_of_one_kind_and_gears_as_parts():
    """ITTC 2011 at 15 C: sea 1026.021 kg/m3 with 1.1892e-6 m2/s, fresh 999.1026 kg/m3 with 1.1386e-6 m2/s; the
    paper's mixture in paper mode. Two gear stages of 0.975 (0.950625) in the consistent model, the fitted
    0.9995 in paper mode."""
    problem = load_problem("min_time_egress")
    vehicle = problem.vehicle()
    sea = effective_vehicle(vehicle, CONSISTENT)
    fresh = effective_vehicle(vehicle, CONSISTENT.replace(water="fresh"))
    paper = effective_vehicle(vehicle, PAPER)
    assert (sea.water_density_kg_m3, sea.kinematic_viscosity_m2_s) == (1026.0210, 1.1892e-6)
    assert (fresh.water_density_kg_m3, fresh.kinematic_viscosity_m2_s) == (999.1026, 1.1386e-6)
    assert (paper.water_density_kg_m3, paper.kinematic_viscosity_m2_s) == (1025.0, 1.139e-6)
    assert sea.driveline_efficiency == pytest.approx(0.975**2, rel=1e-15) and paper is vehicle
    assert effective_vehicle(sea, CONSISTENT) == sea  # idempotent
    # the same hull floats deeper in fresh water, by the density ratio
    ratio = float(water.hull_afloat(fresh).draft_m) / float(water.hull_afloat(sea).draft_m)
    assert ratio == pytest.approx(1026.0210 / 999.1026, rel=1e-9)


@pytest.mark.slow
def test_the_paper_drivetrain_is_not_one_machine_and_says_so():
    """`--set drivetrain=paper`: the paper's two speeds, listed in validity (the propeller's speed over the
    motor's where it takes torque, about 7 on the slipway); a choice that is not one is one line and exit 2."""
    from hepsopt.api import solve_problem

    _, _, res, _ = solve_problem("paper_transition", values={"drivetrain": "paper"})
    (entry,) = [e for e in res.validity if e["model"] == "one_machine"]
    assert entry["value"] > 3.0 and entry["range"] == [0.0, 1.0]
    bad = subprocess.run([sys.executable, "-m", "hepsopt", "solve", "paper_transition", "--set", "drivetrain=two"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "hepsopt: error: --set drivetrain = 'two': allowed paper, single_motor, two_motors"]
