"""Run a mission under an EMS: the rules step the powertrain, the optimal EMS solves its schedule first."""

from __future__ import annotations

from ..errors import InputError
from ..physics.options import ModelOptions
from ..vehicle import Vehicle
from .bus import EMS
from .mission import Mission, drive_mission
from .powertrain import Powertrain


def run_mission(mission: Mission, vehicle: Vehicle, options: ModelOptions, ems: str | None = None,
                final_soc: float | None = None) -> Powertrain:
    """Simulate a mission; returns the powertrain (its ``ledger`` holds the energies and the time history).

    ``ems = "optimal"`` solves the optimal energy management (:func:`hepsopt.ems.optimal_mission`) to the
    ``final_soc`` (default: the initial) and returns the replay of its generator schedule (its ``optimal``
    attribute holds the solution)."""
    ems = ems or mission.ems
    if ems == "optimal":
        from .ems import optimal_mission

        return optimal_mission(mission, vehicle, options, final_soc)[0]
    if ems not in EMS:
        raise InputError(f"--ems {ems}: allowed {', '.join(EMS)}")
    return drive_mission(mission, Powertrain(vehicle, options, ems))


