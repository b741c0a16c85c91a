"""Reports of a sweep, all drawn from its database: results.csv, heat maps and summary.md.

``python -m hepsopt doe-report DIR`` redraws them from ``DIR/doe.sqlite`` alone.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..outdir import open_text, prepare_output_dir, write_text
from .boundary import group_bins
from .point import METRICS, SUCCESS
from .store import Store

#: the maps drawn over angle x friction: metric, colour-bar label, factor to the plotted unit
MAPS = (("final_time_s", "minimum egress time (s)", 1.0), ("energy_J", "battery energy (kJ)", 1e-3))


def load(directory: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]], list[dict[str, Any]]]:
    """(meta, point rows, boundary rows) of the sweep in ``directory``."""
    path = Path(directory) / "doe.sqlite"
    if not path.is_file():
        raise InputError(f"doe-report: no sweep database at {path}")
    store = Store(path, readonly=True)
    try:
        return store.meta(), store.rows(), store.boundary()
    finally:
        store.close()


def write_csv(meta: dict[str, Any], rows: list[dict[str, Any]], out: Path) -> Path:
    """``results.csv``: the factors, the status, the metrics (SI), the message and the model ranges left
    (``validity``), the linear solvers and retries, and (``--warm-start``) the neighbour a point followed and how
    many of its NLPs started from that one's (``started_from``), one row a point."""
    path = out / "results.csv"
    factors = meta.get("factors", [])
    cols = [*factors, "status", *METRICS, "worker", "message"]
    with open_text(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow([*cols, "validity", "linear_solver", "retries", "started_from"])
        for r in rows:
            outside = "; ".join(f"{e['model']} {e['quantity']} = {e['value']:.4g}" for e in r.get("validity") or [])
            record = r.get("solver") or {}
            retries = "; ".join(f"pass {a['pass']}: {a['reason']} ({a['linear_solver']}, {a['status']}, "
                                f"{a['iterations']} it.)" for a in record.get("retries", []))
            start = record.get("start") or {}
            started = (f"{start['nlps_from_neighbour']} of {start['nlps']} NLPs from {_point_text(start['neighbour'])}"
                       if start.get("neighbour") else "")
            w.writerow([*(_cell(r.get(c)) for c in cols), outside, "+".join(record.get("used", [])), retries, started])
    return path


def _point_text(key: str) -> str:
    """A point's key (JSON of its values by name) as ``name=value`` pairs."""
    return " ".join(f"{k}={v:g}" for k, v in json.loads(key).items())


def _cell(v: Any) -> Any:
    """A CSV cell: empty for None, a float to 12 significant digits (no 0.6000000000000001)."""
    if v is None:
        return ""
    return f"{v:.12g}" if isinstance(v, float) else v


def _grid(rows: list[dict[str, Any]], metric: str, scale: float
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(angles, frictions, metric where solved (NaN elsewhere), 1 where computed without a solution)."""
    angles = np.array(sorted({float(r["slipway_angle_deg"]) for r in rows}))
    frictions = np.array(sorted({float(r["friction"]) for r in rows}))
    z = np.full((frictions.size, angles.size), np.nan)
    failed = np.full_like(z, np.nan)
    for r in rows:
        i = int(np.argmin(np.abs(frictions - float(r["friction"]))))
        j = int(np.argmin(np.abs(angles - float(r["slipway_angle_deg"]))))
        if r["status"] in SUCCESS and r.get(metric) is not None:
            z[i, j] = float(r[metric]) * scale
        elif r["status"] not in SUCCESS:
            failed[i, j] = 1.0
    return angles, frictions, z, failed


def _edges(centres: np.ndarray) -> np.ndarray:
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def _panels(meta: dict[str, Any], rows: list[dict[str, Any]], group: str | None
            ) -> list[tuple[str, list[dict[str, Any]], list[float]]]:
    """(title, rows, group values of the boundary drawn there) per panel: one per value of the third
    factor on a grid; on a sampled design one per bin of its range (the boundary's bin centres)."""
    if group is None:
        return [("", rows, [])]
    if meta.get("design") == "grid":
        values = sorted({float(r[group]) for r in rows})
        return [(f"{group} = {v:g}", [r for r in rows if math.isclose(float(r[group]), v)], [v]) for v in values]
    bins = group_bins(*meta["ranges"][group])
    panels = []
    for k, (a, b, centre) in enumerate(bins):
        last = k == len(bins) - 1
        sub = [r for r in rows if a <= float(r[group]) < b or (last and float(r[group]) == b)]
        panels.append((f"{group} {a:.4g} to {b:.4g}", sub, [centre]))
    return panels


#: the metrics a sweep's figures show: (column, label, scale, unit)
_LINE_METRICS = (("final_time_s", "egress time", 1.0, "s"), ("energy_J", "battery energy", 1e-3, "kJ"))


def plot_lines(factor: str, rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """A one-factor sweep: each metric against the factor (``line_METRIC.png``), the points without a
    solution marked x on the axis (infeasible, failed or timed out)."""
    from ..figures import plt, save

    paths = []
    ordered = sorted(rows, key=lambda r: float(r[factor]))
    for metric, label, scale, unit in _LINE_METRICS:
        ok = [r for r in ordered if r["status"] in SUCCESS and r.get(metric) is not None]
        bad = [r for r in ordered if r["status"] not in SUCCESS]
        if not ok and not bad:
            continue
        fig, ax = plt.subplots(figsize=(6.0, 3.6))
        if ok:
            ax.plot([float(r[factor]) for r in ok], [r[metric] * scale for r in ok], "o-", ms=4, label="solved")
        if bad:
            y0 = min((r[metric] * scale for r in ok), default=0.0)
            ax.plot([float(r[factor]) for r in bad], [y0] * len(bad), "x", color="0.4", ms=7,
                    label="no solution (" + ", ".join(sorted({r["status"] for r in bad})) + ")")
        ax.set(xlabel=factor, ylabel=f"{label} ({unit})", title=f"{label} over {factor}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        paths.append(save(fig, out / f"line_{metric}.png"))
    return paths


def plot_maps(meta: dict[str, Any], rows: list[dict[str, Any]], boundary: list[dict[str, Any]],
              out: Path) -> list[Path]:
    """Maps of the egress time and energy over angle x friction, with the feasibility boundary; one
    panel per value of a third factor (a grid) or per third of its range (a sampled design).

    A grid is drawn as cells: coloured where solved, grey (with x) where computed without a solution,
    white where nothing was computed. A sampled design (lhs, sobol) is drawn as its points (an x where
    there is no solution): a sample says nothing about the cells around it.
    """
    factors = meta.get("factors", [])
    if len(factors) == 1 and rows:
        return plot_lines(factors[0], rows, out)
    if "slipway_angle_deg" not in factors or "friction" not in factors or not rows:
        return []
    from matplotlib.colors import ListedColormap

    from ..figures import plt, save

    others = [f for f in factors if f not in ("slipway_angle_deg", "friction")]
    if len(others) > 1:
        return []
    group = others[0] if others else None
    gridded = meta.get("design") == "grid"
    panels = _panels(meta, rows, group)
    paths = []
    title = f"{Path(str(meta.get('problem', ''))).stem} ({meta.get('mode', 'optimal')}, {meta.get('design')})"
    a_lo, a_hi = meta["ranges"]["slipway_angle_deg"]
    f_lo, f_hi = meta["ranges"]["friction"]
    for metric, label, scale in MAPS:
        n = len(panels)
        fig, axes = plt.subplots(1, n, figsize=(4.2 * n + 1.2, 4.4), squeeze=False, sharey=True,
                                 layout="constrained")
        finite = [float(r[metric]) * scale for r in rows if r["status"] in SUCCESS and r.get(metric) is not None]
        vmin, vmax = (min(finite), max(finite)) if finite else (0.0, 1.0)
        artist = None
        for ax, (name, sub, gvalues) in zip(axes[0], panels, strict=True):
            bad = [r for r in sub if r["status"] not in SUCCESS]
            if gridded and sub:
                angles, frictions, z, failed = _grid(sub, metric, scale)
                ea, ef = _edges(angles), _edges(frictions)
                ax.pcolormesh(ea, ef, np.ma.masked_invalid(failed), cmap=ListedColormap(["0.78"]), shading="flat")
                artist = ax.pcolormesh(ea, ef, np.ma.masked_invalid(z), cmap="viridis", vmin=vmin, vmax=vmax,
                                       shading="flat")
                y_lo, y_hi, x_lo, x_hi = ef[0], ef[-1], ea[0], ea[-1]
            else:
                ok = [r for r in sub if r["status"] in SUCCESS and r.get(metric) is not None]
                if ok:
                    artist = ax.scatter([float(r["slipway_angle_deg"]) for r in ok], [float(r["friction"]) for r in ok],
                                        c=[float(r[metric]) * scale for r in ok], cmap="viridis", vmin=vmin,
                                        vmax=vmax, s=36, edgecolors="k", linewidths=0.3)
                pad_a, pad_f = 0.03 * (a_hi - a_lo), 0.03 * (f_hi - f_lo)
                y_lo, y_hi, x_lo, x_hi = f_lo - pad_f, f_hi + pad_f, a_lo - pad_a, a_hi + pad_a
            if bad:
                ax.plot([float(r["slipway_angle_deg"]) for r in bad], [float(r["friction"]) for r in bad], "x",
                        color="0.25", ms=6, label="computed: no solution")
            b = [row for row in boundary if row["friction_min"] is not None and (
                group is None or (row["group_value"] is not None
                                  and any(math.isclose(row["group_value"], g) for g in gvalues)))]
            if b:
                at = f" at {group} = {gvalues[0]:.4g}" if group and not gridded else ""
                ax.plot([row["slipway_angle_deg"] for row in b], [row["friction_min"] for row in b], "-",
                        color="crimson", lw=2, label=f"least friction to climb{at}")
                exact = [row for row in b if str(row["status"]).startswith("bisection")]
                floor = [row for row in b if not str(row["status"]).startswith("bisection")]
                ax.plot([row["slipway_angle_deg"] for row in exact], [row["friction_min"] for row in exact], "o",
                        color="crimson", ms=4)
                if floor:
                    ax.plot([row["slipway_angle_deg"] for row in floor], [row["friction_min"] for row in floor], "v",
                            color="crimson", mfc="white", ms=6, label="climbs at the least friction allowed")
                y_lo = min(y_lo, min(row["friction_min"] for row in b) - 0.02)
            if b or bad:
                ax.legend(loc="best", fontsize=7, framealpha=0.85)
            ax.set_xlabel("slipway angle (deg)")
            if name:
                ax.set_title(name, fontsize=9)
            ax.set_xlim(x_lo, x_hi)
            ax.set_ylim(max(y_lo, 0.0), y_hi)
        axes[0][0].set_ylabel("tyre-ground friction mu (-)")
        if artist is not None:
            fig.colorbar(artist, ax=axes[0].tolist(), label=label)
        key = ("grey cells with x: computed, no solution; white: not computed" if gridded
               else "each dot a sample, x: no solution")
        fig.suptitle(f"{title}: {label}" + ("; " if n > 1 else "\n") + key, fontsize=9)
        paths.append(save(fig, out / f"map_{metric}.png", layout=False))
    return paths


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}g}" if isinstance(v, float) else str(v)


def _value_text(metric: str, value: float, unit: str) -> str:
    """An extreme of the summary: a least axle load less than a newton below 0 is an axle lifting off (the NLP,
    and the simulation's contact, hold the load >= 0 to their tolerances), not a pull."""
    if metric == "min_normal_load_N" and -1.0 < value < 0.0:
        return f"0 N (an axle lifts off: {value:.2g} N, within the model's tolerance)"
    return f"{value:.4g} {unit}"


def _solver_line(rows: list[dict[str, Any]]) -> str:
    """The summary's line on the linear solvers the solved points used and their retries (none for a
    replay sweep: it solves no NLP)."""
    rows = [r for r in rows if r["status"] == "optimal"]
    if not rows:
        return ""
    records = [r.get("solver") or {} for r in rows]
    used = sorted({u for rec in records for u in rec.get("used", [])})
    retried = sum(bool(rec.get("retries")) for rec in records)
    if not used:
        return "Linear solver: not recorded (a store written before the record existed)."
    return (f"Linear solver: {' + '.join(used)}; {retried} of {len(rows)} solved points needed a retry "
            f"(a MUMPS fallback, an unscaled or a cold restart; `results.csv` says which).")


def _validity_lines(rows: list[dict[str, Any]], factors: list[str]) -> list[str]:
    """Per model quantity that left its range: the points where it did and the worst of them."""
    from ..physics.validity import excess, where_text

    seen: dict[tuple[str, str], list[tuple[dict[str, Any], dict[str, Any]]]] = {}
    for r in rows:
        for e in r.get("validity") or []:
            seen.setdefault((e["model"], e["quantity"]), []).append((e, r))
    if not seen:
        return ["Every empirical model stayed inside its range of validity at every point."]
    out = ["| model | quantity | range | points outside | worst value | at | where |",
           "|---|---|---|---:|---:|---|---|"]
    for (model, quantity), hits in seen.items():
        e, r = max(hits, key=lambda h: excess(h[0]))
        at = ", ".join(f"{n} = {_fmt(float(r[n]))}" for n in factors)
        out.append(f"| {model} | {quantity} | {e['range'][0]:g} to {e['range'][1]:g} | {len(hits)} of {len(rows)} | "
                   f"{e['value']:.4g} | {at} | {where_text(e)} |")
    return out


def write_summary(meta: dict[str, Any], rows: list[dict[str, Any]], boundary: list[dict[str, Any]], out: Path) -> Path:
    """``summary.md``: the configuration, the counts by status, the boundary table and the extremes."""
    factors = meta.get("factors", [])
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    lines = [f"# Sweep of {Path(str(meta.get('problem', ''))).stem}", "",
             f"- mode: {meta.get('mode')}"
             + (", warm-started from neighbouring points" if meta.get("warm_start") else "")
             + f", model: {meta.get('model') or 'as the problem file'}, design: "
             f"{meta.get('design')}" + (f" ({meta.get('samples')} samples, seed {meta.get('seed')})"
                                        if meta.get("design") != "grid" else ""),
             "- factors: " + ", ".join(f"{n} {meta['ranges'][n][0]:g} to {meta['ranges'][n][1]:g}" for n in factors),
             f"- fixed: {meta.get('fixed') or 'none'}",
             f"- points: {len(rows)} (" + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ")", ""]
    if boundary:
        group = next((f for f in factors if f not in ("slipway_angle_deg", "friction")), None)
        lines += ["## Feasibility boundary: least tyre-ground friction to climb", "",
                  f"| slipway angle (deg) |{f' {group} |' if group else ''} least friction mu | how found | solves |",
                  f"|---:|{'---:|' if group else ''}---:|---|---:|"]
        for b in boundary:
            cell = f" {b['group_value']:g} |" if group else ""
            lines.append(f"| {b['slipway_angle_deg']:g} |{cell} {_fmt(b['friction_min'], 3)} | {b['status']} | "
                         f"{b['evaluations']} |")
        lines.append("")
    ok = [r for r in rows if r["status"] in SUCCESS and r.get("final_time_s") is not None]
    if ok:
        def where(r: dict[str, Any]) -> str:
            return ", ".join(f"{n} = {_fmt(float(r[n]))}" for n in factors)
        lines += ["## Extremes", "", "| quantity | value | at |", "|---|---:|---|"]
        for metric, label, scale, unit in (("final_time_s", "egress time", 1.0, "s"),
                                           ("energy_J", "battery energy", 1e-3, "kJ"),
                                           ("peak_power_W", "peak shaft power", 1e-3, "kW"),
                                           ("peak_traction_use", "peak traction use", 100.0, "%"),
                                           ("min_normal_load_N", "axle load (the lesser axle)", 1.0, "N")):
            vals = [r for r in ok if r.get(metric) is not None]
            if not vals:
                continue
            lo = min(vals, key=lambda r: r[metric])
            hi = max(vals, key=lambda r: r[metric])
            lines.append(f"| least {label} | {_value_text(metric, lo[metric] * scale, unit)} | {where(lo)} |")
            lines.append(f"| greatest {label} | {_value_text(metric, hi[metric] * scale, unit)} | {where(hi)} |")
        ver = [r["verification_error"] for r in ok if r.get("verification_error") is not None]
        if ver:
            lines += ["", f"Worst verification error (replay of the optimal controls): {max(ver):.2e}."]
        times = [r["total_s"] for r in rows if r.get("total_s") is not None]
        lines += [f"Time per point: median {np.median(times):.3f} s, longest {max(times):.2f} s."]
        lines += [line for line in (_solver_line(ok),) if line]
    lines += ["", "## Validity of the empirical models", ""]
    lines += _validity_lines(rows, factors)
    bad = [r for r in rows if r["status"] not in (*SUCCESS, "infeasible")]
    if bad:
        lines += ["", "## Points without a result", ""]
        lines += [f"- {', '.join(f'{n} = {_fmt(float(r[n]))}' for n in factors)}: {r['status']}: {r['message']}"
                  for r in bad[:50]]
    path = out / "summary.md"
    write_text(path, "\n".join(lines) + "\n")
    return path


def write_reports(directory: str | Path, out: str | Path | None = None) -> list[Path]:
    """Write results.csv, the maps and summary.md from the sweep database in ``directory`` (only read)
    into ``out`` (default: ``directory``)."""
    meta, rows, boundary = load(directory)
    if out is None:
        try:
            out = prepare_output_dir(directory, "doe-report")
        except InputError as exc:
            raise InputError(f"{exc}; write the reports elsewhere with --out") from None
    out = Path(out)
    paths = [write_csv(meta, rows, out)]
    paths += plot_maps(meta, rows, boundary, out)
    paths.append(write_summary(meta, rows, boundary, out))
    return paths
