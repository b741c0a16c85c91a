"""Legendre-Gauss-Radau (LGR) collocation on one mesh interval, normalised to tau in [0, 1].

The interval has the node tau_0 = 0 (its start) and the K flipped-Radau roots tau_1..tau_K, the last
of which is tau_K = 1, so the state at the interval end is a collocation point and continuity between
intervals is shared variables. The state is the degree-K Lagrange polynomial through the K+1 nodes; the
control is the degree-(K-1) polynomial through the K collocation points (extrapolated on [0, tau_1)).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class RadauScheme:
    """LGR nodes and matrices for degree ``degree`` (K).

    ``tau``: K+1 nodes (0 first); ``derivative[r, j]``: d l_r / d tau at node j, so that
    ``x'(tau_j) = sum_r x_r derivative[r, j]``; ``quadrature[j]``: weights of the K collocation points
    (integral over [0, 1]).
    """

    degree: int
    tau: np.ndarray
    derivative: np.ndarray
    quadrature: np.ndarray


def lagrange_basis(nodes: np.ndarray, r: int) -> np.poly1d:
    """The Lagrange polynomial of node ``r`` of ``nodes`` (1 there, 0 at the other nodes)."""
    p = np.poly1d([1.0])
    for m, tm in enumerate(nodes):
        if m != r:
            p *= np.poly1d([1.0, -tm]) / (nodes[r] - tm)
    return p


@functools.lru_cache(maxsize=16)
def radau_scheme(degree: int) -> RadauScheme:
    """The LGR scheme of ``degree`` K >= 1 (exact quadrature to degree 2K - 2)."""
    if degree < 1 or degree > 12:
        raise ValueError(f"collocation degree {degree}: allowed 1 to 12")
    tau = np.array([0.0, *ca.collocation_points(degree, "radau")])
    k = degree
    deriv = np.zeros((k + 1, k + 1))
    quad = np.zeros(k)
    for r in range(k + 1):
        basis = lagrange_basis(tau, r)
        d = basis.deriv()
        deriv[r] = d(tau)
    for j in range(1, k + 1):
        integral = lagrange_basis(tau[1:], j - 1).integ()
        quad[j - 1] = integral(1.0) - integral(0.0)
    return RadauScheme(degree, tau, deriv, quad)


def interpolation_matrix(nodes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Matrix M with ``values_at_points = M @ values_at_nodes`` (Lagrange interpolation)."""
    nodes = np.asarray(nodes, dtype=float)
    points = np.atleast_1d(np.asarray(points, dtype=float))
    out = np.ones((points.size, nodes.size))
    for r in range(nodes.size):
        for m in range(nodes.size):
            if m != r:
                out[:, r] *= (points - nodes[m]) / (nodes[r] - nodes[m])
    return out
