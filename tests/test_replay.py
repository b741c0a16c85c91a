"""The paper-as-implemented replay reaches the agreed fit quality with the calibrated vehicle."""


import numpy as np
import pytest

from hepsopt.paper import comparison_rows, replay_paper, reported_numbers, summary
from hepsopt.physics.options import CONSISTENT, PAPER


@pytest.fixture(scope="module")
def paper_replay(vehicle):
    res = replay_paper(vehicle, PAPER)
    return res, comparison_rows(res.numbers)


def test_every_reported_number_is_compared(paper_replay):
    _, rows = paper_replay
    assert {r[0] for r in rows} == set(reported_numbers())
    assert len(rows) == 80 + 36


def test_table_tolerances(paper_replay):
    _, rows = paper_replay
    summ = summary(rows)
    for t in ("table3", "table4", "table5"):
        assert summ[t][0] <= 0.03, t
    rel = {q: abs(e) for q, _, _, _, e in rows}
    assert max(v for q, v in rel.items() if q.startswith("table2")) <= 0.10
    assert max(v for q, v in rel.items() if q.startswith("table6")) <= 0.06


def test_land_and_water_tolerances(paper_replay):
    res, rows = paper_replay
    rel = {q: e for q, _, _, _, e in rows}
    for m in (665, 730, 795, 860):
        assert abs(rel[f"land.t_0_60.m{m}"]) <= 0.05
        assert abs(res.numbers[f"water.v_top.m{m}"] - 8.7) <= 0.5
    assert abs(res.numbers["land.v_top.m860"] - 65.0) <= 3.0


def test_paper_phenomena(paper_replay):
    res, _ = paper_replay
    n = res.numbers
    # R peaks mid-slope, P_req later, as the text says
    assert 0.3 <= n["transition.s_R_max.m860.theta20"] <= 0.8
    assert 1.2 <= n["transition.s_P_max.m860.theta20"] <= 2.0
    # velocity crossover: early on the 20 deg run is faster than the 10 deg one, at the end slower
    a = res.trajectories["transition.m860.theta20"]
    b = res.trajectories["transition.m860.theta10"]
    s = 0.3
    assert np.interp(s, a.s, a.v) > np.interp(s, b.s, b.v)
    assert a.v[-1] < b.v[-1]
    # the 6.4 s claim is not reproducible: the crossing takes ~1.3 s (< 4.8 s at a constant 0.5 m/s)
    assert n["transition.t_end.m860.theta20"] < 2.391 / 0.5


def test_consistent_model_stalls_on_steep_slipways(vehicle):
    res = replay_paper(vehicle, CONSISTENT, scenarios=("transition",))
    n = res.numbers
    # through the gears (0.951) the wheel force is capped at about 1570 N: it climbs 10 deg at every load (0.79 m/s
    # at the end at 860 kg, 1.63 m/s at 665 kg) and stalls at 15, 18 and 20 deg (0.26-0.49 m up at 20 deg); with
    # the paper's 0.9995 driveline the lightest load got up 15 deg
    for m in (665, 730, 795, 860):
        assert n[f"table2.u_end.m{m}.theta10"] > 0.5
        for th in (15, 18, 20):
            assert n[f"table2.u_end.m{m}.theta{th}"] == 0.0
        for th in (18, 20):
            assert 0.2 < n[f"transition.s_stall.m{m}.theta{th}"] < 2.391
    assert n["table2.u_end.m665.theta10"] > n["table2.u_end.m860.theta10"]
    # peak hydrodynamic resistance is a few hundred N, not ~1700 N
    assert n["table5.R_max.m860.theta20"] < 400.0
