"""Calibration recovers known parameters from numbers simulated with them."""

import math

import pytest

from hepsopt import paper
from hepsopt.paper.calibrate import CalibrationGroup, fit_group
from hepsopt.physics.options import PAPER


def test_calibration_recovers_known_transition_parameters(vehicle):
    truth = vehicle.replace(driveline_efficiency=0.93, paper_toe_draft_m=0.64)

    def run(v, o):
        return paper.replay_transition(v, o, masses=(665.0, 860.0), angles_deg=(10.0, 20.0), rtol=1e-10)

    targets = tuple(q for q in run(truth, PAPER).numbers if q.split(".")[0] in ("table2", "table3", "table6"))
    reference = run(truth, PAPER).numbers
    group = CalibrationGroup("test", ("driveline_efficiency", "paper_toe_draft_m"), ((0.8, 1.0), (0.4, 0.9)),
                             run, targets)
    start = vehicle.replace(driveline_efficiency=0.88, paper_toe_draft_m=0.75)
    fitted, fit = fit_group(group, start, PAPER, reference=reference)
    assert fitted.driveline_efficiency == pytest.approx(0.93, rel=1e-4)
    assert fitted.paper_toe_draft_m == pytest.approx(0.64, rel=1e-4)
    assert fit.rms_rel_error < 1e-5


def test_calibration_recovers_land_parameters(vehicle):
    truth = vehicle.replace(peak_power_kw=11.0, drag_area_m2=1.4)

    def run(v, o):
        return paper.replay_land(v, o, masses=(860.0,))

    targets = ("land.t_0_60.m860", "land.v_top.m860", "land.d_0_60.m860")
    reference = run(truth, PAPER).numbers
    group = CalibrationGroup("land-test", ("peak_power_kw", "drag_area_m2"), ((8.0, 14.0), (0.8, 2.5)), run, targets)
    fitted, _ = fit_group(group, vehicle, PAPER, reference=reference)
    assert fitted.peak_power_kw == pytest.approx(11.0, rel=1e-3)
    assert fitted.drag_area_m2 == pytest.approx(1.4, rel=1e-3)


def test_tolerance_use_is_the_worst_criterion_over_its_tolerance():
    from hepsopt.paper.calibrate import GROUPS, tolerance_use

    transition = GROUPS[0]
    rel = {"table2.a": 0.05, "table2.b": -0.09, "table6.a": 0.03, "table3.a": 0.01, "table3.b": -0.05,
           "table4.a": 0.0, "table5.a": 0.02}
    # the agreed tolerances: table2 max 0.09/0.10 = 0.9; table6 0.03/0.06 = 0.5; table3 mean 0.03/0.03 = 1.0;
    # table5 mean 0.02/0.03; and REPRODUCTION.md's maxima: table2 0.09/0.090 = 1.0, table3 0.05/0.032 = 1.5625,
    # table5 0.02/0.016 = 1.25, table6 0.03/0.053
    assert tolerance_use(transition, rel) == pytest.approx(1.5625)
    rel["table3.b"] = -0.01
    assert tolerance_use(transition, rel) == pytest.approx(1.25)
    rel["table5.a"] = 0.01
    assert tolerance_use(transition, rel) == pytest.approx(1.0)  # table2's max at both its bounds
    assert math.isnan(tolerance_use(GROUPS[1], rel))
