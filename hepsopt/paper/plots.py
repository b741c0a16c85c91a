"""The paper's figures, laid out like its own: the replayed scenarios by load and angle."""

from __future__ import annotations

from pathlib import Path

from ..figures import decorate, plt, save
from .replay import ANGLES_DEG, ReplayResult, _mkey, _tkey

_LOAD = {665.0: "25 %", 730.0: "50 %", 795.0: "75 %", 860.0: "100 %"}


def _mass_label(m: float) -> str:
    return f"{int(m)} kg ({_LOAD.get(m, '')} load)"


def plot_land(res: ReplayResult, out: Path) -> list[Path]:
    """Figs 9 (speed and distance against time) and 10 (acceleration against time)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    fig2, b = plt.subplots(figsize=(6, 4.2))
    for m in res.masses:
        tr = res.trajectories.get(f"land.{_mkey(m)}")
        if tr is None:
            continue
        a1.plot(tr.t, tr.v * 3.6, label=_mass_label(m))
        a2.plot(tr.t, tr.s, label=_mass_label(m))
        b.plot(tr.t, tr.outputs["accel"], label=_mass_label(m))
    a1.axhline(60, color="grey", ls=":", lw=1)
    a1.set(xlabel="time (s)", ylabel="speed (km/h)", title="Fig 9: speed on a level road")
    a2.set(xlabel="time (s)", ylabel="distance (m)", title="Fig 9: distance")
    b.set(xlabel="time (s)", ylabel="acceleration (m/s²)", title="Fig 10: acceleration")
    decorate(a1, a2, b)
    return [save(fig, out / "fig09_land_speed_distance.png"), save(fig2, out / "fig10_land_acceleration.png")]


def plot_gradeability(res: ReplayResult, out: Path) -> list[Path]:
    """Fig 11: largest grade (%) against speed at four loads."""
    fig, ax = plt.subplots(figsize=(6.5, 4.4))
    for m in res.masses:
        curve = res.curves.get(f"gradeability.{_mkey(m)}")
        if curve is not None:
            ax.plot(curve[0], curve[1], label=_mass_label(m))
    ax.set(xlabel="speed (km/h)", ylabel="gradeability (%)", title="Fig 11: gradeability on land")
    ax.set_ylim(0, 120)
    decorate(ax)
    return [save(fig, out / "fig11_gradeability.png")]


def plot_water(res: ReplayResult, out: Path) -> list[Path]:
    """Fig 12: speed and distance against time in still water at four loads."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for m in res.masses:
        tr = res.trajectories.get(f"water.{_mkey(m)}")
        if tr is None:
            continue
        keep = tr.t <= 30.0
        a1.plot(tr.t[keep], tr.v[keep] * 3.6, label=_mass_label(m))
        a2.plot(tr.t[keep], tr.s[keep], label=_mass_label(m))
    a1.set(xlabel="time (s)", ylabel="speed (km/h)", title="Fig 12: speed in water")
    a2.set(xlabel="time (s)", ylabel="distance (m)", title="Fig 12: distance in water")
    decorate(a1, a2)
    return [save(fig, out / "fig12_water_speed_distance.png")]


def _transition_grid(res: ReplayResult, out: Path, fname: str, title: str, ylabel: str,
                     series: list[tuple[str, float, str]]) -> Path:
    n = len(res.masses)
    rows, cols = (2, 2) if n == 4 else (1, n)
    fig, axes = plt.subplots(rows, cols, figsize=(11, 7.5) if n == 4 else (5.5 * n, 4.2), sharex=True, squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, m in zip(axes.ravel(), res.masses, strict=True):
        for j, th in enumerate(ANGLES_DEG):
            tr = res.trajectories.get(f"transition.{_mkey(m)}.{_tkey(th)}")
            if tr is None:
                continue
            for name, scale, style in series:
                y = tr.states.get(name, tr.outputs.get(name))
                label = f"θ = {int(th)}°" + (f" {name}" if len(series) > 1 else "")
                ax.plot(tr.s, y * scale, style, color=colors[j], label=label)
        ax.set_title(_mass_label(m), fontsize=10)
        ax.set(xlabel="distance s (m)", ylabel=ylabel)
        decorate(ax, fontsize=7, ncol=2 if len(series) > 1 else 1)
    fig.suptitle(title)
    return save(fig, out / fname)


def plot_transition(res: ReplayResult, out: Path) -> list[Path]:
    """Figs 13-16 against distance s: draft, speed, F_c and R, required power."""
    return [
        _transition_grid(res, out, "fig13_draft.png", "Fig 13: draft d(s)", "draft (m)", [("draft", 1.0, "-")]),
        _transition_grid(res, out, "fig14_speed.png", "Fig 14: speed u(s)", "u (m/s)", [("v", 1.0, "-")]),
        _transition_grid(res, out, "fig15_resistance.png", "Fig 15: F_c (solid) and R (dashed)", "force (N)",
                         [("F_c", 1.0, "-"), ("R", 1.0, "--")]),
        _transition_grid(res, out, "fig16_power.png", "Fig 16: required power P_req(s)", "P_req (kW)",
                         [("P_req", 1e-3, "-")]),
    ]


PLOTTERS = {"land": plot_land, "gradeability": plot_gradeability, "water": plot_water,
            "transition": plot_transition}
