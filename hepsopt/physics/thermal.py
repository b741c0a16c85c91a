"""Motor winding temperature: a first-order thermal model that makes the peak power time-limited.

The state ``theta`` (-) is the winding's temperature rise above the coolant divided by its allowed rise:
the continuous rating is, by definition, the power whose steady state just reaches the limit, so with
losses growing as the square of the load (copper losses at the torque of a given speed)::

    tau d(theta)/dt = (P_shaft / P_rated)^2 - theta,      theta <= 1,

the classical one-body model of a machine's short-time (IEC 60034-1 S2) rating. At a constant power
``r P_rated`` (r > 1) from ``theta_0`` the limit is reached after ``tau ln((r^2 - theta_0)/(r^2 - 1))``
(:func:`peak_duration`). Floats or CasADi symbols; SI units.

Validity: one thermal body (the winding) with a constant time constant and coolant temperature, losses
proportional to P^2 (iron losses, which grow with the speed, are folded in); good for the tens of
seconds of an egress or a climb, not for a drive cycle of an hour, where the housing heats too.
"""

from __future__ import annotations

import math
from typing import Any

from .smooth import smax, smin

#: the share of the allowed rise over which the controller derates the peak to the continuous power
#: (a thermal derating: the power available falls linearly from the peak at 1 - band to the rating at 1)
DERATING_BAND = 0.02


def winding_rate(theta: Any, shaft_power_W: Any, rated_power_W: Any, time_constant_s: Any) -> Any:  # noqa: N803
    """d(theta)/dt (1/s) at a winding temperature ``theta`` and a shaft power (W)."""
    return ((shaft_power_W / rated_power_W) ** 2 - theta) / time_constant_s


def peak_duration(power_ratio: float, theta0: float, time_constant_s: float) -> float:
    """How long (s) a constant power of ``power_ratio`` x the rating can run from ``theta0`` (inf at or below
    the rating)."""
    r2 = power_ratio**2
    if r2 <= 1.0:
        return math.inf
    if theta0 >= 1.0:
        return 0.0
    return time_constant_s * math.log((r2 - theta0) / (r2 - 1.0))


def peak_ratio_for(duration_s: Any, theta0: Any, time_constant_s: Any) -> Any:
    """The largest constant power, as a multiple of the rating, that runs ``duration_s`` from ``theta0``:
    the inverse of :func:`peak_duration`, sqrt((e^(t/tau) - theta0)/(e^(t/tau) - 1))."""
    import casadi as ca

    e = ca.exp(duration_s / time_constant_s)
    return ca.sqrt((e - theta0) / (e - 1.0))


def available_power(theta: Any, rated_power_W: Any, peak_power_W: Any, eps: float = 0.0) -> Any:  # noqa: N803
    """The power (W) the controller allows at winding temperature ``theta``: the peak below 1 - band, falling
    linearly to the continuous rating at the limit (there d(theta)/dt = 0 at full power: the limit holds)."""
    share = smin(smax((1.0 - theta) / DERATING_BAND, 0.0, eps), 1.0, eps)
    return rated_power_W + (peak_power_W - rated_power_W) * share


def integrate_winding(t: Any, power_ratio_squared: Any, theta0: float, time_constant_s: float) -> Any:
    """theta at the times ``t`` (s) from ``theta0`` under a load (P/P_rated)^2 given at those times: the
    exact step of the linear ODE with the load averaged over each step (second order in the step), for
    reporting the winding temperature of a trajectory computed without it. Numpy arrays."""
    import numpy as np

    t = np.asarray(t, float)
    q = np.asarray(power_ratio_squared, float)
    out = np.empty_like(t)
    theta = float(theta0)
    out[0] = theta
    for i in range(t.size - 1):
        decay = math.exp(-(t[i + 1] - t[i]) / time_constant_s)
        theta = theta * decay + (1.0 - decay) * 0.5 * (q[i] + q[i + 1])
        out[i + 1] = theta
    return out


def can_reach_limit(horizon_s: float, power_ratio: float, theta0: float, time_constant_s: float) -> bool:
    """Whether any run of ``horizon_s`` seconds at most ``power_ratio`` x the rating can bring the winding
    from ``theta0`` to the start of the derating band: theta <= r^2 - (r^2 - theta0) e^(-t/tau) for every
    load at or below the peak, so if that bound stays below 1 - band the limit cannot act."""
    r2 = power_ratio**2
    return r2 - (r2 - theta0) * math.exp(-horizon_s / time_constant_s) >= 1.0 - DERATING_BAND
