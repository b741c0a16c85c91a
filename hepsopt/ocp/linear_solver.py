"""The linear solver IPOPT factorises its KKT systems with.

The default is **MUMPS** as CasADi's IPOPT ships it: a multifrontal symmetric-indefinite solver with
threshold pivoting, whose stability and inertia IPOPT's line search and regularisation rely on.

hepsopt also has its own sparse LDL^T (``kkt_ldl.c``, built at install as ``hepsopt/ocp/_kkt_ldl*.so``)
behind the MA27 calling sequence, which IPOPT loads at run time (options ``linear_solver = ma27``,
``hsllib`` = that library): ``HEPSOPT_LINEAR_SOLVER=ldl`` selects it. It is **experimental**: it
factorises about ten times faster than MUMPS on these KKT systems, but it pivots 1x1 in an order
fixed at the first matrix of a solve, with no threshold test and no 2x2 pivots, so it can report a
nonsingular matrix singular and lose accuracy where MUMPS does not (a solve that fails on it is
solved again on MUMPS, :func:`hepsopt.ocp.ipopt.run_ipopt`). A problem's own ``linear_solver``
option (``[solver]`` in its TOML) names any solver IPOPT has, and wins over both.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..errors import InputError

#: the environment variable that chooses the solver: ``mumps`` (the default) or ``ldl`` (experimental)
ENV = "HEPSOPT_LINEAR_SOLVER"
#: the choices of :data:`ENV`
CHOICES = ("mumps", "ldl")


@lru_cache(maxsize=1)
def library() -> Path | None:
    """The built KKT solver library (this interpreter's build first: an editable install for several
    Pythons holds one each), or None when the install could not build it."""
    from importlib.machinery import EXTENSION_SUFFIXES

    here = Path(__file__).parent
    for suffix in EXTENSION_SUFFIXES:
        if (here / f"_kkt_ldl{suffix}").exists():
            return here / f"_kkt_ldl{suffix}"
    found = sorted(here.glob("_kkt_ldl*.so"))
    return found[0] if found else None


def requested() -> str:
    """What :data:`ENV` asks for: ``mumps`` (also when unset) or ``ldl``."""
    wanted = os.environ.get(ENV, "mumps").strip().lower() or "mumps"
    if wanted not in CHOICES:
        raise InputError(f"{ENV}={wanted!r}: allowed mumps (the default) or ldl (experimental)")
    return wanted


def choice() -> str:
    """The solver in use: ``mumps``, or ``ldl`` where it is asked for and was built."""
    return "ldl" if requested() == "ldl" and library() is not None else "mumps"


def reason() -> str:
    """Why :func:`choice` is what it is, in one line (recorded with every solve)."""
    if requested() == "mumps":
        return "MUMPS (the default)"
    if library() is None:
        return f"MUMPS: {ENV}=ldl, but hepsopt's KKT solver was not built at install (no C compiler)"
    return f"hepsopt's LDL^T ({ENV}=ldl, experimental), retried on MUMPS where it fails"


def serves(ipopt_options: dict[str, Any]) -> bool:
    """Whether hepsopt's solver factorises for IPOPT options ``ipopt_options``: it is the :func:`choice`
    and they name no ``linear_solver`` of their own."""
    return "linear_solver" not in ipopt_options and choice() == "ldl"


def name_for(ipopt_options: dict[str, Any]) -> str:
    """The solver an IPOPT instance with ``ipopt_options`` factorises with: ``ldl`` (hepsopt's, loaded
    as ``ma27``), or IPOPT's own name (``mumps`` by default)."""
    if ipopt_options.get("linear_solver") == "ma27" and "kkt_ldl" in Path(str(ipopt_options.get("hsllib", ""))).name:
        return "ldl"
    return str(ipopt_options.get("linear_solver", "mumps"))


def ipopt_options() -> dict[str, Any]:
    """IPOPT options for :func:`choice` (none for MUMPS, IPOPT's default)."""
    if choice() == "mumps":
        return {}
    return {"linear_solver": "ma27", "hsllib": str(library())}


def record(attempts_by_pass: list[list[dict[str, Any]]]) -> dict[str, Any]:
    """What a solve records of its linear solvers: the configured one and why (:func:`reason`), the
    solvers its IPOPT attempts used, how many attempts there were, and each retry (a MUMPS fallback, an
    unscaled or cold restart) with its pass, solver, status, iterations and cause.
    ``attempts_by_pass``: the attempts (:func:`hepsopt.ocp.ipopt.attempt_record`) of each NLP solve."""
    attempts = [{"pass": i, **a} for i, lst in enumerate(attempts_by_pass) for a in lst]
    return {"configured": choice(), "why": reason(),
            "used": sorted({str(a["linear_solver"]) for a in attempts}),
            "attempts": len(attempts), "retries": [a for a in attempts if a.get("reason") != "first"]}


def notice() -> str | None:
    """A line for the user about the native parts this install lacks, or None: every run where
    ``ldl`` is asked for but was not built; once per machine (a marker in hepsopt's cache folder) where
    there is no C compiler, so that the kernel cache is off."""
    if requested() == "ldl" and library() is None:
        return f"note: {reason()}"
    from .toolchain import cache_root, compiler, kernel_cache_off

    if compiler() is not None or kernel_cache_off():
        return None
    marker = cache_root() / "no-compiler-noticed"
    if marker.exists():
        return None
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text("the no-compiler note was shown\n")
    except OSError:
        pass
    return ("note: no C compiler ($CC, cc or gcc): IPOPT factorises with MUMPS, and the kernel cache is off, so "
            "the NLP's derivatives run in CasADi's SX machine (3-4x slower than compiled); install a C compiler "
            "to turn it on (said once)")
