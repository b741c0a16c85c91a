"""hepsopt: optimal control, simulation and sizing of series-hybrid electric amphibious vehicles.

Public API, the command line's twin (same defaults, same results; see the README's "Python API")::

    from hepsopt import solve_problem, run_doe, replay_paper, load_problem, load_vehicle, EgressSolver
    from hepsopt import load_sizing, size          # sizing (imported on first use)
"""

__version__ = "0.1.0"

from .api import run_doe, solve_problem  # noqa: E402
from .egress import EgressSolver, SolveResult  # noqa: E402
from .paper import replay_paper  # noqa: E402
from .physics.options import ModelOptions, model_options  # noqa: E402
from .problems import Problem, load_problem  # noqa: E402
from .simulate import simulate  # noqa: E402
from .vehicle import Vehicle, load_vehicle  # noqa: E402

__all__ = ["EgressSolver", "ModelOptions", "Problem", "Sizer", "SolveResult", "Vehicle", "load_problem",
           "load_sizing", "load_vehicle", "model_options", "replay_paper", "run_doe", "simulate", "size",
           "solve_problem"]

_LAZY = {"Sizer": "sizing", "size": "sizing", "load_sizing": "sizing_spec"}


def __getattr__(name: str):  # noqa: ANN202
    """The sizing API, imported on first use (it is not needed by a solve)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'hepsopt' has no attribute '{name}'")
