"""IPOPT as the transcription uses it: the option sets (default, primal start, unscaled, warm start), the solver
built for a linear-solver mode, and one solve run with its retry on MUMPS and its attempt record."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from .. import interrupt
from . import linear_solver
from .derivatives import structured_options

DEFAULT_IPOPT = {"tol": 1e-9, "acceptable_tol": 1e-5, "acceptable_iter": 5, "acceptable_constr_viol_tol": 1e-9,
                 "acceptable_obj_change_tol": 1e-10, "max_iter": 1000, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}
#: a start from a good primal guess without multipliers (a refined mesh, a nearby parameter)
PRIMAL_IPOPT = {"mu_init": 1e-5, "bound_push": 1e-8, "bound_frac": 1e-8, "slack_bound_push": 1e-8,
                "slack_bound_frac": 1e-8}
#: the retry of a failed start: the same start without IPOPT's gradient-based scaling of the NLP (the
#: third refinement pass of min_time_egress at 10 deg, mu = 0.6, which ends in IPOPT's restoration phase
#: from a start near the optimum, converges so in 44 iterations)
UNSCALED_IPOPT = {"nlp_scaling_method": "none"}
#: a start from a previous solution with its multipliers (same mesh)
WARM_IPOPT = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9, "warm_start_bound_frac": 1e-9,
              "warm_start_slack_bound_push": 1e-9, "warm_start_slack_bound_frac": 1e-9,
              "warm_start_mult_bound_push": 1e-9, "mu_init": 1e-6}


def ipopt_solver(name: str, nlp: dict[str, Any], ipopt_options: dict[str, Any], mode: str,
                 derivatives: dict[str, ca.Function] | None = None, sibling: ca.Function | None = None
                 ) -> ca.Function:
    """An IPOPT instance of ``nlp`` for a start ``mode``: ``cold``, ``primal`` (a good guess:
    :data:`PRIMAL_IPOPT`), ``warm`` (with multipliers: :data:`WARM_IPOPT`) or ``unscaled`` (the retry of a
    failed cold start: :data:`UNSCALED_IPOPT`). The KKT systems go to hepsopt's own LDL^T unless
    ``ipopt_options`` name a ``linear_solver`` (:mod:`hepsopt.ocp.linear_solver`), or the mode ends in
    :data:`MUMPS_FALLBACK` (:func:`run_ipopt`'s retry on MUMPS). ``derivatives``: IPOPT's
    ``grad_f``, ``jac_g`` and ``hess_lag`` (:func:`hepsopt.ocp.derivatives.derivative_functions`);
    without them the NLP is expanded to SX and CasADi differentiates it, unless ``sibling`` (an instance of
    the same ``nlp`` for another mode) gives its own: a second start mode of the co-design NLP then costs
    about 1 s to build instead of the 8-10 s of deriving its Hessian again (issue 30)."""
    ipopt = ipopt_for_mode(ipopt_options, mode)
    opts: dict[str, Any] = {"ipopt": ipopt, "print_time": False, "error_on_fail": False, "expand": True}
    if derivatives is not None:
        opts.update(structured_options(derivatives))
    elif sibling is not None:
        opts.update({"grad_f": sibling.get_function("nlp_grad_f"), "jac_g": sibling.get_function("nlp_jac_g"),
                     "hess_lag": sibling.get_function("nlp_hess_l")})
    return ca.nlpsol(name, "ipopt", nlp, opts)


#: the suffix of a start mode that solves on MUMPS (:func:`run_ipopt`)
MUMPS_FALLBACK = "+mumps"


def ipopt_for_mode(ipopt_options: dict[str, Any], mode: str) -> dict[str, Any]:
    """The IPOPT options of :func:`ipopt_solver`'s instance for ``mode``: the linear solver's, the
    caller's, then the start mode's."""
    base = mode.removesuffix(MUMPS_FALLBACK)
    if mode != base:  # the retry of a start that failed on hepsopt's solver
        ipopt = {**ipopt_options, "linear_solver": "mumps"}
    elif linear_solver.serves(ipopt_options):
        ipopt = {**linear_solver.ipopt_options(), **ipopt_options}
    else:
        ipopt = dict(ipopt_options)
    ipopt.update({"cold": {}, "primal": PRIMAL_IPOPT, "warm": WARM_IPOPT, "unscaled": UNSCALED_IPOPT}[base])
    return ipopt


def attempt_record(ipopt_options: dict[str, Any], mode: str, stats: dict[str, Any], reason: str) -> dict[str, Any]:
    """One IPOPT attempt as recorded with a solve: its start mode, linear solver, status, iterations
    and why it ran (``first`` or the retry's cause)."""
    return {"mode": mode.removesuffix(MUMPS_FALLBACK),
            "linear_solver": linear_solver.name_for(ipopt_for_mode(ipopt_options, mode)),
            "status": str(stats.get("return_status", "unknown")), "iterations": int(stats.get("iter_count", 0)),
            "reason": reason}
#: IPOPT's statuses of a solve a Ctrl-C (:mod:`hepsopt.interrupt`) or its wall-time limit (a sweep's
#: ``--timeout``) stopped: never solved again
INTERRUPTED_STATUSES = ("NonIpopt_Exception_Thrown", "User_Requested_Stop", "Maximum_WallTime_Exceeded",
                        "Maximum_CpuTime_Exceeded")


def run_ipopt(solver_for: Callable[[str], ca.Function], mode: str, ipopt_options: dict[str, Any],
              args: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any], float, np.ndarray]:
    """Solve from ``args`` on the IPOPT instance ``solver_for(mode)``: (its result, its stats with
    ``iter_count`` summed over the attempts and its ``attempts``, each an :func:`attempt_record`; the
    seconds; the primal solution). A solve that fails on
    hepsopt's KKT solver is solved once more from the same start on MUMPS (``mode`` +
    :data:`MUMPS_FALLBACK`): IPOPT's path differs with the solver, and over a 100-point sweep of
    ``paper_transition`` two points that converge on MUMPS failed on hepsopt's solver. A solve a Ctrl-C
    or the time limit stopped is not solved again (:data:`INTERRUPTED_STATUSES`)."""
    t0 = time.perf_counter()
    solver = solver_for(mode)
    with interrupt.quiet_solver_warning():
        res = solver(**args)
    interrupt.check()
    stats = dict(solver.stats())
    attempts = [attempt_record(ipopt_options, mode, stats, "first")]
    if (not stats.get("success") and stats.get("return_status") not in INTERRUPTED_STATUSES
            and linear_solver.serves(ipopt_options)):
        iterations = int(stats.get("iter_count", 0))
        failed = str(stats.get("return_status", "unknown"))
        solver = solver_for(mode + MUMPS_FALLBACK)
        with interrupt.quiet_solver_warning():
            res = solver(**args)
        interrupt.check()
        stats = dict(solver.stats())
        attempts.append(attempt_record(ipopt_options, mode + MUMPS_FALLBACK, stats,
                                       f"retry on MUMPS: {failed} on hepsopt's LDL^T"))
        stats["iter_count"] = int(stats.get("iter_count", 0)) + iterations
    stats["attempts"] = attempts
    elapsed = time.perf_counter() - t0
    return res, stats, elapsed, np.asarray(res["x"]).ravel()
