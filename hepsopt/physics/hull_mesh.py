"""The hull from a triangle mesh: exact hydrostatics of the mesh cut by the water plane at any heave and trim.

The mesh is a closed, consistently wound surface with outward normals, in metres, in the **vehicle frame**: x forward,
y to port, z up, the origin at the rear wheels' ground contact (the vehicle's other points follow from its fields:
the CG ``front_axle_fraction * wheelbase_m`` ahead of it and ``cg_height_m`` above, the front contact at
``wheelbase_m``). :func:`load_hull_mesh` reads STL, OBJ or PLY with trimesh and checks it.

The attitude is a trim ``trim_rad`` (bow up positive: a rotation about the y axis through the origin) and the water
plane's height ``waterplane_z_m`` above the origin in the earth frame. :func:`cut` clips every triangle against the
plane (exactly: a triangle's wet part is a triangle or a quadrilateral) and integrates over the wet surface alone:

* volume and centre of buoyancy by the divergence theorem with the apex of every tetrahedron on the water plane, so
  the cap the plane cuts (which lies in that plane) adds nothing;
* the waterplane's area, centroid and second moments as minus the wet surface's projection on it (a closed surface
  projects to zero area), exact for the polynomials of degree two by the triangle moment formulas;
* a section's immersed area at any station the same way (the wet surface aft of the station, projected on it).

For a polyhedron every quantity is exact to rounding; the test suite checks a box, a trimmed box, a V-bottomed prism
and a pyramid against their closed forms to 1e-9. A curved hull is as exact as its mesh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: relative tolerance of a mesh's length and beam against the vehicle's (a mesh in other units fails it by 10^3)
DIMENSION_TOLERANCE = 0.15
#: a face whose outward normal points aft within this angle is the transom
TRANSOM_ANGLE_DEG = 10.0


class HullMeshError(ValueError):
    """A mesh that cannot be a hull (not closed, inconsistent normals, wrong units): one line, the file named."""


@dataclass(frozen=True)
class HullMesh:
    """A closed triangle mesh in the vehicle frame (m): ``vertices`` (n, 3), ``faces`` (m, 3) wound outward."""

    vertices: np.ndarray
    faces: np.ndarray
    source: str = ""

    @property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3): each face's three corners."""
        return self.vertices[self.faces]

    @property
    def volume_m3(self) -> float:
        """The enclosed volume (m3), positive for outward normals."""
        a, b, c = (self.triangles[:, i] for i in range(3))
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)

    @property
    def extents_m(self) -> tuple[float, float, float]:
        """Length, beam and depth of the mesh's bounding box (m)."""
        span = self.vertices.max(axis=0) - self.vertices.min(axis=0)
        return float(span[0]), float(span[1]), float(span[2])


@dataclass(frozen=True)
class Hydrostatics:
    """The hull cut by the water plane (SI; positions in the vehicle frame unless named ``_earth``).

    ``draft_m``: the deepest point below the plane; ``draft_mid_m``: the depth below the plane of the hull's bottom
    at the waterline's mid-length (Holtrop's mean draft T of a level hull); ``waterline_length_m`` and
    ``waterline_beam_m``: the waterplane's extents (earth x and y); ``midship_area_m2``: the immersed section at the
    waterline's mid-length; ``transom_area_m2``: the immersed area of the aft-facing faces (within
    :data:`TRANSOM_ANGLE_DEG` of the -x axis); ``second_moment_t_m4`` and ``second_moment_l_m4``: the waterplane's
    second moments about its centroid's x and y axes (BM = I / V)."""

    waterplane_z_m: float
    trim_rad: float
    volume_m3: float
    buoyancy_centre_m: tuple[float, float, float]
    buoyancy_centre_earth_m: tuple[float, float, float]
    wetted_surface_m2: float
    waterplane_area_m2: float
    waterplane_centroid_earth_m: tuple[float, float]
    second_moment_t_m4: float
    second_moment_l_m4: float
    waterline_length_m: float
    waterline_beam_m: float
    draft_m: float
    draft_mid_m: float
    midship_area_m2: float
    transom_area_m2: float

    @property
    def block_coefficient(self) -> float:
        """C_B = V / (L_WL B_WL T), T the mid-length draft."""
        return self.volume_m3 / (self.waterline_length_m * self.waterline_beam_m * self.draft_mid_m)

    @property
    def midship_coefficient(self) -> float:
        """C_M = A_M / (B_WL T)."""
        return self.midship_area_m2 / (self.waterline_beam_m * self.draft_mid_m)

    @property
    def waterplane_coefficient(self) -> float:
        """C_WP = A_WP / (L_WL B_WL)."""
        return self.waterplane_area_m2 / (self.waterline_length_m * self.waterline_beam_m)

    @property
    def lcb_percent(self) -> float:
        """The centre of buoyancy ahead of the waterline's mid-length, in % of L_WL (Holtrop's lcb)."""
        return 100.0 * (self.buoyancy_centre_earth_m[0] - self._mid_x) / self.waterline_length_m

    #: the immersed hull's frontal area: its forward-facing wet faces projected on a transverse plane (the section
    #: facing the flow; B T for a level box, B d for a box trimmed to stern depth d)
    frontal_area_m2: float = 0.0
    _mid_x: float = 0.0


def rotation(trim_rad: float) -> np.ndarray:
    """The vehicle frame to the earth frame at a trim (bow up positive): a rotation about y through the origin."""
    c, s = math.cos(trim_rad), math.sin(trim_rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def clip_below(tris: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """The parts of triangles ``tris`` (m, 3, 3) where ``distance`` (m, 3, the signed distance of each corner from a
    plane) is <= 0, as triangles wound like their parents: a triangle whole, a corner triangle or a quadrilateral in
    two. Exact: the cut points are where the distance, linear along an edge, is zero."""
    below = distance <= 0.0
    n_below = below.sum(axis=1)
    out = [tris[n_below == 3]]
    for count in (1, 2):
        pick = n_below == count
        if not pick.any():
            continue
        t, d, b = tris[pick], distance[pick], below[pick]
        # roll each triangle so that the lone vertex (below for one, above for two) comes first: the winding stays
        lone = np.argmax(b if count == 1 else ~b, axis=1)
        order = (lone[:, None] + np.arange(3)[None, :]) % 3
        t = np.take_along_axis(t, order[:, :, None], axis=1)
        d = np.take_along_axis(d, order, axis=1)
        p0, p1, p2 = t[:, 0], t[:, 1], t[:, 2]
        c01 = p0 + (d[:, 0] / (d[:, 0] - d[:, 1]))[:, None] * (p1 - p0)
        c02 = p0 + (d[:, 0] / (d[:, 0] - d[:, 2]))[:, None] * (p2 - p0)
        if count == 1:  # p0 below: the corner triangle
            out.append(np.stack([p0, c01, c02], axis=1))
        else:  # p0 above, p1 and p2 below: the quadrilateral c01, p1, p2, c02
            out.append(np.stack([c01, p1, p2], axis=1))
            out.append(np.stack([c01, p2, c02], axis=1))
    return np.concatenate(out, axis=0) if out else np.zeros((0, 3, 3))


def _moment2(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The mean of a coordinate squared over each triangle (exact: (a^2 + b^2 + c^2 + ab + bc + ca) / 6)."""
    return (a * a + b * b + c * c + a * b + b * c + c * a) / 6.0


def cut(mesh: HullMesh, waterplane_z_m: float, trim_rad: float = 0.0) -> Hydrostatics:
    """The mesh at trim ``trim_rad`` cut by the horizontal water plane at ``waterplane_z_m`` (earth frame, m)."""
    rot = rotation(trim_rad)
    earth = mesh.triangles @ rot.T
    wet = clip_below(earth, earth[:, :, 2] - waterplane_z_m)
    if len(wet) == 0:
        raise HullMeshError(f"the water plane at {waterplane_z_m:g} m is below the hull")
    a, b, c = wet[:, 0], wet[:, 1], wet[:, 2]
    cross = np.cross(b - a, c - a)  # twice the area times the outward normal
    origin = np.array([0.0, 0.0, waterplane_z_m])
    tet = np.einsum("ij,ij->i", a - origin, np.cross(b - origin, c - origin)) / 6.0
    volume = float(tet.sum())
    if volume <= 0.0:
        raise HullMeshError("no immersed volume: the normals point inward, or the plane is below the keel")
    centre_earth = ((a + b + c + origin) / 4.0 * tet[:, None]).sum(axis=0) / volume
    wetted = float(0.5 * np.linalg.norm(cross, axis=1).sum())
    proj_z = -0.5 * cross[:, 2]  # the waterplane's area elements (the cap is minus the wet surface's projection)
    area_wp = float(proj_z.sum())
    x_wp = float((proj_z * (a[:, 0] + b[:, 0] + c[:, 0]) / 3.0).sum() / area_wp)
    y_wp = float((proj_z * (a[:, 1] + b[:, 1] + c[:, 1]) / 3.0).sum() / area_wp)
    i_xx = float((proj_z * _moment2(a[:, 1], b[:, 1], c[:, 1])).sum()) - area_wp * y_wp**2
    i_yy = float((proj_z * _moment2(a[:, 0], b[:, 0], c[:, 0])).sum()) - area_wp * x_wp**2
    on_plane = wet.reshape(-1, 3)
    on_plane = on_plane[np.abs(on_plane[:, 2] - waterplane_z_m) <= 1e-12 * max(1.0, abs(waterplane_z_m))]
    x_lo, x_hi = float(on_plane[:, 0].min()), float(on_plane[:, 0].max())
    length = x_hi - x_lo
    beam = float(on_plane[:, 1].max() - on_plane[:, 1].min())
    x_mid = 0.5 * (x_lo + x_hi)
    midship = section_area(wet, x_mid)
    body = cross @ rot  # the faces' normals in the vehicle frame: the transom is a part of the hull at any trim
    unit = body / np.maximum(np.linalg.norm(body, axis=1), 1e-300)[:, None]
    aft = unit[:, 0] < -math.cos(math.radians(TRANSOM_ANGLE_DEG))
    transom = float(0.5 * np.abs(body[aft, 0]).sum())
    frontal = float(0.5 * np.clip(cross[:, 0], 0.0, None).sum())
    draft = waterplane_z_m - float(wet[:, :, 2].min())
    draft_mid = waterplane_z_m - _bottom_at(earth, x_mid)
    centre_body = tuple(float(v) for v in rot.T @ centre_earth)
    return Hydrostatics(
        waterplane_z_m=float(waterplane_z_m), trim_rad=float(trim_rad), volume_m3=volume,
        buoyancy_centre_m=centre_body, buoyancy_centre_earth_m=tuple(float(v) for v in centre_earth),
        wetted_surface_m2=wetted, waterplane_area_m2=area_wp, waterplane_centroid_earth_m=(x_wp, y_wp),
        second_moment_t_m4=i_xx, second_moment_l_m4=i_yy, waterline_length_m=length, waterline_beam_m=beam,
        draft_m=draft, draft_mid_m=draft_mid, midship_area_m2=midship, transom_area_m2=transom,
        frontal_area_m2=frontal, _mid_x=x_mid)


def section_area(wet: np.ndarray, station_m: float) -> float:
    """The immersed section's area at earth x = ``station_m`` of a wet surface (triangles, outward): the part aft of
    the station projected on it (its own cap and the waterplane's add nothing along x)."""
    aft = clip_below(wet, wet[:, :, 0] - station_m)
    if len(aft) == 0:
        return 0.0
    cross = np.cross(aft[:, 1] - aft[:, 0], aft[:, 2] - aft[:, 0])
    return float(-0.5 * cross[:, 0].sum())


def _bottom_at(earth: np.ndarray, x_m: float) -> float:
    """The lowest earth z of the hull's surface at earth x = ``x_m`` (where the station cuts the triangles)."""
    d = earth[:, :, 0] - x_m
    lows = []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        crosses = (d[:, i] <= 0.0) != (d[:, j] <= 0.0)
        if crosses.any():
            t = d[crosses, i] / (d[crosses, i] - d[crosses, j])
            lows.append(earth[crosses, i, 2] + t * (earth[crosses, j, 2] - earth[crosses, i, 2]))
    on = np.abs(d) <= 1e-12
    if on.any():
        lows.append(earth[:, :, 2][on])
    if not lows:
        raise HullMeshError(f"the station x = {x_m:g} m misses the hull")
    return float(np.min(np.concatenate(lows)))


def equilibrium(mesh: HullMesh, mass_kg: float, cg_m: tuple[float, float], rho_kg_m3: float,
                free_trim: bool = True) -> Hydrostatics:
    """The free floating position: the displaced mass equals ``mass_kg`` and (with ``free_trim``) the centre of
    buoyancy is under the CG (``cg_m`` = its x and z in the vehicle frame). Newton on (plane height, trim) with
    finite differences; raises :class:`HullMeshError` if the hull cannot carry the mass."""
    target = mass_kg / rho_kg_m3
    if target >= mesh.volume_m3:
        raise HullMeshError(f"the hull ({mesh.volume_m3 * rho_kg_m3:.0f} kg when awash) cannot float {mass_kg:g} kg")
    z_lo, z_hi = float(mesh.vertices[:, 2].min()), float(mesh.vertices[:, 2].max())
    h = z_lo + (z_hi - z_lo) * target / mesh.volume_m3
    trim = 0.0

    def residual(z: float, th: float) -> np.ndarray:
        hs = cut(mesh, z, th)
        r = [hs.volume_m3 / target - 1.0]
        if free_trim:
            x_g = cg_m[0] * math.cos(th) - cg_m[1] * math.sin(th)
            r.append((hs.buoyancy_centre_earth_m[0] - x_g) / max(mesh.extents_m[0], 1e-9))
        return np.array(r)

    for _ in range(50):
        r = residual(h, trim)
        if np.max(np.abs(r)) < 1e-12:
            break
        step_h, step_t = 1e-7 * max(z_hi - z_lo, 1e-3), 1e-7
        jac = np.empty((len(r), len(r)))
        jac[:, 0] = (residual(h + step_h, trim) - r) / step_h
        if free_trim:
            jac[:, 1] = (residual(h, trim + step_t) - r) / step_t
        delta = np.linalg.solve(jac, -r)
        h += float(delta[0])
        if free_trim:
            trim += float(np.clip(delta[1], -0.1, 0.1))
    else:
        raise HullMeshError(f"no floating position found for {mass_kg:g} kg (residual {np.max(np.abs(r)):.1e})")
    return cut(mesh, h, trim)


def load_hull_mesh(path: str | Path, scale: float = 1.0) -> HullMesh:
    """Read a hull mesh (STL, OBJ or PLY) with trimesh, in metres after ``scale``; checked: closed (watertight),
    consistently wound, outward. A failed check raises :class:`HullMeshError` naming the file."""
    import trimesh  # deferred: only a mesh hull needs it

    path = Path(path)
    if not path.is_file():
        raise HullMeshError(f"hull mesh {path}: no such file")
    if not 0.0 < scale <= 1e3:
        raise HullMeshError(f"hull mesh {path}: scale {scale:g} outside (0, 1000]")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # noqa: BLE001 (any reader failure is one line)
        raise HullMeshError(f"hull mesh {path}: cannot read it ({type(exc).__name__}: {exc})") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise HullMeshError(f"hull mesh {path}: no triangles in it")
    if not loaded.is_watertight:
        open_edges = int(len(trimesh.grouping.group_rows(loaded.edges_sorted, require_count=1)))
        raise HullMeshError(f"hull mesh {path}: not closed (watertight): {open_edges} edges belong to one face only")
    if not loaded.is_winding_consistent:
        raise HullMeshError(f"hull mesh {path}: the faces' winding is inconsistent (some normals point inward)")
    mesh = HullMesh(np.asarray(loaded.vertices, float) * scale, np.asarray(loaded.faces, np.int64), str(path))
    if mesh.volume_m3 <= 0.0:
        raise HullMeshError(f"hull mesh {path}: the normals point inward (enclosed volume {mesh.volume_m3:.4g} m3)")
    return mesh


def check_dimensions(mesh: HullMesh, length_m: float, beam_m: float, tolerance: float = DIMENSION_TOLERANCE) -> None:
    """The mesh's length and beam against the vehicle's ``length_m`` and ``hull_beam_m`` within ``tolerance``
    (relative): a mesh in millimetres or inches fails with the scale that would fit."""
    check_extents(float(mesh.extents_m[0]), float(mesh.extents_m[1]), length_m, beam_m, mesh.source, tolerance)


def check_extents(mesh_length_m: float, mesh_beam_m: float, length_m: float, beam_m: float, source: str,
                  tolerance: float = DIMENSION_TOLERANCE) -> None:
    """:func:`check_dimensions` on a mesh's length and beam read before (``source`` names it)."""
    for what, got, want in (("length", mesh_length_m, length_m), ("beam", mesh_beam_m, beam_m)):
        if abs(got / want - 1.0) > tolerance:
            raise HullMeshError(f"hull mesh {source}: {what} {got:.4g} m against the vehicle's {want:.4g} m "
                                f"(allowed within {100 * tolerance:.0f} %): a scale of {want / got:.4g} would fit")


def hull_fields(hs: Hydrostatics) -> dict[str, float]:
    """The vehicle's hull fields (those the coefficient model takes) measured on the mesh at ``hs``."""
    return {"hull_waterline_length_m": hs.waterline_length_m, "hull_beam_m": hs.waterline_beam_m,
            "block_coefficient": hs.block_coefficient, "midship_coefficient": hs.midship_coefficient,
            "waterplane_coefficient": hs.waterplane_coefficient, "lcb_percent": hs.lcb_percent,
            "transom_area_m2": hs.transom_area_m2}


def box_mesh(length_m: float, beam_m: float, depth_m: float, x0_m: float = 0.0) -> HullMesh:
    """A closed box from x0 to x0 + L, y in [-B/2, B/2], z in [0, D] (the validation's hull)."""
    return loft([(x0_m, _rect(beam_m, 0.0, depth_m)), (x0_m + length_m, _rect(beam_m, 0.0, depth_m))])


def _rect(beam_m: float, z_lo: float, z_hi: float) -> np.ndarray:
    """A section (y, z), counter-clockwise seen from ahead: starboard bottom, port bottom, port top, starboard top."""
    b = 0.5 * beam_m
    return np.array([[-b, z_lo], [b, z_lo], [b, z_hi], [-b, z_hi]])


def loft(stations: list[tuple[float, np.ndarray]]) -> HullMesh:
    """A closed mesh through sections (x, (k, 2) array of y, z counter-clockwise seen from ahead, the same k at
    every station), its end sections capped: the hull generator's and the validation's building block."""
    k = len(stations[0][1])
    verts = np.array([[x, y, z] for x, sec in stations for y, z in sec], float)
    faces = []
    for i in range(len(stations) - 1):
        for j in range(k):
            a, b = i * k + j, i * k + (j + 1) % k
            c, d = a + k, b + k
            faces += [[a, d, c], [a, b, d]]
    last = (len(stations) - 1) * k
    faces += [[0, j + 1, j] for j in range(1, k - 1)]  # the aft cap, normal -x
    faces += [[last, last + j, last + j + 1] for j in range(1, k - 1)]  # the fore cap, normal +x
    return HullMesh(verts, np.array(faces, np.int64), "loft")


def write_stl(mesh: HullMesh, path: str | Path, header: str = "hepsopt hull") -> Path:
    """The mesh as an ASCII STL (deterministic: the shipped mesh is compared with its generator byte for byte)."""
    lines = [f"solid {header}"]
    for tri in mesh.triangles:
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        n = n / max(float(np.linalg.norm(n)), 1e-300)
        lines.append(f"  facet normal {n[0]:.9e} {n[1]:.9e} {n[2]:.9e}\n    outer loop")
        lines += [f"      vertex {p[0]:.9e} {p[1]:.9e} {p[2]:.9e}" for p in tri]
        lines.append("    endloop\n  endfacet")
    lines.append(f"endsolid {header}")
    from ..outdir import write_text

    return write_text(path, "\n".join(lines) + "\n")


def curves(mesh: HullMesh, heights_m: np.ndarray, trims_rad: np.ndarray) -> list[dict[str, Any]]:
    """Hydrostatics over a grid of plane heights and trims, one row each (heights below the keel skipped)."""
    rows = []
    for trim in trims_rad:
        for z in heights_m:
            try:
                hs = cut(mesh, float(z), float(trim))
            except HullMeshError:
                continue
            rows.append({"trim_deg": math.degrees(trim), "waterplane_z_m": z, "draft_m": hs.draft_m,
                         "draft_mid_m": hs.draft_mid_m,
                         "volume_m3": hs.volume_m3, "lcb_x_m": hs.buoyancy_centre_m[0],
                         "vcb_z_m": hs.buoyancy_centre_m[2], "waterplane_area_m2": hs.waterplane_area_m2,
                         "wetted_surface_m2": hs.wetted_surface_m2})
    return rows


# --- the paper's vehicle as a mesh (an assumption: the paper shows its CAD hull but gives no lines) -----------------
#: the shipped hull's shape parameters (the bow's taper from the waterline's mid-length, so the midship section is
#: the full beam's); the transom's width and the stern's rise fitted by :func:`fit_paper_hull` to the
#: coefficient model's C_WP and C_B at the design waterline (``python docs/make_hull_mesh.py`` fits them again)
PAPER_HULL = {"depth_m": 0.8, "bilge_chamfer_m": 0.1, "stern_taper_m": 1.0, "stern_width_fraction": 0.48910620177702896,
              "bow_width_fraction": 0.05, "bow_taper_start_m": 0.9795, "stern_rise_m": 0.06969697956484996}
#: the fitted two of :data:`PAPER_HULL`
PAPER_HULL_FITTED = ("stern_width_fraction", "stern_rise_m")
#: stations along each taper and the rake (the mesh is exact for its own polyhedron; these resolve the curves)
PAPER_HULL_STATIONS = 12


def paper_hull(vehicle: Any, depth_m: float, bilge_chamfer_m: float, stern_taper_m: float, stern_width_fraction: float,
               bow_width_fraction: float, bow_taper_start_m: float, stern_rise_m: float,
               stations: int = PAPER_HULL_STATIONS) -> HullMesh:
    """A barge-like hull on the vehicle's Table 1 dimensions, in the vehicle frame (the origin at the rear wheels'
    ground contact): vertical sides with a chamfered bilge; a flat keel ``ground_clearance_m`` above the ground that
    rises by ``stern_rise_m`` over the last ``stern_taper_m`` to the transom (``rear_overhang_m`` aft of the rear
    wheels) and, at the bow, a straight rake through the design waterline's end (``hull_waterline_length_m`` ahead of
    the transom) up to the deck ``depth_m`` above the keel at the stem (``length_m`` ahead of the transom); in plan
    the full ``hull_beam_m``, tapering linearly to ``stern_width_fraction`` of it at the transom over ``stern_taper_m``
    and to ``bow_width_fraction`` at the stem from ``bow_taper_start_m`` (vehicle frame x)."""
    keel, beam = float(vehicle.ground_clearance_m), float(vehicle.hull_beam_m)
    draft = design_draft_m(vehicle)
    x_stern = -float(vehicle.rear_overhang_m)
    x_wl = x_stern + float(vehicle.hull_waterline_length_m)
    x_stem = x_stern + float(vehicle.length_m)
    rake_start = x_wl - (x_stem - x_wl) * draft / (depth_m - draft)
    if not x_stern + stern_taper_m < bow_taper_start_m < x_stem:
        raise HullMeshError(f"bow_taper_start_m {bow_taper_start_m:g} outside "
                            f"({x_stern + stern_taper_m:g}, {x_stem:g})")
    if not 0.0 <= stern_rise_m < draft:
        raise HullMeshError(f"stern_rise_m {stern_rise_m:g} outside [0, {draft:g})")
    xs = np.unique(np.concatenate([np.linspace(x_stern, x_stern + stern_taper_m, stations),
                                   np.linspace(bow_taper_start_m, x_stem, stations),
                                   np.linspace(rake_start, x_stem, stations)]))

    def half_width(x: float) -> float:
        f = 1.0
        if x < x_stern + stern_taper_m:
            f = stern_width_fraction + (1.0 - stern_width_fraction) * (x - x_stern) / stern_taper_m
        elif x > bow_taper_start_m:
            f = 1.0 + (bow_width_fraction - 1.0) * (x - bow_taper_start_m) / (x_stem - bow_taper_start_m)
        return 0.5 * beam * f

    def bottom(x: float) -> float:  # the keel's height: the stern's run, the flat, the rake
        if x < x_stern + stern_taper_m:
            return keel + stern_rise_m * (x_stern + stern_taper_m - x) / stern_taper_m
        return keel + min(max(x - rake_start, 0.0) * draft / (x_wl - rake_start), depth_m - 0.01)

    deck = keel + depth_m
    sections = []
    for x in xs:
        b, z0 = half_width(float(x)), bottom(float(x))
        c = min(bilge_chamfer_m, 0.45 * (deck - z0), 0.45 * b)
        sections.append((float(x), np.array([[-b, z0 + c], [-b + c, z0], [b - c, z0], [b, z0 + c], [b, deck],
                                             [-b, deck]])))
    mesh = loft(sections)
    return HullMesh(mesh.vertices, mesh.faces, "paper_hull")


def design_draft_m(vehicle: Any) -> float:
    """The coefficient model's design draft: T = m / (rho L_WL B C_B) at ``hull_design_mass_kg`` (sea water)."""
    return float(vehicle.hull_design_mass_kg / (1025.0 * vehicle.hull_waterline_length_m * vehicle.hull_beam_m
                                                 * vehicle.block_coefficient))


def fit_paper_hull(vehicle: Any) -> dict[str, float]:
    """:data:`PAPER_HULL` with :data:`PAPER_HULL_FITTED` solved so that the level hull at the design draft has the
    vehicle's waterplane and block coefficients (L_WL, B and T match by construction)."""
    from scipy.optimize import least_squares

    fixed = {k: v for k, v in PAPER_HULL.items() if k not in PAPER_HULL_FITTED}
    draft = design_draft_m(vehicle)

    def residual(z: np.ndarray) -> np.ndarray:
        mesh = paper_hull(vehicle, **fixed, stern_width_fraction=float(z[0]), stern_rise_m=float(z[1]))
        hs = cut(mesh, float(vehicle.ground_clearance_m) + draft)
        return np.array([hs.waterplane_coefficient - vehicle.waterplane_coefficient,
                         hs.block_coefficient - vehicle.block_coefficient])

    fit = least_squares(residual, [0.6, 0.3 * draft], bounds=([0.05, 0.0], [1.0, 0.95 * draft]), xtol=1e-15,
                        ftol=1e-15, gtol=1e-15)
    return {**fixed, "stern_width_fraction": float(fit.x[0]), "stern_rise_m": float(fit.x[1])}


def on_ramp(mesh: HullMesh, slipway_angle_rad: float, stern_depth_m: float) -> Hydrostatics:
    """The hull with both axles on the ramp (pitched bow up by the slipway's angle, the wheels' contacts on it; the
    vehicle frame's origin, the rear contact, on the ramp) and its deepest point ``stern_depth_m`` below the still
    water: the exact cut the slipway's wedge models approximate."""
    earth = mesh.vertices @ rotation(slipway_angle_rad).T
    return cut(mesh, float(earth[:, 2].min()) + stern_depth_m, slipway_angle_rad)
