"""Solve benchmarks: NLP build time, cold solve time and iterations on the refined mesh (medians over five
starts: the envelope law simulated to rtol 1e-8 ... 1e-12), and the warm re-solve at a nearby slipway
angle (+0.2 deg) as a ratio of a cold build and solve. Medians of --runs.
Then the wall time of the CLI ``solve`` of each problem in a fresh process (median of --cli-runs) and
where it goes: import, guess (the envelope law), NLP builds, IPOPT, refinement bookkeeping,
verification, and the rest (problem loading, solution.json, figures).

    python benchmarks/bench_solve.py [--runs 5] [--cli-runs 3] [problem ...]

Targets (issue 3): paper_transition solved in < 0.1 s and min_time_egress in < 0.5 s once built; a warm
re-solve at a nearby parameter >= 3x faster than a cold build and solve. Issue 12: the CLI ``solve
min_time_egress`` under 1.5 s of wall time in a fresh process; ``rest`` is loading the problem, the
outputs, ``solution.json`` and waiting for the figures (drawn by two forked processes).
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

from hepsopt.egress import EgressSolver, parameter_vector
from hepsopt.ocp.multiphase import Transcription
from hepsopt.problems import load_problem

#: the tolerances of the envelope simulations the cold solves start from (one start each)
STARTS_RTOL = (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


def bench(name: str, runs: int) -> dict[str, float]:
    problem = load_problem(name)
    solver = EgressSolver(problem)
    vehicle = problem.vehicle()
    ref = solver.solve(vehicle, verify=False)  # refine once: the mesh the benchmark uses
    tr = ref.extras["transcription"]
    p = parameter_vector(vehicle, problem)
    near = problem.with_values({"slipway_angle_deg": problem.parameters["slipway_angle_deg"] + 0.2})
    p_near = parameter_vector(near.vehicle(), near)
    # the envelope law interpolated onto the refined mesh, simulated at five tolerances: IPOPT's iteration
    # count from this start changes twofold with a change of 1e-8 in it, so one start is one sample
    guesses = [solver._start_guess(None, p, solver.envelope(p, rtol))[0] for rtol in STARTS_RTOL]
    builds, colds, cold_iters, warms, warm_iters = [], [], [], [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        fresh = Transcription(tr.ocp, tr.meshes, solver._ipopt())
        builds.append(time.perf_counter() - t0)
        for guess in guesses:
            res = fresh.solve(p, guess)
            colds.append(res.solve_s)
            cold_iters.append(res.iterations)
        warm = fresh.solve(p_near, None, warm_from=res)
        warms.append(warm.solve_s)
        warm_iters.append(warm.iterations)
    out = {"build_s": statistics.median(builds), "solve_s": statistics.median(colds),
           "iterations": statistics.median(cold_iters), "iterations_range": (min(cold_iters), max(cold_iters)),
           "warm_s": statistics.median(warms), "warm_iterations": statistics.median(warm_iters),
           "intervals": sum(m.intervals for m in tr.meshes), "refined_time_s": ref.final_time_s}
    out["warm_speedup"] = (out["build_s"] + out["solve_s"]) / out["warm_s"]
    return out


#: the columns of the CLI timing: wall time, interpreter start, imports, then the solve's own parts
CLI_COLUMNS = ("wall_s", "start_s", "import_s", "guess_s", "build_s", "ipopt_s", "refine_s", "verify_s", "rest_s")


def _settle(cache: Path, timeout_s: float = 120.0) -> None:
    """Wait until the background compiler a run left (``build_*`` folders in the kernel cache) is done, so
    that it does not run beside the next timed run."""
    t0 = time.perf_counter()
    while any((cache / "kernels").glob("build_*")) and time.perf_counter() - t0 < timeout_s:
        time.sleep(0.2)


def kernel_cache(mode: str, name: str, folder: str) -> None:
    """Set this process's (and its workers') kernel cache: ``cold`` off (SX kernels, as a fresh clone
    runs), ``warm`` in ``folder``, compiled first by an untimed solve of ``name``."""
    if mode == "cold":
        os.environ["HEPSOPT_KERNEL_CACHE"] = "off"
        return
    os.environ.update({"HEPSOPT_KERNEL_CACHE": "on", "HEPSOPT_CACHE_DIR": folder})
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([sys.executable, "-m", "hepsopt", "solve", name, "--out", out], capture_output=True, check=True)
    _settle(Path(folder))


def _cli_once(name: str, cache: Path) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        code = ("import json, sys, time; t0 = time.perf_counter(); from hepsopt.cli import main; "
                "t1 = time.perf_counter(); rc = main(['solve', sys.argv[1], '--out', sys.argv[2]]); "
                "t2 = time.perf_counter(); print(json.dumps({'import_s': t1 - t0, 'main_s': t2 - t1, 'rc': rc}))")
        env = {**os.environ, "HEPSOPT_CACHE_DIR": str(cache), "HEPSOPT_KERNEL_CACHE": "on"}
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", code, name, tmp], capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"solve {name} failed: {r.stderr.strip().splitlines()[-1]}")
        inner = json.loads(r.stdout.strip().splitlines()[-1])
        timing = json.loads((Path(tmp) / "solution.json").read_text())["timing"]
    _settle(cache)
    return {"wall_s": wall, "start_s": wall - inner["import_s"] - inner["main_s"],
            "import_s": inner["import_s"], "guess_s": timing["guess_s"], "build_s": timing["build_s"],
            "ipopt_s": timing["solve_s"], "refine_s": timing["refine_s"], "verify_s": timing["verify_s"],
            "rest_s": inner["main_s"] - timing["total_s"]}


def cli_wall(name: str, runs: int, cache: str = "cold") -> dict[str, float]:
    """Medians over ``runs`` fresh processes of ``python -m hepsopt solve NAME``: wall time and its parts.
    ``cache``: ``cold`` (every run with an empty kernel cache, as on a fresh machine) or ``warm`` (the
    kernels compiled by an untimed run first; :mod:`hepsopt.ocp.compiled`)."""
    rows = []
    with tempfile.TemporaryDirectory() as shared:
        if cache == "warm":
            _cli_once(name, Path(shared))
        for _ in range(runs):
            if cache == "warm":
                rows.append(_cli_once(name, Path(shared)))
            else:
                with tempfile.TemporaryDirectory() as fresh:
                    rows.append(_cli_once(name, Path(fresh)))
    return {k: statistics.median(r[k] for r in rows) for k in rows[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=["paper_transition", "min_time_egress", "min_energy_egress"])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--cli-runs", type=int, default=3)
    args = parser.parse_args()
    print(f"{'problem':<20} {'kernels':>7} {'intervals':>9} {'build s':>8} {'solve s':>8} {'iter':>5} {'it. range':>9} "
          f"{'warm s':>8} {'w.iter':>6} {'(build+solve)/warm':>19}")
    for name in args.problems:
        for mode in ("cold", "warm"):
            with tempfile.TemporaryDirectory() as folder:
                kernel_cache(mode, name, folder)
                r = bench(name, args.runs)
            lo, hi = r["iterations_range"]
            print(f"{name:<20} {mode:>7} {r['intervals']:>9d} {r['build_s']:>8.3f} {r['solve_s']:>8.3f} "
                  f"{r['iterations']:>5.0f} {f'{lo}-{hi}':>9} {r['warm_s']:>8.3f} {r['warm_iterations']:>6.0f} "
                  f"{r['warm_speedup']:>18.1f}x")
    print_cli_table(args.problems, args.cli_runs)


def print_cli_table(problems: list[str], runs: int) -> None:
    """The CLI timing, with a cold and with a warm kernel cache (targets: 1.5 s and 1.0 s)."""
    for cache, target in (("cold", 1.5), ("warm", 1.0)):
        print(f"\nCLI `solve` in a fresh process, {cache} kernel cache (median of {runs}), seconds; target "
              f"(issue 12): min_time_egress < {target} s")
        print(f"{'problem':<20} " + " ".join(f"{c[:-2]:>8}" for c in CLI_COLUMNS))
        for name in problems:
            c = cli_wall(name, runs, cache)
            print(f"{name:<20} " + " ".join(f"{c[k]:>8.2f}" for k in CLI_COLUMNS))


if __name__ == "__main__":
    main()
