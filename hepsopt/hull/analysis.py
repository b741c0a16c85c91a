"""A hull mesh analysed for a vehicle: the level hull at the coefficient model's design draft, the free floating
position at the vehicle's mass, and the hull fields the coefficient model would take from the mesh."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..physics import hull_mesh
from ..physics.hull_mesh import HullMesh, HullMeshError, Hydrostatics


def paper_hull_path() -> Path:
    """The shipped mesh of the paper's vehicle (made by ``docs/make_hull_mesh.py`` from :func:`paper_hull`)."""
    return Path(str(resources.files("hepsopt") / "data" / "paper_hull.stl"))


@dataclass
class HullAnalysis:
    """A mesh against a vehicle (SI). ``level``: the level hull at the coefficient model's design draft;
    ``floating``: the free floating position (heave and trim) at the vehicle's mass in its water;
    ``fields``: the vehicle's hull fields measured on the mesh afloat, beside ``vehicle_fields``, the vehicle's."""

    mesh: HullMesh
    vehicle: Any
    density_kg_m3: float
    level: Hydrostatics
    floating: Hydrostatics
    fields: dict[str, float] = field(default_factory=dict)
    vehicle_fields: dict[str, float] = field(default_factory=dict)

    @functools.cached_property
    def curves(self) -> list[dict[str, Any]]:
        """Hydrostatic curves: volume, centre of buoyancy and waterplane over 25 plane heights from the keel to the
        deck at trims of -4, -2, 0, 2 and 4 deg (``draft_m`` the deepest point's depth), cut once for the CSV and
        the figure alike."""
        z = self.mesh.vertices[:, 2]
        heights = np.linspace(z.min() + 0.02 * (z.max() - z.min()), z.min() + 0.9 * (z.max() - z.min()), 25)
        return hull_mesh.curves(self.mesh, heights, np.radians((-4.0, -2.0, 0.0, 2.0, 4.0)))


def analyse_hull(path: str | Path | None, vehicle: Any, scale: float = 1.0,
                 density_kg_m3: float | None = None) -> HullAnalysis:
    """Load, check and analyse a hull mesh for ``vehicle`` (``path`` None: the shipped paper hull). A mesh that is not
    a hull (open, inward, another unit, too small to float the vehicle) raises :class:`InputError` (one line)."""
    rho = float(density_kg_m3 if density_kg_m3 is not None else vehicle.water_density_kg_m3)
    try:
        mesh = hull_mesh.load_hull_mesh(path if path is not None else paper_hull_path(), scale)
        hull_mesh.check_dimensions(mesh, float(vehicle.length_m), float(vehicle.hull_beam_m))
        keel = float(mesh.vertices[:, 2].min())
        level = hull_mesh.cut(mesh, keel + hull_mesh.design_draft_m(vehicle))
        cg = (float(vehicle.front_axle_fraction * vehicle.wheelbase_m), float(vehicle.cg_height_m))
        floating = hull_mesh.equilibrium(mesh, float(vehicle.mass_kg), cg, rho)
    except HullMeshError as exc:
        raise InputError(str(exc)) from None
    names = list(hull_mesh.hull_fields(floating))
    return HullAnalysis(mesh, vehicle, rho, level, floating, hull_mesh.hull_fields(floating),
                        {n: float(getattr(vehicle, n)) for n in names})


def trim_deg(hs: Hydrostatics) -> float:
    """The trim in degrees (bow up positive)."""
    return math.degrees(hs.trim_rad)
