"""The commands but ``size``: each a thin shell over the library (load, run, write, print), returning its exit code."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..errors import InputError
from ..outdir import prepare_output_dir, prepare_output_file


def _parse_sets(items: list[str]) -> dict[str, float | str]:
    """``--set NAME=VALUE`` as ``{NAME: VALUE}``: a number, or the choice of a model option (``drivetrain=paper``)."""
    from ..physics.options import CHOICES, FREE

    out: dict[str, float | str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name:
            raise InputError(f"--set expects NAME=VALUE, got '{item}'")
        if name in CHOICES or name in FREE:  # a choice, or a free value (a file's path, a scale)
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
        from ..vehicle import vehicle_file_changes

        print(f"hepsopt: vehicle {vehicle_file_changes(path)}", file=sys.stderr)


def _out_dir(args: argparse.Namespace, command: str, name: str) -> Path:
    """The output folder, created and proven writable before any work."""
    return prepare_output_dir(Path(args.out) if args.out else Path("results") / command / name)



def cmd_replay(args: argparse.Namespace) -> int:
    from ..paper.plots import PLOTTERS
    from ..paper.replay import MASSES_KG, SCENARIOS, comparison_rows, replay_paper
    from ..paper.report import write_comparison, write_replay
    from ..physics.options import model_options
    from ..physics.validity import warn
    from ..vehicle import load_vehicle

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
    from ..api import solve_problem
    from ..egress.report import format_summary, limit_warning, write_solution
    from ..physics.validity import warn
    from ..problems import load_problem
    from ..reports.figure_pool import FigurePool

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
              f"regularisation {ps.regularization:.0e}, {ps.iterations} iterations ({ps.status}), "
              f"build {ps.build_s:.2f} s, solve {ps.solve_s:.2f} s")
    print(format_summary(result, problem))
    warn(result.validity)
    for entry in result.limits_exceeded:
        print(limit_warning(entry), file=sys.stderr)
    print(f"wrote {out}/solution.json, trajectory.csv and {len(paths) - 2} figures")
    args.report_target = ("solve", out)
    return 0


def cmd_doe(args: argparse.Namespace) -> int:
    from ..api import run_doe
    from ..doe import Store
    from ..physics.validity import warn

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
        from .. import interrupt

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


def cmd_mission(args: argparse.Namespace) -> int:
    from ..hybrid import load_mission, mission_summary, run_mission
    from ..hybrid.report import plot_mission, write_mission
    from ..physics.options import CHOICES, model_options
    from ..vehicle import load_vehicle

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
    from ..doe.report import write_reports

    out = prepare_output_dir(args.out) if args.out else None
    paths = write_reports(args.directory, out)
    print(f"wrote {', '.join(str(p) for p in paths)}")
    args.report_target = ("doe", paths[0].parent if paths else Path(args.directory))
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from ..paper.calibrate import GROUPS, calibrate, write_vehicle
    from ..vehicle import load_vehicle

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


def cmd_hull(args: argparse.Namespace) -> int:
    """``hull``: a hull mesh's hydrostatics against the vehicle's coefficient model, and its hull fields."""
    from ..hull import analyse_hull
    from ..hull.report import format_summary, plot_hull, write_hull
    from ..vehicle import load_vehicle

    _note_vehicle(args.vehicle)
    vehicle = load_vehicle(args.vehicle, _parse_sets(args.set) if args.set else None)
    analysis = analyse_hull(args.mesh, vehicle, scale=args.scale)
    name = Path(args.mesh).stem if args.mesh else "paper_hull"
    out = _out_dir(args, "hull", name)
    print(format_summary(analysis))
    paths = write_hull(analysis, out) + plot_hull(analysis, out)
    print(f"wrote {out}/" + ", ".join(p.name for p in paths))
    if args.vehicle_out:
        from ..hull.report import write_vehicle_with_hull

        print(f"wrote {write_vehicle_with_hull(analysis, prepare_output_file(args.vehicle_out, '--vehicle-out'))}")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from ..physics.options import CHOICES, FREE, PRESETS
    from ..vehicle import SCHEMA, load_vehicle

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
