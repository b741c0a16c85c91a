"""What a sizing writes: ``design.toml``, ``sizing.json``, a summary and figures (kW, rpm, km/h here only)."""

from __future__ import annotations

import json
import math
import platform
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import scipy

from ..outdir import json_number, write_text
from ..physics import thermal
from ..vehicle import FIELDS
from .result import SizingResult
from .sizer import design_vehicle_toml
from .spec import LOW_GEAR, SizingSpec

_UNITS = {"motor_mass": "kg", "rated_power": "kW", "weighted": "kg + weighted s"}


def _unit(name: str) -> str:
    return FIELDS[name].unit if name in FIELDS else "-"


def sizing_dict(res: SizingResult, spec: SizingSpec, model: str) -> dict[str, Any]:
    """Everything about a sizing as JSON-ready data."""
    from .. import __version__

    return {
        "status": res.status, "objective": json_number(res.objective), "objective_kind": res.objective_name,
        "objective_unit": _UNITS[res.objective_name], "motor_mass_kg": json_number(res.motor_mass_kg),
        "drivetrain": res.drivetrain, "drivetrain_mass_kg": json_number(res.drivetrain_mass_kg), "motors": res.motors,
        "design": {n: {"value": v, "unit": _unit(n), "lower": b.lower, "upper": b.upper,
                       "at_bound": "lower" if abs(v - b.lower) <= 1e-6 * max(abs(b.lower), 1.0) else
                       "upper" if abs(v - b.upper) <= 1e-6 * max(abs(b.upper), 1.0) else ""}
                   for (n, v), b in zip(res.design.items(), spec.design, strict=False)},
        "requirements": [{k: json_number(v) for k, v in r.as_dict().items()} for r in res.requirements],
        "verification": {k: json_number(v) if not isinstance(v, dict) else {kk: json_number(vv) for kk, vv in v.items()}
                         for k, v in res.verification.items()},
        "grid_check": {k: json_number(v) for k, v in res.grid.items()} if res.grid else {},
        "warm_start": res.warm_start, "pareto": res.pareto, "diagnosis": res.diagnosis, "timing": res.timing,
        "iterations": res.iterations,
        "linear_solver": {"codesign": res.solver,
                          "resolves": {name: r.solver for name, r in res.resolves.items()}},
        "mass_model": spec.mass_model, "two_speed": spec.two_speed, "model": model,
        "sizing": {"name": spec.name, "source": spec.source},
        "versions": {"hepsopt": __version__, "casadi": ca.__version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "python": platform.python_version()},
    }


def write_sizing(res: SizingResult, spec: SizingSpec, model: str, out: Path) -> list[Path]:
    """``sizing.json`` and, with a design, ``design.toml`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    jpath = out / "sizing.json"
    write_text(jpath, json.dumps(sizing_dict(res, spec, model), indent=1, default=json_number))
    paths.append(jpath)
    if res.vehicle is not None:
        tpath = out / "design.toml"
        write_text(tpath, design_vehicle_toml(res, spec))
        paths.append(tpath)
    return paths


def format_summary(res: SizingResult, spec: SizingSpec) -> str:
    """The design, the objective and every requirement with value, limit, margin and binding."""
    lines = [f"sizing {spec.name}: {res.status}, {res.objective_name} = {res.objective:.6g} "
             f"{_UNITS[res.objective_name]} (motor {res.motor_mass_kg:.3f} kg; the packaged motor "
             f"{res.packaged_motor_mass_kg:.3f} kg)"]
    if len(res.motors) > 1:
        lines.append(f"drivetrain {res.drivetrain}: {res.drivetrain_mass_kg:.3f} kg (" + ", ".join(
            f"{name.replace('_', ' ')} {m['mass_kg']:.3f} kg" for name, m in res.motors.items())
            + f", {len(res.motors)} inverters)")
    lines.append("design:")
    for b in spec.design:
        v = res.design[b.name]
        at = " (at its upper bound)" if abs(v - b.upper) <= 1e-6 * max(abs(b.upper), 1.0) else (
            " (at its lower bound)" if abs(v - b.lower) <= 1e-6 * max(abs(b.lower), 1.0) else "")
        lines.append(f"  {b.name:<24} {v:>12.6g} {b.unit:<5} [{b.lower:g}, {b.upper:g}]{at}")
    lines.append(f"  {'requirement':<20} {'value':>11} {'limit':>9} {'unit':<5} {'margin':>9}  binds  check")
    for r in res.requirements:
        lim = f"{r.limit:g}" if math.isfinite(r.limit) else "-"
        sense = ">=" if r.sense == "min" else "<="
        margin = f"{100 * r.margin:>8.3f}%" if math.isfinite(r.margin) else f"{'-':>9}"
        lines.append(f"  {r.name:<20} {r.value:>11.6g} {sense}{lim:>7} {r.unit:<5} {margin}  "
                     f"{'yes' if r.binding else 'no ':<5}  {r.check}")
    g = res.grid
    if g:
        best = g["best_objective"]
        lines.append(f"grid check over {' x '.join(g['variables'])} ({g['of']} designs, the others as "
                     f"sized): best feasible {best:.6g} after {g['evaluated']} of {g['of']} designs in order of "
                     f"objective; the sized design is {'no worse' if g['sized_no_worse'] else 'WORSE'}")
        if g["best_design"]:
            lines.append("  best feasible grid design: " + ", ".join(f"{k} = {v:.5g}" for k, v in
                                                                    g["best_design"].items()))
        if g["infeasible_by"]:
            lines.append("  grid designs of lower objective fail: " + ", ".join(
                f"{k} ({v})" for k, v in g["infeasible_by"].items()))
    return "\n".join(lines)


def plot_sizing(res: SizingResult, spec: SizingSpec, sizer: Any, out: Path) -> list[Path]:
    """The transient scenarios against the sized envelope, the torque-speed plane with every scenario's
    operating points, and the Pareto front (when traced)."""
    from ..egress.plots import motor_speed
    from ..figures import decorate, plt, save

    paths = []
    veh = res.vehicle
    assert veh is not None
    t_max, p_peak, p_rated = veh.max_torque_nm, veh.peak_power_kw, veh.rated_power_kw
    n = max(len(res.resolves), 1)
    fig, axes = plt.subplots(2, n, figsize=(5.5 * n, 7.5), squeeze=False)
    for k, (name, r) in enumerate(res.resolves.items()):
        a, b = axes[0, k], axes[1, k]
        c = b.twinx()
        for ph, o in zip(r.solution.phases, r.outputs, strict=True):
            a.plot(o["s"], 3.6 * o["v"], label=ph.name)
            b.plot(o["t"], o["T_motor"], label=f"{ph.name}: torque")
            c.plot(o["t"], o["P_shaft"] / 1e3, ls="--", lw=1.0, label=f"{ph.name}: power")
        b.axhline(t_max, color="k", lw=0.8, label=f"T_max {t_max:.1f} N*m")
        c.axhline(p_peak, color="k", ls="--", lw=0.8, label=f"peak {p_peak:.2f} kW")
        c.axhline(p_rated, color="0.5", ls=":", lw=0.8, label=f"continuous {p_rated:.2f} kW")
        b.set_ylim(0, 1.25 * t_max)
        c.set_ylim(0, 1.25 * p_peak)
        a.set(xlabel="s (m)", ylabel="speed (km/h)", title=f"{name}: {r.final_time_s:.3f} s (re-solved)")
        b.set(xlabel="t (s)", ylabel="motor torque (N*m, solid)", title=f"{name}: motor against the sized envelope")
        c.set_ylabel("shaft power (kW, dashed)")
        decorate(a, b, fontsize=7)
        c.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{spec.name}: the transient requirements at the sized design")
    paths.append(save(fig, out / "scenarios.png"))

    fig, ax = plt.subplots(figsize=(8, 5))
    w_max = veh.max_speed_rad_s
    w = np.linspace(1.0, w_max, 400)
    rpm = w * 60.0 / (2.0 * np.pi)
    ax.plot(rpm, np.minimum(t_max, 1e3 * p_peak / w), color="k", label=f"peak envelope ({p_peak:.2f} kW)")
    if sizer.options.motor_thermal == "winding":
        # the thermal network's: where the steady winding temperature meets its limit (within the envelope)
        cont = np.minimum(np.minimum(t_max, 1e3 * p_peak / w),
                          [float(thermal.continuous_torque(float(wi), veh)) for wi in w])
        ax.plot(rpm, cont, color="0.4", ls="--", label=f"continuous (thermal; rating {p_rated:.2f} kW at the corner)")
    else:
        ax.plot(rpm, np.minimum(t_max, 1e3 * p_rated / w), color="0.4", ls="--",
                label=f"continuous ({p_rated:.2f} kW)")
    ax.axvline(w_max * 60 / (2 * np.pi), color="k", lw=0.8, ls=":", label="max motor speed")
    for name, r in res.resolves.items():
        for ph, o in zip(r.solution.phases, r.outputs, strict=True):
            ax.plot(motor_speed(ph.name, o) * 60 / (2 * np.pi), o["T_motor"], lw=2.0, label=f"{name}: {ph.name}")
    for name, (omega, torque) in sizer.operating_points(np.array(list(res.design.values()))).items():
        ax.plot([omega * 60 / (2 * np.pi)], [torque], "o", ms=7, label=name)
    ax.set(xlabel="motor speed (rpm)", ylabel="motor torque (N*m)", title=f"{spec.name}: torque-speed plane",
           ylim=(0, 1.15 * t_max))
    decorate(ax, fontsize=7)
    paths.append(save(fig, out / "torque_speed.png"))

    if res.pareto:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        ok = [p for p in res.pareto if p["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
        ax.plot([p["time_s"] for p in ok], [p["motor_mass_kg"] for p in ok], "o-")
        ax.set(xlabel=f"{spec.pareto_requirement} time (s)", ylabel="motor mass (kg)",
               title=f"{spec.name}: Pareto front (epsilon-constraint)")
        ax.grid(alpha=0.3)
        paths.append(save(fig, out / "pareto.png"))
    return paths


__all__ = ["LOW_GEAR", "format_summary", "plot_sizing", "sizing_dict", "write_sizing"]
