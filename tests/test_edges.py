"""The edges a careful user hits (issue 26): bad files, conflicting flags, signals, full disks, a second
sweep in the same folder, limits that no solution can meet; each a clear line and the right exit code,
nothing computed lost."""

from __future__ import annotations

import json
import os
import resource
import signal
import sqlite3
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

CLI = [sys.executable, "-m", "hepsopt"]
ENV = {**os.environ, "HEPSOPT_KERNEL_CACHE": "off"}


def _cli(*args: str, cwd: str | Path | None = None, timeout: float = 600, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, cwd=cwd, env=ENV, **kw)


def _one_line(r: subprocess.CompletedProcess, code: int, words: str) -> str:
    assert r.returncode == code, (r.returncode, r.stderr)
    errors = [line for line in r.stderr.strip().splitlines() if line.startswith("hepsopt: error:")]
    assert len(errors) == 1 and words in errors[0] and "Traceback" not in r.stderr, r.stderr
    return errors[0]


def _mission(folder: Path, name: str, body: str) -> Path:
    path = folder / f"{name}.toml"
    path.write_text('kind = "mission"\n' + body)
    return path


@pytest.mark.parametrize("case, words", [
    ("header_only", "0 row(s) of time (s), speed (m/s) after the header: allowed at least 2"),
    ("empty", "0 row(s) of time (s), speed (m/s) after the header: allowed at least 2"),
    ("latin1_cycle", "not UTF-8 text"),
    ("idle_zero", "duration_s = 0: allowed 0.001 to 1e+06"),
    ("latin1_mission", "is not UTF-8 text (byte 0xe9 on line 2): save it as UTF-8"),
])
def test_bad_mission_files_are_one_line(tmp_path, case, words):
    (tmp_path / "header_only.csv").write_text("t_s,v_m_s\n")
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "latin1_cycle.csv").write_bytes("t_s,v_m_s caf\xe9\n0,0\n1,1\n".encode("latin-1"))
    cycle = {"header_only": "header_only.csv", "empty": "empty.csv", "latin1_cycle": "latin1_cycle.csv"}
    if case in cycle:
        path = _mission(tmp_path, case, f'[[segments]]\nkind = "cycle"\ncycle = "{cycle[case]}"\n')
    elif case == "idle_zero":
        path = _mission(tmp_path, case, '[[segments]]\nkind = "idle"\nduration_s = 0\n')
    else:
        path = tmp_path / f"{case}.toml"
        path.write_bytes('kind = "mission"\n# caf\xe9\n[[segments]]\nkind = "idle"\nduration_s = 5\n'.encode("latin-1"))
    _one_line(_cli("mission", str(path), "--out", str(tmp_path / "o")), 2, words)
    assert not (tmp_path / "o" / "mission.json").exists()


@pytest.mark.parametrize("command", ["solve", "size", "mission", "vehicle"])
def test_any_toml_with_a_latin1_byte_is_one_line(tmp_path, command):
    """Problem, sizing, mission and vehicle files alike: a byte that is not UTF-8 (here 0xe9, 'é' in Latin-1) is
    named with its line; a UTF-8 byte-order mark is read as the text it marks."""
    source = {"solve": "problems/paper_transition.toml", "size": "problems/size_egress_motor.toml",
              "mission": "problems/lake_tour.toml", "vehicle": "hepsopt/data/paper_vehicle.toml"}[command]
    text = (Path(__file__).resolve().parents[1] / source).read_text()
    bad = tmp_path / "bad.toml"
    bad.write_bytes(("# caf\xe9\n" + text).encode("latin-1", errors="replace"))
    args = {"solve": ["solve", str(bad)], "size": ["size", str(bad)], "mission": ["mission", str(bad)],
            "vehicle": ["solve", "paper_transition", "--vehicle", str(bad)]}[command]
    _one_line(_cli(*args, "--out", str(tmp_path / "o")), 2, "is not UTF-8 text (byte 0xe9 on line 1)")


def test_a_byte_order_mark_is_read():
    from hepsopt.vehicle import read_toml

    path = Path(__file__).resolve().parent / "_bom.toml"
    try:
        path.write_bytes(b"\xef\xbb\xbfkind = \"mission\"\n")
        assert read_toml(path, "mission") == {"kind": "mission"}
    finally:
        path.unlink(missing_ok=True)


@pytest.mark.parametrize("args, words", [
    (["--scheduler", "notaurl"], "--scheduler notaurl: allowed a Dask scheduler's address, tcp://HOST:PORT"),
    (["--dask-local", "1", "--workers", "2"], "--workers and --dask-local: give one"),
    (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "--workers and --scheduler: give one"),
    (["--vary", "friction=0.3:0.6:100000000"], "COUNT = 100,000,000: allowed at most 1,000,000 points"),
    (["--vary", "slipway_angle_deg=5:12:2000", "--vary", "mass_kg=700:900:1000"],
     "the grid has 2,000,000 points (2000 x 1000): allowed at most 1,000,000"),
    (["--design", "lhs", "--vary", "slipway_angle_deg=5:12"], "--design lhs needs --samples N (1 to 1000000)"),
])
def test_conflicting_or_oversized_sweeps_are_refused_at_once(tmp_path, args, words):
    vary = [] if any(a.startswith("slipway") for a in args) else ["--vary", "friction=0.4,0.6"]
    t0 = time.perf_counter()
    r = _cli("doe", "paper_transition", *vary, *args, "--out", str(tmp_path / "d"))
    _one_line(r, 2, words)
    assert time.perf_counter() - t0 < 60  # refused before any work (it was 461 s for 1e8 points)
    assert not (tmp_path / "d" / "doe.sqlite").exists()


def test_a_damaged_store_is_named_unreadable(tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "doe.sqlite").write_text("not a database at all, not at all\n")
    _one_line(_cli("doe", "paper_transition", "--vary", "friction=0.4,0.6", "--out", str(tmp_path / "d")), 2,
              "cannot read the sweep database (file is not a database): move it away or use another --out")


@pytest.mark.slow
def test_infeasible_requests_exit_3(tmp_path):
    """Exit 3 (infeasible, the limit named), as the README's table of exit codes says: a time bound below
    the least time (it was exit 0 with the bound ignored), a crossing faster than the motor allows, a
    final SOC no schedule can reach."""
    line = _one_line(_cli("solve", "min_time_egress", "--set", "max_time_s=1", "--out", str(tmp_path / "s")), 3,
                     "infeasible: the fastest climb takes 7.788 s, more than max_time_s = 1 s")
    assert line
    fast = _mission(tmp_path, "fast", '[[segments]]\nkind = "water"\ndistance_km = 1\nspeed_kmh = 29\n')
    _one_line(_cli("mission", str(fast), "--out", str(tmp_path / "m")), 3, "infeasible: water speed 29 km/h needs")
    _one_line(_cli("mission", "lake_tour", "--ems", "optimal", "--set", "generator_power_kw=1", "--final-soc", "0.9",
                   "--out", str(tmp_path / "o")), 3, "infeasible: final SOC 0.9")


def test_setting_a_design_variable_is_refused(tmp_path):
    _one_line(_cli("size", "size_egress_motor", "--set", "max_torque_nm=100", "--out", str(tmp_path / "z")), 2,
              "--set max_torque_nm: a design variable of this sizing (the sizer chooses it); pin it with "
              "--set max_torque_nm.lower=100 --set max_torque_nm.upper=100")


def _processes_with(marker: str) -> list[int]:
    """PIDs of live processes whose environment holds ``marker`` (a sweep's parent and its workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and int(entry.name) != os.getpid():
            try:
                if marker.encode() in (entry / "environ").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs /proc to find the workers")
def test_sigterm_stops_a_sweep_keeps_its_points_and_leaves_no_process(tmp_path):
    """`kill -TERM` of a two-worker sweep: exit 143 with a message, every finished point kept, no worker (nor
    the resource tracker) left behind; the same command then resumes and solves each point once."""
    marker = f"HEPSOPT_TEST_MARK={uuid.uuid4().hex}"
    env = {**ENV, marker.split("=")[0]: marker.split("=")[1]}
    out = tmp_path / "d"
    args = [*CLI, "doe", "paper_transition", "--vary", "slipway_angle_deg=8:12:5", "--vary", "friction=0.4:0.9:4",
            "--workers", "2", "--no-boundary", "--out", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 240
    done = 0
    while time.monotonic() < deadline and done < 3:
        time.sleep(0.5)
        if (out / "doe.sqlite").exists():
            try:
                done = sqlite3.connect(out / "doe.sqlite").execute("SELECT count(*) FROM points").fetchone()[0]
            except sqlite3.Error:
                done = 0
    assert done >= 3 and proc.poll() is None, "the sweep should still be running"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "doe: terminated (SIGTERM);" in err and "run the same command again to resume" in err
    deadline = time.monotonic() + 30
    while _processes_with(marker) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _processes_with(marker) == []
    kept = sqlite3.connect(out / "doe.sqlite").execute("SELECT count(*) FROM points").fetchone()[0]
    assert kept >= done
    again = subprocess.run(args, capture_output=True, text=True, env=env, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"({kept} already done, {20 - kept} run" in again.stdout


def test_a_second_sweep_in_the_same_folder_is_refused_naming_the_first(tmp_path):
    """Two `doe` on one --out at once did every point twice; the second now stops at once, naming the first."""
    out = tmp_path / "d"
    args = ["doe", "paper_transition", "--mode", "replay", "--vary", "slipway_angle_deg=6:12:30",
            "--vary", "friction=0.4:0.9:10", "--workers", "1", "--no-boundary", "--out", str(out)]
    first = subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        deadline = time.monotonic() + 120
        while not (out / "doe.sqlite").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.5)
        assert first.poll() is None
        line = _one_line(_cli(*args), 2, "another sweep is running in this folder (pid ")
        assert f"pid {first.pid} " in line and "wait for it to finish or use another --out" in line
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)


def _limited(limit_bytes: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return apply


@pytest.mark.slow
def test_a_full_disk_names_the_file_and_leaves_no_partial_output(tmp_path):
    """A file-size limit of 60 kB (as a full disk: writes fail with EFBIG): exit 2 naming the file that could not
    be written, and no truncated solution.json or empty figure left (every output is written under a temporary
    name and renamed)."""
    out = tmp_path / "s"
    r = subprocess.run([*CLI, "solve", "paper_transition", "--out", str(out)], capture_output=True, text=True,
                       env=ENV, timeout=600, preexec_fn=_limited(60_000))
    assert r.returncode == 2, r.stderr
    errors = [line for line in r.stderr.splitlines() if line.startswith("hepsopt: error:")]
    assert len(errors) == 1 and f"cannot write {out}/" in errors[0] and "File too large" in errors[0], r.stderr
    for f in out.iterdir():
        assert not f.name.endswith(".tmp"), f
        assert f.stat().st_size > 0, f
        if f.suffix == ".json":
            json.loads(f.read_text())


def test_help_texts_say_what_they_mean():
    root = _cli("--help").stdout
    assert "``" not in root and "'python -m hepsopt --help'" in root
    for command, fragment in (("mission", "results/mission/MISSION_EMS/"), ("replay", "results/replay/SCENARIO_MODEL/"),
                              ("calibrate", "the calibrated vehicle TOML to write, a file")):
        text = " ".join(_cli(command, "--help").stdout.split())
        assert fragment in text and "<command>/<name>" not in text


@pytest.mark.slow
def test_retry_failed_retries_the_timed_out_bisections_too(tmp_path):
    """A sweep whose every solve timed out, then the same with --retry-failed: the points and the boundary's
    bisections are solved again, so summary.md no longer reports a boundary 'not found' (it contradicted its
    own table); a one-factor sweep draws its line plots; the finished store leaves no -wal or -shm file."""
    out = tmp_path / "d"
    vary = ["--vary", "slipway_angle_deg=8:10:2", "--vary", "friction=0.3:0.6:2"]
    first = _cli("doe", "paper_transition", *vary, "--timeout-s", "0.01", "--workers", "1", "--out", str(out))
    assert first.returncode == 0, first.stderr
    assert "not found" in first.stdout
    again = _cli("doe", "paper_transition", *vary, "--retry-failed", "--workers", "1", "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert "not found" not in again.stdout and "not found" not in (out / "summary.md").read_text()
    assert not (out / "doe.sqlite-wal").exists() and not (out / "doe.sqlite-shm").exists()
    line = _cli("doe", "paper_transition", "--vary", "friction=0.4,0.7", "--workers", "1", "--out",
                str(tmp_path / "l"))
    assert line.returncode == 0, line.stderr
    assert ", line_energy_J.png, line_final_time_s.png, summary.md" in line.stdout
    assert (tmp_path / "l" / "line_final_time_s.png").stat().st_size > 10_000


@pytest.mark.slow
def test_a_sizing_requirement_no_design_can_meet_is_found_in_seconds(tmp_path):
    """`size size_egress_motor --set slipway.max_time_s=0.5`: before the co-design NLP (which took 960 s and
    2 GB to find it), the least slipway time any design within the bounds reaches (1.32 s measured with one
    motor; 1.22 s with the paper's two speeds) is above
    the limit: exit 3 naming the requirement, progress on the way, sizing.json written."""
    t0 = time.perf_counter()
    r = _cli("size", "size_egress_motor", "--no-grid", "--set", "slipway.max_time_s=0.5", "--out", str(tmp_path / "z"))
    assert time.perf_counter() - t0 < 120
    line = _one_line(r, 3, "infeasible: requirement 'slipway' needs 0.5 s, but the least time any design within "
                           "the bounds reaches is 1.3")
    assert "widen the design bounds or relax the requirement" in line
    assert "size: requirement 'slipway': " in r.stderr  # progress
    assert json.loads((tmp_path / "z" / "sizing.json").read_text())["status"] == "infeasible"


def test_a_steady_requirement_no_design_can_meet_is_found_at_once(tmp_path):
    """`--set road_top_speed.min_speed_kmh=200` (it took 376 s): the design that meets the requirement's rows
    best is still short of wheel force at 200 km/h. Hand check: the rated 20 kW at most gives
    0.9995 x 20 kW / 55.6 m/s = 360 N there, so the row's deficit is the road load at 200 km/h less 360 N."""
    from hepsopt import phases
    from hepsopt.physics.options import model_options
    from hepsopt.vehicle import load_vehicle

    t0 = time.perf_counter()
    r = _cli("size", "size_egress_motor", "--no-grid", "--set", "road_top_speed.min_speed_kmh=200", "--out",
             str(tmp_path / "z"))
    assert time.perf_counter() - t0 < 60
    line = _one_line(r, 3, "infeasible: requirement 'road_top_speed' needs 200 km/h, but no design within the "
                           "bounds meets it: at best wheel force - resistance = ")
    deficit = float(line.split("wheel force - resistance = ")[1].split(" N")[0])
    veh = load_vehicle()
    v = 200.0 / 3.6
    f = phases.land_forces(v, 0.0, veh, 0.0, model_options("consistent"))
    load = float(f["F_f"] + f["F_w"])
    assert deficit == pytest.approx(veh.driveline_efficiency * 20e3 / v - load, rel=0.02)


def test_summary_writes_an_axle_that_lifts_off_as_no_load(tmp_path):
    """A least axle load of -0.033 N (the NLP's tolerance where an axle just lifts off) is no load, not a pull."""
    from hepsopt.doe.report import write_summary

    base = {"status": "optimal", "final_time_s": 2.0, "energy_J": 1e4, "peak_power_W": 9e3, "peak_traction_use": 1.0,
            "verification_error": 1e-7, "total_s": 1.0, "solver": {"used": ["mumps"], "retries": []}}
    rows = [{**base, "friction": 0.4, "min_normal_load_N": -0.03302},
            {**base, "friction": 0.6, "min_normal_load_N": 812.0}]
    meta = {"factors": ["friction"], "ranges": {"friction": [0.4, 0.6]}, "design": "grid", "mode": "optimal"}
    text = write_summary(meta, rows, [], tmp_path).read_text()
    assert ("| least axle load (the lesser axle) | 0 N (an axle lifts off: -0.033 N, within the model's "
            "tolerance) |") in text
    assert "| greatest axle load (the lesser axle) | 812 N |" in text
    assert "Linear solver: mumps; 0 of 2 solved points needed a retry" in text


def test_the_shipped_problem_comments_state_their_numbers():
    """lake_tour.toml names the friction its egress climbs on (the vehicle's, 0.7: it said 0.4), and
    min_energy_egress.toml the least time of its climb (7.788 s with one motor; 7.362 s with the paper's two
    speeds, and it said 7.30 s before that), solved here."""
    import re

    from hepsopt.api import solve_problem
    from hepsopt.vehicle import load_vehicle

    root = Path(__file__).resolve().parents[1] / "problems"
    mu = float(re.search(r"the vehicle's mu ([0-9.]+)", (root / "lake_tour.toml").read_text()).group(1))
    assert mu == load_vehicle().friction
    text = (root / "min_energy_egress.toml").read_text()
    stated = float(re.search(r"the minimum time is ([0-9.]+) s", text).group(1))
    _, _, res, _ = solve_problem("min_time_egress")
    assert stated == pytest.approx(res.final_time_s, abs=5e-4)


def test_an_interrupt_a_c_call_swallowed_is_not_printed_and_still_raised():
    """Python 3.13 reports a KeyboardInterrupt that a C-API call swallowed (CasADi's typemaps, in
    PyObject_HasAttrString) as "Exception ignored in ...", with a traceback, on stderr; inside a guard the
    signal is remembered and raised when the block ends, so the report is dropped, not the interrupt (in a
    fresh process: pytest keeps such reports to itself)."""
    code = """
import os, signal, sys, time
from hepsopt import interrupt

class Dying:
    def __del__(self):
        raise KeyboardInterrupt  # reported through sys.unraisablehook, as a swallowed one is

before = sys.unraisablehook
try:
    with interrupt.guard():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(2.0)
        except KeyboardInterrupt:
            pass  # swallowed, as IPOPT's interface does
        Dying()
except KeyboardInterrupt:
    print("raised", sys.unraisablehook is before)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "raised True", r.stderr
    assert "Exception ignored" not in r.stderr and "Traceback" not in r.stderr, r.stderr
