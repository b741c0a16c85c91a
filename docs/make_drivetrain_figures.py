"""Draw the figures of docs/drivetrain.md: the power flow of the one-motor and the two-motor drivetrains; from a
solved ``min_time_egress``, the one motor's shaft speed against the wheels' and the propeller's; and the same
egress with two motors, each machine's torque against its own envelope and their electrical power on the bus.

Run from the repository root: ``python docs/make_drivetrain_figures.py`` (about 20 s).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

HERE = Path(__file__).resolve().parent


def _box(ax, xy, text, colour="#dfe9f5"):
    x, y = xy
    ax.add_patch(FancyBboxPatch((x - 0.13, y - 0.08), 0.26, 0.16, boxstyle="round,pad=0.01", fc=colour, ec="0.3"))
    ax.text(x, y, text, ha="center", va="center", fontsize=7.5)


def _arrow(ax, a, b, text="", dy=0.03):
    ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=12, color="0.25", lw=1.2))
    if text:
        ax.text(0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]) + dy, text, ha="center", va="bottom", fontsize=7.5)


def _finish(fig, ax, top: str, bottom: str, title: str, path: Path) -> None:
    """A diagram's two italic lines (above and below), its title, saved and closed."""
    ax.text(0.80, 0.96, top, ha="center", fontsize=8.5, style="italic")
    ax.text(0.80, 0.03, bottom, ha="center", fontsize=8.5, style="italic")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def power_flow(path: Path) -> None:
    """The block diagram: bus -> inverter and motor (one speed) -> two clutches -> wheels and propeller."""
    fig, ax = plt.subplots(figsize=(10, 3.6))
    ax.set(xlim=(-0.02, 1.62), ylim=(0.0, 1.0))
    ax.axis("off")
    _box(ax, (0.12, 0.5), "DC bus\nbattery + generator", "#f3e7d3")
    _box(ax, (0.50, 0.5), "inverter + motor\none rotor, one speed\nP_shaft = T_m omega_m")
    _box(ax, (0.84, 0.78), "wheel clutch\n(open afloat, slips\nor locks aground)", "#eef3e4")
    _box(ax, (0.84, 0.22), "propeller clutch\n(locked where it\ndrives, else open)", "#eef3e4")
    _box(ax, (1.17, 0.78), "2 gear meshes\nG_l 8, eta 0.975^2")
    _box(ax, (1.17, 0.22), "2 gear meshes\nG_w 3.79, eta 0.975^2")
    _box(ax, (1.48, 0.78), "rear wheels\nF <= mu N_rear", "#f5dfdf")
    _box(ax, (1.48, 0.22), "propeller\nK_T(J), K_Q(J)\nx Minsaas share", "#f5dfdf")
    _arrow(ax, (0.25, 0.5), (0.37, 0.5))
    ax.text(0.31, 0.33, "P_el = P_shaft\n+ L(T_m, omega_m)", ha="center", fontsize=7.5)
    _arrow(ax, (0.60, 0.58), (0.71, 0.74), "T_wheel", dy=0.02)
    _arrow(ax, (0.60, 0.42), (0.71, 0.26), "T_prop", dy=-0.08)
    _arrow(ax, (0.97, 0.78), (1.04, 0.78))
    ax.text(0.84, 0.60, "slip loss\nT_wheel omega_slip", ha="center", fontsize=7.5)
    _arrow(ax, (0.97, 0.22), (1.04, 0.22))
    _arrow(ax, (1.30, 0.78), (1.35, 0.78))
    _arrow(ax, (1.30, 0.22), (1.35, 0.22))
    _finish(fig, ax, "omega_m = omega_wheel + omega_slip aground;  omega_m = omega_prop afloat",
            "one envelope at omega_m: T_m <= min(T_max, P_max / omega_m)",
            "drivetrain = single_motor: one motor, one shaft speed, two clutches", path)


def power_flow_two(path: Path) -> None:
    """The block diagram of two_motors: bus -> two inverters and motors, each on its own shaft."""
    fig, ax = plt.subplots(figsize=(10, 3.6))
    ax.set(xlim=(-0.02, 1.62), ylim=(0.0, 1.0))
    ax.axis("off")
    _box(ax, (0.12, 0.5), "DC bus\nbattery + generator\nP_el,w + P_el,p <= P_bus", "#f3e7d3")
    _box(ax, (0.55, 0.78), "inverter + wheel motor\nomega_m = G_l v / r\n(stands afloat)")
    _box(ax, (0.55, 0.22), "inverter + propeller\nmotor at omega_p\n(propeller_motor_*)")
    _box(ax, (1.00, 0.78), "2 gear meshes\nG_l 8, eta 0.975^2")
    _box(ax, (1.00, 0.22), "2 gear meshes\nG_w 3.79, eta 0.975^2")
    _box(ax, (1.40, 0.78), "rear wheels\nF <= mu N_rear", "#f5dfdf")
    _box(ax, (1.40, 0.22), "propeller\nK_T(J), K_Q(J)\nx Minsaas share", "#f5dfdf")
    _arrow(ax, (0.25, 0.56), (0.42, 0.74))
    _arrow(ax, (0.25, 0.44), (0.42, 0.26))
    ax.text(0.30, 0.72, "P + L_w(T_m, omega_m)", ha="right", fontsize=7.5)
    ax.text(0.30, 0.25, "P + L_p(T_p, omega_p)", ha="right", fontsize=7.5)
    _arrow(ax, (0.68, 0.78), (0.87, 0.78), "T_motor")
    _arrow(ax, (0.68, 0.22), (0.87, 0.22), "T_prop_motor")
    _arrow(ax, (1.13, 0.78), (1.27, 0.78))
    _arrow(ax, (1.13, 0.22), (1.27, 0.22))
    _finish(fig, ax, "two rotors, two speeds: P_shaft = T_motor omega_motor + T_prop_motor omega_prop_motor",
            "each its own envelope, loss map, winding and mass; no clutch",
            "drivetrain = two_motors: a wheel motor and a propeller motor on one DC bus", path)


def two_machines(path: Path) -> None:
    """min_time_egress with two motors: each motor's torque against its envelope at its own speed, and the power."""
    from hepsopt.api import solve_problem
    from hepsopt.physics.powertrain import envelope_torque, propeller_motor

    _, veh, res, _ = solve_problem("min_time_egress", values={"drivetrain": "two_motors"})
    pm = propeller_motor(veh)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    w = np.linspace(1.0, veh.max_speed_rad_s, 300)
    a1.plot(w * 30 / np.pi, envelope_torque(w, veh.max_torque_nm, veh.peak_power_W), "k-", lw=1, label="wheel motor")
    a1.plot(w * 30 / np.pi, envelope_torque(w, pm.max_torque_nm, pm.peak_power_W), "k--", lw=1,
            label="propeller motor")
    colours = {"water": "tab:blue", "transition": "tab:orange", "land": "tab:green"}
    for name, o in zip(("water", "transition", "land"), res.outputs, strict=True):
        c = colours[name]
        if name != "water":
            a1.plot(o["omega_motor"] * 30 / np.pi, o["T_motor"], "o", ms=3, color=c, label=f"{name}: wheel motor")
        a1.plot(o["omega_prop_motor"] * 30 / np.pi, o["T_prop_motor"], "x", ms=3, color=c,
                label=f"{name}: propeller motor")
        a2.plot(o["t"], o["P_shaft_wheel_motor"] / 1e3, color=c, lw=1.2, ls="--", label=f"{name}: wheel motor shaft")
        a2.plot(o["t"], o["P_shaft_prop_motor"] / 1e3, color=c, lw=1.2, ls=":", label=f"{name}: propeller motor shaft")
        a2.plot(o["t"], o["P_electric"] / 1e3, color=c, lw=2.0, label=f"{name}: electrical (both)")
    a2.axhline(veh.battery_discharge_power_kw, color="k", lw=0.8, ls="-.", label="the pack's discharge limit")
    a1.set(xlabel="motor speed (rpm)", ylabel="torque (N*m)", title="each machine on its own envelope",
           ylim=(0, 1.1 * veh.max_torque_nm))
    a2.set(xlabel="t (s)", ylabel="power (kW)", title="shaft power of each and the bus")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.2, ncol=2, loc="best")
    fig.suptitle(f"min_time_egress, two motors: {res.final_time_s:.3f} s, {res.energy_J / 1e3:.1f} kJ", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def one_speed(path: Path) -> None:
    """omega_motor, the wheels' and the propeller's motor-side speeds along a solved min_time_egress."""
    from hepsopt.api import solve_problem

    _, _, res, _ = solve_problem("min_time_egress")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    colours = {"water": "tab:blue", "transition": "tab:orange", "land": "tab:green"}
    for name, o in zip(("water", "transition", "land"), res.outputs, strict=True):
        c = colours[name]
        a1.plot(o["t"], o["omega_motor"] * 30 / np.pi, color=c, lw=2.4, label=f"{name}: motor")
        if name != "water":
            a1.plot(o["t"], o["omega_wheel"] * 30 / np.pi, color=c, ls="--", lw=1.0, label=f"{name}: wheels")
        a1.plot(o["t"], o["omega_prop"] * 30 / np.pi, color=c, ls=":", lw=1.0, label=f"{name}: propeller")
        a2.plot(o["t"], o["P_shaft"] / 1e3, color=c, lw=2.0, label=f"{name}: shaft")
        a2.plot(o["t"], o["P_clutch_loss"] / 1e3, color=c, ls="--", lw=1.0, label=f"{name}: wheel clutch slip")
        a2.plot(o["t"], o["P_batt"] / 1e3, color=c, ls=":", lw=1.0, label=f"{name}: electrical")
    a1.set(xlabel="t (s)", ylabel="motor-side speed (rpm)",
           title=f"one shaft speed (the toe at t = {res.outputs[1]['t'][0]:.2f} s)")
    a2.set(xlabel="t (s)", ylabel="power (kW)", title="shaft, clutch slip and electrical power")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, ncol=2, loc="best")
    fig.suptitle(f"min_time_egress, one motor: {res.final_time_s:.3f} s, {res.energy_J / 1e3:.1f} kJ", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    power_flow(HERE / "drivetrain_power_flow.png")
    one_speed(HERE / "drivetrain_one_speed.png")
    power_flow_two(HERE / "drivetrain_power_flow_two.png")
    two_machines(HERE / "drivetrain_two_motors.png")
    print("wrote", ", ".join(str(HERE / f"drivetrain_{n}.png") for n in ("power_flow", "one_speed",
                                                                          "power_flow_two", "two_motors")))
