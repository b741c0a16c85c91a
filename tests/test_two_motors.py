"""``drivetrain = two_motors``: a wheel motor and a propeller motor on one DC bus, each with its own envelope, loss
map, winding and mass; the sizer's drivetrain masses and the water rows it sizes a propeller motor by. Each against
a hand calculation or a second method."""

import dataclasses
import json
import math
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from hepsopt import phases, sizing
from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.egress import phases as egress_phases
from hepsopt.errors import InputError
from hepsopt.hybrid import Powertrain
from hepsopt.physics import motor, propeller, thermal
from hepsopt.physics.model_vehicle import effective_vehicle
from hepsopt.physics.options import CONSISTENT
from hepsopt.physics.powertrain import envelope_torque, propeller_motor
from hepsopt.problems import load_problem
from hepsopt.sizing import load_sizing
from hepsopt.vehicle import load_vehicle

TWO = CONSISTENT.replace(drivetrain="two_motors")


def test_the_propeller_motor_is_the_vehicle_with_its_own_ratings():
    """The view swaps the motor's torque, powers and speed for the propeller motor's and keeps the rest, so the
    loss map and the thermal network scale with its rating: at its corner the loss is P_peak (1/eta_c - 1)."""
    veh = load_vehicle()
    pm = propeller_motor(veh)
    assert (pm.max_torque_nm, pm.peak_power_kw, pm.rated_power_kw, pm.max_speed_rpm) == (
        veh.propeller_motor_max_torque_nm, veh.propeller_motor_peak_power_kw, veh.propeller_motor_rated_power_kw,
        veh.propeller_motor_max_speed_rpm)
    assert pm.mass_kg == veh.mass_kg and pm.motor_corner_efficiency == veh.motor_corner_efficiency
    corner = pm.peak_power_W / pm.max_torque_nm
    assert float(motor.loss_W(pm.max_torque_nm, corner, pm)) == pytest.approx(
        pm.peak_power_W * (1 / pm.motor_corner_efficiency - 1), rel=1e-12)
    # its rated point (7.5 kW at its own corner speed) is just at the winding's limit in the steady state
    torque, omega = thermal.rated_point(pm)
    copper, core = thermal.heat_W(torque, omega, pm)
    net = thermal.network(pm)
    assert copper * (net["R_wh"] + net["R_ha"]) + core * net["R_ha"] == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(InputError, match="propeller_motor_peak_power_kw = 5 is below propeller_motor_rated_power_kw"):
        from hepsopt.vehicle import vehicle_from_dict
        vehicle_from_dict({"propeller_motor": {"propeller_motor_peak_power_kw": 5.0}}, base=veh)


def test_two_shafts_two_envelopes_one_bus():
    """On the slipway each motor turns at its own shaft's speed: the wheel motor at the wheels' motor-side speed,
    the propeller motor at the propeller's; P_shaft is the sum of T omega of the two; afloat the wheel motor stands."""
    problem = load_problem("min_time_egress")
    p = parameter_vector(problem.vehicle(), problem)
    veh, angle, _ = egress_phases.split_parameters(p, TWO)
    out = {k: float(v) for k, v in egress_phases.propulsion("transition", [0.2, 1.5, 0.0], [40.0, 15.0, 0.0], veh,
                                                            angle, TWO).items()}
    assert out["omega_motor"] == pytest.approx(1.5 * veh.wheel_gear_ratio / veh.wheel_radius_m, rel=1e-15)
    n = float(propeller.speed_from_torque(veh.driveline_efficiency * veh.propeller_gear_ratio * 15.0, 1.5, veh))
    assert out["omega_prop_motor"] == pytest.approx(2 * math.pi * veh.propeller_gear_ratio * n, rel=1e-6)
    assert out["T_motor"] == 40.0 and out["T_prop_motor"] == 15.0
    assert out["P_shaft"] == pytest.approx(40.0 * out["omega_motor"] + 15.0 * out["omega_prop_motor"], rel=1e-12)
    afloat = egress_phases.propulsion("water", [-5.0, 1.5, 0.0], [0.0, 15.0, 0.0], veh, angle, TWO)
    assert float(afloat["omega_motor"]) == 0.0 and float(afloat["F_wheel"]) == 0.0


@pytest.fixture(scope="module")
def two_motor_egress():
    problem = load_problem("min_time_egress")
    veh = problem.vehicle()
    return EgressSolver(problem, TWO).solve(veh), effective_vehicle(veh, TWO)


def test_a_two_motor_egress_keeps_each_machine_within_its_envelope_and_the_bus(two_motor_egress):
    """Along the solved min_time_egress with two motors, at every output point: each torque within its own
    envelope at its own speed, P_shaft = T_m w_m + T_p w_p, the electrical power the shaft power plus both loss
    maps (evaluated here by hand from physics/motor.py), within the pack's 20 kW; verified by replay."""
    res, veh = two_motor_egress
    pm = propeller_motor(veh)
    assert res.status == "optimal" and res.verification["max_rel_error"] < 1e-5
    for o in res.outputs:
        tm, wm, tp, wp = (np.asarray(o[k], float) for k in ("T_motor", "omega_motor", "T_prop_motor",
                                                              "omega_prop_motor"))
        assert np.allclose(o["P_shaft"], tm * wm + tp * wp, rtol=1e-9, atol=1e-6)
        assert np.all(tm <= np.asarray(envelope_torque(wm, veh.max_torque_nm, veh.peak_power_W)).ravel() + 0.05)
        assert np.all(tp <= np.asarray(envelope_torque(wp, pm.max_torque_nm, pm.peak_power_W)).ravel() + 0.05)
        assert np.all(wp <= pm.max_speed_rad_s * (1 + 1e-4))
        loss = np.asarray(motor.loss_W(tm, wm, veh) + motor.loss_W(tp, wp, pm), float).ravel()
        assert np.allclose(o["P_electric"], o["P_shaft"] + loss, rtol=1e-9, atol=1e-6)
        assert np.all(o["P_electric"] <= 1e3 * veh.battery_discharge_power_kw * (1 + 1e-4))
    water, transition = res.outputs[0], res.outputs[1]
    assert np.all(water["T_motor"] == 0.0) and np.all(water["omega_motor"] == 0.0)
    assert np.allclose(transition["omega_motor"], transition["omega_wheel"], rtol=1e-12)
    # both push on the slipway: more than one 9.84 kW motor could give
    assert float(np.max(transition["P_shaft"])) > 1.2 * veh.peak_power_W


def test_the_propeller_motors_winding_is_carried_and_binds_on_a_long_approach():
    """100 m offshore the propeller motor runs its peak for about 40 s: its winding reaches the limit (the OCP's
    bound), is derated to what it can pass to its housing, and the OCP's temperatures equal an integration of the
    heat of its solved torque and speed (thermal.integrate, a second method)."""
    problem = load_problem("min_time_egress").with_values({"start_distance_m": 100.0})
    veh = problem.vehicle()
    res = EgressSolver(problem, TWO).solve(veh)
    assert res.status == "optimal" and res.verification["max_rel_error"] < 1e-5
    allp = {k: np.concatenate([o[k] for o in res.outputs]) for k in ("t", "theta", "theta_p", "theta_ph",
                                                                        "T_prop_motor", "omega_prop_motor")}
    assert float(np.max(allp["theta_p"])) == pytest.approx(1.0, abs=1e-6)
    assert float(np.max(res.outputs[0]["theta"])) < 0.6  # the wheel motor idles afloat: it only cools
    pm = propeller_motor(effective_vehicle(veh, TWO))
    hot = allp["theta_p"] > 1.0 - 1e-4
    assert np.any(hot) and float(np.max(allp["T_prop_motor"][hot])) < 0.97 * float(pm.max_torque_nm)  # derated
    keep = np.concatenate([[True], np.diff(allp["t"]) > 0.0])  # the phases' shared boundary points once
    th, th_h = thermal.integrate(allp["t"][keep], allp["T_prop_motor"][keep], allp["omega_prop_motor"][keep],
                                 float(veh.initial_winding_temperature), float(veh.initial_housing_temperature), pm)
    assert np.max(np.abs(th - allp["theta_p"][keep])) < 2e-3
    assert np.max(np.abs(th_h - allp["theta_ph"][keep])) < 2e-4


def test_speed_from_thrust_inverts_the_open_water_thrust():
    veh = effective_vehicle(load_vehicle(), CONSISTENT)
    for v, thrust in ((0.5, 50.0), (2.4, 800.0), (1.0, 0.0)):
        n = float(propeller.speed_from_thrust(thrust, v, veh))
        assert float(propeller.open_water_thrust(n, v, veh)) == pytest.approx(thrust, abs=1e-9)


def test_the_sizers_water_rows_agree_with_the_envelope():
    """The water top speed is met (all three smooth rows >= 0) exactly where the envelope's thrust (the min() of the
    torque, power and speed limits) reaches the resistance: over 200 propeller-motor designs, the same verdict."""
    spec = dataclasses.replace(load_sizing("size_drivetrains"), drivetrain="two_motors", compare_drivetrains=())
    sz = sizing.Sizer(spec)
    req = sz.spec.requirement("water_top_speed")
    z = ca.SX.sym("z", len(sz.names))
    rows = ca.Function("rows", [z], [ca.vertcat(*[e for _, e, _ in sz.steady_rows(z, req)])])
    rng = np.random.default_rng(3)
    agree = 0
    for _ in range(200):
        zz = sz.start.copy()
        for name, lo, hi in (("propeller_motor_max_torque_nm", 8.0, 40.0),
                             ("propeller_motor_rated_power_kw", 4.0, 11.0),
                             ("propeller_motor_max_speed_rpm", 3000.0, 8000.0), ("propeller_gear_ratio", 1.0, 8.0)):
            zz[sz.names.index(name)] = rng.uniform(lo, hi)
        veh = sz._powered(sz.vehicle(zz, req), req)
        v = req.values["min_speed_kmh"] / 3.6
        thrust = float(phases.water_envelope(v, propeller_motor(veh), TWO)["thrust"])
        margin = thrust - float(phases.water_forces(v, 0.0, veh, TWO)["R_T"])
        met = float(np.min(np.asarray(rows(zz)))) >= 0.0
        if abs(margin) > 1.0:
            assert met == (margin > 0.0), (zz, margin)
            agree += 1
    assert agree > 150


def test_drivetrain_masses_by_hand():
    """One motor: motor + inverter + the power take-off; two: both motors + two inverters; the gross mass moves by
    the difference to the packaged one-motor drivetrain."""
    spec = load_sizing("size_drivetrains")
    mm = spec.mass_model
    one = sizing.Sizer(dataclasses.replace(spec, drivetrain="single_motor", compare_drivetrains=()))
    two = sizing.Sizer(dataclasses.replace(spec, drivetrain="two_motors", compare_drivetrains=()))
    assert "propeller_motor_max_torque_nm" not in one.names and "propeller_motor_max_torque_nm" in two.names

    def machine(t, p):
        return mm["motor_base_kg"] + t / mm["specific_torque_nm_per_kg"] + p / mm["specific_power_kw_per_kg"]
    z1, z2 = one.start, two.start
    packaged = machine(61.994041740252904, 7.5) + mm["inverter_mass_kg"] + mm["pto_mass_kg"]
    assert float(one.drivetrain_mass(z1)) == pytest.approx(machine(61.994, 7.5) + 4.0 + 8.0, rel=1e-5)
    assert float(two.drivetrain_mass(z2)) == pytest.approx(machine(61.994, 7.5) + machine(25.0, 7.5) + 8.0,
                                                           rel=1e-5)
    assert float(two.mass_delta(z2)) == pytest.approx(float(two.drivetrain_mass(z2)) - packaged, rel=1e-9)
    assert float(one.mass_delta(z1)) == pytest.approx(0.0, abs=1e-3)  # the start is the packaged motor


def test_a_mission_cruises_on_the_propeller_motor():
    """In water the mission's electrical power is the propeller motor's loss map at its own torque and speed (the
    propeller speed found here again by bisection of thrust = resistance)."""
    from scipy.optimize import brentq

    pt = Powertrain(load_vehicle(), TWO, ems="thermostat")
    r_t, p_shaft, _, p_el = pt._water_power(2.0)
    share = float(phases.water_immersion(pt.veh, TWO))
    n = brentq(lambda x: share * float(propeller.open_water_thrust(x, 2.0, pt.veh)) - r_t, 1e-6, 1e3, xtol=1e-12)
    omega = 2 * math.pi * pt.veh.propeller_gear_ratio * n
    pm = propeller_motor(pt.veh)
    assert p_el == pytest.approx(p_shaft + float(motor.loss_W(p_shaft / omega, omega, pm)), rel=1e-9)
    # not the wheel motor's map (its corner is elsewhere: another loss at this point)
    assert abs(p_el - p_shaft - float(motor.loss_W(p_shaft / omega, omega, pt.veh))) > 1.0


@pytest.mark.parametrize("text, message", [
    ('compare_drivetrains = ["single_motor"]', "compare_drivetrains = ['single_motor']: allowed a list of two"),
    ('drivetrain = "three_motors"', "drivetrain = 'three_motors': allowed paper, single_motor, two_motors"),
    ('drivetrain = "two_motors"\ncompare_drivetrains = ["single_motor", "two_motors"]', "exclude each other"),
])
def test_bad_drivetrain_fields_in_a_sizing_file(tmp_path, text, message):
    source = (load_sizing("size_drivetrains").source)
    body = open(source).read().replace('compare_drivetrains = ["single_motor", "two_motors"]', text)
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_sizing(str(path))
    run = subprocess.run([sys.executable, "-m", "hepsopt", "size", str(path), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_size_drivetrains_compares_two_verified_sizings(tmp_path):
    """`size size_drivetrains --no-grid` without its egress requirement (the same code, a third of the time):
    both topologies sized and verified; the lighter named; the break-even power take-off mass the difference of
    the two drivetrain masses; each drivetrain mass its parts (hand arithmetic on comparison.json)."""
    text = open(load_sizing("size_drivetrains").source).read().replace('pareto_requirement = "egress"',
                                                                       'pareto_requirement = "slipway"')
    head, _, rest = text.partition('[[requirements]]\nname = "egress"')
    spec = tmp_path / "compare.toml"
    spec.write_text(head + rest[rest.index("[[requirements]]"):])
    run = subprocess.run([sys.executable, "-m", "hepsopt", "size", str(spec), "--no-grid", "--out",
                          str(tmp_path / "out")], capture_output=True, text=True)
    tmp_path = tmp_path / "out"
    assert run.returncode == 0, run.stderr[-2000:]
    data = json.loads((tmp_path / "comparison.json").read_text())
    rows = data["topologies"]
    assert rows["single_motor"]["status"] == rows["two_motors"]["status"] == "optimal"
    assert rows["single_motor"]["all_met"] and rows["two_motors"]["all_met"]
    one, two = rows["single_motor"]["drivetrain_mass_kg"], rows["two_motors"]["drivetrain_mass_kg"]
    assert data["lighter"] == ("single_motor" if one < two else "two_motors")
    assert data["break_even_pto_mass_kg"] == pytest.approx(8.0 + two - one, rel=1e-12)
    motors = rows["two_motors"]["motors"]
    assert rows["two_motors"]["motor_mass_kg"] == pytest.approx(motors["motor"]["mass_kg"]
                                                                + motors["propeller_motor"]["mass_kg"], rel=1e-9)
    assert two == pytest.approx(rows["two_motors"]["motor_mass_kg"] + 2 * 4.0, rel=1e-9)
    assert one == pytest.approx(rows["single_motor"]["motor_mass_kg"] + 4.0 + 8.0, rel=1e-9)
    for topology in ("single_motor", "two_motors"):
        assert (tmp_path / topology / "sizing.json").exists() and (tmp_path / topology / "design.toml").exists()
    assert "lighter:" in run.stdout and "break-even" in run.stdout
