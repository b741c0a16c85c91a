"""``size``: a motor for a mission (co-design), the drivetrains compared, or a battery and generator for a range."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from .commands import _out_dir, _parse_sets


def cmd_size_energy(args: argparse.Namespace) -> int:
    """``size`` on an energy-sizing file: the battery and generator for a required range, two ways."""
    from dataclasses import replace

    from ..errors import InfeasibleError
    from ..hybrid.energy_report import format_energy_summary, plot_energy_sizing, write_energy_sizing
    from ..hybrid.energy_sizing import size_range
    from ..hybrid.range_spec import load_range_sizing

    if args.two_speed or args.pareto is not None or args.warm_start:
        raise InputError("--two-speed, --pareto and --warm-start size the motor: an energy sizing takes --no-swarm, "
                         "--set, --model")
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
    from ..errors import InfeasibleError
    from ..outdir import write_text
    from ..sizing.compare import compare_drivetrains
    from ..sizing.report import format_summary, plot_sizing, write_sizing

    if args.pareto is not None:
        raise InputError("--pareto traces one topology's front: not with compare_drivetrains (size each with "
                         "drivetrain = ...)")
    cmp = compare_drivetrains(spec, model, grid=not args.no_grid, warm_start=args.warm_start,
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
    from ..errors import InfeasibleError, SolverError
    from ..problems import _kind, find_problem
    from ..sizing import Sizer, load_sizing
    from ..sizing.report import format_summary, plot_sizing, write_sizing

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
    res = sizer.run(pareto=args.pareto or 0, grid=not args.no_grid, warm_start=args.warm_start,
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
