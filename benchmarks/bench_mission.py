"""Mission benchmarks: the wall time of simulating a mission with each energy management, in this
process (median of --runs), and of one WLTC Low cycle plus a 2 km water crossing; ratios to the targets.

    python benchmarks/bench_mission.py [--runs 3] [mission ...]

Targets (issue 13): the thermostat mission of one WLTC Low cycle plus a water crossing simulated in under
1 s (the optimal EMS, under 10 s, is not built yet).
"""

from __future__ import annotations

import argparse
import statistics
import time

from hepsopt.hybrid import EMS, Powertrain, load_cycle, load_mission, run_mission
from hepsopt.physics.options import model_options
from hepsopt.vehicle import load_vehicle

TARGET_S = 1.0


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
            pt = Powertrain(load_vehicle(), opts, ems)
            pt.drive_cycle(t, v)
            pt.cross_water(2000.0, 6.0 / 3.6)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        print(f"WLTC Low + 2 km crossing, {ems:<10}: {med:.3f} s (target {TARGET_S:g} s: ratio {med / TARGET_S:.2f})")
    for name in args.missions:
        mission = load_mission(name)
        vehicle = load_vehicle(mission.vehicle_path)
        for ems in EMS:
            times = []
            for _ in range(args.runs):
                t0 = time.perf_counter()
                pt = run_mission(mission, vehicle, opts, ems)
                times.append(time.perf_counter() - t0)
            print(f"{name} ({pt.ledger.distance_m / 1e3:.1f} km, {pt.t:.0f} s), {ems:<10}: "
                  f"{statistics.median(times):.3f} s")


if __name__ == "__main__":
    main()
