"""Command line: a thin shell over the library. ``python -m hepsopt --help``.

Exit codes: 0 done; 2 bad input (a flag, a file, a parameter out of range, an output that cannot be
written); 3 infeasible (the binding limit is named); 4 the solver failed; 130 interrupted (Ctrl-C:
what was finished is kept); 141 the output pipe was closed (``hepsopt list | head``); 1 with a
traceback is a bug.
"""

from __future__ import annotations

import argparse

from .. import __version__
from .commands import (
    cmd_calibrate,
    cmd_doe,
    cmd_doe_report,
    cmd_hull,
    cmd_list,
    cmd_mission,
    cmd_replay,
    cmd_solve,
)
from .size import cmd_size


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
                   help="each point follows the nearest solved point: its NLPs start from that one's on the same "
                        "mesh (fewer IPOPT iterations; some answers may then be other local optima, see docs/doe.md)")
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
    p.add_argument("--warm-start", action="store_true",
                   help="the Pareto front's points start from their neighbour's multipliers too, and the grid "
                        "check's solves follow the last one (fewer IPOPT iterations; some answers may then be other "
                        "local optima, see docs/sizing.md)")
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

    p = sub.add_parser("hull", help="a hull mesh's exact hydrostatics against the coefficient model, and its hull "
                       "fields")
    p.add_argument("mesh", nargs="?", help="STL, OBJ or PLY in the vehicle frame (default: the shipped paper hull)")
    p.add_argument("--scale", type=float, default=1.0, help="multiply the mesh's coordinates to metres (0.001 for mm)")
    p.add_argument("--vehicle-out", metavar="FILE", help="also write the vehicle TOML with the hull fields measured "
                   "on the mesh afloat (then: solve ... --vehicle FILE)")
    common(p, "output folder (default results/hull/<mesh>)")
    p.set_defaults(func=cmd_hull)

    p = sub.add_parser("list", help="vehicle parameters and model options")
    p.set_defaults(func=cmd_list)
    return parser
