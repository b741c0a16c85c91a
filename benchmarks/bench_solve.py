"""Solve benchmarks: NLP build time, cold solve time and iterations on the refined mesh, and the warm
re-solve at a nearby slipway angle (+0.2 deg) as a ratio of a cold build and solve. Medians of --runs.

    python benchmarks/bench_solve.py [--runs 5] [problem ...]

Targets (issue 3): paper_transition solved in < 0.1 s and min_time_egress in < 0.5 s once built; a warm
re-solve at a nearby parameter >= 3x faster than a cold build and solve.
"""

from __future__ import annotations

import argparse
import statistics
import time

from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.ocp.multiphase import Transcription
from hepsopt.problems import load_problem


def bench(name: str, runs: int) -> dict[str, float]:
    problem = load_problem(name)
    solver = EgressSolver(problem)
    vehicle = problem.vehicle()
    ref = solver.solve(vehicle, verify=False)  # refine once: the mesh the benchmark uses
    tr = ref.extras["transcription"]
    p = parameter_vector(vehicle, problem)
    near = problem.with_values({"slipway_angle_deg": problem.parameters["slipway_angle_deg"] + 0.2})
    p_near = parameter_vector(near.vehicle(), near)
    run = solver.envelope(p)
    guess, _ = solver._start_guess(None, p, run)  # the envelope law, interpolated onto the refined mesh
    builds, colds, cold_iters, warms, warm_iters = [], [], [], [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        fresh = Transcription(tr.ocp, tr.meshes, solver._ipopt())
        builds.append(time.perf_counter() - t0)
        res = fresh.solve(p, guess)
        colds.append(res.solve_s)
        cold_iters.append(res.iterations)
        warm = fresh.solve(p_near, None, warm_from=res)
        warms.append(warm.solve_s)
        warm_iters.append(warm.iterations)
    out = {"build_s": statistics.median(builds), "solve_s": statistics.median(colds),
           "iterations": statistics.median(cold_iters), "warm_s": statistics.median(warms),
           "warm_iterations": statistics.median(warm_iters), "intervals": sum(m.intervals for m in tr.meshes),
           "refined_time_s": ref.final_time_s}
    out["warm_speedup"] = (out["build_s"] + out["solve_s"]) / out["warm_s"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=["paper_transition", "min_time_egress", "min_energy_egress"])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    print(f"{'problem':<20} {'intervals':>9} {'build s':>8} {'solve s':>8} {'iter':>5} {'warm s':>8} "
          f"{'w.iter':>6} {'(build+solve)/warm':>19}")
    for name in args.problems:
        r = bench(name, args.runs)
        print(f"{name:<20} {r['intervals']:>9d} {r['build_s']:>8.3f} {r['solve_s']:>8.3f} {r['iterations']:>5.0f} "
              f"{r['warm_s']:>8.3f} {r['warm_iterations']:>6.0f} {r['warm_speedup']:>18.1f}x")


if __name__ == "__main__":
    main()
