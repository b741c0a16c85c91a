"""The energy sizing's input: a required range (a land cycle repeated, a water crossing), the design bounds, the mass
model of the pack and the generator and the swarm's settings, read from a problem file (:func:`load_range_sizing`),
and the range as a mission (:func:`range_mission`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InputError
from ..physics.options import ModelOptions, model_options
from ..sizing.spec import MassField
from ..vehicle import FIELDS, Vehicle, load_vehicle

DESIGN = ("battery_capacity_kwh", "generator_power_kw")

#: the energy side's mass model: pack = capacity / specific energy, generator = base + rating x specific mass
MASS_MODEL: dict[str, MassField] = {
    "battery_specific_energy_kwh_kg": MassField(
        0.15, "kWh/kg", 0.03, 0.5, "assumed: NMC traction packs of the 2020s, 0.14-0.18 kWh/kg at pack level "
        "(cells, modules, housing, BMS)"),
    "generator_base_kg": MassField(
        15.0, "kg", 0.0, 200.0, "assumed: frame, exhaust, fuel system and controller of a small range extender"),
    "generator_specific_mass_kg_kw": MassField(
        8.0, "kg/kW", 1.0, 50.0, "assumed: air-cooled single-cylinder engine with a PM generator, 6-12 kg/kW at "
        "2-10 kW"),
}
SWARM = {"popsize": (15, 4, 200), "maxiter": (30, 1, 1000), "seed": (1, 0, 2**31 - 1)}


@dataclass(frozen=True)
class RangeSpec:
    """A validated energy-sizing problem (``kind = "energy_sizing"``), in the file's units."""

    name: str
    description: str
    source: str
    vehicle_path: str | None
    model: str
    cycle: str
    land_km: float
    water_km: float
    water_speed_kmh: float
    egress: str | None
    bounds: dict[str, tuple[float, float]]
    mass: dict[str, float]
    swarm: dict[str, int]

    def options(self) -> ModelOptions:
        """The model options of the file's preset."""
        return model_options(self.model)

    def vehicle(self) -> Vehicle:
        """The packaged vehicle (before the design changes it)."""
        return load_vehicle(self.vehicle_path)

    def component_mass_kg(self, battery_capacity_kwh: float, generator_power_kw: float) -> float:
        """The battery's and the generator's mass (kg) of a design (kWh, kW)."""
        m = self.mass
        return (battery_capacity_kwh / m["battery_specific_energy_kwh_kg"] + m["generator_base_kg"]
                + m["generator_specific_mass_kg_kw"] * generator_power_kw)

    def with_values(self, values: dict[str, float]) -> RangeSpec:
        """A copy with range keys changed (``--set land_km=50``)."""
        changes: dict[str, Any] = {}
        for name, value in values.items():
            if name not in ("land_km", "water_km", "water_speed_kmh"):
                raise InputError(f"--set {name}: unknown (allowed for an energy sizing: land_km, water_km, "
                                 "water_speed_kmh)")
            changes[name] = _number(name, value, "--set")
        return replace(self, **changes)


_RANGE_KEYS = {"land_km": (0.0, 10_000.0, "km"), "water_km": (0.0, 1000.0, "km"), "water_speed_kmh": (0.1, 30.0,
                                                                                                        "km/h")}


def _number(key: str, value: Any, where: str) -> float:
    lo, hi, unit = _RANGE_KEYS[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not lo <= float(value) <= hi:
        raise InputError(f"{where}: {key} = {value!r}: allowed {lo:g} to {hi:g} {unit}")
    return float(value)


def load_range_sizing(name_or_path: str) -> RangeSpec:
    """Load an energy-sizing TOML (``kind = "energy_sizing"``) by name or path; one-line errors naming the field."""
    from ..problems import find_problem, read_problem_file
    from .powertrain import CYCLES, load_cycle

    path, data, where = read_problem_file(name_or_path, "energy_sizing", {
        "kind", "name", "description", "vehicle", "model", "range", "design", "mass_model", "swarm"})
    model = str(data.get("model", "consistent"))
    model_options(model)
    rng = data.get("range", {})
    if not isinstance(rng, dict):
        raise InputError(f"{where}: [range] must be a table")
    unknown = set(rng) - {"cycle", "land_km", "water_km", "water_speed_kmh", "egress"}
    if unknown:
        raise InputError(f"{where}: [range] unknown key(s) {', '.join(sorted(unknown))} (allowed: cycle, land_km, "
                         "water_km, water_speed_kmh, egress)")
    cycle = str(rng.get("cycle", "wltc_low_3"))
    if cycle not in CYCLES:
        cycle = str((path.parent / cycle).resolve())
    load_cycle(cycle)
    nums = {k: _number(k, rng.get(k, d), f"{where}: [range]") for k, d in
            (("land_km", 100.0), ("water_km", 10.0), ("water_speed_kmh", 6.0))}
    if nums["land_km"] + nums["water_km"] <= 0.0:
        raise InputError(f"{where}: [range] land_km + water_km must be > 0 km")
    egress = rng.get("egress")
    if egress is not None:
        egress = str(egress)
        local = (path.parent / egress).resolve()
        egress = str(local) if local.is_file() else egress
        find_problem(egress, "egress")
    design = data.get("design", {})
    if not isinstance(design, dict) or set(design) - set(DESIGN):
        raise InputError(f"{where}: [design.*] allowed {', '.join(DESIGN)}")
    bounds: dict[str, tuple[float, float]] = {}
    for name, default in zip(DESIGN, ((2.0, 30.0), (1.0, 15.0)), strict=True):
        b = design.get(name, {})
        lo, hi = b.get("lower", default[0]), b.get("upper", default[1])
        spec = FIELDS[name]
        if (isinstance(lo, bool) or isinstance(hi, bool) or not isinstance(lo, int | float)
                or not isinstance(hi, int | float) or not spec.low <= lo < hi <= spec.high):
            raise InputError(f"{where}: [design.{name}] lower = {lo!r}, upper = {hi!r}: allowed {spec.low:g} <= lower "
                             f"< upper <= {spec.high:g} {spec.unit}")
        bounds[name] = (float(lo), float(hi))
    mass_in = data.get("mass_model", {})
    if not isinstance(mass_in, dict) or set(mass_in) - set(MASS_MODEL):
        raise InputError(f"{where}: [mass_model] allowed {', '.join(MASS_MODEL)}")
    mass = {}
    for key, mf in MASS_MODEL.items():
        v = mass_in.get(key, mf.default)
        if isinstance(v, bool) or not isinstance(v, int | float) or not mf.low <= v <= mf.high:
            raise InputError(f"{where}: [mass_model] {key} = {v!r}: allowed {mf.low:g} to {mf.high:g} {mf.unit}")
        mass[key] = float(v)
    swarm_in = data.get("swarm", {})
    if not isinstance(swarm_in, dict) or set(swarm_in) - set(SWARM):
        raise InputError(f"{where}: [swarm] allowed {', '.join(SWARM)}")
    swarm = {}
    for key, (default, lo, hi) in SWARM.items():
        v = swarm_in.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise InputError(f"{where}: [swarm] {key} = {v!r}: allowed an integer {lo} to {hi}")
        swarm[key] = int(v)
    vehicle = data.get("vehicle", "paper")
    return RangeSpec(name=str(data.get("name", path.stem)), description=str(data.get("description", "")),
                     source=where, vehicle_path=None if vehicle == "paper" else str((path.parent / vehicle).resolve()),
                     model=model, cycle=cycle, egress=egress, bounds=bounds, mass=mass, swarm=swarm, **nums)


def range_mission(spec: RangeSpec) -> Any:
    """The required range as a mission: the land cycle repeated to at least ``land_km``, then the crossing."""
    from .mission import Mission
    from .powertrain import load_cycle

    t, v = load_cycle(spec.cycle)
    lap_km = float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t))) / 1e3
    segments: list[dict[str, Any]] = []
    if spec.land_km > 0.0:
        segments.append({"kind": "cycle", "cycle": spec.cycle, "repeats": max(math.ceil(spec.land_km / lap_km), 1)})
    if spec.water_km > 0.0:
        segments.append({"kind": "water", "distance_km": spec.water_km, "speed_kmh": spec.water_speed_kmh})
    return Mission(name=f"{spec.name}_range", description="the required range", source=spec.source,
                   vehicle_path=spec.vehicle_path, model=spec.model, ems="thermostat", repeats=1,
                   segments=tuple(segments))
