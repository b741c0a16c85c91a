"""Output folders checked before any work: a run never computes for minutes and then fails to write."""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from .errors import InputError


def prepare_output_dir(path: str | Path, flag: str = "--out") -> Path:
    """Create the folder ``path`` if needed and prove it writable (a file is made and removed there).

    Raises :class:`InputError` naming ``flag`` when ``path`` is a file, cannot be created or cannot be
    written to (a read-only folder or file system).
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"{flag} {out}: is a file; give a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{flag} {out}: cannot create the folder ({exc.strerror or exc})") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".hepsopt-write-test-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{flag} {out}: cannot write there ({exc.strerror or exc})") from None
    return out


def prepare_output_file(path: str | Path, flag: str = "--out") -> Path:
    """Check that the file ``path`` can be written: its folder is prepared, and ``path`` is not a folder."""
    out = Path(path)
    if out.is_dir():
        raise InputError(f"{flag} {out}: is a folder; give a file name")
    prepare_output_dir(out.parent, flag)
    if out.exists() and not os.access(out, os.W_OK):
        raise InputError(f"{flag} {out}: the file cannot be written")
    return out


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary name beside ``path`` for the block to write; renamed to ``path`` when the block ends
    well, removed otherwise. A full disk or a file-size limit so never leaves a truncated or empty output;
    an :class:`OSError` comes out naming ``path`` (the command line says "cannot write PATH: why")."""
    final = Path(path)
    tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, final)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror or str(exc), str(final)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


@contextlib.contextmanager
def open_text(path: str | Path, newline: str | None = None) -> Iterator[IO[str]]:
    """``open(path, "w")`` atomically (:func:`atomic_path`), for a CSV writer."""
    with atomic_path(path) as tmp, tmp.open("w", newline=newline) as fh:
        yield fh


def save_figure(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """A matplotlib figure saved to ``path`` atomically (:func:`atomic_path`), its format from the suffix."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=Path(path).suffix.lstrip(".") or "png")
    return Path(path)


def json_number(x: Any) -> Any:
    """``x`` as JSON takes it: a float (numpy's too) as a Python float, NaN and infinities as None (JSON has
    neither); anything else as it is."""
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    return x
