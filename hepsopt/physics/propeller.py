"""Propeller thrust: the paper's K_T/K_Q ratio form, eqs (16)-(21), and a consistent open-water model.

The open-water model is linear in the advance ratio J = v_a / (n D) (a linearised Wageningen
B4-55 at P/D = 1 by default): K_T = kt0 (1 - J/J_T0), K_Q = kq0 (1 - J/J_Q0), with n in rev/s
(eqs (16)-(17) need rev/s, not rev/min). The motor drives the propeller through the reduction
G_w: n = omega_m / (2 pi G_w), Q = n_t G_w T_m. Floats or CasADi symbols; SI units.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from .ranges import Range
from .smooth import select, smax, smin

#: The linear open-water curves stand for a B4-55-like propeller between bollard pull (J = 0) and zero thrust
#: (J = J_T0); beyond J_T0 the propeller brakes and the straight lines mean nothing.
PROPELLER_RANGES: tuple[Range, ...] = (
    Range("open_water_propeller", "J/J_T0", 0.0, 1.0, "linearised B4-55 K_T(J), K_Q(J): from bollard pull to "
          "zero thrust"),
)
#: The thrust of a propeller near the surface: Minsaas, Faltinsen & Persson (1983), "On the importance of added
#: resistance, propeller immersion and propeller ventilation for large ships in a seaway" (PRADS 1983), the loss
#: of effective disc area against the shaft's submergence h over the radius R, as given by Faltinsen (Sea Loads on
#: Ships and Offshore Structures, 1990) and Smogeli (NTNU thesis, 2006): fitted from the shaft at the surface to
#: full immersion at h/R = 1.3.
VENTILATION_RANGES: tuple[Range, ...] = (
    Range("propeller_ventilation", "h/R", 0.0, 1.3, "Minsaas et al. 1983: thrust loss of a propeller near the surface, "
          "from the shaft at the surface (h/R = 0) to full immersion (h/R = 1.3)"),
)
#: beta = 1 - A (1 - B h/R)^C of Minsaas et al. (1983)
MINSAAS_A, MINSAAS_B, MINSAAS_C = 0.675, 0.769, 1.72
#: Width (a share of the diameter) over which the thrust fades in and out as the disc leaves the water: a
#: partly immersed propeller ventilates gradually, so the fade is a smooth S-curve, not a kink, in the
#: simulator and the optimiser alike.
IMMERSION_SMOOTHING = 0.05


def advance_speed(speed: Any, wake_fraction: Any) -> Any:
    """Speed of advance v_a = v (1 - w) (m/s)."""
    return speed * (1.0 - wake_fraction)


def speed_from_torque(torque_nm: Any, speed: Any, vehicle: Any, eps: float = 0.0) -> Any:
    """Propeller speed n (rev/s) at which the propeller absorbs ``torque_nm`` (N*m) at vehicle ``speed``.

    Solves rho D^5 kq0 (n^2 - n v_a/(D J_Q0)) = Q in closed form (the larger root); ``eps`` (N*m)
    smooths max(Q, 0) so that n is differentiable at zero torque and speed (an NLP needs it).
    """
    D = vehicle.propeller_diameter_m
    rho = vehicle.water_density_kg_m3
    b = advance_speed(speed, vehicle.wake_fraction) / (D * vehicle.kq_zero_j)
    c = smax(torque_nm, 0.0, eps) / (rho * D**5 * vehicle.kq0)
    return 0.5 * (b + ca.sqrt(b**2 + 4.0 * c))


def speed_from_power(power_W: Any, speed: Any, vehicle: Any, iterations: int = 12) -> Any:  # noqa: N803
    """Propeller speed n (rev/s) absorbing shaft power ``power_W`` at vehicle ``speed``.

    Newton's method on 2 pi rho D^5 kq0 (n^3 - b n^2) = P from an upper bound (monotone convergence).
    """
    D = vehicle.propeller_diameter_m
    rho = vehicle.water_density_kg_m3
    b = advance_speed(speed, vehicle.wake_fraction) / (D * vehicle.kq_zero_j)
    c = smax(power_W, 0.0) / (2.0 * math.pi * rho * D**5 * vehicle.kq0)
    n = b + c ** (1.0 / 3.0) + 1e-6
    for _ in range(iterations):
        n = n - (n**3 - b * n**2 - c) / (3.0 * n**2 - 2.0 * b * n)
    return n


def torque_from_speed(n: Any, speed: Any, vehicle: Any) -> Any:
    """Propeller torque Q (N*m) at propeller speed ``n`` (rev/s) and vehicle ``speed`` (m/s)."""
    D = vehicle.propeller_diameter_m
    va = advance_speed(speed, vehicle.wake_fraction)
    return vehicle.water_density_kg_m3 * D**5 * vehicle.kq0 * (n**2 - n * va / (D * vehicle.kq_zero_j))


def open_water_thrust(n: Any, speed: Any, vehicle: Any) -> Any:
    """Net thrust (N) at propeller speed ``n`` (rev/s): (1 - t) rho n^2 D^4 K_T(J)."""
    D = vehicle.propeller_diameter_m
    va = advance_speed(speed, vehicle.wake_fraction)
    gross = vehicle.water_density_kg_m3 * D**4 * vehicle.kt0 * (n**2 - n * va / (D * vehicle.kt_zero_j))
    return (1.0 - vehicle.thrust_deduction) * gross


def speed_from_thrust(thrust_N: Any, speed: Any, vehicle: Any) -> Any:  # noqa: N803
    """Propeller speed n (rev/s) whose net thrust is ``thrust_N`` (N, >= 0) at vehicle ``speed`` (m/s): the larger
    root of :func:`open_water_thrust`'s quadratic, in closed form (the inverse of it where it rises with n)."""
    D = vehicle.propeller_diameter_m
    b = advance_speed(speed, vehicle.wake_fraction) / (D * vehicle.kt_zero_j)
    c = thrust_N / ((1.0 - vehicle.thrust_deduction) * vehicle.water_density_kg_m3 * D**4 * vehicle.kt0)
    return 0.5 * (b + ca.sqrt(b**2 + 4.0 * c))


def open_water_envelope(speed: Any, vehicle: Any, power_W: Any, eps: float = 0.0) -> dict[str, Any]:  # noqa: N803
    """Full-envelope propeller operation: the fastest propeller speed the motor allows.

    Limited by the torque cap, the power cap and the motor's top speed; returns the propeller speed
    ``n`` (rev/s), net ``thrust`` (N), motor ``torque`` (N*m), motor ``omega`` (rad/s) and ``shaft_power`` (W).
    """
    eta, gw = vehicle.driveline_efficiency, vehicle.propeller_gear_ratio
    n_torque = speed_from_torque(eta * gw * vehicle.max_torque_nm, speed, vehicle)
    n_power = speed_from_power(eta * power_W, speed, vehicle)
    n_max = vehicle.max_speed_rad_s / (2.0 * math.pi * gw)
    n = smin(smin(n_torque, n_power, eps), n_max, eps)
    omega = 2.0 * math.pi * gw * n
    torque = torque_from_speed(n, speed, vehicle) / (eta * gw)
    return {"n": n, "thrust": open_water_thrust(n, speed, vehicle), "torque": torque, "omega": omega,
            "shaft_power": torque * omega}


def immersion_fraction(stern_draft_m: Any, vehicle: Any, eps: float = IMMERSION_SMOOTHING) -> Any:
    """Share of the open-water thrust at a stern draft (m): the immersed share of the disc (0 to 1).

    Linear in the stern draft d: 0 at d <= ``propeller_depth_m`` (the lower blade tip's height above the
    keel: the propeller is out of the water), 1 once d exceeds it by a propeller diameter; ``eps`` (a share)
    smooths both corners. The torque the propeller absorbs is taken as in open water (a ventilating
    propeller wastes it: conservative). With ``propeller_immersion = stern_draft`` this one rule holds afloat
    (the level draft), on the slipway and up the ramp (a negative stern depth once the hull is out).
    """
    share = (stern_draft_m - vehicle.propeller_depth_m) / vehicle.propeller_diameter_m
    return smin(smax(share, 0.0, eps), 1.0, eps)


def shaft_submergence_ratio(stern_draft_m: Any, vehicle: Any) -> Any:
    """h/R: the depth of the propeller shaft below the surface over the radius, at a stern draft (m); the shaft
    lies ``propeller_depth_m + D/2`` above the keel."""
    radius = 0.5 * vehicle.propeller_diameter_m
    return (stern_draft_m - vehicle.propeller_depth_m - radius) / radius


def ventilation_share(stern_draft_m: Any, vehicle: Any, eps: float = IMMERSION_SMOOTHING) -> Any:
    """Share of the open-water thrust near the surface (0 to 1): Minsaas et al. (1983),
    ``beta = 1 - 0.675 (1 - 0.769 h/R)^1.72`` for h/R < 1.3 and 1 deeper (:data:`VENTILATION_RANGES`); 0.325 with the
    shaft at the surface, zero from h/R = -0.33 up (the formula's own zero; below h/R = 0 it is extrapolated, and
    :func:`ventilation_validity` says so where the thrust still counts). ``eps`` smooths both corners. The torque
    the propeller absorbs is taken as in open water (a ventilating propeller's falls less than its thrust, so this
    overstates the motor's load: conservative)."""
    x = shaft_submergence_ratio(stern_draft_m, vehicle)
    # (1 - B h/R)^1.72 is C1 at its zero, h/R = 1.3; kept above zero (by 1e-7 deep) so that its second derivative,
    # which an NLP's Hessian takes, stays finite
    base = smax(1.0 - MINSAAS_B * x, 0.0, 1e-3)
    beta = 1.0 - MINSAAS_A * base**MINSAAS_C
    # max(beta, 0) made C1 by a parabola over |beta| < eps: exact outside (1 when deep, 0 when out)
    return select(beta >= eps, beta, select(beta <= -eps, 0.0 * beta, (beta + eps) ** 2 / (4.0 * eps)))


def ventilation_validity(stern_draft_m: Any, vehicle: Any) -> Any:
    """h/R for the validity check where the thrust still counts (share above 1 %), else 1 (inside the range);
    deeper than 1.3 the formula's own full immersion, so at most 1.3."""
    x = shaft_submergence_ratio(stern_draft_m, vehicle)
    return ca.if_else(ventilation_share(stern_draft_m, vehicle) > 0.01, ca.fmin(x, 1.3), 1.0)


def thrust_share(stern_draft_m: Any, vehicle: Any, rule: str) -> Any:
    """Share of the open-water thrust at a stern draft (m) by ``propeller_immersion``'s rule: ``ventilation``
    (:func:`ventilation_share`) or the immersed share of the disc (:func:`immersion_fraction`)."""
    if rule == "ventilation":
        return ventilation_share(stern_draft_m, vehicle)
    return immersion_fraction(stern_draft_m, vehicle)


def advance_ratio_share(n: Any, speed: Any, vehicle: Any) -> Any:
    """J / J_T0: the advance ratio v_a / (n D) over the one of zero thrust (validity: 0 to 1)."""
    va = advance_speed(speed, vehicle.wake_fraction)
    return va / (smax(n, 1e-6) * vehicle.propeller_diameter_m * vehicle.kt_zero_j)


def ratio_thrust(speed: Any, vehicle: Any, power_W: Any, factor: Any, eps: float = 0.0) -> dict[str, Any]:  # noqa: N803
    """Thrust of eqs (19)-(20): ``factor`` x min(G_w T_max / D, P / v) (N).

    As printed, ``factor = n_g K_T/K_Q`` (about 6, so thrust power exceeds shaft power 5-6 fold);
    as evidently implemented, an effective factor below one (a propulsive efficiency).
    """
    v = smax(speed, 1e-3)
    cap = vehicle.propeller_gear_ratio * vehicle.max_torque_nm / vehicle.propeller_diameter_m
    thrust = factor * smin(cap, power_W / v, eps)
    return {"thrust": thrust, "shaft_power": smin(vehicle.max_torque_nm * v * vehicle.propeller_gear_ratio
                                                  / vehicle.propeller_diameter_m, power_W, eps)}


def printed_ratio_factor(vehicle: Any) -> Any:
    """n_g K_T / K_Q of eq (20) as printed, with K_T/K_Q of the propeller at J = 0."""
    return vehicle.driveline_efficiency * vehicle.kt0 / vehicle.kq0
