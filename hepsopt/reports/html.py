"""``report.html``: one self-contained page per run, to open offline, print or send to a colleague.

Everything is inline (the figures as PNG data URIs, the style in the page, no script from anywhere):
the page makes no request. It holds what the terminal summary holds and more: the command line that
reproduces the run, the versions, the status and the key numbers, the verification, the validity
warnings with where they occur, the tables of the command (requirements and margins for ``size``, the
fuel and energy ledger for ``mission``, the paper comparison for ``replay``, the boundary and the
summary for ``doe``), what differs from the packaged vehicle, and every figure of the output folder.

Each key number is written as ``<span data-key="NAME" data-value="REPR">formatted</span>``: the value is
the JSON's to the last digit, so a reader (and the browser test) can check the page against the files.
"""

from __future__ import annotations

import base64
import html
import json
import math
import platform
import re
import sys
import time
from pathlib import Path
from typing import Any

from ..outdir import write_text

#: the figures of a run, in the order they are shown (others in the folder follow, by name)
_FIGURE_ORDER = ("motion", "motor_envelope", "traction", "draft_buoyancy", "resistance", "scenarios", "torque_speed",
                 "mission", "energy_split", "fuel_map", "design_space")

_STYLE = """
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1b1f24; margin: 0;
       background: #f6f7f9; }
main { max-width: 1100px; margin: 0 auto; padding: 24px 28px 48px; background: #fff; }
h1 { font-size: 22px; margin: 0 0 4px; } h2 { font-size: 17px; margin: 28px 0 8px; border-bottom: 1px solid #d8dde3;
     padding-bottom: 4px; } h3 { font-size: 15px; margin: 18px 0 6px; }
.status { display: inline-block; padding: 2px 10px; border-radius: 10px; font-weight: 600; }
.ok { background: #dcf2e3; color: #155d2b; } .bad { background: #fbe3e1; color: #8a1f17; }
table { border-collapse: collapse; margin: 6px 0 12px; font-size: 13px; }
th, td { border: 1px solid #d8dde3; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #eef1f4; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre { background: #f3f5f7; border: 1px solid #e1e5ea; padding: 10px; white-space: pre-wrap; font-size: 12px; }
code { font-size: 12px; background: #f3f5f7; padding: 1px 4px; }
figure { margin: 12px 0 20px; } figure img { max-width: 100%; border: 1px solid #e1e5ea; }
figcaption { font-size: 12px; color: #57606a; }
.warn { color: #8a4b00; } .meta { color: #57606a; font-size: 12px; }
@media print { body { background: #fff; } main { max-width: none; padding: 0; } figure { break-inside: avoid; }
               pre { white-space: pre-wrap; } }
"""


def _esc(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else str(value)
    return str(value)


def key(name: str, value: Any, text: str | None = None) -> str:
    """A key number: its exact value in ``data-value`` (checked against the JSON), ``text`` shown."""
    exact = json.dumps(value) if not isinstance(value, str) else value
    shown = _esc(text if text is not None else _fmt(value))
    return f'<span data-key="{_esc(name)}" data-value="{_esc(exact)}">{shown}</span>'


def table(header: list[str], rows: list[list[Any]], raw: bool = False) -> str:
    """An HTML table; numbers right-aligned; ``raw``: the cells are HTML already."""
    out = ["<table><thead><tr>", *[f"<th>{_esc(h)}</th>" for h in header], "</tr></thead><tbody>"]
    for row in rows:
        out.append("<tr>")
        for cell in row:
            cls = ' class="num"' if isinstance(cell, int | float) and not isinstance(cell, bool) else ""
            out.append(f"<td{cls}>{cell if raw and isinstance(cell, str) else _esc(_fmt(cell))}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def markdown(text: str) -> str:
    """The Markdown hepsopt writes (headings, pipe tables, bullets, paragraphs, `code`) as HTML."""
    out: list[str] = []
    lines = text.splitlines()
    i = 0

    def inline(s: str) -> str:
        s = _esc(s)
        s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
        return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", s)

    while i < len(lines):
        line = lines[i]
        if line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")) + 1, 4)
            out.append(f"<h{level}>{inline(line.lstrip('#').strip())}</h{level}>")
            i += 1
        elif line.startswith("|"):
            block = []
            while i < len(lines) and lines[i].startswith("|"):
                block.append([c.strip() for c in lines[i].strip().strip("|").split("|")])
                i += 1
            body = [r for r in block[1:] if not all(set(c) <= set("-: ") for c in r)]
            cells = "".join("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in r) + "</tr>" for r in body)
            out.append("<table><thead><tr>" + "".join(f"<th>{inline(c)}</th>" for c in block[0])
                       + "</tr></thead><tbody>" + cells + "</tbody></table>")
        elif line.startswith("- "):
            items = []
            while i < len(lines) and lines[i].startswith("- "):
                items.append(f"<li>{inline(lines[i][2:])}</li>")
                i += 1
            out.append("<ul>" + "".join(items) + "</ul>")
        elif line.strip():
            para = []
            while i < len(lines) and lines[i].strip() and not lines[i].startswith(("#", "|", "- ")):
                para.append(lines[i])
                i += 1
            out.append(f"<p>{inline(' '.join(para))}</p>")
        else:
            i += 1
    return "\n".join(out)


def figures(folder: Path) -> str:
    """Every PNG of ``folder``, inline."""
    pngs = sorted(folder.glob("*.png"), key=lambda p: (_FIGURE_ORDER.index(p.stem) if p.stem in _FIGURE_ORDER
                                                      else len(_FIGURE_ORDER), p.name))
    out = []
    for p in pngs:
        data = base64.b64encode(p.read_bytes()).decode("ascii")
        out.append(f'<figure><img alt="{_esc(p.stem)}" src="data:image/png;base64,{data}">'
                   f"<figcaption>{_esc(p.name)}</figcaption></figure>")
    return "\n".join(out) if out else "<p>No figures.</p>"


def validity_list(entries: list[dict[str, Any]]) -> str:
    """The empirical models used outside their range, with where."""
    if not entries:
        return "<p>Every empirical model stayed inside its range of validity.</p>"
    rows = []
    for e in entries:
        where = e.get("where") or {}
        at = ", ".join(f"{k} = {_fmt(v)}" for k, v in where.items()) if isinstance(where, dict) else str(where)
        rng = e.get("range") or ["", ""]
        rows.append([e.get("model", ""), e.get("quantity", ""), e.get("value", ""), f"{_fmt(rng[0])} to {_fmt(rng[1])}",
                     at, e.get("source", "")])
    return ('<p class="warn">These empirical models were used outside their range of validity:</p>'
            + table(["model", "quantity", "value", "range", "where (first)", "source"], rows))


def vehicle_changes(sections: dict[str, dict[str, Any]]) -> str:
    """The vehicle parameters that differ from the packaged vehicle's."""
    from ..vehicle import load_vehicle

    packaged = load_vehicle().as_sections()
    rows = []
    for section, values in sections.items():
        for name, value in values.items():
            base = packaged.get(section, {}).get(name)
            same = (isinstance(base, int | float) and isinstance(value, int | float)
                    and math.isclose(base, value, rel_tol=1e-9, abs_tol=1e-12))
            if base != value and not same:
                rows.append([section, name, base, value])
    if not rows:
        return "<p>The packaged paper vehicle, unchanged.</p>"
    return table(["section", "parameter", "packaged", "this run"], rows)


def command_line(argv: list[str] | None = None) -> str:
    """The command that reproduces the run."""
    args = sys.argv[1:] if argv is None else argv
    return "python -m hepsopt " + " ".join(_quote(a) for a in args)


def _quote(arg: str) -> str:
    return arg if re.fullmatch(r"[A-Za-z0-9_./=:,+-]+", arg) else "'" + arg.replace("'", "'\\''") + "'"


def versions() -> dict[str, str]:
    """The versions of hepsopt, its numerics and Python."""
    import casadi
    import numpy
    import scipy

    from .. import __version__

    return {"hepsopt": __version__, "casadi": casadi.__version__, "numpy": numpy.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


def page(title: str, status: str, ok: bool, sections: list[tuple[str, str]], summary: str = "",
         argv: list[str] | None = None) -> str:
    """The whole page: a header (title, status, command, versions), then the sections (heading, HTML)."""
    args = [a for a in (sys.argv[1:] if argv is None else argv) if not a.startswith("-")]
    if len(args) >= 2 and not title.startswith(f"{args[0]} {args[1]}"):  # the command and its subject, as typed
        title = f"{args[0]} {args[1]}"
    vers = ", ".join(f"{k} {v}" for k, v in versions().items())
    head = (f'<h1>{_esc(title)}</h1><p><span class="status {"ok" if ok else "bad"}">{key("status", status)}</span></p>'
            f'<p class="meta">reproduce: <code>{_esc(command_line(argv))}</code><br>{_esc(vers)}; written '
            f'{time.strftime("%Y-%m-%d %H:%M:%S")}</p>')
    body = [head]
    if summary:
        body.append(f"<h2>Summary</h2><pre>{_esc(summary.rstrip())}</pre>")
    body += [f"<h2>{_esc(h)}</h2>\n{content}" for h, content in sections]
    # the page's own check, for a reader's browser and the tests: every figure decoded, no script or load
    # error, no resource fetched (everything is inline)
    watch = ("<script>window.__errors=0;window.addEventListener('error',function(){window.__errors++;},true);"
             "</script>")
    check = ("<script>window.addEventListener('load',function(){var i=document.images,n=0;for(var k=0;k<i.length;k++)"
             "{if(i[k].complete&&i[k].naturalWidth>0)n++;}var b=document.body;b.setAttribute('data-figures-loaded',"
             "n+'/'+i.length);b.setAttribute('data-errors',window.__errors);b.setAttribute('data-resources',"
             "performance.getEntriesByType('resource').length);});</script>")
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{_esc(title)}</title>'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><style>{_STYLE}</style>{watch}'
            f'</head><body><main>{"".join(body)}</main>{check}</body></html>\n')


def _read_json(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text())


# --- the five kinds ---------------------------------------------------------------------------------
def solve_report(out: Path, summary: str = "", argv: list[str] | None = None) -> Path:
    """``report.html`` of a ``solve`` from its ``solution.json`` and figures."""
    d = _read_json(out / "solution.json")
    v = d.get("verification", {})
    numbers = [
        ["objective", key("objective", d["objective"],
                          f"{d['objective']:.6g} {'s' if d['objective_kind'] == 'time' else 'J'}")],
        ["final time", key("final_time_s", d["final_time_s"], f"{d['final_time_s']:.4f} s")],
        ["battery energy", key("energy_J", d["energy_J"], f"{d['energy_J'] / 1e3:.3f} kJ")],
        ["peak shaft power", key("peak_shaft_power_W", d["peak_shaft_power_W"],
                                 f"{d['peak_shaft_power_W'] / 1e3:.3f} kW")],
        ["final speed", key("final_speed_m_s", d["final_speed_m_s"], f"{d['final_speed_m_s']:.3f} m/s")],
        ["verification (max rel. error)", key("verification.max_rel_error", v.get("max_rel_error"),
                                              f"{v.get('max_rel_error', float('nan')):.2e}")],
        ["collocation error", key("collocation_error", d["collocation_error"], f"{d['collocation_error']:.2e}")],
        ["IPOPT iterations", key("iterations", d["iterations"])],
        ["linear solver", _esc(", ".join(d.get("linear_solver", {}).get("used", [])) + " ("
                               + d.get("linear_solver", {}).get("why", "") + f"); "
                               f"{len(d.get('linear_solver', {}).get('retries', []))} retries")],
    ]
    passes = [[p["pass"], str(p["intervals"]), f"{p['max_error']:.2e}", p["iterations"], p["status"],
               p.get("intervals_over_limits", 0), f"{p.get('regularization', float('nan')):.0e}"]
              for p in d.get("refinement", [])]
    phases = [[p["name"], f"{p['t_start_s']:.4f}", f"{p['duration_s']:.4f}", p["intervals"], p["degree"]]
              for p in d.get("phases", [])]
    prob = d.get("problem", {})
    params = [[k, _fmt(val)] for k, val in (prob.get("parameters") or {}).items()]
    limits = d.get("limits_exceeded") or []
    sections = [
        ("Result", table(["quantity", "value"], numbers, raw=True)),
        ("Phases", table(["phase", "start (s)", "duration (s)", "intervals", "degree"], phases)),
        ("Mesh refinement", table(["pass", "intervals", "max error", "iterations", "status",
                                   "intervals over a limit", "regularisation"], passes)),
        ("Validity of the empirical models", validity_list(d.get("validity", []))),
        ("Limits the model leaves unenforced", "<p>None exceeded.</p>" if not limits else
         table(list(limits[0].keys()), [list(e.values()) for e in limits])),
        ("Problem", f"<p><b>{_esc(prob.get('name', ''))}</b>: objective {_esc(prob.get('objective', ''))}, phases "
                    f"{_esc(', '.join(prob.get('phases', [])))}, model {_esc(d.get('model', ''))}; from "
                    f"<code>{_esc(prob.get('source', ''))}</code></p>" + table(["parameter", "value"], params)),
        ("Vehicle: what differs from the packaged one", vehicle_changes(d.get("vehicle", {}))),
        ("Figures", figures(out)),
    ]
    path = out / "report.html"
    write_text(path, page(f"solve {prob.get('name', '')}", d["status"], d["status"] == "optimal", sections, summary,
                          argv))
    return path


def mission_report(out: Path, summary: str = "", argv: list[str] | None = None) -> Path:
    """``report.html`` of a ``mission`` from its ``mission.json`` and figures."""
    d = _read_json(out / "mission.json")
    numbers = [
        ["fuel", key("fuel_kg", d["fuel_kg"], f"{d['fuel_kg']:.4f} kg ({d['fuel_l']:.3f} l)")],
        ["distance", key("distance_km", d["distance_km"], f"{d['distance_km']:.3f} km")],
        ["duration", key("duration_s", d["duration_s"], f"{d['duration_s']:.0f} s")],
        ["final SOC", key("soc_final", d["soc_final"], f"{d['soc_final']:.4f}")],
        ["SOC range", _esc(f"{d['soc_min']:.4f} to {d['soc_max']:.4f}")],
        ["engine", _esc(f"on {d['engine_on_s']:.0f} s, {d['engine_starts']} start(s)")],
        ["energy balance (rel. error)", key("energy_balance_rel_error", d["energy_balance_rel_error"],
                                            f"{d['energy_balance_rel_error']:.1e}")],
        ["range (full charge and one tank)", _esc("n/a" if d.get("range_km") is None else f"{d['range_km']:.0f} km")],
        ["trace missed", _esc(f"{d['trace_miss']['time_s']:.0f} s, {d['trace_miss']['distance_m']:.1f} m short")],
    ]
    ledger = [["fuel (chemical)", f"{d['fuel_J'] / 1e3:.1f}"], ["generator output", f"{d['generator_J'] / 1e3:.1f}"],
              ["battery drawn (chemical)", f"{d['battery_energy_J'] / 1e3:.1f}"],
              ["traction (at the wheels and hull)", f"{d['traction_energy_J'] / 1e3:.1f}"]]
    ledger += [[f"loss: {k}", f"{val / 1e3:.1f}"] for k, val in d.get("losses_J", {}).items()]
    sections = [("Result", table(["quantity", "value"], numbers, raw=True)),
                ("Energy ledger (kJ)", table(["energy", "kJ"], ledger))]
    if d.get("optimal"):
        o = d["optimal"]
        sections.append(("Optimal EMS", table(["quantity", "value"], [[k, _fmt(val)] for k, val in o.items()])))
    if isinstance(d.get("vehicle"), dict):
        sections.append(("Vehicle: what differs from the packaged one", vehicle_changes(d["vehicle"])))
    sections.append(("Figures", figures(out)))
    path = out / "report.html"
    name = d.get("mission", {}).get("name", "") if isinstance(d.get("mission"), dict) else d.get("mission", "")
    write_text(path, page(f"mission {name} ({d.get('ems', '')} EMS)", "simulated", True, sections, summary, argv))
    return path


def size_report(out: Path, summary: str = "", argv: list[str] | None = None) -> Path:
    """``report.html`` of a motor ``size`` from its ``sizing.json`` and figures."""
    d = _read_json(out / "sizing.json")
    numbers = [["objective", key("objective", d["objective"],
                                 f"{_fmt(d['objective'])} {d.get('objective_unit', '')}")],
               ["motor mass", key("motor_mass_kg", d["motor_mass_kg"], f"{_fmt(d['motor_mass_kg'])} kg")],
               ["IPOPT iterations", key("iterations", d["iterations"])]]
    design = [[n, _fmt(x["value"]), x["unit"], f"{_fmt(x['lower'])} to {_fmt(x['upper'])}", x["at_bound"]]
              for n, x in d.get("design", {}).items()]
    reqs = [[_esc(r["name"]), _esc(r["kind"]), key(f"requirement.{r['name']}", r["value"]),
             "-" if r["limit"] is None else ("&gt;= " if r["sense"] == "min" else "&lt;= ") + _esc(_fmt(r["limit"]))
             + " " + _esc(r["unit"]),
             _esc("-" if r["margin"] is None else f"{100 * r['margin']:.3f} %"), "yes" if r["binding"] else "",
             _esc(r.get("check", ""))] for r in d.get("requirements", [])]
    sections = [("Result", table(["quantity", "value"], numbers, raw=True)),
                ("Design", table(["variable", "value", "unit", "bounds", "at bound"], design)),
                ("Requirements and margins",
                 table(["requirement", "kind", "value", "limit", "margin", "binds", "check"], reqs, raw=True))]
    if d.get("diagnosis"):
        sections.append(("Diagnosis", f"<p>{_esc(d['diagnosis'])}</p>"))
    if d.get("verification"):
        ver = []
        for name, entry in d["verification"].items():
            if isinstance(entry, dict):
                ver += [[name, k, _fmt(v)] for k, v in entry.items()]
            else:
                ver.append([name, "", _fmt(entry)])
        sections.append(("Verification (re-solves and simulations at the sized design)",
                         table(["check", "quantity", "value"], ver)))
    if (out / "design.toml").exists():
        from ..vehicle import load_vehicle

        sections.append(("Vehicle: what the sized design changes in the packaged one",
                         vehicle_changes(load_vehicle(out / "design.toml").as_sections())))
    if d.get("grid_check"):
        grid = [[k, _fmt(v)] for k, v in d["grid_check"].items()]
        sections.append(("Grid check", table(["quantity", "value"], grid)))
    sections.append(("Figures", figures(out)))
    path = out / "report.html"
    write_text(path, page(f"size {d.get('sizing', {}).get('name', '')}", d["status"], d["status"] == "optimal",
                          sections, summary, argv))
    return path


def doe_report(out: Path, summary: str = "", argv: list[str] | None = None) -> Path:
    """``report.html`` of a sweep from its ``summary.md``, ``results.csv`` and maps."""
    import csv

    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    numbers = [["points", key("points", len(rows))]]
    numbers += [[f"status {k}", key(f"count.{k}", v)] for k, v in sorted(counts.items())]
    sections = [("Result", table(["quantity", "value"], numbers, raw=True)),
                ("Sweep summary", markdown((out / "summary.md").read_text())),
                ("Figures", figures(out))]
    path = out / "report.html"
    ok = bool(rows) and all(r["status"] in ("optimal", "simulated", "infeasible") for r in rows)
    write_text(path, page(f"doe {out.name}", "done" if ok else "done, with points without a result", ok, sections,
                          summary, argv))
    return path


def replay_report(out: Path, summary: str = "", argv: list[str] | None = None) -> Path:
    """``report.html`` of a ``replay`` from its ``comparison.md`` and figures."""
    import csv

    with (out / "comparison.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    numbers = [["paper numbers compared", key("compared", len(rows))]]
    sections = [("Result", table(["quantity", "value"], numbers, raw=True)),
                ("Comparison with the paper", markdown((out / "comparison.md").read_text())),
                ("Figures", figures(out))]
    path = out / "report.html"
    write_text(path, page(f"replay {out.name}", "simulated", True, sections, summary, argv))
    return path


def energy_size_report(out: Path, summary: str = "", argv: list[str] | None = None) -> Path:
    """``report.html`` of an energy ``size`` (the battery and generator for a range) from its JSON and figure."""
    d = _read_json(out / "energy_sizing.json")
    answers = []
    for method in ("gradient", "swarm"):
        a = d.get(method)
        if isinstance(a, dict) and "battery_capacity_kwh" in a:
            answers.append([_esc(a.get("method", method)),
                            key(f"{method}.battery_capacity_kwh", a["battery_capacity_kwh"]),
                            key(f"{method}.generator_power_kw", a["generator_power_kw"]),
                            key(f"{method}.objective_kg", a["objective_kg"]), _esc(a.get("status", ""))])
    sections = [("Designs", table(["method", "battery (kWh)", "generator (kW)", "components + fuel (kg)", "status"],
                                  answers, raw=True)),
                ("Verification", f"<pre>{_esc(json.dumps(d.get('verification', {}), indent=1))}</pre>"),
                ("Figures", figures(out))]
    path = out / "report.html"
    write_text(path, page(f"size {d.get('name', '')}", d.get("status", ""), d.get("status") == "optimal", sections,
                          summary, argv))
    return path


REPORTS = {"solve": solve_report, "mission": mission_report, "size": size_report, "doe": doe_report,
           "replay": replay_report, "energy_size": energy_size_report}
