"""Interval derivatives compiled to C, kept in an on-disk cache (``~/.cache/hepsopt/kernels``).

The NLP's Jacobian and Hessian come from a few small SX functions, one pair per phase and collocation
degree (:mod:`hepsopt.ocp.derivatives`), evaluated once per interval at every IPOPT iteration.
CasADi's SX virtual machine evaluates them three to four times slower than the same code compiled
by a C compiler, and building them (an SX Hessian per phase) is most of a first NLP build. So:

- :func:`load` gives a function's compiled twin when the cache holds it (with the arrays stored
  beside it, :func:`load_arrays`), and the caller skips building it;
- otherwise the caller builds the SX function and :func:`schedule` queues it: when the process
  exits (a child forked then saves and compiles it), or when a sweep worker calls :func:`flush` after a
  point (one detached process at the lowest priority, ``python -m hepsopt.ocp.compiled``, not waited
  for), its C code is written and compiled.
  The first solve on a machine is not slowed; the next ones load the libraries.

The compiled code does the same operations in the same order (no fast-math, no contraction into fused
multiply-adds), so its results equal the SX machine's bit for bit (tested): a solve's answer does
not depend on the state of the cache. A key is a SHA-256 of what the function is made from (the
kernel's serialised form and the other inputs the caller names), CasADi's version and the compiler
command, so another model, option, degree or CasADi version is another file. Files are written under
a temporary name and renamed into place, so concurrent sweep workers are safe; a library that does
not load is removed and rebuilt. ``HEPSOPT_KERNEL_CACHE=off`` (or no C compiler) turns the cache
off; ``HEPSOPT_CACHE_DIR`` moves it.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import casadi as ca
import numpy as np

#: the compiler flags: optimised, position-independent, IEEE arithmetic kept (no -ffast-math) and no
#: fused multiply-adds, so the compiled code rounds exactly as CasADi's SX machine does
CFLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")

_pending: list[tuple[ca.Function, Path]] = []


def cache_dir() -> Path | None:
    """Where compiled kernels are kept; None when the cache is off or there is no C compiler."""
    if os.environ.get("HEPSOPT_KERNEL_CACHE", "on").lower() in ("off", "0", "no", "false") or _compiler() is None:
        return None
    root = os.environ.get("HEPSOPT_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "hepsopt")
    return Path(root) / "kernels"


@functools.lru_cache(maxsize=1)
def _compiler() -> str | None:
    """The C compiler (``$CC``, ``cc`` or ``gcc``), looked up once."""
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def cache_key(*parts: str) -> str | None:
    """The key of what ``parts`` describe (with CasADi's version and the compiler); None when off."""
    if cache_dir() is None:
        return None
    digest = hashlib.sha256()
    for part in (*parts, ca.__version__, os.path.basename(_compiler() or ""), *CFLAGS):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:32]


def _path(name: str, key: str, suffix: str) -> Path:
    root = cache_dir()
    assert root is not None
    return root / f"{name}_{key}{suffix}"


def load(name: str, key: str | None) -> ca.Function | None:
    """The compiled function ``name`` of ``key`` from the cache, or None."""
    if key is None:
        return None
    path = _path(name, key, ".so")
    if not path.exists():
        return None
    try:
        return ca.external(name, str(path))
    except RuntimeError:  # a broken file: drop it, it is compiled again
        path.unlink(missing_ok=True)
        return None


def load_arrays(key: str | None) -> dict[str, np.ndarray] | None:
    """The integer arrays stored with ``key`` (:func:`save_arrays`), or None."""
    if key is None:
        return None
    path = _path("arrays", key, ".npz")
    try:
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError):
        return None


def save_arrays(key: str | None, **arrays: np.ndarray) -> None:
    """Store integer arrays with ``key`` (atomically)."""
    if key is None:
        return
    path = _path("arrays", key, ".npz")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except OSError:  # a read-only or full cache folder: no cache
        return


def schedule(function: ca.Function, key: str | None) -> None:
    """Queue ``function`` to be compiled into the cache under ``key`` when this process exits."""
    if key is None:
        return
    _pending.append((function, _path(function.name(), key, ".so")))


def flush(wait: bool = False) -> None:
    """Save the queued functions and start one detached, lowest-priority process compiling them
    (``wait``: compile here and now)."""
    jobs = _take_pending()
    if jobs:
        _save_and_build(jobs, wait)


def _take_pending() -> list[tuple[ca.Function, Path]]:
    """The queued functions not yet in the cache; the queue emptied."""
    jobs = [(f, p) for f, p in _pending if not p.exists()]
    _pending.clear()
    return jobs


def _flush_at_exit() -> None:
    """:func:`flush` as the process ends: where it can, a forked child saves and compiles the queued
    functions after this process has gone (saving them took 0.06 s of every first ``solve``'s exit); the
    child leaves the session, drops to the lowest priority and closes every inherited file (a caller
    waiting on this process's output is not kept waiting)."""
    jobs = _take_pending()
    if not jobs:
        return
    if not hasattr(os, "fork") or threading.active_count() > 1:  # a fork would copy other threads' locks
        _save_and_build(jobs, wait=False)
        return
    try:
        pid = os.fork()
    except OSError:
        _save_and_build(jobs, wait=False)
        return
    if pid != 0:
        return
    try:  # the child
        os.setsid()
        null = os.open(os.devnull, os.O_RDWR)
        for fd in (0, 1, 2):
            os.dup2(null, fd)
        os.closerange(3, _max_fd())
        os.nice(19)
        _save_and_build(jobs, wait=True)
    finally:
        os._exit(0)


def _max_fd() -> int:
    try:
        return int(os.sysconf("SC_OPEN_MAX"))
    except (AttributeError, ValueError, OSError):
        return 1024


def _save_and_build(jobs: list[tuple[ca.Function, Path]], wait: bool) -> None:
    """Save ``jobs`` in a new work folder of the cache, then compile them here (``wait``) or in a
    detached, lowest-priority process."""
    try:
        root = jobs[0][1].parent
        root.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="build_", dir=root))
        manifest = []
        for i, (function, path) in enumerate(jobs):
            saved = work / f"{i}.casadi"
            function.save(str(saved))
            manifest.append([str(saved), function.name(), str(path)])
        (work / "manifest.json").write_text(json.dumps(manifest))
    except OSError:
        return
    if wait:
        build(work)
        return
    nice = ["nice", "-n", "19"] if shutil.which("nice") else []
    subprocess.Popen([*nice, sys.executable, "-m", "hepsopt.ocp.compiled", str(work)], stdin=subprocess.DEVNULL,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


_resolved: dict[ca.Function, ca.Function] = {}


def cached(function: ca.Function) -> ca.Function:
    """``function``'s compiled twin when the cache holds it, else ``function`` itself, queued for
    compiling (:func:`schedule`): for a numeric function evaluated many times (the simulator's
    right-hand side). Remembered per function for this process."""
    if cache_dir() is None:
        return function
    if function not in _resolved:
        key = cache_key("function", function.serialize())
        loaded = load(function.name(), key)
        if loaded is None:
            schedule(function, key)
        _resolved[function] = loaded if loaded is not None else function
    return _resolved[function]


def compile_pending() -> None:
    """Compile every queued function now and wait (tests, benchmarks: a warm cache on demand); the
    functions :func:`cached` resolved before are looked up again."""
    flush(wait=True)
    _resolved.clear()


def build(work: Path) -> None:
    """Compile the functions a :func:`flush` saved in ``work`` into the cache, then remove ``work``."""
    cc = _compiler()
    try:
        for saved, name, dest in json.loads((work / "manifest.json").read_text()):
            if cc is None or Path(dest).exists():
                continue
            source = work / f"{name}.c"
            generator = ca.CodeGenerator(source.name, {"with_header": False})
            generator.add(ca.Function.load(saved))
            generator.generate(str(work) + os.sep)
            library = work / Path(dest).name
            done = subprocess.run([cc, *CFLAGS, str(source), "-o", str(library)], capture_output=True)
            if done.returncode == 0:
                os.replace(library, dest)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":  # the detached compiler process
    build(Path(sys.argv[1]))
else:
    atexit.register(_flush_at_exit)  # what this process queued goes to the compiler when it exits
