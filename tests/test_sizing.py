"""Sizing by co-design: hand optima, shared design variables, infeasibility, bad input, the shipped sizing."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from hepsopt.errors import InputError
from hepsopt.ocp.codesign import CoDesignNLP, DesignVariables, Scenario
from hepsopt.ocp.multiphase import Mesh, MultiphaseOCP, Phase
from hepsopt.ocp.solution import PhaseSolution, Solution
from hepsopt.sizing import Sizer, load_sizing
from hepsopt.vehicle import load_vehicle

G = 9.81


def _slope_scenario(name: str, angle_deg: float, v0: float, length_m: float) -> tuple[Scenario, Solution]:
    """A 1000 kg point mass pushed up a slope by a constant force F (the design): s' = v, v' = F/m - g sin."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 4)  # F, m, angle, v0 ... L
    dyn = ca.Function("f", [x, u, p], [ca.vertcat(x[1], p[0] / p[1] - G * ca.sin(p[2]))])
    phase = Phase(name, ("s", "v"), ("dummy",), dyn, np.array([-10.0, 0.0]), np.array([100.0, 50.0]),
                  np.zeros(1), np.zeros(1), np.array([5.0, 1.0]), np.ones(1), duration_bounds=(0.1, 100.0),
                  duration_scale=4.0)
    x0, xf, t = ca.SX.sym("x0", 2), ca.SX.sym("xf", 2), ca.SX.sym("T", 1)
    boundary = ca.Function("b", [x0, xf, t, p], [ca.vertcat(x0[0], x0[1] - v0, xf[0] - length_m)])
    ocp = MultiphaseOCP([phase], 4, ca.Function("J", [x0, xf, t, p], [t[0]]), boundary, np.zeros(3), np.zeros(3),
                        objective_scale=4.0)
    z, q = ca.MX.sym("z", 1), ca.MX.sym("q", 3)
    params = ca.Function("p", [z, q], [ca.vertcat(z[0], q)])
    mesh = Mesh.uniform(6, 3)
    # the guess: constant acceleration 0.5 m/s2 over the distance
    a = 0.5
    t_end = (-v0 + math.sqrt(v0**2 + 2 * a * length_m)) / a
    tau = mesh.state_nodes() * t_end
    xg = np.vstack([v0 * tau + 0.5 * a * tau**2, v0 + a * tau])
    sol = Solution([PhaseSolution(name, ("s", "v"), ("dummy",), mesh.fractions, 3, 0.0, t_end, xg,
                                  np.zeros((1, tau.size - 1)))])
    scenario = Scenario(name, ocp, [mesh], params)
    scenario.q = np.array([1000.0, math.radians(angle_deg), 0.0])  # type: ignore[attr-defined]
    return scenario, sol


def test_least_constant_force_shared_by_two_slopes_is_the_hand_optimum():
    """min F such that each slope is climbed within its time: F* = m (2 (L - v0 T)/T^2 + g sin(theta)) of the
    harder slope; the other slope's time at that same F is the hand value sqrt-formula (one F for both)."""
    hard, g1 = _slope_scenario("hard", 10.0, 0.5, 5.0)
    easy, g2 = _slope_scenario("easy", 5.0, 0.0, 10.0)
    design = DesignVariables(("F",), np.array([100.0]), np.array([5000.0]), np.array([2000.0]))
    z, m = ca.MX.sym("z", 1), ca.MX.sym("m", 2)
    nlp = CoDesignNLP(design, [hard, easy], ca.Function("f", [z, m], [z[0]]), ca.Function("c", [z, m], [m]))
    res = nlp.solve([hard.q, easy.q], np.array([3000.0]), [g1, g2], np.full(2, -np.inf), np.array([4.0, 6.0]),
                    objective_scale=2000.0)
    assert res.success, res.status
    f_hand = 1000.0 * (2.0 * (5.0 - 0.5 * 4.0) / 16.0 + G * math.sin(math.radians(10.0)))
    assert res.design[0] == pytest.approx(f_hand, rel=1e-6)
    assert res.metrics[0] == pytest.approx(4.0, rel=1e-7)  # the hard slope binds
    a_easy = f_hand / 1000.0 - G * math.sin(math.radians(5.0))
    assert res.metrics[1] == pytest.approx(math.sqrt(2.0 * 10.0 / a_easy), rel=1e-6)
    # each scenario's trajectory ran at the one shared force: its acceleration is F*/m - g sin(theta)
    for sol, angle in ((res.solutions[0], 10.0), (res.solutions[1], 5.0)):
        ph = sol.phases[0]
        accel = np.diff(ph.x[1]) / np.diff(ph.t_nodes)
        assert np.allclose(accel, f_hand / 1000.0 - G * math.sin(math.radians(angle)), rtol=1e-6)
    # the easy slope alone needs less: the hand value 2 L / T^2 + g sin
    m1 = ca.MX.sym("m1", 1)
    alone = CoDesignNLP(design, [easy], ca.Function("f", [z, m1], [z[0]]), ca.Function("c", [z, m1], [m1]))
    r2 = alone.solve([easy.q], np.array([3000.0]), [g2], np.full(1, -np.inf), np.array([6.0]), objective_scale=2000.0)
    assert r2.design[0] == pytest.approx(1000.0 * (20.0 / 36.0 + G * math.sin(math.radians(5.0))), rel=1e-6)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


STEADY = """kind = "sizing"
name = "{name}"
[design.rated_power_kw]
lower = 3.0
upper = 20.0
start = 7.5
{extra}
[[requirements]]
name = "road_top_speed"
kind = "top_speed_land"
min_speed_kmh = 60.0
"""


def test_least_power_for_a_top_speed_is_the_hand_value(tmp_path):
    """P = F_res(m(P)) v / eta on a level road, with the motor mass (and so the rolling resistance) growing by
    1 / (2 kW/kg) with the rating: a linear fixed point solved by hand."""
    spec = load_sizing(str(_write(tmp_path / "s.toml", STEADY.format(name="p", extra=""))))
    res = Sizer(spec).run(grid=False)
    assert res.status == "optimal"
    veh = load_vehicle()
    v = 60.0 / 3.6
    eta = 0.975**2  # the consistent model's two gear stages
    alpha = veh.rolling_coefficient * G * v / eta / 1e3  # kW per kg of mass
    beta = 0.5 * veh.air_density_kg_m3 * veh.drag_area_m2 * v**3 / eta / 1e3
    per_kw = 1.0 / spec.mass_model["specific_power_kw_per_kg"]
    p_hand = (alpha * (veh.mass_kg - per_kw * veh.rated_power_kw) + beta) / (1.0 - alpha * per_kw)
    assert res.design["rated_power_kw"] == pytest.approx(p_hand, rel=1e-4)
    (road,) = res.requirements
    assert road.binding and road.value == pytest.approx(60.0, rel=1e-6)  # by simulation
    assert res.verification["all_met"]


CONFLICT = """kind = "sizing"
name = "conflict"
[design.max_torque_nm]
lower = 20.0
upper = 60.0
start = 50.0
[design.rated_power_kw]
lower = 3.0
upper = 20.0
start = 8.5
[design.max_speed_rpm]
lower = 3000.0
upper = 8000.0
start = 6000.0
[design.wheel_gear_ratio]
lower = 4.0
upper = 20.0
start = 8.0
[[requirements]]
name = "slipway_hold"
kind = "gradeability"
grade_percent = 36.397
speed_kmh = 1.0
vehicle = { mass_kg = 860.0, rolling_coefficient = 0.02 }
[[requirements]]
name = "road_top_speed"
kind = "top_speed_land"
min_speed_kmh = 60.0
[[requirements]]
name = "water_top_speed"
kind = "top_speed_water"
min_speed_kmh = 8.0
"""


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hepsopt", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=900)


def test_impossible_requirements_are_infeasible_and_the_conflict_is_named(tmp_path):
    """Holding 20 deg with at most 60 N*m needs a reduction of at least ~15.2, and 60 km/h at 8000 rpm allows
    at most 8000 rpm x r / v = 15.08: the two conflict; the water speed has nothing to do with it."""
    path = _write(tmp_path / "conflict.toml", CONFLICT)
    proc = _cli("size", str(path), "--out", str(tmp_path / "out"), "--no-grid")
    assert proc.returncode == 3, proc.stderr
    err = [line for line in proc.stderr.splitlines() if line.startswith("hepsopt: error")]
    assert len(err) == 1 and "Traceback" not in proc.stderr
    assert "'slipway_hold'" in err[0] and "'road_top_speed'" in err[0] and "water_top_speed" not in err[0]
    data = json.loads((tmp_path / "out" / "sizing.json").read_text())  # written although infeasible
    assert data["status"] == "infeasible" and "conflict" in data["diagnosis"]
    # the diagnosis' numbers: without the top speed the reduction is above 15.08, without the hold it reaches 60
    assert "without 'road_top_speed'" in data["diagnosis"] and "km/h" in data["diagnosis"]


def test_a_requirement_no_design_can_meet_is_named_with_the_stall(tmp_path):
    """25 deg with at most 30 N*m through the packaged 8:1: even the most capable design stalls; exit 3, the
    requirement and the binding limit named, sizing.json written."""
    path = _write(tmp_path / "steep.toml", """kind = "sizing"
[design.max_torque_nm]
lower = 20.0
upper = 30.0
[[requirements]]
name = "steep"
kind = "transient"
problem = "paper_transition"
parameters = { slipway_angle_deg = 25.0 }
""")
    proc = _cli("size", str(path), "--out", str(tmp_path / "out"), "--no-grid")
    assert proc.returncode == 3 and "Traceback" not in proc.stderr
    assert "requirement 'steep' fails even at the most capable design" in proc.stderr
    assert "max_torque_nm = 30" in proc.stderr and "motor torque" in proc.stderr
    assert json.loads((tmp_path / "out" / "sizing.json").read_text())["status"] == "infeasible"


@pytest.mark.parametrize("edit, message", [
    ("[design.magic_kw]\nlower = 1.0\nupper = 2.0\n", "unknown design variable 'magic_kw'"),
    ("[design.max_torque_nm]\nlower = 50.0\nupper = 50.0\n", "[design.max_torque_nm] lower = 50, upper = 50"),
    ("[[requirements]]\nname = \"ghost\"\nkind = \"transient\"\nproblem = \"no_such_problem\"\n",
     "unknown problem 'no_such_problem'"),
    ("[[requirements]]\nname = \"fast\"\nkind = \"warp\"\n", "kind = 'warp'"),
])
def test_bad_sizing_file_is_one_line_and_exit_2(tmp_path, edit, message):
    path = _write(tmp_path / "bad.toml", STEADY.format(name="bad", extra=edit))
    proc = _cli("size", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and message in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


def test_sizing_file_is_refused_by_solve_and_solve_files_by_size(tmp_path):
    proc = _cli("solve", "size_egress_motor", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "is a sizing problem: run `hepsopt size size_egress_motor`" in proc.stderr
    proc = _cli("size", "min_time_egress", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "is not a sizing problem" in proc.stderr
    with pytest.raises(InputError, match="unknown sizing problem 'nope'.*size_egress_motor"):
        load_sizing("nope")


@pytest.mark.slow
def test_shipped_sizing_meets_every_requirement_in_the_independent_checks(tmp_path):
    """`hepsopt size size_egress_motor`: optimal; every requirement holds in the re-solve and the simulations
    (margin >= -1e-4), one binds, the grid finds nothing better; design.toml solves with `solve` to the same
    slipway time."""
    out = tmp_path / "size"
    proc = _cli("size", "size_egress_motor", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "sizing.json").read_text())
    assert data["status"] == "optimal"
    for key in ("objective", "design", "requirements", "verification", "timing"):
        assert key in data
    # the co-design rounds' and each re-solve's linear solvers and attempts
    record = data["linear_solver"]
    assert record["codesign"]["used"] == ["mumps"] and record["codesign"]["attempts"] >= 1
    assert set(record["resolves"]) == {"slipway", "egress"}
    assert all(r["used"] == ["mumps"] for r in record["resolves"].values())
    reqs = {r["name"]: r for r in data["requirements"]}
    # (a margin is null where the requirement has no limit: the egress need only get up)
    assert min(r["margin"] for r in reqs.values() if r["margin"] is not None) >= -1e-4
    assert any(r["binding"] and r["margin"] <= 1e-3 for r in reqs.values())
    assert data["grid_check"]["sized_no_worse"] and data["grid_check"]["best_objective"] >= data["objective"]
    # the co-design NLP's own values agree with the independent re-solve and the simulation: to 1e-4 where a
    # time binds (the NLP is then rebuilt on the re-solved meshes), to 1e-3 where it is slack (its trajectory,
    # on the meshes of the start design, does not shape the design)
    for name in ("slipway", "egress"):
        tol = 1e-4 if reqs[name]["binding"] else 1e-3
        assert reqs[name]["nlp_value"] == pytest.approx(reqs[name]["value"], rel=tol)
    assert reqs["acceleration"]["nlp_value"] == pytest.approx(reqs["acceleration"]["value"], rel=1e-6)
    for name in ("slipway", "egress"):
        assert data["verification"][name]["replay_rel_error"] < 1e-4
    for fig in ("scenarios.png", "torque_speed.png"):
        assert (out / fig).stat().st_size > 10_000
    # the run's page, in a real browser: the requirements and margins of sizing.json
    from browser_check import check_report

    check_report(out / "report.html", {"objective": data["objective"], "motor_mass_kg": data["motor_mass_kg"],
                                       **{f"requirement.{r['name']}": r["value"] for r in data["requirements"]}},
                 "size")
    # the written vehicle is one `solve` accepts: the slipway case at 20 deg takes the sized time
    proc = _cli("solve", "paper_transition", "--vehicle", str(out / "design.toml"), "--set", "slipway_angle_deg=20",
                "--out", str(tmp_path / "solve"))
    assert proc.returncode == 0, proc.stderr
    sol = json.loads((tmp_path / "solve" / "solution.json").read_text())
    assert sol["final_time_s"] == pytest.approx(reqs["slipway"]["value"], rel=1e-6)
    # the mass follows the design: gross mass = 860 kg + (sized motor - packaged motor)
    assert sol["vehicle"]["chassis"]["mass_kg"] == pytest.approx(860.0 + data["motor_mass_kg"] - 27.4146805800843,
                                                                 rel=1e-9)


PARETO = """kind = "sizing"
name = "front"
pareto_requirement = "slipway"
[design.max_torque_nm]
lower = 20.0
upper = 200.0
start = 100.0
[design.wheel_gear_ratio]
lower = 4.0
upper = 20.0
start = 8.0
[[requirements]]
name = "slipway"
kind = "transient"
problem = "paper_transition"
parameters = { slipway_angle_deg = 12.0 }
max_time_s = 2.5
[[requirements]]
name = "road_top_speed"
kind = "top_speed_land"
min_speed_kmh = 50.0
power = "peak"
"""


@pytest.mark.slow
def test_pareto_front_is_monotone(tmp_path):
    """Motor mass against the slipway time by epsilon-constraint: a faster climb never costs less motor."""
    spec = load_sizing(str(_write(tmp_path / "front.toml", PARETO)))
    res = Sizer(spec).run(pareto=4, grid=False)
    assert res.status == "optimal"
    front = [p for p in res.pareto if p["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
    assert len(front) == 4
    times = [p["time_s"] for p in front]
    masses = [p["motor_mass_kg"] for p in front]
    assert all(t1 > t2 for t1, t2 in zip(times, times[1:], strict=False))  # each point faster than the last
    assert all(m2 >= m1 - 1e-6 for m1, m2 in zip(masses, masses[1:], strict=False))
    assert masses[-1] > masses[0] + 0.1  # and the front is not flat
    # every point of the front is what its epsilon allowed: the time at (or below) its bound
    for p in front[1:]:
        assert p["time_s"] <= p["epsilon_s"] * (1 + 1e-6)


@pytest.mark.slow
def test_pareto_fast_end_and_the_warm_started_front(tmp_path):
    """The front's fastest end is the built NLP with the time weighted in its objective (metric weights): from one
    start, the same solve as a second NLP built with that weighted objective (the way it was found before), and
    the front's fastest time within 1e-5 of it (the front starts from the last round's trajectories: the weighted
    objective fixes the time only to about the root of IPOPT's tolerance). With warm_start the points from the
    second interior one on start from their neighbour's multipliers: each within its epsilon and within 1e-4 of the
    mass the primal starts give (on this slipway front they land on other optima 3e-5 and 6e-5 heavier;
    docs/sizing.md); the default run started every point from the primal start. The grid check whose solves follow
    the last one of their requirement gives the cold grid's verdicts design by design."""
    spec = load_sizing(str(_write(tmp_path / "front.toml", PARETO)))
    sizer = Sizer(spec)
    cold = sizer.run(pareto=5)
    assert not cold.warm_start and cold.grid["nlps_from_neighbour"] == 0
    assert [p["start"] for p in cold.pareto] == ["sized"] + ["neighbour (primal)"] * 3 + ["fastest design (primal)"]
    transient = [r for r in spec.requirements if r.kind == "transient"]
    results = [cold.resolves[r.name] for r in transient]
    z = cold.codesign.design
    nlp, _ = sizer.build(transient, results)
    scale = sizer.objective_value(z, [r.final_time_s for r in results], transient) + 1e4 * results[0].final_time_s
    by_weights = sizer.solve_design(nlp, transient, z, results, metric_weights=np.array([1e4]), scale=scale)
    weighted = dataclasses.replace(spec, objective="weighted", time_weight_kg_per_s=1e4, weighted_requirement="slipway")
    second = Sizer(weighted)
    nlp2, _ = second.build(transient, results)
    fast = second.solve_design(nlp2, transient, z, results)
    assert fast.success and by_weights.success
    t_fast = float(fast.metrics[0])
    assert float(by_weights.metrics[0]) == pytest.approx(t_fast, rel=1e-9)
    # the result's objective is the objective Function's alone (the mass), the weighted one is the second NLP's
    assert by_weights.objective + 1e4 * t_fast == pytest.approx(fast.objective, rel=1e-9)
    t_slow, eps_end = cold.pareto[0]["time_s"], cold.pareto[-1]["epsilon_s"]
    assert (eps_end - 1e-3 * t_slow) / (1.0 - 1e-3) == pytest.approx(t_fast, rel=1e-5)

    warm = Sizer(spec).run(pareto=5, warm_start=True)
    # the grid check's solves follow the last one of their requirement: the same verdicts, design by design
    assert warm.warm_start
    for key in ("evaluated", "best_design", "best_objective", "sized_no_worse", "infeasible_by", "transient_solves"):
        assert warm.grid[key] == cold.grid[key], key
    assert 0 <= warm.grid["nlps_from_neighbour"] <= warm.grid["nlps"] and warm.grid["transient_solves"] >= 1
    assert [p["start"] for p in warm.pareto] == ["sized", "neighbour (primal)", "neighbour (primal-dual)",
                                                 "neighbour (primal-dual)", "fastest design (primal)"]
    for a, b in zip(warm.pareto, cold.pareto, strict=True):
        assert a["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        assert a["time_s"] <= a["epsilon_s"] * (1 + 1e-6) and a["epsilon_s"] == pytest.approx(b["epsilon_s"], rel=1e-9)
        assert a["motor_mass_kg"] == pytest.approx(b["motor_mass_kg"], rel=1e-4)
