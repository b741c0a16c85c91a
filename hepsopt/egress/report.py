"""Writing a solved problem: ``solution.json``, ``trajectory.csv`` and the summary table."""

from __future__ import annotations

import csv
import json
import platform
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import scipy

from ..outdir import json_number, open_text, write_text
from ..problems import Problem
from ..vehicle import Vehicle
from .result import SolveResult


def peak_metrics(outputs: list[dict[str, np.ndarray]]) -> dict[str, float | None]:
    """Peak shaft power (W), peak traction use (-, from the second node: at the toe the ratio means
    nothing) and least axle load (N) over the phases' output series (None where no phase has wheels)."""
    traction = [float(np.max(o["traction_use"][1:])) for o in outputs if "traction_use" in o]
    loads = [float(np.min(np.minimum(o["N_front"], o["N_rear"]))) for o in outputs if "N_rear" in o]
    return {"peak_shaft_power_W": max(float(np.max(o["P_shaft"])) for o in outputs),
            "peak_traction_use": max(traction) if traction else None,
            "min_axle_load_N": min(loads) if loads else None}


def limit_warning(entry: dict[str, Any]) -> str:
    """The terminal line of one :func:`hepsopt.egress.limits_exceeded` entry."""
    w = entry["where"]
    s_m = round(w["s_m"], 2) + 0.0  # no "-0.00"
    return (f"hepsopt: warning: {entry['option']} (the model does not enforce it): {entry['limit']} is exceeded by "
            f"up to {entry['excess_N']:.0f} N ({w['phase']}, t = {w['t_s']:.2f} s, s = {s_m:.2f} m; peak use "
            f"{100 * entry['peak_use']:.0f} % of mu*N_rear); a real tyre would slip there")


def summary_rows(res: SolveResult, phase_names: tuple[str, ...]) -> dict[str, Any]:
    """The headline numbers of a solve (SI units, plus km/h for the speed)."""
    return {
        "status": res.status, "objective": res.objective, "final_time_s": res.final_time_s, "energy_J": res.energy_J,
        "final_speed_m_s": float(res.outputs[-1]["v"][-1]),
        "phase_durations_s": {n: ph.duration for n, ph in zip(phase_names, res.solution.phases, strict=True)},
        **peak_metrics(res.outputs), "envelope_time_s": res.envelope_time_s,
        "winding_temperature_max": max(float(np.max(o["theta"])) for o in res.outputs),
        **({"prop_motor_winding_temperature_max": max(float(np.max(o["theta_p"])) for o in res.outputs)}
           if "theta_p" in res.outputs[0] else {}),
        "battery": res.battery,
    }


def solution_dict(res: SolveResult, problem: Problem, vehicle: Vehicle, model: str) -> dict[str, Any]:
    """Everything about a solve as JSON-ready data (SI units); ``limits_exceeded``: see
    :func:`hepsopt.egress.limits_exceeded`."""
    s = summary_rows(res, problem.phases)
    phases = []
    for name, ph, out in zip(problem.phases, res.solution.phases, res.outputs, strict=True):
        phases.append({"name": name, "t_start_s": ph.t_start, "duration_s": ph.duration,
                       "intervals": int(ph.fractions.size), "degree": ph.degree,
                       "mesh_fractions": ph.fractions.tolist(),
                       "trajectory": {k: np.asarray(v, float).tolist() for k, v in out.items()},
                       "controls_at_collocation": {n: ph.u[i].tolist() for i, n in enumerate(ph.control_names)}})
    return {
        "status": res.status, "objective": res.objective, "objective_kind": problem.objective,
        "final_time_s": res.final_time_s, "energy_J": res.energy_J, "final_speed_m_s": s["final_speed_m_s"],
        "peak_shaft_power_W": s["peak_shaft_power_W"], "peak_traction_use": s["peak_traction_use"],
        "winding_temperature_max": s["winding_temperature_max"], "battery": res.battery,
        **{k: s[k] for k in ("prop_motor_winding_temperature_max",) if k in s},
        "min_axle_load_N": s["min_axle_load_N"], "envelope_time_s": json_number(res.envelope_time_s),
        "phases": phases,
        **({"slip_switch": res.extras["split"]} if "split" in res.extras else {}),
        "verification": {k: json_number(v) for k, v in res.verification.items()},
        "validity": res.validity,
        "limits_exceeded": res.limits_exceeded,
        "collocation_error": res.collocation_error,
        "refinement": [{"pass": ps.index, "intervals": ps.intervals, "max_error": ps.max_error,
                        "iterations": ps.iterations, "status": ps.status, "build_s": ps.build_s,
                        "solve_s": ps.solve_s, "corner_intervals": ps.corners,
                        "intervals_over_limits": ps.over_limits, "regularization": ps.regularization,
                        "attempts": ps.attempts} for ps in res.passes],
        "linear_solver": res.solver,
        "timing": res.timing, "iterations": res.iterations, "ipopt_status": res.ipopt_status,
        "problem": {"name": problem.name, "source": problem.source, "phases": list(problem.phases),
                    "objective": problem.objective, "parameters": problem.parameters, "mesh": problem.mesh,
                    "solver": problem.solver, "model_options": _model_overrides(problem)},
        "model": model, "vehicle": vehicle.as_sections(),
        "versions": {"hepsopt": _version(), "casadi": ca.__version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "python": platform.python_version()},
    }


def _model_overrides(problem: Problem) -> dict[str, str]:
    """The model options the run changed from its preset (``--set``, ``[model_options]``); with the mesh hull the mesh
    file it used."""
    out = dict(problem.model_overrides)
    if out.get("hull") == "mesh":
        from ..physics.slipway_mesh import mesh_path

        out["hull_mesh"] = str(mesh_path(out.get("hull_mesh", "")))
    return out


def _version() -> str:
    from .. import __version__
    return __version__


def write_solution(res: SolveResult, problem: Problem, vehicle: Vehicle, model: str, out: Path) -> list[Path]:
    """``solution.json`` and ``trajectory.csv`` (one row per node, every phase) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    data = solution_dict(res, problem, vehicle, model)
    jpath = out / "solution.json"
    write_text(jpath, json.dumps(data, indent=1, default=json_number))
    cpath = out / "trajectory.csv"
    names = sorted(set().union(*(o.keys() for o in res.outputs)) - {"t", "s", "v", "E_batt"})
    with open_text(cpath, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["phase", "t_s", "s_m", "v_m_s", "E_batt_J", *names])
        for name, o in zip(problem.phases, res.outputs, strict=True):
            for i in range(o["t"].size):
                w.writerow([name, f"{o['t'][i]:.9g}", f"{o['s'][i]:.9g}", f"{o['v'][i]:.9g}", f"{o['E_batt'][i]:.9g}",
                            *(f"{o[n][i]:.9g}" if n in o else "" for n in names)])
    return [jpath, cpath]


def solver_line(record: dict[str, Any]) -> str:
    """The summary's line on the linear solver and the retries (:func:`hepsopt.ocp.linear_solver.record`)."""
    if not record:
        return "linear solver    not recorded"
    retries = record.get("retries", [])
    tail = "no retry" if not retries else "; ".join(
        f"pass {a['pass']}: {a['reason']} ({a['linear_solver']}, {a['status']}, {a['iterations']} it.)"
        for a in retries)
    return f"linear solver    {' + '.join(record.get('used', []))} ({record.get('why', '')}); {tail}"


def between_points_line(verification: dict[str, Any]) -> str:
    """The summary's line on the path limits checked along the polynomials between the NLP's points
    (:meth:`hepsopt.egress.EgressSolver.limits_between_points`)."""
    entries = verification.get("limits_between_points")
    if not entries:
        return "between points   not checked"
    worst = max(entries, key=lambda e: e["relative"])
    points = verification["limits_between_points_per_interval"]
    head = f"between points   limits checked at {points} times an interval: "
    if worst["relative"] <= 0.0:
        return head + "all hold"
    return head + (f"worst {worst['phase']} {worst['limit']} {worst['excess']:+.3g} {worst['unit']} "
                   f"({worst['relative']:.1e} of the limit) at t = {worst['t_s']:.3f} s")


def pack_line(pack: dict[str, float]) -> str:
    """The summary's line on the pack (``egress_battery = rint``, :func:`hepsopt.egress.pack_balance`)."""
    gen = f", generator {pack['generator_J'] / 1e3:.3f} kJ" if pack["generator_J"] > 0.0 else ""
    return (f"battery pack     SOC {pack['soc_start']:.4f} -> {pack['soc_end']:.4f}: chemical "
            f"{pack['chemical_J'] / 1e3:.3f} kJ = terminal {pack['terminal_J'] / 1e3:.3f} + R I^2 "
            f"{pack['loss_J'] / 1e3:.3f} kJ{gen}")


def slip_switch_line(split: dict[str, Any]) -> str:
    """Where the free slip switches went (``slip_switch = free``), against the envelope law's jumps."""
    went = ", ".join(f"{s:.3f}" for s in split["switch_s_m"])
    law = ", ".join(f"{s:.3f}" for s in split["envelope_jump_s_m"])
    return f"slip switch      free in the {split['phase']}: at s = {went} m (the envelope law's jumps: {law} m)"


def format_summary(res: SolveResult, problem: Problem) -> str:
    """The short table ``solve`` prints."""
    s = summary_rows(res, problem.phases)
    durations = ", ".join(f"{k} {v:.3f} s" for k, v in s["phase_durations_s"].items())
    v = res.verification
    trac = s["peak_traction_use"]
    lines = [
        f"problem          {problem.name} ({problem.objective} objective)",
        f"status           {res.status} (IPOPT: {res.ipopt_status})",
        f"objective        {res.objective:.6g} {'s' if problem.objective == 'time' else 'J'}",
        f"final time       {res.final_time_s:.4f} s  (full-envelope law: {res.envelope_time_s:.4f} s)",
        f"phases           {durations}",
        *([slip_switch_line(res.extras["split"])] if "split" in res.extras else []),
        f"final speed      {s['final_speed_m_s']:.3f} m/s ({3.6 * s['final_speed_m_s']:.2f} km/h)",
        f"battery energy   {res.energy_J / 1000:.3f} kJ" + (" (at the bus)" if res.battery else ""),
        *([pack_line(res.battery)] if res.battery else []),
        f"peak power       {s['peak_shaft_power_W'] / 1000:.3f} kW (shaft)",
        f"winding temp.    {s['winding_temperature_max']:.3f} of the allowed rise at most"
        + (" (the thermal limit binds: the peak is derated)" if s["winding_temperature_max"] > 1 - 1e-6 else "")
        + (f"; the propeller motor's {s['prop_motor_winding_temperature_max']:.3f}"
           + (" (its limit binds: derated)" if s["prop_motor_winding_temperature_max"] > 1 - 1e-6 else "")
           if "prop_motor_winding_temperature_max" in s else ""),
        f"peak traction    {100 * trac:.1f} % of mu*N_rear" if trac is not None else "peak traction    n/a",
        f"verification     max rel. error {v.get('max_rel_error', float('nan')):.2e} "
        f"(states {v.get('state_rel_error', float('nan')):.1e}, "
        f"arrival time {v.get('final_time_rel_error', float('nan')):.1e})",
        between_points_line(v),
        f"collocation      max rel. error {res.collocation_error:.2e} after {len(res.passes)} pass(es), "
        f"intervals {res.passes[-1].intervals if res.passes else '-'}",
        f"timing           build {res.timing['build_s']:.2f} s, solve {res.timing['solve_s']:.2f} s, "
        f"verify {res.timing['verify_s']:.2f} s",
        f"iterations       {res.iterations}",
        solver_line(res.solver),
        f"validity         {len(res.validity)} model range(s) left" + (
            ": " + "; ".join(f"{e['model']} {e['quantity']}" for e in res.validity) if res.validity else ""),
    ]
    return "\n".join(lines)
