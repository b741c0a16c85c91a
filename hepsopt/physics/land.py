"""Land-phase forces, eqs (1)-(7), plus the tyre traction limit the paper leaves out.

Floats or CasADi symbols; SI units (N, m/s, rad). ``grade_rad`` is the road or slipway angle.
"""

from __future__ import annotations

from typing import Any

import casadi as ca


def rolling_resistance(normal_weight_N: Any, rolling_coefficient: Any, grade_rad: Any) -> Any:  # noqa: N803
    """F_f = f * W * cos(alpha), W the weight pressing the wheels (m g, or m g - B afloat)."""
    return rolling_coefficient * normal_weight_N * ca.cos(grade_rad)


def aerodynamic_drag(speed: Any, air_density: Any, drag_area_m2: Any) -> Any:
    """F_w = 1/2 rho C_d A v^2 (v >= 0)."""
    return 0.5 * air_density * drag_area_m2 * speed**2


def grade_resistance(weight_N: Any, grade_rad: Any) -> Any:  # noqa: N803
    """F_i = W sin(alpha)."""
    return weight_N * ca.sin(grade_rad)


def axle_loads(normal_weight_N: Any, grade_rad: Any, front_axle_fraction: Any,  # noqa: N803
               cg_height_m: Any, wheelbase_m: Any) -> tuple[Any, Any]:
    """Quasi-static (front, rear) normal loads (N) on a grade, rear axle driven.

    ``normal_weight_N`` is the weight the wheels carry (m g minus buoyancy: the buoyancy's line of
    action passes through the centre of gravity of the trimmed hull, so it only scales the loads).
    Uphill the weight component along the slope, acting at the CG height, moves load to the rear:
    ``N_r = W ((1 - x_f) cos a + (h/L) sin a)``.  Inertial load transfer is neglected (conservative
    for traction when accelerating).
    """
    c, s = ca.cos(grade_rad), ca.sin(grade_rad)
    transfer = cg_height_m / wheelbase_m * s
    front = normal_weight_N * (front_axle_fraction * c - transfer)
    rear = normal_weight_N * ((1.0 - front_axle_fraction) * c + transfer)
    return front, rear


def traction_limit(driven_axle_load_N: Any, friction: Any) -> Any:  # noqa: N803
    """Largest wheel force the driven axle can transmit, mu * N_driven (N)."""
    return friction * driven_axle_load_N
