"""Which drivetrain is lighter for the same requirements: one motor with a propeller power take-off, or two motors.

A sizing file with ``compare_drivetrains = ["single_motor", "two_motors"]`` is sized once per topology (the
``drivetrain`` model option), each by the ordinary co-design sizer (:class:`hepsopt.sizing.Sizer`: its own design,
verified by re-solves and simulation, checked on its grid), and the topologies are compared by their drivetrain
mass (:meth:`hepsopt.sizing.Sizer.drivetrain_mass`: the motors, an inverter each and, with one motor, the
propeller's power take-off). The answer depends on the mass model's parts, so the comparison also states the
power take-off's mass at which the two would weigh the same (first order: the designs as sized).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from ..outdir import json_number
from .result import SizingResult
from .sizer import Sizer
from .spec import SizingSpec


@dataclass
class DrivetrainComparison:
    """The sizings of each topology and which is lighter."""

    spec: SizingSpec
    results: dict[str, SizingResult]
    sizers: dict[str, Sizer] = field(default_factory=dict)

    @property
    def sized(self) -> dict[str, SizingResult]:
        """The topologies whose sizing is optimal."""
        return {k: r for k, r in self.results.items() if r.status == "optimal"}

    @property
    def lighter(self) -> str:
        """The topology of the least drivetrain mass among the optimal ones ("" when none is)."""
        ok = self.sized
        return min(ok, key=lambda k: ok[k].drivetrain_mass_kg) if ok else ""

    def break_even_pto_kg(self) -> float:
        """The power take-off mass (kg) at which one motor and two weigh the same, the designs as sized (NaN unless
        both are sized): above it two motors are lighter."""
        one = next((r for k, r in self.sized.items() if k != "two_motors"), None)
        two = self.sized.get("two_motors")
        if one is None or two is None:
            return math.nan
        return self.spec.mass_model["pto_mass_kg"] + two.drivetrain_mass_kg - one.drivetrain_mass_kg

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: per topology its status, drivetrain and motor masses, design and diagnosis; the lighter."""
        rows = {k: {"status": r.status, "drivetrain_mass_kg": json_number(r.drivetrain_mass_kg),
                    "motor_mass_kg": json_number(r.motor_mass_kg), "motors": r.motors, "design": r.design,
                    "all_met": bool(r.verification.get("all_met", False)), "diagnosis": r.diagnosis}
                for k, r in self.results.items()}
        return {"sizing": self.spec.name, "topologies": rows, "lighter": self.lighter,
                "mass_model": dict(self.spec.mass_model),
                "break_even_pto_mass_kg": json_number(self.break_even_pto_kg())}

    def format(self) -> str:
        """The comparison as a few lines of text."""
        lines = [f"drivetrain comparison {self.spec.name}:",
                 f"  {'topology':<14}{'status':<11}{'drivetrain kg':>14}{'motors kg':>11}  machines"]
        for k, r in self.results.items():
            machines = "; ".join(f"{n.replace('_', ' ')} {m['max_torque_nm']:.1f} N*m, {m['rated_power_kw']:.2f}/"
                                 f"{m['peak_power_kw']:.2f} kW, {m['mass_kg']:.2f} kg" for n, m in r.motors.items())
            lines.append(f"  {k:<14}{r.status:<11}{r.drivetrain_mass_kg:>14.3f}{r.motor_mass_kg:>11.3f}  "
                         + (machines or r.diagnosis))
        if self.lighter:
            others = [r.drivetrain_mass_kg for k, r in self.sized.items() if k != self.lighter]
            by = f" by {min(others) - self.results[self.lighter].drivetrain_mass_kg:.2f} kg" if others else ""
            lines.append(f"lighter: {self.lighter}{by}")
        pto = self.break_even_pto_kg()
        if math.isfinite(pto):
            lines.append(f"break-even: two motors are lighter once the power take-off weighs more than {pto:.2f} kg "
                         f"(the mass model says {self.spec.mass_model['pto_mass_kg']:g} kg; inverters "
                         f"{self.spec.mass_model['inverter_mass_kg']:g} kg each)")
        return "\n".join(lines)


def compare_drivetrains(spec: SizingSpec, model: str | None = None, grid: bool = True,
                        progress: Any = None, warm_start: bool = False) -> DrivetrainComparison:
    """Size ``spec`` once per topology of its ``compare_drivetrains`` (each result as :func:`hepsopt.sizing.size`
    gives it; ``warm_start`` as :meth:`Sizer.run`'s) and compare them."""
    say = progress or (lambda _msg: None)
    results: dict[str, SizingResult] = {}
    sizers: dict[str, Sizer] = {}
    for topology in spec.compare_drivetrains:
        one = dataclasses.replace(spec, drivetrain=topology, compare_drivetrains=(), name=f"{spec.name}_{topology}")
        sizers[topology] = Sizer(one, model)
        results[topology] = sizers[topology].run(grid=grid, warm_start=warm_start,
                                                 progress=lambda m, t=topology: say(f"{t}: {m}"))
    return DrivetrainComparison(spec, results, sizers)
