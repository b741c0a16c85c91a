"""The sweep's SQLite store: configuration, one row per point, one per boundary bisection."""

from __future__ import annotations

import contextlib
import json
import math
import os
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import InputError
from .point import METRICS, PointResult


class Store:
    """SQLite in the output folder (``doe.sqlite``): the sweep's configuration and one row per point,
    written and committed as soon as the point is finished."""

    def __init__(self, path: str | Path, readonly: bool = False):
        """Open (or create) the store; ``readonly``: open an existing one for reading only (a sweep in a
        folder the user cannot write to can still be reported). An unusable file is an
        :class:`InputError`."""
        self.path = Path(path)
        self.readonly = readonly
        try:
            if readonly:
                # a finished sweep in a read-only folder: SQLite cannot make its WAL index there, so read the
                # file as immutable (nothing writes to it)
                flags = "mode=ro" + ("" if os.access(self.path.parent, os.W_OK) else "&immutable=1")
                self.db = sqlite3.connect(f"{self.path.resolve().as_uri()}?{flags}", uri=True)
                self.db.execute("SELECT count(*) FROM points")
                return
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path)
            self._create()
        except (sqlite3.Error, OSError) as exc:
            damaged = isinstance(exc, sqlite3.DatabaseError) and not isinstance(exc, sqlite3.OperationalError)
            if damaged and self.path.exists():
                raise InputError(f"{self.path}: cannot read the sweep database ({exc}): move it away or use another "
                                 "--out") from None
            raise InputError(f"{self.path}: cannot {'read' if readonly else 'write'} the sweep database ({exc})"
                             ) from None

    def _create(self) -> None:
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
        cols = ", ".join(f"{m} REAL" for m in METRICS)
        self.db.execute(f"CREATE TABLE IF NOT EXISTS points (key TEXT PRIMARY KEY, seq INTEGER, inputs TEXT, "
                        f"status TEXT, message TEXT, {cols}, worker TEXT, finished_at REAL)")
        columns = {r[1] for r in self.db.execute("PRAGMA table_info(points)")}
        for column in ("validity", "solver"):  # columns added after the first stores
            if column not in columns:
                self.db.execute(f"ALTER TABLE points ADD COLUMN {column} TEXT")
        self.db.execute("CREATE TABLE IF NOT EXISTS boundary (key TEXT PRIMARY KEY, slipway_angle_deg REAL, "
                        "group_value REAL, friction_min REAL, status TEXT, evaluations INTEGER)")
        self.db.commit()

    def meta(self) -> dict[str, Any]:
        """The stored configuration (empty for a new store)."""
        return {k: json.loads(v) for k, v in self.db.execute("SELECT key, value FROM meta")}

    def set_meta(self, values: dict[str, Any]) -> None:
        """Record configuration values."""
        self.db.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)",
                            [(k, json.dumps(v, default=str)) for k, v in values.items()])
        self.db.commit()

    def done_keys(self, again: tuple[str, ...] = ()) -> set[str]:
        """Keys of the points already recorded, less those whose status is in ``again``."""
        return {r[0] for r in self.db.execute("SELECT key, status FROM points") if r[1] not in again}

    def add(self, result: PointResult, seq: int) -> None:
        """Record one point (and commit)."""
        values = [result.metrics.get(m) for m in METRICS]
        names = ("key", "seq", "inputs", "status", "message", *METRICS, "worker", "finished_at", "validity", "solver")
        self.db.execute(f"INSERT OR REPLACE INTO points ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})",
                        [result.key, seq, json.dumps(result.inputs), result.status, result.message,
                         *[None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)
                           for v in values], result.worker, time.time(), json.dumps(result.validity),
                         json.dumps(result.solver)])
        self.db.commit()

    def rows(self) -> list[dict[str, Any]]:
        """Every point as a dict: inputs by name, status, message, metrics, worker."""
        cur = self.db.execute("SELECT * FROM points ORDER BY seq")
        names = [d[0] for d in cur.description]
        out = []
        for row in cur:
            r = dict(zip(names, row, strict=True))
            r.update(json.loads(r.pop("inputs")))
            r["validity"] = json.loads(r["validity"]) if r.get("validity") else []
            r["solver"] = json.loads(r["solver"]) if r.get("solver") else {}
            out.append(r)
        return out

    def add_boundary(self, row: dict[str, Any]) -> None:
        """Record one bisection of the feasibility boundary (and commit)."""
        self.db.execute("INSERT OR REPLACE INTO boundary VALUES (?, ?, ?, ?, ?, ?)",
                        (boundary_key(row["slipway_angle_deg"], row["group_value"]), row["slipway_angle_deg"],
                         row["group_value"], row["friction_min"], row["status"], row["evaluations"]))
        self.db.commit()

    def boundary(self) -> list[dict[str, Any]]:
        """The feasibility boundary rows (each with its ``key``)."""
        cur = self.db.execute("SELECT key, slipway_angle_deg, group_value, friction_min, status, evaluations "
                              "FROM boundary ORDER BY group_value, slipway_angle_deg")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur]

    def close(self) -> None:
        """Close the database; a store opened for writing is folded back into its one file (no
        ``doe.sqlite-wal`` and ``-shm`` left beside a finished sweep)."""
        if not self.readonly:
            try:
                self.db.execute("PRAGMA journal_mode=DELETE")
            except sqlite3.Error:  # another connection still has it open: SQLite keeps the WAL
                pass
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


#: the lock file of a sweep folder (:func:`folder_lock`)
LOCK_NAME = ".doe.lock"


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold the sweep folder ``folder`` for this process while the block runs: a second sweep into the same
    folder (which would solve every point twice and interleave the store) is refused with one line naming
    the process that holds it. An advisory lock (``flock``) on ``folder/.doe.lock``, released when the
    process ends however it ends; where the file system has no locks, no lock is taken."""
    import fcntl
    import socket
    import sys

    path = Path(folder) / LOCK_NAME
    try:
        fh = open(path, "a+")  # noqa: SIM115  (held open for the block)
    except OSError as exc:
        raise InputError(f"{folder}: cannot write the sweep's lock file ({exc.strerror or exc})") from None
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            raise InputError(f"{folder}: another sweep is running in this folder ({holder}); wait for it to "
                             "finish or use another --out") from None
        except OSError:  # no locks on this file system
            yield
            return
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}: "
                 f"{' '.join(sys.argv[1:]) or 'run_doe'}\n")
        fh.flush()
        yield
    finally:
        fh.close()


def boundary_key(angle: float, group_value: float | None) -> str:
    """The identity of one bisection in the store."""
    return json.dumps([float(f"{angle:.12g}"), None if group_value is None else float(f"{group_value:.12g}")])
