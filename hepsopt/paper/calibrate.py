"""Identify the parameters the paper does not print, by least squares against its reported numbers.

Three groups, fitted in order because each depends on the one before: the transition (driveline
efficiency and the toe-draft law, against Tables 2-6), the land phase (peak power, torque cap,
rolling coefficient, drag area, against the 0-15 and 0-60 km/h times, peak accelerations and top
speed) and the water phase (effective thrust factor and propeller reduction, against the water
numbers). Residuals are relative errors; every evaluation is a full forward simulation in the
paper-as-implemented model. scipy's trust-region reflective least squares keeps each parameter
inside physically plausible bounds; where a group has agreed tolerances (the transition tables), a
Nelder-Mead stage from the least-squares optimum then minimises the worst tolerance use.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, minimize

from ..outdir import write_text
from ..physics.options import CONSISTENT, PAPER, ModelOptions
from ..vehicle import Vehicle, vehicle_to_toml
from . import replay


@dataclass(frozen=True)
class CalibrationGroup:
    """Parameters fitted together against a set of reported quantities."""

    name: str
    parameters: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    run: Callable[[Vehicle, ModelOptions], replay.ReplayResult]
    targets: tuple[str, ...]
    excluded: tuple[tuple[str, str], ...] = ()
    weights: tuple[tuple[str, float], ...] = ()
    #: the agreed tolerances, (prefix, "max" | "mean", tolerance) of the relative errors: after the least
    #: squares, the worst tolerance use (the largest statistic / tolerance) is minimised
    criteria: tuple[tuple[str, str, float], ...] = ()
    #: the model the group is fitted in (None: the one ``calibrate`` is given, the paper as implemented)
    options: ModelOptions | None = None
    #: the ``--group`` name that selects it (default: its own name)
    family: str = ""

    @property
    def selector(self) -> str:
        """The name ``calibrate --group`` knows the group by."""
        return self.family or self.name

    def weight(self, quantity: str) -> float:
        """Weight of a target's residual: the first matching prefix, else 1."""
        return next((w for prefix, w in self.weights if quantity.startswith(prefix)), 1.0)


def _transition_targets() -> tuple[str, ...]:
    return tuple(q for q in replay.reported_numbers() if q.split(".")[0] in replay.TABLES)


GROUPS: tuple[CalibrationGroup, ...] = (
    CalibrationGroup(
        "transition", ("driveline_efficiency", "paper_toe_draft_m", "paper_toe_draft_mass_exponent",
                       "paper_toe_draft_angle_exponent", "paper_inertia_factor"),
        ((0.8, 1.0), (0.3, 1.0), (-1.0, 1.5), (-0.5, 2.0), (0.9, 1.3)),
        lambda v, o: replay.replay_transition(v, o, rtol=1e-8), _transition_targets(),
        (("transition.t_end.m860.theta20", "the 6.4 s claim: even a constant 0.5 m/s crosses 2.391 m in 4.8 s"),),
        # weights ~ 1 / tolerance: Table 2 within 10 % a cell, Table 6 within 6 %, Tables 3-5 within 3 %
        (("table2", 1.10), ("table6", 1.67), ("table3", 3.33), ("table4", 3.33), ("table5", 3.33)),
        # the agreed tolerances, then the largest error per table an independent reconstruction reached
        # (REPRODUCTION.md sec. 3): the minimax stage minimises the worst use of all of them
        (("table2", "max", 0.10), ("table6", "max", 0.06), ("table3", "mean", 0.03), ("table4", "mean", 0.03),
         ("table5", "mean", 0.03), ("table2", "max", 0.090), ("table3", "max", 0.032), ("table4", "max", 0.018),
         ("table5", "max", 0.016), ("table6", "max", 0.053)),
    ),
    CalibrationGroup(
        "land", ("peak_power_kw", "max_torque_nm", "rolling_coefficient", "drag_area_m2"),
        ((7.5, 15.0), (30.0, 120.0), (0.008, 0.04), (0.8, 2.5)),
        lambda v, o: replay.replay_land(v, o),
        tuple(f"land.{q}.{replay._mkey(m)}" for q in ("t_0_60", "t_0_15") for m in replay.MASSES_KG)
        + ("land.a_peak.m860", "land.a_peak.m665", "land.v_top.m860", "land.d_0_60.m860"),
        (("land.d_0_60.m665", "'nearly 400 m' at 25 % load contradicts a shorter time at an equal top speed"),),
    ),
    CalibrationGroup(
        "water", ("paper_water_thrust_factor", "propeller_gear_ratio"),
        ((0.02, 2.0), (0.3, 10.0)),
        lambda v, o: replay.replay_water(v, o),
        tuple(f"water.v_top.{replay._mkey(m)}" for m in replay.MASSES_KG)
        + tuple(f"water.t_top.{replay._mkey(m)}" for m in replay.MASSES_KG)
        + ("water.t_0_6.m860", "water.t_0_6.m665"),
        (("water.d_top.m860", "43 m in 11 s needs more than the 26.6 m possible at <= 8.7 km/h"),),
        (("water.v_top", 10.0),),
    ),
    CalibrationGroup(
        # the consistent model's water resistance: the bluff drag that gives the paper's 8.7 km/h at full load
        # on the motor's rated (continuous) power; the peak power then gives the top speed the replay reports
        "water_bluff", ("bluff_drag_coefficient",), ((0.05, 3.0),),
        lambda v, o: replay.replay_water(v.replace(peak_power_kw=v.rated_power_kw), o, masses=(860.0,)),
        ("water.v_top.m860",), options=CONSISTENT, family="water",
    ),
)


@dataclass
class GroupFit:
    """Outcome of one group's fit."""

    name: str
    parameters: dict[str, float]
    rms_rel_error: float
    max_rel_error: float
    evaluations: int
    tolerance_use: float = float("nan")


def residuals(group: CalibrationGroup, vehicle: Vehicle, options: ModelOptions,
              reference: dict[str, float]) -> np.ndarray:
    """Relative errors of the group's targets against ``reference`` (NaN -> 1, a missed event)."""
    numbers = group.run(vehicle, options).numbers
    out = []
    for q in group.targets:
        value = numbers.get(q, float("nan"))
        rel = (value - reference[q]) / reference[q] if math.isfinite(value) else 1.0
        out.append(group.weight(q) * rel)
    return np.array(out)


def tolerance_use(group: CalibrationGroup, rel: dict[str, float]) -> float:
    """The worst use of the group's agreed tolerances: max over its criteria of statistic / tolerance
    (<= 1: every criterion met); NaN without criteria."""
    uses = []
    for prefix, stat, tol in group.criteria:
        errs = [abs(e) for q, e in rel.items() if q.startswith(prefix)]
        if errs:
            uses.append((max(errs) if stat == "max" else float(np.mean(errs))) / tol)
    return max(uses) if uses else float("nan")


def fit_group(group: CalibrationGroup, vehicle: Vehicle, options: ModelOptions = PAPER,
              reference: dict[str, float] | None = None, verbose: bool = False) -> tuple[Vehicle, GroupFit]:
    """Least-squares fit of one group, starting from the vehicle's current values (clipped to bounds)."""
    if reference is None:
        reference = {q: val for q, (_, val, _) in replay.reported_numbers().items()}
    lo = np.array([b[0] for b in group.bounds])
    hi = np.array([b[1] for b in group.bounds])
    x0 = np.clip([float(getattr(vehicle, n)) for n in group.parameters], lo + 1e-9, hi - 1e-9)
    count = [0]

    def f(x: np.ndarray) -> np.ndarray:
        count[0] += 1
        veh = vehicle.replace(**{n: float(xi) for n, xi in zip(group.parameters, x, strict=True)})
        r = residuals(group, veh, options, reference)
        if verbose:
            print(f"  {group.name} #{count[0]}: rms {np.sqrt(np.mean(r**2)):.4f}  x = {np.round(x, 5)}")
        return r

    sol = least_squares(f, x0, bounds=(lo, hi), x_scale=np.maximum(np.abs(x0), 1e-2), diff_step=1e-5,
                        xtol=1e-10, ftol=1e-10, max_nfev=80)
    x = sol.x
    weights = np.array([group.weight(q) for q in group.targets])

    def use(x: np.ndarray) -> float:
        r = f(np.clip(x, lo, hi)) / weights
        return tolerance_use(group, dict(zip(group.targets, r, strict=True)))
    if group.criteria:
        # minimax: the worst tolerance use is not smooth (a max of absolute values), so Nelder-Mead from the
        # least-squares optimum, on parameters scaled by their ranges
        span = hi - lo
        mm = minimize(lambda z: use(lo + z * span), (x - lo) / span, method="Nelder-Mead",
                      bounds=[(0.0, 1.0)] * x.size,
                      options={"xatol": 1e-7, "fatol": 1e-6, "maxfev": 160})
        x_mm = lo + mm.x * span
        if mm.fun < use(x):
            x = x_mm
    fitted = vehicle.replace(**{n: float(xi) for n, xi in zip(group.parameters, x, strict=True)})
    r = f(x) / weights
    return fitted, GroupFit(group.name, dict(zip(group.parameters, map(float, x), strict=True)),
                            float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), count[0],
                            tolerance_use(group, dict(zip(group.targets, r, strict=True))))


def calibrate(vehicle: Vehicle, options: ModelOptions = PAPER, groups: tuple[str, ...] | None = None,
              verbose: bool = False) -> tuple[Vehicle, list[GroupFit]]:
    """Fit the chosen groups (default all, in order) and return the calibrated vehicle and the fits."""
    fits = []
    for group in GROUPS:
        if groups is not None and group.selector not in groups:
            continue
        vehicle, fit = fit_group(group, vehicle, group.options or options, verbose=verbose)
        fits.append(fit)
    return vehicle, fits


def write_vehicle(vehicle: Vehicle, fits: list[GroupFit], path: Path) -> None:
    """Write the calibrated vehicle TOML with a header that records the fit quality."""
    header = ["The paper's vehicle (Nguyen et al. 2026, Table 1) with the parameters it does not print.",
              "Units are in the names, provenance in the comments. Written by `python -m hepsopt calibrate`:"]
    for fit in fits:
        use = f", worst tolerance use {fit.tolerance_use:.3f}" if math.isfinite(fit.tolerance_use) else ""
        header.append(f"  {fit.name}: rms rel. error {fit.rms_rel_error:.4f}, max {fit.max_rel_error:.4f}{use}, "
                      f"{fit.evaluations} simulations-sets; fitted {', '.join(fit.parameters)}")
    for group in GROUPS:
        for q, why in group.excluded:
            header.append(f"  not fitted: {q}: {why}")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, vehicle_to_toml(vehicle, "\n".join(header)))
