"""Output folders checked before any work: a run never computes for minutes and then fails to write."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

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
