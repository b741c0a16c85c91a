"""hull = mesh on the slipway: the surrogate against the exact cut, the balances, the states meeting, the grade force
as the derivative of the potential, a box against its closed form, and the bad inputs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hepsopt import phases
from hepsopt.errors import InputError
from hepsopt.physics import hull_mesh as hm
from hepsopt.physics import slipway_mesh as sm
from hepsopt.physics.model_vehicle import effective_vehicle
from hepsopt.physics.options import CONSISTENT
from hepsopt.problems import load_problem

MESH_OPTIONS = CONSISTENT.replace(hull="mesh")


@pytest.fixture(scope="module")
def vehicle():
    return effective_vehicle(load_problem("min_time_egress").vehicle(), MESH_OPTIONS)


@pytest.fixture(scope="module")
def exact():
    return hm.load_hull_mesh(sm.SHIPPED_MESH)


def _hull(vehicle):
    return sm.options_hull(sm.bind(MESH_OPTIONS, vehicle))


def _path(vehicle, deg, n=31):
    """Points along the slipway from the first contact to the emergence, with the state there."""
    hull = _hull(vehicle)
    th = math.radians(deg)
    toe = sm.mesh_toe(th, hull)
    s_p, s_e = float(toe.pitch_up_m), float(toe.draft_m) / math.sin(th)
    for s in np.linspace(-s_p, s_e - 1e-3, n):
        yield s, {k: float(v) for k, v in sm.slipway_state(s, th, vehicle, hull, toe).items()}


@pytest.mark.parametrize("deg", [6.0, 10.0, 20.0])
def test_the_surrogate_matches_the_exact_cut_along_the_slipway(vehicle, exact, deg):
    v_design = vehicle.mass_kg / vehicle.water_density_kg_m3
    for s, st in _path(vehicle, deg):
        hs = hm.cut(exact, st["height"], st["trim"])
        assert abs(st["volume_m3"] - hs.volume_m3) < sm.SURROGATE_ERROR["volume_m3"] * v_design, s
        moment = hs.volume_m3 * hs.buoyancy_centre_earth_m[0]
        assert abs(st["moment_x_m4"] - moment) < sm.SURROGATE_ERROR["moment_x_m4"] * v_design * exact.extents_m[0], s
        if hs.volume_m3 < 0.05 * v_design:  # the last few centimetres: the waterplane's extents jump
            continue
        for name, have in (("waterline_length_m", hs.waterline_length_m), ("waterline_beam_m", hs.waterline_beam_m),
                           ("wetted_surface_m2", hs.wetted_surface_m2), ("frontal_area_m2", hs.frontal_area_m2),
                           ("transom_area_m2", hs.transom_area_m2)):
            assert abs(st[name] - have) <= sm.SURROGATE_ERROR[name] * max(have, 0.1), (name, s, st[name], have)


def test_the_balances_close_on_the_exact_hull(vehicle, exact):
    """Afloat: the exact equilibrium; over the pitch-up: the exact moments about the front contact; at the toe: the
    rear axle unloaded by the exact buoyancy."""
    x_g, z_g = vehicle.front_axle_fraction * vehicle.wheelbase_m, vehicle.cg_height_m
    eq = hm.equilibrium(exact, vehicle.mass_kg, (x_g, z_g), vehicle.water_density_kg_m3)
    hull = _hull(vehicle)
    assert abs(hull.curve.float_trim_rad - eq.trim_rad) < 1e-4
    assert abs(hull.curve.float_height_m - eq.waterplane_z_m) < 1e-4
    rho, m, lwb = vehicle.water_density_kg_m3, vehicle.mass_kg, vehicle.wheelbase_m
    for deg in (6.0, 20.0):
        for s, st in _path(vehicle, deg):
            if s > 0.0:
                break
            hs = hm.cut(exact, st["height"], st["trim"])
            phi = st["trim"]
            x_f, x_ge = lwb * math.cos(phi), x_g * math.cos(phi) - z_g * math.sin(phi)
            moment = m * (x_ge - x_f) - rho * hs.volume_m3 * (hs.buoyancy_centre_earth_m[0] - x_f)
            assert abs(moment) < 2e-3 * m * lwb, (deg, s, moment)
        th = math.radians(deg)
        st = {k: float(v) for k, v in sm.slipway_state(0.0, th, vehicle, hull).items()}
        assert abs(st["N_rear"]) < 1e-6 * vehicle.weight_N
        assert abs(st["trim"] - th) < 1e-12


@pytest.mark.parametrize("deg", [6.0, 15.0])
def test_the_states_meet_continuously(vehicle, deg):
    hull = _hull(vehicle)
    th = math.radians(deg)
    toe = sm.mesh_toe(th, hull)
    for s in (-float(toe.pitch_up_m), 0.0):
        a, b = (sm.slipway_state(s + d, th, vehicle, hull, toe) for d in (-1e-7, 1e-7))
        for name in ("trim", "height", "buoyancy", "F_i", "N_front", "N_rear", "volume_m3", "stern_depth"):
            scale = vehicle.weight_N if name in ("buoyancy", "F_i", "N_front", "N_rear") else 1.0
            assert abs(float(a[name]) - float(b[name])) < 1e-5 * scale, (s, name, float(a[name]), float(b[name]))
    afloat = sm.slipway_state(-float(toe.pitch_up_m) - 1.0, th, vehicle, hull, toe)
    assert abs(float(afloat["buoyancy"]) / vehicle.weight_N - 1.0) < 1e-9  # Archimedes afloat


@pytest.mark.parametrize("deg", [8.0, 20.0])
def test_the_grade_force_is_the_derivative_of_the_potential(vehicle, exact, deg):
    """U(s) = W Z_G - rho g V Z_B (the water's surface at Z = 0), the hull cut exactly at the model's attitude: its
    slope along the ramp is the model's (W - B) sin(theta) over the pitch-up and grounded."""
    hull = _hull(vehicle)
    th = math.radians(deg)
    toe = sm.mesh_toe(th, hull)
    g, rho, w = vehicle.gravity_m_s2, vehicle.water_density_kg_m3, vehicle.weight_N
    x_g, z_g = vehicle.front_axle_fraction * vehicle.wheelbase_m, vehicle.cg_height_m

    def potential(s):
        st = sm.slipway_state(s, th, vehicle, hull, toe)
        phi, h = float(st["trim"]), float(st["height"])
        hs = hm.cut(exact, h, phi)
        return w * (-h + x_g * math.sin(phi) + z_g * math.cos(phi)) - rho * g * hs.volume_m3 * (
            -h + hs.buoyancy_centre_earth_m[2])

    s_p, s_e = float(toe.pitch_up_m), float(toe.draft_m) / math.sin(th)
    for s in (*np.linspace(-0.9 * s_p, -0.1 * s_p, 4), *np.linspace(0.1 * s_e, 0.8 * s_e, 3)):
        ds = 1e-4
        slope = (potential(s + ds) - potential(s - ds)) / (2 * ds)
        force = float(sm.slipway_state(s, th, vehicle, hull, toe)["F_i"])
        assert abs(slope - force) < 2e-3 * w * math.sin(th), (s, slope, force)


def test_a_grounded_box_displaces_its_closed_form():
    """A box on the ramp with its transom square to the keel: V = B d^2 / (2 sin(theta) cos(theta))."""
    length, beam = 3.0, 1.5
    box = hm.box_mesh(length, beam, 0.8, -0.5)
    box = hm.HullMesh(box.vertices + np.array([0.0, 0.0, 0.2]), box.faces, "box")
    table = sm.build_table(box, "box")
    for deg in (6.0, 12.0, 20.0):
        th = math.radians(deg)
        for d in (0.1, 0.2, 0.3):
            height = float(table.lowest_m(th)) + d
            want = beam * d**2 / (2 * math.sin(th) * math.cos(th))
            if d / math.sin(th) > length:
                continue
            assert abs(float(table.at(th, height)["volume_m3"]) - want) < 1e-3 * length * beam * 0.2, (deg, d)
            assert abs(float(table.at(th, height)["transom_area_m2"]) - beam * d / math.cos(th)) < 0.02 * beam * d


def test_the_transition_forces_take_the_mesh(vehicle):
    """phases.transition_forces with hull = mesh: the buoyancy, loads and grade force are the mesh state's, the
    normal loads add up to (W - B) cos(theta), and the resistance is the water model's on the immersed hull."""
    opts = sm.bind(MESH_OPTIONS, vehicle)
    th = math.radians(10.0)
    for s in (-1.0, 0.5):
        f = {k: float(v) for k, v in phases.transition_forces(s, 1.0, 0.0, 0.0, vehicle, th, opts).items()}
        st = {k: float(v) for k, v in sm.slipway_state(s, th, vehicle, _hull(vehicle)).items()}
        assert f["buoyancy"] == pytest.approx(st["buoyancy"], rel=1e-12)
        assert f["N_front"] + f["N_rear"] == pytest.approx((vehicle.weight_N - f["buoyancy"]) * math.cos(th), rel=1e-9)
        assert f["F_i"] == pytest.approx((vehicle.weight_N - f["buoyancy"]) * math.sin(th), rel=1e-12)
        assert f["R"] > 0.0 and f["V_c"] == pytest.approx(st["volume_m3"], rel=1e-12)


def test_bad_mesh_options_get_one_line(tmp_path, vehicle):
    with pytest.raises(InputError, match="hull = mesh needs toe_contact"):
        CONSISTENT.replace(hull="mesh", toe_contact="none")
    with pytest.raises(InputError, match="hull = mesh needs inertia = once"):
        CONSISTENT.replace(hull="mesh", inertia="literal")
    with pytest.raises(InputError, match="set hull = mesh"):
        CONSISTENT.replace(hull_mesh="x.stl")
    with pytest.raises(InputError, match="no such file"):
        CONSISTENT.replace(hull="mesh", hull_mesh=str(tmp_path / "missing.stl"))
    with pytest.raises(InputError, match="hull_mesh_scale"):
        CONSISTENT.replace(hull="mesh", hull_mesh_scale="-2")
    mm = tmp_path / "hull_mm.stl"
    mesh = hm.load_hull_mesh(sm.SHIPPED_MESH)
    hm.write_stl(hm.HullMesh(mesh.vertices * 1000.0, mesh.faces, "mm"), mm)
    with pytest.raises(InputError, match="needs hull_mesh_scale = 0.001"):
        CONSISTENT.replace(hull="mesh", hull_mesh=str(mm))
    hull = _hull(vehicle)
    wide = sm.MeshHull(dataclasses.replace(hull.table, bounds_m=hull.table.bounds_m * 1.3), hull.curve)
    with pytest.raises(InputError, match="a scale of 0.76.* would fit"):
        sm.check(vehicle, math.radians(10.0), wide)
    with pytest.raises(InputError, match="slipway_angle_deg = 30"):
        sm.check(vehicle, math.radians(30.0), _hull(vehicle))


@pytest.mark.slow
def test_an_egress_with_the_mesh_hull_solves_and_verifies():
    """solve with hull = mesh: optimal, verified by the replay, never slower than the full-envelope law of the same
    model, and the hull's state continuous where the water phase (the pitch-up) meets the slipway."""
    from hepsopt.api import solve_problem

    _, vehicle, res, _ = solve_problem("min_time_egress", values={"hull": "mesh", "start_distance_m": 5.0})
    assert res.status == "optimal"
    assert res.verification["max_rel_error"] < 1e-4
    assert res.final_time_s <= res.envelope_time_s * (1 + 1e-6)
    water, transition = res.outputs[0], res.outputs[1]
    for name in ("buoyancy", "trim", "N_front"):
        assert abs(water[name][-1] - transition[name][0]) < 1e-4 * max(1.0, abs(transition[name][0])), name
    assert abs(transition["N_rear"][0]) < 1e-3 * vehicle.weight_N  # touchdown: the rear axle just unloaded
    assert transition["trim"][0] == pytest.approx(math.radians(8.0), abs=1e-9)


def test_the_cli_rejects_a_mesh_in_millimetres(tmp_path):
    import subprocess
    import sys

    mm = tmp_path / "hull_mm.stl"
    mesh = hm.load_hull_mesh(sm.SHIPPED_MESH)
    hm.write_stl(hm.HullMesh(mesh.vertices * 1000.0, mesh.faces, "mm"), mm)
    run = subprocess.run([sys.executable, "-m", "hepsopt", "solve", "min_time_egress", "--set", "hull=mesh",
                          "--set", f"hull_mesh={mm}", "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "hull_mesh_scale = 0.001" in lines[0], run.stderr


def test_the_solution_file_names_the_mesh():
    from hepsopt.egress.report import _model_overrides

    problem = load_problem("min_time_egress").with_values({"hull": "mesh"})
    assert _model_overrides(problem) == {"hull": "mesh", "hull_mesh": str(sm.SHIPPED_MESH)}
    assert _model_overrides(load_problem("min_time_egress")) == {}
