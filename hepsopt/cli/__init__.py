"""Command line: a thin shell over the library. ``python -m hepsopt --help``.

:mod:`~hepsopt.cli.parser` (the flags), :mod:`~hepsopt.cli.commands` and :mod:`~hepsopt.cli.size` (what each command
does); here the entry point, its exit codes and the run's ``report.html``.

Exit codes: 0 done; 2 bad input (a flag, a file, a parameter out of range, an output that cannot be
written); 3 infeasible (the binding limit is named); 4 the solver failed; 130 interrupted (Ctrl-C:
what was finished is kept); 141 the output pipe was closed (``hepsopt list | head``); 1 with a
traceback is a bug.
"""

from __future__ import annotations

import argparse
import io
import os
import sqlite3
import sys

from ..errors import HepsoptError
from .parser import build_parser

__all__ = ["build_parser", "main"]


class _Tee(io.StringIO):
    """stdout, also kept (the terminal summary goes into ``report.html``)."""

    def __enter__(self) -> _Tee:
        self._stdout = sys.stdout
        sys.stdout = self
        return self

    def __exit__(self, *exc: object) -> None:
        sys.stdout = self._stdout

    def write(self, text: str) -> int:
        self._stdout.write(text)
        return super().write(text)

    def flush(self) -> None:
        self._stdout.flush()


def _write_report(args: argparse.Namespace, printed: str, argv: list[str] | None) -> None:
    """``report.html`` of the command that just finished (:mod:`hepsopt.reports.html`), unless ``--no-report``."""
    target = getattr(args, "report_target", None)
    if target is None or getattr(args, "no_report", False):
        return
    from ..reports.html import REPORTS

    kind, out = target
    path = REPORTS[kind](out, printed, sys.argv[1:] if argv is None else list(argv))
    print(f"wrote {path}")


def main(argv: list[str] | None = None) -> int:
    """Entry point; known failures print one line to stderr and return their exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from .. import interrupt

    interrupt.handle_sigterm()  # SIGTERM stops like Ctrl-C: what is finished is kept (exit 143)
    try:
        from ..ocp import linear_solver

        said = linear_solver.notice()
        if said:
            print(f"hepsopt: {said}", file=sys.stderr)
        with _Tee() as printed:
            code = int(args.func(args))
        _write_report(args, printed.getvalue(), argv)
        sys.stdout.flush()  # inside the try: a reader gone away shows here, not at the exit
        return code
    except HepsoptError as exc:
        print(f"hepsopt: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except interrupt.Terminated:
        print("hepsopt: terminated (SIGTERM): what was finished is kept", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("hepsopt: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`hepsopt list | head`): stop quietly; point stdout at /dev/null so that
        # Python's flush at exit does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (OSError, sqlite3.Error) as exc:
        # writing an output failed after the checks (a full disk, a folder removed meanwhile)
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"hepsopt: error: cannot write{where}: {getattr(exc, 'strerror', None) or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
