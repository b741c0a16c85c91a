"""Design of experiments: a problem solved (or replayed) at many vehicle and problem parameter values.

A sweep is a :class:`SweepConfig` (problem, model, vehicle, fixed values, mode) and a list of points
from a design (:func:`grid_design`, :func:`sample_design`) over :class:`Factor` s, any numeric
vehicle or problem parameter by its TOML name (units in the names), plus ``payload_kg`` (the mass
above the curb mass). Points are ordered so that neighbours follow each other
(:func:`order_points`); every worker process builds the parametric NLPs once (one per mesh shape
its refinements meet) and re-solves them at each point it is given, from the full-envelope law like a
single solve, or (``warm_start``) from the nearest point it has already solved. The same task
function (:func:`run_point`, parameters in, numbers out: never a CasADi object) runs in this process,
in a pool of processes or on a Dask cluster. Every finished point goes at once into a SQLite store
(:class:`Store`) in the output folder; re-running the sweep skips the points already there.


One concern a module: :mod:`.designs` (factors and designs), :mod:`.point` (the configuration and the
task a worker runs), :mod:`.store` (SQLite), :mod:`.executors` (this process, a process pool, Dask),
:mod:`.progress`, :mod:`.sweep` (run or resume) and :mod:`.boundary` (the feasibility boundary).
"""

from .boundary import (
    BOUNDARY_ANGLES,
    BOUNDARY_GROUPS,
    boundary_plan,
    compute_boundary,
    feasible_at,
    group_bins,
    least_friction,
)
from .designs import (
    DESIGNS,
    PAYLOAD,
    Factor,
    grid_design,
    normalised,
    order_points,
    parse_vary,
    point_key,
    sample_design,
)
from .executors import drain, execute, require_dask
from .point import (
    METRICS,
    MODES,
    RETRYABLE,
    SUCCESS,
    WARM_CACHE,
    PointResult,
    SweepConfig,
    replay_metrics,
    run_point,
    solve_metrics,
)
from .progress import Progress
from .store import Store, boundary_key
from .sweep import SweepReport, SweepSpec, Task, run_sweep

__all__ = ["BOUNDARY_ANGLES", "BOUNDARY_GROUPS", "DESIGNS", "METRICS", "MODES", "PAYLOAD", "RETRYABLE", "SUCCESS",
           "WARM_CACHE", "Factor", "PointResult", "Progress", "Store", "SweepConfig", "SweepReport",
           "SweepSpec", "Task", "boundary_key", "boundary_plan", "compute_boundary", "drain", "execute", "feasible_at",
           "grid_design", "group_bins", "least_friction", "normalised", "order_points", "parse_vary", "point_key",
           "replay_metrics", "require_dask", "run_point", "run_sweep", "sample_design", "solve_metrics"]
