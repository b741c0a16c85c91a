"""Ctrl-C through compiled solvers.

CasADi checks for a pending SIGINT while IPOPT iterates, but turns it into an IPOPT return status
(``NonIpopt_Exception_Thrown``): the interrupt is swallowed and the solve looks like a failure.
:func:`guard` remembers every SIGINT that arrives while its block runs and raises
:class:`KeyboardInterrupt` when the block ends, whatever the block made of it, so an interrupt is
never recorded as a failed solve.
"""

from __future__ import annotations

import os
import signal
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class Terminated(KeyboardInterrupt):
    """A SIGTERM, once :func:`handle_sigterm` is installed: handled wherever Ctrl-C is (the work stops, what
    is finished is kept, the workers are stopped), and reported with exit code 143."""


#: the signals received by hepsopt's handlers in this process (SIGINT by a guard, SIGTERM), in order
received: list[int] = []


def _raise_for(signum: int) -> None:
    received.append(signum)
    raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def handle_sigterm() -> None:
    """Make SIGTERM raise :class:`Terminated` in the main thread (the command line installs it; a library
    caller keeps Python's default)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, lambda signum, frame: _raise_for(signum))


def terminated() -> bool:
    """Whether the last signal hepsopt's handlers received was a SIGTERM."""
    return bool(received) and received[-1] == signal.SIGTERM


@contextmanager
def guard() -> Iterator[None]:
    """Re-raise as :class:`KeyboardInterrupt` any SIGINT received inside the block (and as
    :class:`Terminated` a SIGTERM, where :func:`handle_sigterm` is installed), whatever a compiled solver
    made of it.

    A no-op outside the main thread (Python delivers signals there only) and where SIGINT is ignored
    (a sweep's worker processes, which the parent stops itself).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous in (signal.SIG_IGN, None):
        yield
        return
    previous_term = signal.getsignal(signal.SIGTERM)
    watch_term = previous_term not in (signal.SIG_IGN, signal.SIG_DFL, None)
    hit: list[int] = []
    _pending.append(hit)

    def handler(signum: int, frame: Any) -> None:
        hit.append(signum)
        _raise_for(signum)

    def again() -> KeyboardInterrupt:
        return Terminated() if signal.SIGTERM in hit else KeyboardInterrupt()

    signal.signal(signal.SIGINT, handler)
    if watch_term:
        signal.signal(signal.SIGTERM, handler)
    previous_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        # the handler's KeyboardInterrupt raised inside a C-API call that swallows it (Python 3.13 reports
        # those, e.g. from CasADi's typemaps, as "Exception ignored in PyObject_HasAttrString()"): the
        # signal is in `hit` and raised when the block ends, so nothing is lost by not printing it
        if not (hit and isinstance(info.exc_value, KeyboardInterrupt)):
            previous_hook(info)

    sys.unraisablehook = unraisable
    try:
        yield
    except BaseException:
        if hit:
            raise again() from None
        raise
    finally:
        sys.unraisablehook = previous_hook
        signal.signal(signal.SIGINT, previous)
        if watch_term:
            signal.signal(signal.SIGTERM, previous_term)
        _pending.remove(hit)
    if hit:
        raise again()


@contextmanager
def quiet_solver_warning() -> Iterator[None]:
    """Drop CasADi's warning that IPOPT was interrupted (``CasADi - ... WARNING("KeyboardInterruptException")``,
    written by its C++ code to file descriptor 2) from what the block writes to stderr: the interrupt is
    reported once, by the command line (``hepsopt: interrupted``). Everything else the block writes to
    stderr is written after it, in order. A no-op outside the main thread (file descriptor 2 is the
    process's) and where stderr has no descriptor."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        sys.stderr.flush()
        capture = tempfile.TemporaryFile()  # no room for it (a full /tmp): the block runs uncaptured
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        saved = os.dup(2)
    except OSError:
        capture.close()
        yield
        return
    os.dup2(capture.fileno(), 2)
    try:
        yield
    finally:
        try:
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        os.dup2(saved, 2)
        os.close(saved)
        capture.seek(0)
        kept = [line for line in capture.read().splitlines(keepends=True) if b"KeyboardInterruptException" not in line]
        capture.close()
        if kept:
            os.write(2, b"".join(kept))


#: the signals each open :func:`guard` has received (innermost last)
_pending: list[list[int]] = []


def check() -> None:
    """Raise :class:`KeyboardInterrupt` now if a :func:`guard` has received a SIGINT that a compiled
    solver swallowed: called after each IPOPT solve, so a Ctrl-C stops a solve at the end of the NLP solve
    it arrived in, not after every remaining mesh pass (IPOPT does not always stop on it: with hepsopt's
    KKT solver a Ctrl-C in the first pass of ``min_time_egress`` ended that pass as
    ``Solved_To_Acceptable_Level`` and the solve went on for 1.7 s)."""
    for hit in _pending:
        if hit:
            raise Terminated if signal.SIGTERM in hit else KeyboardInterrupt


def ignore_in_worker() -> None:
    """Process-pool initializer: the worker ignores SIGINT; the parent decides and terminates it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
