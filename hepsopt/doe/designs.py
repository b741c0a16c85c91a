"""Factors and designs: what a sweep varies and at which points (grid, Latin hypercube, Sobol)."""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..problems import PROBLEM_FIELDS, check_problem_value
from ..vehicle import FIELDS, check_value

#: a factor that is not a field: the payload, mass = curb mass + payload
PAYLOAD = "payload_kg"
DESIGNS = ("grid", "lhs", "sobol")
#: the most points one sweep may have (a grid's product of counts, a sampling design's samples)
MAX_POINTS = 1_000_000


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
                if count > MAX_POINTS:  # refused before a single value is made
                    raise InputError(f"{where}: COUNT = {count:,}: allowed at most {MAX_POINTS:,} points in one sweep")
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
