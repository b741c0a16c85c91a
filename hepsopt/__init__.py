"""hepsopt: optimal control, simulation and sizing of series-hybrid electric amphibious vehicles.

Public API, the command line's twin (same defaults, same results; see the README's "Python API")::

    from hepsopt import solve_problem, run_doe, replay_paper, load_problem, load_vehicle, EgressSolver
    from hepsopt import load_sizing, size          # sizing
"""

__version__ = "0.1.0"

__all__ = ["EgressSolver", "ModelOptions", "Problem", "Sizer", "SolveResult", "Vehicle", "load_problem",
           "load_sizing", "load_vehicle", "model_options", "replay_paper", "run_doe", "simulate", "size",
           "solve_problem"]

#: every public name and the module it lives in, imported on first use: ``python -m hepsopt solve``
#: then loads only what a solve needs (not the sweep, sizing or replay machinery)
_LAZY = {"run_doe": "api", "solve_problem": "api", "EgressSolver": "egress", "SolveResult": "egress",
         "replay_paper": "paper", "ModelOptions": "physics.options", "model_options": "physics.options",
         "Problem": "problems", "load_problem": "problems", "Vehicle": "vehicle",
         "load_vehicle": "vehicle", "Sizer": "sizing", "size": "sizing", "load_sizing": "sizing"}

# eager: the function's name is its module's, and the function must win over the submodule attribute. This is
# the package's one heavy import (CasADi); a Ctrl-C during it, under ``python -m hepsopt`` (argv[0] is "-m" while
# the package loads), is the command's "interrupted" and exit 130, not a traceback
try:
    from .simulate import simulate  # noqa: E402
except KeyboardInterrupt:
    import sys as _sys

    if _sys.argv[:1] == ["-m"]:
        print("hepsopt: interrupted", file=_sys.stderr)
        _sys.stderr.flush()
        import os as _os

        # not SystemExit: raised inside the import of the package runpy is about to run, it still let the
        # interpreter end by SIGINT (returncode -2) in 6-7 of 40 runs interrupted 0.9-1.2 s after the start on
        # a loaded machine; _exit(130) in none of 80 (nothing is computed yet: no output to keep or flush)
        _os._exit(130)
    raise


def __getattr__(name: str):  # noqa: ANN202
    """A public name, imported from its module on first use."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'hepsopt' has no attribute '{name}'")


def __dir__() -> list[str]:
    """The module's names and the public ones imported on first use (``dir(hepsopt)`` lists ``__all__``)."""
    return sorted({*globals(), *__all__})
