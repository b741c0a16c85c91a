"""Writing results: trajectory CSVs, the replay comparison (CSV and Markdown)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from ..outdir import open_text, write_text
from ..simulate import Trajectory
from .replay import ReplayResult, reported_numbers, summary


def write_trajectories_csv(trajectories: dict[str, Trajectory], path: Path) -> Path:
    """All trajectories in one long-format CSV: case, t, states, then every output (SI units)."""
    if not trajectories:
        return path
    out_names = sorted(set().union(*(tr.outputs for tr in trajectories.values())))
    state_names = list(next(iter(trajectories.values())).states)
    with open_text(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "t_s", *state_names, *out_names])
        for case, tr in trajectories.items():
            for i in range(tr.t.size):
                w.writerow([case, f"{tr.t[i]:.6g}", *(f"{tr.states[n][i]:.8g}" for n in state_names),
                            *(f"{tr.outputs[n][i]:.8g}" if n in tr.outputs else "" for n in out_names)])
    return path


def _fmt(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.4g}"


def validity_lines(entries: list[dict]) -> list[str]:
    """A Markdown table of validity entries (or the sentence that there are none)."""
    from ..physics.validity import where_text

    if not entries:
        return ["Every empirical model stayed inside its range of validity."]
    lines = ["| model | quantity | worst value | range | where | range's source |", "|---|---|---|---|---|---|"]
    for e in entries:
        lines.append(f"| {e['model']} | {e['quantity']} | {e['value']:.4g} | {e['range'][0]:g} to {e['range'][1]:g} | "
                     f"{where_text(e)} | {e['source']} |")
    return lines


def write_comparison(rows: list[tuple[str, str, float, float, float]], out: Path, model: str,
                     validity: list[dict] | None = None) -> dict:
    """``comparison.csv`` (quantity,unit,paper,hepsopt,rel_error) and ``comparison.md`` (with the ``validity``
    entries of the runs); returns the summary."""
    with open_text(out / "comparison.csv", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["quantity", "unit", "paper", "hepsopt", "rel_error"])
        for q, unit, p, h, rel in rows:
            w.writerow([q, unit, f"{p:.6g}", f"{h:.6g}", f"{rel:.6f}"])
    summ = summary(rows)
    desc = reported_numbers()
    lines = [f"# Replay of the paper ({model} model)", "", "## Summary", "",
             "| source | numbers | mean abs rel. error | max abs rel. error |", "|---|---|---|---|"]
    for k, (mean, mx, n) in summ.items():
        lines.append(f"| {k} | {n} | {100 * mean:.2f} % | {100 * mx:.2f} % |")
    lines += ["", "## Validity of the empirical models", "", *validity_lines(validity or [])]
    lines += ["", "## Every number", "", "| quantity | unit | paper | hepsopt | rel. error | what |",
              "|---|---|---|---|---|---|"]
    for q, unit, p, h, rel in rows:
        rel_txt = "n/a" if not math.isfinite(rel) else f"{100 * rel:+.2f} %"
        lines.append(f"| {q} | {unit} | {_fmt(p)} | {_fmt(h)} | {rel_txt} | {desc[q][2]} |")
    write_text(out / "comparison.md", "\n".join(lines) + "\n")
    return summ


def write_replay(res: ReplayResult, out: Path) -> list[Path]:
    """One CSV of time series per scenario (land, water, transition) and the gradeability curves."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for scenario in ("land", "water", "transition"):
        trs = {k: v for k, v in res.trajectories.items() if k.startswith(scenario + ".")}
        if trs:
            paths.append(write_trajectories_csv(trs, out / f"{scenario}_timeseries.csv"))
    curves = {k: v for k, v in res.curves.items() if k.startswith("gradeability.")}
    if curves:
        path = out / "gradeability.csv"
        with open_text(path, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["case", "speed_kmh", "grade_percent"])
            for k, (x, y) in curves.items():
                for xi, yi in zip(x, y, strict=True):
                    w.writerow([k, f"{xi:.6g}", f"{yi:.6g}"])
        paths.append(path)
    return paths
