"""Water and slipway physics against published numbers and hand calculations (issue: physically honest water)."""

import io
import math

import numpy as np
import pytest

from hepsopt import phases
from hepsopt.egress import phases as egress_phases
from hepsopt.errors import InputError
from hepsopt.paper import replay_water, top_speed
from hepsopt.physics import propeller, slipway, validity, water
from hepsopt.physics.model_vehicle import effective_vehicle
from hepsopt.physics.options import CONSISTENT, ModelOptions

DEG = math.pi / 180

# Holtrop & Mennen (1982), the worked example (../shared/reference/holtrop-mennen-1982-example.md): sea water at
# 15 C, rho = 1025 kg/m3 and nu = 1.188e-6 m2/s (ITTC). The published R_A (221.98 kN) is 0.6 % above what its own
# C_A formula gives with these inputs (220.6 kN); every other component agrees to 0.05 %.
EXAMPLE = water.HullForm(205.0, 32.0, 10.0, 37500.0, 0.98, 0.75, lcb_percent=-0.75, stern_shape_coefficient=10.0,
                         transom_area_m2=16.0, bulb_area_m2=20.0, bulb_centre_m=4.0, appendage_area_m2=50.0,
                         appendage_form_factor=1.5)
PUBLISHED_KN = {"R_F0": 869.63, "R_APP": 8.83, "R_W": 557.11, "R_B": 0.049, "R_TR": 0.0, "R_A": 221.98,
                "R_T": 1793.26}


def test_holtrop_mennen_1982_worked_example():
    r = water.holtrop_mennen(EXAMPLE, 25 * 1852 / 3600, 1025.0, 1.188e-6, 9.81, version="1982")
    assert float(r["S"]) == pytest.approx(7381.45, rel=1e-4)
    assert float(r["form_factor"]) == pytest.approx(1.156, abs=5e-4)
    assert float(water.entrance_angle_deg(EXAMPLE)) == pytest.approx(12.08, abs=0.01)
    assert float(r["C_F"]) == pytest.approx(0.001390, rel=1e-3)
    assert float(r["R_T"]) / 1000 == pytest.approx(PUBLISHED_KN["R_T"], rel=0.01)
    for name, published in PUBLISHED_KN.items():
        ours = float(r[name]) / 1000
        if published == 0.0:
            assert ours == pytest.approx(0.0, abs=1e-9)
        else:
            assert ours == pytest.approx(published, rel=0.02), name
    # the 1984 form factor is the documented alternative: 2.5 % higher on this hull, same wave resistance to 0.6 %
    r84 = water.holtrop_mennen(EXAMPLE, 25 * 1852 / 3600, 1025.0, 1.188e-6, 9.81, version="1984")
    assert 1.02 < float(r84["form_factor"]) / float(r["form_factor"]) < 1.03
    assert float(r84["R_W"]) == pytest.approx(float(r["R_W"]), rel=0.01)


def test_holtrop_1984_blend_between_the_branch_values_at_040_and_055():
    """0.40 < Fn < 0.55: R_W(0.40) + (10 Fn - 4)(R_W(0.55) - R_W(0.40))/1.5, the branches at their own ends."""
    low_40 = float(water._wave_branches(EXAMPLE, 0.40, "1984")[0])  # the low-speed formula at its end
    high_55 = float(water._wave_branches(EXAMPLE, 0.55, "1984")[1])  # the high-speed formula at its start
    # (to 1e-8: the floor of Fn at 0.02 is smoothed, which moves Fn by 1e-10)
    assert float(water.wave_speed_factor(EXAMPLE, 0.40)) == pytest.approx(low_40, rel=1e-8)
    assert float(water.wave_speed_factor(EXAMPLE, 0.55)) == pytest.approx(high_55, rel=1e-8)
    hand = low_40 + (10 * 0.45 - 4) * (high_55 - low_40) / 1.5
    assert float(water.wave_speed_factor(EXAMPLE, 0.45)) == pytest.approx(hand, rel=1e-8)
    # the continuous ends of the blend
    assert float(water.wave_speed_factor(EXAMPLE, 0.40 + 1e-9)) == pytest.approx(low_40, rel=1e-6)
    assert float(water.wave_speed_factor(EXAMPLE, 0.55 - 1e-9)) == pytest.approx(high_55, rel=1e-6)
    # blending the branches at the current Fn instead (the old code) reads differently at Fn 0.45
    low, high = (float(b) for b in water._wave_branches(EXAMPLE, 0.45, "1984"))
    old = low + (10 * 0.45 - 4) * (high - low) / 1.5
    assert abs(old - hand) / hand > 0.05


def test_wedge_volume_and_centroid_by_hand(vehicle):
    opts = CONSISTENT
    d, th = 0.3, 12 * DEG
    lwl = d / math.tan(th)
    assert float(slipway.displaced_volume(d, th, vehicle, opts)) == pytest.approx(0.5 * vehicle.hull_beam_m * d * lwl)
    # the paper's wedge takes the level hull's C_B instead: 0.673 / 0.5 = 1.35 x the prism's volume
    paper = float(slipway.displaced_volume(d, th, vehicle, opts.replace(wedge_volume="paper")))
    assert paper == pytest.approx(vehicle.block_coefficient * vehicle.hull_beam_m * d * lwl)
    # the centroid of the triangle lies L_wl/3 forward of the stern; the stern's keel is x_r behind the rear
    # contact and c above the ramp, i.e. x_r cos + c sin behind it horizontally
    back = vehicle.rear_overhang_m * math.cos(th) + vehicle.ground_clearance_m * math.sin(th)
    assert float(slipway.buoyancy_arm(d, th, vehicle, opts)) == pytest.approx(lwl / 3 - back, rel=1e-12)
    # the Archimedes toe draft with the prism is sqrt(0.673/0.5) = 1.16 x the one with C_B (issue: ~14 %)
    arch = opts.replace(toe_draft="archimedes", buoyancy_centre="cg")
    ratio = float(slipway.toe_draft(th, vehicle, arch)) / float(
        slipway.toe_draft(th, vehicle, arch.replace(wedge_volume="paper")))
    assert ratio == pytest.approx(math.sqrt(vehicle.block_coefficient / 0.5), rel=1e-9)


def test_rear_axle_load_with_the_wedge_buoyancy_by_a_moment_balance(vehicle):
    """N_r by moments about the *front* contact (the code takes them about the rear one)."""
    d, th = 0.2, 10 * DEG
    w = vehicle.weight_N
    b = float(slipway.displaced_volume(d, th, vehicle, CONSISTENT)) * vehicle.water_density_kg_m3 * vehicle.gravity_m_s2
    length = vehicle.wheelbase_m
    x_g, h = vehicle.front_axle_fraction * length, vehicle.cg_height_m
    a_g = x_g * math.cos(th) - h * math.sin(th)  # horizontal arm of the weight from the rear contact
    a_b = d / math.tan(th) / 3 - vehicle.rear_overhang_m * math.cos(th) - vehicle.ground_clearance_m * math.sin(th)
    front_x = length * math.cos(th)
    n_r_hand = (w * (front_x - a_g) - b * (front_x - a_b)) / length
    n_f, n_r = (float(x) for x in slipway.axle_loads(w, b, d, th, vehicle, CONSISTENT))
    assert n_r == pytest.approx(n_r_hand, rel=1e-9)
    assert n_f + n_r == pytest.approx((w - b) * math.cos(th), rel=1e-12)
    # the buoyancy behind the CG unloads the driven rear axle more than the paper's through-the-CG split
    _, n_r_cg = (float(x) for x in slipway.axle_loads(w, b, d, th, vehicle, CONSISTENT.replace(
        buoyancy_centre="cg", toe_draft="archimedes")))
    assert n_r < n_r_cg


@pytest.mark.parametrize("theta", [4, 8, 12, 20, 30])
def test_touchdown_toe_puts_zero_load_on_the_rear_axle(vehicle, theta):
    th = theta * DEG
    d = float(slipway.toe_draft(th, vehicle, CONSISTENT))
    b = float(slipway.displaced_volume(d, th, vehicle, CONSISTENT)) * vehicle.water_density_kg_m3 * vehicle.gravity_m_s2
    n_f, n_r = (float(x) for x in slipway.axle_loads(vehicle.weight_N, b, d, th, vehicle, CONSISTENT))
    assert abs(n_r) < 1e-6 * vehicle.weight_N
    assert 0 < b < vehicle.weight_N and n_f > 0


def test_table_resistance_reproduces_its_points(tmp_path, vehicle):
    csv = tmp_path / "tank.csv"
    speeds_kmh = [2.0, 4.0, 6.0, 8.0, 10.0]
    forces = [40.0, 150.0, 340.0, 640.0, 1100.0]
    csv.write_text("# towing tank, design displacement\nspeed_kmh,resistance_N\n"
                   + "".join(f"{v},{r}\n" for v, r in zip(speeds_kmh, forces, strict=True)))
    opts = CONSISTENT.replace(water_resistance="table", resistance_table=str(csv))
    hull = water.level_hull(vehicle, opts)  # 860 kg: the table's displacement
    for v, r in zip(speeds_kmh, forces, strict=True):
        assert float(water.hull_resistance(hull, v / 3.6, vehicle, opts)["R_T"]) == pytest.approx(r, rel=1e-12)
    # between the points: monotone (PCHIP) and C1 across a point (a one-sided slope check)
    grid = np.linspace(0.3, 3.0, 200)
    values = np.array([float(water.hull_resistance(hull, v, vehicle, opts)["R_T"]) for v in grid])
    assert np.all(np.diff(values) > 0)
    v0, h = 6.0 / 3.6, 1e-6
    left = (float(water.hull_resistance(hull, v0, vehicle, opts)["R_T"])
            - float(water.hull_resistance(hull, v0 - h, vehicle, opts)["R_T"])) / h
    right = (float(water.hull_resistance(hull, v0 + h, vehicle, opts)["R_T"])
             - float(water.hull_resistance(hull, v0, vehicle, opts)["R_T"])) / h
    assert left == pytest.approx(right, rel=1e-4)
    # another displacement scales as (m / m_design)^(2/3)
    light = vehicle.replace(mass_kg=665.0)
    r_light = float(water.hull_resistance(water.level_hull(light, opts), 6.0 / 3.6, light, opts)["R_T"])
    assert r_light == pytest.approx(340.0 * (665.0 / 860.0) ** (2 / 3), rel=1e-9)
    # the optimiser can use it: top speed in water with the table is where thrust meets the interpolated curve
    vt = top_speed("water", vehicle, opts, v_max=10.0)
    seen = effective_vehicle(vehicle, opts)  # the simulator's vehicle: gears as parts, sea water
    thrust = float(phases.water_envelope(vt, seen, opts)["thrust"])
    hull = water.level_hull(seen, opts)
    assert thrust == pytest.approx(float(water.hull_resistance(hull, vt, seen, opts)["R_T"]), rel=1e-6)
    # bad tables: one line naming the problem
    for text, what in (("speed,force\n1,2\n", "header"), ("speed_m_s,resistance_N\n1,2\n", "at least 2"),
                       ("speed_m_s,resistance_N\n2,5\n1,6\n", "increasing"), ("speed_m_s,resistance_N\n1,x\n2,3\n",
                                                                               "line 2")):
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        water.load_resistance_table.cache_clear()
        with pytest.raises(InputError, match=what):
            ModelOptions(water_resistance="table", resistance_table=str(bad))
    with pytest.raises(InputError, match="needs resistance_table"):
        ModelOptions(water_resistance="table")


def test_froude_warning_once_when_fn_passes_045(vehicle):
    """A vehicle fast enough in water to pass Fn 0.45: one validity entry for Fn, one warning line."""
    opts = CONSISTENT.replace(water_resistance="holtrop_mennen")
    fast = vehicle.replace(peak_power_kw=60.0, max_torque_nm=400.0)
    res = replay_water(fast, opts, masses=(860.0,))
    entries = res.validity()
    fn = [e for e in entries if e["quantity"] == "Fn"]
    assert len(fn) == 1 and fn[0]["model"] == "holtrop_mennen" and fn[0]["value"] > 0.45
    assert fn[0]["range"] == [0.0, 0.45] and fn[0]["where"]["phase"] == "water"
    stream = io.StringIO()
    validity.warn(entries, stream)
    lines = stream.getvalue().splitlines()
    assert sum("holtrop_mennen Fn" in line for line in lines) == 1
    assert len(lines) == len(entries) == len({(e["model"], e["quantity"]) for e in entries})
    # the published method lets the packaged vehicle swim at Fn 1.05 (23.8 km/h through the consistent model's gears;
    # 24.8 km/h, the artefact, with the paper's 0.9995) and says so;
    # the bluff-hull default keeps it below its Fn 0.5 (but the hull's L/B and B/T stay out of range)
    plain = [e for e in replay_water(vehicle, opts, masses=(860.0,)).validity() if e["quantity"] == "Fn"]
    assert len(plain) == 1 and plain[0]["value"] == pytest.approx(23.8 / 3.6 / math.sqrt(9.81 * 4.0), rel=0.02)
    slow = replay_water(vehicle, CONSISTENT, masses=(860.0,)).validity()
    assert not [e for e in slow if e["quantity"] == "Fn"]
    assert {e["quantity"] for e in slow} == {"L/B", "B/T"}


def test_consistent_water_top_speed_is_a_wheeled_amphibians(vehicle):
    """8.7 km/h at 860 kg on the rated 7.5 kW (the fit), about 9.6 km/h at the peak: VW Schwimmwagen 10 km/h."""
    rated = vehicle.replace(peak_power_kw=vehicle.rated_power_kw)
    assert top_speed("water", rated, CONSISTENT, v_max=30.0) * 3.6 == pytest.approx(8.7, abs=0.01)
    peak = top_speed("water", vehicle, CONSISTENT, v_max=30.0) * 3.6
    assert 9.0 < peak < 10.5
    # the published Holtrop-Mennen without the bluff drag swims at an implausible speed (issue: 24.8 km/h)
    assert top_speed("water", vehicle, CONSISTENT.replace(water_resistance="holtrop_mennen"), v_max=30.0) * 3.6 > 18


def _forces(phase, s, v, u, vehicle, angle, opts):
    from hepsopt.simulate import _forces as forces

    return {k: float(val) for k, val in forces(phase, s, v, u, vehicle, angle, opts).items()
            if not isinstance(val, str)}


@pytest.mark.parametrize("theta", [8, 15])
def test_continuity_at_first_contact_and_at_the_toe(vehicle, theta):
    """Draft, buoyancy, every resistance term and the thrust agree where the models meet (1e-6 relative)."""
    th = theta * DEG
    opts = CONSISTENT
    at = slipway.toe(th, vehicle, opts)
    s_p = float(at.pitch_up_m)
    v, thrust = 2.1, 900.0
    u = [0.0, thrust, 0.0]
    level = _forces("water", -s_p - 3.0, v, u, vehicle, th, opts)  # the open-water model of the floating hull
    names = ("draft", "buoyancy", "R_F", "R_A", "R_TR", "R_bluff", "R_T", "S", "accel")
    for s in (-s_p - 1e-7, -s_p + 1e-7):
        contact = _forces("transition", s, v, u, vehicle, th, opts)
        for n in names:
            assert contact[n] == pytest.approx(level[n], rel=1e-6, abs=1e-9), (n, s)
    before = _forces("transition", -1e-9, v, u, vehicle, th, opts)
    after = _forces("transition", 1e-9, v, u, vehicle, th, opts)
    for n in ("draft", "buoyancy", "R_F", "R_A", "R_TR", "R_bluff", "R", "N_rear", "N_front", "accel"):
        assert after[n] == pytest.approx(before[n], rel=1e-6, abs=1e-3 if n == "N_rear" else 1e-9), n
    assert abs(after["N_rear"]) < 1e-3  # the rear wheels just touch at the toe
    # the propeller: one immersion rule, so the egress's water phase and transition push alike at the toe
    p = np.array([*vehicle.to_vector(), th, 10.0, 6.0, 0.0, 60.0, 0.0])
    veh, angle, _ = egress_phases.split_parameters(p, opts)
    x = [0.0, v, 0.0]
    t_prop = [0.0, 15.0, 0.0]
    # (the thrust share; one motor drives the propeller from its torque afloat and from its speed on the ramp)
    share_at_toe = [float(egress_phases.propulsion(ph, x, t_prop, veh, angle, opts)["immersion"])
                    for ph in ("water", "transition")]
    assert share_at_toe[0] == pytest.approx(share_at_toe[1], rel=1e-12)
    paper_drive = opts.replace(drivetrain="paper")  # the same torque to the propeller in both: the same push
    push = [float(egress_phases.propulsion(ph, x, t_prop, veh, angle, paper_drive)["thrust"])
            for ph in ("water", "transition")]
    assert push[0] == pytest.approx(push[1], rel=1e-12)
    far = float(egress_phases.propulsion("water", [-20.0, v, 0.0], t_prop, veh, angle, opts)["thrust"])
    # afloat the share is Minsaas et al.'s at the level draft's shaft submergence, 1 - 0.675 (1 - 0.769 h/R)^1.72
    seen = effective_vehicle(vehicle, opts)
    radius = 0.5 * seen.propeller_diameter_m
    h_over_r = (float(water.hull_afloat(seen).draft_m) - seen.propeller_depth_m - radius) / radius
    share = 1.0 - 0.675 * (1.0 - 0.769 * h_over_r) ** 1.72
    assert float(propeller.ventilation_share(water.hull_afloat(seen).draft_m, seen)) == pytest.approx(share, rel=1e-6)
    assert far == pytest.approx(share * float(propeller.open_water_thrust(
        propeller.speed_from_torque(0.975**2 * seen.propeller_gear_ratio * 15.0, v, seen,
                                    egress_phases.TORQUE_EPS), v, seen)), rel=1e-6)


def test_paper_options_keep_the_paper_hull(vehicle):
    """--model paper: the through-the-CG buoyancy, the C_B wedge, no first contact, full immersion afloat."""
    from hepsopt.physics.options import PAPER

    assert (PAPER.wedge_volume, PAPER.buoyancy_centre, PAPER.toe_contact, PAPER.propeller_immersion,
            PAPER.water_resistance) == ("paper", "cg", "none", "afloat_full", "holtrop_mennen")
    assert float(slipway.pitch_up_distance(20 * DEG, vehicle, PAPER)) == 0.0
    with pytest.raises(InputError, match="toe_draft = touchdown"):
        CONSISTENT.replace(toe_draft="archimedes")
