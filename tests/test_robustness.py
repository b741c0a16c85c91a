"""A real tool's behaviour (issue 10): Ctrl-C, output paths, a closed pipe, conflicting flags, changed
designs, the stored boundary, partial vehicle files, limits a preset leaves unenforced, the API."""

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from hepsopt import interrupt
from hepsopt.doe import (
    BOUNDARY_ANGLES,
    BOUNDARY_GROUPS,
    SweepConfig,
    SweepSpec,
    boundary_plan,
    parse_vary,
    run_point,
)
from hepsopt.doe.report import _grid, _panels
from hepsopt.errors import InputError
from hepsopt.problems import find_problem, load_problem, problems_dirs
from hepsopt.vehicle import load_vehicle, vehicle_file_changes

CLI = [sys.executable, "-m", "hepsopt"]


def _cli(*args: str, timeout: float = 300, cwd: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _one_line_error(r: subprocess.CompletedProcess, code: int, words: str) -> None:
    assert r.returncode == code, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr, r.stderr


# --- Ctrl-C ---------------------------------------------------------------------------------------------
def _endless_nlp() -> ca.Function:
    """An NLP IPOPT cannot finish (tolerance 1e-300), stopped by a 10 s wall-time limit at the latest."""
    x = ca.MX.sym("x", 300)
    f = ca.sumsqr(100 * (x[1:] - x[:-1] ** 2)) + ca.sumsqr(1 - x[:-1])
    return ca.nlpsol("endless", "ipopt", {"x": x, "f": f},
                     {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 10**7,
                      "ipopt.tol": 1e-300, "ipopt.acceptable_iter": 0, "ipopt.max_wall_time": 10.0,
                      "ipopt.hessian_approximation": "limited-memory"})


def _sigint_in(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ipopt_swallows_sigint_and_the_guard_raises_it():
    """CasADi turns a SIGINT during IPOPT into a return status (the bug); under interrupt.guard it is a
    KeyboardInterrupt, and the handler is restored afterwards."""
    nlp = _endless_nlp()
    before = signal.getsignal(signal.SIGINT)
    _sigint_in(0.3)
    t0 = time.perf_counter()
    try:
        nlp(x0=-1.2)
        assert nlp.stats()["return_status"] == "NonIpopt_Exception_Thrown"  # swallowed: no exception
    except (SystemError, AttributeError):
        # casadi 3.7.2 at times lets the interrupt out of SWIG as a garbled error instead (measured in the
        # full suite): not a KeyboardInterrupt either, which is the point
        pass
    assert time.perf_counter() - t0 < 9.0  # stopped by the signal, not by the wall-time limit
    _sigint_in(0.3)
    with pytest.raises(KeyboardInterrupt):
        with interrupt.guard():
            nlp(x0=-1.2)
    assert signal.getsignal(signal.SIGINT) is before


@pytest.mark.parametrize("delay_s", [0.6, 1.0, 1.6])
def test_solve_interrupted_exits_130_without_a_traceback(tmp_path, delay_s):
    """Ctrl-C in the later imports, the guess and the NLP build, IPOPT, or while the figures are drawn
    (the solve takes about 2 s here): exit code 130, one line and no traceback (or 0 when the solve had
    finished)."""
    proc = subprocess.Popen([*CLI, "solve", "min_time_egress", "--out", str(tmp_path / "o")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the solve finished before the signal arrived")
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err


def _sweep_cmd(out: Path, workers: int) -> list[str]:
    return [*CLI, "doe", "paper_transition", "--vary", "slipway_angle_deg=8,10", "--vary", "friction=0.1,0.3,0.6",
            "--workers", str(workers), "--out", str(out)]


def _interrupt_when(cmd: list[str], marker: str) -> subprocess.CompletedProcess:
    """Run ``cmd``; send SIGINT 0.3 s after ``marker`` appears on its stderr."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if marker in line:
            time.sleep(0.3)
            proc.send_signal(signal.SIGINT)
            break
    out, err = proc.communicate(timeout=300)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, "".join(seen) + err)


def _store(folder: Path) -> tuple[dict, dict]:
    with sqlite3.connect(folder / "doe.sqlite") as db:
        points = {k: (s, t) for k, s, t in db.execute("SELECT key, status, final_time_s FROM points")}
        bounds = {k: (f, s) for k, f, s in db.execute("SELECT key, friction_min, status FROM boundary")}
    return points, bounds


def _same_store(a: tuple[dict, dict], b: tuple[dict, dict]) -> None:
    (pa, ba), (pb, bb) = a, b
    assert pa.keys() == pb.keys() and ba.keys() == bb.keys()
    for k in pa:
        assert pa[k][0] == pb[k][0], k
        if pa[k][1] is not None:
            assert pb[k][1] == pytest.approx(pa[k][1], rel=1e-12), k
    for k in ba:
        assert ba[k][1] == bb[k][1], k
        if ba[k][0] is not None:
            assert bb[k][0] == pytest.approx(ba[k][0], abs=1e-9), k


@pytest.fixture(scope="module")
def uninterrupted_store(tmp_path_factory):
    ref = tmp_path_factory.mktemp("ref")
    r = subprocess.run(_sweep_cmd(ref, 2), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return _store(ref)


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_a_sweep_interrupted_anywhere_resumes_to_the_uninterrupted_store(tmp_path, workers, uninterrupted_store):
    """SIGINT among the points and during the boundary: exit 130, nothing recorded as failed, and the
    resumed store equals an uninterrupted sweep's (points and bisections)."""
    reference = uninterrupted_store
    assert {s for s, _ in reference[0].values()} <= {"optimal", "infeasible"} and len(reference[1]) == 2
    out = tmp_path / "cut"
    r = _interrupt_when(_sweep_cmd(out, workers), "2/6 points")
    assert r.returncode == 130 and "interrupted" in r.stderr and "Traceback" not in r.stderr, r.stderr
    points, bounds = _store(out)
    assert 2 <= len(points) < 6 and not bounds
    assert {s for s, _ in points.values()} <= {"optimal", "infeasible"}
    r = _interrupt_when(_sweep_cmd(out, workers), "6/6 points")  # during the boundary
    assert r.returncode == 130, r.stderr
    points, bounds = _store(out)
    assert len(points) == 6 and len(bounds) < 2
    assert all(not str(s).startswith("not found") for _, s in bounds.values())
    r = subprocess.run(_sweep_cmd(out, workers), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    _same_store(reference, _store(out))


def test_retry_failed_runs_the_failed_points_again(tmp_path):
    from hepsopt.api import run_doe

    vary = ["slipway_angle_deg=8,10"]
    _, rep, _ = run_doe("paper_transition", vary, workers=1, out=tmp_path / "t", timeout_s=1e-4, progress=False)
    assert rep.counts == {"timeout": 2}
    _, rep, _ = run_doe("paper_transition", vary, workers=1, out=tmp_path / "t", progress=False)
    assert rep.done == 0 and rep.skipped == 2  # a resume keeps what is stored
    _, rep, _ = run_doe("paper_transition", vary, workers=1, out=tmp_path / "t", progress=False, retry_failed=True)
    assert rep.counts == {"optimal": 2}


def test_the_timeout_counts_the_solver_not_the_nlp_build(tmp_path, monkeypatch):
    """A worker's first point builds its NLPs; the limit applies to the solver's time alone. The build is
    made 8 s slower, the limit set to 6 s (the solve takes 1-2.5 s on a loaded machine): the point is solved, not
    timed out."""
    from hepsopt.doe import point as doe
    from hepsopt.egress import EgressSolver

    build = EgressSolver._build

    def slow_build(self, meshes):
        time.sleep(8.0)
        return build(self, meshes) + 8.0

    monkeypatch.setattr(EgressSolver, "_build", slow_build)
    path = str(find_problem("paper_transition"))
    point = {"slipway_angle_deg": 10.0}
    doe._STATE.solvers.clear()
    res = run_point(SweepConfig(path, timeout_s=6.0), point, [0.0])
    doe._STATE.solvers.clear()
    assert res.metrics["build_s"] > 8.0 and res.metrics["total_s"] > 8.0
    assert res.status == "optimal", res.message
    assert res.metrics["solve_s"] < 6.0


# --- outputs -----------------------------------------------------------------------------------------------
def test_outputs_are_checked_before_any_work(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    r = _cli("solve", "min_time_egress", "--out", str(a_file))
    _one_line_error(r, 2, "is a file")
    assert r.stdout == ""  # nothing was solved
    _one_line_error(_cli("replay", "water", "--out", str(a_file / "sub")), 2, "cannot create the folder")
    r = _cli("doe", "paper_transition", "--vary", "friction=0.4,0.6", "--out", str(a_file))
    _one_line_error(r, 2, "is a file")
    _one_line_error(_cli("calibrate", "--group", "land", "--out", str(tmp_path)), 2, "is a folder")
    r = _cli("solve", "paper_transition", "--set", "friction=7", "--out", str(tmp_path / "never"))
    _one_line_error(r, 2, "friction")
    assert not (tmp_path / "never").exists()  # bad input fails before the output folder is made


def _read_only(folder: Path, *args: str) -> subprocess.CompletedProcess:
    """Run the CLI with ``folder`` read-only: chmod for a normal user; for root (whom permissions do not
    stop) a read-only bind mount in a user namespace."""
    if os.geteuid() != 0:
        os.chmod(folder, 0o555)
        try:
            return _cli(*args)
        finally:
            os.chmod(folder, 0o755)
    probe = subprocess.run(["unshare", "-rm", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("running as root without user namespaces: cannot make a read-only folder")
    script = (f"mount --bind {folder} {folder} && mount -o remount,bind,ro {folder} && "
              + " ".join(f"'{a}'" for a in [*CLI, *args]))
    return subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, timeout=300)


def test_doe_report_reads_a_read_only_sweep(tmp_path):
    from hepsopt.api import run_doe

    folder, _, _ = run_doe("paper_transition", ["slipway_angle_deg=8,10"], mode="replay", workers=1,
                           out=tmp_path / "ro", progress=False)
    r = _read_only(folder, "doe-report", str(folder))
    _one_line_error(r, 2, "--out")
    other = tmp_path / "reports"
    r = _read_only(folder, "doe-report", str(folder), "--out", str(other))
    assert r.returncode == 0, r.stderr
    assert (other / "results.csv").read_text().count("\n") == 3


def test_a_closed_pipe_ends_quietly():
    """`hepsopt list | head -0`: the reader is gone before the first line (closed while the child starts, so
    the child's writes fail whatever the load: reading a line first raced with the child writing all of its
    output into the pipe's buffer and exiting 0)."""
    proc = subprocess.Popen([*CLI, "list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert proc.returncode == 141 and err == ""


# --- flags and designs -----------------------------------------------------------------------------------
def test_conflicting_set_and_vary_are_refused(tmp_path):
    r = _cli("doe", "paper_transition", "--vary", "payload_kg=0:200:3", "--set", "mass_kg=800", "--out",
             str(tmp_path / "x"))
    _one_line_error(r, 2, "--set mass_kg")
    r = _cli("doe", "paper_transition", "--vary", "friction=0.3,0.6", "--set", "friction=0.5", "--out",
             str(tmp_path / "x"))
    _one_line_error(r, 2, "also swept")
    assert not (tmp_path / "x").exists()


def test_a_changed_design_in_the_same_folder_is_refused(tmp_path):
    from hepsopt.api import run_doe

    out = tmp_path / "d"
    run_doe("paper_transition", ["slipway_angle_deg=8,10"], mode="replay", workers=1, out=out, progress=False)
    before = sqlite3.connect(out / "doe.sqlite").execute("SELECT key FROM points").fetchall()
    with pytest.raises(InputError, match="another design"):
        run_doe("paper_transition", ["slipway_angle_deg=8,10,12"], mode="replay", workers=1, out=out,
                progress=False)
    assert sqlite3.connect(out / "doe.sqlite").execute("SELECT key FROM points").fetchall() == before


def test_dask_missing_is_refused_before_the_store_is_written(tmp_path):
    out = tmp_path / "dk"
    code = ("import sys; sys.modules['distributed'] = None; from hepsopt.cli import main; "
            f"sys.exit(main(['doe', 'paper_transition', '--vary', 'friction=0.4,0.6', '--dask-local', '1', "
            f"'--out', {str(out)!r}]))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    _one_line_error(r, 2, "dask")
    assert not (out / "doe.sqlite").exists()


def test_grid_values_are_clean_decimals(tmp_path):
    """np.linspace(0.2, 1.0, 5)[2] is 0.6000000000000001: the grid, the store and the CSV say 0.6."""
    assert parse_vary("friction=0.2:1.0:5").values == (0.2, 0.4, 0.6, 0.8, 1.0)
    from hepsopt.api import run_doe

    folder, _, _ = run_doe("paper_transition", ["friction=0.3:0.9:4"], mode="replay", workers=1,
                           out=tmp_path / "c", progress=False)
    lines = (folder / "results.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in lines[1:]] == ["0.3", "0.5", "0.7", "0.9"]
    summary = (folder / "summary.md").read_text()
    assert "least least" not in summary and "least axle load (the lesser axle)" in summary


# --- the boundary ------------------------------------------------------------------------------------------
def test_a_sampled_design_bisects_a_small_grid_not_every_sample():
    config = SweepConfig(str(find_problem("paper_transition")), mode="replay")
    factors = [parse_vary(v, "lhs") for v in ("slipway_angle_deg=4:12", "friction=0.1:0.9", "payload_kg=0:260")]
    spec = SweepSpec(config, factors, "lhs", 40, 0)
    plan = boundary_plan(spec)
    assert len(plan) == BOUNDARY_ANGLES * BOUNDARY_GROUPS
    assert sorted({a for a, _ in plan}) == pytest.approx(list(np.linspace(4, 12, BOUNDARY_ANGLES)))
    assert sorted({g[1] for _, g in plan}) == pytest.approx([260 / 6, 260 / 2, 5 * 260 / 6], rel=1e-5)


def test_stored_bisections_are_reused(tmp_path):
    from hepsopt.api import run_doe

    vary = ["slipway_angle_deg=8,10", "friction=0.2,0.6"]
    folder, _, rows = run_doe("paper_transition", vary, mode="replay", workers=1, out=tmp_path / "b",
                              progress=False)
    assert len(rows) == 2
    with sqlite3.connect(folder / "doe.sqlite") as db:  # mark the stored rows: a re-run must not replace them
        db.execute("UPDATE boundary SET friction_min = 0.4321")
    _, rep, again = run_doe("paper_transition", vary, mode="replay", workers=2, out=folder, progress=False)
    assert rep.done == 0 and [r["friction_min"] for r in again] == [0.4321, 0.4321]


# --- maps ------------------------------------------------------------------------------------------------
def test_maps_never_paint_what_was_not_computed():
    rows = [{"slipway_angle_deg": 8.0, "friction": 0.3, "status": "optimal", "final_time_s": 2.0},
            {"slipway_angle_deg": 10.0, "friction": 0.3, "status": "infeasible", "final_time_s": None},
            {"slipway_angle_deg": 10.0, "friction": 0.6, "status": "optimal", "final_time_s": 2.5}]
    angles, frictions, z, failed = _grid(rows, "final_time_s", 1.0)
    assert z[0, 0] == 2.0 and failed[0, 1] == 1.0 and z[1, 1] == 2.5
    assert math.isnan(z[1, 0]) and math.isnan(failed[1, 0])  # (8 deg, 0.6) was never computed
    meta = {"design": "lhs", "ranges": {"payload_kg": [0.0, 300.0]}}
    sampled = [{"payload_kg": p} for p in (0.0, 50.0, 120.0, 299.0, 300.0)]
    panels = _panels(meta, sampled, "payload_kg")
    assert [len(p[1]) for p in panels] == [2, 1, 2] and [p[2] for p in panels] == [[50.0], [150.0], [250.0]]


# --- vehicles, problems, replay -------------------------------------------------------------------------------
def test_a_partial_vehicle_file_overrides_the_packaged_one(tmp_path):
    path = tmp_path / "heavy.toml"
    path.write_text("[chassis]\nmass_kg = 900.0\n[tyre]\nfriction = 0.5\n")
    packaged, mine = load_vehicle(), load_vehicle(path)
    assert mine.mass_kg == 900.0 and mine.friction == 0.5
    assert mine.replace(mass_kg=packaged.mass_kg, friction=packaged.friction) == packaged
    note = vehicle_file_changes(path)
    assert "2 of" in note and "mass_kg = 900 (packaged 860)" in note and "friction = 0.5" in note


def test_problems_in_the_working_folder_win_over_the_shipped_ones(tmp_path, monkeypatch):
    shipped = find_problem("paper_transition")
    (tmp_path / "problems").mkdir()
    mine = tmp_path / "problems" / "paper_transition.toml"
    mine.write_text(shipped.read_text().replace("slipway_angle_deg = 10.0", "slipway_angle_deg = 8.0"))
    monkeypatch.chdir(tmp_path)
    assert problems_dirs()[0] == tmp_path / "problems"
    assert find_problem("paper_transition") == mine
    assert load_problem("paper_transition").parameters["slipway_angle_deg"] == 8.0
    assert load_problem("min_time_egress").source.endswith("min_time_egress.toml")  # still shipped


def test_replay_honours_set_mass(tmp_path):
    r = _cli("replay", "water", "--model", "consistent", "--set", "mass_kg=700", "--out", str(tmp_path / "w"))
    assert r.returncode == 0 and "700 kg" in r.stdout, r.stderr
    from hepsopt.paper import replay_water
    from hepsopt.physics.options import model_options

    vehicle, options = load_vehicle(), model_options("consistent")
    light = replay_water(vehicle, options, masses=(700.0,)).numbers["water.v_top.m700"]
    heavy = replay_water(vehicle, options, masses=(860.0,)).numbers["water.v_top.m860"]
    assert f"{'water.v_top.m700':<32} {light:.5g}" in r.stdout
    assert light > heavy  # less draft, less resistance (the paper's model ignores the draft here)


def test_an_unenforced_limit_is_reported(tmp_path):
    """--model paper turns the tyre adhesion limit off: the use is still computed, from the trajectory,
    and a run past it warns and records it."""
    r = _cli("solve", "min_time_egress", "--model", "paper", "--out", str(tmp_path / "p"))
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "p" / "solution.json").read_text())
    (entry,) = data["limits_exceeded"]
    excess = [(f - m, ph["name"], s) for ph in data["phases"] if "F_traction_max" in ph["trajectory"]
              for f, m, s in zip(ph["trajectory"]["F_wheel"], ph["trajectory"]["F_traction_max"],
                                 ph["trajectory"]["s"], strict=True)]
    worst = max(excess)
    assert entry["excess_N"] == pytest.approx(worst[0], rel=1e-12) and worst[0] > 500.0
    assert entry["where"]["phase"] == worst[1] and entry["where"]["s_m"] == pytest.approx(worst[2])
    assert entry["peak_use"] == pytest.approx(data["peak_traction_use"]) and entry["peak_use"] > 1.0
    assert "traction_limit = off" in r.stderr and f"{entry['excess_N']:.0f} N" in r.stderr
    r = _cli("solve", "min_time_egress", "--out", str(tmp_path / "c"))  # the consistent model enforces it
    assert json.loads((tmp_path / "c" / "solution.json").read_text())["limits_exceeded"] == []


# --- packaging and the API -------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_wheel_install_runs_from_any_folder(tmp_path):
    """pip wheel, install into a fresh venv (the dependencies from the system), run from a temporary folder."""
    root = Path(__file__).resolve().parents[1]
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"),
                        str(root)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    (wheel,) = (tmp_path / "dist").glob("hepsopt-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True, timeout=300)
    py = str(venv / "bin" / "python")
    if sys.prefix != sys.base_prefix:  # run from a venv: its packages are not the "system" ones; see them too
        import site

        inner = subprocess.run([py, "-c", "import site; print(site.getsitepackages()[0])"], capture_output=True,
                               text=True, check=True).stdout.strip()
        (Path(inner) / "outer_site.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    r = subprocess.run([py, "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", str(wheel)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    r = subprocess.run([py, "-c", "import hepsopt; print(hepsopt.__file__)"], capture_output=True, text=True,
                       cwd=work, timeout=120)
    assert str(venv) in r.stdout, r.stdout  # the wheel's copy, not the checkout
    r = subprocess.run([py, "-m", "hepsopt", "solve", "paper_transition", "--out", "o"], capture_output=True,
                       text=True, cwd=work, timeout=600)
    assert r.returncode == 0, r.stderr
    assert json.loads((work / "o" / "solution.json").read_text())["status"] == "optimal"
    r = subprocess.run([str(venv / "bin" / "hepsopt"), "doe", "min_time_egress", "--mode", "replay", "--vary",
                        "friction=0.5,0.8", "--workers", "2", "--out", "d"], capture_output=True, text=True,
                       cwd=work, timeout=600)
    assert r.returncode == 0 and "simulated 2" in r.stdout, r.stderr
    # the shipped cycles are in the wheel (its package data listed only the TOML files)
    r = subprocess.run([py, "-m", "hepsopt", "mission", "lake_tour", "--out", "m"], capture_output=True, text=True,
                       cwd=work, timeout=600)
    assert r.returncode == 0, r.stderr
    assert json.loads((work / "m" / "mission.json").read_text())["distance_km"] > 30.0


def test_run_doe_in_a_script_without_a_main_guard(tmp_path):
    script = tmp_path / "sweep.py"
    script.write_text("from hepsopt import run_doe\nprint('TOP LEVEL RAN')\n"
                      "folder, report, _ = run_doe('min_time_egress', ['friction=0.5,0.8'], mode='replay', "
                      f"workers=2, out={str(tmp_path / 's')!r}, progress=False)\nprint(report.counts)\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("TOP LEVEL RAN") == 1 and "{'simulated': 2}" in r.stdout


def test_the_api_is_the_cli_twin(tmp_path):
    import hepsopt

    assert {"EgressSolver", "solve_problem", "run_doe", "load_problem"} <= set(hepsopt.__all__)
    r = _cli("solve", "paper_transition", "--out", str(tmp_path / "c"))
    assert r.returncode == 0, r.stderr
    cli = json.loads((tmp_path / "c" / "solution.json").read_text())
    _, _, api, _ = hepsopt.solve_problem("paper_transition")
    assert api.final_time_s == pytest.approx(cli["final_time_s"], rel=1e-12)
    # a kept solver starts every solve like the CLI, from the envelope law and at the scales a fresh
    # solver would take (they are NLP parameters), whatever it solved before: the CLI's answer
    problem = load_problem("paper_transition")
    solver = hepsopt.EgressSolver(problem)
    for angle in (8.0, 6.0):
        other = problem.with_values({"slipway_angle_deg": angle})
        solver.solve(other.vehicle(), other)
    again = solver.solve(problem.vehicle(), problem)
    assert again.final_time_s == pytest.approx(cli["final_time_s"], rel=1e-12)


def test_version():
    """--version is the installed distribution's version (importlib.metadata, from the package's own
    ``__version__`` at build time), and ``dir(hepsopt)`` lists every name of ``__all__``."""
    from importlib.metadata import version

    import hepsopt

    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"hepsopt {version('hepsopt')}"
    assert version("hepsopt") == hepsopt.__version__
    assert set(hepsopt.__all__) <= set(dir(hepsopt))
    assert all(getattr(hepsopt, name) is not None for name in hepsopt.__all__)


def test_the_motor_envelope_covers_the_water_operating_points():
    """In the water the motor turns with the propeller at 3700-4000 rpm, ashore with the wheels near
    1000 rpm: the envelope drawn must reach past both, and be min(T_max, P_max/w) there."""
    from hepsopt.api import solve_problem
    from hepsopt.egress.plots import motor_envelope

    problem, vehicle, res, _ = solve_problem("min_time_egress")
    rpm, torque = motor_envelope(res.outputs, problem.phases)
    water = res.outputs[problem.phases.index("water")]
    water_rpm = float(np.max(water["omega_prop"])) * 60 / (2 * np.pi)
    assert water_rpm > 3000.0 and rpm[-1] > water_rpm
    w = rpm * 2 * np.pi / 60
    expected = np.minimum(vehicle.max_torque_nm, vehicle.peak_power_kw * 1e3 / w)
    assert torque == pytest.approx(expected, rel=1e-9)


def test_the_bisection_steps_around_a_solver_failure(monkeypatch):
    """A solve that fails (not infeasible, not solved) inside the bracket is replaced by its neighbour a
    tenth of the bracket away; the least friction is still found to the tolerance, and the row says so."""
    from hepsopt.doe import boundary
    from hepsopt.errors import SolverError

    calls = []

    def oracle(config, point, factors=None):  # feasible from mu = 0.3 on; the solver fails at the first midpoint
        mu = point["friction"]
        calls.append(mu)
        if math.isclose(mu, 0.5 * (0.1 + 0.9)):
            raise SolverError("IPOPT did not converge: Error_In_Step_Computation")
        return mu >= 0.3

    monkeypatch.setattr(boundary, "feasible_at", oracle)
    row = boundary.least_friction(None, 10.0, None, [0.9], [0.1], (0.1, 0.9), tol=0.005)
    assert row["friction_min"] == pytest.approx(0.3, abs=0.005) and row["friction_min"] >= 0.3
    assert "solver failure skipped at mu = 0.5" in row["status"] and calls[1] == pytest.approx(0.58)
    monkeypatch.setattr(boundary, "feasible_at", lambda c, p, f=None: (_ for _ in ()).throw(SolverError("always")))
    row = boundary.least_friction(None, 10.0, None, [0.9], [0.1], (0.1, 0.9))
    assert row["friction_min"] is None and row["status"].startswith("not found: the solver failed")


def test_a_swallowed_ctrl_c_is_raised_at_the_next_check():
    """A compiled solver that swallows the SIGINT (IPOPT returning a status) is followed by
    :func:`interrupt.check` after each NLP solve: it raises there, and nowhere outside a guard."""
    interrupt.check()  # no guard open: nothing pending
    with pytest.raises(KeyboardInterrupt):
        with interrupt.guard():
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.5)
            except KeyboardInterrupt:
                pass  # what IPOPT makes of it
            with pytest.raises(KeyboardInterrupt):
                interrupt.check()
    interrupt.check()  # the guard has closed: nothing pending any more
