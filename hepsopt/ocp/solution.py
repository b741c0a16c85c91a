"""Solved trajectories on an LGR mesh, with the collocation polynomials for interpolation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .collocation import interpolation_matrix, radau_scheme


@dataclass
class PhaseSolution:
    """One phase: states at the state nodes ``x`` (nx, N K + 1) and controls at the collocation nodes
    ``u`` (nu, N K); ``t_start`` and ``duration`` in seconds; interval ``fractions`` and ``degree``."""

    name: str
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    fractions: np.ndarray
    degree: int
    t_start: float
    duration: float
    x: np.ndarray
    u: np.ndarray

    @property
    def breaks(self) -> np.ndarray:
        """Local times (s) of the mesh-interval boundaries."""
        b = np.concatenate([[0.0], np.cumsum(self.fractions)])
        b[-1] = 1.0
        return b * self.duration

    @property
    def t_nodes(self) -> np.ndarray:
        """Local times (s) of the state nodes."""
        tau = radau_scheme(self.degree).tau
        b = self.breaks
        return np.concatenate([[0.0], *[b[i] + (b[i + 1] - b[i]) * tau[1:] for i in range(self.fractions.size)]])

    def _interval(self, t_local: np.ndarray, side: str = "right") -> np.ndarray:
        b = self.breaks
        return np.clip(np.searchsorted(b, t_local, side=side) - 1, 0, self.fractions.size - 1)

    def states_at(self, t_local: np.ndarray) -> np.ndarray:
        """States (nx, len(t)) from the degree-K state polynomial of the interval holding each time."""
        t_local = np.clip(np.atleast_1d(np.asarray(t_local, float)), 0.0, self.duration)
        k = self.degree
        tau = radau_scheme(k).tau
        b = self.breaks
        idx = self._interval(t_local)
        out = np.zeros((self.x.shape[0], t_local.size))
        for i in np.unique(idx):
            sel = idx == i
            h = b[i + 1] - b[i]
            local = (t_local[sel] - b[i]) / h if h > 0 else np.zeros(sel.sum())
            m = interpolation_matrix(tau, local)
            out[:, sel] = self.x[:, i * k:i * k + k + 1] @ m.T
        return out

    def controls_at(self, t_local: np.ndarray) -> np.ndarray:
        """Controls (nu, len(t)) from the degree-(K-1) polynomial through the interval's collocation points."""
        t_local = np.clip(np.atleast_1d(np.asarray(t_local, float)), 0.0, self.duration)
        k = self.degree
        tau = radau_scheme(k).tau
        b = self.breaks
        idx = self._interval(t_local, side="left")  # an interval's end is its last collocation point
        out = np.zeros((self.u.shape[0], t_local.size))
        for i in np.unique(idx):
            sel = idx == i
            h = b[i + 1] - b[i]
            local = (t_local[sel] - b[i]) / h if h > 0 else np.ones(sel.sum())
            if k == 1:
                out[:, sel] = self.u[:, [i]]
                continue
            m = interpolation_matrix(tau[1:], local)
            out[:, sel] = self.u[:, i * k:i * k + k] @ m.T
        return out

    def on_intervals(self, points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every interval's own state and control polynomials at ``points`` equally spaced times from its
        start to its end, both included (the control polynomial extrapolated to the start, where the
        applied control is that interval's): local times (s) of shape (N, points), states (nx, N, points)
        and controls (nu, N, points)."""
        if points < 2:
            raise ValueError(f"points {points}: allowed >= 2")
        k = self.degree
        tau = radau_scheme(k).tau
        frac = np.linspace(0.0, 1.0, points)
        n = self.fractions.size
        b = self.breaks
        t = b[:-1, None] + np.diff(b)[:, None] * frac[None, :]
        x_idx = np.arange(n)[:, None] * k + np.arange(k + 1)[None, :]
        x = np.einsum("anj,mj->anm", self.x[:, x_idx], interpolation_matrix(tau, frac))
        u_idx = np.arange(n)[:, None] * k + np.arange(k)[None, :]
        u = np.einsum("anj,mj->anm", self.u[:, u_idx], interpolation_matrix(tau[1:], frac))
        return t, x, u

    def state(self, name: str) -> np.ndarray:
        """One state at the nodes."""
        return self.x[self.state_names.index(name)]

    def control(self, name: str) -> np.ndarray:
        """One control at the collocation nodes."""
        return self.u[self.control_names.index(name)]


@dataclass
class Solution:
    """The phases of a solved problem, in order."""

    phases: list[PhaseSolution]

    @property
    def final_time(self) -> float:
        """End time of the last phase (s)."""
        last = self.phases[-1]
        return last.t_start + last.duration

    def phase(self, name: str) -> PhaseSolution:
        """The phase called ``name``."""
        for ph in self.phases:
            if ph.name == name:
                return ph
        raise KeyError(name)
