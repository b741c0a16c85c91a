"""The optimal egress: its phases as optimal-control phases, the solver (guess, solve, refinement, verification,
diagnosis) and what a solve returns.

Modules, each importing only those above it: :mod:`~hepsopt.egress.phases` (the water approach, the slipway
transition and the ramp climb as OCP phases), :mod:`~hepsopt.egress.result` (the result and its helpers),
:mod:`~hepsopt.egress.formulation`, :mod:`~hepsopt.egress.envelope`, :mod:`~hepsopt.egress.verify` and
:mod:`~hepsopt.egress.split` (the solver's parts: the OCP, the envelope law, the verification, the slip switch as a
free phase boundary), :mod:`~hepsopt.egress.solver` (:class:`EgressSolver`), :mod:`~hepsopt.egress.report` and
:mod:`~hepsopt.egress.plots` (what a solve writes).
"""

from .result import (
                     INFEASIBLE_STATUSES,
                     SLIP_JUMP_RAD_S,
                     TIME_ENERGY_TIE_S_PER_J,
                     EnvelopeRun,
                     SolveResult,
                     add_battery_states,
                     add_winding,
                     limits_exceeded,
                     pack_balance,
                     parameter_vector,
)
from .solver import EgressSolver

__all__ = ["INFEASIBLE_STATUSES", "SLIP_JUMP_RAD_S", "TIME_ENERGY_TIE_S_PER_J", "EgressSolver", "EnvelopeRun",
           "SolveResult", "add_battery_states", "add_winding", "limits_exceeded", "pack_balance", "parameter_vector"]
