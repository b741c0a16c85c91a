"""Sizing benchmarks: the CLI ``size`` of a sizing problem in a fresh process (wall time, co-design
iterations and where the time goes), once plain, once with ``--pareto N`` and once with ``--pareto N
--warm-start`` (the front's IPOPT iterations side by side); ratios to the targets.

    python benchmarks/bench_size.py [--pareto 6] [sizing ...]

Targets (issue 11): ``size size_egress_motor`` under 60 s and a 6-point Pareto under 3 min on a 2-core
machine, verification (and the grid check) included.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 60.0
TARGET_PARETO_S = 180.0


def run(name: str, extra: list[str]) -> dict:
    """One fresh ``python -m hepsopt size NAME`` (with ``extra`` flags): wall time and sizing.json's timing."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "hepsopt", "size", name, "--out", tmp, *extra],
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"size {name} failed ({proc.returncode}): {proc.stderr.strip()}")
        data = json.loads((Path(tmp) / "sizing.json").read_text())
    return {"wall_s": wall, "iterations": data["iterations"], "timing": data["timing"],
            "objective": data["objective"], "pareto_points": len(data["pareto"]),
            "front_iterations": [p.get("iterations") for p in data["pareto"][1:]]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("sizings", nargs="*", default=["size_egress_motor"])
    ap.add_argument("--pareto", type=int, default=6)
    args = ap.parse_args()
    print(f"{'sizing':<22} {'run':<10} {'wall s':>7} {'target':>7} {'ratio':>6} {'iters':>6}  where the time goes (s)")
    for name in args.sizings:
        front = ["--pareto", str(args.pareto)]
        for label, extra, target in (("plain", [], TARGET_S), (f"pareto {args.pareto}", front, TARGET_PARETO_S),
                                     ("  warm", [*front, "--warm-start"], TARGET_PARETO_S)):
            r = run(name, extra)
            t = r["timing"]
            parts = ", ".join(f"{k.removesuffix('_s')} {v:.1f}" for k, v in t.items() if k != "total_s")
            print(f"{name:<22} {label:<10} {r['wall_s']:>7.1f} {target:>7.0f} {r['wall_s'] / target:>6.2f} "
                  f"{r['iterations']:>6}  {parts}; objective {r['objective']:.6g}"
                  + (f"; the front's iterations {r['front_iterations']}" if r["front_iterations"] else ""))


if __name__ == "__main__":
    main()
