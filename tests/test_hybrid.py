"""The series-hybrid powertrain: battery, engine-generator, energy management and missions."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hepsopt import phases
from hepsopt.errors import InputError
from hepsopt.hybrid import Powertrain, load_mission, mission_summary, run_mission
from hepsopt.physics import battery, generator, motor
from hepsopt.physics.options import model_options
from hepsopt.vehicle import load_vehicle

CONSISTENT = model_options("consistent")


def test_battery_current_and_step_energies():
    """The current solves P = V_oc I - R I^2 (the smaller root), and a step's chemical energy is the terminal
    energy plus R I^2 dt, charging and discharging."""
    veh = load_vehicle()
    for p in (5000.0, -3000.0):
        i = battery.current_for_power(p, 0.6, veh)
        ocv = 85.8 + (107.9 - 85.8) * 0.6
        assert ocv * i - veh.battery_resistance_ohm * i * i == pytest.approx(p, rel=1e-12)
        soc, chem, loss = battery.step(p, 0.6, 2.0, veh)
        assert chem == pytest.approx(p * 2.0 + loss, rel=1e-12)
        assert soc == pytest.approx(0.6 - i * 2.0 / (10.0 * 3.6e6 / (0.5 * (85.8 + 107.9))), rel=1e-12)
    with pytest.raises(ValueError, match="beyond the pack"):
        battery.current_for_power(1e6, 0.5, veh)


def test_motor_loss_map_peaks_at_the_given_efficiency_and_inverts():
    """The default map: at the envelope's corner (T_max at P_peak / T_max) its efficiency is the vehicle's
    motor_corner_efficiency (the closed-form scale); its best inside the peak envelope (found here by a bounded
    optimiser, not a grid) is a small traction PMSM drive's, 93-96 %, and the grid search reports it; the shaft
    power for an electrical power inverts the electrical power, motoring and regenerating; the constant option
    is the paper's P / eta."""
    from scipy.optimize import minimize

    veh = load_vehicle()
    t_max, p_peak, w_max = veh.max_torque_nm, veh.peak_power_W, veh.max_speed_rpm * np.pi / 30

    def neg_eff(x):
        omega = x[1] * w_max
        torque = x[0] * min(t_max, p_peak / omega)
        return -float(motor.efficiency(torque, omega, veh))

    best = min((minimize(neg_eff, x0, bounds=[(1e-3, 1.0), (1e-3, 1.0)]) for x0 in
                ([0.5, 0.3], [0.9, 0.5], [0.7, 0.8])), key=lambda r: r.fun)
    corner = p_peak / t_max
    assert float(motor.efficiency(t_max, corner, veh)) == pytest.approx(veh.motor_corner_efficiency, rel=1e-12)
    assert 0.93 <= -best.fun <= 0.96
    assert motor.best_efficiency(veh)[0] == pytest.approx(-best.fun, abs=2e-4)
    # no-load losses of a few per cent of the peak at the top speed, friction and windage about 1 %
    k_c, k_i, k_w, c = motor.loss_coefficients(veh)
    assert 0.02 < (k_i * w_max + k_w * w_max**3 + c) / p_peak < 0.07 and 0.005 < k_w * w_max**3 / p_peak < 0.02
    # a real drive: poorer at a tenth of the torque than at the best point, and losses at standstill only with torque
    assert motor.efficiency(0.1 * t_max, 150.0, veh) < -best.fun - 0.1
    assert float(motor.electrical_power_W(0.0, 0.0, veh)) == 0.0
    for p_el, omega in ((5000.0, 200.0), (-2000.0, 300.0), (300.0, 50.0)):
        p_shaft = motor.shaft_power_W(p_el, omega, veh)
        assert float(motor.electrical_power_W(p_shaft, omega, veh)) == pytest.approx(p_el, rel=1e-10)
    assert float(motor.electrical_power_W(900.0, 100.0, veh, "constant")) == pytest.approx(1000.0)
    assert float(motor.electrical_power_W(-1000.0, 100.0, veh, "constant")) == pytest.approx(-900.0)


def test_generator_efficiency_at_its_best_point_is_the_hand_value():
    """290 g/kWh of electricity from 43 MJ/kg petrol: 3.6 MJ / (0.29 kg x 43 MJ/kg) = 28.9 %; 25 % more fuel
    per kWh at 30 % load (k = 1)."""
    veh = load_vehicle()
    best = generator.best_power_W(veh)
    assert best == pytest.approx(4000.0)
    assert generator.efficiency(best, veh) == pytest.approx(3.6 / (0.29 * 43.0), rel=1e-12)
    assert generator.bsfc_g_kwh(0.3 * 5000.0, veh) == pytest.approx(290.0 * 1.25, rel=1e-12)
    assert generator.fuel_rate_kg_s(best, veh) == pytest.approx(0.29 * 4.0 / 3600.0, rel=1e-12)


def test_thermostat_switches_at_its_thresholds_and_keeps_the_window():
    """A long crossing from just above the low threshold: the engine starts on the step after the SOC first
    falls to 0.30, runs at its best point, stops on the step after the SOC reaches 0.70, and the SOC never
    leaves [soc_min, soc_max]."""
    veh = load_vehicle(overrides={"soc_initial": 0.305})
    pt = Powertrain(veh, CONSISTENT, "thermostat")
    pt.cross_water(40_000.0, 6.0 / 3.6)
    s = {k: np.asarray(v) for k, v in pt.ledger.series.items()}
    on = s["engine_on"] > 0.5
    first = int(np.argmax(on))
    assert s["soc"][first - 1] <= 0.30 < s["soc"][first - 2]
    assert np.all(s["P_generator"][on] == pytest.approx(4000.0))
    off = first + int(np.argmax(~on[first:]))
    assert off > first and s["soc"][off - 1] >= 0.70 > s["soc"][off - 2]
    assert pt.ledger.engine_starts >= 1
    assert s["soc"].min() >= veh.soc_min and s["soc"].max() <= veh.soc_max


@pytest.mark.parametrize("ems", ["thermostat", "follower"])
def test_energy_balance_closes_and_the_soc_stays_in_its_window(ems):
    """Fuel x generator efficiency + battery chemical energy = kinetic + road and hull loads + every loss, to
    1e-9 of the total, on the lake tour from a low charge (the engine runs), with each EMS."""
    mission = load_mission("lake_tour")
    veh = load_vehicle(overrides={"soc_initial": 0.32})
    pt = run_mission(mission, veh, CONSISTENT, ems)
    m = mission_summary(pt)
    assert m["energy_balance_rel_error"] < 1e-9
    assert m["fuel_kg"] > 0.0 and m["engine_starts"] >= 1
    assert veh.soc_min <= m["soc_min"] and m["soc_max"] <= veh.soc_max
    lg = pt.ledger
    # the generator is off or within its BSFC model's load range (20-100 %): braking leaves room for it
    gen = np.asarray(lg.series["P_generator"]) / (veh.generator_power_kw * 1e3)
    assert np.all((gen == 0.0) | ((gen >= 0.2 - 1e-12) & (gen <= 1.0 + 1e-12)))
    # and the battery never takes more than its charge limit
    assert np.min(lg.series["P_battery"]) >= -veh.battery_charge_power_kw * 1e3 * (1 + 1e-9)
    # the road loads against the physics directly: the rolling resistance on a level road is f m g per metre
    land_m = lg.distance_m - 4 * (2000.0 + 10.0 + 6.0)  # the crossings and the egresses (their loads lumped)
    assert lg.rolling_J == pytest.approx(veh.rolling_coefficient * veh.weight_N * land_m, rel=1e-9)


def test_range_at_constant_speed_is_the_hand_value(tmp_path):
    """Battery only, at a constant 40 km/h on a level road: the consumption per metre is the road load over
    the driveline and motor efficiencies plus R I^2 / v, with I from V_oc(SOC) I - R I^2 = P (at the mean
    SOC); the simulated SOC after 10 km against the same ODE integrated by another method (scipy)."""
    veh = load_vehicle(overrides={"thermostat_soc_low": 0.15, "soc_min": 0.15, "soc_initial": 0.9})
    v = 40.0 / 3.6
    t = np.arange(0.0, 911.0)  # 910 s at 40 km/h: 10.1 km
    pt = Powertrain(veh, CONSISTENT, "thermostat")
    pt.v = v  # already at speed
    pt.drive_cycle(t, np.full(t.size, v))
    f = phases.land_forces(v, 0.0, veh, 0.0, CONSISTENT)
    shaft = float(f["F_f"] + f["F_w"]) * v / 0.975**2  # through the consistent model's two gear stages
    omega = v * veh.wheel_gear_ratio / veh.wheel_radius_m
    k_c, k_i, k_w, c = motor.loss_coefficients(veh)
    power = shaft + k_c * (shaft / omega) ** 2 + k_i * omega + k_w * omega**3 + c  # the loss map by hand
    q = battery.charge_capacity_C(veh)
    ode = solve_ivp(lambda _t, y: [-battery.current_for_power(power, y[0], veh) / q], (0.0, t[-1]), [0.9],
                    rtol=1e-11, atol=1e-13)
    assert pt.soc == pytest.approx(ode.y[0, -1], abs=2e-6)  # the simulator's explicit 1 s steps
    m = mission_summary(pt)
    i_mid = battery.current_for_power(power, 0.5 * (0.9 + pt.soc), veh)
    per_m = (power + veh.battery_resistance_ohm * i_mid**2) / v
    usable = (veh.soc_max - veh.soc_min) * veh.battery_capacity_kwh * 3.6e6
    assert m["range_battery_km"] == pytest.approx(usable / per_m / 1e3, rel=1e-4)
    assert m["trace_miss"]["time_s"] == 0.0


def test_mission_cli_writes_its_report_for_each_ems(tmp_path):
    for ems in ("thermostat", "follower", "optimal"):
        out = tmp_path / ems
        proc = subprocess.run([sys.executable, "-m", "hepsopt", "mission", "lake_tour", "--ems", ems, "--out",
                               str(out)], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        data = json.loads((out / "mission.json").read_text())
        for key in ("fuel_kg", "fuel_J", "battery_energy_J", "traction_energy_J", "losses_J",
                    "energy_balance_rel_error", "range_km", "engine_on_s", "engine_starts", "soc_min", "soc_max",
                    "trace_miss"):
            assert key in data
        assert data["energy_balance_rel_error"] < 1e-9 and data["ems"] == ems
        assert (out / "timeseries.csv").stat().st_size > 1000 and (out / "mission.png").stat().st_size > 10_000
        if ems == "optimal":  # charge-sustaining, verified by its replay
            assert data["optimal"]["status"] == "Solve_Succeeded" and data["optimal"]["replay_soc_error"] < 1e-9
            assert data["soc_final"] == pytest.approx(0.8, abs=1e-9)
            # the run's page, in a real browser: its numbers are mission.json's
            from browser_check import check_report

            check_report(out / "report.html", {k: data[k] for k in ("fuel_kg", "distance_km", "duration_s",
                                                                    "soc_final", "energy_balance_rel_error")},
                         "mission")
            page = (out / "report.html").read_text()
            assert "Energy ledger (kJ)" in page and "Optimal EMS" in page and "python -m hepsopt mission" in page
    bad = tmp_path / "bad.toml"
    bad.write_text('kind = "mission"\n[[segments]]\nkind = "water"\ndistance_km = 2.0\nspeed_kmh = 90.0\n')
    proc = subprocess.run([sys.executable, "-m", "hepsopt", "mission", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2 and "speed_kmh = 90.0: allowed 0.1 to 30" in proc.stderr
    assert "Traceback" not in proc.stderr


def _short_demand(soc_initial):
    """One WLTC Low cycle and a 1 km crossing: the steps and the motor's electrical power."""
    from hepsopt.hybrid import load_cycle

    veh = load_vehicle(overrides={"soc_initial": soc_initial})
    pt = Powertrain(veh, CONSISTENT, "schedule", soc_window=False)
    t, v = load_cycle("wltc_low_3")
    pt.drive_cycle(t, v)
    pt.cross_water(1000.0, 6.0 / 3.6)
    dt = np.diff(np.append(pt.ledger.series["t"], pt.t))
    return veh, dt, np.asarray(pt.ledger.series["P_motor"])


@pytest.mark.parametrize("rule", ["thermostat", "follower"])
def test_optimal_ems_uses_no_more_fuel_than_a_rule_to_the_same_final_soc(rule):
    """One lap of the lake tour from a low charge, so that the rules run the engine: the optimal EMS to the
    rule's own final SOC burns no more fuel than the rule; its schedule replayed by the simulator gives its SOC
    (1e-9) and its fuel (1e-7); the energy balance closes; the SOC stays in its window."""
    import dataclasses

    from hepsopt.hybrid.ems import optimal_mission

    mission = dataclasses.replace(load_mission("lake_tour"), repeats=1)
    veh = load_vehicle(overrides={"soc_initial": 0.32})
    ref = mission_summary(run_mission(mission, veh, CONSISTENT, rule))
    assert ref["engine_starts"] >= 1
    pt, sol = optimal_mission(mission, veh, CONSISTENT, soc_final=ref["soc_final"])
    m = mission_summary(pt)
    assert sol.fuel_kg <= ref["fuel_kg"] * (1 - 0.01)  # it saves at least 1 % here
    assert m["fuel_kg"] == pytest.approx(sol.fuel_kg, rel=1e-7) and sol.replay_soc_error < 1e-9
    assert m["soc_final"] == pytest.approx(ref["soc_final"], abs=1e-9)
    assert m["energy_balance_rel_error"] < 1e-9
    assert veh.soc_min - 1e-9 <= m["soc_min"] and m["soc_max"] <= veh.soc_max + 1e-9
    assert m["distance_km"] == pytest.approx(ref["distance_km"], rel=1e-12)  # the same motion


@pytest.mark.slow
def test_optimal_ems_against_dynamic_programming_on_the_whole_lake_tour():
    """A second method on the same discrete problem, the whole lake tour (four laps, 10,884 steps): backward
    DP on an SOC grid. Its policy, a restriction of the NLP's controls, needs at least the NLP's fuel and
    comes within 1 % of it at 401 x 41 (measured 0.07 %; 0.05 % at 801 x 41), from 7 % at 201 x 41: it
    converges to the NLP from above. (With infeasible grid points at infinite cost it gave 115.8 kg on
    both grids: the infinity spread through the interpolation.)"""
    from hepsopt.hybrid.ems import dynamic_programming, mission_demand, solve_optimal_ems

    veh = load_vehicle()
    dt, p_motor = mission_demand(load_mission("lake_tour"), veh, CONSISTENT)
    assert dt.size == 10884  # four laps; each egress of 7.80 s in steps of at most EGRESS_STEP_S
    nlp = solve_optimal_ems(dt, p_motor, veh)
    coarse, _ = dynamic_programming(dt, p_motor, veh, None, n_soc=201, n_power=41)
    fine, sched = dynamic_programming(dt, p_motor, veh, None, n_soc=401, n_power=41)
    assert nlp.fuel_kg - 1e-6 <= fine < coarse
    assert fine == pytest.approx(nlp.fuel_kg, rel=0.01)
    assert abs(coarse - nlp.fuel_kg) > 5 * abs(fine - nlp.fuel_kg)
    assert np.all(sched >= -1e-9) and np.all(sched <= veh.generator_power_kw * 1e3 + 1e-6)


def test_optimal_ems_charge_sustaining_and_infeasible_final_soc():
    """Charge-sustaining by default (the final SOC is the initial); a final SOC out of the window is refused."""
    from hepsopt.errors import InputError
    from hepsopt.hybrid.ems import solve_optimal_ems

    veh, dt, p_motor = _short_demand(0.5)
    sol = solve_optimal_ems(dt, p_motor, veh)
    assert sol.soc[-1] == pytest.approx(0.5, abs=1e-9) and sol.fuel_kg > 0.0
    # the fuel's energy at the best point covers the demand's net energy plus the losses it cannot avoid
    net = float(np.sum(p_motor * dt))
    fuel_floor = net * veh.generator_best_bsfc_g_kwh / 3.6e9
    assert fuel_floor < sol.fuel_kg < 1.05 * fuel_floor
    with pytest.raises(InputError, match="final SOC 0.99: allowed soc_min 0.15 to soc_max 0.95"):
        solve_optimal_ems(dt, p_motor, veh, soc_final=0.99)


def _egress_mission(tmp_path, tail: str):
    """A mission of the min_time_egress climb (``tail``: its law, or the segments after it), run under the
    thermostat with the packaged vehicle."""
    path = tmp_path / "shore.toml"
    path.write_text('kind = "mission"\n[[segments]]\nkind = "egress"\nproblem = "min_time_egress"\n' + tail)
    return run_mission(load_mission(str(path)), load_vehicle(), CONSISTENT, "thermostat")


def test_egress_segment_draws_the_envelope_runs_energy(tmp_path):
    """An egress in a mission: the battery and generator see exactly the electrical energy and the time of the
    egress problem's full-envelope run (computed here by the egress solver directly), the vehicle leaves at its
    final speed, and the mission's energy balance still closes."""
    from hepsopt.egress import EgressSolver, parameter_vector
    from hepsopt.problems import load_problem

    pt = _egress_mission(tmp_path, '[[segments]]\nkind = "idle"\nduration_s = 5.0\n')
    problem = load_problem("min_time_egress")
    run = EgressSolver(problem, CONSISTENT).envelope(parameter_vector(problem.vehicle(), problem))
    motor = np.asarray(pt.ledger.series["P_motor"])
    dt = np.diff(np.append(pt.ledger.series["t"], pt.t))
    drawn = float(run.trajectories[-1].states["E_batt"][-1])
    assert float(np.sum(motor[:-5] * dt[:-5])) == pytest.approx(drawn, rel=1e-9)
    assert pt.t == pytest.approx(run.final_time_s + 5.0, rel=1e-12)  # five idle steps after it
    assert pt.ledger.series["v"][-6] == pytest.approx(float(run.trajectories[-1].v[-1]), rel=1e-12)
    assert pt.ledger.series["v"][-5] == 0.0 and pt.v == 0.0  # the idle brakes to rest first
    assert mission_summary(pt)["energy_balance_rel_error"] < 1e-9
    bad = tmp_path / "bad.toml"
    bad.write_text('kind = "mission"\n[[segments]]\nkind = "egress"\nproblem = "min_time_egress"\nlaw = "fast"\n')
    with pytest.raises(InputError, match="law = 'fast': allowed envelope, optimal"):
        load_mission(str(bad))


def test_a_crossing_slows_to_what_an_empty_battery_and_the_generator_give():
    """A 2 kW generator (its best point 1.6 kW, below the 6 km/h crossing's demand) and a nearly empty pack:
    once the SOC is at the bottom of its window the boat sails at the speed whose electrical power is the
    generator's 1.6 kW (solved here independently by bisection), the SOC stays in its window exactly, the whole
    distance is sailed and the trace miss records the time and distance lost."""
    from scipy.optimize import bisect

    veh = load_vehicle(overrides={"generator_power_kw": 2.0, "soc_initial": 0.16})
    pt = Powertrain(veh, CONSISTENT, "thermostat")
    pt.cross_water(3000.0, 6.0 / 3.6)
    s = {k: np.asarray(v) for k, v in pt.ledger.series.items()}
    slow = s["v"] < s["v_target"] - 1e-9
    dt = np.diff(np.append(s["t"], pt.t))
    assert slow.sum() > 100 and pt.ledger.time_short_s == pytest.approx(float(dt[slow].sum()), rel=1e-12)
    # the first slow step still has the last of the battery above soc_min; from then on the generator alone
    assert 1600.0 < s["P_motor"][slow][0] < 1600.0 + veh.battery_discharge_power_kw * 1e3
    assert s["P_motor"][slow][1:] == pytest.approx(1600.0, rel=1e-8)
    v_hand = bisect(lambda x: pt._water_power(x)[3] - 1600.0, 0.1, 6.0 / 3.6, xtol=1e-12)
    assert np.median(s["v"][slow]) == pytest.approx(v_hand, rel=1e-6)
    assert s["soc"].min() >= veh.soc_min - 1e-12  # the BMS's limit: never below, not even by a step
    assert pt.ledger.distance_m == pytest.approx(3000.0, rel=1e-9) and pt.ledger.distance_short_m > 0.0


def _cycle_mission(tmp_path, rows: list[tuple[float, float]], name: str) -> str:
    csv = tmp_path / f"{name}.csv"
    csv.write_text("t_s,v_m_s\n" + "".join(f"{t:g},{v:g}\n" for t, v in rows))
    path = tmp_path / f"{name}.toml"
    path.write_text(f'kind = "mission"\n[[segments]]\nkind = "cycle"\ncycle = "{csv.name}"\n')
    return str(path)


@pytest.mark.parametrize("rows, ems", [
    ([(0.0, 15.0), (18000.0, 15.0)], "thermostat"),   # 5 h at 54 km/h: far more than the pack and generator
    ([(0.0, 0.0), (1e7, 5.0)], "thermostat"),          # one step of 1e7 s (SOC -215 before)
    ([(float(t), 15.0) for t in range(0, 18001, 1)], "follower"),
])
def test_the_soc_never_leaves_its_window(tmp_path, rows, ems):
    """However long a step and however hard the trace, the battery gives no more than takes its SOC to soc_min
    in the step (a BMS's limit): the vehicle slows (trace miss) and the energy balance still closes."""
    mission = load_mission(_cycle_mission(tmp_path, rows, "hard"))
    veh = load_vehicle(overrides={"generator_power_kw": 2.0})
    pt = run_mission(mission, veh, CONSISTENT, ems)
    m = mission_summary(pt)
    assert veh.soc_min - 1e-12 <= m["soc_min"] and m["soc_max"] <= veh.soc_max + 1e-12
    assert m["trace_miss"]["time_s"] > 0.0 and m["energy_balance_rel_error"] < 1e-9


def test_the_battery_limit_lands_the_soc_on_soc_min_in_one_step():
    """The energy-limited discharge power, from the pack's own step (hand check): V_oc I - R I^2 with
    I = (SOC - soc_min) Q / dt, and a step at that power ends exactly at soc_min."""
    from hepsopt.physics import battery

    veh = load_vehicle(overrides={"soc_initial": 0.16})
    pt = Powertrain(veh, CONSISTENT, "thermostat")
    dt = 60.0
    q = float(battery.charge_capacity_C(veh))
    i = (0.16 - veh.soc_min) * q / dt
    ocv = float(battery.open_circuit_voltage(0.16, veh))
    hand = ocv * i - veh.battery_resistance_ohm * i * i
    assert pt.discharge_limit_W(dt) == pytest.approx(hand, rel=1e-12)
    assert hand < veh.battery_discharge_power_kw * 1e3
    assert battery.step(hand, 0.16, dt, veh)[0] == pytest.approx(veh.soc_min, abs=1e-12)
    assert pt.discharge_limit_W(0.001) == veh.battery_discharge_power_kw * 1e3  # a short step: the C-rate binds


def test_the_optimal_ems_on_a_small_pack_and_when_nothing_can_do_it(tmp_path):
    """A 3 kWh pack: the demand no longer depends on an SOC path (it drifted to -0.947 and crashed with a
    traceback), so the optimal EMS solves, within the window; a final SOC the generator cannot reach is exit 3
    with one line naming the limit."""
    env = {**os.environ, "HEPSOPT_KERNEL_CACHE": "off"}
    ok = subprocess.run([sys.executable, "-m", "hepsopt", "mission", "lake_tour", "--ems", "optimal", "--set",
                         "battery_capacity_kwh=3", "--out", str(tmp_path / "small")], capture_output=True, text=True,
                        env=env, timeout=600)
    assert ok.returncode == 0, ok.stderr
    data = json.loads((tmp_path / "small" / "mission.json").read_text())
    assert data["vehicle"]["battery"]["battery_capacity_kwh"] == 3.0
    assert 0.15 - 1e-9 <= data["soc_min"] and data["soc_max"] <= 0.95 + 1e-9
    assert data["optimal"]["replay_soc_error"] < 1e-8
    bad = subprocess.run([sys.executable, "-m", "hepsopt", "mission", "lake_tour", "--ems", "optimal", "--set",
                          "generator_power_kw=1", "--final-soc", "0.9", "--out", str(tmp_path / "bad")],
                         capture_output=True, text=True, env=env, timeout=600)
    assert bad.returncode == 3, bad.stderr
    (line,) = bad.stderr.strip().splitlines()
    reached = re.fullmatch(r"hepsopt: error: infeasible: final SOC 0.9: the generator at its 1 kW rating whenever the "
                           r"battery can take it reaches only SOC (0\.\d{4}) by the end", line)
    assert reached and 0.3 < float(reached.group(1)) < 0.6  # measured 0.4150: below the 0.9 asked


def test_an_optimal_egress_segment_draws_the_optimal_climbs_energy(tmp_path):
    """``law = "optimal"``: the segment's electricity is the time-optimal solve's (it was refused: the solve's
    status 'optimal' was compared with IPOPT's names)."""
    from hepsopt.egress import EgressSolver
    from hepsopt.problems import load_problem

    pt = _egress_mission(tmp_path, 'law = "optimal"\n')
    problem = load_problem("min_time_egress")
    res = EgressSolver(problem, CONSISTENT).solve(problem.vehicle(), problem, verify=False)
    motor = np.asarray(pt.ledger.series["P_motor"])
    dt = np.diff(np.append(pt.ledger.series["t"], pt.t))
    assert float(np.sum(motor * dt)) == pytest.approx(res.energy_J, rel=1e-9)
    assert pt.t == pytest.approx(res.final_time_s, rel=1e-12)
    assert mission_summary(pt)["energy_balance_rel_error"] < 1e-9


@pytest.mark.slow
def test_ctrl_c_during_an_optimal_mission_exits_130_with_one_line(tmp_path):
    """SIGINT while IPOPT solves the optimal EMS: exit 130, 'hepsopt: interrupted' and nothing else (it was
    exit 2 with IPOPT's NonIpopt_Exception_Thrown as an infeasible schedule)."""
    import signal
    import time

    env = {**os.environ, "HEPSOPT_KERNEL_CACHE": "off"}
    proc = subprocess.Popen([sys.executable, "-m", "hepsopt", "mission", "lake_tour", "--ems", "optimal", "--out",
                             str(tmp_path / "m")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(7.0)  # the demand pass (about 3 s) and the NLP's build are done: IPOPT iterates (about 7 s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the mission finished before the signal")
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["hepsopt: interrupted"]


@pytest.mark.slow
def test_the_optimal_ems_on_the_range_sizings_own_design():
    """The battery and generator `size size_range` finds (5.469 kWh, 1.933 kW: a 10.9 kW pack) on the lake
    tour: charge-sustaining is beyond its generator (exit 3, the final SOC named with the SOC it can reach);
    to the SOC it can reach, the optimal EMS solves within the window. (It crashed with a traceback.)"""
    from hepsopt.errors import InfeasibleError
    from hepsopt.hybrid.ems import optimal_mission
    from hepsopt.hybrid.energy_sizing import design_vehicle, load_range_sizing

    veh = design_vehicle(load_range_sizing("size_range"), load_vehicle(), 5.469177767650343, 1.9326167959750333)
    mission = load_mission("lake_tour")
    with pytest.raises(InfeasibleError, match=r"^infeasible: final SOC 0.8: the generator at its 1.93262 kW rating "
                                              r"whenever the battery can take it reaches only SOC 0.606"):
        optimal_mission(mission, veh, CONSISTENT)
    pt, sol = optimal_mission(mission, veh, CONSISTENT, soc_final=0.4)
    m = mission_summary(pt)
    assert veh.soc_min - 1e-9 <= m["soc_min"] and m["soc_max"] <= veh.soc_max + 1e-9
    assert m["soc_final"] == pytest.approx(0.4, abs=1e-8) and sol.replay_soc_error < 1e-8
