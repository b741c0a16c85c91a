"""Mission benchmarks: the wall time of simulating a mission with each energy management, in this
process (median of --runs), and of one WLTC Low cycle plus a 2 km water crossing; ratios to the targets.

    python benchmarks/bench_mission.py [--runs 3] [mission ...]

Targets (issue 13): the thermostat mission of one WLTC Low cycle plus a water crossing simulated in under
1 s; the optimal EMS (demand pass, NLP build and solve, replay) in under 10 s, here for the short mission and
the whole lake tour.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from hepsopt.hybrid import EMS, Powertrain, load_cycle, load_mission, run_mission
from hepsopt.hybrid.ems import solve_optimal_ems
from hepsopt.physics.options import model_options
from hepsopt.vehicle import load_vehicle

TARGET_S = 1.0
TARGET_OPTIMAL_S = 10.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("missions", nargs="*", default=["lake_tour"])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    opts = model_options("consistent")
    t, v = load_cycle("wltc_low_3")
    for ems in EMS:
        times = []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            pt = Powertrain(load_vehicle(), opts, "schedule" if ems == "optimal" else ems, soc_window=ems != "optimal")
            pt.drive_cycle(t, v)
            pt.cross_water(2000.0, 6.0 / 3.6)
            if ems == "optimal":  # the demand just simulated, its NLP, and the replay of its schedule
                dt = [b - a for a, b in zip(pt.ledger.series["t"], [*pt.ledger.series["t"][1:], pt.t], strict=True)]
                sol = solve_optimal_ems(np.asarray(dt), np.asarray(pt.ledger.series["P_motor"]), pt.veh)
                replay = Powertrain(pt.veh, opts, "schedule", schedule=sol.generator_W, soc_window=False)
                replay.drive_cycle(t, v)
                replay.cross_water(2000.0, 6.0 / 3.6)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        target = TARGET_OPTIMAL_S if ems == "optimal" else TARGET_S
        print(f"WLTC Low + 2 km crossing, {ems:<10}: {med:.3f} s (target {target:g} s: ratio {med / target:.2f})")
    for name in args.missions:
        mission = load_mission(name)
        vehicle = load_vehicle(mission.vehicle_path)
        for ems in EMS:
            times = []
            for _ in range(args.runs):
                t0 = time.perf_counter()
                pt = run_mission(mission, vehicle, opts, ems)
                times.append(time.perf_counter() - t0)
            med = statistics.median(times)
            extra = f" (target {TARGET_OPTIMAL_S:g} s: ratio {med / TARGET_OPTIMAL_S:.2f})" if ems == "optimal" else ""
            print(f"{name} ({pt.ledger.distance_m / 1e3:.1f} km, {pt.t:.0f} s), {ems:<10}: {med:.3f} s{extra}")


if __name__ == "__main__":
    main()
