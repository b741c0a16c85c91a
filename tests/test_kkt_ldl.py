"""hepsopt's KKT solver (``hepsopt/ocp/kkt_ldl.c``) through the MA27 calling sequence IPOPT uses: the
solution against numpy's dense solve, the inertia against the eigenvalues, the singular case, and a
solve through IPOPT against MUMPS."""

import ctypes

import numpy as np
import pytest

from hepsopt.errors import InputError
from hepsopt.ocp import linear_solver

pytestmark = pytest.mark.skipif(linear_solver.library() is None, reason="the KKT solver was not built")

INT = ctypes.c_int


def _ptr(a: np.ndarray) -> ctypes.c_void_p:
    return a.ctypes.data_as(ctypes.c_void_p)


def _factor_and_solve(matrix: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """IPOPT's calls: ma27id, ma27ad on the lower triangle's pattern (1-based), ma27bd on its values,
    ma27cd on the right-hand side. Returns (the solution, INFO)."""
    lib = ctypes.CDLL(str(linear_solver.library()))
    n = matrix.shape[0]
    rows, cols = np.nonzero(np.tril(matrix) != 0.0)
    # IPOPT passes the whole diagonal, zeros too
    diagonal = np.setdiff1d(np.arange(n), rows[rows == cols])
    rows, cols = np.concatenate([rows, diagonal]), np.concatenate([cols, diagonal])
    irn, icn = (rows + 1).astype(np.int32), (cols + 1).astype(np.int32)
    values = matrix[rows, cols].astype(float)
    nz = values.size
    icntl, cntl, info = np.zeros(30, np.int32), np.zeros(5), np.zeros(20, np.int32)
    ikeep, iw1, nsteps, ops = np.zeros(3 * n, np.int32), np.zeros(2 * n, np.int32), INT(0), ctypes.c_double(0.0)
    iw0 = np.zeros(1, np.int32)
    lib.ma27id_(_ptr(icntl), _ptr(cntl))
    lib.ma27ad_(ctypes.byref(INT(n)), ctypes.byref(INT(nz)), _ptr(irn), _ptr(icn), _ptr(iw0), ctypes.byref(INT(1)),
                _ptr(ikeep), _ptr(iw1), ctypes.byref(nsteps), ctypes.byref(INT(0)), _ptr(icntl), _ptr(cntl),
                _ptr(info), ctypes.byref(ops))
    assert info[0] == 0
    la, liw = int(5 * info[4]), int(5 * info[5])
    a, iw, maxfrt = np.zeros(la), np.zeros(liw, np.int32), INT(0)
    a[:nz] = values
    lib.ma27bd_(ctypes.byref(INT(n)), ctypes.byref(INT(nz)), _ptr(irn), _ptr(icn), _ptr(a), ctypes.byref(INT(la)),
                _ptr(iw), ctypes.byref(INT(liw)), _ptr(ikeep), ctypes.byref(nsteps), ctypes.byref(maxfrt), _ptr(iw1),
                _ptr(icntl), _ptr(cntl), _ptr(info))
    x = np.array(rhs, float)
    if info[0] == 0:
        w = np.zeros(max(maxfrt.value, 1))
        lib.ma27cd_(ctypes.byref(INT(n)), _ptr(a), ctypes.byref(INT(la)), _ptr(iw), ctypes.byref(INT(liw)), _ptr(w),
                    ctypes.byref(maxfrt), _ptr(x), _ptr(iw1), ctypes.byref(nsteps), _ptr(icntl), _ptr(cntl))
    return x, info


def test_a_sparse_indefinite_matrix_is_solved_and_its_inertia_counted():
    rng = np.random.default_rng(3)
    n = 120
    mask = rng.random((n, n)) < 0.04
    matrix = np.where(mask | mask.T, rng.normal(size=(n, n)), 0.0)
    matrix = np.triu(matrix, 1) + np.triu(matrix, 1).T + np.diag(rng.uniform(-4.0, 4.0, n))
    rhs = rng.normal(size=n)
    x, info = _factor_and_solve(matrix, rhs)
    assert info[0] == 0
    assert np.allclose(x, np.linalg.solve(matrix, rhs), rtol=1e-9, atol=1e-9)
    assert info[14] == int(np.sum(np.linalg.eigvalsh(matrix) < 0.0))


def test_a_kkt_matrix_with_zero_dual_diagonals_and_a_fixed_variable():
    """[[H, J^T], [J, 0]] with the primal nodes first, as IPOPT lists them: H positive definite, J of full
    row rank, so m eigenvalues are negative. Its first row fixes x0 (x0 = b0) and the second couples x0
    to x1: eliminating x0 and then the first row leaves the second row's Schur complement exactly zero,
    unless the order keeps a free primal partner for it."""
    rng = np.random.default_rng(5)
    nx, m = 30, 12
    h = rng.normal(size=(nx, nx))
    h = h @ h.T / nx + np.eye(nx)
    j = np.where(rng.random((m, nx)) < 0.2, rng.normal(size=(m, nx)), 0.0)
    j[0] = 0.0
    j[0, 0] = 1.0
    j[1] = 0.0
    j[1, 0], j[1, 1] = 2.0, -1.0
    for r in range(2, m):
        j[r, r] = 1.0 + j[r, r]
    matrix = np.block([[h, j.T], [j, np.zeros((m, m))]])
    rhs = rng.normal(size=nx + m)
    x, info = _factor_and_solve(matrix, rhs)
    assert info[0] == 0
    assert np.allclose(x, np.linalg.solve(matrix, rhs), rtol=1e-8, atol=1e-8)
    assert info[14] == m == int(np.sum(np.linalg.eigvalsh(matrix) < 0.0))


def test_a_singular_matrix_is_reported_singular():
    """Two equal equality rows: INFO(1) = 3 (IPOPT then regularises its constraint block)."""
    h = np.eye(3)
    j = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    matrix = np.block([[h, j.T], [j, np.zeros((2, 2))]])
    _, info = _factor_and_solve(matrix, np.ones(5))
    assert info[0] == 3 and 0 < info[1] < 5


@pytest.mark.slow
def test_ipopt_with_it_finds_the_optimum_mumps_finds(monkeypatch):
    """paper_transition through IPOPT with hepsopt's solver and with MUMPS: each verified, each at or above the
    pointwise optimum (the second method of tests/test_pointwise_optimum.py) and within 1.5e-3 of it. On this
    non-convex NLP (the slip of the wheel clutch jumps inside the slipway) the two pivotings may take IPOPT to
    neighbouring local optima: measured 2.98133 s (LDL^T) and 2.98393 s (MUMPS), the pointwise optimum 2.9807 s."""
    from test_pointwise_optimum import pointwise_min_time

    from hepsopt.egress import EgressSolver
    from hepsopt.problems import load_problem

    problem = load_problem("paper_transition")
    reference = pointwise_min_time(problem)
    results = {}
    for name in ("ldl", "mumps"):
        monkeypatch.setenv(linear_solver.ENV, name)
        assert linear_solver.choice() == name
        results[name] = EgressSolver(problem).solve(problem.vehicle())
    for res in results.values():
        assert res.verification["max_rel_error"] < 1e-5 and res.collocation_error < 1e-6
        assert reference * (1 - 2e-6) <= res.final_time_s <= reference * (1 + 1.5e-3)


def test_an_unknown_solver_choice_names_the_variable(monkeypatch):
    monkeypatch.setenv(linear_solver.ENV, "ma57")
    with pytest.raises(InputError, match=r"HEPSOPT_LINEAR_SOLVER='ma57': allowed mumps \(the default\) or ldl"):
        linear_solver.choice()


def test_mumps_is_the_default_and_ldl_is_opt_in(monkeypatch):
    """MUMPS unless ``ldl`` is asked for; ``ldl`` asked for but not built falls back to MUMPS and says why,
    on every run (:func:`linear_solver.notice`)."""
    monkeypatch.delenv(linear_solver.ENV, raising=False)
    assert linear_solver.choice() == "mumps" and linear_solver.ipopt_options() == {}
    assert linear_solver.reason() == "MUMPS (the default)" and linear_solver.notice() is None
    monkeypatch.setenv(linear_solver.ENV, "ldl")
    assert linear_solver.choice() == "ldl" and linear_solver.name_for(linear_solver.ipopt_options()) == "ldl"
    monkeypatch.setattr(linear_solver, "library", lambda: None)
    assert linear_solver.choice() == "mumps"
    for _ in range(2):
        assert linear_solver.notice() == ("note: MUMPS: HEPSOPT_LINEAR_SOLVER=ldl, but hepsopt's KKT solver was "
                                          "not built at install (no C compiler)")


@pytest.mark.slow
def test_a_solve_that_fails_on_it_is_solved_again_on_mumps(monkeypatch):
    """Every IPOPT start that fails on hepsopt's solver (here: its library made unloadable, so IPOPT stops
    at once) is solved again from the same start on MUMPS: the answer is MUMPS's own (to 1e-15 measured;
    the later passes' iterations are not: 149 and 114 against 37 and 25 in a MUMPS-only run, IPOPT's path
    differing after the failed attempt)."""
    from hepsopt.egress import EgressSolver
    from hepsopt.problems import load_problem

    problem = load_problem("paper_transition")
    monkeypatch.setenv(linear_solver.ENV, "mumps")
    reference = EgressSolver(problem).solve(problem.vehicle(), verify=False)
    monkeypatch.setenv(linear_solver.ENV, "ldl")
    monkeypatch.setattr(linear_solver, "ipopt_options",
                        lambda: {"linear_solver": "ma27", "hsllib": "/nonexistent/libkkt_ldl.so"})
    res = EgressSolver(problem).solve(problem.vehicle(), verify=False)
    assert res.status == "optimal" and all(ps.status == "Solve_Succeeded" for ps in res.passes)
    # every pass: the failed attempt on hepsopt's solver, then MUMPS's, recorded with the cause
    for ps in res.passes:
        assert [a["linear_solver"] for a in ps.attempts] == ["ldl", "mumps"]
        assert ps.attempts[1]["reason"].startswith("retry on MUMPS: ") and ps.attempts[1]["status"] == ps.status
    assert res.solver["used"] == ["ldl", "mumps"] and len(res.solver["retries"]) == len(res.passes)
    assert reference.solver["retries"] == [] and reference.solver["used"] == ["mumps"]
    assert res.objective == pytest.approx(reference.objective, rel=1e-10)
    assert [ps.intervals for ps in res.passes] == [ps.intervals for ps in reference.passes]
