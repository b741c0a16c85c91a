"""Problems as TOML files: a phase sequence, boundary conditions, an objective, mesh and solver options.

A problem file (see ``problems/*.toml``)::

    name = "min_time_egress"
    vehicle = "paper"            # the packaged vehicle, or a TOML path (relative to this file)
    model = "consistent"         # consistent | paper | printed
    objective = "time"           # time | energy
    phases = ["water", "transition", "land"]
    [parameters]                 # PROBLEM_FIELDS, units in the names
    [vehicle_overrides]          # any vehicle field
    [mesh]                       # intervals (one per phase), degree, tolerance, max_passes, max_intervals,
                                 # corner_resolution (0: off; else split corners of the control to that fraction),
                                 # limit_tolerance (halve intervals whose polynomials pass a path bound between
                                 # the points by more than that, in the rows' scaled units; 0: off)
    [solver]                     # max_iter, tol, smoothing, regularization, homotopy_regularization (default
                                 # 1e-4 for the time objective, 0 for the energy: see EgressSolver.solve)

The egress runs along the slipway axis s (m, 0 at the toe, positive up the ramp): ``water`` from
``s = -start_distance_m`` to the toe, ``transition`` from the toe to where the hull leaves the water
(or to ``end_distance_m`` when it is the last phase, as in the paper), ``land`` up the ramp to
``end_distance_m``.
"""

from __future__ import annotations

import importlib.resources
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .errors import InputError
from .physics.options import CHOICES, FREE, model_options
from .vehicle import FIELDS, Vehicle, check_value, load_vehicle, read_toml


@dataclass(frozen=True)
class ProblemField:
    """A numeric problem parameter: unit, allowed range and meaning."""

    name: str
    unit: str
    low: float
    high: float
    doc: str


PROBLEM_FIELDS: dict[str, ProblemField] = {f.name: f for f in (
    ProblemField("slipway_angle_deg", "deg", 0.5, 45.0, "slipway (ramp) angle theta"),
    ProblemField("start_distance_m", "m", 0.0, 5000.0, "start of the water approach, offshore of the toe"),
    ProblemField("end_distance_m", "m", 0.01, 5000.0, "end of the egress, up the ramp from the toe"),
    ProblemField("start_speed_m_s", "m/s", 0.0, 10.0, "speed at the start"),
    ProblemField("max_time_s", "s", 0.1, 1.0e5, "arrival-time bound (energy objective)"),
    ProblemField("generator_output_kw", "kW", 0.0, 200.0,
                 "the engine-generator's constant electrical output on the bus during the egress (model option "
                 "egress_battery = rint; 0: off)"),
)}
MESH_DEFAULTS: dict[str, Any] = {"intervals": None, "degree": 3, "tolerance": 1e-6, "max_passes": 6,
                                 "max_intervals": 80, "corner_resolution": 0.0, "limit_tolerance": 1e-3}
SOLVER_DEFAULTS: dict[str, Any] = {"max_iter": 1000, "tol": 1e-9, "smoothing": 1e-3, "regularization": 1e-6,
                                   "homotopy_regularization": None}
#: ``homotopy_regularization`` by objective when a problem gives none: the time objective's passes at 1e-4 took 42 %
#: fewer IPOPT iterations over six points of min_time_egress and ended on better optima at three (docs/solve.md);
#: the energy objective's took 7 % more and ended 0.3 % worse at one, so it has none
HOMOTOPY_DEFAULTS = {"time": 1e-4, "energy": 0.0}
#: the [solver] keys that may be 0 (no regularisation; no homotopy)
_ZERO_ALLOWED = ("regularization", "homotopy_regularization")
OBJECTIVES = ("time", "energy")
PHASE_ORDER = ("water", "transition", "land")


@dataclass(frozen=True)
class Problem:
    """A validated egress problem (parameters in the file's units; :meth:`si` gives SI)."""

    name: str
    description: str
    phases: tuple[str, ...]
    objective: str
    model: str
    parameters: dict[str, float]
    vehicle_path: str | None
    vehicle_overrides: dict[str, float]
    mesh: dict[str, Any]
    solver: dict[str, Any]
    source: str = ""
    model_overrides: dict[str, str] = field(default_factory=dict)

    def si(self) -> dict[str, float]:
        """Problem parameters in SI (the angle in rad)."""
        p = dict(self.parameters)
        return {"slipway_angle_rad": math.radians(p["slipway_angle_deg"]), "start_distance_m": p["start_distance_m"],
                "end_distance_m": p["end_distance_m"], "start_speed_m_s": p["start_speed_m_s"],
                "max_time_s": p["max_time_s"], "generator_output_W": 1e3 * p.get("generator_output_kw", 0.0)}

    def vehicle(self, path: str | Path | None = None) -> Vehicle:
        """The problem's vehicle (``path`` replaces the file's), with its overrides applied."""
        return load_vehicle(path if path is not None else self.vehicle_path, self.vehicle_overrides or None)

    def options(self, model: str | None = None):  # noqa: ANN201
        """The model options (``model`` replaces the file's preset)."""
        opts = model_options(model or self.model)
        return opts.replace(**self.model_overrides) if self.model_overrides else opts

    def with_values(self, values: dict[str, float | str]) -> Problem:
        """A copy with problem parameters, vehicle fields or model options changed (validated), by TOML name."""
        params = dict(self.parameters)
        overrides = dict(self.vehicle_overrides)
        model_over = dict(self.model_overrides)
        for name, value in values.items():
            if name in CHOICES:
                allowed = CHOICES[name][0]
                if value not in allowed:
                    raise InputError(f"--set {name} = {value!r}: allowed {', '.join(allowed)}")
                model_over[name] = str(value)
            elif name in FREE:
                model_over[name] = str(Path(str(value)).resolve()) if name in ("resistance_table", "hull_mesh") \
                    and value else str(value)
            elif name in PROBLEM_FIELDS:
                params[name] = check_problem_value(name, value, "--set")
            elif name in FIELDS:
                overrides[name] = check_value(name, value, "--set")
            else:
                raise InputError(f"--set {name}: unknown parameter (allowed: a vehicle field, see "
                                 f"`hepsopt list`, or {', '.join(PROBLEM_FIELDS)})")
        out = replace(self, parameters=params, vehicle_overrides=overrides, model_overrides=model_over)
        out.check()
        out.options()  # the options together (a choice that needs another)
        return out

    def check(self) -> None:
        """Cross-checks between fields (one-line errors)."""
        p = self.parameters
        where = self.source or self.name
        if self.phases[0] == "water" and p["start_distance_m"] <= 0.0:
            raise InputError(f"{where}: start_distance_m = {p['start_distance_m']:g} must be > 0 m when the "
                             "problem starts in the water")
        if p.get("generator_output_kw", 0.0) > 0.0 and self.options().egress_battery != "rint":
            raise InputError(f"{where}: generator_output_kw = {p['generator_output_kw']:g} needs the model option "
                             "egress_battery = rint (the bus energy alone has no generator)")
        n = self.mesh["intervals"]
        if len(n) != len(self.phases):
            raise InputError(f"{where}: [mesh] intervals has {len(n)} entries, one per phase needed "
                             f"({len(self.phases)})")


def check_problem_value(name: str, value: Any, where: str) -> float:
    """Validate one problem parameter against its range."""
    spec = PROBLEM_FIELDS[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where}: {name} must be a number ({spec.unit}), got {value!r}")
    v = float(value)
    if not math.isfinite(v) or not spec.low <= v <= spec.high:
        raise InputError(f"{where}: {name} = {value!r} is out of range: allowed {spec.low:g} to {spec.high:g} "
                         f"{spec.unit}")
    return v


def shipped_problems_dir() -> Path:
    """The problem files shipped with hepsopt (package ``hepsopt.problem_files``, the repository's
    ``problems/``), wherever hepsopt is installed."""
    return Path(str(importlib.resources.files("hepsopt.problem_files")))


def problems_dirs() -> list[Path]:
    """Where problem names are looked up, first match wins: ``./problems`` (a user's own files, so a
    ``problems/NAME.toml`` there replaces a shipped problem of that name), then the shipped ones."""
    dirs = [Path.cwd() / "problems", shipped_problems_dir()]
    return [d for i, d in enumerate(dirs) if d.resolve() not in [e.resolve() for e in dirs[:i]]]


def _kind(path: Path) -> str:
    """A problem file's ``kind``: ``egress`` (the default), ``sizing``, ``energy_sizing`` or ``mission``."""
    try:
        return str(read_toml(path, "problem").get("kind", "egress"))
    except InputError:
        return "egress"


def available_problems(kind: str = "egress") -> list[str]:
    """Names of the problems found in :func:`problems_dirs` of a ``kind``: ``egress`` (``solve``, ``doe``),
    ``sizing`` (``size``) or ``mission`` (``mission``)."""
    names: set[str] = set()
    for d in problems_dirs():
        if d.is_dir():
            names.update(p.stem for p in d.glob("*.toml") if _kind(p) == kind)
    return sorted(names)


def find_problem(name_or_path: str, kind: str = "egress") -> Path:
    """Resolve a problem name (see :func:`problems_dirs`) or a TOML path; ``kind`` only names the known ones
    in the error."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.is_file():
        if not p.is_file():
            raise InputError(f"problem file not found: {p}")
        return p
    for d in problems_dirs():
        candidate = d / f"{name_or_path}.toml"
        if candidate.is_file():
            return candidate
    what = {"sizing": "sizing problem", "energy_sizing": "energy sizing", "mission": "mission"}.get(kind, "problem")
    known = available_problems(kind) + (available_problems("energy_sizing") if kind == "sizing" else [])
    raise InputError(f"unknown {what} '{name_or_path}' (known: {', '.join(known) or 'none'})")


def read_problem_file(name_or_path: str, kind: str, known: set[str]) -> tuple[Path, dict[str, Any], str]:
    """Find and read a problem file of a ``kind`` (``sizing``, ``mission``): (path, data, where); one-line
    errors for a file of another kind or an unknown top-level key."""
    path = find_problem(name_or_path, kind=kind)
    data = read_toml(path, kind)
    where = str(path)
    if data.get("kind") != kind:
        other = {"sizing": "size", "energy_sizing": "size", "mission": "mission"}.get(str(data.get("kind")), "solve")
        raise InputError(f"{where} is not a {kind} problem (no kind = \"{kind}\"): run `hepsopt {other}` on it")
    for key in data:
        if key not in known:
            raise InputError(f"{where}: unknown key '{key}' (allowed: {', '.join(sorted(known))})")
    return path, data, where


def _table(data: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise InputError(f"{where}: [{key}] must be a table")
    return value


def load_problem(name_or_path: str) -> Problem:
    """Load and validate a problem by name (``problems/NAME.toml``) or path."""
    path = find_problem(name_or_path)
    data = read_toml(path, "problem")
    where = str(path)
    if data.get("kind") in ("sizing", "energy_sizing", "mission"):
        command = "mission" if data["kind"] == "mission" else "size"
        raise InputError(f"{where} is a {data['kind']} problem: run `hepsopt {command} {name_or_path}`")
    known = {"name", "description", "vehicle", "model", "objective", "phases", "parameters", "vehicle_overrides",
             "mesh", "solver", "model_options"}
    for key in data:
        if key not in known:
            raise InputError(f"{where}: unknown key '{key}' (allowed: {', '.join(sorted(known))})")
    objective = data.get("objective", "time")
    if objective not in OBJECTIVES:
        raise InputError(f"{where}: objective = {objective!r}: allowed {', '.join(OBJECTIVES)}")
    model = data.get("model", "consistent")
    model_options(str(model))
    phases = data.get("phases", list(PHASE_ORDER))
    if (not isinstance(phases, list) or not phases or any(p not in PHASE_ORDER for p in phases)
            or list(phases) != [p for p in PHASE_ORDER if p in phases]
            or ("water" in phases and "land" in phases and "transition" not in phases)):
        raise InputError(f"{where}: phases = {phases!r}: allowed a contiguous run of {', '.join(PHASE_ORDER)} "
                         "in that order")
    params_in = _table(data, "parameters", where)
    params = {"slipway_angle_deg": 20.0, "start_distance_m": 10.0, "end_distance_m": 2.391,
              "start_speed_m_s": 0.0, "max_time_s": 1000.0, "generator_output_kw": 0.0}
    for key, value in params_in.items():
        if key not in PROBLEM_FIELDS:
            raise InputError(f"{where}: unknown key '{key}' in [parameters] (allowed: {', '.join(PROBLEM_FIELDS)})")
        params[key] = check_problem_value(key, value, where)
    overrides = {k: check_value(k, v, where) if k in FIELDS else _unknown_field(k, where)
                 for k, v in _table(data, "vehicle_overrides", where).items()}
    mesh = dict(MESH_DEFAULTS)
    for key, value in _table(data, "mesh", where).items():
        if key not in MESH_DEFAULTS:
            raise InputError(f"{where}: unknown key '{key}' in [mesh] (allowed: {', '.join(MESH_DEFAULTS)})")
        mesh[key] = value
    if mesh["intervals"] is None:
        mesh["intervals"] = [8] * len(phases)
    _check_mesh(mesh, where)
    solver = dict(SOLVER_DEFAULTS)
    for key, value in _table(data, "solver", where).items():
        if key not in SOLVER_DEFAULTS:
            raise InputError(f"{where}: unknown key '{key}' in [solver] (allowed: {', '.join(SOLVER_DEFAULTS)})")
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 0 or (
                value == 0 and key not in _ZERO_ALLOWED):
            allowed = "0 or a positive number" if key in _ZERO_ALLOWED else "a positive number"
            raise InputError(f"{where}: [solver] {key} = {value!r}: allowed {allowed}")
        solver[key] = value
    if solver["homotopy_regularization"] is None:
        solver["homotopy_regularization"] = HOMOTOPY_DEFAULTS[objective]
    model_over = {str(k): str(v) for k, v in _table(data, "model_options", where).items()}
    for key, value in model_over.items():
        if key in ("resistance_table", "hull_mesh"):  # a towing-tank CSV or a hull mesh, relative to the problem file
            model_over[key] = str((path.parent / value).resolve()) if value else ""
            continue
        if key in FREE:
            continue
        if key not in CHOICES:
            raise InputError(f"{where}: unknown model option '{key}' (allowed: {', '.join([*CHOICES, *FREE])})")
        if value not in CHOICES[key][0]:
            raise InputError(f"{where}: model option {key} = {value!r}: allowed {', '.join(CHOICES[key][0])}")
    vehicle = data.get("vehicle", "paper")
    vehicle_path = None if vehicle == "paper" else str((path.parent / str(vehicle)).resolve())
    prob = Problem(name=str(data.get("name", path.stem)), description=str(data.get("description", "")),
                   phases=tuple(phases), objective=objective, model=str(model), parameters=params,
                   vehicle_path=vehicle_path, vehicle_overrides=overrides, mesh=mesh, solver=solver,
                   source=where, model_overrides=model_over)
    prob.check()
    prob.options()  # the options together: a table that cannot be read, a choice that needs another
    return prob


def _unknown_field(key: str, where: str) -> float:
    raise InputError(f"{where}: unknown vehicle parameter '{key}' in [vehicle_overrides] (see `hepsopt list`)")


def _check_mesh(mesh: dict[str, Any], where: str) -> None:
    n = mesh["intervals"]
    if not isinstance(n, list) or any(isinstance(i, bool) or not isinstance(i, int) or not 1 <= i <= 200 for i in n):
        raise InputError(f"{where}: [mesh] intervals = {n!r}: allowed a list of integers 1 to 200, one per phase")
    d = mesh["degree"]
    if isinstance(d, bool) or not isinstance(d, int) or not 1 <= d <= 8:
        raise InputError(f"{where}: [mesh] degree = {d!r}: allowed an integer 1 to 8")
    for key, lo, hi in (("tolerance", 1e-12, 1e-1), ("max_passes", 0, 20), ("max_intervals", 1, 1000),
                        ("corner_resolution", 0.0, 0.5), ("limit_tolerance", 0.0, 1.0)):
        v = mesh[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
            raise InputError(f"{where}: [mesh] {key} = {v!r}: allowed {lo:g} to {hi:g}")
