"""Draw the figures of docs/thermal.md: the motor's peak envelope with its continuous torque-speed curve and the
loss map's efficiency, and a held climb up 9 deg in which the winding reaches its limit and the controller derates.

Run from the repository root: ``python docs/make_thermal_figures.py`` (a few seconds).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hepsopt.physics import motor, thermal  # noqa: E402
from hepsopt.physics.options import model_options  # noqa: E402
from hepsopt.physics.powertrain import envelope_torque  # noqa: E402
from hepsopt.simulate import simulate  # noqa: E402
from hepsopt.vehicle import load_vehicle  # noqa: E402

HERE = Path(__file__).resolve().parent


def envelope(path: Path) -> None:
    """Peak envelope, continuous torque (thermal steady state at the limit, within the envelope) and efficiency."""
    veh = load_vehicle()
    omega = np.linspace(1.0, float(veh.max_speed_rad_s), 400)
    rpm = omega * 30.0 / math.pi
    peak = np.asarray(envelope_torque(omega, veh.max_torque_nm, veh.peak_power_W), float).ravel()
    cont = np.minimum(np.asarray(thermal.continuous_torque(omega, veh), float).ravel(), peak)
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    w, t = np.meshgrid(omega, np.linspace(0.5, float(veh.max_torque_nm), 200))
    eta = np.where(t <= np.interp(w, omega, peak), motor.efficiency(t, w, veh), np.nan)
    cs = ax.contourf(w * 30.0 / math.pi, t, 100 * eta, levels=[60, 70, 80, 85, 88, 90, 92, 93, 94, 95, 96],
                     cmap="Greens", alpha=0.8)
    fig.colorbar(cs, ax=ax, label="motor + inverter efficiency (%)")
    ax.plot(rpm, peak, "k", lw=2, label=f"peak envelope ({veh.max_torque_nm:.0f} N*m, {veh.peak_power_kw:.2f} kW)")
    ax.plot(rpm, cont, "C3", lw=2, label="continuous: steady winding at its limit (within the envelope)")
    t_r, w_b = thermal.rated_point(veh)
    ax.plot([float(w_b) * 30 / math.pi], [float(t_r)], "C3o")
    ax.annotate(f"rating {veh.rated_power_kw:g} kW at the corner speed", (float(w_b) * 30 / math.pi, float(t_r)),
                (1800, 30), fontsize=8, arrowprops={"arrowstyle": "->"})
    ax.set(xlabel="motor speed (rpm)", ylabel="torque (N*m)", xlim=(0, rpm[-1]), ylim=(0, 70),
           title="Peak envelope, continuous torque (thermal network) and efficiency")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def held_climb(path: Path) -> None:
    """The full-envelope law up 9 deg: torque, winding and housing temperatures against time."""
    veh = load_vehicle()
    hot = simulate("land", veh, model_options("consistent"), angle_rad=math.radians(9.0), v0=0.3, t_end=600.0)
    torque = hot.outputs["F_wheel"] * veh.wheel_radius_m / (0.975**2 * veh.wheel_gear_ratio)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 5.0), sharex=True)
    a1.plot(hot.t, torque, "k", label="motor torque")
    a1.axhline(float(thermal.continuous_torque(0.0, veh)), color="C3", ls="--", lw=1,
               label="continuous torque at low speed")
    a1.set(ylabel="torque (N*m)", ylim=(40, 65),
           title="Held climb up 9 deg: the winding reaches its limit, the torque derates")
    a1b = a1.twinx()
    a1b.plot(hot.t, hot.v * 3.6, "C0", lw=1)
    a1b.set_ylabel("speed (km/h)", color="C0")
    a1.legend(loc="lower left", fontsize=8)
    a2.plot(hot.t, hot.states["theta"], "C3", label="winding theta")
    a2.plot(hot.t, hot.states["theta_h"], "C1", label="housing theta_h")
    a2.axhline(1.0, color="0.4", lw=0.8)
    a2.set(xlabel="time (s)", ylabel="rise / allowed rise (-)", ylim=(0, 1.1))
    a2.legend(loc="center right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    envelope(HERE / "thermal_envelope.png")
    held_climb(HERE / "thermal_held_climb.png")
    print("wrote docs/thermal_envelope.png and docs/thermal_held_climb.png")
