"""Smooth max/min/abs and a select that work on floats and CasADi symbols.

With ``eps = 0`` the functions are exact (``sqrt(x**2) = |x|``); with ``eps > 0`` they are
C-infinity and over-estimate the max (under-estimate the min) by at most ``eps/2``.
"""

from __future__ import annotations

from typing import Any

import casadi as ca


def smax(a: Any, b: Any, eps: float = 0.0) -> Any:
    """Smooth maximum of ``a`` and ``b``: ``(a + b + sqrt((a-b)^2 + eps^2)) / 2``."""
    return 0.5 * (a + b + ca.sqrt((a - b) ** 2 + eps**2))


def smin(a: Any, b: Any, eps: float = 0.0) -> Any:
    """Smooth minimum of ``a`` and ``b``: ``(a + b - sqrt((a-b)^2 + eps^2)) / 2``."""
    return 0.5 * (a + b - ca.sqrt((a - b) ** 2 + eps**2))


def sabs(x: Any, eps: float = 0.0) -> Any:
    """Smooth absolute value ``sqrt(x^2 + eps^2)``."""
    return ca.sqrt(x**2 + eps**2)


def is_symbolic(*xs: Any) -> bool:
    """True when any argument is a CasADi symbolic expression."""
    return any(isinstance(x, ca.SX | ca.MX) for x in xs)


def select(condition: Any, if_true: Any, if_false: Any) -> Any:
    """``if_true`` where ``condition`` else ``if_false``; a float for float inputs."""
    if is_symbolic(condition, if_true, if_false):
        return ca.if_else(condition, if_true, if_false)
    return if_true if condition else if_false
