"""The compiled-kernel cache (:mod:`hepsopt.ocp.compiled`) never breaks a run: a process's kernels are
compiled after it exits (on every supported Python: no fork at shutdown), a truncated library is never
loaded, a read-only cache is used read-only, a killed build leaves no debris, the cache is bounded
with the least recently used evicted first, and a library is validated against its SX function before
it is trusted."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from hepsopt.ocp import compiled, toolchain

needs_cc = pytest.mark.skipif(toolchain.compiler() is None, reason="no C compiler")

#: a solve in a fresh process: prints the objective and the class of the interval Hessians it used
SOLVE = ("from hepsopt.egress import EgressSolver; from hepsopt.problems import load_problem; "
         "pb = load_problem('paper_transition'); r = EgressSolver(pb).solve(pb.vehicle(), verify=False); "
         "loc = [v for k, v in r.extras['transcription'].ocp.derivative_cache.items() if k[0] != 'kernel']; "
         "print(repr(r.objective), sorted({l.hessian.class_name() for l in loc}))")


def _env(cache: Path) -> dict[str, str]:
    return {**os.environ, "HEPSOPT_KERNEL_CACHE": "on", "HEPSOPT_CACHE_DIR": str(cache)}


def _run(cache: Path, code: str = SOLVE, prefix: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    return subprocess.run([*prefix, sys.executable, "-c", code], capture_output=True, text=True, env=_env(cache),
                          timeout=300)


def _wait_built(kernels: Path, timeout_s: float = 240.0) -> None:
    deadline = time.monotonic() + timeout_s
    while (not any(kernels.glob("*.so.sha256")) or any(kernels.glob("build_*"))) and time.monotonic() < deadline:
        time.sleep(0.2)


@pytest.fixture(scope="module")
def warm_cache(tmp_path_factory) -> tuple[Path, str]:
    """A cache holding paper_transition's kernels, compiled after a first process exited; with that
    process's printed objective."""
    cache = tmp_path_factory.mktemp("warm")
    first = _run(cache)
    assert first.returncode == 0, first.stderr
    # no error at the exit on any Python (3.12 refuses os.fork() at interpreter shutdown)
    assert "Exception ignored" not in first.stderr and "Traceback" not in first.stderr, first.stderr
    assert first.stdout.split(" ", 1)[1].strip() == "['SXFunction']"
    _wait_built(cache / "kernels")
    return cache, first.stdout.split(" ", 1)[0]


def _copy(cache: Path, to: Path) -> Path:
    shutil.copytree(cache, to)
    return to


@needs_cc
@pytest.mark.slow
def test_a_process_leaves_its_kernels_compiled_after_it_exits(warm_cache, tmp_path):
    """The kernels a first solve queues are compiled by a detached process after it exits, each with its
    checksum; the next process loads them (its interval Hessians are compiled functions) and finds the
    same optimum to the last bit."""
    cache, objective = warm_cache
    kernels = cache / "kernels"
    names = sorted(p.name for p in kernels.glob("*.so"))
    assert sum(n.startswith("interval_transition_") for n in names) == 2, names
    assert any("_closed_dp5_" in n for n in names), names
    assert all((kernels / (n + ".sha256")).exists() for n in names)
    assert not any(kernels.glob("build_*"))
    again = _run(_copy(cache, tmp_path / "c"))
    assert again.returncode == 0, again.stderr
    assert again.stdout.split() == [objective, "['External']"]


@needs_cc
@pytest.mark.slow
def test_a_truncated_library_is_never_loaded_and_is_compiled_again(warm_cache, tmp_path):
    """A library cut to half its size (a disk that filled, a copy interrupted) made every later solve die
    with SIGBUS inside ``dlopen`` (exit 135); its checksum no longer matches, so it is removed without
    being opened, the solve runs (the same optimum, on the SX function) and the library is compiled again."""
    cache = _copy(warm_cache[0], tmp_path / "c")
    kernels = cache / "kernels"
    victim = next(kernels.glob("interval_transition_hess_*.so"))
    os.truncate(victim, victim.stat().st_size // 2)
    res = _run(cache)
    assert res.returncode == 0, (res.returncode, res.stderr)
    assert res.stdout.split()[0] == warm_cache[1]
    _wait_built(kernels)
    deadline = time.monotonic() + 240
    while not (kernels / (victim.name + ".sha256")).exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert compiled._state(victim) == "ok"  # rebuilt whole, with its checksum
    assert _run(cache).stdout.split() == [warm_cache[1], "['External']"]


def _read_only_prefix(folder: Path) -> tuple[str, ...] | None:
    """A command prefix that runs a process with ``folder`` read-only (EROFS even for root: a read-only
    bind mount in a private mount namespace), or None where that cannot be had."""
    if os.geteuid() != 0:
        folder.chmod(0o555)
        for p in folder.iterdir():
            p.chmod(0o444)
        return ()
    unshare = shutil.which("unshare")
    if unshare is None:
        return None
    probe = subprocess.run([unshare, "-m", "sh", "-c", f"mount --bind {folder} {folder} && "
                            f"mount -o remount,ro,bind {folder} && ! touch {folder}/probe 2>/dev/null"],
                           capture_output=True)
    if probe.returncode != 0:
        return None
    return (unshare, "-m", "sh", "-c", f"mount --bind {folder} {folder} && mount -o remount,ro,bind {folder} && "
            'exec "$0" "$@"')


@needs_cc
@pytest.mark.slow
def test_a_read_only_cache_is_used_read_only(warm_cache, tmp_path):
    """A cache on a read-only file system: its libraries are loaded, nothing is written or queued, and a
    damaged entry in it (which cannot be removed: EROFS made ``solve`` exit 2) is skipped."""
    cache = _copy(warm_cache[0], tmp_path / "c")
    kernels = cache / "kernels"
    damaged = next(kernels.glob("interval_land_hess_*.so"))
    os.truncate(damaged, damaged.stat().st_size // 2)
    before = sorted((p.name, p.stat().st_size) for p in kernels.iterdir())
    prefix = _read_only_prefix(kernels)
    if prefix is None:
        pytest.skip("no way to make a read-only folder here (not root with unshare, nor a plain user)")
    res = _run(cache, prefix=prefix)
    assert res.returncode == 0, (res.returncode, res.stderr)
    objective, classes = res.stdout.split(" ", 1)
    assert objective == warm_cache[1]
    assert classes.strip() == "['External', 'SXFunction']"  # the transition's loaded, the damaged land's not
    time.sleep(1.0)  # a compiler process, if one were wrongly started, would have begun writing
    assert sorted((p.name, p.stat().st_size) for p in kernels.iterdir()) == before


def _small_function(name: str, power: float) -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [ca.sin(x) ** power + ca.exp(x[0] * x[1])])


@needs_cc
def test_a_killed_build_is_cleaned_up(tmp_path, monkeypatch):
    """A compiler process killed mid-build left its ``build_*`` folder forever; the next process that
    looks at the cache removes it (its owner is gone), and the kernel is built by a later process."""
    monkeypatch.setenv("HEPSOPT_KERNEL_CACHE", "on")
    monkeypatch.setenv("HEPSOPT_CACHE_DIR", str(tmp_path))
    kernels = tmp_path / "kernels"
    f = _small_function("killed_build", 2.0)
    key = compiled.cache_key("function", f.serialize())
    compiled.schedule(f, key)
    proc = compiled.flush()
    assert proc is not None
    deadline = time.monotonic() + 300
    while not list(kernels.glob("build_*/owner.pid")) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert list(kernels.glob("build_*/owner.pid")), "the compiler process did not start in 300 s"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    [work] = list(kernels.glob("build_*"))
    assert not any(kernels.glob("*.so.sha256"))
    code = ("from hepsopt.ocp import compiled; import casadi as ca; x = ca.SX.sym('x'); "
            "print(compiled.load('nothing', compiled.cache_key('nothing')))")
    res = _run(tmp_path, code)
    assert res.returncode == 0 and res.stdout.strip() == "None", res.stderr
    assert not work.exists()
    compiled.schedule(f, key)
    compiled.flush(wait=True)
    assert compiled.load("killed_build", key) is not None


@needs_cc
def test_the_cache_is_bounded_least_recently_used_first(tmp_path, monkeypatch):
    """Three libraries, used in the order 2, 3, 1: with room for two, the least recently used (2) goes."""
    monkeypatch.setenv("HEPSOPT_KERNEL_CACHE", "on")
    monkeypatch.setenv("HEPSOPT_CACHE_DIR", str(tmp_path))
    kernels = tmp_path / "kernels"
    functions = [_small_function(f"bounded_{i}", 1.0 + i) for i in range(3)]
    keys = [compiled.cache_key("function", f.serialize()) for f in functions]
    for f, k in zip(functions, keys, strict=True):
        compiled.schedule(f, k)
    compiled.flush(wait=True)
    now = time.time()
    for age, i in ((300, 1), (200, 2), (100, 0)):  # used long ago: 1, then 2, then 0
        os.utime(kernels / f"bounded_{i}_{keys[i]}.so.sha256", (now - age, now - age))
    assert compiled.load("bounded_1", keys[1]) is not None  # used now: 2 is the least recent
    sizes = {i: sum(p.stat().st_size for p in kernels.glob(f"bounded_{i}_*")) for i in range(3)}
    monkeypatch.setenv("HEPSOPT_CACHE_MAX_MB", str((sizes[0] + sizes[1] + 1) / 1e6))
    removed = compiled.evict(kernels)
    assert {p.name.split("_")[1] for p in removed} == {"2"}
    assert compiled.load("bounded_2", keys[2]) is None
    assert compiled.load("bounded_0", keys[0]) is not None and compiled.load("bounded_1", keys[1]) is not None
    assert compiled.max_bytes() == sizes[0] + sizes[1] + 1


@needs_cc
def test_a_library_is_trusted_only_once_it_reproduces_its_function(tmp_path, monkeypatch):
    """The compiler process loads each new library and compares it with the SX function it was made from,
    bit for bit; a library of another function is not the one wanted, and is never moved into place."""
    monkeypatch.setenv("HEPSOPT_KERNEL_CACHE", "on")
    monkeypatch.setenv("HEPSOPT_CACHE_DIR", str(tmp_path))
    f, g = _small_function("validated", 2.0), _small_function("validated", 3.0)
    key = compiled.cache_key("function", f.serialize())
    compiled.schedule(f, key)
    compiled.flush(wait=True)
    library = tmp_path / "kernels" / f"validated_{key}.so"
    assert compiled.validate(library, "validated", f)
    assert not compiled.validate(library, "validated", g)
    loaded = compiled.load("validated", key)
    x = np.array([0.3, -1.2, 2.0])
    assert np.array_equal(np.asarray(loaded(x)), np.asarray(f(x)))
    # a library whose checksum does not match is removed, not opened (damaged as a new file: this
    # process has the old one mapped)
    damaged = library.with_suffix(".tmp")
    data = bytearray(library.read_bytes())
    data[len(data) // 2] ^= 0xFF
    damaged.write_bytes(bytes(data))
    os.replace(damaged, library)
    assert compiled.load("validated", key) is None and not library.exists()


def test_an_install_without_a_c_compiler_says_so_once(tmp_path):
    """No ``cc`` or ``gcc`` on the PATH: the first command prints one line naming the linear solver and why
    the kernel cache is off; the next says nothing more (a marker in the cache folder)."""
    env = {**os.environ, "HEPSOPT_KERNEL_CACHE": "on", "HEPSOPT_CACHE_DIR": str(tmp_path),
           "PATH": str(Path(sys.executable).parent), "CC": "no-such-cc"}
    env.pop("HEPSOPT_LINEAR_SOLVER", None)
    runs = [subprocess.run([sys.executable, "-m", "hepsopt", "list"], capture_output=True, text=True, env=env,
                           timeout=120) for _ in range(2)]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr
    notes = [[line for line in r.stderr.splitlines() if line.startswith("hepsopt: note:")] for r in runs]
    assert len(notes[0]) == 1 and notes[1] == []
    assert "no C compiler" in notes[0][0] and "MUMPS" in notes[0][0] and "kernel cache is off" in notes[0][0]


def test_a_zombie_compiler_counts_as_gone():
    """A killed compiler whose parent has not reaped it yet is a zombie: ``kill(pid, 0)`` still succeeds, so its
    work folder would be kept until it is reaped (seen on a loaded machine as a killed build's folder left behind)."""
    pid = os.fork()
    if pid == 0:
        os._exit(0)
    try:
        deadline = time.monotonic() + 10
        while compiled._alive(pid) and time.monotonic() < deadline:
            time.sleep(0.01)  # until the child has ended: a zombie, unreaped
        assert not compiled._alive(pid)
        os.kill(pid, 0)  # the zombie is still there for kill(): the check that _alive adds is what tells
    finally:
        os.waitpid(pid, 0)
    assert compiled._alive(os.getpid())
