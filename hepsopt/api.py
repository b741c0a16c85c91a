"""Library entry points that the CLI (and a notebook) call."""

from __future__ import annotations

from pathlib import Path

from .egress import EgressSolver, SolveResult
from .problems import Problem, load_problem
from .vehicle import Vehicle


def solve_problem(name_or_path: str, vehicle_path: str | Path | None = None, values: dict[str, float] | None = None,
                  model: str | None = None) -> tuple[Problem, Vehicle, SolveResult, str]:
    """Load a problem, apply ``values`` (problem or vehicle parameters by TOML name), solve and verify.

    Returns (problem, vehicle, result, model name). Raises :class:`hepsopt.errors.InfeasibleError` with the
    binding limit when there is no solution, :class:`hepsopt.errors.SolverError` when IPOPT fails.
    """
    problem = load_problem(name_or_path)
    if values:
        problem = problem.with_values(values)
    vehicle = problem.vehicle(vehicle_path)
    model_name = model or problem.model
    solver = EgressSolver(problem, problem.options(model_name))
    result = solver.solve(vehicle)
    return problem, vehicle, result, model_name
