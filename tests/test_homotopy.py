"""The regularisation homotopy of a solve: the passes at ``[solver] homotopy_regularization``, the last step at the
problem's own ``regularization`` on one NLP whose weight is a parameter."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from hepsopt.egress import EgressSolver
from hepsopt.ocp.collocation import radau_scheme
from hepsopt.problems import load_problem


def _quadrature_of_squared_controls(tr, w):
    """By hand: sum over phases of the Radau quadrature of sum_j (u_j / u_scale_j)^2 over the phase's unit time."""
    total = 0.0
    for ph, mesh, sol in zip(tr.ocp.phases, tr.meshes, tr.unpack(w).phases, strict=True):
        q = radau_scheme(mesh.degree).quadrature
        weights = np.kron(mesh.fractions, q)
        scaled = sol.u / np.asarray(ph.control_scale, float)[:, None]
        total += float(np.sum((scaled ** 2).sum(axis=0) * weights))
    return total


def test_the_regularisation_weight_is_a_parameter_of_one_nlp():
    problem = load_problem("paper_transition")
    solver = EgressSolver(problem)
    res = solver.solve(problem.vehicle(), refine=False, verify=False)
    tr = res.extras["transcription"]
    f = ca.Function("f", [tr._nlp["x"], tr._nlp["p"]], [tr._nlp["f"]])
    w = res.nlp.w
    p = res.parameters
    at = {r: float(f(w, tr.with_regularization(r).nlp_parameters(p))) for r in (0.0, 1e-6, 1e-3)}
    q = _quadrature_of_squared_controls(tr, w)
    assert q > 0.1  # the controls are not zero: the check below can fail
    for r in (1e-6, 1e-3):
        assert at[r] - at[0.0] == pytest.approx(r * q, rel=1e-9)


@pytest.fixture(scope="module")
def homotopy_and_not():
    """min_time_egress at 5 deg, mu 0.9 with the homotopy (the default) and without it: a point where the path at
    the problem's own regularisation ends on another local optimum, 9 ms slower (docs/solver.md)."""
    problem = load_problem("min_time_egress").with_values({"slipway_angle_deg": 5.0, "friction": 0.9})
    with_h = EgressSolver(problem).solve(problem.vehicle(), problem)
    off = dataclasses.replace(problem, solver={**problem.solver, "homotopy_regularization": 0.0})
    without = EgressSolver(off).solve(off.vehicle(), off)
    return problem, with_h, without


@pytest.mark.slow
def test_the_homotopy_ends_on_an_optimum_of_the_problem_itself(homotopy_and_not):
    problem, res, without = homotopy_and_not
    r = float(problem.solver["regularization"])
    assert [ps.regularization for ps in res.passes][-1] == r
    assert res.passes[0].regularization == float(problem.solver["homotopy_regularization"])
    assert {ps.regularization for ps in without.passes} == {r}
    assert res.verification["max_rel_error"] < 1e-5 and res.collocation_error <= float(problem.mesh["tolerance"])
    # a second method: the final NLP at the problem's weight solved again from the answer's primal point alone
    # (no multipliers, a small barrier) stays where it is, to IPOPT's tol 1e-9 (which leaves 1e-8 of the final time
    # free: docs/solver.md), so the answer is that NLP's own KKT point, not the homotopy's (another optimum is 1e-3 off)
    tr = res.extras["transcription"]
    assert tr.regularization == r
    again = tr.solve(res.parameters, res.solution, primal=True)
    assert again.success
    assert again.solution.final_time == pytest.approx(res.final_time_s, rel=1e-7)
    # and no worse than the path without the homotopy, which stops 9 ms slower here
    assert res.final_time_s <= without.final_time_s + 1e-7
    assert res.iterations < without.iterations


def test_a_negative_homotopy_weight_is_a_one_line_error(tmp_path):
    text = (Path(__file__).parents[1] / "problems" / "paper_transition.toml").read_text()
    bad = tmp_path / "homotopy.toml"
    bad.write_text(text.replace("[solver]", "[solver]\nhomotopy_regularization = -1e-4"))
    r = subprocess.run([sys.executable, "-m", "hepsopt", "solve", str(bad), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "[solver] homotopy_regularization = -0.0001: allowed 0 or a positive number" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    bad.write_text(text.replace("[solver]", "[solver]\nhomotopy_regularization = 0"))
    assert load_problem(str(bad)).solver["homotopy_regularization"] == 0
