"""What ``hepsopt hull`` writes: ``hull.json``, ``hydrostatics.csv`` (the curves), ``hull_fields.toml`` (the
vehicle's hull fields measured on the mesh, to merge into a vehicle file) and two figures."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..outdir import json_number, open_text, write_text
from ..physics.hull_mesh import Hydrostatics
from .analysis import HullAnalysis, trim_deg

#: the quantities of a cut as (attribute, label, unit, scale to the unit)
_ROWS = (("volume_m3", "displaced volume", "m3", 1.0), ("draft_m", "draft (deepest point)", "m", 1.0),
         ("draft_mid_m", "draft at mid-length", "m", 1.0), ("waterline_length_m", "waterline length", "m", 1.0),
         ("waterline_beam_m", "waterline beam", "m", 1.0), ("wetted_surface_m2", "wetted surface", "m2", 1.0),
         ("waterplane_area_m2", "waterplane area", "m2", 1.0), ("midship_area_m2", "midship area", "m2", 1.0),
         ("transom_area_m2", "transom area", "m2", 1.0), ("block_coefficient", "C_B", "-", 1.0),
         ("midship_coefficient", "C_M", "-", 1.0), ("waterplane_coefficient", "C_WP", "-", 1.0),
         ("lcb_percent", "lcb (ahead of mid-length)", "% L", 1.0))


def cut_dict(hs: Hydrostatics) -> dict[str, Any]:
    """A cut's numbers (SI, positions in the vehicle frame and the earth frame)."""
    out: dict[str, Any] = {name: getattr(hs, name) for name, *_ in _ROWS}
    out.update({"waterplane_z_m": hs.waterplane_z_m, "trim_deg": trim_deg(hs),
                "buoyancy_centre_m": list(hs.buoyancy_centre_m),
                "buoyancy_centre_earth_m": list(hs.buoyancy_centre_earth_m),
                "waterplane_centroid_earth_m": list(hs.waterplane_centroid_earth_m),
                "metacentric_radius_t_m": hs.second_moment_t_m4 / hs.volume_m3,
                "metacentric_radius_l_m": hs.second_moment_l_m4 / hs.volume_m3})
    return out


def format_summary(a: HullAnalysis) -> str:
    """The terminal summary: the mesh, the level hull at the design draft and the hull afloat at the vehicle's mass,
    and the hull fields measured against the vehicle's."""
    length, beam, depth = a.mesh.extents_m
    lines = [f"hull {a.mesh.source}: {len(a.mesh.faces)} triangles, {length:.4g} x {beam:.4g} x {depth:.4g} m, "
             f"closed volume {a.mesh.volume_m3:.4g} m3",
             f"afloat at {a.vehicle.mass_kg:g} kg in water of {a.density_kg_m3:g} kg/m3: "
             f"trim {trim_deg(a.floating):+.3f} deg (bow up +), draft {a.floating.draft_m:.4f} m deepest, "
             f"{a.floating.draft_mid_m:.4f} m at mid-length",
             f"{'quantity':<28}{'level, design draft':>20}{'afloat':>14}  unit"]
    for name, label, unit, scale in _ROWS:
        lines.append(f"{label:<28}{getattr(a.level, name) * scale:>20.5g}{getattr(a.floating, name) * scale:>14.5g}  "
                     f"{unit}")
    lines.append(f"{'hull field':<28}{'vehicle':>20}{'mesh afloat':>14}")
    for name, value in a.fields.items():
        lines.append(f"{name:<28}{a.vehicle_fields[name]:>20.5g}{value:>14.5g}")
    return "\n".join(lines)


def write_hull(a: HullAnalysis, out: Path) -> list[Path]:
    """``hull.json``, ``hydrostatics.csv`` and ``hull_fields.toml`` in ``out``."""
    data = {"mesh": {"source": a.mesh.source, "triangles": len(a.mesh.faces), "extents_m": list(a.mesh.extents_m),
                     "volume_m3": a.mesh.volume_m3},
            "mass_kg": a.vehicle.mass_kg, "density_kg_m3": a.density_kg_m3,
            "level_design_draft": cut_dict(a.level), "afloat": cut_dict(a.floating),
            "hull_fields": {"mesh": a.fields, "vehicle": a.vehicle_fields}}
    paths = [write_text(out / "hull.json", json.dumps(data, indent=1, default=json_number))]
    rows = a.curves
    with open_text(out / "hydrostatics.csv", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    paths.append(out / "hydrostatics.csv")
    toml = [f"# the hull fields measured on {a.mesh.source} afloat at {a.vehicle.mass_kg:g} kg "
            f"(trim {trim_deg(a.floating):+.3f} deg): merge into a vehicle file's [hull]", "[hull]"]
    toml += [f"{name} = {value!r}  # measured on the mesh (the vehicle's: {a.vehicle_fields[name]:.6g})"
             for name, value in a.fields.items()]
    paths.append(write_text(out / "hull_fields.toml", "\n".join(toml) + "\n"))
    return paths


def plot_hull(a: HullAnalysis, out: Path) -> list[Path]:
    """``hull_mesh.png``: the mesh's side, plan and body views with the floating waterline; ``hydrostatic_curves.png``:
    volume, longitudinal and vertical centre of buoyancy against the draft at five trims."""
    from ..figures import decorate, plt, save

    v = a.mesh.vertices
    edges = a.mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.0), gridspec_kw={"width_ratios": [3, 3, 1.4]})
    for ax, (i, j), title in zip(axes, ((0, 2), (0, 1), (1, 2)), ("side (x, z)", "plan (x, y)", "body (y, z)"),
                                 strict=True):
        segs = v[edges][:, :, [i, j]]
        for seg in segs[:: max(1, len(segs) // 1500)]:
            ax.plot(seg[:, 0], seg[:, 1], color="0.55", lw=0.4)
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[i] + " (m)")
        ax.set_ylabel("xyz"[j] + " (m)")
    th, h = a.floating.trim_rad, a.floating.waterplane_z_m
    xs = np.array([v[:, 0].min(), v[:, 0].max()])
    # the water plane in the vehicle frame: x sin(th) + z cos(th) = h
    axes[0].plot(xs, (h - xs * math.sin(th)) / math.cos(th), color="tab:blue", lw=1.2,
                 label=f"waterline at {a.vehicle.mass_kg:g} kg (trim {math.degrees(th):+.2f} deg)")
    cb = a.floating.buoyancy_centre_m
    axes[0].plot(cb[0], cb[2], "o", color="tab:blue", ms=4, label="centre of buoyancy")
    axes[0].plot(a.vehicle.front_axle_fraction * a.vehicle.wheelbase_m, a.vehicle.cg_height_m, "x", color="k",
                 label="CG")
    axes[0].plot([0.0, a.vehicle.wheelbase_m], [0.0, 0.0], "s", color="k", ms=4, label="wheel contacts")
    axes[0].set_ylim(-0.15, float(v[:, 2].max()) + 0.55)
    axes[0].legend(fontsize=6.5, loc="upper left", ncol=2)
    fig.suptitle(f"hull mesh {Path(a.mesh.source).name}: {len(a.mesh.faces)} triangles (vehicle frame: origin at "
                 "the rear wheels' ground contact)", fontsize=9)
    paths = [save(fig, out / "hull_mesh.png")]
    rows = a.curves
    fig, (c1, c2, c3) = plt.subplots(1, 3, figsize=(13, 4))
    for trim in sorted({r["trim_deg"] for r in rows}):
        sel = [r for r in rows if r["trim_deg"] == trim]
        d = [r["draft_mid_m"] for r in sel]
        label = f"trim {trim:+.0f} deg"
        c1.plot(d, [r["volume_m3"] * a.density_kg_m3 for r in sel], label=label)
        c2.plot(d, [r["lcb_x_m"] for r in sel], label=label)
        c3.plot(d, [r["vcb_z_m"] for r in sel], label=label)
    c1.axhline(a.vehicle.mass_kg, color="0.4", ls=":", lw=1, label=f"{a.vehicle.mass_kg:g} kg")
    c1.set(xlabel="draft at mid-length (m)", ylabel=f"displacement (kg, rho {a.density_kg_m3:g})",
           title="displacement")
    c2.set(xlabel="draft at mid-length (m)", ylabel="x (m, vehicle frame)", title="longitudinal centre of buoyancy")
    c3.set(xlabel="draft at mid-length (m)", ylabel="z (m, vehicle frame)", title="vertical centre of buoyancy")
    decorate(c1, c2, c3, fontsize=7)
    fig.suptitle("hydrostatic curves of the mesh (exact cut of the polyhedron)", fontsize=9)
    paths.append(save(fig, out / "hydrostatic_curves.png"))
    return paths


def write_vehicle_with_hull(a: HullAnalysis, path: Path) -> Path:
    """The analysed vehicle as a vehicle TOML with its hull fields replaced by those measured on the mesh afloat
    (:attr:`HullAnalysis.fields`): the coefficient model then runs on the mesh's form."""
    from ..vehicle import vehicle_to_toml

    header = (f"the vehicle with the hull fields measured on {a.mesh.source} afloat at {a.vehicle.mass_kg:g} kg "
              f"(trim {trim_deg(a.floating):+.3f} deg) by hepsopt hull:\n"
              + "\n".join(f"  {n} = {v:.6g} (was {a.vehicle_fields[n]:.6g})" for n, v in a.fields.items()))
    return write_text(path, vehicle_to_toml(a.vehicle.replace(**a.fields), header))
