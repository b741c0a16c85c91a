"""A sweep and its map: the full-envelope law over slipway angle x friction, and the least friction to climb.

Run: ``python examples/sweep_map.py`` (about 10 s on 2 workers); writes ``results/examples/sweep/`` (the
sweep's store, ``results.csv``, maps and ``summary.md``).
"""

import csv
from pathlib import Path

from hepsopt import run_doe

folder, report, boundary = run_doe("paper_transition", ["slipway_angle_deg=8:10:3", "friction=0.2:0.8:4"],
                                   mode="replay", workers=2, out="results/examples/sweep", progress=False)
print(f"{sum(report.counts.values())} points: {report.counts}")
for row in boundary:
    print(f"least friction to climb {row['slipway_angle_deg']:g} deg: {row['friction_min']:.3f}")
rows = list(csv.DictReader(open(Path(folder) / "results.csv")))
# a steeper ramp never needs less grip (the boundary is found by bisection at each angle)
least = [row["friction_min"] for row in boundary]
assert all(b >= a for a, b in zip(least, least[1:], strict=False)), least
print(f"wrote {folder}: {len(rows)} rows, maps {sorted(p.name for p in Path(folder).glob('map_*.png'))}")
