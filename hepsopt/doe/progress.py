"""The progress line of a sweep on stderr."""

from __future__ import annotations

import os
import sys
import time
from typing import Any


class Progress:
    """A progress line on stderr: tasks done, those without a result, rate and time left."""

    def __init__(self, total: int, already: int, stream: Any = None, noun: str = "points",
                 bad: str = "not solved"):
        self.total, self.already = total, already
        self.noun, self.bad = noun, bad
        self.done, self.failed = 0, 0
        self.t0 = time.perf_counter()
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0

    def update(self, ok: bool) -> None:
        """Count one finished task and redraw (at most 5 times a second, or every 10 % off a terminal)."""
        self.done += 1
        self.failed += not ok
        now = time.perf_counter()
        todo = self.total - self.already
        step = max(1, todo // 10)
        if self.done == todo or (self.tty and now - self._last > 0.2) or (not self.tty and self.done % step == 0):
            self._last = now
            rate = self.done / max(now - self.t0, 1e-9)
            left = (todo - self.done) / rate if rate > 0 else float("inf")
            width = 30
            filled = int(width * (self.already + self.done) / max(self.total, 1))
            line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.already + self.done}/{self.total} {self.noun}, "
                    f"{self.failed} {self.bad}, {rate:.2f}/s, {left:.0f} s left")
            try:
                self.stream.write(("\r" + line) if self.tty else line + "\n")
                if self.tty and self.done == todo:
                    self.stream.write("\n")
                self.stream.flush()
            except (BrokenPipeError, ValueError):  # a closed terminal or pipe: the run goes on without a bar
                self.tty, self.stream = False, open(os.devnull, "w")  # noqa: SIM115
