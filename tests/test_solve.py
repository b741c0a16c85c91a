"""Optimal egress: optimality against the envelope law, verification, traction, infeasibility, the CLI."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hepsopt.api import solve_problem
from hepsopt.egress import EgressSolver
from hepsopt.errors import InfeasibleError
from hepsopt.problems import load_problem


@pytest.fixture(scope="module")
def min_time():
    return solve_problem("min_time_egress")


@pytest.mark.slow
def test_min_time_egress_is_optimal_verified_and_beats_the_envelope_law(min_time):
    problem, vehicle, res, _ = min_time
    assert res.status == "optimal"
    assert res.verification["max_rel_error"] < 1e-4
    # never worse than the best feasible forward simulation (full envelope, traction-limited)
    assert res.final_time_s <= res.envelope_time_s * (1 + 1e-6)
    assert res.collocation_error < 1e-5
    # linkage: every state continuous across the phase boundaries, and time too
    for a, b in zip(res.solution.phases[:-1], res.solution.phases[1:], strict=True):
        assert np.allclose(a.x[:, -1], b.x[:, 0], rtol=1e-9, atol=1e-9)
        assert b.t_start == pytest.approx(a.t_start + a.duration)
    water, transition, land = res.solution.phases
    assert water.x[0, 0] == pytest.approx(-10.0) and water.x[1, 0] == pytest.approx(0.0, abs=1e-9)
    assert water.x[0, -1] == pytest.approx(0.0, abs=1e-9) and land.x[0, -1] == pytest.approx(6.0, abs=1e-9)
    # the motor limits hold at every collocation point (outputs in SI)
    for out in res.outputs:
        assert np.all(out["T_motor"][1:] <= out["T_max"][1:] * (1 + 1e-6))
        assert np.all(out["P_shaft"][1:] <= out["P_max"][1:] * (1 + 1e-6))
    # one machine, one speed: P = T omega at the one shaft speed, the envelope at that speed; afloat the motor turns
    # with the propeller, aground with the wheels plus the wheel clutch's slip; a driven propeller never faster
    for name, out in zip(problem.phases, res.outputs, strict=True):
        omega = out["omega_motor"]
        np.testing.assert_allclose(out["P_shaft"], out["T_motor"] * omega, rtol=1e-12, atol=1e-9)
        envelope = np.minimum(vehicle.max_torque_nm, vehicle.peak_power_W / np.maximum(omega, 1e-3))
        np.testing.assert_allclose(out["T_max"], envelope, rtol=1e-9)
        if name == "water":
            np.testing.assert_allclose(omega, out["omega_prop"], rtol=1e-12)
            assert np.all(out["omega_slip"] == 0.0) and np.all(out["T_wheel"] == 0.0)
        else:
            np.testing.assert_allclose(omega, out["omega_wheel"] + out["omega_slip"], rtol=1e-12)
            driven = out["T_prop"] > 1e-3
            assert np.all(out["omega_prop"][driven] <= omega[driven] * (1 + 1e-6))
            assert np.all(out["P_clutch_loss"] >= -1e-3)  # (the slip >= 0 within IPOPT's bound tolerance)
    tr = res.outputs[1]
    assert tr["omega_slip"].max() > 100.0 and tr["T_prop"].max() > 10.0  # at the toe the clutch slips to push
    # and between the points, along the polynomials (the verification's check at 41 times an interval): the
    # refinement halves the intervals that pass a limit there by more than 1e-3 of its row's scale (0.1 N*m,
    # 10 W, 1 N), so the wheels keep within 1 N of mu*N_rear (1.02 N before, 3.2e-4 of its peak) and the
    # motor within 0.1 N*m (measured 0.007 N*m) and 10 W
    between = {(e["phase"], e["limit"]): e for e in res.verification["limits_between_points"]}
    assert {name for _, name in between} >= {"torque", "power", "traction", "front_load"}
    assert all(e["excess"] <= 1.0 for (_, name), e in between.items() if name == "traction")
    assert all(e["excess"] <= 0.1 for (_, name), e in between.items() if name == "torque")
    assert all(e["excess"] <= 10.0 for (_, name), e in between.items() if name == "power")
    assert any(ps.over_limits > 0 for ps in res.passes)  # the first mesh passed a limit between its points
    assert 0.0 < res.verification["worst_limit_excess_rel"] < 1e-3
    assert between[("land", "traction")]["excess"] < 0.0  # the ramp's climb is power-limited, not traction
    # on the slipway the wheels take the load as the buoyancy goes: at the toe the rear wheels just touch (N_rear ~ 0)
    # while the front axle, on the ramp since the first contact, carries what the buoyancy does not
    water_out, tr_out = res.outputs[0], res.outputs[1]
    assert 0.4 * vehicle.weight_N < tr_out["buoyancy"][0] < 0.6 * vehicle.weight_N
    assert abs(tr_out["N_rear"][0]) < 1.0 and tr_out["N_rear"][-1] > 4000.0
    assert tr_out["N_front"][0] == pytest.approx((vehicle.weight_N - tr_out["buoyancy"][0]) * math.cos(math.radians(8)),
                                                 abs=0.1)  # N_rear(0) is zero to 0.05 N
    # the floating hull and the touching one are the same hull: continuous at the toe (the controls, and what
    # follows from them, need not be: the phases' control polynomials are not linked)
    for name in ("draft", "buoyancy", "R", "immersion", "N_front"):
        assert water_out[name][-1] == pytest.approx(tr_out[name][0], rel=1e-6, abs=1e-6), name
    # afloat far out the hull floats level at its Archimedes draft, all its weight on the buoyancy
    assert water_out["buoyancy"][0] == pytest.approx(vehicle.weight_N, rel=1e-9)
    # a wheeled amphibian's speed at the toe (issue: below 11 km/h; it was 16.3 km/h within 10 m)
    assert 3.6 * water_out["v"][-1] < 11.0 and 3.6 * water_out["v"].max() < 11.0
    # the validity list is always there; this hull is outside Holtrop-Mennen's L/B and B/T
    assert {(e["model"], e["quantity"]) for e in res.validity} >= {("holtrop_bluff", "L/B"), ("holtrop_bluff", "B/T")}


@pytest.mark.slow
def test_min_energy_uses_less_energy_than_min_time_within_the_time_bound(min_time):
    _, _, fast, _ = min_time
    problem, _, res, _ = solve_problem("min_energy_egress")
    assert res.status == "optimal" and res.verification["max_rel_error"] < 1e-4
    assert res.energy_J < 0.9 * fast.energy_J
    assert res.final_time_s <= problem.parameters["max_time_s"] + 1e-6
    assert res.final_time_s > fast.final_time_s
    # the torque falls off the limit inside an interval on the ramp, where the degree-2 control polynomial
    # bulged to 62.67 N*m between the points (T_max 61.99 N*m, 1.1 %) until the refinement halved it: now
    # within 0.1 N*m of every limit's scale between the points (measured: all limits hold but the tyre's,
    # 0.045 N over mu*N_rear)
    between = res.verification["limits_between_points"]
    assert all(e["excess"] <= 0.1 for e in between if e["limit"] == "torque")
    assert all(e["excess"] <= 1.0 for e in between if e["limit"] == "traction")
    assert any(ps.over_limits > 0 for ps in res.passes)


@pytest.mark.slow
def test_traction_limit_binds_on_a_low_friction_ramp():
    """mu = 0.32 on 8 deg: mu*N_rear = 1476 N is below the motor's 1571 N (T_max through the two gear stages;
    1648 N with the paper's 0.9995), so adhesion sets the climb."""
    problem, vehicle, res, _ = solve_problem("min_time_egress", values={"friction": 0.32})
    land = res.outputs[2]
    assert res.status == "optimal"
    # at the foot of the ramp the propeller, still dipping, shares the motor's power with the wheels (the wheel
    # clutch slipping, so the motor turns the propeller faster than the wheels: 43 N of thrust); once it is
    # out of the water (immersion < 2 %) the climb is adhesion-limited at every collocation point but those of the
    # last interval (the last 10 ms), whose controls the time hardly needs (within 0.1 %: near the end the
    # regularisation trades a fraction of a newton; measured 0.12 % and 0.44 % at the last interval's first two
    # points on one of the NLP's neighbouring local optima, 4e-6 s slower), and well below the motor's
    # torque-limited 1648 N, so adhesion, not the motor, is what binds
    dry = np.flatnonzero(land["immersion"][:-3] < 0.02)
    dry = dry[dry > 0]
    assert dry.size > 10 and land["thrust_net"][:dry[0]].max() > 20.0
    np.testing.assert_allclose(land["F_wheel"][dry], land["F_traction_max"][dry], rtol=1e-3)
    assert np.median(np.abs(land["F_wheel"][dry] / land["F_traction_max"][dry] - 1)) < 1e-5
    assert land["T_wheel"][dry].max() < 0.99 * vehicle.max_torque_nm
    # hand check of the limit: mu * N_rear on a static 8 deg ramp
    import math
    th = math.radians(8.0)
    w = vehicle.weight_N
    n_rear = w * (1 - vehicle.front_axle_fraction) * math.cos(th) + w * math.sin(th) * vehicle.cg_height_m \
        / vehicle.wheelbase_m
    assert land["F_traction_max"][-1] == pytest.approx(0.32 * n_rear, rel=1e-9)
    assert 0.32 * n_rear < 0.975**2 * vehicle.wheel_gear_ratio * vehicle.max_torque_nm / vehicle.wheel_radius_m


@pytest.mark.parametrize("values, limit", [({"friction": 0.2, "end_distance_m": 40.0}, "tyre adhesion"),
                                           ({"slipway_angle_deg": 14.0, "end_distance_m": 40.0}, "motor torque")])
def test_infeasible_egress_is_diagnosed(values, limit):
    """Momentum from the water carries the vehicle a few metres past a deficit; a 40 m ramp it cannot."""
    problem = load_problem("min_time_egress").with_values(values)
    with pytest.raises(InfeasibleError) as exc:
        EgressSolver(problem).solve(problem.vehicle())
    msg = str(exc.value)
    assert limit in msg and "stalls in the land phase" in msg and "\n" not in msg


def test_warm_resolve_at_a_nearby_angle_matches_a_cold_solve_in_fewer_iterations():
    problem = load_problem("paper_transition")
    solver = EgressSolver(problem)
    solver.solve(problem.vehicle(), refine=False, verify=False)
    near = problem.with_values({"slipway_angle_deg": 10.3})
    warm = solver.solve(near.vehicle(), near, warm=True, refine=False, verify=False)
    cold_solver = EgressSolver(near)
    cold = cold_solver.solve(near.vehicle(), refine=False, verify=False)
    assert warm.final_time_s == pytest.approx(cold.final_time_s, rel=1e-7)
    assert warm.iterations < cold.iterations


def _run(*args):
    return subprocess.run([sys.executable, "-m", "hepsopt", *args], capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_cli_solve_paper_transition_writes_solution_csv_and_plots(tmp_path):
    r = _run("solve", "paper_transition", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "solution.json").read_text())
    for key in ("status", "objective", "final_time_s", "energy_J", "phases", "verification", "timing", "iterations",
                "validity"):
        assert key in data
    # the hull is outside Holtrop-Mennen's L/B and B/T: listed in solution.json, one warning line each on stderr
    assert {(e["model"], e["quantity"]) for e in data["validity"]} == {("holtrop_bluff", "L/B"),
                                                                      ("holtrop_bluff", "B/T")}
    assert all(set(e) >= {"model", "quantity", "value", "range", "where"} for e in data["validity"])
    warnings = [line for line in r.stderr.splitlines() if line.startswith("hepsopt: warning:")]
    assert len(warnings) == 2 and any("L/B = 2.28" in w for w in warnings)
    assert data["status"] == "optimal" and data["verification"]["max_rel_error"] < 1e-4
    # the linear solver (MUMPS by default) and every IPOPT attempt, pass by pass
    assert data["linear_solver"]["configured"] == "mumps" and data["linear_solver"]["used"] == ["mumps"]
    assert data["linear_solver"]["attempts"] == sum(len(ps["attempts"]) for ps in data["refinement"])
    assert all(a["linear_solver"] == "mumps" for ps in data["refinement"] for a in ps["attempts"])
    assert [ps["iterations"] for ps in data["refinement"]] == [
        sum(a["iterations"] for a in ps["attempts"]) for ps in data["refinement"]]
    # the regularisation homotopy: the passes at 1e-4, the last at the problem's own 1e-6, each pass line naming it
    weights = [ps["regularization"] for ps in data["refinement"]]
    assert weights[0] == 1e-4 and weights[-1] == 1e-6 and sorted(weights, reverse=True) == weights
    assert sum("regularisation 1e-06" in line for line in r.stdout.splitlines()) >= 1
    assert "linear solver    mumps (MUMPS (the default)); no retry" in r.stdout
    assert data["timing"]["build_s"] > 0 and data["timing"]["solve_s"] > 0
    assert data["phases"][0]["trajectory"]["s"][-1] == pytest.approx(data["phases"][1]["trajectory"]["s"][0])
    assert data["phases"][-1]["trajectory"]["s"][-1] == pytest.approx(2.391, abs=1e-8)
    for f in ("trajectory.csv", "motion.png", "motor_envelope.png", "traction.png", "draft_buoyancy.png",
              "resistance.png"):
        assert (tmp_path / f).stat().st_size > 0
    assert "verification" in r.stdout and "mesh pass 0" in r.stdout
    # the run's page, in a real browser: self-contained, every figure shown, its numbers solution.json's
    from browser_check import check_report

    keys = check_report(tmp_path / "report.html", {"status": "optimal", **{k: data[k] for k in (
        "objective", "final_time_s", "energy_J", "peak_shaft_power_W", "iterations", "collocation_error")},
        "verification.max_rel_error": data["verification"]["max_rel_error"]}, "solve")
    assert len(keys) >= 9
    page = (tmp_path / "report.html").read_text()
    assert "holtrop_bluff" in page and "python -m hepsopt solve paper_transition" in page and "linear solver" in page


@pytest.mark.parametrize("args, code, fragment", [
    (["solve", "no_such_problem"], 2, "unknown problem 'no_such_problem'"),
    (["solve", "min_time_egress", "--set", "slipway_angle_deg=90"], 2,
     "slipway_angle_deg = 90.0 is out of range: allowed 0.5 to 45 deg"),
    (["solve", "min_time_egress", "--set", "mass_kg=-860"], 2, "mass_kg = -860.0 is out of range"),
    (["solve", "min_time_egress", "--set", "wingspan_m=3"], 2, "--set wingspan_m: unknown parameter"),
    (["solve", "min_time_egress", "--set", "friction=0.2", "--set", "end_distance_m=40"], 3,
     "binding limit: tyre adhesion"),
])
def test_cli_solve_errors_are_one_line(args, code, fragment):
    r = _run(*args)
    assert r.returncode == code
    assert fragment in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_malformed_problem_file_is_a_one_line_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nobjective = "fastest"\n')
    r = _run("solve", str(bad))
    assert r.returncode == 2 and "objective = 'fastest': allowed time, energy" in r.stderr
    bad.write_text("name = [unclosed\n")
    r = _run("solve", str(bad))
    assert r.returncode == 2 and "is not valid TOML" in r.stderr


def test_a_mesh_option_out_of_range_is_a_one_line_error(tmp_path):
    text = (Path(__file__).parents[1] / "problems" / "paper_transition.toml").read_text()
    bad = tmp_path / "corners.toml"
    bad.write_text(text.replace("max_passes = 6", "max_passes = 6\ncorner_resolution = 0.7"))
    r = _run("solve", str(bad))
    assert r.returncode == 2 and "[mesh] corner_resolution = 0.7: allowed 0 to 0.5" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    bad.write_text(text.replace("max_passes = 6", "max_passes = 6\nlimit_tolerance = -1e-3"))
    r = _run("solve", str(bad))
    assert r.returncode == 2 and "[mesh] limit_tolerance = -0.001: allowed 0 to 1" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
