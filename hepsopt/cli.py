"""Command line: a thin shell over the library. ``python -m hepsopt --help``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .errors import HepsoptError, InputError


def _parse_sets(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise InputError(f"--set expects NAME=VALUE, got '{item}'")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise InputError(f"--set {name}: '{value}' is not a number") from None
    return out


def _out_dir(args: argparse.Namespace, command: str, name: str) -> Path:
    return Path(args.out) if args.out else Path("results") / command / name


def cmd_replay(args: argparse.Namespace) -> int:
    from .paper import SCENARIOS, comparison_rows, replay_paper
    from .physics.options import model_options
    from .plots import PLOTTERS
    from .report import write_comparison, write_replay
    from .vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle, _parse_sets(args.set))
    options = model_options(args.model)
    scenarios = SCENARIOS if args.scenario == "all" else (args.scenario,)
    out = _out_dir(args, "replay", f"{args.scenario}_{args.model}")
    t0 = time.perf_counter()
    res = replay_paper(vehicle, options, scenarios)
    elapsed = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    write_replay(res, out)
    rows = comparison_rows(res.numbers)
    summ = write_comparison(rows, out, args.model)
    for sc in scenarios:
        PLOTTERS[sc](res, out)
    print(f"replay {args.scenario} ({args.model} model): {len(rows)} numbers compared in {elapsed:.1f} s")
    print(f"{'source':<12} {'n':>3} {'mean |err|':>11} {'max |err|':>10}")
    for k, (mean, mx, n) in summ.items():
        print(f"{k:<12} {n:>3} {100 * mean:>10.2f}% {100 * mx:>9.2f}%")
    print(f"wrote {out}/comparison.csv, comparison.md, time series and figures")
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    from .api import solve_problem
    from .plots import plot_solution
    from .solution_report import format_summary, write_solution

    problem, vehicle, result, model = solve_problem(args.problem, vehicle_path=args.vehicle,
                                                    values=_parse_sets(args.set), model=args.model)
    out = _out_dir(args, "solve", problem.name)
    paths = write_solution(result, problem, vehicle, model, out)
    paths += plot_solution(result.outputs, problem.phases, out, problem.name)
    for ps in result.passes:
        print(f"mesh pass {ps.index}: intervals {ps.intervals}, collocation error {ps.max_error:.2e}, "
              f"{ps.iterations} iterations ({ps.status}), build {ps.build_s:.2f} s, solve {ps.solve_s:.2f} s")
    print(format_summary(result, problem))
    print(f"wrote {out}/solution.json, trajectory.csv and {len(paths) - 2} figures")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from .calibrate import GROUPS, calibrate, write_vehicle
    from .vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle, _parse_sets(args.set))
    names = tuple(args.group) if args.group else None
    if names:
        known = {g.name for g in GROUPS}
        bad = [n for n in names if n not in known]
        if bad:
            raise InputError(f"--group {bad[0]}: allowed {', '.join(sorted(known))}")
    out = Path(args.out) if args.out else Path("results") / "calibrate" / "paper_vehicle.toml"
    t0 = time.perf_counter()
    fitted, fits = calibrate(vehicle, groups=names, verbose=args.verbose)
    write_vehicle(fitted, fits, out)
    for fit in fits:
        params = ", ".join(f"{k} = {v:.5g}" for k, v in fit.parameters.items())
        print(f"{fit.name}: rms rel. error {100 * fit.rms_rel_error:.2f} %, max {100 * fit.max_rel_error:.2f} %"
              f" ({fit.evaluations} evaluations): {params}")
    for g in GROUPS:
        if names is None or g.name in names:
            for q, why in g.excluded:
                print(f"not fitted: {q}: {why}")
    print(f"wrote {out} in {time.perf_counter() - t0:.0f} s")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from .physics.options import CHOICES, PRESETS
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
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hepsopt", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--vehicle", help="vehicle TOML (default: the packaged, calibrated paper vehicle)")
        p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="override a vehicle parameter by its TOML name (repeatable)")
        p.add_argument("--out", help="output folder (default results/<command>/<name>/)")

    p = sub.add_parser("replay", help="re-run the paper's scenarios and compare with its numbers")
    p.add_argument("scenario", choices=["land", "water", "gradeability", "transition", "all"])
    p.add_argument("--model", default="paper", choices=["paper", "consistent", "printed"],
                   help="paper as implemented (default), every erratum fixed, or as printed")
    common(p)
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("solve", help="solve an optimal egress problem (problems/NAME.toml or a path)")
    p.add_argument("problem", help="problem name (min_time_egress, min_energy_egress, paper_transition) or TOML path")
    p.add_argument("--model", default=None, choices=["consistent", "paper", "printed"],
                   help="model options (default: the problem file's, normally consistent)")
    p.add_argument("--vehicle", help="vehicle TOML (default: the problem's)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a vehicle or problem parameter by its TOML name, e.g. slipway_angle_deg=12")
    p.add_argument("--out", help="output folder (default results/solve/<problem>/)")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("calibrate", help="fit the parameters the paper does not print")
    p.add_argument("--group", action="append", help="fit only this group (transition, land, water)")
    p.add_argument("--verbose", action="store_true")
    common(p)
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("list", help="vehicle parameters and model options")
    p.set_defaults(func=cmd_list)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; known failures print one line to stderr and return their exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HepsoptError as exc:
        print(f"hepsopt: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("hepsopt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
