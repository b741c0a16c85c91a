"""Interval derivatives compiled to C, kept in an on-disk cache (``~/.cache/hepsopt/kernels``).

The NLP's Jacobian and Hessian come from a few small SX functions, one pair per phase and collocation
degree (:mod:`hepsopt.ocp.derivatives`), evaluated once per interval at every IPOPT iteration.
CasADi's SX virtual machine evaluates them three to four times slower than the same code compiled
by a C compiler, and building them (an SX Hessian per phase) is most of a first NLP build. So:

- :func:`load` gives a function's compiled twin when the cache holds a validated library of it (with
  the arrays stored beside it, :func:`load_arrays`), and the caller skips building it;
- otherwise the caller builds the SX function and :func:`schedule` queues it: when the process exits,
  or when a sweep worker calls :func:`flush` after a point, the queued functions are saved and one
  detached process at the lowest priority (``python -m hepsopt.ocp.compiled``, not waited for)
  writes their C code and compiles them. The first solve on a machine is not slowed; the next ones
  load the libraries.

The compiled code does the same operations in the same order (no fast-math, no contraction into fused
multiply-adds), so its results equal the SX machine's bit for bit (tested): a solve's answer does
not depend on the state of the cache. A key is a SHA-256 of what the function is made from (the
kernel's serialised form and the other inputs the caller names), CasADi's version and the compiler
command, so another model, option, degree or CasADi version is another file.

A cache must never break a run:

- **Validated before use.** The compiler process loads each new library itself and evaluates it
  against the SX function it came from (bit for bit, at fixed pseudo-random inputs) before it moves
  it into place, then writes its SHA-256 beside it (``NAME.so.sha256``). :func:`load` opens only a
  library whose checksum file exists and matches: a truncated or damaged file (which would crash
  the process inside ``dlopen``, SIGBUS) is never loaded; it is removed and compiled again.
- **Read-only works.** A cache folder this process cannot write is used for loading only; nothing
  is queued, nothing is removed.
- **No debris.** Every work folder names its compiler process (``owner.pid``); one whose process is
  gone (killed mid-build) or that is older than :data:`STALE_S` is removed by the next process that
  looks at the cache, and so are temporary files left by a killed write.
- **Bounded.** After each build the least recently used entries (a load marks its entry used) are
  evicted until the cache is at most ``HEPSOPT_CACHE_MAX_MB`` megabytes (default
  :data:`DEFAULT_MAX_MB`).

Files are written under a temporary name and renamed into place, so concurrent sweep workers are
safe. ``HEPSOPT_KERNEL_CACHE=off`` (or no C compiler) turns the cache off; ``HEPSOPT_CACHE_DIR``
moves it.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from .toolchain import cache_root, compiler, kernel_cache_off

#: the compiler flags: optimised, position-independent, IEEE arithmetic kept (no -ffast-math) and no
#: fused multiply-adds, so the compiled code rounds exactly as CasADi's SX machine does
CFLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")
#: the cache's size bound in megabytes when ``HEPSOPT_CACHE_MAX_MB`` is not set (the kernels of one
#: problem take 1-3 MB)
DEFAULT_MAX_MB = 256.0
#: a work folder or temporary file older than this (seconds) is debris whatever its owner (a build
#: takes well under a minute)
STALE_S = 3600.0
#: the suffix of a library's checksum file
CHECK = ".sha256"

_pending: list[tuple[ca.Function, Path]] = []
#: libraries whose checksum this process has verified, with the (inode, size, mtime, ctime) it verified
_verified: dict[Path, tuple[int, int, int, int]] = {}
#: cache folders this process has cleaned of debris
_cleaned: set[Path] = set()


def cache_dir() -> Path | None:
    """Where compiled kernels are kept; None when the cache is off or there is no C compiler."""
    if kernel_cache_off() or compiler() is None:
        return None
    return cache_root() / "kernels"


def max_bytes() -> int:
    """The cache's size bound (``HEPSOPT_CACHE_MAX_MB``, default :data:`DEFAULT_MAX_MB`), in bytes."""
    text = os.environ.get("HEPSOPT_CACHE_MAX_MB", "").strip()
    try:
        mb = float(text) if text else DEFAULT_MAX_MB
    except ValueError:
        mb = DEFAULT_MAX_MB
    return int(max(mb, 0.0) * 1e6)


def writable(root: Path) -> bool:
    """Whether this process can write the cache folder ``root`` (or create it)."""
    probe = root
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    return os.access(probe, os.W_OK)


def cache_key(*parts: str) -> str | None:
    """The key of what ``parts`` describe (with CasADi's version and the compiler); None when off."""
    if cache_dir() is None:
        return None
    digest = hashlib.sha256()
    for part in (*parts, ca.__version__, os.path.basename(compiler() or ""), *CFLAGS):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:32]


def _path(name: str, key: str, suffix: str) -> Path:
    root = cache_dir()
    assert root is not None
    return root / f"{name}_{key}{suffix}"


def _digest(path: Path) -> str:
    with path.open("rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def _state(path: Path) -> str:
    """``ok`` when the library ``path`` is the one its compiler validated (its checksum file matches),
    ``bad`` when it is not, ``unchecked`` while it has no checksum file (a library from before
    checksums, or one whose checksum is being moved into place)."""
    try:
        st = path.stat()
        stamp = (st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
        if _verified.get(path) == stamp:
            return "ok"
        recorded = (path.parent / (path.name + CHECK)).read_text().split()
    except FileNotFoundError:
        return "unchecked"
    except OSError:
        return "bad"
    try:
        ok = len(recorded) == 2 and recorded[1] == str(st.st_size) and recorded[0] == _digest(path)
    except OSError:
        return "bad"
    if ok:
        _verified[path] = stamp
    return "ok" if ok else "bad"


def _discard(path: Path) -> None:
    """Remove a library and its checksum (nothing where the cache is read-only)."""
    _verified.pop(path, None)
    for p in (path, path.parent / (path.name + CHECK)):
        try:
            p.unlink(missing_ok=True)
        except OSError:
            pass


def _touch(path: Path) -> None:
    """Record a use: ``path``'s time is the eviction's order (a library's through its checksum file)."""
    try:
        os.utime(path)
    except OSError:  # read-only: its order stays
        pass


def load(name: str, key: str | None) -> ca.Function | None:
    """The compiled function ``name`` of ``key`` from the cache, or None: only a library whose
    checksum matches the one its compiler recorded after validating it is loaded; one whose checksum
    does not match is removed (where the cache is writable), and either is compiled again."""
    if key is None:
        return None
    path = _path(name, key, ".so")
    clean(path.parent)
    if not path.exists():
        return None
    state = _state(path)
    if state != "ok":
        if state == "bad":
            _discard(path)
        return None
    try:
        function = ca.external(name, str(path))
    except RuntimeError:  # does not load after all: drop it, it is compiled again
        _discard(path)
        return None
    _touch(path.parent / (path.name + CHECK))
    return function


def load_arrays(key: str | None) -> dict[str, np.ndarray] | None:
    """The integer arrays stored with ``key`` (:func:`save_arrays`), or None (also for a damaged file)."""
    if key is None:
        return None
    path = _path("arrays", key, ".npz")
    try:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
    except Exception:  # noqa: BLE001  (missing, truncated or not an archive: built again)
        return None
    _touch(path)
    return arrays


def save_arrays(key: str | None, **arrays: np.ndarray) -> None:
    """Store integer arrays with ``key`` (atomically; nothing where the cache is not writable)."""
    if key is None:
        return
    path = _path("arrays", key, ".npz")
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="tmp_", suffix=".npz")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except OSError:  # a read-only or full cache folder: no cache
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def schedule(function: ca.Function, key: str | None) -> None:
    """Queue ``function`` to be compiled into the cache under ``key`` when this process exits (nothing
    where the cache is read-only)."""
    if key is None:
        return
    path = _path(function.name(), key, ".so")
    if writable(path.parent):
        _pending.append((function, path))


def flush(wait: bool = False) -> subprocess.Popen | None:
    """Save the queued functions and start one detached, lowest-priority process compiling them
    (``wait``: compile here and now). Returns the compiler process, if one was started."""
    jobs = _take_pending()
    return _save_and_build(jobs, wait) if jobs else None


def _take_pending() -> list[tuple[ca.Function, Path]]:
    """The queued functions not yet in the cache; the queue emptied."""
    jobs = [(f, p) for f, p in _pending if not p.exists()]
    _pending.clear()
    return jobs


def _flush_at_exit() -> None:
    """:func:`flush` as the process ends. A detached process (a new session, stdin/stdout/stderr on
    /dev/null, so a caller waiting on this process's output is not kept waiting) compiles; no fork
    (Python 3.12 refuses a fork at interpreter shutdown, and a fork copies other threads' locks)."""
    try:
        flush()
    except Exception:  # noqa: BLE001  (the cache is an optimisation: it never fails the process's exit)
        pass


def _save_and_build(jobs: list[tuple[ca.Function, Path]], wait: bool) -> subprocess.Popen | None:
    """Save ``jobs`` in a new work folder of the cache, then compile them here (``wait``) or in a
    detached, lowest-priority process."""
    work = None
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
        if wait:
            build(work)
            return None
        nice = ["nice", "-n", "19"] if shutil.which("nice") else []
        return subprocess.Popen([*nice, sys.executable, "-m", "hepsopt.ocp.compiled", str(work)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
    except OSError:  # a full or read-only folder, no process to start: no cache, and no debris
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
        return None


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


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs: a zombie (killed, not yet reaped by its new parent, which on a loaded machine
    takes a while after a SIGKILL of its group) is gone too."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:  # no /proc (not Linux), or it just ended
        return True
    return stat.rsplit(")", 1)[-1].split()[0] != "Z"


def clean(root: Path | None, force: bool = False) -> list[Path]:
    """Remove the debris of killed builds from the cache folder ``root``: work folders whose compiler
    process is gone (or never started and older than a minute), anything older than
    :data:`STALE_S`, temporary files of interrupted writes; once per folder and process unless
    ``force``. Returns what was removed (nothing where the folder is read-only)."""
    if root is None or (root in _cleaned and not force):
        return []
    _cleaned.add(root)
    removed: list[Path] = []
    if not root.is_dir() or not writable(root):
        return removed
    now = time.time()
    for entry in root.iterdir():
        try:
            age = now - entry.stat().st_mtime
            if entry.name.startswith("build_") and entry.is_dir():
                try:
                    owner = int((entry / "owner.pid").read_text().split()[0])
                    stale = not _alive(owner) or age > STALE_S
                except (OSError, ValueError, IndexError):  # its compiler has not started (yet)
                    stale = age > 60.0
                if stale:
                    shutil.rmtree(entry, ignore_errors=True)
                    removed.append(entry)
            elif (entry.name.startswith("tmp_") and age > STALE_S) or (
                    entry.name.endswith(".so" + CHECK) and age > 60.0
                    and not (root / entry.name.removesuffix(CHECK)).exists()):
                entry.unlink(missing_ok=True)  # an interrupted write, a checksum without its library
                removed.append(entry)
        except OSError:
            continue
    return removed


def _entries(root: Path) -> list[tuple[float, int, list[Path]]]:
    """The cache's entries: (last use, bytes, files); a library with its checksum is one entry."""
    out = []
    for path in root.iterdir():
        try:
            if path.suffix == ".so":
                check = path.parent / (path.name + CHECK)
                files = [path, check] if check.exists() else [path]
                used = files[-1].stat().st_mtime  # the checksum's time: its build, then each load
            elif path.suffix == ".npz" and path.name.startswith("arrays_"):
                files, used = [path], path.stat().st_mtime
            else:
                continue
            out.append((used, sum(p.stat().st_size for p in files), files))
        except OSError:
            continue
    return out


def evict(root: Path | None, limit: int | None = None) -> list[Path]:
    """Remove the least recently used entries of the cache folder ``root`` until it holds at most
    ``limit`` bytes (default :func:`max_bytes`); returns the files removed."""
    if root is None or not root.is_dir() or not writable(root):
        return []
    limit = max_bytes() if limit is None else limit
    entries = sorted(_entries(root), key=lambda e: e[0])
    total = sum(e[1] for e in entries)
    removed: list[Path] = []
    for _, size, files in entries:
        if total <= limit:
            break
        for p in files:
            try:
                p.unlink(missing_ok=True)
                removed.append(p)
            except OSError:
                pass
        total -= size
    return removed


#: the inputs a new library is validated at (pseudo-random, fixed)
_VALIDATION_SEED = 20261219


def validate(library: Path, name: str, reference: ca.Function) -> bool:
    """Whether the compiled ``library`` loads and gives ``reference``'s outputs bit for bit at fixed
    pseudo-random inputs (run in the compiler process, never in a solve)."""
    try:
        compiled_fn = ca.external(name, str(library))
    except RuntimeError:
        return False
    rng = np.random.default_rng(_VALIDATION_SEED)
    args = [ca.DM(reference.sparsity_in(i), rng.uniform(0.5, 1.5, reference.nnz_in(i)))
            for i in range(reference.n_in())]
    try:
        got, want = compiled_fn.call(args), reference.call(args)
    except RuntimeError:
        return False
    return all(np.array_equal(np.asarray(g), np.asarray(w), equal_nan=True) for g, w in zip(got, want, strict=True))


def build(work: Path) -> None:
    """Compile the functions a :func:`flush` saved in ``work`` into the cache, validate each library
    (:func:`validate`), move it into place with its checksum, remove ``work`` and evict to the size
    bound."""
    cc = compiler()
    root = work.parent
    try:
        # written whole or not at all: a kill between creating the file and writing it would leave an empty
        # owner, and the folder kept for a minute as one whose compiler has not started
        (work / "owner.pid.tmp").write_text(str(os.getpid()))
        os.replace(work / "owner.pid.tmp", work / "owner.pid")
        clean(root, force=True)
        for saved, name, dest in json.loads((work / "manifest.json").read_text()):
            dest = Path(dest)
            if cc is None or (dest.exists() and _state(dest) == "ok"):
                continue
            reference = ca.Function.load(saved)
            source = work / f"{name}.c"
            generator = ca.CodeGenerator(source.name, {"with_header": False})
            generator.add(reference)
            generator.generate(str(work) + os.sep)
            library = work / dest.name
            done = subprocess.run([cc, *CFLAGS, str(source), "-o", str(library)], capture_output=True)
            if done.returncode != 0 or not validate(library, name, reference):
                continue
            check = work / (dest.name + CHECK)
            check.write_text(f"{_digest(library)} {library.stat().st_size}\n")
            _discard(dest)  # a damaged one in the way
            os.replace(library, dest)
            os.replace(check, dest.parent / (dest.name + CHECK))  # last: the library is now trusted
    finally:
        shutil.rmtree(work, ignore_errors=True)
    evict(root)


if __name__ == "__main__":  # the detached compiler process
    build(Path(sys.argv[1]))
else:
    atexit.register(_flush_at_exit)  # what this process queued goes to the compiler when it exits
