"""Motor heating from its losses: a two-body (winding-housing) thermal network that time-limits the peak.

Temperatures are rises above the coolant as a share of the winding's allowed rise (-): the winding ``theta``
(the limit is ``theta <= 1``) and the housing with the stator core ``theta_h``. The heat is the loss map's
(:mod:`hepsopt.physics.motor`): the copper loss ``k_c T^2`` (torque, i.e. current, squared) heats the winding;
the iron and windage losses ``k_i omega + k_w omega^3`` heat the core and housing; the inverter's constant is
not the motor's. The network, a lumped-parameter model of the kind Boglietti et al. review (IEEE Trans. Ind.
Electron. 56(3), 2009), with the winding-to-housing resistance ``R_wh`` (slot liner and impregnation) and the
housing-to-coolant ``R_ha``::

    C_w d(theta)/dt   = P_copper - (theta - theta_h) / R_wh
    C_h d(theta_h)/dt = P_core + (theta - theta_h) / R_wh - theta_h / R_ha

Its constants follow from four vehicle fields and the loss map, so they scale with the machine:

- the **continuous rating** fixes the total resistance: the rated power ``P_rated`` at the envelope's corner
  speed ``omega_b = P_peak / T_max`` (torque ``T_r = P_rated / omega_b``) is the point whose steady winding
  temperature is just the limit, ``P_cu,r (R_wh + R_ha) + P_core,r R_ha = 1``;
- ``winding_resistance_share`` = ``R_wh / (R_wh + R_ha)`` (0.8: a liquid-cooled housing, the slot liner the
  largest resistance);
- ``winding_time_constant_s`` = ``R_wh C_w`` (40 s) and ``housing_time_constant_s`` = ``R_ha C_h`` (900 s).

Then the **continuous torque-speed curve** is where the steady winding temperature meets its limit
(:func:`continuous_torque`), the **peak** lasts until the winding gets there (:func:`peak_duration`: 30.1 s
at the packaged motor's peak from a warm start; the full peak 28.3 s, to :data:`FULL_PEAK`), and at the limit
the controller derates the torque to what the
winding can pass to its housing, ``k_c T^2 = (1 - theta_h) / R_wh`` (:func:`available_torque`). Floats or
CasADi symbols; SI units.

Validity: constant resistances and capacities, a constant coolant temperature and a copper resistance taken at
one temperature (it rises 0.4 %/K); the losses of the map (a fit good to a few points of efficiency, with no
field-weakening current: above about 2,000 rpm the continuous curve reaches the peak envelope). Good for
the seconds of an egress and the hours of a drive, with the time constants as stated (assumed, not measured).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from . import motor
from .smooth import smax, smin

#: the share of the allowed rise over which the controller derates the torque to what the winding can hold (the
#: torque available falls linearly from the peak at 1 - band to the holding torque at 1)
DERATING_BAND = 0.02
#: the winding temperature up to which the controller gives the full peak torque (the derating band's start)
FULL_PEAK = 1.0 - DERATING_BAND


def rated_point(vehicle: Any) -> tuple[Any, Any]:
    """(torque N*m, speed rad/s) of the continuous rating: the rated power at the envelope's corner speed."""
    omega_b = vehicle.peak_power_W / vehicle.max_torque_nm
    return vehicle.rated_power_W / omega_b, omega_b


def heat_W(torque_nm: Any, omega_rad_s: Any, vehicle: Any) -> tuple[Any, Any]:  # noqa: N802
    """(copper loss into the winding, iron and windage loss into the core and housing) (W) at a torque (N*m,
    either sign) and a speed (rad/s): the loss map's terms (:func:`hepsopt.physics.motor.loss_coefficients`)."""
    k_c, k_i, k_w, _ = motor.loss_coefficients(vehicle)
    return k_c * torque_nm**2, k_i * omega_rad_s + k_w * omega_rad_s**3


def network(vehicle: Any) -> dict[str, Any]:
    """The network's constants: ``R_wh``, ``R_ha`` (allowed rise per W), ``C_w``, ``C_h`` (W s per allowed
    rise), from the rated point, ``winding_resistance_share`` and the two time constants."""
    torque, omega = rated_point(vehicle)
    copper, core = heat_W(torque, omega, vehicle)
    share = vehicle.winding_resistance_share
    total = 1.0 / (copper + (1.0 - share) * core)
    r_wh, r_ha = share * total, (1.0 - share) * total
    return {"R_wh": r_wh, "R_ha": r_ha, "C_w": vehicle.winding_time_constant_s / r_wh,
            "C_h": vehicle.housing_time_constant_s / r_ha}


def rates(theta: Any, theta_h: Any, torque_nm: Any, omega_rad_s: Any, vehicle: Any) -> tuple[Any, Any]:
    """(d theta/dt, d theta_h/dt) (1/s) of the network at a torque (N*m) and a speed (rad/s)."""
    net = network(vehicle)
    copper, core = heat_W(torque_nm, omega_rad_s, vehicle)
    flow = (theta - theta_h) / net["R_wh"]
    return (copper - flow) / net["C_w"], (core + flow - theta_h / net["R_ha"]) / net["C_h"]


def holding_torque(theta_h: Any, vehicle: Any) -> Any:
    """The torque (N*m) whose copper loss the winding passes to the housing at its limit, theta = 1:
    ``sqrt((1 - theta_h) / (R_wh k_c))`` (0 with the housing at the limit)."""
    k_c = motor.loss_coefficients(vehicle)[0]
    return (smax(1.0 - theta_h, 0.0) / (network(vehicle)["R_wh"] * k_c)) ** 0.5


def available_torque(theta: Any, theta_h: Any, vehicle: Any, eps: float = 0.0) -> Any:
    """The torque (N*m) the controller allows at the winding's temperature ``theta``: the peak ``T_max`` below
    1 - band, falling linearly to the holding torque (at most ``T_max``) at the limit, where d(theta)/dt = 0 at
    full torque: the limit holds."""
    share = smin(smax((1.0 - theta) / DERATING_BAND, 0.0, eps), 1.0, eps)
    hold = smin(holding_torque(theta_h, vehicle), vehicle.max_torque_nm, eps)
    return hold + (vehicle.max_torque_nm - hold) * share


def continuous_torque(omega_rad_s: Any, vehicle: Any) -> Any:
    """The continuous torque (N*m) at a speed (rad/s): where the steady winding temperature meets its limit,
    ``k_c T^2 (R_wh + R_ha) + P_core(omega) R_ha = 1`` (0 where the core loss alone would exceed it). The rated
    torque at the corner speed by construction; higher below it (less core loss), lower above."""
    net = network(vehicle)
    k_c = motor.loss_coefficients(vehicle)[0]
    _, core = heat_W(0.0, omega_rad_s, vehicle)
    return (smax(1.0 - core * net["R_ha"], 0.0) / (k_c * (net["R_wh"] + net["R_ha"]))) ** 0.5


def response(duration_s: Any, theta0: Any, theta_h0: Any, copper_W: Any, core_W: Any, vehicle: Any  # noqa: N803
             ) -> tuple[Any, Any]:
    """(theta, theta_h) after ``duration_s`` from (``theta0``, ``theta_h0``) under constant heat (W): the network's
    exact response in closed form, each temperature its steady value plus two exponentials with the two (real,
    negative) eigenvalues of its 2x2 matrix, their weights from the start's offsets and slopes. Floats or CasADi
    symbols (the sizer's design rows)."""
    import casadi as ca

    net = network(vehicle)
    a = 1.0 / (net["R_wh"] * net["C_w"])
    b = 1.0 / (net["R_wh"] * net["C_h"])
    c = 1.0 / (net["R_ha"] * net["C_h"])
    trace, det = -(a + b + c), a * c
    root = (trace * trace - 4.0 * det) ** 0.5
    l1, l2 = 0.5 * (trace + root), 0.5 * (trace - root)
    theta_h_ss = (copper_W + core_W) * net["R_ha"]
    theta_ss = theta_h_ss + copper_W * net["R_wh"]
    e1, e2 = ca.exp(l1 * duration_s), ca.exp(l2 * duration_s)

    def mode(offset: Any, slope: Any) -> Any:  # offset(t) = w1 e^{l1 t} + w2 e^{l2 t}, w1 + w2 = offset(0)
        w1 = (slope - l2 * offset) / (l1 - l2)
        return w1 * e1 + (offset - w1) * e2

    d_w, d_h = theta0 - theta_ss, theta_h0 - theta_h_ss
    return (theta_ss + mode(d_w, a * (d_h - d_w)), theta_h_ss + mode(d_h, b * (d_w - d_h) - c * d_h))


def step(theta: float, theta_h: float, copper_W: float, core_W: float, dt_s: float, vehicle: Any  # noqa: N803
         ) -> tuple[float, float]:
    """The network's exact step over ``dt_s`` under constant heat (W) (:func:`response`, as floats)."""
    th, th_h = response(dt_s, theta, theta_h, copper_W, core_W, vehicle)
    return float(th), float(th_h)


def integrate(t: Any, torque_nm: Any, omega_rad_s: Any, theta0: float, theta_h0: float, vehicle: Any
              ) -> tuple[np.ndarray, np.ndarray]:
    """(theta, theta_h) at the times ``t`` (s) from (``theta0``, ``theta_h0``) under the heat of a torque and
    speed given at those times: exact steps of the linear network with the heat averaged over each step (second
    order in the step), for reporting the temperatures of a trajectory computed without them. NumPy arrays."""
    t = np.asarray(t, float)
    copper, core = (np.asarray(h, float) * np.ones_like(t) for h in heat_W(np.asarray(torque_nm, float),
                                                                           np.asarray(omega_rad_s, float), vehicle))
    out, out_h = np.empty_like(t), np.empty_like(t)
    x = (float(theta0), float(theta_h0))
    out[0], out_h[0] = x
    for i in range(t.size - 1):
        dt = float(t[i + 1] - t[i])
        if dt > 0.0:
            x = step(*x, 0.5 * (copper[i] + copper[i + 1]), 0.5 * (core[i] + core[i + 1]), dt, vehicle)
        out[i + 1], out_h[i + 1] = x
    return out, out_h


def winding_after(duration_s: Any, copper_W: Any, core_W: Any, vehicle: Any) -> Any:  # noqa: N803
    """The winding's temperature after ``duration_s`` under constant heat (W) from the vehicle's initial
    temperatures (:func:`response`). Floats or CasADi symbols."""
    return response(duration_s, vehicle.initial_winding_temperature, vehicle.initial_housing_temperature,
                    copper_W, core_W, vehicle)[0]


def _peak_heat(vehicle: Any) -> tuple[Any, Any]:
    """The heat (W) of the peak at the corner: T_max at P_peak / T_max."""
    return heat_W(vehicle.max_torque_nm, vehicle.peak_power_W / vehicle.max_torque_nm, vehicle)


def peak_margin(duration_s: Any, vehicle: Any) -> Any:
    """>= 0 when the full peak (``T_max`` at the corner speed) lasts ``duration_s`` from the initial temperatures,
    before the controller starts to derate it: ``FULL_PEAK - theta(duration_s)`` of the exact network
    (:func:`winding_after`). Floats or CasADi symbols: a sizer's design row of its motor's fields (a data sheet's
    "30 s peak" is the full peak for 30 s: to the limit itself, a motor sized so derated a 20 deg hold after 28 s)."""
    return FULL_PEAK - winding_after(duration_s, *_peak_heat(vehicle), vehicle)


def peak_duration(vehicle: Any, torque_nm: float | None = None, omega_rad_s: float | None = None,
                  level: float = 1.0) -> float:
    """How long (s) the motor holds a torque at a speed (default: the peak at the corner, ``T_max`` at
    ``P_peak / T_max``) from its initial temperatures before the winding reaches ``level`` (default its limit;
    :data:`FULL_PEAK`: where the controller starts to derate) (inf if never): :func:`winding_after`, bisected."""
    if torque_nm is None:
        copper, core = (float(h) for h in _peak_heat(vehicle))
    else:
        omega = float(rated_point(vehicle)[1]) if omega_rad_s is None else float(omega_rad_s)
        copper, core = (float(h) for h in heat_W(float(torque_nm), omega, vehicle))
    if float(vehicle.initial_winding_temperature) >= level:
        return 0.0

    def theta(t: float) -> float:
        return float(winding_after(t, copper, core, vehicle))
    if theta(1e9) <= level:
        return math.inf
    lo, hi = 0.0, 1.0
    while theta(hi) < level:
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if theta(mid) < level else (lo, mid)
    return 0.5 * (lo + hi)


def peak_ratio_for(duration_s: float, vehicle: Any) -> float:
    """The largest peak-to-rated power ratio (the peak power varied; its torque and the rating kept) whose peak
    lasts ``duration_s``: :func:`peak_margin` = 0, bisected; inf when any ratio up to 100 lasts."""
    def margin(ratio: float) -> float:
        return float(peak_margin(duration_s, dataclasses.replace(
            vehicle, peak_power_kw=ratio * float(vehicle.rated_power_kw))))
    if margin(100.0) >= 0.0:
        return math.inf
    lo, hi = 1.0, 100.0
    if margin(lo) < 0.0:
        return 1.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if margin(mid) >= 0.0 else (lo, mid)
    return lo


def can_reach_limit(horizon_s: float, vehicle: Any) -> bool:
    """Whether any run of ``horizon_s`` seconds within the peak envelope can bring the winding from its initial
    temperature to the start of the derating band. A bound: the housing rises at most by all the heat the
    network holds and takes in (``C_w theta_0 + C_h theta_h0 + (P_cu,max + P_core,max) t``, over ``C_h``), and
    the winding by a first-order rise to ``theta_h,max + R_wh P_cu,max``, the largest copper loss at ``T_max``,
    the largest core loss at the top speed."""
    net = network(vehicle)
    k_c, k_i, k_w, _ = (float(c) for c in motor.loss_coefficients(vehicle))
    w_max = float(vehicle.max_speed_rad_s)
    cu_max, core_max = k_c * float(vehicle.max_torque_nm) ** 2, k_i * w_max + k_w * w_max**3
    th0, thh0 = float(vehicle.initial_winding_temperature), float(vehicle.initial_housing_temperature)
    c_w, c_h = float(net["C_w"]), float(net["C_h"])
    housing = (c_w * th0 + c_h * thh0 + (cu_max + core_max) * horizon_s) / c_h
    target = housing + float(net["R_wh"]) * cu_max
    e = math.exp(-horizon_s / float(vehicle.winding_time_constant_s))
    return target - (target - th0) * e >= 1.0 - DERATING_BAND
