"""DOE throughput: points per second of a 100-point sweep (10 slipway angles x 10 frictions) with 1 and
2 worker processes, and the speed-up of re-solving the parametric NLPs over building them at every point
(re-solving as a sweep does, and warm-started from the previous point as ``--warm-start`` does).

    python benchmarks/bench_doe.py [--points 100] [--rebuild-points 5] [problem ...]

Targets (issue 4, this 2-core machine): >= 20 points/s for paper_transition; re-solving >= 5x faster
than rebuilding; issue 12: >= 10 points/s on 2 workers. Each row is measured with the kernel cache
cold (off: the SX kernels a fresh clone runs) and warm (compiled first; ``hepsopt.ocp.compiled``),
then the same sweep cold and warm-started side by side (points/s, IPOPT iterations per point, the share of
fallbacks to a cold start, the warm answers' agreement with the cold ones: issue 30), then the CLI ``solve``
timing of bench_solve.py. Every number printed is measured in this run.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import tempfile
import time

from bench_solve import kernel_cache, print_cli_table  # the cache set-up and CLI timing of bench_solve.py

from hepsopt.api import run_doe
from hepsopt.doe import grid_design, parse_vary, point
from hepsopt.egress import EgressSolver
from hepsopt.problems import load_problem

RANGES = {"paper_transition": ("slipway_angle_deg=8:12", "friction=0.4:0.9"),
          "min_time_egress": ("slipway_angle_deg=5:15", "friction=0.4:0.9")}


def vary_flags(name: str, points: int) -> list[str]:
    n = max(1, round(math.sqrt(points)))
    return [f"{r}:{n}" for r in RANGES[name]]


def sweep_rate(name: str, points: int, workers: int) -> tuple[float, dict[str, int]]:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        _, rep, _ = run_doe(name, vary_flags(name, points), workers=workers, out=out, boundary=False,
                            progress=False)
        return rep.done / (time.perf_counter() - t0), rep.counts


def _results(folder: str) -> dict[tuple[str, ...], dict[str, str]]:
    """results.csv of a sweep folder by the point's inputs."""
    with open(f"{folder}/results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    columns = list(rows[0]) if rows else []
    inputs = columns[:columns.index("status")] if "status" in columns else []
    return {tuple(r[c] for c in inputs): r for r in rows}


def warm_vs_cold(name: str, points: int, workers: int) -> list[dict[str, float]]:
    """The same sweep twice in one run: every point from its own envelope law (the default, ``cold``), and
    each following the nearest point its worker solved (``--warm-start``). Per mode: points/s of wall time, IPOPT
    iterations per solved point, the share of points with a start from the neighbour that failed and was solved
    the cold way (the fallback), and the warm answers' agreement with the cold ones (within 1e-7 relative; the
    worst)."""
    out, rows = [], {}
    for warm in (False, True):
        with tempfile.TemporaryDirectory() as folder:
            t0 = time.perf_counter()
            _, rep, _ = run_doe(name, vary_flags(name, points), workers=workers, out=folder, boundary=False,
                                progress=False, warm_start=warm)
            wall = time.perf_counter() - t0
            rows[warm] = _results(folder)
        solved = [r for r in rows[warm].values() if r["status"] == "optimal"]
        fallbacks = sum("retry cold from the envelope law" in r.get("retries", "")
                        or "retry from the previous pass" in r.get("retries", "") for r in solved)
        out.append({"warm": warm, "rate": rep.done / wall,
                    "iterations": statistics.mean(float(r["iterations"]) for r in solved) if solved else math.nan,
                    "fallbacks": fallbacks / max(len(solved), 1)})
    diffs = [abs(float(w["objective"]) - float(rows[False][k]["objective"])) / abs(float(rows[False][k]["objective"]))
             for k, w in rows[True].items()
             if w["status"] == "optimal" and rows[False].get(k, {}).get("status") == "optimal"]
    out[1]["within"] = sum(d <= 1e-7 for d in diffs) / max(len(diffs), 1)
    out[1]["worst"] = max(diffs, default=math.nan)
    return out


def print_warm_vs_cold(problems: list[str], points: int, workers: int = 2) -> None:
    """Issue 30's side-by-side: each sweep cold and warm-started in one run (kernel cache as the caller set)."""
    print(f"\nthe same {points}-point sweep on {workers} workers, each point cold (its own envelope law) and "
          "following its worker's nearest solved point (--warm-start: each NLP from that one's on the same mesh)")
    print(f"{'problem':<18} {'start':>5} {'points/s':>9} {'it./point':>10} {'fallbacks':>10} "
          f"{'within 1e-7 of cold':>20} {'worst rel.':>11}")
    for name in problems:
        for r in warm_vs_cold(name, points, workers):
            tail = (f"{r['within']:>20.0%} {r['worst']:>11.1e}" if r["warm"] else f"{'-':>20} {'-':>11}")
            print(f"{name:<18} {'warm' if r['warm'] else 'cold':>5} {r['rate']:>9.2f} {r['iterations']:>10.1f} "
                  f"{r['fallbacks']:>10.0%} {tail}")


def rebuild_vs_resolve(name: str, n: int) -> tuple[float, float, float]:
    """Median seconds per point along the same points: a new solver (build + solve) at each point; one
    solver re-solved as a sweep does (every point from the envelope law, the NLPs of every mesh shape
    kept); and that solver warm-started from the previous point (``--warm-start``)."""
    base = load_problem(name)
    points = grid_design([parse_vary(f) for f in vary_flags(name, n * n)])[:n]
    rebuild = []
    for pt in points:
        pb = base.with_values(pt)
        t0 = time.perf_counter()
        EgressSolver(pb).solve(pb.vehicle(), pb)
        rebuild.append(time.perf_counter() - t0)
    out = [statistics.median(rebuild)]
    for warm in (False, True):
        solver = EgressSolver(base)
        solver.solve(base.vehicle(), base)
        for pt in points:  # one pass to meet the mesh shapes, as a sweep does after its first points
            pb = base.with_values(pt)
            solver.solve(pb.vehicle(), pb, warm=warm)
        times = []
        for pt in points:
            pb = base.with_values(pt)
            t0 = time.perf_counter()
            solver.solve(pb.vehicle(), pb, warm=warm)
            times.append(time.perf_counter() - t0)
        out.append(statistics.median(times))
    return out[0], out[1], out[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=["paper_transition", "min_time_egress"])
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--rebuild-points", type=int, default=5)
    parser.add_argument("--cli-runs", type=int, default=3)
    args = parser.parse_args()
    print(f"{'problem':<18} {'kernels':>7} {'pts/s 1 worker':>15} {'pts/s 2 workers':>16} {'2w/1w':>6} "
          f"{'rebuild s/pt':>13} {'re-solve s/pt':>14} {'speed-up':>9} {'warm s/pt':>10} {'speed-up':>9}  statuses")
    for name in args.problems:
        for mode in ("cold", "warm"):
            with tempfile.TemporaryDirectory() as folder:
                kernel_cache(mode, name, folder)
                # a one-worker sweep runs in this process: forget the solvers the other mode's sweep kept
                point._STATE.solvers.clear()
                point._STATE.solved.clear()
                r1, c1 = sweep_rate(name, args.points, 1)
                r2, _ = sweep_rate(name, args.points, 2)
                rb, rs, rw = rebuild_vs_resolve(name, args.rebuild_points)
                print(f"{name:<18} {mode:>7} {r1:>15.2f} {r2:>16.2f} {r2 / r1:>6.2f} {rb:>13.2f} {rs:>14.3f} "
                      f"{rb / rs:>8.1f}x {rw:>10.3f} {rb / rw:>8.1f}x  {c1}")
    print("\ntarget (issue 12): >= 10 points/s for paper_transition on 2 workers")
    with tempfile.TemporaryDirectory() as folder:
        kernel_cache("warm", args.problems[0], folder)
        print_warm_vs_cold(args.problems, args.points)
    print_cli_table(args.problems, args.cli_runs)


if __name__ == "__main__":
    main()
