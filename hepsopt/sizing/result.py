"""What a sizing returns: each requirement's value, limit and margin, and the result with its design, checks
and timings; the constants the sizer's parts share."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..egress import SolveResult
from ..ocp.codesign import CoDesignResult
from ..vehicle import Vehicle

_KMH = 1.0 / 3.6
#: weight of each transient scenario's time (relative to its own scale) in the objective: picks, among
#: the designs of equal objective, the trajectories (and designs) that are fastest
TIE_BREAK = 1e-3
#: a requirement binds when its relative margin is at most this
BINDING_MARGIN = 1e-3
_FORCE, _OMEGA, _TORQUE_ROW, _POWER_ROW = 1.0e3, 1.0e3, 10.0, 1.0e3
_IPOPT = {"max_iter": 3000, "tol": 1e-9}


@dataclass
class RequirementResult:
    """A requirement's value at the sized design, its limit and relative margin (>= 0: met)."""

    name: str
    kind: str
    value: float
    limit: float
    unit: str
    margin: float
    binding: bool
    sense: str
    nlp_value: float = float("nan")
    check: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return dataclasses.asdict(self)


@dataclass
class SizingResult:
    """Everything a sizing produced."""

    status: str
    objective: float
    objective_name: str
    design: dict[str, float]
    requirements: list[RequirementResult]
    verification: dict[str, Any]
    timing: dict[str, float]
    iterations: int
    vehicle: Vehicle | None = None
    resolves: dict[str, SolveResult] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)
    pareto: list[dict[str, Any]] = field(default_factory=list)
    diagnosis: str = ""
    motor_mass_kg: float = float("nan")
    #: the packaged vehicle's motor by the same mass model (kg)
    packaged_motor_mass_kg: float = float("nan")
    #: the topology sized (``drivetrain`` model option) and its mass: the motors, their inverters and, with one
    #: motor, the propeller's power take-off (kg; :meth:`Sizer.drivetrain_mass`)
    drivetrain: str = ""
    drivetrain_mass_kg: float = float("nan")
    #: per machine: its mass (kg), peak torque (N*m), rated and peak power (kW)
    motors: dict[str, dict[str, float]] = field(default_factory=dict)
    codesign: CoDesignResult | None = None
    #: the co-design rounds' linear solvers and retries (:func:`hepsopt.ocp.linear_solver.record`, one
    #: "pass" a round); each re-solve's own record is in ``resolves``
    solver: dict[str, Any] = field(default_factory=dict)
    #: ``size --warm-start``: the front's points from their neighbour's multipliers, the grid's solves followed
    warm_start: bool = False
