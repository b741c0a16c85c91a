"""Motor and inverter losses over torque and speed: an efficiency map from a loss model.

The losses of a permanent-magnet machine and its inverter are separated, as in the efficiency maps of
Larminie & Lowry (*Electric Vehicle Technology Explained*, 2003, sec. 7.2) and the review of Roshandel et
al. (*Energies* 14, 2021), into copper ``k_c T^2``, iron ``k_i omega``, windage ``k_w omega^3`` and a
constant (inverter, control) ``C``:

    L(T, omega) = k_c T^2 + k_i omega + k_w omega^3 + C      (W; T in N*m, omega in rad/s)

The map scales with the machine: the shares of the loss at the envelope's corner (``T_max`` at the base
speed ``P_peak / T_max``) are the vehicle fields ``motor_copper_loss_share``, ``motor_iron_loss_share`` and
``motor_windage_loss_share`` (the constant gets the rest), and the loss there is set by the efficiency at the
corner, ``motor_corner_efficiency``: ``L_corner = P_peak (1/eta_corner - 1)``. In closed form, so the
coefficients are expressions of the vehicle's fields (an NLP's parameters, a sizer's design variables).
Motoring, the electrical power is ``P_shaft + L``; generating (``P_shaft < 0``), ``P_shaft + L`` too (less
comes back). Floats, NumPy arrays or CasADi symbols; SI units inside.

The packaged shares and corner efficiency (copper 0.85, iron 0.08, windage 0.0015, corner 0.89) give a drive
that a small traction PMSM and its inverter would be: a best point of 95 % near 3,800 rpm and 25 N*m,
89 % at the corner, 85 % or better over 71 % of the envelope (85 % of it above a fifth of the torque), a
no-load loss at the top speed of 582 W (5.9 % of the peak; friction and windage 113 W, 1.1 %) and a
copper loss of 1,034 W at full torque. Between 40 % and 100 % of the peak power its best efficiency lies
within 3 points of FASTSim's small-motor baseline (NREL FASTSim, ``small_baseline_eff``: 0.92-0.93 from
40 % to 100 % of the rating), which is for motors of 7.5 kW or less; below 20 % of the rating FASTSim's
baseline (0.42 at 10 %) is far below a modern PMSM's and the map keeps its loss shares
(docs/drivetrain.md compares the two).

Validity: the loss model is a fit of measured maps of PMSM drives of kW to 100 kW size, good to a few
points of efficiency inside the envelope; it knows no temperature (the copper loss rises about 0.4 %/K)
and no field-weakening current (it underestimates the copper loss far above base speed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: the model option ``motor_losses``: a constant efficiency (the paper's battery-to-shaft 0.9) or the map
LOSSES = ("constant", "map")


def _shares(vehicle: Any) -> tuple[Any, Any, Any, Any]:
    c, i, w = vehicle.motor_copper_loss_share, vehicle.motor_iron_loss_share, vehicle.motor_windage_loss_share
    return c, i, w, 1.0 - c - i - w


def loss_coefficients(vehicle: Any) -> tuple[Any, Any, Any, Any]:
    """(k_c W/(N*m)^2, k_i W/(rad/s), k_w W/(rad/s)^3, C W) of the vehicle's map: the corner's loss
    ``P_peak (1/eta_corner - 1)`` split by the loss shares (floats or CasADi symbols)."""
    t_max, p_peak = vehicle.max_torque_nm, vehicle.peak_power_W
    base = p_peak / t_max
    corner_loss = p_peak * (1.0 / vehicle.motor_corner_efficiency - 1.0)
    a_c, a_i, a_w, a_0 = _shares(vehicle)
    return (a_c * corner_loss / t_max**2, a_i * corner_loss / base, a_w * corner_loss / base**3, a_0 * corner_loss)


def loss_W(torque_nm: Any, omega_rad_s: Any, vehicle: Any) -> Any:  # noqa: N802
    """Motor and inverter loss (W) at a torque (N*m, either sign) and a speed (rad/s, >= 0)."""
    k_c, k_i, k_w, c = loss_coefficients(vehicle)
    return k_c * torque_nm**2 + k_i * omega_rad_s + k_w * omega_rad_s**3 + c


def electrical_power_W(shaft_power_W: Any, omega_rad_s: Any, vehicle: Any, losses: str = "map") -> Any:  # noqa: N802, N803
    """Electrical power into the inverter (W; < 0 when regenerating) for a shaft power (W) at a speed (rad/s).

    ``constant``: ``P/eta`` motoring and ``P eta`` generating (eta the vehicle's ``motor_efficiency``);
    ``map``: ``P + L(P/omega, omega)``. NumPy (the mission simulator); the OCP's phases use :func:`loss_W`."""
    if losses == "constant":
        eta = vehicle.motor_efficiency
        return np.where(np.asarray(shaft_power_W) >= 0.0, shaft_power_W / eta, shaft_power_W * eta)
    torque = shaft_power_W / np.maximum(omega_rad_s, 1e-3)
    standing = (np.abs(shaft_power_W) < 1e-9) & (np.asarray(omega_rad_s) < 1e-9)  # the inverter idles off
    return np.where(standing, 0.0, shaft_power_W + loss_W(torque, omega_rad_s, vehicle))


def best_efficiency(vehicle: Any, points: int = 400) -> tuple[float, float, float]:
    """(efficiency, torque N*m, speed rad/s) of the map's best point inside the peak envelope (a grid search)."""
    w_max = float(vehicle.max_speed_rpm) * np.pi / 30.0
    omega = np.linspace(1e-3, w_max, points)[None, :]
    torque = np.linspace(1e-3, 1.0, points)[:, None] * np.minimum(float(vehicle.max_torque_nm),
                                                                  float(vehicle.peak_power_W) / omega)
    eta = efficiency(torque, omega, vehicle)
    i, j = np.unravel_index(int(np.argmax(eta)), eta.shape)
    return float(eta[i, j]), float(torque[i, j]), float(omega[0, j])


def efficiency(torque_nm: Any, omega_rad_s: Any, vehicle: Any) -> Any:
    """Motoring efficiency P_shaft / P_electrical of the map at a torque (N*m, > 0) and speed (rad/s, > 0)."""
    p = torque_nm * omega_rad_s
    return p / (p + loss_W(torque_nm, omega_rad_s, vehicle))


def shaft_power_W(electrical_power_W: float, omega_rad_s: float, vehicle: Any, losses: str = "map") -> float:  # noqa: N802, N803
    """The inverse of :func:`electrical_power_W` at a speed (rad/s): the shaft power (W) an electrical power (W)
    gives; regenerating, the shaft power of the most electrical power that comes back when more is asked."""
    if losses == "constant":
        eta = vehicle.motor_efficiency
        return electrical_power_W * eta if electrical_power_W >= 0.0 else electrical_power_W / eta
    k_c, k_i, k_w, c = loss_coefficients(vehicle)
    omega = max(float(omega_rad_s), 1e-3)
    a = k_c / omega**2  # the copper loss in shaft-power terms: a P^2
    net = electrical_power_W - (k_i * omega + k_w * omega**3 + c)
    disc = 1.0 + 4.0 * a * net
    if disc <= 0.0:
        return -1.0 / (2.0 * a)
    return 2.0 * net / (1.0 + disc**0.5)  # the root of a P^2 + P - net = 0 nearer zero
