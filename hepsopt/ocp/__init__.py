"""Direct collocation of multiphase optimal control problems (knows phases, never a vehicle).

``collocation``: Legendre-Gauss-Radau schemes and polynomial interpolation; ``multiphase``: phases,
linkages and an objective transcribed into one parametric, re-solvable IPOPT NLP; ``refine``: the
collocation error and mesh refinement; ``solution``: the solved trajectories.
"""
