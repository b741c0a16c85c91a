"""A sweep as the command line states it, run (or resumed) into its store."""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..outdir import prepare_output_dir
from ..problems import load_problem
from .designs import DESIGNS, MAX_POINTS, PAYLOAD, Factor, grid_design, normalised, point_key, sample_design
from .executors import drain, require_dask
from .point import MODES, RETRYABLE, SUCCESS, PointResult, SweepConfig, run_point
from .progress import Progress
from .store import Store

Task = tuple[SweepConfig, dict[str, float], list[float]]


@dataclass
class SweepSpec:
    """A sweep as the command line states it."""

    config: SweepConfig
    factors: list[Factor]
    design: str = "grid"
    samples: int = 0
    seed: int = 0

    def points(self) -> list[dict[str, float]]:
        """The design's points, neighbours in sequence."""
        if self.design == "grid":
            return grid_design(self.factors)
        return sample_design(self.factors, self.design, self.samples, self.seed)

    def design_meta(self) -> dict[str, Any]:
        """What identifies the design in the store: a folder holds one design only."""
        return {"factors": [f.name for f in self.factors], "design": self.design,
                "samples": self.samples if self.design != "grid" else 0,
                "seed": self.seed if self.design != "grid" else 0,
                "ranges": {f.name: [f.low, f.high] for f in self.factors},
                "values": {f.name: list(f.values) for f in self.factors} if self.design == "grid" else {}}

    def validate(self) -> None:
        """Check every point's values before any work starts (one-line errors)."""
        if not self.factors:
            raise InputError("doe: give at least one --vary NAME=START:STOP:COUNT")
        names = [f.name for f in self.factors]
        if len(set(names)) != len(names):
            raise InputError(f"--vary: a parameter is given twice ({', '.join(names)})")
        if PAYLOAD in names and "mass_kg" in names:
            raise InputError(f"--vary: {PAYLOAD} and mass_kg both set the mass; vary one of them")
        fixed = dict(self.config.fixed)
        for name in names:
            if name in fixed:
                raise InputError(f"--set {name}: the parameter is also swept (--vary {name}); give it once")
        if PAYLOAD in names and "mass_kg" in fixed:
            raise InputError(f"--set mass_kg: the mass is curb_mass_kg + the swept {PAYLOAD}; set curb_mass_kg "
                             "instead, or vary mass_kg")
        if self.config.mode not in MODES:
            raise InputError(f"--mode {self.config.mode}: allowed {', '.join(MODES)}")
        if self.design not in DESIGNS:
            raise InputError(f"--design {self.design}: allowed {', '.join(DESIGNS)}")
        if self.design != "grid" and self.samples == 0:
            raise InputError(f"--design {self.design} needs --samples N (1 to {MAX_POINTS})")
        if self.design != "grid" and not 1 <= self.samples <= MAX_POINTS:
            raise InputError(f"--samples {self.samples}: allowed 1 to {MAX_POINTS} for a {self.design} design")
        if self.design == "grid":
            sizes = [len(f.values) for f in self.factors]
            if math.prod(sizes) > MAX_POINTS:
                raise InputError(f"--vary: the grid has {math.prod(sizes):,} points "
                                 f"({' x '.join(map(str, sizes))}): allowed at most {MAX_POINTS:,} in one sweep")
        load_problem(self.config.problem)
        corners = [{f.name: v for f, v in zip(self.factors, combo, strict=True)}
                   for combo in itertools.product(*[(f.low, f.high) for f in self.factors])]
        for c in corners:
            self.config.problem_at(c).vehicle(self.config.vehicle)


@dataclass
class SweepReport:
    """What a sweep did."""

    total: int
    skipped: int
    done: int
    counts: dict[str, int]
    elapsed_s: float
    interrupted: bool = False


def run_sweep(spec: SweepSpec, out: str | Path, workers: int = 1, scheduler: str | None = None,
              dask_local: int | None = None, progress: bool = True,
              on_result: Callable[[PointResult], None] | None = None, retry_failed: bool = False) -> SweepReport:
    """Run (or resume) a sweep into ``out/doe.sqlite``. Points already in the store are skipped (with
    ``retry_failed``, those that failed or timed out are run again); each finished point is committed
    at once. Ctrl-C stops the sweep (``interrupted`` in the report) with every finished point kept and
    nothing recorded for the points it cut short."""
    spec.validate()
    if scheduler or dask_local:
        require_dask()
    out = prepare_output_dir(out)
    store = Store(out / "doe.sqlite")
    try:
        meta = store.meta()
        cfg_key = spec.config.key
        design = spec.design_meta()
        if meta and (meta.get("config_key") != cfg_key or meta.get("factors") != design["factors"]):
            raise InputError(f"{out}: holds a sweep of another problem, model, mode or factors "
                             f"({meta.get('problem')}, {meta.get('mode')}, {', '.join(meta.get('factors', []))}); "
                             "use another --out")
        if meta and "values" in meta and any(meta.get(k) != v for k, v in design.items()):
            raise InputError(f"{out}: holds another design of these factors ({_design_text(meta)}); this command "
                             f"asks for {_design_text(design)}: use another --out, or the first command to resume")
        store.set_meta({"config_key": cfg_key, "problem": spec.config.problem, "model": spec.config.model,
                        "vehicle": spec.config.vehicle, "fixed": dict(spec.config.fixed), "mode": spec.config.mode,
                        "warm_start": spec.config.warm_start, **design})
        points = spec.points()
        done = store.done_keys(RETRYABLE if retry_failed else ())
        seq = {point_key(p): i for i, p in enumerate(points)}
        todo = [p for p in points if point_key(p) not in done]
        tasks: list[Task] = [(spec.config, p, normalised(p, spec.factors).tolist()) for p in todo]
        bar = Progress(len(points), len(points) - len(todo)) if progress else None
        counts: dict[str, int] = {}
        t0 = time.perf_counter()

        def record(res: PointResult) -> None:
            store.add(res, seq[res.key])
            counts[res.status] = counts.get(res.status, 0) + 1
            if bar:
                bar.update(res.status in SUCCESS)
            if on_result:
                on_result(res)

        # warm-started, the points (a nearest-neighbour path already) run in one contiguous stretch per worker:
        # each point's neighbour is then solved in the same process (the start it follows)
        interrupted = drain(run_point, tasks, record, workers, scheduler, dask_local,
                            chains=spec.config.warm_start and spec.config.mode == "optimal")
        return SweepReport(len(points), len(points) - len(todo), sum(counts.values()), counts,
                           time.perf_counter() - t0, interrupted)
    finally:
        store.close()


def _design_text(meta: dict[str, Any]) -> str:
    if meta.get("design") == "grid":
        return "grid " + ", ".join(f"{n}={','.join(f'{v:g}' for v in vals)}" for n, vals in meta["values"].items())
    return (f"{meta.get('design')} of {meta.get('samples')} samples, seed {meta.get('seed')}, "
            + ", ".join(f"{n} {lo:g}:{hi:g}" for n, (lo, hi) in meta["ranges"].items()))
