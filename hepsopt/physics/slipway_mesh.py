"""The slipway from a hull mesh (model option ``hull = mesh``): the floating approach, the pitch-up and the grounded
hull, each from the mesh's exact cuts (:mod:`hepsopt.physics.hull_mesh`) through one C2 surrogate.

**The surrogate.** The mesh is cut once on a grid of trims phi (bow up) and water-plane heights z_w (above the rear
wheels' contact, earth frame: the frame of :mod:`hull_mesh`), and each quantity the slipway needs is interpolated
by a tensor-product cubic B-spline (CasADi's ``bspline`` interpolant: C2 in both, so the NLP stays smooth): the
immersed volume V, its first moment M_x = V x_B (earth x about the rear contact), the waterline's length and beam,
the wetted surface, the frontal area (the section facing the flow) and the transom's immersed area (the deepest
draft is exact: the water plane over the lowest of the hull's lower corners). The table depends on the mesh alone;
it is written once to the kernel cache's folder (:func:`hepsopt.ocp.compiled.cache_dir`). Its error against the exact
cut is stated in :data:`SURROGATE_ERROR` and tested.

**The attitude, from the geometry and the wheel contacts** (quasi-static: the hull's trim follows its balance).

- *Afloat*: (phi_0, z_0) with rho V = m and the centre of buoyancy under the CG.
- *Pitch-up*, from the front wheels' first contact with the ramp to the rear wheels' touchdown: the front contact
  is on the ramp at the height eta = L_wb sin(phi) - z_w above the water, the rear wheels clear of it, and the trim
  balances the moments about the front contact, ``m (x_G - x_f) = rho (M_x - x_f V)`` (earth x; x_f = L_wb cos
  phi). Climbing ds along the ramp raises eta by sin(theta) ds.
- *Grounded*, from touchdown (phi = theta, where the rear axle's load is just zero) on: both axles on the ramp,
  z_w = z_toe - s sin(theta), until the lowest point of the hull leaves the water.

The distance s along the ramp is 0 at touchdown (the toe) and -s_p at the first contact, as in the wedge model.
The balanced path is computed once per vehicle (its mass, CG, wheelbase and the water's density: the option
``hull_vehicle``, which :func:`bind` sets), by Newton steps on the surrogate to round-off, and the NLP reads it
through cubic B-splines of the trim (the toe) and of the front contact's height (the pitch-up): one NLP serves every
slipway angle, friction and speed of a vehicle; another mass builds another.

**The forces.** On the balanced path the trim does no work (dU/dphi = 0), so the weight and the buoyancy push back
along the ramp with ``(W - B) sin(theta)`` in all three states (the derivative of their potential along s); the
front wheels carry ``(W - B) cos(theta)`` over the pitch-up, and grounded the moments about the rear contact split
it, ``N_f L_wb = W x_G - rho g M_x``. Where the states meet, the trim, the buoyancy, the loads and that force are
continuous (touchdown is where the balance about the front contact puts zero load on the rear axle).

Valid where the table is (:data:`TRIM_RANGE_DEG`), for a hull clear of the ramp (the mesh above the wheels' ground
line); the bow's clearance over the ramp during the pitch-up is not modelled (the approach angle).
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from . import hull_mesh
from .ranges import Range, outputs
from .smooth import select, smax, smin

#: the table's trims (deg): bow down afloat to the steepest ramp with a margin
TRIM_RANGE_DEG = (-8.0, 26.0)
TRIM_STEP_DEG = 1.0
#: the table's water-plane step (m)
HEIGHT_STEP_M = 0.03
#: the table's channels, in order
CHANNELS = ("volume_m3", "moment_x_m4", "waterline_length_m", "waterline_beam_m", "wetted_surface_m2",
            "frontal_area_m2", "transom_area_m2")
#: bump when the table's content changes (the disk cache's key)
TABLE_VERSION = "4"
#: the surrogate's error against the exact cut along a slipway (tests/test_slipway_mesh.py, the shipped hull at 6, 10
#: and 20 deg from the first contact to the emergence): V and M_x relative to the displaced volume (times the mesh's
#: length), the rest relative to the quantity (at least 0.1 of its unit), where the hull displaces 5 % of its
#: floating volume or more (below that the waterplane's extents jump as the last corner leaves the water). Measured
#: worst: V 4.6e-4, M_x 1e-4, L 1.9 %, B 0.9 %, S 1.4 %, frontal area 2.1 %, transom 0.3e-3 m2
SURROGATE_ERROR = {"volume_m3": 1e-3, "moment_x_m4": 1e-3, "waterline_length_m": 0.03, "waterline_beam_m": 0.03,
                   "wetted_surface_m2": 0.03, "frontal_area_m2": 0.03, "transom_area_m2": 0.03}
#: Newton steps (numeric, once per vehicle): afloat (level, then trimmed, twice as many) and at each point of the
#: pitch curve from the last; on the shipped hull at 600-1200 kg and 3-25 deg the last step changes the answer by
#: < 1e-11 (rad, m)
NEWTON_AFLOAT = 4
NEWTON_TOE = 4

MESH_SLIPWAY_RANGES: tuple[Range, ...] = (
    Range("slipway_mesh", "trim_deg", TRIM_RANGE_DEG[0], TRIM_RANGE_DEG[1],
          "the mesh surrogate's table of trims (hepsopt/physics/slipway_mesh.py)"),
)

SHIPPED_MESH = Path(__file__).resolve().parent.parent / "data" / "paper_hull.stl"


@dataclass(frozen=True, eq=False)
class HullTable:
    """A mesh's hydrostatics on a grid of trims (rad) and water-plane heights (m), and its surrogate.

    ``values`` (n_trim, n_height, channels) per :data:`CHANNELS`, zero where the plane is below the hull;
    ``bottom`` the lower hull's corners (x, z) in the vehicle frame (the lowest point at any trim is one of them)."""

    source: str
    trims_rad: np.ndarray
    heights_m: np.ndarray
    values: np.ndarray
    bottom: np.ndarray
    volume_m3: float
    #: the mesh's bounding box: (x, y, z) lows and highs (m)
    bounds_m: np.ndarray

    @functools.cached_property
    def spline(self) -> ca.Function:
        """(trim, height) -> the channels: a cubic tensor-product B-spline through the table (C2)."""
        flat = np.transpose(self.values, (1, 0, 2)).reshape(-1)
        return ca.interpolant("hull_table", "bspline", [list(self.trims_rad), list(self.heights_m)], flat, {})

    def at(self, trim_rad: Any, height_m: Any) -> dict[str, Any]:
        """The surrogate's channels at a trim (rad) and water-plane height (m): floats or CasADi symbols."""
        x = self.spline(ca.vertcat(trim_rad, height_m))
        return {name: x[i] for i, name in enumerate(CHANNELS)}

    def lowest_m(self, trim_rad: Any) -> Any:
        """Height (m, earth, above the rear contact) of the hull's lowest point at a trim: exact (the lower corners)."""
        c, s = ca.cos(trim_rad), ca.sin(trim_rad)
        low = None
        for x, z in self.bottom:
            h = x * s + z * c
            low = h if low is None else ca.fmin(low, h)
        return low


def _lower_corners(mesh: hull_mesh.HullMesh) -> np.ndarray:
    """The lower convex hull of the mesh's side view (x, z): the points the lowest point at any trim is among."""
    pts = sorted({(round(float(x), 12), round(float(z), 12)) for x, _, z in mesh.vertices})
    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and ((lower[-1][0] - lower[-2][0]) * (p[1] - lower[-2][1])
                                   - (lower[-1][1] - lower[-2][1]) * (p[0] - lower[-2][0])) <= 0.0:
            lower.pop()
        lower.append(p)
    return np.array(lower)


def _heights(mesh: hull_mesh.HullMesh, trims: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """The grid of plane heights: from below the lowest point at any trim to below the highest point's least height
    (so the hull is never awash); and the lowest point's height at each trim."""
    lows, highs = [], []
    for t in trims:
        z = mesh.vertices @ hull_mesh.rotation(float(t)).T
        lows.append(z[:, 2].min())
        highs.append(z[:, 2].max())
    lo, hi = min(lows) - HEIGHT_STEP_M, min(highs) - 0.5 * HEIGHT_STEP_M
    n = int(math.ceil((hi - lo) / HEIGHT_STEP_M)) + 1
    return np.linspace(lo, hi, n), [float(v) for v in lows]


def build_table(mesh: hull_mesh.HullMesh, source: str = "") -> HullTable:
    """Cut ``mesh`` on the table's grid (about 1,700 exact cuts, a few seconds)."""
    lo, hi = (math.radians(a) for a in TRIM_RANGE_DEG)
    trims = np.linspace(lo, hi, int(round((TRIM_RANGE_DEG[1] - TRIM_RANGE_DEG[0]) / TRIM_STEP_DEG)) + 1)
    heights, lows = _heights(mesh, trims)
    values = np.zeros((trims.size, heights.size, len(CHANNELS)))
    for i, (t, low) in enumerate(zip(trims, lows, strict=True)):
        for j, z in enumerate(heights):
            if z <= low + 1e-9:
                continue
            hs = hull_mesh.cut(mesh, float(z), float(t))
            values[i, j] = (hs.volume_m3, hs.volume_m3 * hs.buoyancy_centre_earth_m[0], hs.waterline_length_m,
                            hs.waterline_beam_m, hs.wetted_surface_m2, hs.frontal_area_m2, hs.transom_area_m2)
    return HullTable(source, trims, heights, values, _lower_corners(mesh), mesh.volume_m3,
                     np.array([mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)]))


def _cache_file(data: bytes, scale: float) -> Path | None:
    from ..ocp.compiled import cache_dir

    root = cache_dir()
    if root is None:
        return None
    key = hashlib.sha256(data + repr((scale, TRIM_RANGE_DEG, TRIM_STEP_DEG, HEIGHT_STEP_M, CHANNELS,
                                      TABLE_VERSION)).encode()).hexdigest()[:24]
    return root / "hull_tables" / f"{key}.npz"


def mesh_path(path: str) -> Path:
    """The mesh a ``hull_mesh`` option names ('' the shipped paper hull)."""
    return Path(path) if path else SHIPPED_MESH


@functools.lru_cache(maxsize=8)
def hull_table(path: str = "", scale: float = 1.0) -> HullTable:
    """The surrogate table of the mesh at ``path`` ('' the shipped one), read from the cache or cut and cached.
    Raises :class:`~hepsopt.physics.hull_mesh.HullMeshError` for a bad mesh (one line)."""
    file = mesh_path(path)
    if not file.is_file():
        raise hull_mesh.HullMeshError(f"hull mesh {file}: no such file")
    cache = _cache_file(file.read_bytes(), scale)  # a table is cached only for a mesh that passed the checks
    if cache is not None and cache.is_file():
        try:
            z = np.load(cache)
            return HullTable(str(file), z["trims"], z["heights"], z["values"], z["bottom"], float(z["volume"]),
                             z["bounds"])
        except (OSError, KeyError, ValueError):
            pass
    mesh = hull_mesh.load_hull_mesh(file, scale)
    length = float(mesh.extents_m[0])
    if not 1.0 <= length <= 30.0:
        raise hull_mesh.HullMeshError(f"hull mesh {file}: {length:.4g} m long after hull_mesh_scale = {scale:g} (a "
                                      f"vehicle's hull is 1 to 30 m: a mesh in mm needs hull_mesh_scale = 0.001)")
    table = build_table(mesh, str(file))
    if cache is not None:
        try:
            cache.parent.mkdir(parents=True, exist_ok=True)
            tmp = cache.with_suffix(f".{id(table)}.tmp.npz")
            np.savez(tmp, trims=table.trims_rad, heights=table.heights_m, values=table.values, bottom=table.bottom,
                     volume=table.volume_m3, bounds=table.bounds_m)
            tmp.replace(cache)
        except OSError:
            pass
    return table


def options_table(options: Any) -> HullTable:
    """The table of the mesh a model's options name."""
    return hull_table(options.hull_mesh, float(options.hull_mesh_scale or 1.0))


# --- the attitude ------------------------------------------------------------------------------------------------

def _cg(vehicle: Any) -> tuple[Any, Any]:
    return vehicle.front_axle_fraction * vehicle.wheelbase_m, vehicle.cg_height_m


def _cg_x_earth(trim_rad: Any, vehicle: Any) -> Any:
    x_g, z_g = _cg(vehicle)
    return x_g * ca.cos(trim_rad) - z_g * ca.sin(trim_rad)


def _front_balance(table: HullTable, trim_rad: Any, height_m: Any, mass_kg: Any, rho: Any, x_g: Any, z_g: Any,
                   wheelbase_m: Any) -> Any:
    """Moments about the front contact (kg m, per g): the weight's minus the buoyancy's; zero on the pitch-up."""
    x_f = wheelbase_m * ca.cos(trim_rad)
    q = table.at(trim_rad, height_m)
    x_ge = x_g * ca.cos(trim_rad) - z_g * ca.sin(trim_rad)
    return mass_kg * (x_ge - x_f) - rho * (q["moment_x_m4"] - x_f * q["volume_m3"])


@functools.lru_cache(maxsize=8)
def _steps(table: HullTable) -> dict[str, ca.Function]:
    """The Newton steps on the surrogate, each a CasADi function (w = [m, rho, x_G, z_G, L_wb]):

    ``level`` (z, V) -> z on V(0, z) = V; ``float`` (phi, z, V, w) -> (phi, z) on V = V and M_x = V x_G;
    ``toe`` (z, phi, w) -> z on the front balance at a trim."""
    t, z, v = ca.SX.sym("t"), ca.SX.sym("z"), ca.SX.sym("v")
    w = ca.SX.sym("w", 5)
    level = table.spline(ca.vertcat(0.0, z))[0] - v
    q = table.spline(ca.vertcat(t, z))
    r = ca.vertcat(q[0] - v, (q[1] - v * (w[2] * ca.cos(t) - w[3] * ca.sin(t))) / table.volume_m3)
    tz = ca.vertcat(t, z)
    toe = _front_balance(table, t, z, w[0], w[1], w[2], w[3], w[4])
    return {"level": ca.Function("level_step", [z, v], [z - level / ca.jacobian(level, z)]),
            "float": ca.Function("float_step", [t, z, v, w], [tz - ca.solve(ca.jacobian(r, tz), r)]),
            "toe": ca.Function("toe_step", [z, t, w], [z - toe / ca.jacobian(toe, z)])}


def vehicle_key(vehicle: Any) -> str:
    """The vehicle's fields a mesh hull's pitch-up depends on, as the model option ``hull_vehicle`` carries them:
    mass (kg), water density (kg/m3), CG x and z (m, vehicle frame) and wheelbase (m)."""
    x_g, z_g = _cg(vehicle)
    return ",".join(repr(float(v)) for v in (vehicle.mass_kg, vehicle.water_density_kg_m3, x_g, z_g,
                                              vehicle.wheelbase_m))


@dataclass(frozen=True, eq=False)
class PitchCurve:
    """A vehicle's balanced path on a mesh hull, numeric (SI): afloat (trim, plane height), and from there the
    front-contact balance over trims up to the table's last: the plane height and the front contact's height over
    the water at each trim (``by_trim``: phi -> (z_w, eta), at touchdown phi = theta) and its inverse
    (``by_contact``: eta -> phi), cubic B-splines through points where the balance closes to round-off."""

    float_trim_rad: float
    float_height_m: float
    trims_rad: np.ndarray
    heights_m: np.ndarray
    contact_heights_m: np.ndarray

    @functools.cached_property
    def by_trim(self) -> ca.Function:
        flat = np.column_stack([self.heights_m, self.contact_heights_m]).reshape(-1)
        return ca.interpolant("pitch_by_trim", "bspline", [list(self.trims_rad)], flat, {})

    @functools.cached_property
    def by_contact(self) -> ca.Function:
        return ca.interpolant("pitch_by_contact", "bspline", [list(self.contact_heights_m)], self.trims_rad, {})


#: points of a pitch curve (evenly in trim, from afloat to the table's last trim but one degree)
CURVE_POINTS = 120


@functools.lru_cache(maxsize=64)
def pitch_curve(table: HullTable, key: str) -> PitchCurve:
    """The :class:`PitchCurve` of the vehicle ``key`` (:func:`vehicle_key`) on ``table``. Raises
    :class:`~hepsopt.physics.hull_mesh.HullMeshError` where the hull cannot float the vehicle or its pitch-up does not
    rise monotonically."""
    mass, rho, x_g, z_g, lwb = (float(v) for v in key.split(","))
    steps = _steps(table)
    target, w = mass / rho, [mass, rho, x_g, z_g, lwb]
    if target >= 0.98 * table.volume_m3:
        raise hull_mesh.HullMeshError(f"hull mesh {table.source}: it cannot float {mass:g} kg "
                                      f"({table.volume_m3 * rho:.0f} kg when awash)")
    z = float(table.heights_m[-1])
    for _ in range(NEWTON_AFLOAT):  # level first: the trimmed balance's start
        z = float(steps["level"](z, target))
    tz = ca.DM([0.0, z])
    for _ in range(2 * NEWTON_AFLOAT):
        tz = steps["float"](tz[0], tz[1], target, w)
    trim0, height0 = float(tz[0]), float(tz[1])
    lo, hi = (math.radians(a) for a in TRIM_RANGE_DEG)
    if not lo < trim0 < hi or abs(float(table.at(trim0, height0)["volume_m3"]) / target - 1.0) > 1e-9:
        raise hull_mesh.HullMeshError(f"hull mesh {table.source}: no floating position found for {mass:g} kg "
                                      f"within the table's trims ({TRIM_RANGE_DEG[0]:g} to {TRIM_RANGE_DEG[1]:g} deg)")
    trims = np.linspace(trim0, hi - math.radians(1.0), CURVE_POINTS)
    heights = np.empty_like(trims)
    z = height0
    for i, phi in enumerate(trims):
        for _ in range(NEWTON_TOE):
            z = float(steps["toe"](z, phi, w))
        heights[i] = z
    contact = lwb * np.sin(trims) - heights
    if np.any(np.diff(contact) <= 0.0):
        raise hull_mesh.HullMeshError(f"hull mesh {table.source}: its pitch-up does not rise monotonically with the "
                                      "trim (the front contact's balance has more than one trim)")
    return PitchCurve(trim0, height0, trims, heights, contact)


@dataclass(frozen=True)
class MeshHull:
    """A model's mesh hull: the table (the mesh's) and the pitch curve (the vehicle's on it)."""

    table: HullTable
    curve: PitchCurve


def bind(options: Any, vehicle: Any) -> Any:
    """``options`` with ``hull_vehicle`` set to a numeric vehicle's :func:`vehicle_key` (unchanged without a mesh
    hull). Every model built from the options then carries that vehicle's pitch-up."""
    if options.hull != "mesh":
        return options
    key = vehicle_key(vehicle)
    return options if options.hull_vehicle == key else options.replace(hull_vehicle=key)


def options_hull(options: Any) -> MeshHull:
    """The :class:`MeshHull` a model's options name (``bind`` them to a vehicle first)."""
    if not options.hull_vehicle:
        raise ValueError("hull = mesh: the model options carry no vehicle (slipway_mesh.bind them first)")
    table = options_table(options)
    return MeshHull(table, pitch_curve(table, options.hull_vehicle))


@dataclass(frozen=True)
class MeshToe:
    """What a slipway fixes with a mesh hull (m, rad): the floating attitude, the front contact's height over the
    water at the first contact and at touchdown, the water-plane height at touchdown, the deepest draft there
    (``draft_m``, what the wedge model calls d_max: the hull leaves the water ``draft_m / sin(theta)`` after the toe),
    and the pitch-up's length."""

    float_trim_rad: Any
    float_height_m: Any
    contact_height_m: Any
    toe_contact_height_m: Any
    toe_height_m: Any
    draft_m: Any
    pitch_up_m: Any


def mesh_toe(slipway_angle_rad: Any, hull: MeshHull) -> MeshToe:
    """The :class:`MeshToe` of a slipway (floats or CasADi symbols)."""
    c = hull.curve
    at = c.by_trim(slipway_angle_rad)
    toe_height, toe_contact = at[0], at[1]
    contact = c.contact_heights_m[0]
    draft = toe_height - hull.table.lowest_m(slipway_angle_rad)
    return MeshToe(c.float_trim_rad, c.float_height_m, contact, toe_contact, toe_height, draft,
                   (toe_contact - contact) / ca.sin(slipway_angle_rad))


def attitude(distance_m: Any, slipway_angle_rad: Any, vehicle: Any, hull: MeshHull, at_toe: MeshToe
             ) -> tuple[Any, Any]:
    """(trim rad, water-plane height m) at ``distance_m`` along the ramp: afloat before the first contact, the
    balanced pitch-up, then grounded."""
    sin_t = ca.sin(slipway_angle_rad)
    eta = at_toe.toe_contact_height_m + distance_m * sin_t
    span = at_toe.toe_contact_height_m - at_toe.contact_height_m
    share = smin(smax((eta - at_toe.contact_height_m) / span, 0.0), 1.0)  # clamped: every branch stays in the table
    eta_c = at_toe.contact_height_m + share * span
    phi = hull.curve.by_contact(eta_c)
    pitch_height = vehicle.wheelbase_m * ca.sin(phi) - eta_c
    grounded_height = at_toe.toe_height_m - smax(distance_m, 0.0) * sin_t
    trim = select(distance_m >= 0.0, slipway_angle_rad + 0.0 * phi,
                  select(share <= 0.0, at_toe.float_trim_rad + 0.0 * phi, phi))
    height = select(distance_m >= 0.0, grounded_height,
                    select(share <= 0.0, at_toe.float_height_m + 0.0 * phi, pitch_height))
    return trim, height


def body_point_depth(x_m: Any, z_m: Any, trim_rad: Any, height_m: Any) -> Any:
    """Depth (m) below the water of the vehicle-frame point (x, z) at an attitude (negative above it)."""
    return height_m - (x_m * ca.sin(trim_rad) + z_m * ca.cos(trim_rad))


def stern_depth(distance_m: Any, slipway_angle_rad: Any, vehicle: Any, hull: MeshHull, at_toe: MeshToe) -> Any:
    """Depth (m) of the stern's keel (``rear_overhang_m`` behind the rear contact, ``ground_clearance_m`` up): the
    propeller's reference, as in the wedge model."""
    trim, height = attitude(distance_m, slipway_angle_rad, vehicle, hull, at_toe)
    return body_point_depth(-vehicle.rear_overhang_m, vehicle.ground_clearance_m, trim, height)


def slipway_state(distance_m: Any, slipway_angle_rad: Any, vehicle: Any, hull: MeshHull,
                  at_toe: MeshToe | None = None) -> dict[str, Any]:
    """Everything the transition's forces take from the hull at ``distance_m`` (m): the attitude, the immersed hull
    (surrogate channels; zero once it has left the water) and its deepest draft (m, exact), the buoyancy (N), the
    grade force (W - B) sin(theta) and the axle loads (N), the CG's height (m above the toe's rear contact) and the
    validity outputs."""
    at_toe = mesh_toe(slipway_angle_rad, hull) if at_toe is None else at_toe
    table = hull.table
    trim, height = attitude(distance_m, slipway_angle_rad, vehicle, hull, at_toe)
    q = table.at(trim, height)
    low = table.lowest_m(trim)
    wet = height > low
    q = {k: select(wet, v if k == "moment_x_m4" else smax(v, 0.0), 0.0 * v) for k, v in q.items()}
    g = vehicle.gravity_m_s2
    weight = vehicle.mass_kg * g
    buoy = vehicle.water_density_kg_m3 * g * q["volume_m3"]
    cos_t, sin_t = ca.cos(slipway_angle_rad), ca.sin(slipway_angle_rad)
    on_ramp = (weight - buoy) * cos_t
    grounded_front = (weight * _cg_x_earth(slipway_angle_rad, vehicle)
                      - vehicle.water_density_kg_m3 * g * q["moment_x_m4"]) / vehicle.wheelbase_m
    ahead = distance_m >= -at_toe.pitch_up_m
    n_f = select(distance_m >= 0.0, grounded_front, select(ahead, on_ramp, 0.0 * on_ramp))
    n_r = select(distance_m >= 0.0, on_ramp - grounded_front, 0.0 * on_ramp)
    x_g, z_g = _cg(vehicle)
    wb = vehicle.wheelbase_m
    # the CG's height above the toe's rear contact: the front contact climbs the ramp, the body trims about it
    z_cg = (distance_m + wb) * sin_t - (wb - x_g) * ca.sin(trim) + z_g * ca.cos(trim)
    return {**q, "trim": trim, "height": height, "draft_m": height - low, "buoyancy": buoy,
            "F_i": (weight - buoy) * sin_t, "N_front": n_f, "N_rear": n_r, "z_CG": z_cg,
            "stern_depth": body_point_depth(-vehicle.rear_overhang_m, vehicle.ground_clearance_m, trim, height),
            **outputs(MESH_SLIPWAY_RANGES, {"trim_deg": trim * (180.0 / math.pi)})}


def check(vehicle: Any, slipway_angle_rad: float, hull: MeshHull) -> None:
    """One-line :class:`~hepsopt.errors.InputError` where a mesh hull cannot serve this vehicle and slipway: its
    length or beam against the vehicle's (:data:`~hepsopt.physics.hull_mesh.DIMENSION_TOLERANCE`), a hull below the
    wheels' ground line, a slipway outside the table's trims, or no pitch-up (the rear wheels would touch first)."""
    from ..errors import InputError

    table = hull.table
    lo, hi = table.bounds_m
    try:
        hull_mesh.check_extents(float(hi[0] - lo[0]), float(hi[1] - lo[1]), vehicle.length_m, vehicle.hull_beam_m,
                                table.source)
    except hull_mesh.HullMeshError as exc:
        raise InputError(f"{exc} (hull_mesh_scale)") from None
    if lo[2] < -1e-6:
        raise InputError(f"hull_mesh {table.source}: its lowest point is {-lo[2]:.3f} m below the wheels' ground line "
                         "(z = 0 at the rear wheels' contact): the hull would cut into the ramp")
    deg = math.degrees(slipway_angle_rad)
    top = math.degrees(hull.curve.trims_rad[-1])
    if not 1.0 <= deg <= top:
        raise InputError(f"slipway_angle_deg = {deg:g}: allowed 1 to {top:.0f} deg with a mesh hull (its table)")
    toe = mesh_toe(slipway_angle_rad, hull)
    if float(toe.pitch_up_m) <= 0.0:
        raise InputError(f"hull_mesh {table.source}: at {deg:g} deg the rear wheels would touch the ramp before the "
                         "front wheels (no pitch-up)")
