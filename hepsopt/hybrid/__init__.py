"""The series-hybrid powertrain: the DC bus (battery, engine-generator, EMS rules), the vehicle's segments over a
mission, the optimal EMS, the battery and generator sized for a range, and their reports.

Modules, each importing only those above it: :mod:`~hepsopt.hybrid.bus` (the DC bus and the energy ledger),
:mod:`~hepsopt.hybrid.powertrain` (the vehicle on it: cycles, crossings, egresses), :mod:`~hepsopt.hybrid.mission`
(the mission file), :mod:`~hepsopt.hybrid.ems` (the optimal EMS), :mod:`~hepsopt.hybrid.run` (a mission under an
EMS), :mod:`~hepsopt.hybrid.range_spec` (a required range, read) and :mod:`~hepsopt.hybrid.energy_sizing` (battery and
generator for it), :mod:`~hepsopt.hybrid.report` and
:mod:`~hepsopt.hybrid.energy_report` (what they write).
"""

from .bus import EMS, RULES, DCBus, Ledger
from .mission import Mission, drive_mission, load_mission
from .powertrain import CYCLES, Powertrain, load_cycle, mission_summary
from .run import run_mission

__all__ = ["CYCLES", "EMS", "RULES", "DCBus", "Ledger", "Mission", "Powertrain", "drive_mission", "load_cycle",
           "load_mission", "mission_summary", "run_mission"]
