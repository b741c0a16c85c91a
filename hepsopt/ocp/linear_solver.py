"""The linear solver IPOPT factorises its KKT systems with.

hepsopt ships its own sparse LDL^T (``kkt_ldl.c``, built at install as ``hepsopt/ocp/_kkt_ldl*.so``)
behind the MA27 calling sequence, which IPOPT loads at run time (options ``linear_solver = ma27``,
``hsllib`` = that library). On IPOPT's KKT systems here it factorises about ten times faster than
the MUMPS casadi ships (0.25 ms against 2.3 ms on ``paper_transition``'s refined mesh), which halves
IPOPT's time. ``HEPSOPT_LINEAR_SOLVER=mumps`` (or a problem's own ``linear_solver`` option) selects
MUMPS; so does a missing library (no C compiler at install).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..errors import InputError

#: the environment variable that chooses the solver: ``ldl`` (the default) or ``mumps``
ENV = "HEPSOPT_LINEAR_SOLVER"


@lru_cache(maxsize=1)
def library() -> Path | None:
    """The built KKT solver library, or None when the install could not build it."""
    found = sorted(Path(__file__).parent.glob("_kkt_ldl*.so"))
    return found[0] if found else None


def choice() -> str:
    """The solver in use: ``ldl`` or ``mumps`` (see the module's text)."""
    wanted = os.environ.get(ENV, "ldl").strip().lower() or "ldl"
    if wanted not in ("ldl", "mumps"):
        raise InputError(f"{ENV}={wanted!r}: allowed ldl or mumps")
    return "ldl" if wanted == "ldl" and library() is not None else "mumps"


def serves(ipopt_options: dict[str, Any]) -> bool:
    """Whether hepsopt's solver factorises for IPOPT options ``ipopt_options``: it is the :func:`choice`
    and they name no ``linear_solver`` of their own."""
    return "linear_solver" not in ipopt_options and choice() == "ldl"


def ipopt_options() -> dict[str, Any]:
    """IPOPT options for :func:`choice` (none for MUMPS, IPOPT's default)."""
    if choice() == "mumps":
        return {}
    return {"linear_solver": "ma27", "hsllib": str(library())}
