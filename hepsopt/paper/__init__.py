"""Reproducing the paper: its scenarios replayed forward, its tables compared, its parameters fitted, its figures.

Modules, each importing only those above it: :mod:`~hepsopt.paper.replay` (the paper's scenarios, its control
laws and its reported numbers), :mod:`~hepsopt.paper.calibrate` (the fit of the parameters the paper leaves out),
:mod:`~hepsopt.paper.report` (the comparison tables and trajectories written) and :mod:`~hepsopt.paper.plots`
(its figures, laid out like the paper's).
"""

from .replay import (
                     ANGLES_DEG,
                     KMH,
                     MASSES_KG,
                     SCENARIOS,
                     TRANSITION_END_M,
                     TRANSITION_U0_M_S,
                     ReplayResult,
                     acceleration,
                     comparison_rows,
                     grade_top_speed,
                     max_grade,
                     replay_gradeability,
                     replay_land,
                     replay_paper,
                     replay_transition,
                     replay_water,
                     reported_numbers,
                     summary,
                     top_speed,
                     transition_law,
)

__all__ = ["ANGLES_DEG", "KMH", "MASSES_KG", "SCENARIOS", "TRANSITION_END_M", "TRANSITION_U0_M_S", "ReplayResult",
           "acceleration", "comparison_rows", "grade_top_speed", "max_grade", "replay_gradeability", "replay_land",
           "replay_paper", "replay_transition", "replay_water", "reported_numbers", "summary", "top_speed",
           "transition_law"]
