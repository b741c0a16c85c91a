"""A solution's figures drawn by child processes that import matplotlib while the solve runs.

Importing matplotlib and drawing ``solve``'s five figures takes about 1.5 s on one core, as long as
the solve itself. :class:`FigurePool` forks a child when it opens (POSIX only), before the solve;
the child imports :mod:`hepsopt.egress.plots` on the second core while the parent solves, then waits. When
the solution is there, :meth:`FigurePool.draw` sends it the outputs; the child forks a sibling that
already has matplotlib loaded, and the two draw their share of :data:`hepsopt.egress.plots.SOLUTION_FIGURES`
in parallel. The figures are the same files the serial path writes. Where ``fork`` is missing, or a
child fails, the parent draws them itself; closing the pool (also on an error or Ctrl-C) ends the
children. :meth:`FigurePool.submit` hands the job over as soon as the outputs exist (``solve`` does so
before its verification and before writing ``solution.json``) and :meth:`FigurePool.collect` waits.
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import sys
import threading
import time
from pathlib import Path
from types import TracebackType
from typing import Any

#: the figures of :data:`hepsopt.egress.plots.SOLUTION_FIGURES` each of the two drawing processes takes (by
#: measured drawing time, about equal halves)
SHARES = ((1, 0), (2, 3, 4))


def _send(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    os.write(fd, struct.pack("<Q", len(data)))
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _receive(fd: int, timeout_s: float | None = None) -> Any:
    """The next object on ``fd``; None at its end or after ``timeout_s``."""
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    head = _read_exactly(fd, 8, deadline)
    if head is None:
        return None
    (size,) = struct.unpack("<Q", head)
    body = _read_exactly(fd, size, deadline)
    return None if body is None else pickle.loads(body)


def _read_exactly(fd: int, size: int, deadline: float | None) -> bytes | None:
    chunks, left = [], size
    while left:
        if deadline is not None and not select.select([fd], [], [], max(deadline - time.monotonic(), 0.0))[0]:
            return None
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def _draw(job: dict[str, Any], share: tuple[int, ...]) -> list[tuple[int, str]]:
    """Draw the figures ``share``: (figure index, path) of each file written."""
    from ..egress.plots import plot_solution

    return [(i, str(p)) for i in share
            for p in plot_solution(job["outputs"], job["phases"], Path(job["out"]), job["title"], figures=[i])]


def _child(jobs: int, results: int) -> None:
    """The drawing process: import matplotlib, wait for a job, draw one share and let a forked sibling
    draw the other; report every path (or the first error) to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what an interrupt ends
    try:
        from .. import figures
        from ..egress import plots  # noqa: F401 (loaded here while the parent solves)

        figures.warm_up()  # fonts and the renderer loaded while the parent still solves
        job = _receive(jobs)
        if job is None:
            return
        read_end, write_end = os.pipe()
        sibling = os.fork()
        if sibling == 0:
            os.close(read_end)
            try:
                _send(write_end, {"paths": _draw(job, SHARES[1])})
            except BaseException as exc:  # noqa: BLE001 (reported to the parent, never raised here)
                _send(write_end, {"error": f"{type(exc).__name__}: {exc}"})
            os._exit(0)
        os.close(write_end)
        try:
            mine: dict[str, Any] = {"paths": _draw(job, SHARES[0])}
        except BaseException as exc:  # noqa: BLE001
            mine = {"error": f"{type(exc).__name__}: {exc}"}
        theirs = _receive(read_end) or {"error": "the second drawing process ended without a result"}
        os.waitpid(sibling, 0)
        error = mine.get("error") or theirs.get("error")
        _send(results, {"error": error} if error else {"paths": mine["paths"] + theirs["paths"]})
    except BaseException as exc:  # noqa: BLE001
        try:
            _send(results, {"error": f"{type(exc).__name__}: {exc}"})
        except OSError:
            pass


class FigurePool:
    """Draws :func:`hepsopt.egress.plots.plot_solution`'s figures in two processes forked before the solve.

    Use as a context manager around the solve: ``with FigurePool() as pool: ...; pool.draw(...)``.
    ``parallel=False``, no ``os.fork``, one core, or other threads running in this process (a fork
    would copy their locks) draw in this process; so does a child that has not answered within
    ``timeout_s``."""

    def __init__(self, parallel: bool = True, timeout_s: float = 120.0):
        self.pid: int | None = None
        self.timeout_s = timeout_s
        self._job: dict[str, Any] | None = None
        self._jobs = self._results = -1
        if parallel and hasattr(os, "fork") and (os.cpu_count() or 1) > 1 and threading.active_count() == 1:
            jobs_r, jobs_w = os.pipe()
            res_r, res_w = os.pipe()
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                os.close(jobs_w)
                os.close(res_r)
                try:
                    _child(jobs_r, res_w)
                finally:
                    os._exit(0)
            os.close(jobs_r)
            os.close(res_w)
            self.pid, self._jobs, self._results = pid, jobs_w, res_r

    def __enter__(self) -> FigurePool:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def submit(self, outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> None:
        """Hand the children the figures to draw in ``out`` (at once: this process goes on with its own
        work, the verification and ``solution.json``, while they draw); :meth:`collect` waits for them."""
        self._job = {"outputs": outputs, "phases": tuple(phase_names), "out": str(out), "title": title}
        if self.pid is not None:
            try:
                _send(self._jobs, self._job)
            except OSError:
                self.close()

    def collect(self) -> list[Path]:
        """Every figure of the :meth:`submit` job, drawn by the children, or here if they are not there
        or did not answer within ``timeout_s``."""
        job = self._job
        if job is None:
            raise RuntimeError("collect() before submit()")
        if self.pid is not None:
            try:
                reply = _receive(self._results, self.timeout_s)
            except OSError:
                reply = None
            self.close()
            if reply is not None and "paths" in reply:
                return [Path(p) for _, p in sorted(reply["paths"])]
        from ..egress.plots import plot_solution

        return plot_solution(job["outputs"], job["phases"], Path(job["out"]), job["title"])

    def draw(self, outputs: list[dict], phase_names: tuple[str, ...], out: Path, title: str) -> list[Path]:
        """Every solution figure in ``out``: by the children if they are there, else here."""
        self.submit(outputs, phase_names, out, title)
        return self.collect()

    def close(self) -> None:
        """End the children (idle ones exit on the closed pipe; busy ones are terminated)."""
        if self.pid is None:
            return
        for fd in (self._jobs, self._results):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            done, _ = os.waitpid(self.pid, os.WNOHANG)
            if done == 0:
                os.kill(self.pid, signal.SIGTERM)
                os.waitpid(self.pid, 0)
        except (ChildProcessError, ProcessLookupError):
            pass
        self.pid = None

