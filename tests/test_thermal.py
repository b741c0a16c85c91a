"""The time-limited peak: the winding temperature in the simulator, the envelope law and the OCP."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hepsopt.egress import EgressSolver
from hepsopt.physics import thermal
from hepsopt.physics.options import model_options
from hepsopt.problems import load_problem
from hepsopt.simulate import simulate
from hepsopt.vehicle import load_vehicle


def test_winding_temperature_under_constant_power_is_the_first_order_solution():
    """theta(t) = r^2 - (r^2 - theta0) exp(-t/tau) at a constant shaft power r x P_rated, and the limit is
    reached at peak_duration(r, theta0, tau)."""
    veh = load_vehicle()
    r = 1.3
    power = r * veh.rated_power_kw * 1e3
    tau, th0 = veh.winding_time_constant_s, veh.initial_winding_temperature
    tr = simulate("water", veh, model_options("consistent"), v0=1.0, t_end=40.0,
                  control=lambda t, x: np.array([0.0, 0.0, power]), rtol=1e-11, atol=1e-12, stall_speed=-1.0)
    assert tr.t[-1] == pytest.approx(40.0)
    exact = r**2 - (r**2 - th0) * np.exp(-tr.t / tau)
    assert np.max(np.abs(tr.states["theta"] - exact)) < 1e-8
    t_peak = thermal.peak_duration(r, th0, tau)
    assert np.interp(t_peak, tr.t, tr.states["theta"]) == pytest.approx(1.0, abs=1e-6)  # (linear interpolation)
    # the packaged motor: its peak (1.31 x rated) lasts the 30 s of a data sheet's peak rating, to a second
    assert thermal.peak_duration(veh.peak_power_kw / veh.rated_power_kw, th0, tau) == pytest.approx(31.5, abs=0.5)
    # and peak_ratio_for is its inverse
    assert float(thermal.peak_ratio_for(t_peak, th0, tau)) == pytest.approx(r, rel=1e-12)
    assert thermal.peak_duration(1.0, th0, tau) == math.inf


def test_envelope_law_derates_to_the_rating_at_the_limit_and_the_paper_does_not():
    """A 2-minute full-envelope run up an 8 deg ramp: with the winding model the power falls from the peak to
    the continuous rating as theta reaches 1 and theta never passes it; the paper's model runs at the peak
    throughout and its (unenforced) winding temperature goes past the limit."""
    veh = load_vehicle()
    angle = math.radians(8.0)
    hot = simulate("land", veh, model_options("consistent"), angle_rad=angle, v0=1.0, t_end=120.0)
    assert np.max(hot.states["theta"]) <= 1.0 + 1e-6
    power = hot.outputs["P_wheel"] / 0.975**2  # through the consistent model's two gear stages
    assert power[-1] == pytest.approx(veh.rated_power_kw * 1e3, rel=2e-3)
    early = hot.t < 40.0  # below the corner speed until 25 s (through the gears the climb accelerates slowly)
    assert np.max(power[early]) == pytest.approx(veh.peak_power_kw * 1e3, rel=1e-6)
    paper = simulate("land", veh, model_options("paper"), angle_rad=angle, v0=1.0, t_end=120.0)
    assert np.max(paper.states["theta"]) > 1.3
    # where theta first reaches the derating band the simulated time matches the hand value of a run at the peak
    # from the time the motor first reaches its power limit (the constant-torque start heats less)
    t_peak = hot.t[np.argmax(power >= veh.peak_power_kw * 1e3 * (1 - 1e-6))]
    theta_peak = float(np.interp(t_peak, hot.t, hot.states["theta"]))
    r2, limit = (veh.peak_power_kw / veh.rated_power_kw) ** 2, 1 - thermal.DERATING_BAND
    hand = t_peak + veh.winding_time_constant_s * math.log((r2 - theta_peak) / (r2 - limit))
    assert hot.t[np.argmax(hot.states["theta"] >= limit)] == pytest.approx(hand, rel=2e-3)


@pytest.mark.slow
def test_long_egress_keeps_the_winding_limit_and_is_slower_than_unlimited():
    """500 m up the ramp (about 90 s): the optimal control keeps theta <= 1 (the winding temperature a bounded
    state: the horizon is long enough for it to bind), is no slower than the derating envelope law and slower
    than the same OCP with an unlimited peak, whose reported winding temperature goes past 1."""
    problem = load_problem("min_time_egress").with_values({"end_distance_m": 500.0})
    vehicle = problem.vehicle()
    res = EgressSolver(problem).solve(vehicle)
    assert res.extras["solver"].thermal_bound  # the horizon is long enough: solved with the winding state
    theta = np.concatenate([o["theta"] for o in res.outputs])
    assert theta.max() <= 1.0 + 1e-6 and theta.max() >= 1.0 - 1e-6
    assert res.verification["max_rel_error"] < 1e-4
    assert res.final_time_s <= res.envelope_time_s
    free = EgressSolver(problem, problem.options().replace(motor_thermal="unlimited")).solve(vehicle)
    assert free.final_time_s < res.final_time_s - 5.0
    assert max(float(o["theta"].max()) for o in free.outputs) > 1.2
    # a short egress never carries the state: the bound cannot act within its horizon
    short = EgressSolver(load_problem("min_time_egress"))
    r = short.solve(vehicle)
    assert not r.extras["solver"].thermal_bound and 0.5 < max(float(o["theta"].max()) for o in r.outputs) < 0.7
