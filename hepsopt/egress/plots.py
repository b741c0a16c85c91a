"""The figures of an optimal egress: motion, the motor's envelope, traction, draft and buoyancy, resistances."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..figures import decorate, plt, save

# --- optimal solutions --------------------------------------------------------------------------
_PHASE_COLOURS = {"water": "tab:blue", "transition": "tab:orange", "land": "tab:green"}


def _each(outputs: list[dict], phase_names: tuple[str, ...]):  # noqa: ANN202
    for name, o in zip(phase_names, outputs, strict=True):
        yield name, o, _PHASE_COLOURS.get(name, "k")


def motor_speed(phase: str, o: dict) -> np.ndarray:
    """The motor speed (rad/s) of a phase: ``omega_motor`` (the one shaft's; with the paper's drivetrain the
    propeller's path in the water, the wheels' ashore)."""
    if "omega_motor" in o:
        return o["omega_motor"]
    return o["omega_prop"] if phase == "water" else o["omega_wheel"]


def motor_envelope(outputs: list[dict], phase_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The motor's envelope min(T_max, P_max/w) as (rpm, N*m), over every motor speed the solution
    reaches (the propeller's in the water, the wheels' on land) and 15 % beyond."""
    t_max = max(float(np.max(o["T_max"])) for o in outputs)  # the envelope's flat part
    p_max = float(outputs[0]["P_max"][0])
    w_top = max(float(np.max(motor_speed(name, o))) for name, o, _ in _each(outputs, phase_names))
    w = np.linspace(1.0, w_top * 1.15 + 50.0, 300)
    return w * 60 / (2 * np.pi), np.minimum(t_max, p_max / w)


#: the margins of a row of three axes under a title (fixed: cheaper than tight_layout, same look)
_ROW_OF_THREE = {"left": 0.05, "right": 0.99, "bottom": 0.12, "top": 0.85, "wspace": 0.24}


def _finish(fig: plt.Figure, path: Path, suptitle: str | None, **margins: float) -> list[Path]:
    """Title, fixed margins (figure fractions) and save: a solution figure's last steps."""
    if suptitle:
        fig.suptitle(suptitle)
    fig.subplots_adjust(**margins)
    return [save(fig, path, layout=False)]


def _solution_motion(outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> list[Path]:
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for name, o, c in _each(outputs, phase_names):
        axes[0, 0].plot(o["t"], 3.6 * o["v"], color=c, label=name)
        axes[0, 1].plot(o["t"], o["s"], color=c, label=name)
        axes[1, 0].plot(o["s"], 3.6 * o["v"], color=c, label=name)
        axes[1, 1].plot(o["s"], o["t"], color=c, label=name)
    for ax, xl, yl in ((axes[0, 0], "t (s)", "speed (km/h)"), (axes[0, 1], "t (s)", "s (m)"),
                       (axes[1, 0], "s (m)", "speed (km/h)"), (axes[1, 1], "s (m)", "t (s)")):
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="lower right")
    return _finish(fig, out / "motion.png", f"{title}: speed and position (s = 0 at the slipway toe)",
                   left=0.07, right=0.98, bottom=0.08, top=0.93, wspace=0.2, hspace=0.25)


def _broken_at_jumps(rpm: np.ndarray, torque: np.ndarray, jump_rpm: float = 300.0) -> tuple[np.ndarray, np.ndarray]:
    """The operating line with a gap (NaN) where the motor's speed jumps between two samples (a clutch
    engaging: the rotor's inertia is not modelled), so no line is drawn through the torque-speed plane there."""
    cut = np.flatnonzero(np.abs(np.diff(rpm)) > jump_rpm) + 1
    return np.insert(rpm, cut, np.nan), np.insert(torque, cut, np.nan)


def _solution_motor(outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> list[Path]:
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(14, 4.2))
    for name, o, c in _each(outputs, phase_names):
        a1.plot(o["t"], o["T_wheel"], color=c, label=f"{name}: to wheels")
        a1.plot(o["t"], o["T_prop"], color=c, ls="--", label=f"{name}: to propeller")
        a1.plot(o["t"], o["T_max"], color="k", lw=0.8)
        a2.plot(o["t"], o["P_shaft"] / 1e3, color=c, label=name)
        a2.plot(o["t"], o["P_max"] / 1e3, color="k", lw=0.8)
        rpm, torque = _broken_at_jumps(motor_speed(name, o) * 60 / (2 * np.pi), np.asarray(o["T_motor"], float))
        a3.plot(rpm, torque, color=c, lw=2.2, label=name, zorder=3)
    rpm, torque = motor_envelope(outputs, phase_names)
    a3.plot(rpm, torque, color="0.35", ls="--", lw=1.0, label="envelope min(T_max, P_max/w)", zorder=2)
    a1.set(xlabel="t (s)", ylabel="motor torque (N*m)", title="torque split (black: T_max)")
    a2.set(xlabel="t (s)", ylabel="shaft power (kW)", title="power (black: P_max)")
    a3.set(xlabel="motor speed (rpm)", ylabel="total motor torque (N*m)", title="torque-speed plane")
    decorate(a1, a2, a3, fontsize=7, loc="best")
    return _finish(fig, out / "motor_envelope.png", f"{title}: motor against its envelope", **_ROW_OF_THREE)


def _solution_traction(outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> list[Path]:
    fig, ax = plt.subplots(figsize=(7, 4.4))
    for name, o, c in _each(outputs, phase_names):
        if "F_traction_max" in o:
            ax.plot(o["s"], o["F_wheel"], color=c, label=f"{name}: wheel force")
            ax.plot(o["s"], o["F_traction_max"], color=c, ls="--", label=f"{name}: mu*N_rear")
        if name != "land":
            ax.plot(o["s"], o["thrust_net"], color=c, ls=":", label=f"{name}: net thrust")
    ax.set(xlabel="s (m)", ylabel="force (N)", title=f"{title}: wheel force against the traction limit")
    decorate(ax, fontsize=7, loc="best")
    return _finish(fig, out / "traction.png", None, left=0.12, right=0.98, bottom=0.11, top=0.92)


def _solution_draft(outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> list[Path]:
    afloat = [(n, o, c) for n, o, c in _each(outputs, phase_names) if "draft" in o and "buoyancy" in o]
    if not any(n == "transition" for n, _, _ in afloat):
        return []
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4.2))
    for name, o, c in afloat:
        a1.plot(o["s"], o["draft"], color=c, label=f"{name}: draft")
        a2.plot(o["s"], o["immersion"], color=c, label=f"{name}: propeller immersion")
        a3.plot(o["s"], o["buoyancy"], color=c, label=f"{name}: buoyancy")
        if "N_rear" in o:
            a3.plot(o["s"], o["N_rear"], color=c, ls="--", label=f"{name}: N_rear (driven axle)")
            a3.plot(o["s"], o["N_front"], color=c, ls=":", label=f"{name}: N_front")
    a1.set(xlabel="s (m)", ylabel="m", title="draft (the deepest point: the stern's on the wedge)")
    a2.set(xlabel="s (m)", ylabel="share of open-water thrust", title="propeller immersion", ylim=(-0.02, 1.05))
    a3.set(xlabel="s (m)", ylabel="N", title="buoyancy and axle loads")
    decorate(a1, a2, a3, fontsize=7, loc="best")
    suptitle = f"{title}: the hull leaving the water (s = 0: the toe, where the rear wheels touch)"
    return _finish(fig, out / "draft_buoyancy.png", suptitle, **_ROW_OF_THREE)


def _solution_resistance(outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> list[Path]:
    fig, ax = plt.subplots(figsize=(8, 4.6))
    styles = {"R_F": "-", "R_W": "--", "R_TR": "-.", "R_A": ":", "R_bluff": (0, (5, 1, 1, 1)),
              "R_table": (0, (3, 1)), "R_APP": (0, (1, 2)), "R_B": (0, (2, 2)),
              "F_f": "-", "F_i": "--", "F_w": ":"}
    for name, o, c in _each(outputs, phase_names):
        for comp, ls in styles.items():
            if comp in o and float(np.max(np.abs(o[comp]))) > 1e-6:
                lw = 2.0 if comp.startswith("F") else 1.0
                ax.plot(o["s"], o[comp], color=c, ls=ls, lw=lw, label=f"{name}: {comp}")
    ax.set(xlabel="s (m)", ylabel="force (N)", title=f"{title}: resistance components (thin: hydrodynamic)")
    decorate(ax, fontsize=7, ncol=2, loc="best")
    return _finish(fig, out / "resistance.png", None, left=0.1, right=0.98, bottom=0.11, top=0.93)


#: the figures of an optimal solution, in the order they are written (each may be drawn by its own process)
SOLUTION_FIGURES = (_solution_motion, _solution_motor, _solution_traction, _solution_draft, _solution_resistance)


def plot_solution(outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str,
                  figures: list[int] | None = None) -> list[Path]:
    """Figures of an optimal solution: motion, motor envelope, traction, draft/buoyancy, resistances.
    ``figures``: indices into :data:`SOLUTION_FIGURES` (default all)."""
    paths: list[Path] = []
    for i in range(len(SOLUTION_FIGURES)) if figures is None else figures:
        paths += SOLUTION_FIGURES[i](outputs, phase_names, out, title)
    return paths
