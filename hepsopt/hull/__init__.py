"""The hull from a CAD mesh: its hydrostatics against the coefficient model, the floating position at the vehicle's
mass and the vehicle's hull fields measured on it (:mod:`~hepsopt.hull.analysis`), and what ``hepsopt hull`` writes
(:mod:`~hepsopt.hull.report`). The exact cut itself is physics: :mod:`hepsopt.physics.hull_mesh`."""

from .analysis import HullAnalysis, analyse_hull, paper_hull_path

__all__ = ["HullAnalysis", "analyse_hull", "paper_hull_path"]
