"""Command line: a thin shell over the library. ``python -m hepsopt --help``.

Exit codes: 0 done; 2 bad input (a flag, a file, a parameter out of range, an output that cannot be
written); 3 infeasible (the binding limit is named); 4 the solver failed; 130 interrupted (Ctrl-C:
what was finished is kept); 141 the output pipe was closed (``hepsopt list | head``); 1 with a
traceback is a bug.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sqlite3
import sys
import time
from pathlib import Path
from typing import Any

from . import __version__
from .errors import HepsoptError, InputError
from .outdir import prepare_output_dir, prepare_output_file


def _parse_sets(items: list[str]) -> dict[str, float | str]:
    """``--set NAME=VALUE`` as ``{NAME: VALUE}``: a number, or the choice of a model option (``drivetrain=paper``)."""
    from .physics.options import CHOICES

    out: dict[str, float | str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name:
            raise InputError(f"--set expects NAME=VALUE, got '{item}'")
        if name in CHOICES:
            out[name] = value
            continue
        try:
            out[name] = float(value)
        except ValueError:
            raise InputError(f"--set {name}: '{value}' is not a number") from None
    return out


def _note_vehicle(path: str | Path | None) -> None:
    """Name what a vehicle file changes against the packaged vehicle (stderr)."""
    if path:
        from .vehicle import vehicle_file_changes

        print(f"hepsopt: vehicle {vehicle_file_changes(path)}", file=sys.stderr)


def _out_dir(args: argparse.Namespace, command: str, name: str) -> Path:
    """The output folder, created and proven writable before any work."""
    return prepare_output_dir(Path(args.out) if args.out else Path("results") / command / name)


def cmd_replay(args: argparse.Namespace) -> int:
    from .paper import MASSES_KG, SCENARIOS, comparison_rows, replay_paper
    from .physics.options import model_options
    from .physics.validity import warn
    from .plots import PLOTTERS
    from .report import write_comparison, write_replay
    from .vehicle import load_vehicle

    sets = _parse_sets(args.set)
    vehicle = load_vehicle(args.vehicle, sets)
    _note_vehicle(args.vehicle)
    options = model_options(args.model)
    scenarios = SCENARIOS if args.scenario == "all" else (args.scenario,)
    # the paper's scenarios run at its four masses; --set mass_kg runs them at that mass alone
    masses = (vehicle.mass_kg,) if "mass_kg" in sets else MASSES_KG
    out = _out_dir(args, "replay", f"{args.scenario}_{args.model}")
    t0 = time.perf_counter()
    res = replay_paper(vehicle, options, scenarios, masses)
    elapsed = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    write_replay(res, out)
    rows = comparison_rows(res.numbers)
    entries = res.validity()
    summ = write_comparison(rows, out, args.model, entries)
    warn(entries)
    for sc in scenarios:
        PLOTTERS[sc](res, out)
    at = ", ".join(f"{m:g}" for m in masses)
    print(f"replay {args.scenario} ({args.model} model, {at} kg): {len(rows)} numbers of the paper compared in "
          f"{elapsed:.1f} s" + ("" if rows else " (the paper gives none at this mass)"))
    print(f"{'source':<12} {'n':>3} {'mean |err|':>11} {'max |err|':>10}")
    for k, (mean, mx, n) in summ.items():
        print(f"{k:<12} {n:>3} {100 * mean:>10.2f}% {100 * mx:>9.2f}%")
    if not rows:  # no paper number to compare with: show hepsopt's
        for q, v in sorted(res.numbers.items()):
            print(f"  {q:<32} {v:.5g}")
    print(f"wrote {out}/comparison.csv, comparison.md, time series and figures")
    args.report_target = ("replay", out)
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    from .api import solve_problem
    from .figure_pool import FigurePool
    from .physics.validity import warn
    from .problems import load_problem
    from .solution_report import format_summary, limit_warning, write_solution

    loaded = load_problem(args.problem).with_values(_parse_sets(args.set))
    loaded.vehicle(args.vehicle)  # bad input fails before the output folder is made
    out = _out_dir(args, "solve", loaded.name)
    _note_vehicle(args.vehicle or loaded.vehicle_path)
    with FigurePool() as figures:  # matplotlib is imported by a child process while this one solves
        # the children draw from the moment the outputs exist, while this process verifies and writes
        problem, vehicle, result, model = solve_problem(
            loaded, vehicle_path=args.vehicle, model=args.model,
            on_outputs=lambda outputs: figures.submit(outputs, loaded.phases, out, loaded.name))
        paths = write_solution(result, problem, vehicle, model, out)
        paths += figures.collect()
    for ps in result.passes:
        corners = f", {ps.corners} corner intervals" if ps.corners else ""
        if ps.over_limits:
            plural = "s" if ps.over_limits != 1 else ""
            corners += f", {ps.over_limits} interval{plural} over a limit between the points"
        print(f"mesh pass {ps.index}: intervals {ps.intervals}, collocation error {ps.max_error:.2e}{corners}, "
              f"{ps.iterations} iterations ({ps.status}), build {ps.build_s:.2f} s, solve {ps.solve_s:.2f} s")
    print(format_summary(result, problem))
    warn(result.validity)
    for entry in result.limits_exceeded:
        print(limit_warning(entry), file=sys.stderr)
    print(f"wrote {out}/solution.json, trajectory.csv and {len(paths) - 2} figures")
    args.report_target = ("solve", out)
    return 0


def cmd_doe(args: argparse.Namespace) -> int:
    from .api import run_doe
    from .doe import Store
    from .physics.validity import warn

    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: allowed >= 1")
    if args.dask_local is not None and args.dask_local < 1:
        raise InputError(f"--dask-local {args.dask_local}: allowed >= 1")
    if args.timeout_s is not None and not args.timeout_s > 0:
        raise InputError(f"--timeout-s {args.timeout_s:g}: allowed > 0")
    _note_vehicle(args.vehicle)
    out, report, boundary = run_doe(
        args.problem, args.vary, design=args.design, samples=args.samples, seed=args.seed, mode=args.mode,
        model=args.model, vehicle=args.vehicle, values=_parse_sets(args.set), out=args.out, workers=args.workers,
        scheduler=args.scheduler, dask_local=args.dask_local, timeout_s=args.timeout_s,
        boundary=not args.no_boundary, warm_start=args.warm_start, retry_failed=args.retry_failed)
    counts = ", ".join(f"{k} {v}" for k, v in sorted(report.counts.items())) or "none new"
    rate = report.done / report.elapsed_s if report.elapsed_s > 0 else 0.0
    print(f"doe: {report.total} points ({report.skipped} already done, {report.done} run: {counts}) in "
          f"{report.elapsed_s:.1f} s, {rate:.2f} points/s")
    if report.interrupted:
        from . import interrupt

        how = "terminated (SIGTERM)" if interrupt.terminated() else "interrupted"
        print(f"doe: {how}; {report.skipped + report.done} points and {len(boundary)} boundary bisections "
              f"are in {out}/doe.sqlite: run the same command again to resume", file=sys.stderr)
        return 143 if interrupt.terminated() else 130
    for b in boundary:
        group = f", {b['group_value']:g}" if b["group_value"] is not None else ""
        mu = f"{b['friction_min']:.3f}" if b["friction_min"] is not None else "none"
        print(f"least friction at {b['slipway_angle_deg']:g} deg{group}: {mu} ({b['status']})")
    with Store(out / "doe.sqlite", readonly=True) as store:
        warn(e for r in store.rows() for e in r["validity"])
    figures = [p.name for p in sorted([*out.glob("map_*.png"), *out.glob("line_*.png")])]
    print(f"wrote {out}/" + ", ".join(["doe.sqlite", "results.csv", *figures, "summary.md"]))
    args.report_target = ("doe", out)
    return 0


def cmd_size_energy(args: argparse.Namespace) -> int:
    """``size`` on an energy-sizing file: the battery and generator for a required range, two ways."""
    from dataclasses import replace

    from .errors import InfeasibleError
    from .hybrid.energy_report import format_energy_summary, plot_energy_sizing, write_energy_sizing
    from .hybrid.energy_sizing import load_range_sizing, size_range

    if args.two_speed or args.pareto is not None:
        raise InputError("--two-speed and --pareto size the motor: an energy sizing takes --no-swarm, --set, --model")
    spec = load_range_sizing(args.problem).with_values(_parse_sets(args.set))
    if args.model:
        spec = replace(spec, model=args.model)
    out = _out_dir(args, "size", spec.name if not args.model else f"{spec.name}_{args.model}")
    data = size_range(spec, swarm=not args.no_swarm, progress=lambda msg: print(f"size: {msg}", file=sys.stderr))
    path = write_energy_sizing(data, spec, out)  # written whatever the status: nothing computed is lost
    if data["status"] != "optimal":
        raise InfeasibleError(f"no battery and generator within the bounds give the range "
                              f"({data['gradient']['status']}; wrote {path})")
    plot_energy_sizing(data, spec, out)
    print(format_energy_summary(data))
    print(f"timing: {data['timing_s']:.1f} s; wrote {out}/energy_sizing.json and design_space.png")
    args.report_target = ("energy_size", out)
    return 0


def _size_compare(args: argparse.Namespace, spec: Any, model: str, out: Path) -> int:
    """``size`` on a file with ``compare_drivetrains``: each topology sized into ``out/<topology>/``, then
    ``comparison.json`` and the comparison's lines; exit 3 when no topology can meet the requirements."""
    from .errors import InfeasibleError
    from .outdir import write_text
    from .sizing.compare import compare_drivetrains
    from .sizing.report import format_summary, plot_sizing, write_sizing

    if args.pareto is not None:
        raise InputError("--pareto traces one topology's front: not with compare_drivetrains (size each with "
                         "drivetrain = ...)")
    cmp = compare_drivetrains(spec, model, grid=not args.no_grid,
                              progress=lambda msg: print(f"size: {msg}", file=sys.stderr))
    for topology, res in cmp.results.items():
        sub, one = out / topology, cmp.sizers[topology].spec
        write_sizing(res, one, model, sub)
        if res.status == "optimal":
            plot_sizing(res, one, cmp.sizers[topology], sub)
            print(format_summary(res, one))
    write_text(out / "comparison.json", json.dumps(cmp.as_dict(), indent=2) + "\n")
    print(cmp.format())
    print(f"wrote {out}/comparison.json and each topology's sizing under {out}/<topology>/")
    if not cmp.lighter:
        raise InfeasibleError("infeasible: no drivetrain meets the requirements: " + "; ".join(
            f"{k}: {r.diagnosis}" for k, r in cmp.results.items()) + f" (wrote {out}/comparison.json)")
    return 0 if all(r.verification.get("all_met", False) for r in cmp.sized.values()) else 4


def cmd_size(args: argparse.Namespace) -> int:
    from .errors import InfeasibleError, SolverError
    from .problems import _kind, find_problem
    from .sizing import Sizer, load_sizing
    from .sizing.report import format_summary, plot_sizing, write_sizing

    if _kind(find_problem(args.problem, "sizing")) == "energy_sizing":
        return cmd_size_energy(args)
    if args.no_swarm:
        raise InputError("--no-swarm is for an energy sizing (kind = \"energy_sizing\")")
    spec = load_sizing(args.problem).with_values(_parse_sets(args.set))
    if args.two_speed:
        spec = spec.two_speed_variant()
    if args.pareto is not None and not 2 <= args.pareto <= 50:
        raise InputError(f"--pareto {args.pareto}: allowed 2 to 50 points")
    model = args.model or spec.model
    out = _out_dir(args, "size", spec.name if model == spec.model else f"{spec.name}_{model}")
    if spec.compare_drivetrains:
        return _size_compare(args, spec, model, out)
    sizer = Sizer(spec, model)
    res = sizer.run(pareto=args.pareto or 0, grid=not args.no_grid,
                    progress=lambda msg: print(f"size: {msg}", file=sys.stderr))
    paths = write_sizing(res, spec, model, out)  # written whatever the status: nothing computed is lost
    if res.status != "optimal":
        error = InfeasibleError if res.status == "infeasible" else SolverError
        raise error(f"{res.diagnosis} (wrote {paths[0]})")
    paths += plot_sizing(res, spec, sizer, out)
    print(format_summary(res, spec))
    if res.pareto:
        print("Pareto front (" + spec.pareto_requirement + " time s -> motor mass kg): "
              + ", ".join(f"{p['time_s']:.4g} -> {p['motor_mass_kg']:.4g}" for p in res.pareto))
    t = res.timing
    print(f"timing: {t['total_s']:.1f} s (start solves {t['guess_s']:.1f}, builds {t['build_s']:.1f}, co-design "
          f"{t['solve_s']:.1f} s in {res.iterations} iterations, re-solves {t['resolve_s']:.1f}, verification "
          f"{t['verify_s']:.1f}"
          + (f", grid {t['grid_s']:.1f}" if "grid_s" in t else "") + (f", Pareto {t['pareto_s']:.1f}" if
                                                                      "pareto_s" in t else "") + ")")
    print(f"wrote {out}/design.toml, sizing.json and {len(paths) - 2} figures")
    args.report_target = ("size", out)
    if not res.verification.get("all_met", False):
        print(f"hepsopt: warning: a requirement is missed in the re-solve or simulation (worst margin "
              f"{100 * res.verification['worst_margin']:.4f} %)", file=sys.stderr)
        return 4
    return 0


def cmd_mission(args: argparse.Namespace) -> int:
    from .hybrid import load_mission, mission_summary, run_mission
    from .hybrid.report import plot_mission, write_mission
    from .physics.options import CHOICES, model_options
    from .vehicle import load_vehicle

    mission = load_mission(args.mission)
    sets = _parse_sets(args.set)
    choices = {k: str(v) for k, v in sets.items() if k in CHOICES}
    vehicle = load_vehicle(args.vehicle or mission.vehicle_path, {k: v for k, v in sets.items() if k not in choices})
    options = model_options(args.model or mission.model).replace(**choices)
    ems = args.ems or mission.ems
    out = _out_dir(args, "mission", f"{mission.name}_{ems}")
    _note_vehicle(args.vehicle or mission.vehicle_path)
    t0 = time.perf_counter()
    if args.final_soc is not None and ems != "optimal":
        raise InputError(f"--final-soc {args.final_soc:g}: only with --ems optimal (the rules end where they end)")
    pt = run_mission(mission, vehicle, options, ems, args.final_soc)
    elapsed = time.perf_counter() - t0
    paths = write_mission(pt, mission, args.model or mission.model, out)
    paths += plot_mission(pt, mission, out)
    m = mission_summary(pt)
    loss = ", ".join(f"{k} {v / 1e3:.0f}" for k, v in m["losses_J"].items())
    print(f"mission {mission.name} ({ems} EMS): {m['distance_km']:.2f} km in {m['duration_s']:.0f} s, simulated in "
          f"{elapsed:.2f} s")
    print(f"fuel {m['fuel_kg']:.3f} kg ({m['fuel_l']:.3f} l), battery drawn {m['battery_energy_J'] / 1e3:.0f} kJ, "
          f"traction {m['traction_energy_J'] / 1e3:.0f} kJ, losses (kJ) {loss}")
    print(f"engine on {m['engine_on_s']:.0f} s in {m['engine_starts']} start(s); SOC {m['soc_min']:.3f} to "
          f"{m['soc_max']:.3f} (final {m['soc_final']:.3f}); energy balance closes to "
          f"{m['energy_balance_rel_error']:.1e}")
    if pt.optimal is not None:
        o = pt.optimal
        print(f"optimal EMS: {o.fuel_kg:.4f} kg of fuel to a final SOC of {o.soc_final:.3f}, a lower bound of every "
              f"on/off strategy (engine on/off relaxed to the fuel map's hull); IPOPT {o.status} in {o.iterations} "
              f"iterations ({o.build_s:.2f} s build, {o.solve_s:.2f} s solve); replayed SOC within "
              f"{o.replay_soc_error:.1e}")
    rng = f"{m['range_km']:.0f} km" if m["range_km"] is not None else "n/a"
    print(f"range on a full charge and one tank at this mission's consumption: {rng}; trace missed for "
          f"{m['trace_miss']['time_s']:.0f} s, {m['trace_miss']['distance_m']:.1f} m short")
    print(f"wrote {out}/mission.json, timeseries.csv, mission.png, energy_split.png and fuel_map.png")
    args.report_target = ("mission", out)
    return 0


def cmd_doe_report(args: argparse.Namespace) -> int:
    from .doe_report import write_reports

    out = prepare_output_dir(args.out) if args.out else None
    paths = write_reports(args.directory, out)
    print(f"wrote {', '.join(str(p) for p in paths)}")
    args.report_target = ("doe", paths[0].parent if paths else Path(args.directory))
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from .calibrate import GROUPS, calibrate, write_vehicle
    from .vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle, _parse_sets(args.set))
    _note_vehicle(args.vehicle)
    names = tuple(args.group) if args.group else None
    if names:
        known = {g.selector for g in GROUPS}
        bad = [n for n in names if n not in known]
        if bad:
            raise InputError(f"--group {bad[0]}: allowed {', '.join(sorted(known))}")
    out = prepare_output_file(Path(args.out) if args.out else Path("results") / "calibrate" / "paper_vehicle.toml")
    t0 = time.perf_counter()
    fitted, fits = calibrate(vehicle, groups=names, verbose=args.verbose)
    write_vehicle(fitted, fits, out)
    for fit in fits:
        params = ", ".join(f"{k} = {v:.5g}" for k, v in fit.parameters.items())
        use = f", worst tolerance use {fit.tolerance_use:.3f}" if fit.tolerance_use == fit.tolerance_use else ""
        print(f"{fit.name}: rms rel. error {100 * fit.rms_rel_error:.2f} %, max {100 * fit.max_rel_error:.2f} %"
              f"{use} ({fit.evaluations} evaluations): {params}")
    for g in GROUPS:
        if names is None or g.selector in names:
            for q, why in g.excluded:
                print(f"not fitted: {q}: {why}")
    print(f"wrote {out} in {time.perf_counter() - t0:.0f} s")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from .physics.options import CHOICES, FREE, PRESETS
    from .vehicle import SCHEMA, load_vehicle

    vehicle = load_vehicle()
    print("vehicle parameters (--set NAME=VALUE):")
    for f in SCHEMA:
        print(f"  {f.name:<32} {float(getattr(vehicle, f.name)):>12.6g} {f.unit:<6} "
              f"[{f.low:g}, {f.high:g}]  {f.provenance}")
    print("model options (presets: " + ", ".join(PRESETS) + "):")
    for name, (allowed, doc) in CHOICES.items():
        marks = ", ".join(f"{p}={getattr(o, name)}" for p, o in PRESETS.items())
        print(f"  {name:<22} {'|'.join(allowed):<36} {marks}\n      {doc}")
    for name, doc in FREE.items():
        print(f"  {name:<22} {'(a value)':<36}\n      {doc}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hepsopt", description=(__doc__ or "").replace("``", "'"),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"hepsopt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p: argparse.ArgumentParser, out_help: str) -> None:
        p.add_argument("--vehicle", help="vehicle TOML (default: the packaged, calibrated paper vehicle)")
        p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="override a vehicle parameter by its TOML name (repeatable)")
        p.add_argument("--out", help=out_help)

    p = sub.add_parser("replay", help="re-run the paper's scenarios and compare with its numbers")
    p.add_argument("scenario", choices=["land", "water", "gradeability", "transition", "all"])
    p.add_argument("--model", default="paper", choices=["paper", "consistent", "printed"],
                   help="paper as implemented (default), every erratum fixed, or as printed")
    common(p, "output folder (default results/replay/SCENARIO_MODEL/, e.g. results/replay/all_paper/)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the run's page)")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("solve", help="solve an optimal egress problem (problems/NAME.toml or a path)")
    p.add_argument("problem", help="problem name (min_time_egress, min_energy_egress, paper_transition) or TOML path")
    p.add_argument("--model", default=None, choices=["consistent", "paper", "printed"],
                   help="model options (default: the problem file's, normally consistent)")
    p.add_argument("--vehicle", help="vehicle TOML (default: the problem's)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a vehicle or problem parameter by its TOML name, e.g. slipway_angle_deg=12")
    p.add_argument("--out", help="output folder (default results/solve/<problem>/)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the run's page)")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("doe", help="sweep a problem over vehicle and problem parameters (resumable)")
    p.add_argument("problem", help="problem name or TOML path")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                   help="a swept parameter: START:STOP:COUNT (ends included), A,B,C, or LOW:HIGH for lhs/sobol")
    p.add_argument("--design", default="grid", choices=["grid", "lhs", "sobol"])
    p.add_argument("--samples", type=int, default=0, help="number of points of an lhs or sobol design")
    p.add_argument("--seed", type=int, default=0, help="seed of an lhs or sobol design")
    p.add_argument("--mode", default="optimal", choices=["optimal", "replay"],
                   help="optimal: solve the OCP at every point; replay: simulate the full-envelope law only")
    p.add_argument("--model", default=None, choices=["consistent", "paper", "printed"])
    p.add_argument("--vehicle", help="vehicle TOML (default: the problem's)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a fixed parameter value")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--dask-local", type=int, default=None, metavar="N", help="start a local Dask cluster of N workers")
    p.add_argument("--timeout-s", type=float, default=None,
                   help="record a point as timeout when its solver (all mesh passes) takes longer than this; the "
                        "NLP build and the verification do not count")
    p.add_argument("--no-boundary", action="store_true", help="skip the bisection of the feasibility boundary")
    p.add_argument("--retry-failed", action="store_true",
                   help="run again the stored points that failed or timed out (an interrupt stores nothing)")
    p.add_argument("--warm-start", action="store_true",
                   help="start each solve from the nearest solved point (faster; the answers may then depend on "
                        "the order of the points, see the README)")
    p.add_argument("--out", help="output folder (default results/doe/<problem>/)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the run's page)")
    p.set_defaults(func=cmd_doe)

    p = sub.add_parser("size", help="size the motor, gearing and propeller for every requirement, or the battery "
                       "and generator for a range (co-design)")
    p.add_argument("problem", help="sizing problem name (size_egress_motor, size_range) or TOML path")
    p.add_argument("--model", default=None, choices=["consistent", "paper", "printed"],
                   help="model options (default: the sizing file's, normally consistent)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a vehicle field, a [mass_model] key, DESIGN.lower|upper|start or REQUIREMENT.KEY, "
                        "e.g. slipway.max_time_s=5")
    p.add_argument("--two-speed", action="store_true",
                   help="add a low gear (design variable low_gear_ratio) for the requirements with gear = low")
    p.add_argument("--pareto", type=int, default=None, metavar="N",
                   help="also trace N points of motor mass against the pareto requirement's time")
    p.add_argument("--no-grid", action="store_true", help="skip the grid check of the sized design")
    p.add_argument("--no-swarm", action="store_true",
                   help="energy sizing: skip the swarm (differential evolution) and its cross-checks")
    p.add_argument("--out", help="output folder (default results/size/<name>/)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the run's page)")
    p.set_defaults(func=cmd_size)

    p = sub.add_parser("mission", help="simulate the series-hybrid powertrain over a mission (cycles, water, idle)")
    p.add_argument("mission", help="mission name (lake_tour) or TOML path")
    p.add_argument("--ems", default=None, choices=["thermostat", "follower", "optimal"],
                   help="energy management (default: the mission file's)")
    p.add_argument("--final-soc", type=float, default=None,
                   help="with --ems optimal: the SOC to end at (default: the initial, charge-sustaining)")
    p.add_argument("--model", default=None, choices=["consistent", "paper", "printed"])
    common(p, "output folder (default results/mission/MISSION_EMS/, e.g. results/mission/lake_tour_thermostat/)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the run's page)")
    p.set_defaults(func=cmd_mission)

    p = sub.add_parser("doe-report", help="redraw a sweep's CSV, maps and summary from its database")
    p.add_argument("directory")
    p.add_argument("--out", help="write the reports here (default: the sweep's folder; the database is only read)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the run's page)")
    p.set_defaults(func=cmd_doe_report)

    p = sub.add_parser("calibrate", help="fit the parameters the paper does not print")
    p.add_argument("--group", action="append", help="fit only this group (transition, land, water)")
    p.add_argument("--verbose", action="store_true")
    common(p, "the calibrated vehicle TOML to write, a file (default results/calibrate/paper_vehicle.toml)")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("list", help="vehicle parameters and model options")
    p.set_defaults(func=cmd_list)
    return parser


class _Tee(io.StringIO):
    """stdout, also kept (the terminal summary goes into ``report.html``)."""

    def __enter__(self) -> _Tee:
        self._stdout = sys.stdout
        sys.stdout = self
        return self

    def __exit__(self, *exc: object) -> None:
        sys.stdout = self._stdout

    def write(self, text: str) -> int:
        self._stdout.write(text)
        return super().write(text)

    def flush(self) -> None:
        self._stdout.flush()


def _write_report(args: argparse.Namespace, printed: str, argv: list[str] | None) -> None:
    """``report.html`` of the command that just finished (:mod:`hepsopt.html_report`), unless ``--no-report``."""
    target = getattr(args, "report_target", None)
    if target is None or getattr(args, "no_report", False):
        return
    from .html_report import REPORTS

    kind, out = target
    path = REPORTS[kind](out, printed, sys.argv[1:] if argv is None else list(argv))
    print(f"wrote {path}")


def main(argv: list[str] | None = None) -> int:
    """Entry point; known failures print one line to stderr and return their exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from . import interrupt

    interrupt.handle_sigterm()  # SIGTERM stops like Ctrl-C: what is finished is kept (exit 143)
    try:
        from .ocp import linear_solver

        said = linear_solver.notice()
        if said:
            print(f"hepsopt: {said}", file=sys.stderr)
        with _Tee() as printed:
            code = int(args.func(args))
        _write_report(args, printed.getvalue(), argv)
        sys.stdout.flush()  # inside the try: a reader gone away shows here, not at the exit
        return code
    except HepsoptError as exc:
        print(f"hepsopt: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except interrupt.Terminated:
        print("hepsopt: terminated (SIGTERM): what was finished is kept", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("hepsopt: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`hepsopt list | head`): stop quietly; point stdout at /dev/null so that
        # Python's flush at exit does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (OSError, sqlite3.Error) as exc:
        # writing an output failed after the checks (a full disk, a folder removed meanwhile)
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"hepsopt: error: cannot write{where}: {getattr(exc, 'strerror', None) or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
