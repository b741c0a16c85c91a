"""Direct collocation of multiphase optimal control problems (knows phases, never a vehicle).

``collocation``: Legendre-Gauss-Radau schemes and polynomial interpolation; ``problem``: phases, meshes, a guess and
a result; ``transcribe``: their collocation; ``ipopt``: the solver runs; ``multiphase``: phases,
linkages and an objective transcribed into one parametric, re-solvable IPOPT NLP; ``derivatives``:
its Jacobian and Hessian assembled from the interval kernels'; ``compiled``: the on-disk cache of the
compiled kernels; ``refine``: the collocation error and mesh refinement; ``solution``: the solved
trajectories.
"""
