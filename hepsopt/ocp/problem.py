"""What a multiphase optimal control problem is, before any transcription: its :class:`Phase` s (an ODE
``xdot = f(x, u, p)`` with bounds, scales and path constraints, CasADi Functions that know nothing of a vehicle), the
:class:`MultiphaseOCP` that strings them together, a :class:`Mesh` per phase, a :class:`Guess` and the
:class:`NLPResult` of one solve."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .collocation import radau_scheme
from .solution import Solution


@dataclass
class Phase:
    """One phase of an optimal control problem (SI units, any meaning).

    ``dynamics(x, u, p) -> xdot``; ``path(x, u, p) -> g`` (optional) with bounds ``path_lb``,
    ``path_ub`` enforced at every collocation point. ``state_scale``/``control_scale`` are typical
    magnitudes (the NLP variables are the values divided by them); ``duration_bounds`` in seconds.
    """

    name: str
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    dynamics: ca.Function
    state_lb: np.ndarray
    state_ub: np.ndarray
    control_lb: np.ndarray
    control_ub: np.ndarray
    state_scale: np.ndarray
    control_scale: np.ndarray
    path: ca.Function | None = None
    path_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_names: tuple[str, ...] = ()
    duration_bounds: tuple[float, float] = (1e-3, 1e4)
    duration_scale: float = 1.0

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def nu(self) -> int:
        """Number of controls."""
        return len(self.control_names)


@dataclass
class Mesh:
    """Mesh of one phase: interval lengths as fractions of the phase duration, and the LGR degree."""

    fractions: np.ndarray
    degree: int

    @classmethod
    def uniform(cls, intervals: int, degree: int) -> Mesh:
        """``intervals`` equal intervals of degree ``degree``."""
        if intervals < 1:
            raise ValueError(f"mesh intervals {intervals}: allowed >= 1")
        return cls(np.full(intervals, 1.0 / intervals), degree)

    @property
    def intervals(self) -> int:
        """Number of mesh intervals."""
        return int(self.fractions.size)

    @property
    def breaks(self) -> np.ndarray:
        """Interval boundaries on [0, 1] (intervals + 1 values)."""
        b = np.concatenate([[0.0], np.cumsum(self.fractions)])
        b[-1] = 1.0
        return b

    def state_nodes(self) -> np.ndarray:
        """Normalised times of the state nodes: every interval's start and its K Radau points."""
        tau = radau_scheme(self.degree).tau
        b = self.breaks
        nodes = [b[i] + self.fractions[i] * tau[1:] for i in range(self.intervals)]
        return np.concatenate([[0.0], *nodes])

    def collocation_nodes(self) -> np.ndarray:
        """Normalised times of the collocation points (where controls and path constraints live)."""
        return self.state_nodes()[1:]


@dataclass
class MultiphaseOCP:
    """Phases in sequence, a Mayer objective and boundary conditions.

    ``objective(x0, xf, T, p)`` and ``boundary(x0, xf, T, p)``: ``x0``/``xf`` are the initial/final
    states of all phases stacked, ``T`` the durations. ``links``: per consecutive pair, the state
    names made continuous (default: every state the two phases share). ``control_regularization``
    r adds r * (1/T) * integral of sum (u/u_scale)^2 over each phase to the scaled objective, which
    picks one of several equal optima (a control that does nothing where it cannot act).
    """

    phases: list[Phase]
    n_params: int
    objective: ca.Function
    boundary: ca.Function | None = None
    boundary_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    boundary_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    boundary_names: tuple[str, ...] = ()
    objective_scale: float = 1.0
    links: list[tuple[str, ...]] | None = None
    control_regularization: float = 0.0
    #: the interval kernels and their derivatives, kept between the NLPs of other mesh shapes of this OCP
    derivative_cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def link_names(self, k: int) -> tuple[str, ...]:
        """States continuous from phase ``k`` to phase ``k + 1``."""
        if self.links is not None:
            return self.links[k]
        a, b = self.phases[k], self.phases[k + 1]
        return tuple(n for n in a.state_names if n in b.state_names)


@dataclass
class Guess:
    """An initial guess per phase: states at the state nodes, controls at the collocation nodes, T."""

    states: list[np.ndarray]
    controls: list[np.ndarray]
    durations: np.ndarray


@dataclass
class NLPResult:
    """What IPOPT returned for one solve."""

    status: str
    success: bool
    iterations: int
    objective: float
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    solve_s: float
    solution: Solution
    #: every IPOPT attempt this result took, in order (:func:`attempt_record`): the linear solver, the
    #: start mode, the status, the iterations and why it ran
    attempts: list[dict[str, Any]] = field(default_factory=list)


#: IPOPT defaults: a tight tolerance, and "acceptable" once the objective has stopped moving with the
#: constraints met (degenerate multipliers where two limits bind together stall the dual residual)
