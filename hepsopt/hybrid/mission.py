"""A mission as a TOML file: segments (speed cycles, water crossings, egresses, rests), repeats, an EMS."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from .bus import EMS
from .powertrain import CYCLES, Powertrain, load_cycle

#: a segment's kind -> (its required keys, its optional ones)
SEGMENT_KEYS = {"cycle": ({"cycle"}, {"repeats"}), "water": ({"distance_km", "speed_kmh"}, set()),
                "idle": ({"duration_s"}, set()), "egress": ({"problem"}, {"law"})}
EGRESS_LAWS = ("envelope", "optimal")


@dataclass(frozen=True)
class Mission:
    """A validated mission: segments in order, repeated."""

    name: str
    description: str
    source: str
    vehicle_path: str | None
    model: str
    ems: str
    repeats: int
    segments: tuple[dict[str, Any], ...]


def load_mission(name_or_path: str) -> Mission:
    """Load a mission TOML (``kind = "mission"``) by name or path; one-line errors naming the field."""
    from ..physics.options import model_options
    from ..problems import read_problem_file

    path, data, where = read_problem_file(name_or_path, "mission", {"kind", "name", "description", "vehicle",
                                                                     "model", "ems", "repeats", "segments"})
    model = str(data.get("model", "consistent"))
    model_options(model)
    ems = data.get("ems", "thermostat")
    if ems not in EMS:
        raise InputError(f"{where}: ems = {ems!r}: allowed {', '.join(EMS)}")
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 1000:
        raise InputError(f"{where}: repeats = {repeats!r}: allowed an integer 1 to 1000")
    segs = data.get("segments", [])
    if not isinstance(segs, list) or not segs:
        raise InputError(f"{where}: [[segments]] must list at least one segment")
    out = []
    for i, seg in enumerate(segs):
        kind = seg.get("kind") if isinstance(seg, dict) else None
        if kind not in SEGMENT_KEYS:
            raise InputError(f"{where}: segment {i + 1}: kind = {kind!r}: allowed {', '.join(SEGMENT_KEYS)}")
        need, optional = SEGMENT_KEYS[kind]
        extra = set(seg) - need - optional - {"kind"}
        if extra or not need <= set(seg):
            raise InputError(f"{where}: segment {i + 1} ({kind}) needs {', '.join(sorted(need))}"
                             + (f" (optional: {', '.join(sorted(optional))})" if optional else "")
                             + (f"; unknown {', '.join(sorted(extra))}" if extra else ""))
        for key, lo, hi in (("distance_km", 0.001, 1000.0), ("speed_kmh", 0.1, 30.0), ("duration_s", 0.001, 1e6)):
            if key in seg and (isinstance(seg[key], bool) or not isinstance(seg[key], int | float)
                               or not lo <= seg[key] <= hi):
                raise InputError(f"{where}: segment {i + 1}: {key} = {seg[key]!r}: allowed {lo:g} to {hi:g}")
        if kind == "egress":
            from ..problems import find_problem

            law = seg.get("law", "envelope")
            if law not in EGRESS_LAWS:
                raise InputError(f"{where}: segment {i + 1}: law = {law!r}: allowed {', '.join(EGRESS_LAWS)}")
            prob = str(seg["problem"])
            local = (path.parent / prob).resolve()
            seg = {**seg, "problem": str(local) if local.is_file() else prob}
            find_problem(seg["problem"], "egress")
        if kind == "cycle":
            cyc = str(seg["cycle"])
            if cyc not in CYCLES and not cyc.endswith(".csv"):
                raise InputError(f"{where}: segment {i + 1}: cycle = {cyc!r}: allowed {', '.join(CYCLES)} or a CSV")
            seg = {**seg, "cycle": cyc if cyc in CYCLES else str((path.parent / cyc).resolve())}
            load_cycle(seg["cycle"])
        out.append(dict(seg))
    vehicle = data.get("vehicle", "paper")
    return Mission(name=str(data.get("name", path.stem)), description=str(data.get("description", "")), source=where,
                   vehicle_path=None if vehicle == "paper" else str((path.parent / str(vehicle)).resolve()),
                   model=model, ems=str(ems), repeats=int(repeats), segments=tuple(out))


def drive_mission(mission: Mission, pt: Powertrain) -> Powertrain:
    """Step a powertrain through a mission's segments, repeats included; returns it."""
    for _ in range(mission.repeats):
        for seg in mission.segments:
            if seg["kind"] == "cycle":
                t, v = load_cycle(seg["cycle"])
                for _ in range(int(seg.get("repeats", 1))):
                    pt.drive_cycle(t, v)
            elif seg["kind"] == "egress":
                pt.egress(seg["problem"], seg.get("law", "envelope"))
            elif seg["kind"] == "water":
                pt.cross_water(float(seg["distance_km"]) * 1e3, float(seg["speed_kmh"]) / 3.6)
            else:
                remaining = float(seg["duration_s"])
                while remaining > 1e-9:
                    step = min(1.0, remaining)
                    pt.idle_step(step)
                    remaining -= step
    return pt
