"""The command line: outputs, and one-line errors with non-zero exit codes and no traceback."""

import csv
import subprocess
import sys

import pytest

from hepsopt.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "hepsopt", *args], capture_output=True, text=True, timeout=300)


def test_replay_transition_writes_comparison_and_figures(tmp_path):
    out = tmp_path / "r"
    assert main(["replay", "transition", "--out", str(out)]) == 0
    with (out / "comparison.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["quantity", "unit", "paper", "hepsopt", "rel_error"]
    names = {r["quantity"] for r in rows}
    assert "table2.u_end.m860.theta20" in names and len([n for n in names if n.startswith("table")]) == 80
    row = next(r for r in rows if r["quantity"] == "table2.u_end.m860.theta20")
    assert float(row["rel_error"]) == pytest.approx((float(row["hepsopt"]) - 2.01) / 2.01, abs=1e-5)
    for f in ("comparison.md", "transition_timeseries.csv", "fig13_draft.png", "fig14_speed.png",
              "fig15_resistance.png", "fig16_power.png"):
        assert (out / f).stat().st_size > 0
    # the run's page, in a real browser: the paper comparison, one row per number of comparison.csv
    from browser_check import check_report

    check_report(out / "report.html", {"compared": len(rows)}, "replay")
    assert "table2.u_end.m860.theta20" in (out / "report.html").read_text()


@pytest.mark.parametrize("args, fragment", [
    (["replay", "land", "--set", "mass_kg=-5"], "mass_kg = -5.0 is out of range: allowed 100 to 5000 kg"),
    (["replay", "land", "--set", "masss_kg=700"], "unknown vehicle parameter 'masss_kg'"),
    (["replay", "land", "--set", "mass_kg"], "--set expects NAME=VALUE"),
    (["replay", "land", "--vehicle", "nowhere.toml"], "vehicle file not found"),
])
def test_bad_input_one_line_exit_2(args, fragment):
    r = run(*args)
    assert r.returncode == 2
    assert fragment in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_malformed_vehicle_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[chassis]\nmass_kg = = 3\n")
    r = run("replay", "land", "--vehicle", str(bad))
    assert r.returncode == 2 and "not valid TOML" in r.stderr and "Traceback" not in r.stderr


def test_unknown_scenario_is_rejected():
    r = run("replay", "moon")
    assert r.returncode == 2 and "invalid choice" in r.stderr


_POOL_SCRIPT = """
import json, pickle, sys
from pathlib import Path
from hepsopt.reports.figure_pool import FigurePool
from hepsopt.egress.plots import plot_solution
outputs, phases = pickle.loads(Path(sys.argv[1]).read_bytes())
with FigurePool() as pool:
    forked = pool.pid is not None
    parallel = pool.draw(outputs, phases, Path(sys.argv[2]), "t")
serial = plot_solution(outputs, phases, Path(sys.argv[3]), "t")
print(json.dumps([forked, [p.name for p in parallel], [p.name for p in serial]]))
"""


def test_figure_pool_draws_the_serial_figures_in_forked_processes(tmp_path):
    """In a fresh process (no other threads) the pool forks, and its two processes write the same five
    files, byte for byte, as drawing them one after the other in the process itself."""
    import json
    import pickle

    from hepsopt.api import solve_problem

    _, _, res, _ = solve_problem("min_time_egress")
    data = tmp_path / "outputs.pkl"
    data.write_bytes(pickle.dumps((res.outputs, ("water", "transition", "land"))))
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    run = subprocess.run([sys.executable, "-c", _POOL_SCRIPT, str(data), str(tmp_path / "a"), str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    forked, parallel, serial = json.loads(run.stdout.strip().splitlines()[-1])
    names = ["motion.png", "motor_envelope.png", "traction.png", "draft_buoyancy.png", "resistance.png"]
    assert forked and parallel == names and serial == names  # forked, and the paths in the serial order
    for n in names:
        assert (tmp_path / "a" / n).read_bytes() == (tmp_path / "b" / n).read_bytes(), n
