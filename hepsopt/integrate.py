"""An adaptive Dormand-Prince 5(4) integrator whose steps are CasADi Functions, with events.

The simulator's right-hand sides are CasADi Functions; scipy's ``solve_ivp`` calls them through
Python at every stage (and its import alone costs 0.4 s). Here one whole Runge-Kutta step (its seven
stages, the embedded error estimate and the event functions at the step's end) is one SX Function,
one call per step; Python keeps only the step-size control and the event location.

The method is Dormand and Prince's 5(4) pair (J. Comp. Appl. Math. 6, 1980) with local
extrapolation (the fifth-order solution is propagated), first-same-as-last, step-size control on
the maximum norm of the embedded error relative to ``atol + rtol |x|`` (Hairer, Norsett and Wanner,
Solving ODEs I, II.4, there with the RMS norm), and the initial step of their algorithm. An event
is a sign change of one of the event functions over an accepted step (in its direction); its time is
found by the Illinois false-position method on the step function itself, re-stepping from the step's
start (so an event is located to the integration's own accuracy, not to an interpolant's), to
1e-12 s. A terminal event ends the integration there. States between steps come from the method's
continuous extension of order four (Dormand and Prince's dense output, as in Hairer's DOPRI5).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

#: the Dormand-Prince 5(4) tableau: nodes, stage coefficients, the fifth-order weights and the
#: difference fifth minus fourth order (the error estimate)
C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
A = ((),
     (1 / 5,),
     (3 / 40, 9 / 40),
     (44 / 45, -56 / 15, 32 / 9),
     (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
     (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
     (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84))
B = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0)
E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)
#: the continuous extension of order four (Hairer, Norsett and Wanner's DOPRI5): the weights of the
#: quartic term of the dense output
D = (-12715105075 / 11282082432, 0.0, 87487479700 / 32700410799, -10690763975 / 1880347072,
     701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423)
#: step-size control: safety factor, least and largest change of the step, the error's exponent
SAFETY, MIN_FACTOR, MAX_FACTOR, EXPONENT = 0.9, 0.2, 10.0, -1.0 / 5.0


@functools.lru_cache(maxsize=64)
def step_function(rhs: ca.Function, events: ca.Function | None = None) -> ca.Function:
    """One Dormand-Prince step of ``rhs(x, a) -> xdot`` as an SX Function
    ``step(x, k1, h, a) -> (x_new, k_new, error, g_new, dense)``: ``k1`` is the derivative at ``x`` (the
    last step's ``k_new``), ``error`` the embedded estimate (fifth minus fourth order), ``g_new`` the event
    functions ``events(x, a)`` at ``x_new`` (empty without events), ``dense`` the quartic coefficient of
    the continuous extension (:meth:`Integration.at`). ``a`` is every other argument stacked."""
    nx, na = rhs.size1_in(0), rhs.size1_in(1)
    x, k1, a = ca.SX.sym("x", nx), ca.SX.sym("k1", nx), ca.SX.sym("a", na)
    h = ca.SX.sym("h")
    ks = [k1]
    for i in range(1, 7):
        xi = x + h * sum((A[i][j] * ks[j] for j in range(i) if A[i][j] != 0.0), ca.SX.zeros(nx))
        ks.append(rhs(xi, a))
    x_new = x + h * sum((B[j] * ks[j] for j in range(7) if B[j] != 0.0), ca.SX.zeros(nx))
    error = h * sum((E[j] * ks[j] for j in range(7) if E[j] != 0.0), ca.SX.zeros(nx))
    g_new = events(x_new, a) if events is not None else ca.SX.zeros(0)
    dense = h * sum((D[j] * ks[j] for j in range(7) if D[j] != 0.0), ca.SX.zeros(nx))
    # the last stage is evaluated at x_new: first same as last
    return ca.Function(f"{rhs.name()}_dp5", [x, k1, h, a], [x_new, ks[6], error, g_new, dense])


@dataclass
class Event:
    """An event: the index of its function, the direction of the crossing it waits for (+1 rising, -1
    falling, 0 either) and whether it ends the integration."""

    index: int
    direction: int = 0
    terminal: bool = True


@dataclass
class Integration:
    """An integration: the accepted steps' times, states (nx, n), derivatives and the quartic
    coefficients of their continuous extension (nx, n - 1), why it ended (``time``, or the index of
    the terminal event), and the times of every event that occurred."""

    t: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    dense: np.ndarray
    status: str | int
    event_times: dict[int, list[float]] = field(default_factory=dict)

    def at(self, times: np.ndarray) -> np.ndarray:
        """The states (nx, len(times)) at ``times`` within the integration, on the method's continuous
        extension (order four; the step ends themselves exactly)."""
        times = np.clip(np.asarray(times, float), self.t[0], self.t[-1])
        if self.t.size < 2:
            return np.repeat(self.x[:, :1], times.size, axis=1)
        j = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.t.size - 2)
        dt = self.t[j + 1] - self.t[j]
        th = np.where(dt > 0, (times - self.t[j]) / np.where(dt > 0, dt, 1.0), 0.0)
        x0 = self.x[:, j]
        r2 = self.x[:, j + 1] - x0
        r3 = dt * self.xdot[:, j] - r2
        r4 = r2 - dt * self.xdot[:, j + 1] - r3
        return x0 + th * (r2 + (1 - th) * (r3 + th * (r4 + (1 - th) * self.dense[:, j])))


class IntegrationError(RuntimeError):
    """The integration could not go on (a step below the floating-point resolution, non-finite states)."""


def _norm(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v * v)))


def integrate(step: ca.Function, rhs: ca.Function, x0: np.ndarray, args: np.ndarray, t_end: float,
              rtol: float = 1e-9, atol: float = 1e-10, max_step: float = math.inf,
              events: tuple[Event, ...] = (), max_steps: int = 1_000_000) -> Integration:
    """Integrate ``xdot = rhs(x, args)`` from ``x0`` at t = 0 to ``t_end`` (s) with the Dormand-Prince
    step ``step`` (:func:`step_function` of ``rhs``, with the event functions of ``events``).

    The step size keeps the largest component of the error relative to ``atol + rtol max(|x|, |x_new|)``
    below one (the maximum norm: the RMS one let the error at a kink of the envelope law grow to 1e-8
    relative at rtol 1e-9), and at most ``max_step``. Raises :class:`IntegrationError` when it cannot go on.
    """
    a = ca.DM(np.asarray(args, float))
    x = np.asarray(x0, float).copy()
    k = np.asarray(rhs(x, a)).ravel()
    n_g = step.size1_out(3)
    # the event functions at the start: one zero-length step
    g = np.asarray(step(x, k, 0.0, a)[3]).ravel() if n_g else np.zeros(0)
    ts, xs, ks, ds = [0.0], [x.copy()], [k.copy()], []
    found: dict[int, list[float]] = {}
    h = _initial_step(rhs, x, k, a, t_end, rtol, atol, max_step)
    t = 0.0
    for _ in range(max_steps):
        if t >= t_end:
            return _finish(ts, xs, ks, ds, "time", found)
        h = min(h, max_step, t_end - t)
        if h <= 10.0 * np.spacing(max(abs(t), 1.0)):
            raise IntegrationError(f"the step fell to {h:.3g} s at t = {t:.6g} s")
        out = step(x, k, h, a)
        x_new, err = np.asarray(out[0]).ravel(), np.asarray(out[2]).ravel()
        scale = atol + rtol * np.maximum(np.abs(x), np.abs(x_new))
        error = float(np.max(np.abs(err / scale)))
        if not np.isfinite(error):
            h *= MIN_FACTOR  # a stage left the dynamics' domain: try shorter
            continue
        if error > 1.0:
            h *= max(MIN_FACTOR, SAFETY * error ** EXPONENT)
            continue
        k_new = np.asarray(out[1]).ravel()
        g_new = np.asarray(out[3]).ravel()
        crossed = [ev for ev in events if _crosses(g[ev.index], g_new[ev.index], ev.direction)]
        if crossed:
            hits = sorted(((_locate(step, x, k, h, a, ev.index, g[ev.index], g_new[ev.index]), ev) for ev in crossed),
                          key=lambda hit: hit[0])
            for theta, ev in hits:
                found.setdefault(ev.index, []).append(t + theta * h)
                if ev.terminal:
                    out = step(x, k, theta * h, a)
                    ts.append(t + theta * h)
                    xs.append(np.asarray(out[0]).ravel())
                    ks.append(np.asarray(out[1]).ravel())
                    ds.append(np.asarray(out[4]).ravel())
                    return _finish(ts, xs, ks, ds, ev.index, found)
        t += h
        x, k, g = x_new, k_new, g_new
        ts.append(t)
        xs.append(x.copy())
        ks.append(k.copy())
        ds.append(np.asarray(out[4]).ravel())
        h *= min(MAX_FACTOR, SAFETY * max(error, 1e-10) ** EXPONENT)
    raise IntegrationError(f"more than {max_steps} steps")


def _finish(ts: list[float], xs: list[np.ndarray], ks: list[np.ndarray], ds: list[np.ndarray],
            status: str | int, found: dict[int, list[float]]) -> Integration:
    dense = np.column_stack(ds) if ds else np.zeros((xs[0].size, 0))
    return Integration(np.array(ts), np.column_stack(xs), np.column_stack(ks), dense, status, found)


def _crosses(g0: float, g1: float, direction: int) -> bool:
    if direction > 0:
        return g0 < 0.0 <= g1
    if direction < 0:
        return g0 > 0.0 >= g1
    return (g0 < 0.0 <= g1) or (g0 > 0.0 >= g1)


def _locate(step: ca.Function, x: np.ndarray, k: np.ndarray, h: float, a: ca.DM, index: int,
            g0: float, g1: float) -> float:
    """The fraction of the step at which event ``index`` crosses zero: Illinois false position on the
    event function at the end of a re-step from the step's start, to 1e-12 s."""
    lo, hi, g_lo, g_hi = 0.0, 1.0, g0, g1
    side = 0
    theta = 1.0
    for _ in range(100):
        if (hi - lo) * h <= 1e-12:
            break
        theta = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
        theta = min(max(theta, lo + 1e-3 * (hi - lo)), hi - 1e-3 * (hi - lo))
        g_mid = float(np.asarray(step(x, k, theta * h, a)[3]).ravel()[index])
        if (g_mid < 0.0) == (g_lo < 0.0) and g_mid != 0.0:
            lo, g_lo = theta, g_mid
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = theta, g_mid
            if side == 1:
                g_lo *= 0.5
            side = 1
    return hi  # the first point at which the event has happened


def _initial_step(rhs: ca.Function, x: np.ndarray, k: np.ndarray, a: ca.DM, t_end: float, rtol: float,
                  atol: float, max_step: float) -> float:
    """Hairer, Norsett and Wanner's starting step for a method of order 5."""
    scale = atol + rtol * np.abs(x)
    d0, d1 = _norm(x / scale), _norm(k / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, t_end, max_step)
    k1 = np.asarray(rhs(x + h0 * k, a)).ravel()
    d2 = _norm((k1 - k) / scale) / h0
    h1 = max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15 else (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return float(min(100.0 * h0, h1, t_end, max_step))
