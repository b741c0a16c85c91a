"""What an energy sizing writes: ``energy_sizing.json``, a summary and figures (kWh, kW, km only here)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..outdir import json_number, write_text
from .range_spec import RangeSpec


def write_energy_sizing(out_data: dict[str, Any], spec: RangeSpec, out: Path) -> Path:
    """``energy_sizing.json``: every number of :func:`hepsopt.energy_sizing.size_range` (arrays left out)."""
    out.mkdir(parents=True, exist_ok=True)
    from .. import __version__

    data = {k: v for k, v in out_data.items() if not k.startswith("_")} | {"source": spec.source,
                                                                          "hepsopt": __version__}
    path = out / "energy_sizing.json"
    write_text(path, json.dumps(data, indent=1, default=json_number))
    return path


def format_energy_summary(d: dict[str, Any]) -> str:
    """The printed summary: both designs, their objectives, evaluations and time, and the checks."""
    r = d["range"]
    lines = [f"energy sizing {d['name']}: {r['distance_km']:.1f} km ({r['land_km']:g} km of {Path(r['cycle']).stem} "
             f"and {r['water_km']:g} km of water at {r['water_speed_kmh']:g} km/h), the battery alone delivering the "
             f"egress's {d['egress_peak_kW']:.2f} kW"]
    for key in ("gradient", "swarm"):
        if key not in d:
            continue
        a = d[key]
        evals = (f"{a['details']['iterations']} IPOPT iterations, {a['evaluations']} function evaluations"
                 if key == "gradient" else
                 f"{a['evaluations']} simulations in {a['details']['generations']} generations")
        lines.append(f"  {a['method']}: battery {a['battery_capacity_kwh']:.3f} kWh, generator "
                     f"{a['generator_power_kw']:.3f} kW -> components {a['component_mass_kg']:.2f} kg + fuel "
                     f"{a['fuel_kg']:.3f} kg = {a['objective_kg']:.3f} kg ({a['status']}; {evals}; "
                     f"{a['seconds']:.1f} s)")
    if "swarm" in d:
        s, g = d["swarm"], d["gradient"]
        if s.get("optimal_ems_objective_kg") is not None:
            lines.append(f"  the swarm's design with the optimal EMS: {s['optimal_ems_objective_kg']:.3f} kg; the "
                         f"gradient's design under the thermostat: {g['thermostat']['objective_kg']:.3f} kg, "
                         + ("feasible" if g["thermostat"]["feasible"] else
                            f"infeasible ({', '.join(g['thermostat']['violated'])}; SOC down to "
                            f"{g['thermostat']['soc_min']:.3f})"))
    for key, v in d.get("verification", {}).items():
        parts = [f"mass {v['mass_kg']:.1f} kg"]
        if "optimal_replay" in v:
            o = v["optimal_replay"]
            parts.append(f"optimal schedule replayed: SOC {o['soc_min']:.4f} to final {o['soc_final']:.4f} (NLP gap "
                         f"{o['soc_final_error']:.1e}), fuel {o['fuel_kg']:.3f} kg")
        th = v["thermostat"]
        parts.append(f"thermostat: SOC min {th['soc_min']:.4f}, fuel {th['fuel_kg']:.3f} kg, trace missed "
                     f"{th['trace_miss_s']:.0f} s")
        if "egress" in v:
            e = v["egress"]
            parts.append("egress stalls" if e["stalled"] else f"egress {e['time_s']:.2f} s")
        lines.append(f"  check of the {key} design by the full simulator: " + "; ".join(parts))
    return "\n".join(lines)


def plot_energy_sizing(d: dict[str, Any], spec: RangeSpec, out: Path) -> list[Path]:
    """The design space as the swarm saw it with both designs, and the SOC over the range of each."""
    from ..figures import plt, save

    paths = []
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    evals = d.get("_evals")
    if evals is not None and len(evals):
        ok = evals[:, 3] == 0.0
        ax.scatter(evals[~ok, 0], evals[~ok, 1], s=6, color="0.75", label="swarm: infeasible")
        sc = ax.scatter(evals[ok, 0], evals[ok, 1], s=9, c=evals[ok, 2], cmap="viridis", label="swarm: feasible")
        fig.colorbar(sc, ax=ax, label="components + fuel (kg), thermostat")
    for key, marker, color in (("gradient", "*", "tab:red"), ("swarm", "X", "k")):
        if key in d:
            a = d[key]
            ax.scatter([a["battery_capacity_kwh"]], [a["generator_power_kw"]], marker=marker, s=220, color=color,
                       zorder=5, label=f"{key}: {a['objective_kg']:.2f} kg")
    ax.axvline(d["egress_peak_kW"] / 2.0, color="tab:red", ls=":", lw=1.0, label="egress peak on the pack's 2C")
    (e_lo, e_hi), (p_lo, p_hi) = spec.bounds["battery_capacity_kwh"], spec.bounds["generator_power_kw"]
    ax.set(xlim=(e_lo, e_hi), ylim=(p_lo, p_hi), xlabel="battery capacity (kWh)", ylabel="generator rating (kW)",
           title=f"{d['name']}: {d['range']['distance_km']:.0f} km range")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    paths.append(save(fig, out / "design_space.png"))
    return paths
