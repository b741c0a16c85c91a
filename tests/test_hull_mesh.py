"""The hull from a mesh (issue 29): the exact cut against closed forms (a box level and trimmed, a V-bottomed prism, a
pyramid), conservation (below + above = the whole; dV/dz = the waterplane), the floating position against the box's
closed form, the shipped mesh against its generator and the coefficient model, and bad meshes as one line."""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from hepsopt.hull import analyse_hull, paper_hull_path
from hepsopt.physics import hull_mesh as hm
from hepsopt.vehicle import load_vehicle

L, B, D = 4.0, 2.0, 1.0


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def test_a_level_box_equals_its_closed_form():
    box = hm.box_mesh(L, B, D, -L / 2)
    T = 0.3
    hs = hm.cut(box, T)
    want = {"volume_m3": L * B * T, "wetted_surface_m2": L * B + 2 * (L + B) * T, "waterplane_area_m2": L * B,
            "waterline_length_m": L, "waterline_beam_m": B, "midship_area_m2": B * T, "transom_area_m2": B * T,
            "draft_m": T, "draft_mid_m": T, "second_moment_t_m4": L * B**3 / 12, "second_moment_l_m4": B * L**3 / 12,
            "block_coefficient": 1.0, "midship_coefficient": 1.0, "waterplane_coefficient": 1.0}
    for name, value in want.items():
        assert rel(getattr(hs, name), value) < 1e-9, name
    assert np.allclose(hs.buoyancy_centre_m, (0.0, 0.0, T / 2), atol=1e-12)
    assert np.allclose(hs.waterplane_centroid_earth_m, (0.0, 0.0), atol=1e-12)
    assert abs(hs.lcb_percent) < 1e-9


@pytest.mark.parametrize("trim_deg", [-3.0, 2.0])
def test_a_trimmed_box_equals_its_closed_form(trim_deg):
    """In the body frame the plane is z = T0 + k x with T0 = h / cos(trim), k = -tan(trim): V = L B T0,
    x_B = k L^2 / (12 T0), z_B = (T0^2 + k^2 L^2 / 12) / (2 T0); the waterplane is L / cos(trim) long."""
    box = hm.box_mesh(L, B, D, -L / 2)
    th = math.radians(trim_deg)
    h = 0.4
    hs = hm.cut(box, h, th)
    t0, k = h / math.cos(th), -math.tan(th)
    assert rel(hs.volume_m3, L * B * t0) < 1e-9
    assert rel(hs.buoyancy_centre_m[0], k * L**2 / (12 * t0)) < 1e-9
    assert rel(hs.buoyancy_centre_m[2], (t0**2 + k**2 * L**2 / 12) / (2 * t0)) < 1e-9
    assert rel(hs.waterline_length_m, L / math.cos(th)) < 1e-9
    assert rel(hs.waterplane_area_m2, L * B / math.cos(th)) < 1e-9
    assert rel(hs.draft_m, t0 * math.cos(th) + abs(math.sin(th)) * L / 2) < 1e-9  # the deeper end's keel corner


def test_a_v_bottomed_prism_equals_its_closed_form():
    """A prism of V sections (deadrise beta): at draft T the section is T^2 / tan(beta), the waterline beam 2 T /
    tan(beta), the centre of buoyancy 2 T / 3 above the keel."""
    beta = math.radians(25.0)
    depth = 0.8
    half = depth / math.tan(beta)
    section = np.array([[0.0, 0.0], [half, depth], [-half, depth]])
    prism = hm.loft([(-L / 2, section), (L / 2, section)])
    assert prism.volume_m3 > 0
    T = 0.35
    hs = hm.cut(prism, T)
    assert rel(hs.volume_m3, L * T**2 / math.tan(beta)) < 1e-9
    assert rel(hs.buoyancy_centre_m[2], 2 * T / 3) < 1e-9
    assert rel(hs.waterline_beam_m, 2 * T / math.tan(beta)) < 1e-9
    assert rel(hs.wetted_surface_m2, 2 * L * T / math.sin(beta) + 2 * T**2 / math.tan(beta)) < 1e-9
    assert rel(hs.second_moment_t_m4, L * (2 * T / math.tan(beta)) ** 3 / 12) < 1e-9
    assert rel(hs.midship_area_m2, T**2 / math.tan(beta)) < 1e-9


def _pyramid(a, height):
    """A square pyramid, apex down at the origin, its base a x a at z = height, wound outward."""
    v = np.array([[0, 0, 0], [a / 2, a / 2, height], [-a / 2, a / 2, height], [-a / 2, -a / 2, height],
                  [a / 2, -a / 2, height]], float)
    f = np.array([[0, 2, 1], [0, 3, 2], [0, 4, 3], [0, 1, 4], [1, 2, 3], [1, 3, 4]])
    mesh = hm.HullMesh(v, f, "pyramid")
    return mesh if mesh.volume_m3 > 0 else hm.HullMesh(v, f[:, ::-1], "pyramid")


def test_a_pyramid_equals_its_closed_form():
    a, H, h = 1.2, 1.0, 0.55
    hs = hm.cut(_pyramid(a, H), h)
    w = a * h / H  # the waterplane's side
    assert rel(hs.volume_m3, w**2 * h / 3) < 1e-12
    assert rel(hs.buoyancy_centre_m[2], 0.75 * h) < 1e-12
    assert rel(hs.waterplane_area_m2, w**2) < 1e-12
    assert rel(hs.wetted_surface_m2, 2 * w * math.hypot(h, w / 2)) < 1e-12
    assert rel(hs.second_moment_t_m4, w**4 / 12) < 1e-12


def test_the_parts_below_and_above_the_plane_make_the_whole_and_dv_dz_is_the_waterplane():
    """Conservation on the shipped mesh at a trim: the volume below the plane plus the volume above it (the mesh
    mirrored, cut at the mirrored plane) is the enclosed volume; and the volume's derivative with the plane's height
    is the waterplane's area (the buoyancy force is the derivative of its potential)."""
    mesh = hm.load_hull_mesh(paper_hull_path())
    th = math.radians(1.5)
    for h in (0.25, 0.4, 0.6):
        below = hm.cut(mesh, h, th).volume_m3
        earth = mesh.vertices @ hm.rotation(th).T
        mirrored = hm.HullMesh(earth * np.array([1.0, 1.0, -1.0]), mesh.faces[:, ::-1])
        above = hm.cut(mirrored, -h).volume_m3
        assert rel(below + above, mesh.volume_m3) < 1e-12
        step = 1e-5
        dv = (hm.cut(mesh, h + step, th).volume_m3 - hm.cut(mesh, h - step, th).volume_m3) / (2 * step)
        assert rel(dv, hm.cut(mesh, h, th).waterplane_area_m2) < 1e-6


def test_the_floating_position_of_a_box_equals_its_closed_form():
    """Mass and moment balance: rho V = m, and the centre of buoyancy under the CG. The trim from the closed form of
    the trimmed box (brentq on its moment), against the mesh's Newton."""
    box = hm.box_mesh(L, B, D, -L / 2)
    m, rho, xg, zg = 2400.0, 1000.0, 0.25, 0.5
    hs = hm.equilibrium(box, m, (xg, zg), rho)
    assert rel(hs.volume_m3 * rho, m) < 1e-10
    t0 = m / (rho * L * B)

    def moment(th):
        k = -math.tan(th)
        xb, zb = k * L**2 / (12 * t0), (t0**2 + k**2 * L**2 / 12) / (2 * t0)
        return (xb - xg) * math.cos(th) - (zb - zg) * math.sin(th)

    trim = brentq(moment, -0.3, 0.3, xtol=1e-15)
    assert abs(hs.trim_rad - trim) < 1e-9
    assert trim < 0  # the CG ahead of the centre: bow down


def test_the_shipped_mesh_is_its_generators_and_has_the_coefficient_models_form(tmp_path):
    vehicle = load_vehicle()
    mesh = hm.paper_hull(vehicle, **hm.PAPER_HULL)
    path = hm.write_stl(mesh, tmp_path / "hull.stl", "hepsopt paper hull")
    assert path.read_text() == paper_hull_path().read_text()  # docs/make_hull_mesh.py made the shipped file
    fitted = hm.fit_paper_hull(vehicle)
    for name in hm.PAPER_HULL_FITTED:
        assert abs(fitted[name] - hm.PAPER_HULL[name]) < 1e-9
    a = analyse_hull(None, vehicle)
    level = a.level
    assert rel(level.waterline_length_m, vehicle.hull_waterline_length_m) < 1e-9
    assert rel(level.waterline_beam_m, vehicle.hull_beam_m) < 1e-9
    assert rel(level.volume_m3 * 1025.0, vehicle.hull_design_mass_kg) < 1e-9
    assert rel(level.block_coefficient, vehicle.block_coefficient) < 1e-9
    assert rel(level.waterplane_coefficient, vehicle.waterplane_coefficient) < 1e-9
    assert rel(level.midship_coefficient, vehicle.midship_coefficient) < 0.005  # the chamfer: 0.968 against 0.970
    # afloat at 860 kg the CG (0.48 of the wheelbase ahead of the rear wheels) is ahead of the level hull's centre
    # of buoyancy: the hull trims bow down, and the mass and moment balance
    assert a.floating.trim_rad < 0
    assert rel(a.floating.volume_m3 * a.density_kg_m3, vehicle.mass_kg) < 1e-10


def test_bad_meshes_are_one_line_each(tmp_path):
    box = hm.box_mesh(L, B, D)
    path = hm.write_stl(box, tmp_path / "box.stl")
    ok = hm.load_hull_mesh(path)
    assert rel(ok.volume_m3, L * B * D) < 1e-9
    open_box = hm.HullMesh(box.vertices, box.faces[1:])
    with pytest.raises(hm.HullMeshError, match="not closed"):
        hm.load_hull_mesh(hm.write_stl(open_box, tmp_path / "open.stl"))
    inward = hm.HullMesh(box.vertices, box.faces[:, ::-1])
    with pytest.raises(hm.HullMeshError, match="inward"):
        hm.load_hull_mesh(hm.write_stl(inward, tmp_path / "inward.stl"))
    with pytest.raises(hm.HullMeshError, match="no such file"):
        hm.load_hull_mesh(tmp_path / "missing.stl")
    vehicle = load_vehicle()
    in_mm = hm.paper_hull(vehicle, **hm.PAPER_HULL)
    mm = hm.write_stl(hm.HullMesh(in_mm.vertices * 1000.0, in_mm.faces), tmp_path / "hull_mm.stl")
    with pytest.raises(hm.HullMeshError, match="a scale of 0.001 would fit"):
        hm.check_dimensions(hm.load_hull_mesh(mm), vehicle.length_m, vehicle.hull_beam_m)
    scaled = analyse_hull(mm, vehicle, scale=1e-3)  # the same hull, read in millimetres
    assert rel(scaled.level.volume_m3, analyse_hull(None, vehicle).level.volume_m3) < 1e-9


def test_the_hull_command(tmp_path):
    """``hepsopt hull`` writes its files; a mesh in millimetres without --scale exits 2 with one line."""
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "hepsopt", "hull", "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "C_WP" in run.stdout and "trim" in run.stdout
    for name in ("hull.json", "hydrostatics.csv", "hull_fields.toml", "hull_mesh.png", "hydrostatic_curves.png"):
        assert (out / name).is_file(), name
    vehicle = load_vehicle()
    mesh = hm.paper_hull(vehicle, **hm.PAPER_HULL)
    mm = hm.write_stl(hm.HullMesh(mesh.vertices * 1000.0, mesh.faces), tmp_path / "hull_mm.stl")
    bad = subprocess.run([sys.executable, "-m", "hepsopt", "hull", str(mm), "--out", str(tmp_path / "bad")],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr and "scale of 0.001" in bad.stderr


def _hexahedron(aft_bottom_x, aft_top_x, fore_x, beam, depth):
    """A box whose transom runs from (aft_bottom_x, z = 0) to (aft_top_x, z = depth): a raked transom."""
    b = beam / 2
    v = np.array([[aft_bottom_x, -b, 0], [aft_bottom_x, b, 0], [aft_top_x, b, depth], [aft_top_x, -b, depth],
                  [fore_x, -b, 0], [fore_x, b, 0], [fore_x, b, depth], [fore_x, -b, depth]], float)
    quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [3, 7, 6, 2], [0, 4, 7, 3], [1, 2, 6, 5]]
    faces = np.array([t for q in quads for t in ([q[0], q[1], q[2]], [q[0], q[2], q[3]])])
    mesh = hm.HullMesh(v, faces)
    return mesh if mesh.volume_m3 > 0 else hm.HullMesh(v, faces[:, ::-1])


def test_a_box_on_the_ramp_is_the_slipway_models_prism_wedge():
    """Validation of the slipway's wedge against the exact cut. A box lying on the ramp with its stern keel d deep and
    a transom that is vertical there displaces exactly the triangular prism B d^2 / (2 tan(theta)) of
    ``wedge_volume = prism`` (the consistent waterline d / tan(theta)). A transom square to the keel leans aft on the
    ramp and adds the triangle behind the vertical: 1 / cos(theta)^2 of the prism (1.1 % at 6 deg, 13 % at 20 deg),
    which the wedge model leaves out."""
    import dataclasses

    from hepsopt.physics import slipway
    from hepsopt.physics.options import CONSISTENT

    options = dataclasses.replace(CONSISTENT, wedge_volume="prism", waterline_length="consistent")
    vehicle = load_vehicle().replace(side_flare_deg=0.0)
    beam, depth = float(vehicle.hull_beam_m), 0.8
    for deg in (6.0, 10.0, 15.0, 20.0):
        th = math.radians(deg)
        raked = _hexahedron(-1.0, -1.0 + depth * math.tan(th), 3.0, beam, depth)  # vertical when pitched by th
        square = _hexahedron(-1.0, -1.0, 3.0, beam, depth)
        for d in np.linspace(0.05, 0.6, 6):
            if d / math.tan(th) > 3.9:  # the waterline past the bow: no longer a wedge
                continue
            model = float(slipway.displaced_volume(float(d), th, vehicle, options))
            assert rel(model, hm.on_ramp(raked, th, float(d)).volume_m3) < 1e-9, (deg, d)
            assert rel(model / math.cos(th) ** 2, hm.on_ramp(square, th, float(d)).volume_m3) < 1e-9, (deg, d)


def test_the_papers_cad_claim_on_the_shipped_mesh():
    """The paper (sec. 4) compares its linear wedge V = C_B B d^2 / sin(theta) with its CAD hull and finds at most
    4.8 %. On the shipped mesh (an assumed hull of the coefficient model's form: a tapered, chamfered barge) the same
    comparison over the drafts of the transition (0.2 m to the toe's 0.69 m) at 10-20 deg gives far more: the printed
    wedge overestimates by 23 % to 80 %; the consistent prism wedge is off by -10 % to +26 % (most at small drafts,
    where the tapered, chamfered stern holds less than a wedge), nearer the mesh than the printed wedge everywhere."""
    vehicle = load_vehicle()
    mesh = hm.load_hull_mesh(paper_hull_path())
    paper, prism = [], []
    for deg in (10.0, 15.0, 20.0):
        th = math.radians(deg)
        for d in np.linspace(0.2, 0.69, 8):
            exact = hm.on_ramp(mesh, th, float(d)).volume_m3
            paper.append(vehicle.block_coefficient * vehicle.hull_beam_m * d * d / math.sin(th) / exact - 1.0)
            prism.append(0.5 * vehicle.hull_beam_m * d * d / math.tan(th) / exact - 1.0)
    assert min(paper) > 0.2 and max(paper) < 0.85  # the claim (<= 4.8 %) does not hold for this hull
    assert -0.15 < min(prism) and max(prism) < 0.3
    assert all(abs(q) < abs(p) for p, q in zip(paper, prism, strict=True))


def test_the_vehicle_with_the_meshs_hull_fields(tmp_path):
    """``hepsopt hull --vehicle-out FILE`` writes the vehicle with its hull fields measured on the mesh afloat; the
    file loads as a vehicle, carries exactly those fields and the rest unchanged."""
    from hepsopt.vehicle import SCHEMA

    out = tmp_path / "v_mesh.toml"
    run = subprocess.run([sys.executable, "-m", "hepsopt", "hull", "--out", str(tmp_path / "h"), "--vehicle-out",
                          str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    measured = load_vehicle(out)
    base = load_vehicle()
    a = analyse_hull(None, base)
    for f in SCHEMA:
        want = a.fields.get(f.name, getattr(base, f.name))
        assert rel(float(getattr(measured, f.name)), float(want)) < 1e-12 or getattr(measured, f.name) == want, f.name
    assert measured.block_coefficient != base.block_coefficient
