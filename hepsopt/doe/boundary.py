"""The feasibility boundary: the least tyre-ground friction to climb, bisected per angle."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import HepsoptError, InputError, SolverError
from ..vehicle import FIELDS
from .designs import Factor, normalised, point_key
from .executors import drain
from .point import SUCCESS, SweepConfig, run_point
from .progress import Progress
from .store import Store, boundary_key
from .sweep import SweepSpec

#: a sampled design's boundary is bisected on this many angles (and group values) across the swept ranges
BOUNDARY_ANGLES = 5
BOUNDARY_GROUPS = 3


def feasible_at(config: SweepConfig, point: dict[str, float], factors: list[Factor] | None = None) -> bool:
    """Whether the problem has a solution at ``point`` (in this process, on the worker's built NLPs). ``factors``:
    the sweep's, whose normalised coordinates the point then takes, so that with ``--warm-start`` it follows the
    nearest point the worker solved, the sweep's points and the bisections' alike (without: the angle over 45 deg
    and the friction over 1.5)."""
    coords = (normalised(point, factors).tolist() if factors
              else [point["slipway_angle_deg"] / 45.0, point["friction"] / 1.5])
    res = run_point(config, point, coords)
    if res.status == "invalid":
        raise InputError(res.message)
    if res.status in ("failed", "timeout"):
        raise SolverError(f"the solve at {point_key(point)} {res.status}: {res.message}")
    return res.status in SUCCESS


def least_friction(config: SweepConfig, angle: float, group: tuple[str, float] | None, ok: list[float],
                   bad: list[float], sweep_range: tuple[float, float], tol: float = 0.005,
                   factors: list[Factor] | None = None) -> dict[str, Any]:
    """The least tyre-ground friction that lets the vehicle climb at ``angle`` (and ``group``), by bisection:
    one task of a sweep's boundary (in a worker process, on its built NLPs). Never raises for a known failure
    (the row says why it has no value); Ctrl-C raises :class:`KeyboardInterrupt`.

    ``ok``/``bad``: frictions already solved / proven infeasible there; the bracket is the least solved one
    and the greatest infeasible one below it (a solver failure inside it is stepped around: the point a
    tenth of the bracket up or down decides instead); without them it is the swept range ``sweep_range``, widened to
    the friction's allowed range (0.05 to 1.5) where the answer lies outside. ``tol``: the bracket's final width.
    ``factors``: the sweep's (:func:`feasible_at`).
    """
    row = {"slipway_angle_deg": angle, "group_value": group[1] if group else None, "friction_min": None,
           "status": "", "evaluations": 0}
    try:
        out = _bisect(config, angle, group, sorted(ok), sorted(bad), sweep_range, tol, row, factors)
    except HepsoptError as exc:
        return {**row, "status": f"not found: {exc}"}
    above = [b for b in bad if out["friction_min"] is not None and b > out["friction_min"]]
    if above:  # the bisection assumes that more friction never hurts: say where the sweep shows otherwise
        out["status"] += (f"; infeasible again at mu = {', '.join(f'{b:g}' for b in sorted(above))} "
                          "(feasibility is not monotone in friction here)")
    return out


def _bisect(config: SweepConfig, angle: float, group: tuple[str, float] | None, ok: list[float], bad: list[float],
            sweep_range: tuple[float, float], tol: float, row: dict[str, Any], factors: list[Factor] | None = None
            ) -> dict[str, Any]:
    spec = FIELDS["friction"]
    base = {"slipway_angle_deg": angle}
    if group is not None:
        base[group[0]] = group[1]

    def feasible(mu: float) -> bool:
        row["evaluations"] += 1
        return feasible_at(config, {**base, "friction": mu}, factors)

    hi = ok[0] if ok else None
    lo = max((b for b in bad if hi is None or b < hi), default=None)
    if hi is None:
        for mu in dict.fromkeys((sweep_range[1], spec.high)):
            if lo is not None and mu <= lo:
                continue
            if feasible(mu):
                hi = mu
                break
            lo = mu
        if hi is None:
            return {**row, "status": f"infeasible at every friction up to {spec.high:g}"}
    if lo is None:
        for mu in dict.fromkeys((sweep_range[0], spec.low)):
            if mu >= hi:
                continue
            if not feasible(mu):
                lo = mu
                break
            hi = mu
        if lo is None:
            return {**row, "friction_min": hi, "status": f"feasible down to the lowest allowed friction {spec.low:g}"}
    skipped: list[float] = []
    while hi - lo > tol:
        # IPOPT can fail at a friction on the knife-edge of feasibility (Error_In_Step_Computation at
        # 10 deg, mu = 0.2692708 on min_time_egress, where 0.2692708 +- 1e-13 solves): decide by a
        # neighbouring friction inside the bracket instead, and say so
        for shift in (0.5, 0.6, 0.4):
            mid = lo + shift * (hi - lo)
            try:
                verdict = feasible(mid)
                break
            except SolverError:
                skipped.append(mid)
        else:
            raise SolverError(f"the solver failed at mu = {', '.join(f'{m:.6g}' for m in skipped[-3:])}")
        if verdict:
            hi = mid
        else:
            lo = mid
    note = f"; solver failure skipped at mu = {', '.join(f'{m:.6g}' for m in skipped)}" if skipped else ""
    return {**row, "friction_min": hi, "status": f"bisection to {tol:g}{note}"}


def group_bins(low: float, high: float) -> list[tuple[float, float, float]]:
    """A sampled design's third factor in :data:`BOUNDARY_GROUPS` equal bins: (from, to, centre) each; the
    boundary is bisected at the centres and the maps draw one panel a bin."""
    width = (high - low) / BOUNDARY_GROUPS
    return [(low + i * width, low + (i + 1) * width, float(f"{low + (i + 0.5) * width:.6g}"))
            for i in range(BOUNDARY_GROUPS)]


def boundary_plan(spec: SweepSpec) -> list[tuple[float, tuple[str, float] | None]]:
    """The (angle, group) pairs the boundary is bisected at: a grid's own angles (and values of its third
    factor); for a sampled design a small grid over the swept ranges (:data:`BOUNDARY_ANGLES` angles,
    :data:`BOUNDARY_GROUPS` bin centres of the third factor), not one bisection per sample. Empty when
    the sweep does not vary both the angle and the friction, or varies more than three factors."""
    by_name = {f.name: f for f in spec.factors}
    if "slipway_angle_deg" not in by_name or "friction" not in by_name or len(by_name) > 3:
        return []
    other = next((f for n, f in by_name.items() if n not in ("slipway_angle_deg", "friction")), None)
    angle = by_name["slipway_angle_deg"]
    if spec.design == "grid":
        angles = sorted(angle.values)
        groups = sorted(other.values) if other else []
    else:
        angles = [float(f"{a:.6g}") for a in np.linspace(angle.low, angle.high, BOUNDARY_ANGLES)]
        groups = [centre for _, _, centre in group_bins(other.low, other.high)] if other else []
    pairs: list[tuple[float, tuple[str, float] | None]] = []
    for g in (groups or [None]):
        pairs += [(a, (other.name, g) if other is not None and g is not None else None) for a in angles]
    return pairs


def compute_boundary(spec: SweepSpec, out: str | Path, workers: int = 1, scheduler: str | None = None,
                     dask_local: int | None = None, progress: bool = True, retry_failed: bool = False
                     ) -> tuple[list[dict[str, Any]], bool]:
    """The feasibility boundary of a finished sweep (least friction per angle and value of a third factor),
    its bisections run in parallel like the points and each stored as it finishes; bisections already in
    the store are reused, but for those that found no boundary (a failed or timed-out solve) with
    ``retry_failed`` (``--retry-failed``, as for the points). Returns (the boundary rows of
    :func:`boundary_plan`, interrupted)."""
    store = Store(Path(out) / "doe.sqlite")
    try:
        rows = store.rows()
        plan = boundary_plan(spec)
        if not plan:
            return [], False
        friction = next(f for f in spec.factors if f.name == "friction")
        stored = {b["key"]: b for b in store.boundary()}
        tasks = []
        for angle, group in plan:
            known = stored.get(boundary_key(angle, group[1] if group else None))
            if known is not None and not (retry_failed and str(known["status"]).startswith("not found")):
                continue
            here = [r for r in rows if math.isclose(r["slipway_angle_deg"], angle)
                    and (group is None or math.isclose(r[group[0]], group[1]))]
            ok = [r["friction"] for r in here if r["status"] in SUCCESS]
            bad = [r["friction"] for r in here if r["status"] == "infeasible"]
            tasks.append((spec.config, angle, group, ok, bad, (friction.low, friction.high), 0.005, spec.factors))
        bar = Progress(len(plan), len(plan) - len(tasks), noun="boundary bisections", bad="not found") \
            if progress and tasks else None

        def record(row: dict[str, Any]) -> None:
            store.add_boundary(row)
            if bar:
                bar.update(row["friction_min"] is not None)

        interrupted = drain(least_friction, tasks, record, workers, scheduler, dask_local)
        stored = {b["key"]: b for b in store.boundary()}
        keys = [boundary_key(a, g[1] if g else None) for a, g in plan]
        return [stored[k] for k in keys if k in stored], interrupted
    finally:
        store.close()
