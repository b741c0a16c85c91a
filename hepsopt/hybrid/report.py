"""What a mission writes: ``mission.json``, ``timeseries.csv`` and figures (km/h and kW here only)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..outdir import json_number, open_text, write_text
from .mission import Mission
from .powertrain import Powertrain, mission_summary


def write_mission(pt: Powertrain, mission: Mission, model: str, out: Path) -> list[Path]:
    """``mission.json`` (the summary, the EMS, the mission and the vehicle) and ``timeseries.csv``."""
    out.mkdir(parents=True, exist_ok=True)
    from .. import __version__

    data: dict[str, Any] = {**mission_summary(pt), "ems": pt.ems, "model": model,
                            "mission": {"name": mission.name, "source": mission.source, "repeats": mission.repeats,
                                        "segments": list(mission.segments)},
                            "vehicle": pt.veh.as_sections(), "hepsopt": __version__}
    if pt.optimal is not None:
        data["optimal"] = pt.optimal.summary()
    jpath = out / "mission.json"
    write_text(jpath, json.dumps(data, indent=1, default=json_number))
    cpath = out / "timeseries.csv"
    series = pt.ledger.series
    names = ["t", "v", "v_target", "soc", "P_motor", "P_battery", "P_generator", "engine_on"]
    with open_text(cpath, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "v_m_s", "v_target_m_s", "soc", "P_motor_W", "P_battery_W", "P_generator_W", "engine_on"])
        for row in zip(*[series[n] for n in names], strict=True):
            w.writerow([f"{x:.9g}" for x in row])
    return [jpath, cpath]


def plot_mission(pt: Powertrain, mission: Mission, out: Path) -> list[Path]:
    """Speed and SOC against time with the engine's on-bands, and the power flows."""
    from ..figures import plt, save

    s = {k: np.asarray(v) for k, v in pt.ledger.series.items()}
    t = s["t"]
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    a1.plot(t, 3.6 * s["v_target"], color="0.6", lw=0.8, label="trace")
    a1.plot(t, 3.6 * s["v"], lw=1.0, label="vehicle")
    a2.plot(t, s["soc"], color="tab:green", label="SOC")
    shared = pt.optimal is not None  # the optimal EMS time-shares the best point: engine_on is the step's share
    for ax in (a1, a2, a3):
        on = s["engine_on"] > 0.5
        ax.fill_between(t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color="tab:orange", alpha=0.15,
                        label=("engine on (> half the step)" if shared else "engine on") if ax is a1 else None)
    veh = pt.veh
    if not shared:
        for level, name in ((veh.thermostat_soc_low, "low threshold"), (veh.thermostat_soc_high, "high threshold")):
            a2.axhline(level, color="k", ls=":", lw=0.8, label=name)
    a2.axhspan(veh.soc_min, veh.soc_max, color="tab:green", alpha=0.06, label="SOC window")
    a3.plot(t, s["P_motor"] / 1e3, lw=0.8, label="motor (electric)")
    a3.plot(t, s["P_generator"] / 1e3, lw=1.0, label="generator")
    a3.plot(t, s["P_battery"] / 1e3, lw=0.8, label="battery (+ drawn)")
    a1.set(ylabel="speed (km/h)", title=f"{mission.name}, {pt.ems} EMS")
    a2.set(ylabel="state of charge")
    a3.set(xlabel="t (s)", ylabel="power (kW)")
    for ax in (a1, a2, a3):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    paths = [save(fig, out / "mission.png")]

    # the energy split: where the energy came from and where it went (MJ)
    lg = pt.ledger
    fig, (b1, b2) = plt.subplots(1, 2, figsize=(11, 4.4), gridspec_kw={"width_ratios": [1, 2]})
    b1.bar(["fuel", "battery"], [lg.fuel_J / 1e6, lg.battery_chemical_J / 1e6], color=["tab:orange", "tab:green"])
    b1.set(ylabel="MJ", title="supplied (fuel: chemical)")
    uses = {"kinetic": lg.kinetic_J, "rolling": lg.rolling_J, "aero": lg.aero_J, "grade": lg.grade_J,
            "hull": lg.hull_J, **lg.losses_J}
    b2.bar(list(uses), [u / 1e6 for u in uses.values()],
           color=["tab:blue"] * 5 + ["tab:red"] * (len(uses) - 5))
    b2.set(ylabel="MJ", title="used: motion (blue) and losses (red); balance closes to "
           f"{lg.balance_rel_error():.1e}")
    b2.tick_params(axis="x", labelrotation=30)
    for ax in (b1, b2):
        ax.grid(alpha=0.3, axis="y")
    paths.append(save(fig, out / "energy_split.png"))

    # the engine's operating points on its fuel map
    from ..physics import generator

    fig, ax = plt.subplots(figsize=(6.5, 4.4))
    rated = veh.generator_power_kw * 1e3
    p = np.linspace(0.2 * rated, rated, 100)
    ax.plot(p / 1e3, [generator.bsfc_g_kwh(x, veh) for x in p], color="k", label="BSFC (valid 20-100 %)")
    running = s["P_generator"] > 0
    run, weight = s["P_generator"][running], s["engine_on"][running]  # the step's share the engine runs
    if shared:  # mean powers below the best point are the best point for a share of the step
        best = generator.best_power_W(veh)
        ax.plot([0.0, best / 1e3], [generator.bsfc_g_kwh(best, veh)] * 2, color="tab:orange", ls="--", lw=1.0,
                label="convex hull (time-shared best point)")
        run = np.maximum(run, best)
    if run.size:
        pts, where = np.unique(np.round(run, 3), return_inverse=True)
        counts = np.bincount(where, weights=weight)
        ax.scatter(pts / 1e3, [generator.bsfc_g_kwh(x, veh) for x in pts], s=10 + 200 * counts / counts.max(),
                   color="tab:orange", zorder=3, label="operating points (size: time)")
    ax.set(xlabel="electrical power (kW)", ylabel="g/kWh", title=f"engine-generator, {pt.ems} EMS")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(save(fig, out / "fuel_map.png"))
    return paths
