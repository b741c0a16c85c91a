"""The pack's state of charge as a state of the egress OCP (model option ``egress_battery = rint``).

Checked against a hand calculation of the R-int pack, against the mission simulator stepping the same climb
(:meth:`hepsopt.hybrid.Powertrain.egress`, first-order steps of :func:`hepsopt.physics.battery.step`), and
as an optimum against the other objective's optimum (each solve is the best in its own measure).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from hepsopt.egress import EgressSolver, add_battery_states
from hepsopt.egress.phases import battery_rates
from hepsopt.hybrid import Powertrain
from hepsopt.physics import battery
from hepsopt.physics.options import model_options
from hepsopt.problems import load_problem
from hepsopt.simulate import Trajectory
from hepsopt.vehicle import load_vehicle

RINT = model_options("consistent").replace(egress_battery="rint")


def test_the_pack_rates_are_the_r_int_hand_values():
    """At 10 kW drawn from the paper's pack at SOC 0.8, less a 4 kW generator: V_oc = 85.8 + 22.1*0.8 =
    103.48 V, P = 6 kW, I the smaller root of 0.052 I^2 - 103.48 I + 6000 = 0; the chemical power V_oc I is the
    terminal power plus R I^2; the SOC falls at I / Q with Q = 10 kWh / 96.85 V."""
    veh = load_vehicle()
    out = battery_rates(10e3, 0.8, 4e3, veh)
    ocv, r, p = 103.48, 0.052, 6000.0
    i = (ocv - np.sqrt(ocv ** 2 - 4 * r * p)) / (2 * r)
    assert float(out["P_battery"]) == pytest.approx(p, rel=1e-12)
    assert float(out["I_battery"]) == pytest.approx(i, rel=1e-9)
    assert float(out["P_chemical"]) == pytest.approx(p + r * i * i, rel=1e-9)
    assert float(out["P_battery_loss"]) == pytest.approx(r * i * i, rel=1e-9)
    q = 10.0 * 3.6e6 / (0.5 * (85.8 + 107.9))
    assert float(out["soc_rate"]) == pytest.approx(-i / q, rel=1e-9)
    # charging (the generator above the draw): a negative current; the pack stores the 3 kW less R I^2
    charge = battery_rates(1e3, 0.8, 4e3, veh)
    i_c = float(charge["I_battery"])
    assert i_c < 0.0
    assert float(charge["P_chemical"]) == pytest.approx(-3000.0 + r * i_c * i_c, rel=1e-12)


def test_the_chemical_energy_is_the_integral_of_the_open_circuit_voltage():
    veh = load_vehicle()
    q = float(battery.charge_capacity_C(veh))
    by_quad = q * quad(lambda s: float(battery.open_circuit_voltage(s, veh)), 0.61, 0.8)[0]
    assert float(battery.chemical_energy_J(0.8, 0.61, veh)) == pytest.approx(by_quad, rel=1e-12)
    assert float(battery.chemical_energy_J(0.5, 0.6, veh)) < 0.0  # charged


def test_the_guess_soc_steps_the_mission_simulators_pack():
    """:func:`add_battery_states` steps each sample at its exact mean bus power: a constant 8 kW for 10 s from
    SOC 0.8 ends where ten steps of battery.step end."""
    from hepsopt.egress import parameter_vector

    veh = load_vehicle()
    problem = load_problem("min_time_egress").with_values({"egress_battery": "rint", "generator_output_kw": 2.0})
    t = np.linspace(0.0, 10.0, 11)
    tr = Trajectory("water", t, {"s": t, "v": t, "E_batt": 8e3 * t}, {}, "distance")
    add_battery_states([tr], parameter_vector(veh, problem), 0.8)
    soc = 0.8
    for _ in range(10):
        soc = battery.step(6e3, soc, 1.0, veh)[0]
    assert tr.states["soc"][-1] == pytest.approx(soc, rel=1e-14)


@pytest.fixture(scope="module")
def min_energy_pair():
    """min_energy_egress with the pack (its shipped option) and with the bus energy alone."""
    problem = load_problem("min_energy_egress")
    assert problem.options().egress_battery == "rint"
    veh = problem.vehicle()
    rint = EgressSolver(problem).solve(veh, problem)
    bus_problem = problem.with_values({"egress_battery": "bus"})
    bus = EgressSolver(bus_problem).solve(veh, bus_problem)
    return problem, veh, rint, bus


@pytest.mark.slow
def test_min_energy_with_the_pack_is_the_least_chemical_energy(min_energy_pair):
    """The pack's balance closes (chemical = terminal + R I^2, the loss also the integral of R I^2 along the
    outputs), and each optimum is the best in its own measure: the R-int solve draws no more chemical energy than
    the bus-optimal climb does through the same pack (stepped by the mission simulator's pack on a fine grid),
    and that one draws no more bus energy than the R-int solve."""
    problem, veh, rint, bus = min_energy_pair
    assert rint.status == "optimal" and rint.verification["max_rel_error"] < 1e-5
    pack = rint.battery
    assert rint.objective == pytest.approx(pack["chemical_J"], rel=1e-5)  # + the control regularisation
    assert pack["soc_start"] == veh.soc_initial
    loss_integral = sum(np.trapezoid(o["P_battery_loss"], o["t"]) for o in rint.outputs)
    assert pack["loss_J"] == pytest.approx(loss_integral, rel=5e-3)
    # about 3.5 % of the terminal energy: I ~ 10 kW / 103 V ~ 100 A, R I^2 ~ 0.5 kW at the peak
    assert 0.02 < pack["loss_J"] / pack["terminal_J"] < 0.05
    # the bus-optimal climb's chemical energy through the same pack, on its nodes refined 20x
    t = np.concatenate([o["t"] for o in bus.outputs])
    e = np.concatenate([o["E_batt"] for o in bus.outputs])
    keep = np.concatenate([[True], np.diff(t) > 1e-12])
    fine = np.linspace(t[0], t[-1], 20 * t.size)
    tr = Trajectory("water", fine, {"E_batt": np.interp(fine, t[keep], e[keep])}, {}, "distance")
    add_battery_states([tr], bus.parameters, veh.soc_initial)
    bus_chemical = float(battery.chemical_energy_J(veh.soc_initial, tr.states["soc"][-1], veh))
    assert pack["chemical_J"] <= bus_chemical * (1 + 1e-6)
    assert bus.energy_J <= rint.energy_J * (1 + 1e-6)
    assert rint.final_time_s <= problem.parameters["max_time_s"] + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("soc0, engine_on", [(0.8, False), (0.3, True)])
def test_the_ocp_pack_agrees_with_the_mission_simulator_on_the_same_climb(soc0, engine_on):
    """An optimal egress segment of a mission with the pack in the OCP: the mission simulator steps its own pack
    (battery.step at 0.25 s) through the OCP's bus power and ends at the OCP's SOC; with the thermostat's
    generator running (its 4 kW best point, constant through the climb) likewise."""
    veh = load_vehicle().replace(soc_initial=soc0)
    pt = Powertrain(veh, RINT)
    pt.engine_on = engine_on
    pt.egress("min_time_egress", law="optimal")
    gen_kw = 4.0 if engine_on else 0.0
    assert pt.ledger.generator_J == pytest.approx(1e3 * gen_kw * pt.t, rel=1e-9)
    problem = load_problem("min_time_egress").with_values({"egress_battery": "rint", "generator_output_kw": gen_kw})
    res = EgressSolver(problem, RINT).solve(veh, problem)
    assert res.battery["soc_end"] == pytest.approx(pt.soc, abs=1e-6)
    assert res.battery["chemical_J"] == pytest.approx(pt.ledger.battery_chemical_J, rel=2e-3)
    assert res.battery["loss_J"] == pytest.approx(pt.ledger.battery_loss_J, rel=1e-2)
    assert res.battery["generator_J"] == pytest.approx(pt.ledger.generator_J, rel=1e-9)


@pytest.mark.parametrize("setting, words", [
    ("battery_discharge_power_kw=5", "no climb within battery_discharge_power_kw = 5"),
    ("soc_initial=0.1501", "no climb within the SOC window from soc_initial = 0.1501"),
])
def test_a_pack_that_cannot_climb_exits_3_naming_its_limit(tmp_path, setting, words):
    run = subprocess.run([sys.executable, "-m", "hepsopt", "solve", "min_energy_egress", "--set", setting,
                          "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=600)
    assert run.returncode == 3, run.stderr
    assert words in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_a_generator_without_the_pack_is_refused_in_one_line(tmp_path):
    run = subprocess.run([sys.executable, "-m", "hepsopt", "solve", "min_time_egress", "--set",
                          "generator_output_kw=3", "--out", str(tmp_path / "out")], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 2
    assert "generator_output_kw = 3 needs the model option egress_battery = rint" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
