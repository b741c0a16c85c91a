"""Sizing problems as TOML files: design variables, a component mass model, requirements, an objective.

A sizing file (``problems/size_egress_motor.toml``)::

    kind = "sizing"                # tells it from an egress problem
    name = "size_egress_motor"
    vehicle = "paper"              # the packaged vehicle, or a vehicle TOML path (relative to this file)
    model = "consistent"           # consistent | paper | printed
    objective = "motor_mass"       # motor_mass | rated_power | weighted
    two_speed = false              # a second, low gear (design variable low_gear_ratio) for gear = "low"
    [design.max_torque_nm]         # any numeric vehicle field, or low_gear_ratio: lower, upper, start, scale
    lower = 20.0
    upper = 200.0
    [mass_model]                   # see MASS_MODEL
    [check]                        # grid = [two design variables], points = per axis
    [[requirements]]               # name, kind (see KINDS) and its keys

Requirements are scenarios: ``transient`` ones name an egress problem (``problem``, with
``parameters`` and ``vehicle`` overrides) and are trajectories of the co-design NLP with their final
time bounded by ``max_time_s`` (and the peak-power duration); the others are algebraic in the design:
``top_speed_land`` and ``top_speed_water`` (``min_speed_kmh`` on the continuous rating, or
``power = "peak"``), ``gradeability`` (``grade_percent`` at ``speed_kmh``), ``acceleration`` (from
rest to ``to_speed_kmh`` within ``max_time_s``, on the peak).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..physics.options import CHOICES, model_options
from ..physics.powertrain import PROPELLER_MOTOR_FIELDS
from ..problems import PROBLEM_FIELDS, Problem, load_problem, read_problem_file
from ..vehicle import FIELDS, check_value

#: the design variable of the second (low) gear: the wheel reduction of the requirements with gear = "low"
LOW_GEAR = "low_gear_ratio"
OBJECTIVES = ("motor_mass", "rated_power", "weighted")


@dataclass(frozen=True)
class MassField:
    """A parameter of the component mass model: default, unit, range, provenance."""

    default: float
    unit: str
    low: float
    high: float
    provenance: str


#: the component mass model: motor mass = motor_base_kg + T_max / specific_torque + P_rated / specific_power
#: (+ shift_mass_kg with a two-speed reduction); the difference to the packaged motor changes the gross mass
MASS_MODEL: dict[str, MassField] = {
    "motor_base_kg": MassField(3.0, "kg", 0.0, 100.0,
                               "assumed: housing, shaft, bearings and terminal box of a 5-20 kW machine"),
    "specific_torque_nm_per_kg": MassField(
        3.0, "N*m/kg", 0.5, 20.0,
        "assumed: peak torque per active mass of air- or liquid-cooled PMSM traction motors of 5-50 kW, "
        "2-5 N*m/kg (the packaged 62 N*m, 7.5 kW motor then weighs 27.4 kg)"),
    "specific_power_kw_per_kg": MassField(
        2.0, "kW/kg", 0.2, 50.0, "assumed: inverter and cooling sized by the continuous rating, about 2 kW/kg"),
    "shift_mass_kg": MassField(5.0, "kg", 0.0, 100.0,
                               "assumed: a second gear pair, a dog clutch and its actuator"),
    "inverter_mass_kg": MassField(4.0, "kg", 0.0, 50.0,
                                  "assumed: a 10 kW-class traction inverter with its cold plate and housing, 3-5 kg; "
                                  "one a motor, so two_motors carries a second"),
    "pto_mass_kg": MassField(8.0, "kg", 0.0, 100.0,
                             "assumed: one motor's propeller power take-off, a wet or dog clutch with its actuator "
                             "(2-3 kg), the take-off stage and the angle drive to the stern shaft (4-6 kg); "
                             "two_motors has none"),
    "overload_ratio_max": MassField(2.0, "-", 1.0, 5.0,
                                    "assumed: short-time (IEC 60034-1 S2) overload of PMSM traction motors, 1.5-3x"),
    "peak_duration_s": MassField(30.0, "s", 1.0, 3600.0,
                                 "assumed: the 30 s peak rating common on traction-motor data sheets: the full "
                                 "peak must last it from the initial winding temperature, to the derating band's "
                                 "start (motor_thermal = winding), "
                                 "and the acceleration (and, without the winding model, every transient "
                                 "requirement) must end within it"),
}

#: requirement kinds -> (required keys, optional keys with defaults)
KINDS: dict[str, tuple[tuple[str, ...], dict[str, Any]]] = {
    "transient": (("problem",), {"max_time_s": math.inf, "parameters": {}, "vehicle": {}, "gear": "low"}),
    "top_speed_land": (("min_speed_kmh",), {"power": "rated", "vehicle": {}, "gear": "high"}),
    "top_speed_water": (("min_speed_kmh",), {"power": "rated", "vehicle": {}}),
    "gradeability": (("grade_percent", "speed_kmh"), {"power": "peak", "vehicle": {}, "gear": "high"}),
    "acceleration": (("to_speed_kmh", "max_time_s"), {"power": "peak", "vehicle": {}, "gear": "high"}),
}
_RANGES = {"min_speed_kmh": (0.1, 300.0, "km/h"), "grade_percent": (0.1, 200.0, "%"),
           "speed_kmh": (0.1, 300.0, "km/h"), "to_speed_kmh": (0.1, 300.0, "km/h"), "max_time_s": (0.01, 1e5, "s")}


@dataclass(frozen=True)
class Bound:
    """One design variable: bounds and start in the vehicle field's unit."""

    name: str
    lower: float
    upper: float
    start: float
    unit: str
    #: the typical magnitude the NLP divides it by (default: the larger bound's magnitude)
    scale: float = float("nan")


@dataclass(frozen=True)
class Requirement:
    """One requirement (a scenario): its kind and keys, in the file's units."""

    name: str
    kind: str
    values: dict[str, Any]
    problem: Problem | None = None

    @property
    def gear(self) -> str:
        """The gear it runs in: ``high`` (the single or road gear) or ``low``."""
        return str(self.values.get("gear", "high"))

    @property
    def vehicle_overrides(self) -> dict[str, float]:
        """Vehicle fields of this scenario (payload, friction ...)."""
        return dict(self.values.get("vehicle", {}))


@dataclass(frozen=True)
class SizingSpec:
    """A validated sizing problem."""

    name: str
    description: str
    source: str
    vehicle_path: str | None
    model: str
    objective: str
    two_speed: bool
    design: tuple[Bound, ...]
    mass_model: dict[str, float]
    requirements: tuple[Requirement, ...]
    grid: tuple[str, ...]
    grid_points: int
    time_weight_kg_per_s: float = 0.0
    weighted_requirement: str = ""
    pareto_requirement: str = ""
    vehicle_overrides: dict[str, float] = field(default_factory=dict)
    #: the topology sized (the ``drivetrain`` model option; "": the model's)
    drivetrain: str = ""
    #: topologies to size one after the other and compare (``hepsopt size`` then reports the lighter)
    compare_drivetrains: tuple[str, ...] = ()

    @property
    def design_names(self) -> tuple[str, ...]:
        """Names of the design variables."""
        return tuple(b.name for b in self.design)

    def options(self):  # noqa: ANN201
        """The model options."""
        return model_options(self.model)

    def requirement(self, name: str) -> Requirement:
        """A requirement by name."""
        for r in self.requirements:
            if r.name == name:
                return r
        raise InputError(f"{self.source}: no requirement named '{name}' (have: "
                         f"{', '.join(r.name for r in self.requirements)})")

    def two_speed_variant(self) -> SizingSpec:
        """The same sizing with a two-speed reduction: a low gear (bounds and start of the wheel gear) for the
        requirements with ``gear = "low"`` (the transient ones by default), at the shift's mass."""
        if self.two_speed:
            return self
        wheel = [b for b in self.design if b.name == "wheel_gear_ratio"]
        if not wheel:
            raise InputError(f"{self.source}: a two-speed reduction needs wheel_gear_ratio as a design variable")
        low = replace(wheel[0], name=LOW_GEAR)
        return replace(self, two_speed=True, design=(*self.design, low), name=f"{self.name}_two_speed")

    def with_values(self, values: dict[str, float]) -> SizingSpec:
        """A copy with values changed: a vehicle field, a mass-model key, ``REQUIREMENT.key`` (a number of a
        requirement) or ``DESIGN.lower|upper|start`` (``--set``)."""
        spec = self
        for key, value in values.items():
            head, _, tail = key.partition(".")
            if not tail and key in spec.design_names:
                raise InputError(f"--set {key}: a design variable of this sizing (the sizer chooses it); pin it with "
                                 f"--set {key}.lower={value:g} --set {key}.upper={value:g}, or bound it with "
                                 f"{key}.lower / {key}.upper")
            if not tail and key in FIELDS:
                spec = replace(spec, vehicle_overrides={**spec.vehicle_overrides, key: check_value(key, value,
                                                                                                    "--set")})
            elif not tail and key in MASS_MODEL:
                spec = replace(spec, mass_model={**spec.mass_model, key: _mass_value(key, value, "--set")})
            elif tail in ("lower", "upper", "start") and head in spec.design_names:
                bounds = []
                for b in spec.design:
                    if b.name == head:
                        b = replace(b, **{tail: float(value)})
                        if tail != "start":
                            b = replace(b, start=min(max(b.start, b.lower), b.upper))
                        _check_bound(b, "--set")
                    bounds.append(b)
                spec = replace(spec, design=tuple(bounds))
            elif tail and head in [r.name for r in spec.requirements]:
                req = spec.requirement(head)
                if tail not in _RANGES or tail not in (*KINDS[req.kind][0], *KINDS[req.kind][1]):
                    raise InputError(f"--set {key}: requirement '{head}' ({req.kind}) has no number '{tail}'")
                new = replace(req, values={**req.values, tail: _req_number(tail, value, "--set")})
                spec = replace(spec, requirements=tuple(new if r.name == head else r for r in spec.requirements))
            else:
                raise InputError(f"--set {key}: unknown (allowed: a vehicle field, a [mass_model] key "
                                 f"({', '.join(MASS_MODEL)}), DESIGN.lower|upper|start or REQUIREMENT.key)")
        return spec


def _mass_value(key: str, value: Any, where: str) -> float:
    spec = MASS_MODEL[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not spec.low <= float(value) <= spec.high:
        raise InputError(f"{where}: [mass_model] {key} = {value!r}: allowed {spec.low:g} to {spec.high:g} {spec.unit}")
    return float(value)


def _req_number(key: str, value: Any, where: str) -> float:
    lo, hi, unit = _RANGES[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or not (
            lo <= float(value) <= hi):
        raise InputError(f"{where}: {key} = {value!r}: allowed {lo:g} to {hi:g} {unit}")
    return float(value)


def _check_bound(b: Bound, where: str) -> None:
    if b.name in FIELDS:
        spec = FIELDS[b.name]
        lo, hi = spec.low, spec.high
    else:
        lo, hi = FIELDS["wheel_gear_ratio"].low, FIELDS["wheel_gear_ratio"].high
    if not (math.isfinite(b.lower) and math.isfinite(b.upper)) or not lo <= b.lower < b.upper <= hi:
        raise InputError(f"{where}: [design.{b.name}] lower = {b.lower:g}, upper = {b.upper:g}: allowed "
                         f"{lo:g} <= lower < upper <= {hi:g} {b.unit}")
    if not b.lower <= b.start <= b.upper:
        raise InputError(f"{where}: [design.{b.name}] start = {b.start:g}: allowed {b.lower:g} to {b.upper:g}")


def load_sizing(name_or_path: str) -> SizingSpec:
    """Load and validate a sizing problem by name (``problems/NAME.toml``) or path; one-line errors."""
    path, data, where = read_problem_file(name_or_path, "sizing", {
        "kind", "name", "description", "vehicle", "model", "objective", "two_speed", "design", "mass_model", "check",
        "requirements", "time_weight_kg_per_s", "weighted_requirement", "pareto_requirement", "vehicle_overrides",
        "drivetrain", "compare_drivetrains"})
    model = str(data.get("model", "consistent"))
    model_options(model)
    objective = data.get("objective", "motor_mass")
    if objective not in OBJECTIVES:
        raise InputError(f"{where}: objective = {objective!r}: allowed {', '.join(OBJECTIVES)}")
    two_speed = data.get("two_speed", False)
    if not isinstance(two_speed, bool):
        raise InputError(f"{where}: two_speed = {two_speed!r}: allowed true or false")
    design_in = data.get("design", {})
    if not isinstance(design_in, dict) or not design_in:
        raise InputError(f"{where}: [design] must name at least one design variable (a vehicle field or "
                         f"{LOW_GEAR})")
    bounds = []
    for name, table in design_in.items():
        if name not in FIELDS and name != LOW_GEAR:
            raise InputError(f"{where}: unknown design variable '{name}' (allowed: a numeric vehicle field, see "
                             f"`hepsopt list`, or {LOW_GEAR})")
        if name == LOW_GEAR and not two_speed:
            raise InputError(f"{where}: design variable {LOW_GEAR} needs two_speed = true")
        if name in ("mass_kg", "curb_mass_kg"):
            raise InputError(f"{where}: design variable '{name}': the mass follows the design (the mass model), "
                             "it is not a design variable")
        if not isinstance(table, dict) or not {"lower", "upper"} <= set(table) or set(table) - {"lower", "upper",
                                                                                                 "start", "scale"}:
            raise InputError(f"{where}: [design.{name}] needs lower and upper (and optionally start and scale), "
                             "numbers")
        vals = {}
        for k, v in table.items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise InputError(f"{where}: [design.{name}] {k} = {v!r}: allowed a number")
            vals[k] = float(v)
        unit = FIELDS[name].unit if name in FIELDS else "-"
        b = Bound(name, vals["lower"], vals["upper"], vals.get("start", math.nan), unit, vals.get("scale", math.nan))
        if "scale" in vals and not (math.isfinite(b.scale) and b.scale > 0):
            raise InputError(f"{where}: [design.{name}] scale = {b.scale:g}: allowed a positive number")
        if not math.isfinite(b.start):
            b = replace(b, start=b.lower if not (b.lower < b.upper) else 0.5 * (b.lower + b.upper))
        _check_bound(b, where)
        bounds.append(b)
    if two_speed and LOW_GEAR not in design_in:
        raise InputError(f"{where}: two_speed = true needs the design variable [design.{LOW_GEAR}]")
    mass = {k: f.default for k, f in MASS_MODEL.items()}
    mm = data.get("mass_model", {})
    if not isinstance(mm, dict):
        raise InputError(f"{where}: [mass_model] must be a table")
    for k, v in mm.items():
        if k not in MASS_MODEL:
            raise InputError(f"{where}: unknown key '{k}' in [mass_model] (allowed: {', '.join(MASS_MODEL)})")
        mass[k] = _mass_value(k, v, where)
    reqs_in = data.get("requirements", [])
    if not isinstance(reqs_in, list) or not reqs_in:
        raise InputError(f"{where}: [[requirements]] must list at least one requirement")
    reqs: list[Requirement] = []
    for i, r in enumerate(reqs_in):
        reqs.append(_requirement(r, i, where, path, two_speed))
    names = [r.name for r in reqs]
    if len(set(names)) != len(names):
        raise InputError(f"{where}: requirement names must be unique (got {', '.join(names)})")
    check = data.get("check", {})
    if not isinstance(check, dict):
        raise InputError(f"{where}: [check] must be a table")
    design_names = [b.name for b in bounds]
    grid = tuple(check.get("grid", design_names[:2]))
    if len(grid) != min(2, len(design_names)) or any(g not in design_names for g in grid) or len(set(grid)) < len(
            grid):
        raise InputError(f"{where}: [check] grid = {list(grid)!r}: allowed two different design variables (one "
                         f"when there is one) of {', '.join(design_names)}")
    points = check.get("points", 7)
    if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= 50:
        raise InputError(f"{where}: [check] points = {points!r}: allowed an integer 2 to 50")
    transient = [r.name for r in reqs if r.kind == "transient"]
    weighted = str(data.get("weighted_requirement", transient[0] if transient else ""))
    pareto = str(data.get("pareto_requirement", weighted))
    for key, value in (("weighted_requirement", weighted), ("pareto_requirement", pareto)):
        if value and value not in transient:
            raise InputError(f"{where}: {key} = {value!r}: allowed a transient requirement "
                             f"({', '.join(transient) or 'none'})")
    if objective == "weighted" and not weighted:
        raise InputError(f"{where}: objective = weighted needs a transient requirement (weighted_requirement)")
    weight = data.get("time_weight_kg_per_s", 1.0 if objective == "weighted" else 0.0)
    if isinstance(weight, bool) or not isinstance(weight, int | float) or not 0.0 <= weight <= 1e4:
        raise InputError(f"{where}: time_weight_kg_per_s = {weight!r}: allowed 0 to 10000 kg/s")
    over = data.get("vehicle_overrides", {})
    if not isinstance(over, dict):
        raise InputError(f"{where}: [vehicle_overrides] must be a table")
    vehicle = data.get("vehicle", "paper")
    topologies = CHOICES["drivetrain"][0]
    drivetrain = data.get("drivetrain", "")
    if drivetrain != "" and drivetrain not in topologies:
        raise InputError(f"{where}: drivetrain = {drivetrain!r}: allowed {', '.join(topologies)}")
    compare = data.get("compare_drivetrains", [])
    if not isinstance(compare, list) or any(c not in topologies for c in compare) or len(set(compare)) != len(
            compare) or len(compare) == 1:
        raise InputError(f"{where}: compare_drivetrains = {compare!r}: allowed a list of two or more different of "
                         f"{', '.join(topologies)}")
    prop_grid = [g for g in grid if g in PROPELLER_MOTOR_FIELDS]
    if prop_grid and (drivetrain != "two_motors" or compare):
        raise InputError(f"{where}: [check] grid = {list(grid)!r}: {prop_grid[0]} is a design variable of "
                         "drivetrain = two_motors only; allowed on the grid with drivetrain = \"two_motors\"")
    if compare and drivetrain:
        raise InputError(f"{where}: drivetrain and compare_drivetrains exclude each other (compare sizes each)")
    return SizingSpec(
        name=str(data.get("name", path.stem)), description=str(data.get("description", "")), source=where,
        vehicle_path=None if vehicle == "paper" else str((path.parent / str(vehicle)).resolve()), model=model,
        objective=objective, two_speed=two_speed, design=tuple(bounds), mass_model=mass, requirements=tuple(reqs),
        grid=grid, grid_points=int(points), time_weight_kg_per_s=float(weight), weighted_requirement=weighted,
        pareto_requirement=pareto, vehicle_overrides={k: check_value(k, v, where) for k, v in over.items()},
        drivetrain=str(drivetrain), compare_drivetrains=tuple(compare))


def _requirement(r: Any, i: int, where: str, path: Path, two_speed: bool) -> Requirement:
    if not isinstance(r, dict):
        raise InputError(f"{where}: requirement {i + 1} must be a table")
    name = r.get("name")
    if not isinstance(name, str) or not name or "." in name:
        raise InputError(f"{where}: requirement {i + 1} needs a name (a text without '.')")
    kind = r.get("kind")
    if kind not in KINDS:
        raise InputError(f"{where}: requirement '{name}': kind = {kind!r}: allowed {', '.join(KINDS)}")
    required, optional = KINDS[kind]
    values: dict[str, Any] = dict(optional)
    for key, value in r.items():
        if key in ("name", "kind"):
            continue
        if key not in required and key not in optional:
            raise InputError(f"{where}: requirement '{name}' ({kind}): unknown key '{key}' (allowed: "
                             f"{', '.join([*required, *optional])})")
        if key in _RANGES:
            value = _req_number(key, value, f"{where}: requirement '{name}'")
        values[key] = value
    for key in required:
        if key not in r:
            raise InputError(f"{where}: requirement '{name}' ({kind}) needs '{key}'")
    if values.get("power", "rated") not in ("rated", "peak"):
        raise InputError(f"{where}: requirement '{name}': power = {values['power']!r}: allowed rated or peak")
    if "gear" in values and values["gear"] not in ("high", "low"):
        raise InputError(f"{where}: requirement '{name}': gear = {values['gear']!r}: allowed high or low")
    veh = values.get("vehicle", {})
    if not isinstance(veh, dict):
        raise InputError(f"{where}: requirement '{name}': vehicle must be a table of vehicle fields")
    values["vehicle"] = {k: check_value(k, v, f"{where}: requirement '{name}'") if k in FIELDS else
                         _unknown(k, name, where) for k, v in veh.items()}
    problem = None
    if kind == "transient":
        prob_name = values["problem"]
        if not isinstance(prob_name, str):
            raise InputError(f"{where}: requirement '{name}': problem must be a problem name or path")
        candidate = path.parent / prob_name
        try:
            problem = load_problem(str(candidate) if candidate.suffix == ".toml" else prob_name)
        except InputError as exc:
            raise InputError(f"{where}: requirement '{name}': {exc}") from None
        params = values.get("parameters", {})
        if not isinstance(params, dict) or any(k not in PROBLEM_FIELDS for k in params):
            raise InputError(f"{where}: requirement '{name}': parameters must be a table of "
                             f"{', '.join(PROBLEM_FIELDS)}")
        if problem.objective != "time":
            raise InputError(f"{where}: requirement '{name}': problem {problem.name} minimises {problem.objective}; "
                             "a transient requirement needs a minimum-time problem")
        try:
            problem = problem.with_values({k: float(v) for k, v in params.items()})
        except InputError as exc:
            raise InputError(f"{where}: requirement '{name}': {exc}") from None
    return Requirement(name=name, kind=kind, values=values, problem=problem)


def _unknown(key: str, name: str, where: str) -> float:
    raise InputError(f"{where}: requirement '{name}': unknown vehicle field '{key}' (see `hepsopt list`)")
