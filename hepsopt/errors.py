"""Errors that reach the user as one clear line (no traceback)."""


class HepsoptError(Exception):
    """A known failure: bad input, an unknown name, an infeasible request.

    ``exit_code`` is what the CLI returns: 2 for bad input, 3 for an infeasible problem,
    4 for a solver failure.
    """

    exit_code = 2


class InputError(HepsoptError):
    """Malformed or out-of-range input (a TOML file, a flag, a parameter)."""

    exit_code = 2


class InfeasibleError(HepsoptError):
    """The problem has no solution; the message names the binding limit."""

    exit_code = 3


class SolverError(HepsoptError):
    """The solver failed for a reason other than proven infeasibility."""

    exit_code = 4
