"""Library entry points that the CLI (and a notebook) call."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from .egress import EgressSolver, SolveResult
from .problems import Problem, find_problem, load_problem
from .vehicle import Vehicle

if TYPE_CHECKING:  # the sweep machinery is imported by run_doe, not by a solve
    from .doe import SweepReport


def solve_problem(name_or_path: str | Problem, vehicle_path: str | Path | None = None,
                  values: dict[str, float] | None = None, model: str | None = None,
                  on_outputs: Callable[[list[dict]], None] | None = None,
                  ) -> tuple[Problem, Vehicle, SolveResult, str]:
    """Load a problem (or take a loaded one), apply ``values`` (problem or vehicle parameters by TOML
    name), solve and verify. ``on_outputs``: see :meth:`hepsopt.egress.EgressSolver.solve`.

    Returns (problem, vehicle, result, model name). Raises :class:`hepsopt.errors.InfeasibleError` with the
    binding limit when there is no solution, :class:`hepsopt.errors.SolverError` when IPOPT fails.
    """
    problem = name_or_path if isinstance(name_or_path, Problem) else load_problem(name_or_path)
    if values:
        problem = problem.with_values(values)
    vehicle = problem.vehicle(vehicle_path)
    model_name = model or problem.model
    solver = EgressSolver(problem, problem.options(model_name))
    result = solver.solve(vehicle, on_outputs=on_outputs)
    return problem, vehicle, result, model_name


def run_doe(problem: str, vary: list[str], design: str = "grid", samples: int = 0, seed: int = 0,
            mode: str = "optimal", model: str | None = None, vehicle: str | None = None,
            values: dict[str, float] | None = None, out: str | Path | None = None, workers: int | None = None,
            scheduler: str | None = None, dask_local: int | None = None, timeout_s: float | None = None,
            boundary: bool = True, progress: bool = True, warm_start: bool = False, retry_failed: bool = False,
            reports: bool = True) -> tuple[Path, SweepReport, list[dict]]:
    """Run (or resume) a sweep and its feasibility boundary; every argument checked before any work.

    The arguments are ``hepsopt doe``'s flags, with its defaults: ``vary`` the ``--vary`` texts,
    ``values`` the ``--set`` values by name, ``workers`` the number of processes (default: the cores;
    a script needs no ``if __name__ == "__main__"`` guard), ``warm_start``: see
    :class:`hepsopt.doe.SweepConfig`, ``retry_failed``: run the points that failed or timed out again,
    ``reports``: write results.csv, the maps and summary.md (:func:`hepsopt.doe.report.write_reports`)
    at the end. Returns (output folder, report, boundary rows); ``report.interrupted`` after Ctrl-C
    (then the boundary is what was stored before it and no report is written).
    """
    from .doe import SweepConfig, SweepSpec, compute_boundary, parse_vary, run_sweep
    from .doe.executors import check_executor_flags
    from .doe.report import write_reports
    from .doe.store import folder_lock
    from .outdir import prepare_output_dir

    check_executor_flags(workers, scheduler, dask_local)
    path = str(find_problem(problem))
    fixed = tuple(sorted((values or {}).items()))
    factors = [parse_vary(v, design) for v in vary]
    config = SweepConfig(path, model, vehicle, fixed, mode, timeout_s, warm_start)
    spec = SweepSpec(config, factors, design, samples, seed)
    # run_sweep validates the whole design (the fixed values with every corner) before it writes anything
    folder = Path(out) if out else Path("results") / "doe" / spec.config.base_problem.name
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    spec.validate()  # before the folder is made or locked
    with folder_lock(prepare_output_dir(folder)):  # one sweep at a time in a folder: a second says who holds it
        report = run_sweep(spec, folder, workers=n_workers, scheduler=scheduler, dask_local=dask_local,
                           progress=progress, retry_failed=retry_failed)
        rows: list[dict] = []
        if boundary and not report.interrupted:
            rows, report.interrupted = compute_boundary(spec, folder, workers=n_workers, scheduler=scheduler,
                                                        dask_local=dask_local, progress=progress,
                                                        retry_failed=retry_failed)
        if reports and not report.interrupted:
            write_reports(folder)
    return folder, report, rows
