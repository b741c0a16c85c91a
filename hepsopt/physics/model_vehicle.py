"""The vehicle as a model sees it: the fields whose value depends on a model option.

The vehicle's fields are numbers (the NLP's parameter vector); a few options choose between a field the
paper's tables need and a physical value: ``driveline_losses`` (the fitted ``driveline_efficiency`` or gear
parts) and ``water`` (the paper's density and viscosity fields, or the ITTC values of fresh or sea water).
:func:`effective_vehicle` applies them once where a model meets a vehicle (the simulator's phase functions,
the egress phases, the mission powertrain, the sizer); it is idempotent.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .powertrain import driveline_efficiency
from .water import WATER_PROPERTIES


def effective_vehicle(vehicle: Any, options: Any) -> Any:
    """``vehicle`` with ``driveline_efficiency`` per ``options.driveline_losses`` and, unless ``options.water`` is
    ``paper``, ``water_density_kg_m3`` and ``kinematic_viscosity_m2_s`` of that water (floats or CasADi symbols)."""
    changes: dict[str, Any] = {}
    if options.driveline_losses != "fitted":
        changes["driveline_efficiency"] = driveline_efficiency(vehicle, options.driveline_losses)
    if options.water != "paper":
        changes["water_density_kg_m3"], changes["kinematic_viscosity_m2_s"] = WATER_PROPERTIES[options.water]
    return dataclasses.replace(vehicle, **changes) if changes else vehicle
