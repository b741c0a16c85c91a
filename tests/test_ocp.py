"""The LGR transcription on problems with known analytic optima, linkages and warm starts."""

import math

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from hepsopt.ocp.collocation import interpolation_matrix, radau_scheme
from hepsopt.ocp.multiphase import Guess, Mesh, MultiphaseOCP, Phase, Transcription
from hepsopt.ocp.refine import TranscriptionCache, ladder_count, phase_errors, refined_mesh


def test_radau_scheme_differentiates_and_integrates_polynomials_exactly():
    for k in (1, 2, 3, 5):
        sch = radau_scheme(k)
        assert sch.tau[0] == 0.0 and sch.tau[-1] == pytest.approx(1.0)
        y = sch.tau**k  # degree-k polynomial: derivative exact at every node
        assert np.allclose(y @ sch.derivative, k * sch.tau ** (k - 1) if k > 1 else np.ones(k + 1))
        # Radau quadrature with K points is exact to degree 2K - 2
        deg = 2 * k - 2
        assert sch.quadrature @ sch.tau[1:] ** deg == pytest.approx(1.0 / (deg + 1))
    m = interpolation_matrix(np.array([0.0, 0.5, 1.0]), np.array([0.25]))
    assert m @ np.array([0.0, 0.25, 1.0]) == pytest.approx(0.0625)  # x^2 reproduced


def _double_integrator_phase(name, u_lb, u_ub):
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 1)
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[1], u[0])])
    return Phase(name, ("s", "v"), ("a",), f, np.array([-10.0, -10.0]), np.array([10.0, 10.0]), np.array([u_lb]),
                 np.array([u_ub]), np.ones(2), np.ones(1))


def _double_integrator():
    """Rest to rest in minimum time; the switch is the phase boundary (free durations), accelerating
    (0 <= u <= 1) then braking (-1 <= u <= 0), so no interval holds a control jump."""
    phases = [_double_integrator_phase("accelerate", 0.0, 1.0), _double_integrator_phase("brake", -1.0, 0.0)]
    n = len(phases)
    x0, xf, durations, p = ca.SX.sym("x0", 2 * n), ca.SX.sym("xf", 2 * n), ca.SX.sym("T", n), ca.SX.sym("p", 1)
    e = ca.vertcat(x0[0], x0[1], xf[2 * n - 2] - p[0], xf[2 * n - 1])
    return MultiphaseOCP(phases, 1, ca.Function("J", [x0, xf, durations, p], [ca.sum1(durations)]),
                         ca.Function("b", [x0, xf, durations, p], [e]), np.zeros(4), np.zeros(4))


def _flat_guess(tr, n_phases, duration):
    states = [np.zeros((2, m.intervals * m.degree + 1)) for m in tr.meshes]
    controls = [np.zeros((1, m.intervals * m.degree)) for m in tr.meshes]
    return Guess(states, controls, np.full(n_phases, duration))


@pytest.mark.parametrize("distance", [1.0, 2.5])
def test_double_integrator_minimum_time_is_bang_bang_optimum(distance):
    """x'' = u, |u| <= 1, rest to rest over a distance D: T* = 2 sqrt(D), switch at T*/2."""
    ocp = _double_integrator()
    tr = Transcription(ocp, [Mesh.uniform(3, 3), Mesh.uniform(3, 3)])
    res = tr.solve(np.array([distance]), _flat_guess(tr, 2, 1.0))
    assert res.success
    assert res.objective == pytest.approx(2.0 * math.sqrt(distance), abs=1e-5)
    acc, brake = res.solution.phases
    assert acc.duration == pytest.approx(math.sqrt(distance), abs=1e-5)
    assert np.allclose(acc.u, 1.0, atol=1e-5) and np.allclose(brake.u, -1.0, atol=1e-5)
    # linkage: the brake phase starts where the acceleration phase ends, in time and in every state
    assert brake.t_start == pytest.approx(acc.t_start + acc.duration, abs=1e-12)
    assert np.allclose(brake.x[:, 0], acc.x[:, -1], atol=1e-9)
    assert acc.x[1, -1] == pytest.approx(math.sqrt(distance), abs=1e-5)  # peak speed = a * T/2


def test_warm_start_returns_the_same_optimum_in_fewer_iterations():
    ocp = _double_integrator()
    tr = Transcription(ocp, [Mesh.uniform(4, 3), Mesh.uniform(4, 3)])
    first = tr.solve(np.array([1.0]), _flat_guess(tr, 2, 1.0))
    cold = tr.solve(np.array([1.2]), _flat_guess(tr, 2, 1.0))
    warm = tr.solve(np.array([1.2]), None, warm_from=first)
    assert warm.objective == pytest.approx(cold.objective, abs=1e-7)
    assert warm.objective == pytest.approx(2.0 * math.sqrt(1.2), abs=1e-5)
    assert warm.iterations < cold.iterations


def _cycloid_time(xf, yf, g):
    phi = brentq(lambda f: (f - math.sin(f)) / (1.0 - math.cos(f)) - xf / yf, 1e-6, 2.0 * math.pi - 1e-6)
    radius = yf / (1.0 - math.cos(phi))
    return phi * math.sqrt(radius / g)


def _brachistochrone(g=9.81):
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 2)
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[2] * ca.sin(u[0]), x[2] * ca.cos(u[0]), g * ca.cos(u[0]))])
    ph = Phase("slide", ("x", "y", "v"), ("theta",), f, np.array([-10.0, -10.0, 0.0]), np.array([10.0, 10.0, 50.0]),
               np.array([0.0]), np.array([math.pi]), np.ones(3), np.ones(1))
    x0, xfin, durations = ca.SX.sym("x0", 3), ca.SX.sym("xf", 3), ca.SX.sym("T", 1)
    e = ca.vertcat(x0, xfin[0] - p[0], xfin[1] - p[1])
    ocp = MultiphaseOCP([ph], 2, ca.Function("J", [x0, xfin, durations, p], [durations[0]]),
                        ca.Function("b", [x0, xfin, durations, p], [e]), np.zeros(5), np.zeros(5))
    return ocp, f


def _slide_guess(mesh, xf, yf):
    tau = mesh.state_nodes()
    return Guess([np.vstack([xf * tau, yf * tau, 3.0 * tau])], [np.full((1, tau.size - 1), 1.0)], np.array([1.0]))


@pytest.mark.parametrize("xf, yf", [(2.0, 1.0), (1.0, 1.0)])
def test_brachistochrone_matches_the_cycloid(xf, yf):
    """x' = v sin(theta), y' = v cos(theta) (y down), v' = g cos(theta): the cycloid's time."""
    g = 9.81
    ocp, f = _brachistochrone(g)
    mesh = Mesh.uniform(10, 4)
    tr = Transcription(ocp, [mesh])
    res = tr.solve(np.array([xf, yf]), _slide_guess(mesh, xf, yf))
    assert res.success
    assert res.objective == pytest.approx(_cycloid_time(xf, yf, g), abs=1e-5)
    # energy: v = sqrt(2 g y) along the optimum
    sol = res.solution.phases[0]
    assert np.allclose(sol.x[2], np.sqrt(2 * g * np.maximum(sol.x[1], 0.0)), atol=1e-4)
    errors = phase_errors(lambda xx, uu: f(xx, uu, [xf, yf]), sol, np.ones(3) * 1e-3)
    assert errors.max() < 1e-5


def test_one_built_nlp_serves_every_mesh_of_its_shape():
    """The interval lengths are NLP parameters: the uniform mesh's NLP, moved onto a graded mesh of the
    same shape, gives what an NLP built on the graded mesh gives, and the cycloid's time."""
    ocp, _ = _brachistochrone()
    graded = Mesh(np.array([0.02, 0.03, 0.05, 0.1, 0.1, 0.1, 0.1, 0.15, 0.15, 0.2]), 4)
    cache = TranscriptionCache(ocp)
    uniform, built = cache.get([Mesh.uniform(10, 4)])
    moved, again = cache.get([graded])
    assert built > 0.0 and again == 0.0 and cache.misses == 1 and cache.hits == 1
    fresh = Transcription(ocp, [graded])
    params = np.array([2.0, 1.0])
    a = moved.solve(params, _slide_guess(graded, 2.0, 1.0))
    b = fresh.solve(params, _slide_guess(graded, 2.0, 1.0))
    assert a.success and b.success
    assert a.objective == pytest.approx(b.objective, rel=1e-10)
    assert np.allclose(a.w, b.w, atol=1e-8)
    assert a.solution.phases[0].fractions == pytest.approx(graded.fractions)
    assert a.objective == pytest.approx(_cycloid_time(2.0, 1.0, 9.81), abs=1e-5)
    u = uniform.solve(params, _slide_guess(Mesh.uniform(10, 4), 2.0, 1.0))  # the original mesh is untouched
    assert u.solution.phases[0].fractions == pytest.approx(np.full(10, 0.1))
    with pytest.raises(ValueError, match="shape"):
        uniform.on([Mesh.uniform(9, 4)])


def test_refinement_splits_by_the_error_and_pads_to_the_ladder():
    # the ladder from 10: 10, 15, 23, 35, 53, 80 (each the last times 1.5, rounded up), capped
    assert [ladder_count(n, 10, 80) for n in (10, 11, 16, 24, 36, 60, 200)] == [10, 15, 23, 35, 53, 80, 80]
    assert ladder_count(7, 4, 80) == 9  # 4, 6, 9
    # K = 3, tol 1e-6: 1e-3 -> ceil(1000^(1/4)) = 6, capped at 4 parts; 1e-5 -> ceil(10^(1/4)) = 2 parts;
    # 8 intervals padded to 9 (ladder from 4): the extra part goes where error / parts^4 is largest,
    # 1e-3/4^4 = 3.9e-6 (interval 0) against 1e-5/2^4 = 6.3e-7
    mesh = refined_mesh(Mesh.uniform(4, 3), np.array([1e-3, 1e-8, 1e-8, 1e-5]), 1e-6, 80, base=4)
    assert mesh.fractions == pytest.approx([0.05] * 5 + [0.25, 0.25] + [0.125] * 2)
    unpadded = refined_mesh(Mesh.uniform(4, 3), np.array([1e-3, 1e-8, 1e-8, 1e-5]), 1e-6, 80)
    assert unpadded.intervals == 8
    assert refined_mesh(Mesh.uniform(4, 3), np.full(4, 1e-7), 1e-6, 80, base=4).intervals == 4  # nothing to do
    # a marked interval (a corner of the control) is halved on top, unpadded
    marked = refined_mesh(Mesh.uniform(4, 3), np.full(4, 1e-7), 1e-6, 80, base=4, split=np.array([0, 1, 0, 0]))
    assert marked.fractions == pytest.approx([0.25, 0.125, 0.125, 0.25, 0.25])


def _casadi_derivatives(tr):
    """CasADi's own Jacobian and Hessian of the Lagrangian of a transcription's NLP (expanded to SX)."""
    nlp = tr._nlp
    expanded = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]).expand()
    w, p = ca.SX.sym("w", nlp["x"].numel()), ca.SX.sym("p", nlp["p"].numel())
    f, g = expanded(w, p)
    lam_f, lam_g = ca.SX.sym("lf"), ca.SX.sym("lg", g.numel())
    return (ca.Function("g", [w, p], [g, ca.jacobian(g, w)]), ca.Function("grad", [w, p], [f, ca.gradient(f, w)]),
            ca.Function("h", [w, p, lam_f, lam_g], [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])]))


def test_kernel_derivatives_equal_casadis_own_on_the_egress_nlp():
    """The Jacobian and the Hessian of the Lagrangian assembled from the interval kernels (what IPOPT
    gets, :mod:`hepsopt.ocp.derivatives`) equal CasADi's derivatives of the whole expanded NLP, to
    rounding: three linked phases with path rows at and between the collocation points, boundary
    conditions and the control regularisation, at a perturbed point with random multipliers."""
    from hepsopt.egress import EgressSolver, parameter_vector
    from hepsopt.problems import load_problem

    problem = load_problem("min_time_egress")
    solver = EgressSolver(problem)
    vehicle = problem.vehicle()
    res = solver.solve(vehicle, refine=False, verify=False)
    tr = res.extras["transcription"]
    assert [b[0] for b in tr.constraint_blocks].count("transition.path_between") == 1
    p = tr.nlp_parameters(parameter_vector(vehicle, problem))
    rng = np.random.default_rng(3)
    w = res.nlp.w * (1.0 + 0.05 * rng.standard_normal(res.nlp.w.size))
    lam_g = rng.standard_normal(tr.n_constraints)
    jac_ref, grad_ref, hess_ref = _casadi_derivatives(tr)
    d = tr._derivatives
    g, jac = d["jac_g"](w, p)
    g0, jac0 = jac_ref(w, p)
    assert float(ca.mmax(ca.fabs(g - g0))) < 1e-12 * max(1.0, float(ca.mmax(ca.fabs(g0))))
    assert float(ca.mmax(ca.fabs(jac - jac0))) < 1e-12 * float(ca.mmax(ca.fabs(jac0)))
    f, grad = d["grad_f"](w, p)
    f0, grad0 = grad_ref(w, p)
    assert float(f) == pytest.approx(float(f0), rel=1e-14)
    assert np.allclose(np.asarray(grad).ravel(), np.asarray(grad0).ravel(), rtol=1e-13, atol=1e-14)
    hess, hess0 = d["hess_lag"](w, p, 0.7, lam_g), hess_ref(w, p, 0.7, lam_g)
    assert hess.sparsity().is_triu()
    assert float(ca.mmax(ca.fabs(hess - hess0))) < 1e-12 * float(ca.mmax(ca.fabs(hess0)))


def test_kernel_derivatives_serve_phases_without_path_rows():
    """The double integrator (two phases sharing a boundary state, degrees 3 and 2) and the
    brachistochrone (degree 4, nonlinear in the state and the control), neither with path rows: the
    assembled derivatives equal CasADi's own."""
    cases = [(Transcription(_double_integrator(), [Mesh.uniform(3, 3), Mesh.uniform(4, 2)]), [1.5]),
             (Transcription(_brachistochrone()[0], [Mesh.uniform(5, 4)]), [2.0, 1.0])]
    rng = np.random.default_rng(5)
    for tr, params in cases:
        p = tr.nlp_parameters(np.array(params))
        w, lam_g = rng.standard_normal(tr.n_variables), rng.standard_normal(tr.n_constraints)
        jac_ref, _, hess_ref = _casadi_derivatives(tr)
        hess0 = hess_ref(w, p, 1.0, lam_g)
        assert float(ca.mmax(ca.fabs(tr._derivatives["jac_g"](w, p)[1] - jac_ref(w, p)[1]))) < 1e-12
        assert float(ca.mmax(ca.fabs(tr._derivatives["hess_lag"](w, p, 1.0, lam_g) - hess0))) < 1e-12 * max(
            1.0, float(ca.mmax(ca.fabs(hess0))))


def test_compiled_kernels_give_the_sx_answer_bit_for_bit(tmp_path, monkeypatch):
    """The interval derivatives and the simulator's right-hand sides compiled into the kernel cache
    (:mod:`hepsopt.ocp.compiled`) and loaded by a new solver give the same envelope run and the same
    optimum as CasADi's SX machine, to the last bit, on the same iterations."""
    import shutil

    from hepsopt.egress import EgressSolver
    from hepsopt.ocp import compiled
    from hepsopt.problems import load_problem

    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    problem = load_problem("paper_transition")
    monkeypatch.setenv("HEPSOPT_KERNEL_CACHE", "off")
    reference = EgressSolver(problem).solve(problem.vehicle(), verify=False)
    monkeypatch.setenv("HEPSOPT_KERNEL_CACHE", "on")
    monkeypatch.setenv("HEPSOPT_CACHE_DIR", str(tmp_path))
    first = EgressSolver(problem).solve(problem.vehicle(), verify=False)  # builds SX, queues the compiler
    compiled.compile_pending()
    libraries = sorted(p.name for p in (tmp_path / "kernels").glob("*.so"))
    # the two phases' Jacobian and Hessian, and the simulator's steps under the envelope law
    assert sum(n.startswith("interval_") for n in libraries) == 4
    assert sum(n.startswith("interval_transition_") for n in libraries) == 2
    assert any("_closed_dp5_" in n for n in libraries)  # the simulator's Dormand-Prince step
    solver = EgressSolver(problem)
    again = solver.solve(problem.vehicle(), verify=False)
    local = next(v for k, v in again.extras["transcription"].ocp.derivative_cache.items() if k[0] != "kernel")
    assert local.hessian.class_name() == "External"
    for res in (first, again):
        assert res.objective == reference.objective and res.iterations == reference.iterations
        assert np.array_equal(res.nlp.w, reference.nlp.w)
        assert res.envelope_time_s == reference.envelope_time_s


def test_a_failed_refinement_pass_is_solved_again_unscaled(monkeypatch):
    """A refinement pass whose IPOPT solve fails (here: the default start of the second pass made to fail)
    is solved once more from the same start without IPOPT's NLP scaling; it converges, to the optimum
    of the unperturbed refinement or a neighbouring local one (measured 3.3e-6 apart: another path
    through the same refinement), and its pass counts both attempts' iterations."""
    import dataclasses

    from hepsopt.egress import EgressSolver
    from hepsopt.problems import load_problem

    problem = load_problem("paper_transition")
    reference = EgressSolver(problem).solve(problem.vehicle(), verify=False)
    real = Transcription.solve
    calls: list[str | None] = []

    def failing_once(self, params, guess, warm_from=None, primal=False, mode=None):
        res = real(self, params, guess, warm_from, primal, mode)
        calls.append(mode)
        if len(calls) == 2:  # the first refined mesh's default solve
            return dataclasses.replace(res, success=False, status="Restoration_Failed")
        return res

    monkeypatch.setattr(Transcription, "solve", failing_once)
    res = EgressSolver(problem).solve(problem.vehicle(), verify=False)
    assert calls[:3] == [None, None, "unscaled"]
    assert res.status == "optimal" and res.passes[1].status == "Solve_Succeeded"
    assert res.passes[1].iterations > reference.passes[1].iterations  # the failed attempt's are counted
    # the record names both attempts of the pass, and the retry with its cause
    assert [a["reason"] for a in res.passes[1].attempts] == ["first", "retry unscaled: Restoration_Failed"]
    assert [a["mode"] for a in res.passes[1].attempts] == ["cold", "unscaled"]
    assert [(r["pass"], r["mode"]) for r in res.solver["retries"]] == [(1, "unscaled")]
    assert res.solver["used"] == ["mumps"] and res.solver["configured"] == "mumps"
    assert res.objective == pytest.approx(reference.objective, rel=1e-5)
    assert res.collocation_error <= 1e-6
