"""Design of experiments: a problem solved (or replayed) at many vehicle and problem parameter values.

A sweep is a :class:`SweepConfig` (problem, model, vehicle, fixed values, mode) and a list of points
from a design (:func:`grid_design`, :func:`sample_design`) over :class:`Factor` s, any numeric
vehicle or problem parameter by its TOML name (units in the names), plus ``payload_kg`` (the mass
above the curb mass). Points are ordered so that neighbours follow each other
(:func:`order_points`); every worker process builds the parametric NLPs once (one per mesh shape
its refinements meet) and re-solves them at each point it is given, from the full-envelope law like a
single solve, or (``warm_start``) from the nearest point it has already solved. The same task
function (:func:`run_point`, parameters in, numbers out: never a CasADi object) runs in this process,
in a pool of processes or on a Dask cluster. Every finished point goes at once into a SQLite store
(:class:`Store`) in the output folder; re-running the sweep skips the points already there.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import multiprocessing as mp
import os
import sqlite3
import sys
import threading
import time
import types
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import interrupt, mission
from .errors import HepsoptError, InfeasibleError, InputError, SolverError
from .outdir import prepare_output_dir
from .problems import PROBLEM_FIELDS, Problem, check_problem_value, load_problem
from .solution_report import peak_metrics
from .vehicle import FIELDS, check_value

#: a factor that is not a field: the payload, mass = curb mass + payload
PAYLOAD = "payload_kg"
MODES = ("optimal", "replay")
#: a point's status when it has a result: solved (mode optimal) or simulated (mode replay)
SUCCESS = ("optimal", "simulated")
#: statuses ``--retry-failed`` runs again
RETRYABLE = ("failed", "timeout")
DESIGNS = ("grid", "lhs", "sobol")
#: the numbers recorded for every point (SI units)
METRICS = ("objective", "final_time_s", "final_speed_m_s", "energy_J", "peak_power_W", "peak_traction_use",
           "min_normal_load_N", "verification_error", "collocation_error", "iterations", "build_s", "solve_s",
           "total_s")


# --- factors and designs ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Factor:
    """A swept parameter: grid values, or the range [low, high] of a sampling design."""

    name: str
    values: tuple[float, ...]
    low: float
    high: float


def _check_factor_value(name: str, value: float, where: str) -> float:
    if name in PROBLEM_FIELDS:
        return check_problem_value(name, value, where)
    if name == PAYLOAD:
        if not math.isfinite(value) or not 0.0 <= value <= 4950.0:
            raise InputError(f"{where}: {PAYLOAD} = {value:g} is out of range: allowed 0 to 4950 kg")
        return value
    return check_value(name, value, where)


def parse_vary(text: str, design: str = "grid") -> Factor:
    """``NAME=START:STOP:COUNT`` (both ends included), ``NAME=A,B,C`` or, for a sampling design,
    ``NAME=LOW:HIGH``; every value checked against the parameter's allowed range."""
    where = f"--vary {text}"
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise InputError(f"{where}: expected NAME=START:STOP:COUNT or NAME=A,B,C")
    if name not in FIELDS and name not in PROBLEM_FIELDS and name != PAYLOAD:
        raise InputError(f"{where}: unknown parameter '{name}' (allowed: a vehicle field, see `hepsopt list`, "
                         f"{PAYLOAD}, or {', '.join(PROBLEM_FIELDS)})")
    try:
        if ":" in spec:
            parts = [p.strip() for p in spec.split(":")]
            if design == "grid":
                if len(parts) != 3:
                    raise InputError(f"{where}: a grid range is START:STOP:COUNT")
                start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
                if count < 1:
                    raise InputError(f"{where}: empty range (COUNT = {count}, allowed >= 1)")
                if count > 1 and start == stop:
                    raise InputError(f"{where}: empty range (START = STOP with COUNT = {count})")
                if count == 1 and start != stop:
                    raise InputError(f"{where}: COUNT = 1 takes START = STOP (or give one value: {name}={start:g})")
                # 12 digits: 0.2 + 2 * 0.2 is 0.6, not 0.6000000000000001, in the store and the reports
                values = tuple(float(f"{v:.12g}") for v in np.linspace(start, stop, count))
            else:
                if len(parts) != 2:
                    raise InputError(f"{where}: a {design} design takes a range LOW:HIGH")
                low, high = float(parts[0]), float(parts[1])
                if not low < high:
                    raise InputError(f"{where}: empty range (LOW = {low:g} must be below HIGH = {high:g})")
                values = (low, high)
        else:
            if design != "grid":
                raise InputError(f"{where}: a {design} design takes a range LOW:HIGH")
            values = tuple(float(v) for v in spec.split(",") if v.strip())
            if not values:
                raise InputError(f"{where}: empty list")
    except ValueError:
        raise InputError(f"{where}: '{spec}' is not START:STOP:COUNT or a list of numbers") from None
    checked = tuple(dict.fromkeys(_check_factor_value(name, v, f"--vary {name}") for v in values))
    return Factor(name, checked if design == "grid" else (), min(checked), max(checked))


def grid_design(factors: list[Factor]) -> list[dict[str, float]]:
    """Every combination of the factors' values, in serpentine order (each point a neighbour of the last:
    the inner factors run forth and back)."""
    def serpentine(k: int) -> list[tuple[float, ...]]:
        if k == len(factors):
            return [()]
        inner = serpentine(k + 1)
        out = []
        for i, v in enumerate(factors[k].values):
            out += [(v, *rest) for rest in (inner if i % 2 == 0 else inner[::-1])]
        return out
    return [dict(zip([f.name for f in factors], combo, strict=True)) for combo in serpentine(0)]


def sample_design(factors: list[Factor], design: str, samples: int, seed: int) -> list[dict[str, float]]:
    """A Latin hypercube or scrambled Sobol design (scipy.stats.qmc) of ``samples`` points, ordered by
    :func:`order_points`."""
    from scipy.stats import qmc

    d = len(factors)
    engine = qmc.LatinHypercube(d=d, seed=seed) if design == "lhs" else qmc.Sobol(d=d, scramble=True, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol's balance warning for a count that is not a power of 2
        unit = engine.random(samples)
    low = np.array([f.low for f in factors])
    high = np.array([f.high for f in factors])
    pts = qmc.scale(unit, low, high)
    points = [dict(zip([f.name for f in factors], map(float, row), strict=True)) for row in pts]
    return order_points(points, factors)


def normalised(point: dict[str, float], factors: list[Factor]) -> np.ndarray:
    """The point's coordinates scaled to [0, 1] by each factor's range."""
    return np.array([(point[f.name] - f.low) / (f.high - f.low) if f.high > f.low else 0.0 for f in factors])


def order_points(points: list[dict[str, float]], factors: list[Factor]) -> list[dict[str, float]]:
    """Greedy nearest-neighbour chain from the point nearest the lower corner (normalised coordinates)."""
    if len(points) < 3:
        return list(points)
    z = np.array([normalised(p, factors) for p in points])
    left = set(range(len(points)))
    i = int(np.argmin(np.linalg.norm(z, axis=1)))
    order = [i]
    left.remove(i)
    while left:
        rest = np.array(sorted(left))
        i = int(rest[np.argmin(np.linalg.norm(z[rest] - z[i], axis=1))])
        order.append(i)
        left.remove(i)
    return [points[k] for k in order]


def point_key(point: dict[str, float]) -> str:
    """The identity of a point in the store: its values by name, to 12 significant digits."""
    return json.dumps({k: float(f"{v:.12g}") for k, v in sorted(point.items())}, sort_keys=True)


# --- the sweep configuration and one point --------------------------------------------------------------
@dataclass(frozen=True)
class SweepConfig:
    """What every point shares: the problem (file path), model, vehicle file, fixed values and mode."""

    problem: str
    model: str | None = None
    vehicle: str | None = None
    fixed: tuple[tuple[str, float], ...] = ()
    mode: str = "optimal"
    timeout_s: float | None = None
    #: start each solve from the nearest point this worker has solved (faster, but on this non-convex NLP
    #: the answer may then depend on the order of the points); default: every point starts like a single
    #: ``solve``, from the full-envelope law, so a sweep's numbers are a single solve's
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


class _WorkerState:
    """Per process: one solver per sweep configuration and the points it has solved."""

    def __init__(self) -> None:
        self.lock = threading.Lock()  # IPOPT is not thread-safe: one solve at a time in a process
        self.solvers: dict[str, Any] = {}
        self.solved: dict[str, list[tuple[np.ndarray, Any]]] = {}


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
    from .egress import EgressSolver, parameter_vector

    key = point_key(point)
    worker = f"{os.uname().nodename}:{os.getpid()}"
    t0 = time.perf_counter()
    entries: list[dict[str, Any]] = []
    try:
        problem = config.problem_at(point)
        vehicle = problem.vehicle(config.vehicle)
        cfg = config.key
        solver = _STATE.solvers.get(cfg)
        if solver is None:
            solver = EgressSolver(problem, problem.options(config.model), time_limit_s=config.timeout_s)
            _STATE.solvers[cfg] = solver
        if config.mode == "replay":
            solver.check_geometry(vehicle, problem)
            metrics = replay_metrics(solver, parameter_vector(vehicle, problem), entries)
        else:
            cache = _STATE.solved.setdefault(cfg, []) if config.warm_start else None
            start = min(cache, key=lambda c: float(np.linalg.norm(c[0] - z)))[1] if cache else None
            try:
                res = solver.solve(vehicle, problem, warm=False, start=start)
            except SolverError:
                # the worker's NLPs are scaled from its first point; where IPOPT fails on them, solve this point
                # as a single solve does, on NLPs scaled from its own envelope law
                fresh = EgressSolver(problem, problem.options(config.model), time_limit_s=config.timeout_s)
                res = fresh.solve(vehicle, problem)
            if cache is not None:
                cache.append((z, res))
                del cache[:-WARM_CACHE]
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
    return PointResult(key, dict(point), status, message, metrics, worker, entries if status != "invalid" else [])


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
        x = np.vstack([traj.states[n] for n in mission.STATES])
        u = np.asarray(phase.policy(x, p))
        outputs.append(dict(zip(phase.output_names, np.asarray(phase.outputs(x, u, p)), strict=True)))
    peaks = peak_metrics(outputs)
    last = run.trajectories[-1]
    return {"objective": run.final_time_s, "final_time_s": run.final_time_s, "final_speed_m_s": float(last.v[-1]),
            "energy_J": float(last.states["E_batt"][-1]), "peak_power_W": peaks["peak_shaft_power_W"],
            "peak_traction_use": peaks["peak_traction_use"], "min_normal_load_N": peaks["min_axle_load_N"],
            "verification_error": None, "collocation_error": None, "iterations": 0, "build_s": 0.0,
            "solve_s": time.perf_counter() - t0, "total_s": time.perf_counter() - t0}


# --- the store --------------------------------------------------------------------------------------------
class Store:
    """SQLite in the output folder (``doe.sqlite``): the sweep's configuration and one row per point,
    written and committed as soon as the point is finished."""

    def __init__(self, path: str | Path, readonly: bool = False):
        """Open (or create) the store; ``readonly``: open an existing one for reading only (a sweep in a
        folder the user cannot write to can still be reported). An unusable file is an
        :class:`InputError`."""
        self.path = Path(path)
        try:
            if readonly:
                # a finished sweep in a read-only folder: SQLite cannot make its WAL index there, so read the
                # file as immutable (nothing writes to it)
                flags = "mode=ro" + ("" if os.access(self.path.parent, os.W_OK) else "&immutable=1")
                self.db = sqlite3.connect(f"{self.path.resolve().as_uri()}?{flags}", uri=True)
                self.db.execute("SELECT count(*) FROM points")
                return
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path)
            self._create()
        except (sqlite3.Error, OSError) as exc:
            raise InputError(f"{self.path}: cannot {'read' if readonly else 'write'} the sweep database ({exc})"
                             ) from None

    def _create(self) -> None:
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
        cols = ", ".join(f"{m} REAL" for m in METRICS)
        self.db.execute(f"CREATE TABLE IF NOT EXISTS points (key TEXT PRIMARY KEY, seq INTEGER, inputs TEXT, "
                        f"status TEXT, message TEXT, {cols}, worker TEXT, finished_at REAL)")
        if "validity" not in {r[1] for r in self.db.execute("PRAGMA table_info(points)")}:
            self.db.execute("ALTER TABLE points ADD COLUMN validity TEXT")
        self.db.execute("CREATE TABLE IF NOT EXISTS boundary (key TEXT PRIMARY KEY, slipway_angle_deg REAL, "
                        "group_value REAL, friction_min REAL, status TEXT, evaluations INTEGER)")
        self.db.commit()

    def meta(self) -> dict[str, Any]:
        """The stored configuration (empty for a new store)."""
        return {k: json.loads(v) for k, v in self.db.execute("SELECT key, value FROM meta")}

    def set_meta(self, values: dict[str, Any]) -> None:
        """Record configuration values."""
        self.db.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)",
                            [(k, json.dumps(v, default=str)) for k, v in values.items()])
        self.db.commit()

    def done_keys(self, again: tuple[str, ...] = ()) -> set[str]:
        """Keys of the points already recorded, less those whose status is in ``again``."""
        return {r[0] for r in self.db.execute("SELECT key, status FROM points") if r[1] not in again}

    def add(self, result: PointResult, seq: int) -> None:
        """Record one point (and commit)."""
        values = [result.metrics.get(m) for m in METRICS]
        names = ("key", "seq", "inputs", "status", "message", *METRICS, "worker", "finished_at", "validity")
        self.db.execute(f"INSERT OR REPLACE INTO points ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})",
                        [result.key, seq, json.dumps(result.inputs), result.status, result.message,
                         *[None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)
                           for v in values], result.worker, time.time(), json.dumps(result.validity)])
        self.db.commit()

    def rows(self) -> list[dict[str, Any]]:
        """Every point as a dict: inputs by name, status, message, metrics, worker."""
        cur = self.db.execute("SELECT * FROM points ORDER BY seq")
        names = [d[0] for d in cur.description]
        out = []
        for row in cur:
            r = dict(zip(names, row, strict=True))
            r.update(json.loads(r.pop("inputs")))
            r["validity"] = json.loads(r["validity"]) if r.get("validity") else []
            out.append(r)
        return out

    def add_boundary(self, row: dict[str, Any]) -> None:
        """Record one bisection of the feasibility boundary (and commit)."""
        self.db.execute("INSERT OR REPLACE INTO boundary VALUES (?, ?, ?, ?, ?, ?)",
                        (boundary_key(row["slipway_angle_deg"], row["group_value"]), row["slipway_angle_deg"],
                         row["group_value"], row["friction_min"], row["status"], row["evaluations"]))
        self.db.commit()

    def boundary(self) -> list[dict[str, Any]]:
        """The feasibility boundary rows (each with its ``key``)."""
        cur = self.db.execute("SELECT key, slipway_angle_deg, group_value, friction_min, status, evaluations "
                              "FROM boundary ORDER BY group_value, slipway_angle_deg")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur]

    def close(self) -> None:
        """Close the database."""
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --- executors ----------------------------------------------------------------------------------------------
Task = tuple[SweepConfig, dict[str, float], list[float]]


def require_dask() -> None:
    """Raise an :class:`InputError` when dask.distributed is not installed."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise InputError("--scheduler/--dask-local need dask.distributed: pip install 'hepsopt[dask]'") from None


class _WorkerProcess(mp.context.SpawnProcess):
    """A spawned worker that does not re-run the parent's ``__main__``: the tasks are functions of this
    module, so a script calling :func:`run_sweep` needs no ``if __name__ == "__main__"`` guard, and its
    top level is not executed again in every worker."""

    @staticmethod
    def _Popen(process_obj: Any) -> Any:  # noqa: N802 (multiprocessing's name)
        main = sys.modules["__main__"]
        sys.modules["__main__"] = types.ModuleType("__main__")
        try:
            return mp.context.SpawnProcess._Popen(process_obj)
        finally:
            sys.modules["__main__"] = main


class _WorkerContext(mp.context.SpawnContext):
    Process = _WorkerProcess


def execute(fn: Callable[..., Any], tasks: list[tuple], workers: int = 1, scheduler: str | None = None,
            dask_local: int | None = None) -> Iterator[Any]:
    """``fn(*task)`` for every task, results in the order they finish: in this process, in a pool of
    ``workers`` processes or on a Dask cluster. Closing the iterator (or Ctrl-C while it runs) stops the
    workers; unfinished tasks are dropped, never reported."""
    if scheduler or dask_local:
        return _dask(fn, tasks, scheduler, dask_local)
    if workers > 1 and len(tasks) > 1:
        return _process_pool(fn, tasks, workers)
    return (fn(*task) for task in tasks)


def _process_pool(fn: Callable[..., Any], tasks: list[tuple], workers: int) -> Iterator[Any]:
    # the workers ignore SIGINT: the parent alone decides, and terminates them with their half-done tasks
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=_WorkerContext(),
                               initializer=interrupt.ignore_in_worker)
    pending: set[Future] = set()
    it = iter(tasks)
    try:
        for task in itertools.islice(it, 2 * workers):
            pending.add(pool.submit(fn, *task))
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(fn, *nxt))
    finally:
        processes = list(getattr(pool, "_processes", {}).values()) if pending else []
        for fut in pending:
            fut.cancel()
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:  # stopped, not waited for: their tasks are abandoned
            proc.terminate()
        for proc in processes:
            proc.join(5)


def _dask(fn: Callable[..., Any], tasks: list[tuple], scheduler: str | None, local_workers: int | None
          ) -> Iterator[Any]:
    require_dask()
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        cluster = LocalCluster(n_workers=int(local_workers or 1), threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=":0")
        client = Client(cluster)
    futures = []
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or int(local_workers or 1))
        it = iter(tasks)
        futures = [client.submit(fn, *t, pure=False) for t in itertools.islice(it, 2 * n_workers)]
        queue = as_completed(futures)
        for fut in queue:
            yield fut.result()
            nxt = next(it, None)
            if nxt is not None:
                futures.append(client.submit(fn, *nxt, pure=False))
                queue.add(futures[-1])
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()


# --- the sweep ----------------------------------------------------------------------------------------------
@dataclass
class SweepSpec:
    """A sweep as the command line states it."""

    config: SweepConfig
    factors: list[Factor]
    design: str = "grid"
    samples: int = 0
    seed: int = 0

    def points(self) -> list[dict[str, float]]:
        """The design's points, neighbours in sequence."""
        if self.design == "grid":
            return grid_design(self.factors)
        return sample_design(self.factors, self.design, self.samples, self.seed)

    def design_meta(self) -> dict[str, Any]:
        """What identifies the design in the store: a folder holds one design only."""
        return {"factors": [f.name for f in self.factors], "design": self.design,
                "samples": self.samples if self.design != "grid" else 0,
                "seed": self.seed if self.design != "grid" else 0,
                "ranges": {f.name: [f.low, f.high] for f in self.factors},
                "values": {f.name: list(f.values) for f in self.factors} if self.design == "grid" else {}}

    def validate(self) -> None:
        """Check every point's values before any work starts (one-line errors)."""
        if not self.factors:
            raise InputError("doe: give at least one --vary NAME=START:STOP:COUNT")
        names = [f.name for f in self.factors]
        if len(set(names)) != len(names):
            raise InputError(f"--vary: a parameter is given twice ({', '.join(names)})")
        if PAYLOAD in names and "mass_kg" in names:
            raise InputError(f"--vary: {PAYLOAD} and mass_kg both set the mass; vary one of them")
        fixed = dict(self.config.fixed)
        for name in names:
            if name in fixed:
                raise InputError(f"--set {name}: the parameter is also swept (--vary {name}); give it once")
        if PAYLOAD in names and "mass_kg" in fixed:
            raise InputError(f"--set mass_kg: the mass is curb_mass_kg + the swept {PAYLOAD}; set curb_mass_kg "
                             "instead, or vary mass_kg")
        if self.config.mode not in MODES:
            raise InputError(f"--mode {self.config.mode}: allowed {', '.join(MODES)}")
        if self.design not in DESIGNS:
            raise InputError(f"--design {self.design}: allowed {', '.join(DESIGNS)}")
        if self.design != "grid" and not 1 <= self.samples <= 1_000_000:
            raise InputError(f"--samples {self.samples}: allowed 1 to 1000000 for a {self.design} design")
        load_problem(self.config.problem)
        corners = [{f.name: v for f, v in zip(self.factors, combo, strict=True)}
                   for combo in itertools.product(*[(f.low, f.high) for f in self.factors])]
        for c in corners:
            self.config.problem_at(c).vehicle(self.config.vehicle)


@dataclass
class SweepReport:
    """What a sweep did."""

    total: int
    skipped: int
    done: int
    counts: dict[str, int]
    elapsed_s: float
    interrupted: bool = False


class Progress:
    """A progress line on stderr: tasks done, those without a result, rate and time left."""

    def __init__(self, total: int, already: int, stream: Any = None, noun: str = "points",
                 bad: str = "not solved"):
        self.total, self.already = total, already
        self.noun, self.bad = noun, bad
        self.done, self.failed = 0, 0
        self.t0 = time.perf_counter()
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0

    def update(self, ok: bool) -> None:
        """Count one finished task and redraw (at most 5 times a second, or every 10 % off a terminal)."""
        self.done += 1
        self.failed += not ok
        now = time.perf_counter()
        todo = self.total - self.already
        step = max(1, todo // 10)
        if self.done == todo or (self.tty and now - self._last > 0.2) or (not self.tty and self.done % step == 0):
            self._last = now
            rate = self.done / max(now - self.t0, 1e-9)
            left = (todo - self.done) / rate if rate > 0 else float("inf")
            width = 30
            filled = int(width * (self.already + self.done) / max(self.total, 1))
            line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.already + self.done}/{self.total} {self.noun}, "
                    f"{self.failed} {self.bad}, {rate:.2f}/s, {left:.0f} s left")
            try:
                self.stream.write(("\r" + line) if self.tty else line + "\n")
                if self.tty and self.done == todo:
                    self.stream.write("\n")
                self.stream.flush()
            except (BrokenPipeError, ValueError):  # a closed terminal or pipe: the run goes on without a bar
                self.tty, self.stream = False, open(os.devnull, "w")  # noqa: SIM115


def run_sweep(spec: SweepSpec, out: str | Path, workers: int = 1, scheduler: str | None = None,
              dask_local: int | None = None, progress: bool = True,
              on_result: Callable[[PointResult], None] | None = None, retry_failed: bool = False) -> SweepReport:
    """Run (or resume) a sweep into ``out/doe.sqlite``. Points already in the store are skipped (with
    ``retry_failed``, those that failed or timed out are run again); each finished point is committed
    at once. Ctrl-C stops the sweep (``interrupted`` in the report) with every finished point kept and
    nothing recorded for the points it cut short."""
    spec.validate()
    if scheduler or dask_local:
        require_dask()
    out = prepare_output_dir(out)
    store = Store(out / "doe.sqlite")
    try:
        meta = store.meta()
        cfg_key = spec.config.key
        design = spec.design_meta()
        if meta and (meta.get("config_key") != cfg_key or meta.get("factors") != design["factors"]):
            raise InputError(f"{out}: holds a sweep of another problem, model, mode or factors "
                             f"({meta.get('problem')}, {meta.get('mode')}, {', '.join(meta.get('factors', []))}); "
                             "use another --out")
        if meta and "values" in meta and any(meta.get(k) != v for k, v in design.items()):
            raise InputError(f"{out}: holds another design of these factors ({_design_text(meta)}); this command "
                             f"asks for {_design_text(design)}: use another --out, or the first command to resume")
        store.set_meta({"config_key": cfg_key, "problem": spec.config.problem, "model": spec.config.model,
                        "vehicle": spec.config.vehicle, "fixed": dict(spec.config.fixed), "mode": spec.config.mode,
                        "warm_start": spec.config.warm_start, **design})
        points = spec.points()
        done = store.done_keys(RETRYABLE if retry_failed else ())
        seq = {point_key(p): i for i, p in enumerate(points)}
        todo = [p for p in points if point_key(p) not in done]
        tasks: list[Task] = [(spec.config, p, normalised(p, spec.factors).tolist()) for p in todo]
        bar = Progress(len(points), len(points) - len(todo)) if progress else None
        counts: dict[str, int] = {}
        t0 = time.perf_counter()
        interrupted = False
        n = 0
        results = execute(run_point, tasks, workers, scheduler, dask_local)
        try:
            for res in results:
                store.add(res, seq[res.key])
                n += 1
                counts[res.status] = counts.get(res.status, 0) + 1
                if bar:
                    bar.update(res.status in SUCCESS)
                if on_result:
                    on_result(res)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            close = getattr(results, "close", None)
            if close:
                close()
        return SweepReport(len(points), len(points) - len(todo), n, counts, time.perf_counter() - t0, interrupted)
    finally:
        store.close()


def _design_text(meta: dict[str, Any]) -> str:
    if meta.get("design") == "grid":
        return "grid " + ", ".join(f"{n}={','.join(f'{v:g}' for v in vals)}" for n, vals in meta["values"].items())
    return (f"{meta.get('design')} of {meta.get('samples')} samples, seed {meta.get('seed')}, "
            + ", ".join(f"{n} {lo:g}:{hi:g}" for n, (lo, hi) in meta["ranges"].items()))


# --- the feasibility boundary ------------------------------------------------------------------------------
#: a sampled design's boundary is bisected on this many angles (and group values) across the swept ranges
BOUNDARY_ANGLES = 5
BOUNDARY_GROUPS = 3


def boundary_key(angle: float, group_value: float | None) -> str:
    """The identity of one bisection in the store."""
    return json.dumps([float(f"{angle:.12g}"), None if group_value is None else float(f"{group_value:.12g}")])


def feasible_at(config: SweepConfig, point: dict[str, float]) -> bool:
    """Whether the problem has a solution at ``point`` (in this process, on the worker's built NLPs)."""
    coords = [point["slipway_angle_deg"] / 45.0, point["friction"] / 1.5]
    res = run_point(config, point, coords)
    if res.status == "invalid":
        raise InputError(res.message)
    if res.status in ("failed", "timeout"):
        raise SolverError(f"the solve at {point_key(point)} {res.status}: {res.message}")
    return res.status in SUCCESS


def least_friction(config: SweepConfig, angle: float, group: tuple[str, float] | None, ok: list[float],
                   bad: list[float], sweep_range: tuple[float, float], tol: float = 0.005) -> dict[str, Any]:
    """The least tyre-ground friction that lets the vehicle climb at ``angle`` (and ``group``), by bisection:
    one task of a sweep's boundary (in a worker process, on its built NLPs). Never raises for a known failure
    (the row says why it has no value); Ctrl-C raises :class:`KeyboardInterrupt`.

    ``ok``/``bad``: frictions already solved / proven infeasible there; the bracket is the least solved one
    and the greatest infeasible one below it; without them it is the swept range ``sweep_range``, widened to
    the friction's allowed range (0.05 to 1.5) where the answer lies outside. ``tol``: the bracket's final width.
    """
    row = {"slipway_angle_deg": angle, "group_value": group[1] if group else None, "friction_min": None,
           "status": "", "evaluations": 0}
    try:
        out = _bisect(config, angle, group, sorted(ok), sorted(bad), sweep_range, tol, row)
    except HepsoptError as exc:
        return {**row, "status": f"not found: {exc}"}
    above = [b for b in bad if out["friction_min"] is not None and b > out["friction_min"]]
    if above:  # the bisection assumes that more friction never hurts: say where the sweep shows otherwise
        out["status"] += (f"; infeasible again at mu = {', '.join(f'{b:g}' for b in sorted(above))} "
                          "(feasibility is not monotone in friction here)")
    return out


def _bisect(config: SweepConfig, angle: float, group: tuple[str, float] | None, ok: list[float], bad: list[float],
            sweep_range: tuple[float, float], tol: float, row: dict[str, Any]) -> dict[str, Any]:
    spec = FIELDS["friction"]
    base = {"slipway_angle_deg": angle}
    if group is not None:
        base[group[0]] = group[1]

    def feasible(mu: float) -> bool:
        row["evaluations"] += 1
        return feasible_at(config, {**base, "friction": mu})

    hi = ok[0] if ok else None
    lo = max((b for b in bad if hi is None or b < hi), default=None)
    if hi is None:
        for mu in dict.fromkeys((sweep_range[1], spec.high)):
            if lo is not None and mu <= lo:
                continue
            if feasible(mu):
                hi = mu
                break
            lo = mu
        if hi is None:
            return {**row, "status": f"infeasible at every friction up to {spec.high:g}"}
    if lo is None:
        for mu in dict.fromkeys((sweep_range[0], spec.low)):
            if mu >= hi:
                continue
            if not feasible(mu):
                lo = mu
                break
            hi = mu
        if lo is None:
            return {**row, "friction_min": hi, "status": f"feasible down to the lowest allowed friction {spec.low:g}"}
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return {**row, "friction_min": hi, "status": f"bisection to {tol:g}"}


def boundary_plan(spec: SweepSpec, rows: list[dict[str, Any]]) -> list[tuple[float, tuple[str, float] | None]]:
    """The (angle, group) pairs the boundary is bisected at: a grid's own angles (and values of its third
    factor); for a sampled design a small grid over the swept ranges (:data:`BOUNDARY_ANGLES` angles,
    :data:`BOUNDARY_GROUPS` bin centres of the third factor), not one bisection per sample. Empty when
    the sweep does not vary both the angle and the friction, or varies more than three factors."""
    by_name = {f.name: f for f in spec.factors}
    if "slipway_angle_deg" not in by_name or "friction" not in by_name or len(by_name) > 3:
        return []
    other = next((f for n, f in by_name.items() if n not in ("slipway_angle_deg", "friction")), None)
    angle = by_name["slipway_angle_deg"]
    if spec.design == "grid":
        angles = sorted(angle.values)
        groups = sorted(other.values) if other else []
    else:
        angles = [float(f"{a:.6g}") for a in np.linspace(angle.low, angle.high, BOUNDARY_ANGLES)]
        width = (other.high - other.low) / BOUNDARY_GROUPS if other else 0.0
        groups = [float(f"{other.low + (i + 0.5) * width:.6g}") for i in range(BOUNDARY_GROUPS)] if other else []
    pairs: list[tuple[float, tuple[str, float] | None]] = []
    for g in (groups or [None]):
        pairs += [(a, (other.name, g) if other is not None and g is not None else None) for a in angles]
    return pairs


def compute_boundary(spec: SweepSpec, out: str | Path, workers: int = 1, scheduler: str | None = None,
                     dask_local: int | None = None, progress: bool = True) -> tuple[list[dict[str, Any]], bool]:
    """The feasibility boundary of a finished sweep (least friction per angle and value of a third factor),
    its bisections run in parallel like the points and each stored as it finishes; bisections already in
    the store are reused. Returns (the boundary rows of :func:`boundary_plan`, interrupted)."""
    store = Store(Path(out) / "doe.sqlite")
    try:
        rows = store.rows()
        plan = boundary_plan(spec, rows)
        if not plan:
            return [], False
        friction = next(f for f in spec.factors if f.name == "friction")
        stored = {b["key"]: b for b in store.boundary()}
        tasks = []
        for angle, group in plan:
            if boundary_key(angle, group[1] if group else None) in stored:
                continue
            here = [r for r in rows if math.isclose(r["slipway_angle_deg"], angle)
                    and (group is None or math.isclose(r[group[0]], group[1]))]
            ok = [r["friction"] for r in here if r["status"] in SUCCESS]
            bad = [r["friction"] for r in here if r["status"] == "infeasible"]
            tasks.append((spec.config, angle, group, ok, bad, (friction.low, friction.high)))
        bar = Progress(len(plan), len(plan) - len(tasks), noun="boundary bisections", bad="not found") \
            if progress and tasks else None
        interrupted = False
        results = execute(least_friction, tasks, workers, scheduler, dask_local)
        try:
            for row in results:
                store.add_boundary(row)
                if bar:
                    bar.update(row["friction_min"] is not None)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            results.close()
        stored = {b["key"]: b for b in store.boundary()}
        keys = [boundary_key(a, g[1] if g else None) for a, g in plan]
        return [stored[k] for k in keys if k in stored], interrupted
    finally:
        store.close()
