"""Design of experiments: designs, flag errors, the store (resume after SIGKILL), executors, the
feasibility boundary against a static traction balance, agreement with single solves."""

import csv
import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hepsopt.api import run_doe, solve_problem
from hepsopt.doe import (
    Factor,
    Store,
    SweepConfig,
    grid_design,
    least_friction,
    order_points,
    parse_vary,
    point_key,
    sample_design,
)
from hepsopt.doe.report import write_reports
from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.egress.phases import egress_phase
from hepsopt.errors import InputError
from hepsopt.problems import load_problem

CLI = [sys.executable, "-m", "hepsopt"]


def _db_rows(folder: Path) -> list[tuple]:
    with sqlite3.connect(folder / "doe.sqlite") as db:
        return db.execute("SELECT key, status, final_time_s FROM points").fetchall()


def test_parse_vary_ranges_lists_and_errors():
    assert parse_vary("slipway_angle_deg=5:25:5").values == (5.0, 10.0, 15.0, 20.0, 25.0)
    assert parse_vary("friction=0.2,0.9,0.2").values == (0.2, 0.9)  # a repeated value is one point
    assert parse_vary("friction=0.4:0.4:1").values == (0.4,)
    f = parse_vary("mass_kg=700:1100", design="lhs")
    assert (f.low, f.high, f.values) == (700.0, 1100.0, ())
    for text, words in (("wheelspin=1:2:3", "unknown parameter 'wheelspin'"),
                        ("friction=0.2:0.9:0", "empty range"),
                        ("friction=0.2:0.9:1", "COUNT = 1 takes START = STOP"),
                        ("friction=0.01:0.5:3", "allowed 0.05 to 1.5"),
                        ("slipway_angle_deg=5:90:3", "allowed 0.5 to 45"),
                        ("mass_kg=-5,800", "allowed 100 to 5000"),
                        ("friction=", "expected NAME=")):
        with pytest.raises(InputError, match=words):
            parse_vary(text)
    with pytest.raises(InputError, match="LOW:HIGH"):
        parse_vary("friction=0.2:0.9:4", design="sobol")


def test_grid_is_complete_and_serpentine():
    factors = [parse_vary("slipway_angle_deg=5:25:5"), parse_vary("friction=0.2:0.9:4"),
               parse_vary("mass_kg=760,860")]
    pts = grid_design(factors)
    assert len(pts) == 5 * 4 * 2 and len({point_key(p) for p in pts}) == 40
    # each point is one grid step from the last in exactly one factor
    steps = {f.name: np.diff(f.values).min() for f in factors}
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        changed = [n for n in a if not math.isclose(a[n], b[n])]
        assert len(changed) == 1 and abs(a[changed[0]] - b[changed[0]]) == pytest.approx(steps[changed[0]])


def test_latin_hypercube_is_stratified_and_sobol_reproducible():
    factors = [Factor("slipway_angle_deg", (), 5.0, 25.0), Factor("friction", (), 0.2, 0.9)]
    n = 16
    pts = sample_design(factors, "lhs", n, seed=3)
    for f in factors:  # one sample in each of the n equal strata of every factor
        strata = sorted(int((p[f.name] - f.low) / (f.high - f.low) * n) for p in pts)
        assert strata == list(range(n))
    s1, s2 = sample_design(factors, "sobol", n, seed=7), sample_design(factors, "sobol", n, seed=7)
    assert s1 == s2 and all(5 <= p["slipway_angle_deg"] <= 25 and 0.2 <= p["friction"] <= 0.9 for p in s1)
    # the design comes as a neighbour chain: a permutation much shorter than a shuffled order
    shuffled = [pts[i] for i in np.random.default_rng(0).permutation(n)]
    chain = order_points(shuffled, factors)
    assert sorted(map(point_key, chain)) == sorted(map(point_key, pts))

    def length(seq):
        z = np.array([[(p[f.name] - f.low) / (f.high - f.low) for f in factors] for p in seq])
        return float(np.linalg.norm(np.diff(z, axis=0), axis=1).sum())
    assert length(chain) < 0.6 * length(shuffled)
    assert length(pts) == pytest.approx(length(chain))


def test_bad_flags_are_one_line_errors_before_any_work(tmp_path):
    for args, words in ((["--vary", "nonsense=1:2:3"], "unknown parameter"),
                        (["--vary", "friction=0.5:0.9:0"], "empty range"),
                        (["--vary", "friction=0.01:0.9:3"], "out of range"),
                        (["--vary", "payload_kg=0:9000:3"], "payload_kg"),
                        ([], "at least one --vary"),
                        (["--vary", "friction=0.2:0.9", "--design", "lhs"], "--samples"),
                        (["--vary", "friction=0.2:0.9:3", "--workers", "0"], "--workers")):
        out = tmp_path / "x"
        r = subprocess.run([*CLI, "doe", "min_time_egress", *args, "--out", str(out)], capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr
        assert not out.exists()


def test_replay_sweep_survives_sigkill_and_resumes_each_point_once(tmp_path):
    out = tmp_path / "sweep"
    cmd = [*CLI, "doe", "min_time_egress", "--mode", "replay", "--vary", "slipway_angle_deg=4:16:7",
           "--vary", "friction=0.4,0.8", "--workers", "1", "--no-boundary", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    n_before = 0
    while time.time() < deadline:
        time.sleep(0.2)
        if (out / "doe.sqlite").exists():
            try:
                n_before = len(_db_rows(out))
            except sqlite3.OperationalError:
                continue
            if n_before >= 3:
                break
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_killed = len(_db_rows(out))
    assert 3 <= n_killed < 14
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"({n_killed} already done, {14 - n_killed} run" in r.stdout
    rows = _db_rows(out)
    assert len(rows) == 14 and len({k for k, _, _ in rows}) == 14
    assert {(out / n).exists() for n in ("results.csv", "summary.md", "map_final_time_s.png")} == {True}
    # doe-report redraws the reports from the database alone
    (out / "results.csv").unlink()
    (out / "summary.md").unlink()
    r = subprocess.run([*CLI, "doe-report", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with (out / "results.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 14 and {"slipway_angle_deg", "friction", "status", "final_time_s"} <= set(table[0])
    assert "# Sweep of min_time_egress" in (out / "summary.md").read_text()
    # ... and the run's page, in a real browser: the counts of results.csv, the maps, the summary
    from browser_check import check_report

    counts: dict[str, int] = {}
    for row in table:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    check_report(out / "report.html", {"points": 14, **{f"count.{k}": v for k, v in counts.items()}}, "doe")
    assert "# Sweep of" not in (out / "report.html").read_text() and "Sweep of min_time_egress" in (
        out / "report.html").read_text()  # the summary's Markdown rendered


def _replay_times(folder: Path, vary: list[str], **executor) -> tuple[dict, dict]:
    """A replay sweep of min_time_egress: (counts by status, final time by point key)."""
    _, rep, _ = run_doe("min_time_egress", vary, mode="replay", out=folder, boundary=False, progress=False,
                        **executor)
    return rep.counts, {k: t for k, _, t in _db_rows(folder)}


def test_replay_points_match_the_envelope_simulation_and_processes_agree(tmp_path):
    """Replay mode is the envelope law: the same final time as EgressSolver.envelope at that point; two
    processes give the same numbers as one."""
    vary = ["slipway_angle_deg=4:10:3", "friction=0.5"]
    counts1, a = _replay_times(tmp_path / "a", vary, workers=1)
    counts2, b = _replay_times(tmp_path / "b", vary, workers=2)
    assert counts1 == counts2 == {"simulated": 3}
    assert a.keys() == b.keys() and all(a[k] == pytest.approx(b[k], rel=1e-12) for k in a)
    problem = load_problem("min_time_egress").with_values({"slipway_angle_deg": 7.0, "friction": 0.5})
    run = EgressSolver(problem).envelope(parameter_vector(problem.vehicle(), problem))
    assert a[point_key({"slipway_angle_deg": 7.0, "friction": 0.5})] == pytest.approx(run.final_time_s, rel=1e-12)
    # the store keeps each point's validity entries: this hull is outside Holtrop-Mennen's L/B and B/T everywhere
    with Store(tmp_path / "a" / "doe.sqlite") as store:
        entries = [{(e["model"], e["quantity"]) for e in r["validity"]} for r in store.rows()]
    assert len(entries) == 3 and all(e >= {("holtrop_bluff", "L/B"), ("holtrop_bluff", "B/T")} for e in entries)
    write_reports(tmp_path / "a")
    summary = (tmp_path / "a" / "summary.md").read_text()
    assert "## Validity of the empirical models" in summary
    assert "| holtrop_bluff | L/B | 3.9 to 9.5 | 3 of 3 |" in summary


@pytest.mark.slow
def test_dask_clusters_give_the_serial_numbers(tmp_path):
    from distributed import LocalCluster

    vary = ["slipway_angle_deg=6,10", "friction=0.5"]
    counts_d, d = _replay_times(tmp_path / "d", vary, dask_local=2)
    counts_s, s = _replay_times(tmp_path / "s", vary, workers=1)
    assert counts_d == counts_s == {"simulated": 2}
    assert all(d[k] == pytest.approx(s[k], rel=1e-12) for k in s)
    # an existing cluster by its scheduler's address (--scheduler tcp://HOST:PORT)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as cluster:
        counts_e, e = _replay_times(tmp_path / "e", vary, scheduler=cluster.scheduler_address)
    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    assert counts_e == {"simulated": 2} and all(e[k] == pytest.approx(s[k], rel=1e-12) for k in s)
    with sqlite3.connect(tmp_path / "d" / "doe.sqlite") as db:
        workers = {w for (w,) in db.execute("SELECT worker FROM points")}
    assert all(":" in w for w in workers)


def test_friction_boundary_matches_the_static_traction_balance(tmp_path):
    """A climb from standstill on the ramp (land only): the vehicle moves iff mu*N_rear exceeds the grade
    and rolling resistance at standstill, so the least friction is mu* = (F_i + F_f) / (F_traction_max / mu)."""
    angle = 8.0
    problem_file = tmp_path / "climb.toml"
    problem_file.write_text('name = "climb"\nphases = ["land"]\n[parameters]\nslipway_angle_deg = 8.0\n'
                            'end_distance_m = 10.0\nstart_speed_m_s = 0.0\n[mesh]\nintervals = [6]\n')
    config = SweepConfig(str(problem_file), mode="replay")
    row = least_friction(config, angle, None, [], [], (0.3, 0.9), tol=0.002)
    problem = load_problem(str(problem_file)).with_values({"friction": 0.5})
    p = parameter_vector(problem.vehicle(), problem)
    land = egress_phase("land", problem.options(), float(problem.solver["smoothing"]))
    y = dict(zip(land.output_names, np.asarray(land.outputs([5.0, 0.0, 0.0], [0.0, 0.0, 0.0], p)).ravel(),
                 strict=True))
    mu_static = (y["F_i"] + y["F_f"]) / (y["F_traction_max"] / 0.5)
    assert row["status"].startswith("bisection")
    assert row["friction_min"] == pytest.approx(mu_static, abs=0.003)


@pytest.mark.slow
def test_optimal_sweep_agrees_with_single_solves_and_records_failures(tmp_path):
    """Every sweep point starts like a single solve (the envelope law on the problem's initial mesh) and
    the meshes depend only on the solutions, and a worker's kept NLPs take each point's own scales, so
    the sweep's answers are single solves' to rounding, whatever the order of the points."""
    vary = ["slipway_angle_deg=8,10", "friction=0.2,0.6"]
    folder, rep, boundary = run_doe("min_time_egress", vary, workers=1, out=tmp_path / "o", progress=False,
                                    boundary=False)
    rows = {json.dumps(json.loads(k)): (s, t) for k, s, t in _db_rows(folder)}
    assert len(rows) == 4 and rep.counts == {"optimal": 2, "infeasible": 2}
    # mu = 0.2: mu*N_rear (923 N at 8 deg) is below the grade force on the ramp (1341 N at 8 deg), and one motor
    # drives the propeller only while the wheel clutch slips: neither angle gets up the 6 m (8 deg did with the
    # paper's two speeds, the propeller pushing at its own speed on the ramp)
    for angle in (8.0, 10.0):
        assert rows[point_key({"slipway_angle_deg": angle, "friction": 0.2})][0] == "infeasible"
    for angle, mu in ((8.0, 0.6), (10.0, 0.6)):
        _, _, single, _ = solve_problem("min_time_egress", values={"slipway_angle_deg": angle, "friction": mu})
        status, t = rows[point_key({"slipway_angle_deg": angle, "friction": mu})]
        assert status == "optimal"
        assert t == pytest.approx(single.final_time_s, rel=1e-12)  # the same NLP at the same scales
    with Store(folder / "doe.sqlite") as store:
        ver = [r["verification_error"] for r in store.rows() if r["status"] == "optimal"]
        solvers = [r["solver"] for r in store.rows() if r["status"] == "optimal"]
    assert ver and max(ver) < 1e-4
    # each point records its linear solver and IPOPT attempts (results.csv shows them)
    assert len(solvers) == 2 and all(s["used"] == ["mumps"] and s["attempts"] >= 1 for s in solvers)
    # a warm-started sweep is another configuration: refused in this folder, and its answers are within the
    # spread of the NLP's local optima of the single solves (measured 3.7e-4 at 10 deg, mu 0.6: the warm start
    # from the neighbour lands on another optimum, slower), not to 1e-6
    with pytest.raises(InputError, match="another --out"):
        run_doe("min_time_egress", vary, workers=1, out=folder, progress=False, boundary=False, warm_start=True)
    warm, _, _ = run_doe("min_time_egress", vary, workers=1, out=tmp_path / "w", progress=False, boundary=False,
                         warm_start=True)
    warm_rows = {json.dumps(json.loads(k)): (s, t) for k, s, t in _db_rows(warm)}
    for key, (status, t) in rows.items():
        assert warm_rows[key][0] == status
        if status == "optimal":
            assert warm_rows[key][1] == pytest.approx(t, rel=1e-3)
    write_reports(warm)
    assert "warm-started from neighbouring points" in (warm / "summary.md").read_text()
    # results.csv names the neighbour each point followed (the worker's nearest solved point): the first solved
    # point none, the second the first
    with open(warm / "results.csv", newline="") as fh:
        solved = [r for r in csv.DictReader(fh) if r["status"] == "optimal"]
    first, second = sorted(solved, key=lambda r: r["started_from"] != "")
    assert len(solved) == 2 and first["started_from"] == ""
    assert second["started_from"].endswith(f"NLPs from friction=0.6 slipway_angle_deg={first['slipway_angle_deg']}")


def test_timeout_is_recorded_and_the_sweep_goes_on(tmp_path):
    folder, rep, _ = run_doe("paper_transition", ["slipway_angle_deg=8,10"], workers=1, out=tmp_path / "t",
                             timeout_s=0.01, boundary=False, progress=False)
    assert rep.counts == {"timeout": 2}
    assert {s for _, s, _ in _db_rows(folder)} == {"timeout"}
