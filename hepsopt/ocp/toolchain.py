"""What this machine gives hepsopt's native parts: the C compiler and the cache folder (no CasADi
import, so the command line can ask before it loads the solver)."""

from __future__ import annotations

import functools
import os
import shutil
from pathlib import Path


@functools.lru_cache(maxsize=1)
def compiler() -> str | None:
    """The C compiler (``$CC``, ``cc`` or ``gcc``), looked up once; None when there is none."""
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def cache_root() -> Path:
    """hepsopt's cache folder (``$HEPSOPT_CACHE_DIR``, else ``$XDG_CACHE_HOME/hepsopt`` or ``~/.cache/hepsopt``)."""
    return Path(os.environ.get("HEPSOPT_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "hepsopt"))


def kernel_cache_off() -> bool:
    """Whether ``HEPSOPT_KERNEL_CACHE`` turns the kernel cache off."""
    return os.environ.get("HEPSOPT_KERNEL_CACHE", "on").strip().lower() in ("off", "0", "no", "false")
