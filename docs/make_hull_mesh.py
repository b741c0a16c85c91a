"""Make the shipped hull mesh of the paper's vehicle, ``hepsopt/data/paper_hull.stl``, from Table 1 and the coefficient
model's hull fields (:func:`hepsopt.physics.hull_mesh.fit_paper_hull`: the transom's width and the stern's rise fitted
to C_WP and C_B at the design draft), and the figures of docs/physics.md's "The hull from a mesh".

Run from the repository root: ``python docs/make_hull_mesh.py`` (about 5 s). It fails if the fit no longer gives
:data:`hepsopt.physics.hull_mesh.PAPER_HULL`'s fitted values (update them with the printed ones).
"""

from __future__ import annotations

from pathlib import Path

from hepsopt.hull import analyse_hull
from hepsopt.hull.report import plot_hull
from hepsopt.physics import hull_mesh
from hepsopt.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    vehicle = load_vehicle()
    fitted = hull_mesh.fit_paper_hull(vehicle)
    print("fitted:", {k: fitted[k] for k in hull_mesh.PAPER_HULL_FITTED})
    for name in hull_mesh.PAPER_HULL_FITTED:
        if abs(fitted[name] - hull_mesh.PAPER_HULL[name]) > 1e-9:
            raise SystemExit(f"PAPER_HULL[{name!r}] = {hull_mesh.PAPER_HULL[name]!r}, the fit gives {fitted[name]!r}")
    mesh = hull_mesh.paper_hull(vehicle, **hull_mesh.PAPER_HULL)
    path = hull_mesh.write_stl(mesh, ROOT / "hepsopt" / "data" / "paper_hull.stl", "hepsopt paper hull")
    print(f"wrote {path} ({len(mesh.faces)} triangles)")
    for p in plot_hull(analyse_hull(path, vehicle), ROOT / "docs"):
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
