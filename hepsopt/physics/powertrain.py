"""Motor envelope and gear mapping: constant torque to base speed, constant power above, a top speed.

Floats or CasADi symbols; SI units (N*m, rad/s, W, N, m/s).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .ranges import Range
from .smooth import smax, smin

#: The paper's drivetrain (``drivetrain = paper``) sums a wheel torque and a propeller torque that turn at two
#: speeds; one rotor has one speed, so wherever the propeller takes torque faster than the wheels' motor-side
#: speed the result is not one machine's.
DRIVETRAIN_RANGES: tuple[Range, ...] = (
    Range("one_machine", "omega_prop/omega_motor", 0.0, 1.0, "one rotor, one speed: the propeller driven through "
          "a clutch turns at most at the motor's speed (drivetrain = paper sums torques at two speeds)"),
)


#: the propeller motor's fields (``drivetrain = two_motors``) and the motor fields they stand for in its view
PROPELLER_MOTOR_FIELDS = {"propeller_motor_max_torque_nm": "max_torque_nm",
                          "propeller_motor_peak_power_kw": "peak_power_kw",
                          "propeller_motor_rated_power_kw": "rated_power_kw",
                          "propeller_motor_max_speed_rpm": "max_speed_rpm"}


def propeller_motor(vehicle: Any) -> Any:
    """The propeller motor of ``drivetrain = two_motors`` as a vehicle: ``vehicle`` with its motor's torque, powers
    and top speed replaced by the ``propeller_motor_*`` fields, so that every function of a motor (the envelope, the
    loss map of :mod:`hepsopt.physics.motor`, the thermal network of :mod:`hepsopt.physics.thermal`) is the
    propeller motor's when given this view. The loss shares, the corner efficiency, the thermal time constants and
    the initial temperatures are the vehicle's: the same technology, scaled by its own rating."""
    return dataclasses.replace(vehicle, **{motor: getattr(vehicle, prop)
                                           for prop, motor in PROPELLER_MOTOR_FIELDS.items()})


def driveline_efficiency(vehicle: Any, losses: str) -> Any:
    """The motor-to-wheel (and motor-to-propeller) efficiency (-): ``fitted``, the vehicle's
    ``driveline_efficiency`` (the paper's calibrated 0.9995); ``meshes``, ``gear_mesh_efficiency **
    driveline_gear_meshes`` (gears as parts: 0.975 a stage, two stages each way)."""
    if losses == "fitted":
        return vehicle.driveline_efficiency
    return vehicle.gear_mesh_efficiency ** vehicle.driveline_gear_meshes


def wheel_motor_speed(speed: Any, gear_ratio: Any, wheel_radius_m: Any) -> Any:
    """Motor angular speed (rad/s) for a vehicle speed (m/s) through the wheels."""
    return speed * gear_ratio / wheel_radius_m


def wheel_force_from_torque(torque_nm: Any, gear_ratio: Any, wheel_radius_m: Any, efficiency: Any) -> Any:
    """Tractive force at the wheels (N) from motor torque: F = n_t G_l T_m / r."""
    return efficiency * gear_ratio * torque_nm / wheel_radius_m


def envelope_torque(omega: Any, max_torque_nm: Any, power_W: Any, eps: float = 0.0) -> Any:  # noqa: N803
    """Largest motor torque at speed ``omega``: min(T_max, P / omega) (rad/s -> N*m)."""
    return smin(max_torque_nm, power_W / smax(omega, 1e-3), eps)


def envelope_wheel_force(speed: Any, vehicle: Any, power_W: Any, torque_cap: bool = True,  # noqa: N803
                         eps: float = 0.0) -> Any:
    """Full-envelope wheel force (N) at ``speed``: n_t min(G T_max / r, P / v).

    ``torque_cap=False`` gives the pure power hyperbola n_t P / v that the paper's transition and
    gradeability evidently used (erratum: 13.8 kN at 0.5 m/s).
    """
    v = smax(speed, 1e-3)
    eta = vehicle.driveline_efficiency
    hyperbola = eta * power_W / v
    if not torque_cap:
        return hyperbola
    cap = wheel_force_from_torque(vehicle.max_torque_nm, vehicle.wheel_gear_ratio, vehicle.wheel_radius_m, eta)
    return smin(cap, hyperbola, eps)


def battery_power(shaft_power_W: Any, motor_efficiency: Any) -> Any:  # noqa: N803
    """Electrical power drawn from the battery (W) for a shaft power; no regeneration credit."""
    return smax(shaft_power_W, 0.0) / motor_efficiency
