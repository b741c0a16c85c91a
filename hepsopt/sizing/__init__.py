"""Sizing by co-design: the lightest motor, gearing and propeller (or drivetrain) that meet every requirement.

Modules, each importing only those above it: :mod:`~hepsopt.sizing.spec` (the sizing file),
:mod:`~hepsopt.sizing.result` (what a sizing returns), :mod:`~hepsopt.sizing.design`,
:mod:`~hepsopt.sizing.nlp` and :mod:`~hepsopt.sizing.checks` (the design map, the co-design NLP and the checks: the
parts of the sizer), :mod:`~hepsopt.sizing.sizer`
(:class:`Sizer`), :mod:`~hepsopt.sizing.compare` (one motor or two), :mod:`~hepsopt.sizing.report`.
"""

from .compare import DrivetrainComparison, compare_drivetrains
from .result import RequirementResult, SizingResult
from .sizer import Sizer, design_vehicle_toml, size
from .spec import LOW_GEAR, MASS_MODEL, Requirement, SizingSpec, load_sizing

__all__ = ["LOW_GEAR", "MASS_MODEL", "DrivetrainComparison", "Requirement", "RequirementResult", "Sizer",
           "SizingResult", "SizingSpec", "compare_drivetrains", "design_vehicle_toml", "load_sizing", "size"]
