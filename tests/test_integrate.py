"""The Dormand-Prince integrator against closed forms: accuracy to its tolerance, the order of its
dense output, event location, and a failure it must report."""

import math

import casadi as ca
import numpy as np
import pytest

from hepsopt import integrate


def _oscillator() -> tuple[ca.Function, ca.Function]:
    """x'' = -w^2 x (w = a[0]) with the events [x1, x2 - a[1]]: x = cos(w t), x' = -w sin(w t)."""
    x, a = ca.SX.sym("x", 2), ca.SX.sym("a", 2)
    rhs = ca.Function("osc", [x, a], [ca.vertcat(x[1], -a[0] ** 2 * x[0])])
    events = ca.Function("osc_events", [x, a], [ca.vertcat(x[0], x[1] - a[1])])
    return rhs, integrate.step_function(rhs, events)


@pytest.mark.parametrize("rtol", [1e-6, 1e-9, 1e-12])
def test_the_oscillator_is_integrated_to_the_tolerance(rtol):
    rhs, step = _oscillator()
    w = 2.0
    run = integrate.integrate(step, rhs, np.array([1.0, 0.0]), np.array([w, 10.0]), 10.0, rtol=rtol, atol=rtol)
    assert run.status == "time" and run.t[-1] == pytest.approx(10.0, abs=1e-12)
    exact = np.vstack([np.cos(w * run.t), -w * np.sin(w * run.t)])
    # global error over 3 periods: within a few hundred local tolerances
    assert np.max(np.abs(run.x - exact)) < 300 * rtol
    # between the steps: the continuous extension, as good as the steps at a fine tolerance
    t = np.linspace(0.0, 10.0, 997)
    assert np.max(np.abs(run.at(t) - np.vstack([np.cos(w * t), -w * np.sin(w * t)]))) < 1000 * rtol


def test_the_dense_output_is_of_order_four():
    """One step of h from the exact state: the continuous extension's error at mid-step falls as h^5
    (order four), not h^4 as a cubic Hermite interpolant's would."""
    rhs, step = _oscillator()
    a = ca.DM([1.0, 0.0])
    errors = []
    for h in (0.4, 0.2, 0.1):
        x0 = np.array([1.0, 0.0])
        k0 = np.asarray(rhs(x0, a)).ravel()
        out = step(x0, k0, h, a)
        run = integrate.Integration(np.array([0.0, h]), np.column_stack([x0, np.asarray(out[0]).ravel()]),
                                    np.column_stack([k0, np.asarray(out[1]).ravel()]), np.asarray(out[4]), "time")
        errors.append(abs(float(run.at(np.array([0.5 * h]))[0, 0]) - math.cos(0.5 * h)))
    rates = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert min(rates) > 4.6


def test_events_are_located_to_the_integration_accuracy():
    rhs, step = _oscillator()
    w = 1.5
    # x1 = cos(w t) falls through zero at pi/(2 w), 3 pi/(2 w)...: non-terminal, every one recorded
    run = integrate.integrate(step, rhs, np.array([1.0, 0.0]), np.array([w, 10.0]), 10.0, rtol=1e-11, atol=1e-12,
                              events=(integrate.Event(0, -1, terminal=False),))
    expected = [(math.pi / 2 + 2 * math.pi * n) / w for n in range(3)]
    assert run.event_times[0] == pytest.approx(expected, abs=1e-9)
    # terminal, rising through the speed level 0.5 (x2 = -w sin(w t) first rises after t = pi/w)
    run = integrate.integrate(step, rhs, np.array([1.0, 0.0]), np.array([w, 0.5]), 10.0, rtol=1e-11, atol=1e-12,
                              events=(integrate.Event(1, 1),))
    t_hit = (math.pi + math.asin(0.5 / w)) / w
    assert run.status == 1 and run.t[-1] == pytest.approx(t_hit, abs=1e-9)
    assert run.x[1, -1] == pytest.approx(0.5, abs=1e-9)


def test_a_solution_that_blows_up_is_reported():
    x, a = ca.SX.sym("x"), ca.SX.sym("a")
    rhs = ca.Function("blow", [x, a], [x ** 2])  # x = 1/(1 - t): infinite at t = 1
    with pytest.raises(integrate.IntegrationError):
        integrate.integrate(integrate.step_function(rhs), rhs, np.array([1.0]), np.array([0.0]), 2.0)
