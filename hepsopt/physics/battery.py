"""Battery: open-circuit voltage against SOC, internal resistance, power limits (an R-int model).

Floats or CasADi symbols; SI units inside (W, V, A, J, s), kWh only in the vehicle's field names.
The open-circuit voltage is linear in the state of charge between ``battery_ocv_empty_v`` and
``battery_ocv_full_v``; the terminal power is ``P = V_oc I - R I^2`` (``I > 0`` discharging), so the
pack delivers at most ``V_oc^2 / (4 R)``; the charge capacity is the energy capacity at the mean
open-circuit voltage. Validity: the linear OCV holds for NMC between about 10 and 95 % SOC; R is
taken constant (it rises at low SOC and low temperature).
"""

from __future__ import annotations

from typing import Any

from .smooth import smax


def open_circuit_voltage(soc: Any, vehicle: Any) -> Any:
    """Open-circuit voltage (V) at a state of charge (0-1)."""
    return vehicle.battery_ocv_empty_v + (vehicle.battery_ocv_full_v - vehicle.battery_ocv_empty_v) * soc


def charge_capacity_C(vehicle: Any) -> Any:  # noqa: N802
    """Charge capacity (C): the energy capacity at the mean open-circuit voltage."""
    mean_v = 0.5 * (vehicle.battery_ocv_empty_v + vehicle.battery_ocv_full_v)
    return vehicle.battery_capacity_kwh * 3.6e6 / mean_v


def current(terminal_power_W: Any, ocv_v: Any, resistance_ohm: Any) -> Any:  # noqa: N803
    """Current (A, > 0 discharging) for a terminal power (W) at an open-circuit voltage (V) and resistance (ohm):
    the smaller root of R I^2 - V_oc I + P = 0, written ``2 P / (V_oc + sqrt(V_oc^2 - 4 R P))`` (no
    cancellation at small R). Floats, NumPy arrays or CasADi symbols; the caller keeps P within V_oc^2 / (4 R)."""
    return 2.0 * terminal_power_W / (ocv_v + (ocv_v * ocv_v - 4.0 * resistance_ohm * terminal_power_W) ** 0.5)


def current_for_power(terminal_power_W: float, soc: float, vehicle: Any) -> float:  # noqa: N803
    """Current (A, > 0 discharging) that delivers a terminal power (W, > 0 drawn, < 0 charged): the smaller
    root of R I^2 - V_oc I + P = 0. Raises ValueError beyond the largest power V_oc^2 / (4 R)."""
    ocv = float(open_circuit_voltage(soc, vehicle))
    r = float(vehicle.battery_resistance_ohm)
    disc = ocv * ocv - 4.0 * r * terminal_power_W
    if disc < 0.0:
        raise ValueError(f"terminal power {terminal_power_W:.0f} W is beyond the pack's {ocv * ocv / (4 * r):.0f} W")
    return float(current(terminal_power_W, ocv, r))


def step(terminal_power_W: float, soc: float, dt_s: float, vehicle: Any) -> tuple[float, float, float]:  # noqa: N803
    """One step of ``dt_s`` at a terminal power: (new SOC, chemical energy drawn J = V_oc I dt, loss J = R I^2
    dt), with V_oc at the step's start (first order in the step; the energies then balance exactly:
    chemical = terminal x dt + loss)."""
    i = current_for_power(terminal_power_W, soc, vehicle)
    ocv = float(open_circuit_voltage(soc, vehicle))
    loss = float(vehicle.battery_resistance_ohm) * i * i * dt_s
    new_soc = soc - i * dt_s / float(charge_capacity_C(vehicle))
    return new_soc, ocv * i * dt_s, loss


def chemical_energy_J(soc_start: Any, soc_end: Any, vehicle: Any) -> Any:  # noqa: N802
    """Chemical energy (J) the pack gives up from ``soc_start`` to ``soc_end``: ``Q * integral V_oc dSOC``, in
    closed form for the linear open-circuit voltage (the terminal energy plus the R I^2 loss, whatever the
    current's path). Floats or CasADi symbols."""
    v_e, v_f = vehicle.battery_ocv_empty_v, vehicle.battery_ocv_full_v
    d_soc = soc_start - soc_end
    mean_ocv = v_e + 0.5 * (v_f - v_e) * (soc_start + soc_end)
    return charge_capacity_C(vehicle) * mean_ocv * d_soc


#: the floor (V^2) of the discriminant V_oc^2 - 4 R P under the square root in :func:`smooth_current`
DISCRIMINANT_FLOOR_V2 = 1.0


def smooth_current(terminal_power_W: Any, soc: Any, vehicle: Any) -> Any:  # noqa: N803
    """:func:`current` at a state of charge, with the discriminant floored smoothly at
    :data:`DISCRIMINANT_FLOOR_V2` so that an optimiser's iterate beyond the pack's largest power has a finite
    derivative (a solution keeps the power within the discharge limit, far below ``V_oc^2 / (4 R)``)."""
    ocv = open_circuit_voltage(soc, vehicle)
    r = vehicle.battery_resistance_ohm
    disc = smax(ocv * ocv - 4.0 * r * terminal_power_W, DISCRIMINANT_FLOOR_V2, 1e-3)
    return 2.0 * terminal_power_W / (ocv + disc ** 0.5)
