"""Replay a solution's controls through its phase dynamics with an adaptive integrator (CVODES).

The verification of a collocation solution: the control polynomials of every mesh interval drive an
independent, adaptive BDF integration (SUNDIALS CVODES through CasADi, rtol 1e-10) of the phase's
``xdot = f(x, u, p)`` from the replayed state at the interval's start, so the replayed trajectory
carries its own error forward and owes nothing to the collocation equations. One integrator is built
per phase and degree and called once per interval, with no Python in the right-hand side.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .collocation import radau_scheme
from .multiphase import Phase
from .solution import PhaseSolution


class IntervalIntegrator:
    """CVODES over one mesh interval of ``phase`` (degree ``degree``): states at its Radau nodes from the
    interval's start state, its K collocation controls, its length h (s) and the parameters."""

    def __init__(self, phase: Phase, degree: int, n_params: int, rtol: float = 1e-10, atol: float = 1e-11):
        scheme = radau_scheme(degree)
        tau = ca.SX.sym("tau")
        x = ca.SX.sym("x", phase.nx)
        u_nodes = ca.SX.sym("U", phase.nu, degree)
        h = ca.SX.sym("h")
        p = ca.SX.sym("p", n_params)
        nodes = scheme.tau[1:]
        basis = []
        for r in range(degree):  # the degree-(K-1) Lagrange basis through the collocation points
            term = ca.SX(1.0)
            for m in range(degree):
                if m != r:
                    term = term * (tau - nodes[m]) / (nodes[r] - nodes[m])
            basis.append(term)
        u = ca.mtimes(u_nodes, ca.vertcat(*basis)) if degree > 1 else u_nodes[:, 0]
        q = ca.vertcat(ca.vec(u_nodes), h, p)
        ode = h * phase.dynamics(x, u, p)
        self.degree = degree
        self._f = ca.integrator(f"replay_{phase.name}", "cvodes", {"x": x, "p": q, "t": tau, "ode": ode}, 0.0,
                                list(nodes), {"abstol": atol, "reltol": rtol, "max_num_steps": 100000})

    def __call__(self, x0: np.ndarray, u_nodes: np.ndarray, h: float, params: np.ndarray) -> np.ndarray:
        """States (nx, K) at the interval's K Radau nodes."""
        q = np.concatenate([np.asarray(u_nodes, float).ravel(order="F"), [h], np.asarray(params, float)])
        return np.asarray(self._f(x0=x0, p=q)["xf"])


def replay_phase(integrate: IntervalIntegrator, ph: PhaseSolution, params: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """Replayed states (nx, N K + 1) at the phase's state nodes, from ``x0`` at its start."""
    k = ph.degree
    out = np.zeros_like(ph.x)
    out[:, 0] = x0
    h = np.diff(ph.breaks)
    x = np.asarray(x0, float)
    for i in range(h.size):
        if h[i] <= 0.0:
            out[:, 1 + i * k:1 + (i + 1) * k] = x[:, None]
            continue
        xs = integrate(x, ph.u[:, i * k:(i + 1) * k], float(h[i]), params)
        out[:, 1 + i * k:1 + (i + 1) * k] = xs
        x = xs[:, -1]
    return out


def hermite_crossing(t: np.ndarray, s: np.ndarray, v: np.ndarray, level: float) -> float:
    """First time at which ``s`` (with derivative ``v``) reaches ``level``, on the cubic Hermite
    interpolant of the samples; beyond the last sample, extrapolated at the last speed. NaN if the
    level is never reached and the last speed is not positive."""
    above = np.nonzero(s >= level)[0]
    if above.size == 0:
        return float(t[-1] + (level - s[-1]) / v[-1]) if v[-1] > 0 else float("nan")
    j = int(above[0])
    if j == 0:
        return float(t[0])
    t0, t1 = t[j - 1], t[j]
    dt = t1 - t0
    lo, hi = 0.0, 1.0
    for _ in range(60):  # bisection on the monotone-enough cubic between two samples
        mid = 0.5 * (lo + hi)
        h00, h10 = 2 * mid**3 - 3 * mid**2 + 1, mid**3 - 2 * mid**2 + mid
        h01, h11 = -2 * mid**3 + 3 * mid**2, mid**3 - mid**2
        val = h00 * s[j - 1] + h10 * dt * v[j - 1] + h01 * s[j] + h11 * dt * v[j]
        lo, hi = (mid, hi) if val < level else (lo, mid)
    return float(t0 + 0.5 * (lo + hi) * dt)
