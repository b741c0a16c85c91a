"""The four examples a notebook user would write run as shipped (each asserts its own independent check: the
optimum against the paper's policy and its replay, a boundary that grows with the angle, every requirement met
by the re-solves at the sized design, the optimal EMS below each rule at the same final SOC)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(name: str, cwd: Path) -> str:
    proc = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py")], cwd=cwd, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_every_example_is_listed_here():
    assert {p.stem for p in EXAMPLES.glob("*.py")} == {"solve_and_plot", "sweep_map", "size_motor", "mission_ems"}


@pytest.mark.slow
def test_solve_and_plot(tmp_path):
    out = _run("solve_and_plot", tmp_path)
    assert re.search(r"paper_transition \(consistent\): optimal, 2\.98\d\d s", out)
    assert (tmp_path / "results/examples/solve_and_plot.png").stat().st_size > 10_000


@pytest.mark.slow
def test_sweep_map(tmp_path):
    out = _run("sweep_map", tmp_path)
    assert "least friction to climb 8 deg: 0.21" in out and "12 points" in out
    assert (tmp_path / "results/examples/sweep/map_final_time_s.png").is_file()


@pytest.mark.slow
def test_size_motor(tmp_path):
    out = _run("size_motor", tmp_path)
    assert out.startswith("optimal: motor") and "slipway: 2.5 s against 2.5" in out


@pytest.mark.slow
def test_mission_ems(tmp_path):
    out = _run("mission_ems", tmp_path)
    fuel = {line[:38].strip(): float(line.split()[-2]) for line in out.splitlines()[1:]}
    assert fuel["thermostat"] == pytest.approx(0.954, abs=5e-4) and fuel["follower"] == pytest.approx(0.692, abs=5e-4)
    assert fuel["optimal, to the thermostat's final SOC"] < fuel["thermostat"]
