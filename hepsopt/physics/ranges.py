"""The range of validity of an empirical model, stated beside its formula: :class:`Range` and the outputs that
carry its quantities. A leaf module: the models import it, and :mod:`hepsopt.physics.validity` reads their ranges
without being imported back."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

PREFIX = "valid:"


@dataclass(frozen=True)
class Range:
    """The range [low, high] of one quantity inside which an empirical ``model`` was fitted or holds."""

    model: str
    quantity: str
    low: float
    high: float
    source: str

    @property
    def output_name(self) -> str:
        """The name of the output that carries the quantity: ``valid:<model>:<quantity>``."""
        return f"{PREFIX}{self.model}:{self.quantity}"


def outputs(ranges: Iterable[Range], values: dict[str, Any]) -> dict[str, Any]:
    """``{range.output_name: values[range.quantity]}`` for the ranges whose quantity is in ``values``."""
    return {r.output_name: values[r.quantity] for r in ranges if r.quantity in values}
