"""Heat from the losses: the two-body (winding-housing) network in the simulator, the envelope law and the OCP.

Checked against hand calculations of the network's constants and rates, an independent integration of its
ODE (scipy), its energy balance (heat in = heat stored + heat to the coolant), and the limits it implies:
a locked rotor at full torque heats at the rate its copper loss gives, a held climb at full torque reaches
the limit and derates, a cruise at the continuous rating never passes it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hepsopt.egress import EgressSolver
from hepsopt.physics import thermal
from hepsopt.physics.options import model_options
from hepsopt.problems import load_problem
from hepsopt.simulate import simulate
from hepsopt.vehicle import load_vehicle

CONSISTENT = model_options("consistent")


def _hand_network(veh):
    """The network's constants by hand from the packaged fields: the corner's loss P_peak (1/0.89 - 1) split by
    the shares; the rated point P_rated at the corner speed; R = 1/(P_cu,r + (1 - s) P_core,r)."""
    corner_loss = veh.peak_power_kw * 1e3 * (1 / 0.89 - 1)
    rho = veh.rated_power_kw / veh.peak_power_kw
    cu_peak = 0.85 * corner_loss  # k_c T_max^2
    cu_rated, core_rated = cu_peak * rho**2, (0.08 + 0.0015) * corner_loss
    total = 1 / (cu_rated + 0.2 * core_rated)
    r_wh, r_ha = 0.8 * total, 0.2 * total
    return {"R_wh": r_wh, "R_ha": r_ha, "C_w": 40.0 / r_wh, "C_h": 900.0 / r_ha, "cu_peak": cu_peak}


def _locked_rotor(veh, t_end):
    """A locked rotor at T_max (no speed, no shaft power) afloat, the integration tight."""
    return simulate("water", veh, CONSISTENT, v0=0.0, t_end=t_end, stall_speed=-1.0, rtol=1e-11, atol=1e-13,
                    control=lambda t, x: np.array([0.0, 0.0, 0.0, veh.max_torque_nm, 0.0]))


def test_the_network_constants_are_the_hand_values():
    veh = load_vehicle()
    net, hand = thermal.network(veh), _hand_network(veh)
    for k in ("R_wh", "R_ha", "C_w", "C_h"):
        assert float(net[k]) == pytest.approx(hand[k], rel=1e-12), k
    # at the rating's point the steady winding temperature is the limit, by the network's own steady state
    torque, omega = thermal.rated_point(veh)
    assert float(torque * omega) == pytest.approx(veh.rated_power_kw * 1e3, rel=1e-12)
    steady = thermal.step(0.0, 0.0, *(float(h) for h in thermal.heat_W(torque, omega, veh)), 1e8, veh)
    assert steady[0] == pytest.approx(1.0, rel=1e-9)


def test_a_locked_rotor_at_full_torque_heats_at_its_copper_loss():
    """At T_max and no speed the winding takes k_c T_max^2 = 0.85 of the corner's loss (1,034 W) and no core loss:
    its initial rate is (P_cu - (theta_0 - theta_h0)/R_wh)/C_w by hand, and the run follows an independent
    integration of the ODE; the heat put in is what the two bodies store plus what the housing gives the coolant."""
    veh = load_vehicle()
    hand = _hand_network(veh)
    assert hand["cu_peak"] == pytest.approx(1034.0, abs=1.0)
    tr = _locked_rotor(veh, 20.0)
    th, thh, t = tr.states["theta"], tr.states["theta_h"], tr.t
    th0, thh0 = veh.initial_winding_temperature, veh.initial_housing_temperature
    rate0 = (hand["cu_peak"] - (th0 - thh0) / hand["R_wh"]) / hand["C_w"]
    assert (th[1] - th[0]) / (t[1] - t[0]) == pytest.approx(rate0, rel=1e-3)

    def ode(_t, x):
        flow = (x[0] - x[1]) / hand["R_wh"]
        return [(hand["cu_peak"] - flow) / hand["C_w"], (flow - x[1] / hand["R_ha"]) / hand["C_h"]]
    ref = solve_ivp(ode, (0.0, 20.0), [th0, thh0], t_eval=t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(th, ref.y[0], atol=1e-9)
    np.testing.assert_allclose(thh, ref.y[1], atol=1e-9)
    # energy: heat in = C_w d theta + C_h d theta_h + integral of theta_h / R_ha
    stored = hand["C_w"] * (th[-1] - th0) + hand["C_h"] * (thh[-1] - thh0)
    to_coolant = np.trapezoid(thh / hand["R_ha"], t)
    assert stored + to_coolant == pytest.approx(hand["cu_peak"] * 20.0, rel=1e-6)
    # so the limit comes after the peak's duration at no speed (the corner's core loss is not there: 30.12 s),
    # where the simulated locked rotor reaches it
    lasts = thermal.peak_duration(veh, veh.max_torque_nm, 0.0)
    assert lasts == pytest.approx(30.125, abs=2e-3)
    longer = _locked_rotor(veh, 35.0)
    assert np.interp(lasts, longer.t, longer.states["theta"]) == pytest.approx(1.0, abs=1e-6)


def test_the_peak_lasts_its_30_s_and_the_sizers_closed_form_agrees():
    """The packaged peak at the corner reaches the limit after 30.1 s from the warm start (the derating band's
    start, where the controller stops giving the full peak, after 28.3 s); a simulated run at T_max and the corner
    speed reaches theta = 1 and theta = FULL_PEAK then; the sizer's row (peak_margin, peak_ratio_for: the
    network's closed-form response, for the full peak) puts the same ratio at the full peak's duration."""
    veh = load_vehicle()
    lasts = thermal.peak_duration(veh)
    assert lasts == pytest.approx(30.1, abs=0.1)
    _, omega = thermal.rated_point(veh)
    tr = simulate("water", veh, CONSISTENT, v0=0.0, t_end=40.0, stall_speed=-1.0, rtol=1e-11, atol=1e-13,
                  control=lambda t, x: np.array([0.0, 0.0, 0.0, veh.max_torque_nm, float(omega)]))
    assert np.interp(lasts, tr.t, tr.states["theta"]) == pytest.approx(1.0, abs=1e-6)
    full = thermal.peak_duration(veh, level=thermal.FULL_PEAK)
    assert full == pytest.approx(28.35, abs=0.05)
    assert np.interp(full, tr.t, tr.states["theta"]) == pytest.approx(thermal.FULL_PEAK, abs=1e-6)
    ratio = thermal.peak_ratio_for(full, veh)
    assert ratio == pytest.approx(veh.peak_power_kw / veh.rated_power_kw, rel=1e-9)
    assert float(thermal.peak_margin(full, veh)) == pytest.approx(0.0, abs=1e-12)
    assert float(thermal.peak_margin(0.5 * full, veh)) > 0.0 > float(thermal.peak_margin(2 * full, veh))


def test_a_cruise_at_the_continuous_rating_never_passes_the_limit():
    """Five hours at the continuous torque of 300 rad/s: the winding creeps up to the limit and never passes it;
    5 % more torque passes it. At the corner speed the continuous torque is the rated torque."""
    veh = load_vehicle()
    omega = 300.0
    t_cont = float(thermal.continuous_torque(omega, veh))
    assert float(thermal.continuous_torque(thermal.rated_point(veh)[1], veh)) == pytest.approx(
        float(thermal.rated_point(veh)[0]), rel=1e-12)
    for factor, below in ((1.0, True), (1.05, False)):
        t = np.linspace(0.0, 5 * 3600.0, 2001)
        th, _ = thermal.integrate(t, factor * t_cont * np.ones_like(t), omega * np.ones_like(t), 0.0, 0.0, veh)
        if below:
            assert th.max() <= 1.0 + 1e-9 and th[-1] > 0.999
        else:
            assert th.max() > 1.05


def test_a_held_climb_at_full_torque_reaches_the_limit_and_derates():
    """The full-envelope law up a 9 deg ramp: full torque at a walking pace (1.8 m/s at most), the winding reaching
    the limit after about 30 s; there the controller derates the torque to what the winding passes to its housing
    (50.6 N*m), below what the ramp needs, and the vehicle stalls: theta never passes 1. The paper's model
    (unlimited) holds the full torque and its (unenforced) winding temperature passes the limit."""
    veh = load_vehicle()
    angle = math.radians(9.0)
    hot = simulate("land", veh, CONSISTENT, angle_rad=angle, v0=0.3, t_end=600.0)
    torque = hot.outputs["F_wheel"] * veh.wheel_radius_m / (0.975**2 * veh.wheel_gear_ratio)
    theta = hot.states["theta"]
    assert hot.status == "stalled" and hot.v.max() < 2.0
    assert theta.max() <= 1.0 + 1e-6 and theta.max() > 0.999
    band = np.argmax(theta >= 1 - thermal.DERATING_BAND)
    assert 25.0 < hot.t[band] < 35.0
    np.testing.assert_allclose(torque[:band - 1], veh.max_torque_nm, rtol=1e-9)
    hold = float(thermal.holding_torque(hot.states["theta_h"][-1], veh))
    allowed = float(thermal.available_torque(theta[-1], hot.states["theta_h"][-1], veh))
    assert torque[-1] == pytest.approx(allowed, rel=1e-9) and torque[-1] == pytest.approx(hold, rel=5e-3)
    free = simulate("land", veh, model_options("consistent").replace(motor_thermal="unlimited"), angle_rad=angle,
                    v0=0.3, t_end=60.0)
    assert free.states["theta"].max() > 1.1


@pytest.mark.slow
def test_long_egress_keeps_the_winding_limit_and_is_slower_than_unlimited():
    """300 m up the 8 deg ramp (about 58 s): the optimal control keeps theta <= 1 (the temperatures bounded states:
    the horizon is long enough for the limit to bind) and it binds, no slower than the derating envelope law and
    slower than the same OCP with an unlimited peak, whose reported winding temperature passes 1. 500 m cannot be
    climbed: the ramp needs 52.9 N*m, more than the continuous torque (48 N*m), and the stall names the winding."""
    problem = load_problem("min_time_egress").with_values({"end_distance_m": 300.0})
    vehicle = problem.vehicle()
    res = EgressSolver(problem).solve(vehicle)
    assert res.extras["solver"].thermal_bound
    theta = np.concatenate([o["theta"] for o in res.outputs])
    assert 1.0 - 1e-6 <= theta.max() <= 1.0 + 1e-6
    assert res.verification["max_rel_error"] < 1e-4
    assert res.final_time_s <= res.envelope_time_s
    free = EgressSolver(problem, problem.options().replace(motor_thermal="unlimited")).solve(vehicle)
    assert free.final_time_s < res.final_time_s - 0.3
    assert max(float(o["theta"].max()) for o in free.outputs) > 1.02
    # a short egress never carries the states: the bound cannot act within its horizon
    short = EgressSolver(load_problem("min_time_egress"))
    r = short.solve(vehicle)
    assert not r.extras["solver"].thermal_bound and 0.5 < max(float(o["theta"].max()) for o in r.outputs) < 0.6
    from hepsopt.errors import InfeasibleError

    far = load_problem("min_time_egress").with_values({"end_distance_m": 500.0})
    with pytest.raises(InfeasibleError, match="the winding's temperature"):
        EgressSolver(far).solve(vehicle)
