"""Ranges of validity of the empirical models, and the check of a result against them.

Each empirical model states its range beside its formula (``HOLTROP_MENNEN_RANGES`` in
:mod:`~hepsopt.physics.water`, ``PROPELLER_RANGES`` in :mod:`~hepsopt.physics.propeller`,
``SLIPWAY_RANGES`` in :mod:`~hepsopt.physics.slipway`). A phase exposes the quantities those ranges
speak of as outputs named ``valid:<model>:<quantity>``; :func:`assess` reads them off a result's time
series and returns one entry per quantity that left its range, with the worst value and where it
happened. The check travels with the result (a ``validity`` list), never as a print inside physics.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from typing import Any

import numpy as np

from .ranges import PREFIX, Range, outputs

__all__ = ["PREFIX", "Range", "assess", "describe", "excess", "merge", "outputs", "warn", "where_text"]

@functools.cache
def _registry() -> dict[str, Range]:
    from .powertrain import DRIVETRAIN_RANGES
    from .propeller import PROPELLER_RANGES, VENTILATION_RANGES
    from .slipway import SLIPWAY_RANGES
    from .slipway_mesh import MESH_SLIPWAY_RANGES
    from .water import BLUFF_RANGES, HOLTROP_MENNEN_RANGES, TABLE_RANGES

    return {r.output_name: r for r in (*HOLTROP_MENNEN_RANGES, *BLUFF_RANGES, *TABLE_RANGES, *PROPELLER_RANGES,
                                       *SLIPWAY_RANGES, *MESH_SLIPWAY_RANGES, *DRIVETRAIN_RANGES,
                                       *VENTILATION_RANGES)}


def assess(phase: str, series: dict[str, np.ndarray], t: np.ndarray | None = None,
           s: np.ndarray | None = None) -> list[dict[str, Any]]:
    """Validity entries of one phase's time series (outputs by name, SI units).

    Each entry: ``model``, ``quantity``, ``value`` (the worst: farthest outside), ``range`` [low, high],
    ``where`` (the phase and the t (s) and s (m) of the worst value) and the ``source`` of the range.
    """
    registry = _registry()
    entries = []
    for name, values in series.items():
        if not name.startswith(PREFIX):
            continue
        rng = registry[name]
        low, high = rng.low, rng.high
        arr = np.atleast_1d(np.asarray(values, float))
        excess = np.maximum(low - arr, arr - high)
        if arr.size == 0 or not np.any(excess > 1e-9 * max(1.0, abs(high))):
            continue
        i = int(np.nanargmax(excess))
        where = {"phase": phase}
        if t is not None:
            where["t_s"] = float(np.atleast_1d(t)[i])
        if s is not None:
            where["s_m"] = float(np.atleast_1d(s)[i])
        entries.append({"model": rng.model, "quantity": rng.quantity, "value": float(arr[i]),
                        "range": [low, high], "where": where, "source": rng.source})
    return entries


def excess(entry: dict[str, Any]) -> float:
    """How far an entry's value lies outside its range (in the quantity's unit)."""
    low, high = entry["range"]
    return max(low - entry["value"], entry["value"] - high)


def merge(entries: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One entry per (model, quantity): the worst over all the given entries, in first-seen order."""
    best: dict[tuple[str, str], dict[str, Any]] = {}
    for e in entries:
        key = (e["model"], e["quantity"])
        if key not in best or excess(e) > excess(best[key]):
            best[key] = e
    return list(best.values())


def where_text(entry: dict[str, Any]) -> str:
    """Where the worst value was: ``water, t = 3.2 s, s = -4.1 m`` (the replay case instead of the phase)."""
    w = entry["where"]
    units = {"t_s": ("t", "s"), "s_m": ("s", "m")}
    at = [w.get("case", w["phase"])]
    at += [f"{units[k][0]} = {v:.3g} {units[k][1]}" for k, v in w.items() if k in units]
    return ", ".join(at)


def describe(entry: dict[str, Any]) -> str:
    """One line: ``holtrop_mennen Fn = 0.62 outside [0, 0.45] (water, t = 3.2 s, s = -4.1 m)``."""
    low, high = entry["range"]
    return (f"{entry['model']} {entry['quantity']} = {entry['value']:.3g} outside [{low:g}, {high:g}] "
            f"({where_text(entry)})")


def warn(entries: Iterable[dict[str, Any]], stream: Any = None) -> int:
    """Print one ``warning:`` line per (model, quantity) to ``stream`` (default stderr); returns the count."""
    import sys

    stream = sys.stderr if stream is None else stream
    merged = merge(entries)
    for e in merged:
        print(f"hepsopt: warning: {describe(e)}: the model is used outside its range of validity", file=stream)
    return len(merged)
