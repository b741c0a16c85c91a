"""Every erratum option: the paper's choice and the consistent one, each against its own formula."""

import math

import pytest

from hepsopt import phases
from hepsopt.errors import InputError
from hepsopt.physics import propeller, slipway
from hepsopt.physics.options import CHOICES, CONSISTENT, PAPER, PRINTED, ModelOptions

DEG = math.pi / 180
TH = 15 * DEG


def tf(vehicle, opts, s=0.3, v=1.5, force=2000.0, theta=TH):
    return phases.transition_forces(s, v, force, 0.0, vehicle, theta, opts)


def test_every_option_has_a_paper_and_a_consistent_choice():
    for name, (allowed, doc) in CHOICES.items():
        assert getattr(CONSISTENT, name) in allowed and getattr(PAPER, name) in allowed and doc
    # eq23_angle and wetted_surface_beam are printed-only errata; holtrop_version is a documented choice,
    # egress_battery a choice of what an egress counts (the bus in both presets; a problem asks for the pack), and
    # slip_switch a choice of formulation (the mesh break in both presets; free on request), and hull a choice of
    # input (the coefficients in both presets; a mesh on request)
    assert {n for n in CHOICES if getattr(PAPER, n) != getattr(CONSISTENT, n)} >= set(CHOICES) - {
        "eq23_angle", "wetted_surface_beam", "holtrop_version", "egress_battery", "slip_switch", "hull"}
    with pytest.raises(InputError, match="allowed printed, theta"):
        ModelOptions(eq23_angle="twenty")


def test_transition_rolling_printed_lacks_the_mass(vehicle):
    printed = tf(vehicle, PAPER.replace(transition_rolling="printed"))["F_f"]
    implemented = tf(vehicle, PAPER)["F_f"]
    assert printed == pytest.approx(0.094176 * math.cos(TH), rel=1e-4)
    assert implemented == pytest.approx(printed * vehicle.mass_kg)
    # consistent: all wheels, relieved by buoyancy
    c = tf(vehicle, CONSISTENT)
    assert c["F_f"] == pytest.approx(vehicle.slipway_rolling_coefficient * (vehicle.weight_N - c["buoyancy"])
                                     * math.cos(TH))


def test_eq23_hard_coded_20_degrees(vehicle):
    a = tf(vehicle, PAPER.replace(eq23_angle="printed"), theta=10 * DEG)
    b = tf(vehicle, PAPER, theta=10 * DEG)
    assert a["F_f"] / b["F_f"] == pytest.approx(math.cos(20 * DEG) / math.cos(10 * DEG))


def test_transition_density(vehicle):
    a = tf(vehicle, PAPER)["buoyancy"]
    b = tf(vehicle, PAPER.replace(transition_density="consistent"))["buoyancy"]
    assert b / a == pytest.approx(1025.0 / 1000.0, rel=1e-6)


def test_waterline_length_sin_vs_tan(vehicle):
    a = tf(vehicle, PAPER)
    b = tf(vehicle, PAPER.replace(waterline_length="consistent"))
    assert a["L_wl"] == pytest.approx(a["draft"] / math.sin(TH), rel=1e-6)
    assert b["V_c"] / a["V_c"] == pytest.approx(math.cos(TH), rel=1e-6)


def test_wetted_surface_beam_term(vehicle):
    a = tf(vehicle, PAPER.replace(wetted_surface_beam="printed"))
    b = tf(vehicle, PAPER)
    d = a["draft"]
    assert a["S"] / b["S"] == pytest.approx((2 * d + 1.5043) / (2 * d + 1.701), rel=1e-6)


def test_transom_coefficient(vehicle):
    a = tf(vehicle, PAPER)
    b = tf(vehicle, PAPER.replace(transom="holtrop"))
    assert a["R_TR"] == pytest.approx(0.5 * 1000 * a["A_M"] * 1.5**2, rel=1e-9)  # C_6 = 1: 850.5 d V^2
    assert b["R_TR"] < 0.2 * a["R_TR"]  # Holtrop c6 <= 0.2


def test_wave_resistance_frozen_acts_at_rest(vehicle):
    frozen = tf(vehicle, PAPER, v=0.0)["R_W"]
    d, a = tf(vehicle, PAPER, v=0.0)["draft"], TH
    assert frozen == pytest.approx(267.0 * d * d / math.sin(a), rel=2e-4)
    assert tf(vehicle, PAPER.replace(wave_resistance="speed_dependent"), v=0.0)["R_W"] < 1e-12


def test_inertia_literal_doubles_effective_mass(vehicle):
    lit = tf(vehicle, PAPER)
    once = tf(vehicle, PAPER.replace(inertia="once"))
    net = 2000.0 - lit["F_f"] - lit["F_i"] - lit["R"]
    assert lit["accel"] == pytest.approx(net / ((1 + vehicle.paper_inertia_factor) * vehicle.mass_kg))
    assert once["accel"] == pytest.approx(net / (vehicle.rotating_mass_factor * vehicle.mass_kg))


def test_toe_draft_fitted_vs_archimedes(vehicle):
    fitted = slipway.toe_draft(20 * DEG, vehicle, PAPER)
    assert fitted == pytest.approx(vehicle.paper_toe_draft_m)
    # the text's 0.685 m is not a fitted target: the tables alone put the toe draft within 5 % of it
    assert fitted == pytest.approx(0.685, rel=0.05)
    r = slipway.transition_hydrodynamics(0.0, fitted, 20 * DEG, vehicle, PAPER)
    assert r["buoyancy"] / vehicle.weight_N > 1.7  # the paper's d_max floats 1.88 x the weight (REPRODUCTION.md)
    arch = slipway.toe_draft(20 * DEG, vehicle, CONSISTENT.replace(toe_draft="archimedes", buoyancy_centre="cg",
                                                                     wedge_volume="paper"))
    assert arch < 0.55
    # the consistent toe (the rear wheels touch down) is shallower still: the front axle carries part of the weight
    assert slipway.toe_draft(20 * DEG, vehicle, CONSISTENT) < arch


def test_water_draft_fixed_makes_resistance_mass_independent(vehicle):
    light, heavy = vehicle.replace(mass_kg=665.0), vehicle
    fixed = [phases.water_forces(2.0, 0.0, v, PAPER)["R_T"] for v in (light, heavy)]
    arch = [phases.water_forces(2.0, 0.0, v, CONSISTENT)["R_T"] for v in (light, heavy)]
    assert fixed[0] == pytest.approx(fixed[1])
    assert arch[0] < arch[1]


def test_propeller_thrust_printed_exceeds_shaft_power(vehicle):
    env = phases.water_envelope(2.4, vehicle, PRINTED)
    factor = propeller.printed_ratio_factor(vehicle)
    assert factor == pytest.approx(vehicle.driveline_efficiency * vehicle.kt0 / vehicle.kq0)
    assert env["thrust"] * 2.4 > 5.0 * env["shaft_power"]  # 5-6 x the shaft power as thrust power
    ow = phases.water_envelope(2.4, vehicle, CONSISTENT)
    assert ow["thrust"] * 2.4 < ow["shaft_power"]


def test_transition_traction_and_traction_limit(vehicle):
    hyper = phases.transition_envelope(0.0, 0.5, vehicle, 20 * DEG, PAPER)
    assert hyper == pytest.approx(vehicle.driveline_efficiency * vehicle.rated_power_W / 0.5)
    assert hyper > 13000.0
    env = phases.transition_envelope(1.5, 0.5, vehicle, 20 * DEG, CONSISTENT)
    f = tf(vehicle, CONSISTENT, s=1.5, v=0.5, theta=20 * DEG)
    assert env <= f["F_traction_max"] * (1 + 1e-12)
    slippery = vehicle.replace(friction=0.1)
    n_rear = tf(slippery, CONSISTENT, s=1.5, v=0.5, theta=20 * DEG)["N_rear"]
    onset = phases.TRACTION_ONSET_N  # max(N_rear, 0) smoothed over 10 N
    assert phases.transition_envelope(1.5, 0.5, slippery, 20 * DEG, CONSISTENT) == pytest.approx(
        0.1 * 0.5 * (n_rear + math.sqrt(n_rear**2 + onset**2)), rel=1e-12)
    assert phases.transition_envelope(1.5, 0.5, slippery, 20 * DEG, CONSISTENT) == pytest.approx(0.1 * n_rear, rel=1e-5)
