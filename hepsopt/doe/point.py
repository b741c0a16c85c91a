"""One point of a sweep: the shared configuration, the task a worker runs and what it records."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import interrupt
from ..egress.report import peak_metrics
from ..errors import InfeasibleError, InputError, SolverError
from ..problems import Problem, load_problem
from .designs import PAYLOAD, point_key

MODES = ("optimal", "replay")
#: a point's status when it has a result: solved (mode optimal) or simulated (mode replay)
SUCCESS = ("optimal", "simulated")
#: statuses ``--retry-failed`` runs again
RETRYABLE = ("failed", "timeout")
#: the numbers recorded for every point (SI units)
METRICS = ("objective", "final_time_s", "final_speed_m_s", "energy_J", "peak_power_W", "peak_traction_use",
           "min_normal_load_N", "verification_error", "collocation_error", "iterations", "build_s", "solve_s",
           "total_s")


@dataclass(frozen=True)
class SweepConfig:
    """What every point shares: the problem (file path), model, vehicle file, fixed values and mode."""

    problem: str
    model: str | None = None
    vehicle: str | None = None
    fixed: tuple[tuple[str, float], ...] = ()
    mode: str = "optimal"
    timeout_s: float | None = None
    #: each point follows the nearest point its worker solved (``EgressSolver.solve(follow=...)``: each NLP starts
    #: from that one's on the same mesh; fewer iterations, but on this non-convex NLP an answer may then be another
    #: local optimum); default: every point solves like a single ``solve``, so a sweep's numbers are single solves'
    warm_start: bool = False

    @functools.cached_property
    def key(self) -> str:
        """A hash of the configuration and of the problem file's content (resuming needs the same); read
        once per process, like :attr:`base_problem`."""
        text = Path(self.problem).read_text() if Path(self.problem).is_file() else self.problem
        data = {**asdict(self), "problem_text": text, "timeout_s": None}
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]

    @functools.cached_property
    def base_problem(self) -> Problem:
        """The problem file, loaded once."""
        return load_problem(self.problem)

    def problem_at(self, point: dict[str, float]) -> Problem:
        """The problem with the fixed values and the point's values applied (validated)."""
        base = self.base_problem
        values = dict(self.fixed)
        values.update(point)
        if PAYLOAD in values:
            payload = values.pop(PAYLOAD)
            curb = values.get("curb_mass_kg", base.vehicle(self.vehicle).curb_mass_kg)
            values["mass_kg"] = curb + payload
        return base.with_values(values)


@dataclass
class PointResult:
    """One point's outcome (SI units); ``status`` optimal (solved) | simulated (mode replay) | infeasible |
    failed | timeout | invalid. An interrupt is never a status: it raises :class:`KeyboardInterrupt`."""

    key: str
    inputs: dict[str, float]
    status: str
    message: str = ""
    metrics: dict[str, float | None] = field(default_factory=dict)
    worker: str = ""
    #: where the point left an empirical model's range (:mod:`hepsopt.physics.validity`)
    validity: list[dict[str, Any]] = field(default_factory=list)
    #: the point's linear solvers and every retry (:func:`hepsopt.ocp.linear_solver.record`)
    solver: dict[str, Any] = field(default_factory=dict)


class _WorkerState:
    """Per process: one solver per sweep configuration and the points it has solved."""

    def __init__(self) -> None:
        self.lock = threading.Lock()  # IPOPT is not thread-safe: one solve at a time in a process
        self.solvers: dict[str, Any] = {}
        self.solved: dict[str, list[tuple[np.ndarray, str, Any]]] = {}


_STATE = _WorkerState()
#: how many solved points a worker keeps for warm starts
WARM_CACHE = 64


def run_point(config: SweepConfig, point: dict[str, float], coords: list[float]) -> PointResult:
    """Solve (mode optimal) or replay (mode replay) one point; never raises for a known failure.

    ``coords``: the point's normalised coordinates, to find the nearest solved point for a warm start.
    Ctrl-C raises :class:`KeyboardInterrupt` (whatever IPOPT made of it), so an interrupted point is
    never recorded.
    """
    with _STATE.lock, interrupt.guard():
        return _run_point(config, point, np.asarray(coords, float))


def _run_point(config: SweepConfig, point: dict[str, float], z: np.ndarray) -> PointResult:
    from ..egress import EgressSolver, parameter_vector
    from ..ocp import compiled

    key = point_key(point)
    worker = f"{os.uname().nodename}:{os.getpid()}"
    t0 = time.perf_counter()
    entries: list[dict[str, Any]] = []
    solver_record: dict[str, Any] = {}
    try:
        problem = config.problem_at(point)
        vehicle = problem.vehicle(config.vehicle)
        cfg = f"{config.key}:{config.timeout_s}"  # the time limit is built into the IPOPT instances
        solver = _STATE.solvers.get(cfg)
        if solver is None:
            solver = EgressSolver(problem, problem.options(config.model), time_limit_s=config.timeout_s)
            _STATE.solvers[cfg] = solver
        if config.mode == "replay":
            solver.check_geometry(vehicle, problem)
            metrics = replay_metrics(solver, parameter_vector(vehicle, problem), entries)
        else:
            cache = _STATE.solved.setdefault(cfg, []) if config.warm_start else None
            _, neighbour, start = min(cache, key=lambda c: float(np.linalg.norm(c[0] - z))) if cache else (
                None, None, None)
            # the kept NLPs take this point's own scales (NLP parameters): the point solves as a single
            # solve does, whatever this worker solved before; with --warm-start each of its NLPs starts from
            # the nearest solved point's NLP on the same mesh (EgressSolver.solve's ``follow``)
            res = solver.solve(vehicle, problem, warm=False, follow=start)
            compiled.flush()  # a worker may never exit through atexit: its new kernels go to the compiler now
            if cache is not None:
                cache.append((z, key, res))
                del cache[:-WARM_CACHE]
                book = res.extras.get("start_book")
                solver_record = {**res.solver, "start": {
                    "neighbour": neighbour, "nlps_from_neighbour": book.followed if book else 0,
                    "nlps": book.solved if book else 0}}
            else:
                solver_record = res.solver
            metrics = solve_metrics(res)
            entries = res.validity
        status, message = ("simulated" if config.mode == "replay" else "optimal"), ""
        solve_s = float(metrics.get("solve_s") or 0.0)
        if config.timeout_s is not None and solve_s > config.timeout_s:
            status, message = "timeout", f"the solver took {solve_s:.1f} s > --timeout-s {config.timeout_s:g}"
    except InfeasibleError as exc:
        status, message, metrics = "infeasible", str(exc), {}
    except SolverError as exc:
        timed_out = "WallTime" in str(exc)
        status, message, metrics = ("timeout" if timed_out else "failed"), str(exc), {}
    except InputError as exc:
        status, message, metrics = "invalid", str(exc), {}
    except Exception as exc:  # noqa: BLE001  (a sweep records an unexpected failure and goes on)
        status, message, metrics = "failed", f"{type(exc).__name__}: {exc}", {}
    metrics.setdefault("total_s", time.perf_counter() - t0)
    return PointResult(key, dict(point), status, message, metrics, worker, entries if status != "invalid" else [],
                       solver_record)


def solve_metrics(res: Any) -> dict[str, float | None]:
    """The recorded numbers of a solve (SI)."""
    s = peak_metrics(res.outputs)
    return {"objective": res.objective, "final_time_s": res.final_time_s,
            "final_speed_m_s": float(res.outputs[-1]["v"][-1]), "energy_J": res.energy_J,
            "peak_power_W": s["peak_shaft_power_W"], "peak_traction_use": s["peak_traction_use"],
            "min_normal_load_N": s["min_axle_load_N"],
            "verification_error": res.verification.get("max_rel_error"),
            "collocation_error": res.collocation_error, "iterations": res.iterations,
            "build_s": res.timing.get("build_s"), "solve_s": res.timing.get("solve_s"),
            "total_s": res.timing.get("total_s")}


def replay_metrics(solver: Any, p: np.ndarray, validity: list[dict[str, Any]] | None = None
                   ) -> dict[str, float | None]:
    """The recorded numbers of the full-envelope law (the paper's policy) simulated forward; the run's
    validity entries are appended to ``validity``."""
    t0 = time.perf_counter()
    run = solver.envelope(p)
    if run.stalled:
        raise InfeasibleError(f"infeasible: {run.diagnosis}")
    if validity is not None:
        validity.extend(run.validity())
    outputs = []
    for phase, traj in zip(solver.phases, run.trajectories, strict=True):
        x = np.vstack([traj.states[n] for n in phase.states])
        u = np.asarray(phase.policy(x, p))
        outputs.append(dict(zip(phase.output_names, np.asarray(phase.outputs(x, u, p)), strict=True)))
    peaks = peak_metrics(outputs)
    last = run.trajectories[-1]
    return {"objective": run.final_time_s, "final_time_s": run.final_time_s, "final_speed_m_s": float(last.v[-1]),
            "energy_J": float(last.states["E_batt"][-1]), "peak_power_W": peaks["peak_shaft_power_W"],
            "peak_traction_use": peaks["peak_traction_use"], "min_normal_load_N": peaks["min_axle_load_N"],
            "verification_error": None, "collocation_error": None, "iterations": 0, "build_s": 0.0,
            "solve_s": time.perf_counter() - t0, "total_s": time.perf_counter() - t0}
