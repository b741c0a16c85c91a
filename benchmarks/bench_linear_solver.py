"""The linear solver's cost and reliability, MUMPS (the default) against hepsopt's experimental LDL^T
(``HEPSOPT_LINEAR_SOLVER=ldl``), measured in one run on the same machine:

- the CLI ``solve`` of each problem in a fresh process (median of --cli-runs wall seconds, and the
  IPOPT seconds and iterations it reports);
- a ``paper_transition`` sweep (--points, 2 workers, 10 x 10 over slipway angle 8-12 deg and friction
  0.4-0.9): points per second, statuses, how many points needed a retry (a MUMPS fallback of the LDL^T,
  an unscaled or cold restart), and the largest relative difference of each point's objective from
  MUMPS's.

    python benchmarks/bench_linear_solver.py [--points 100] [--cli-runs 3] [problem ...]

Issue 24's contract: the default solver gives MUMPS's statuses and objectives (<= 1e-6 relative) on the
100-point sweep with no retry needed. The kernel cache is off (the SX kernels a fresh clone runs), so
the two solvers share everything but the factorisation.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hepsopt.api import run_doe
from hepsopt.doe.store import Store

SOLVERS = ("mumps", "ldl")


def cli_solve(name: str, solver: str, runs: int) -> tuple[float, float, int]:
    """Median wall seconds of ``python -m hepsopt solve NAME`` on ``solver``, with IPOPT's seconds and
    iterations from its solution.json."""
    walls, ipopt, iters = [], [], []
    env = {**os.environ, "HEPSOPT_LINEAR_SOLVER": solver, "HEPSOPT_KERNEL_CACHE": "off"}
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "hepsopt", "solve", name, "--out", out], check=True, env=env,
                           capture_output=True)
            walls.append(time.perf_counter() - t0)
            data = json.loads((Path(out) / "solution.json").read_text())
            assert data["linear_solver"]["configured"] == solver, data["linear_solver"]
            ipopt.append(data["timing"]["solve_s"])
            iters.append(data["iterations"])
    return statistics.median(walls), statistics.median(ipopt), int(statistics.median(iters))


def sweep(solver: str, points: int) -> tuple[float, dict[str, int], dict[str, tuple[str, float | None]], int]:
    """(points/s, status counts, objective by point, points with a retry) of the paper_transition sweep."""
    n = max(1, round(points ** 0.5))
    os.environ["HEPSOPT_LINEAR_SOLVER"] = solver
    os.environ["HEPSOPT_KERNEL_CACHE"] = "off"
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        folder, rep, _ = run_doe("paper_transition", [f"slipway_angle_deg=8:12:{n}", f"friction=0.4:0.9:{n}"],
                                 workers=2, out=out, boundary=False, progress=False)
        rate = rep.done / (time.perf_counter() - t0)
        with Store(Path(folder) / "doe.sqlite") as store:
            rows = store.rows()
    objectives = {f"{r['slipway_angle_deg']:.6g},{r['friction']:.6g}": (r["status"], r["objective"]) for r in rows}
    retried = sum(bool((r.get("solver") or {}).get("retries")) for r in rows)
    return rate, rep.counts, objectives, retried


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=["paper_transition", "min_time_egress", "min_energy_egress"])
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--cli-runs", type=int, default=3)
    args = parser.parse_args()
    print("| problem | MUMPS: wall, IPOPT s, iterations | LDL^T: wall, IPOPT s, iterations | wall MUMPS/LDL^T |")
    print("|---|---|---|---|")
    for name in args.problems:
        m, ldl = (cli_solve(name, s, args.cli_runs) for s in SOLVERS)
        print(f"| {name} | {m[0]:.2f} s, {m[1]:.3f} s, {m[2]} | {ldl[0]:.2f} s, {ldl[1]:.3f} s, {ldl[2]} | "
              f"{m[0] / ldl[0]:.2f}x |", flush=True)
    results = {s: sweep(s, args.points) for s in SOLVERS}
    ref = results["mumps"][2]
    print(f"\npaper_transition sweep, {args.points} points, 2 workers, kernel cache off:\n")
    print("| solver | points/s | statuses | points with a retry | same status as MUMPS | max rel. objective diff |")
    print("|---|---|---|---|---|---|")
    for s in SOLVERS:
        rate, counts, objectives, retried = results[s]
        same = sum(objectives[k][0] == ref[k][0] for k in ref)
        diffs = [abs(objectives[k][1] - ref[k][1]) / abs(ref[k][1]) for k in ref
                 if objectives[k][1] is not None and ref[k][1] is not None and objectives[k][0] == ref[k][0]]
        print(f"| {s} | {rate:.2f} | {json.dumps(counts, sort_keys=True)} | {retried} | {same} of {len(ref)} | "
              f"{max(diffs) if diffs else float('nan'):.1e} |", flush=True)
    print(f"\nMUMPS's cost: {results['ldl'][0] / results['mumps'][0]:.2f}x the LDL^T's sweep time")


if __name__ == "__main__":
    main()
