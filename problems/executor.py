"""Run planner runs in isolated processes with a hard time limit, locally or on dask.distributed.

A *run* is one planner on one problem file with one seed (``RunTask``). It is solved in a
forked worker process (``_Worker``): the local executor keeps up to ``workers`` of them, each
solving one run at a time and loading the problems it was not forked with itself (cached per
process); a dask worker forks a fresh one per run. The parent kills a worker's process group
at ``time_limit + grace_s`` (counted from when the worker has the problem loaded); a run that
raises, calls ``os._exit``, dies of a signal or exceeds its memory limit becomes a Result with
status ``error`` (or ``timeout``) carrying the reason, the next run gets a new worker, and the
batch goes on. Every run is single-threaded (its BLAS/OpenMP pools set to one thread), so
parallel runs do not oversubscribe the cores and answers do not depend on the number of
workers.

Both executors share one interface (``Executor.run(tasks)`` yields ``(task, record)`` as runs
finish); ``record`` is the JSON form of the ``Result`` (``Result.to_dict()``) plus a ``"run"``
block (see ``run_metadata`` keys in ``execute_task``).

Pointing at a real cluster: start ``dask scheduler`` on one host and ``dask worker
tcp://HOST:8786 --nthreads 1`` on each machine (one thread per worker: every run is its own
child process anyway), with the same motionkit install on every worker. Problems from the
built-in library travel as ``library:<relative path>`` and resolve inside each worker's own
install; other problem files must exist at the same absolute path on the workers (shared
file system). Then ``motionkit compare SUITE --dask tcp://HOST:8786 --out DIR``; results come
back to the client, which writes them.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import functools
import logging
import os
import pickle
import select
import signal
import socket
import sys
import tempfile
import time
import traceback
import uuid
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path
from typing import Any

from motionkit.planners.result import Result, Status

LIBRARY_PREFIX = "library:"
# Default per-run memory cap of ``compare``/``regress`` (MB of address space a run may add to
# its worker's; ``--memory-limit MB`` overrides, 0 = none). Measured (``run.address_space_mb``
# of ``motionkit compare builtin``): a warm worker (every planner library imported, numba
# kernels loaded) maps 794-805 MB of virtual address space, and the heaviest library run adds
# 172 MB (mobile.casadi_smooth; ik.nlp 157 MB). The cap is relative to the worker because
# that base varies with the libraries loaded; 4 GiB on top is ~24x the heaviest normal run
# and stops a runaway one before it swaps the machine.
DEFAULT_MEMORY_LIMIT_MB = 4096.0


def library_root() -> Path:
    """Folder of the problem library inside the installed package (``problems/library``)."""
    return Path(__file__).resolve().parent / "library"


def resolve_problem_ref(ref: str) -> Path:
    """Turn a problem reference (``library:<rel>`` or a file path) into a path on this machine."""
    if ref.startswith(LIBRARY_PREFIX):
        return library_root() / ref[len(LIBRARY_PREFIX):]
    return Path(ref)


def problem_ref_for(path: Path) -> str:
    """The portable reference of a problem file: ``library:<rel>`` inside the library, else absolute."""
    path = Path(path).resolve()
    try:
        return LIBRARY_PREFIX + path.relative_to(library_root()).as_posix()
    except ValueError:
        return str(path)


@dataclass(frozen=True, eq=False)
class RunTask:
    """One planner run: everything a worker needs, nothing it has to share.

    ``problem``: a problem reference (see ``resolve_problem_ref``); ``planner_id``: registry id;
    ``options``: planner options (None: the problem file's own for that planner, else defaults);
    ``label``: the planner's name in reports (defaults to the id); ``seed``: planner seed;
    ``repeat``: repeat index; ``time_limit``: s, passed to the planner; ``grace_s``: extra
    seconds before the hard kill; ``memory_limit_mb``: address space (MB) the run may add on top
    of what its worker process already has (None: no limit; ``compare`` passes
    ``DEFAULT_MEMORY_LIMIT_MB`` unless told otherwise); ``imports``: modules to import in the
    worker before loading (plugins registering extra kinds or planners); ``problem_name``: used
    for the run key; ``fingerprint``: what the run depends on (``run_fingerprint``), echoed in
    its record so that a resumed comparison reuses a record only for the very same run;
    ``time_reference``: also time ``reference_operation_s`` in the run's process just before
    the solve (for timing ratios that survive a busy machine).
    """

    problem: str
    planner_id: str
    seed: int = 0
    repeat: int = 0
    time_limit: float = 10.0
    options: dict[str, Any] | None = None
    label: str = ""
    grace_s: float = 2.0
    memory_limit_mb: float | None = None
    imports: tuple[str, ...] = ()
    problem_name: str = ""
    fingerprint: str = ""
    time_reference: bool = False

    @property
    def planner_label(self) -> str:
        return self.label or self.planner_id

    @property
    def key(self) -> str:
        """A file-name-safe unique name of the run: ``PROBLEM__PLANNER__sSEED__rREPEAT``."""
        name = self.problem_name or Path(resolve_problem_ref(self.problem)).stem
        return f"{_safe(name)}__{_safe(self.planner_label)}__s{self.seed}__r{self.repeat}"


def motionkit_version() -> str:
    """The installed motionkit distribution's version (``importlib.metadata``), or ``"unknown"``."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("motionkit")
    except PackageNotFoundError:
        return "unknown"


def inputs_digest(files: Iterable[str | Path]) -> str:
    """SHA-256 (hex) over the bytes of ``files`` in order, each with its base name; a missing or
    unreadable file contributes its name and ``<missing>`` (its absence is part of the answer)."""
    import hashlib

    h = hashlib.sha256()
    for f in files:
        path = Path(f)
        h.update(path.name.encode() + b"\0")
        try:
            h.update(hashlib.sha256(path.read_bytes()).digest())
        except OSError:
            h.update(b"<missing>")
    return h.hexdigest()


def run_fingerprint(inputs: str | bytes, planner_id: str, options: dict[str, Any] | None, seed: int,
                    time_limit: float, version: str | None = None) -> str:
    """16 hex digits of SHA-256 over what a run depends on.

    ``inputs``: ``inputs_digest`` of every file the problem reads (``problem_source_files``),
    or raw bytes; then the planner id, options, seed, time limit and the motionkit version
    (default: the installed one). A resumed comparison reuses a record only when its
    fingerprint is equal, so editing a MoveIt scene, a mesh or the robot's URDF, or upgrading
    motionkit, recomputes the runs that depend on it and only those.
    """
    import hashlib
    import json

    h = hashlib.sha256(inputs if isinstance(inputs, bytes) else inputs.encode())
    h.update(json.dumps([planner_id, options, int(seed), float(time_limit), version or motionkit_version()],
                        sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def problem_source_files(loaded: Any) -> list[Path]:
    """Every file a loaded problem was built from: the problem file, the files its loader read
    (``LoadedProblem.source_files``: MoveIt scene and request, obstacle meshes), and the robot's
    URDF, SRDF and collision meshes (``UrdfArm.urdf_path``/``srdf_path``, ``Mesh.source``)."""
    files: list[Path] = []
    for f in [getattr(loaded, "path", None), *getattr(loaded, "source_files", ())]:
        if f is not None:
            files.append(Path(f))
    robot = getattr(loaded, "robot", None)
    for attr in ("urdf_path", "srdf_path"):
        f = getattr(robot, attr, None)
        if f:
            files.append(Path(f))
    meshes = set()
    for geom in getattr(robot, "geometries", None) or ():
        source = getattr(getattr(geom, "shape", None), "source", None)
        if isinstance(source, str | Path) and Path(source).is_file():
            meshes.add(str(source))
    files += [Path(m) for m in sorted(meshes)]
    seen: set[str] = set()
    out = []
    for f in files:
        key = str(f.resolve())
        if key not in seen:
            seen.add(key)
            out.append(f)
    return out


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in text)


# ---------------------------------------------------------------------------------------------
# Loading (in the worker, cached per process so repeats and planners share one load)

_LOADED: dict[str, tuple[Any, Any, list[Path]]] = {}  # ref -> (stamp of its files, problem, files)


_PLUGINS_DONE: set[str] = set()


def import_plugins(modules: Iterable[str]) -> None:
    """Import plugin modules that register kinds/planners, once per process.

    An entry is ``module`` (registers on import) or ``module:function`` (then ``function()``
    is called once after the import, for plugins that register on request).
    """
    for entry in modules:
        if entry in _PLUGINS_DONE:
            continue
        name, _, func = entry.partition(":")
        module = import_module(name)
        if func:
            getattr(module, func)()
        _PLUGINS_DONE.add(entry)


PRELOAD_MODULES: tuple[str, ...] = (
    "numba", "scipy.linalg", "scipy.sparse", "scipy.spatial", "scipy.optimize", "scipy.interpolate",
    "scipy.ndimage", "scipy.stats", "toppra", "ompl.base", "ompl.geometric", "ompl.control", "casadi",
    "ruckig", "osqp",
)
"""Libraries the planners import lazily (inside functions) that ``preload_planners`` imports
up front. Importing them once in the process that forks the runs saves each run its own
imports (0.01-0.3 s per library; 49 of the 73 built-in runs import scipy.linalg, 36 numba, 6
toppra). None of them starts a thread on import apart from scipy's OpenBLAS pool."""

_PRELOADED = False


def preload_planners() -> None:
    """Import every planner module and ``PRELOAD_MODULES`` and compile the planners' numba
    kernels (``planners.warmup.warm_up``) once per process, so forked children start with all
    of it in memory. A module that fails to import is skipped: the runs that need it report
    the error themselves."""
    global _PRELOADED
    if _PRELOADED:
        return
    _PRELOADED = True
    from motionkit.planners.registry import list_planners

    with contextlib.suppress(Exception):
        list_planners()
    for name in PRELOAD_MODULES:
        with contextlib.suppress(Exception):
            import_module(name)
    with contextlib.suppress(Exception):
        _warm_numba()
    with contextlib.suppress(Exception):
        # Compiles (or loads from numba's disk cache) every planner kernel here, once: the
        # children inherit the machine code instead of each loading it again in its time limit.
        from motionkit.planners.warmup import warm_up

        warm_up()


def _warm_numba() -> None:
    """Compile and call a trivial numba function: the first compilation in a process builds
    numba's typing and target contexts (about 0.5 s), which every forked run then inherits
    instead of paying again before loading its own cached kernels."""
    from numba import njit

    def increment(x: int) -> int:
        return x + 1

    njit(increment)(1)


THREAD_ENV_VARS: tuple[str, ...] = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                    "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
"""Thread-count variables set to 1 in every run's process (read by the libraries it loads itself)."""

_THREAD_POOL_SYMBOLS = {  # library file name contains -> (getter, setter) pairs to try
    "openblas": (("openblas_get_num_threads", "openblas_set_num_threads"),
                 ("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                 ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads")),
    "gomp": (("omp_get_max_threads", "omp_set_num_threads"),),
    "mkl_rt": (("MKL_Get_Max_Threads", "MKL_Set_Num_Threads"),),
}


@functools.cache
def _native_thread_pools() -> tuple[tuple[Any, str, str], ...]:
    """(library, getter, setter) of every BLAS/OpenMP library loaded in this process (read from
    ``/proc/self/maps`` once per process, ~5 ms: after ``prepare_to_fork`` and the problem loads
    the set is complete; what a child loads itself obeys ``THREAD_ENV_VARS``)."""
    import ctypes

    try:
        fields = [line.split() for line in Path("/proc/self/maps").read_text().splitlines()]
    except OSError:
        return ()
    out = []
    for path in sorted({f[-1] for f in fields if len(f) >= 6 and ".so" in Path(f[-1]).name}):
        for tag, pairs in _THREAD_POOL_SYMBOLS.items():
            if tag not in Path(path).name:
                continue
            with contextlib.suppress(OSError):
                lib = ctypes.CDLL(path)
                pair = next(((g, s) for g, s in pairs if hasattr(lib, g) and hasattr(lib, s)), None)
                if pair is not None:
                    out.append((lib, *pair))
    return tuple(out)


@contextlib.contextmanager
def single_threaded_runs() -> Iterator[None]:
    """While open, children forked from this process are single-threaded.

    The thread pools of the BLAS/OpenMP libraries loaded here are set to one thread (and put
    back on exit), so every child inherits that setting at no cost; the children set
    ``THREAD_ENV_VARS`` themselves for the libraries they load later (``_child_main``). Every
    run gets this, whatever the number of workers: runs never fight over the cores with their
    libraries' extra threads, and a run's answer and solve time do not depend on ``--workers``.
    (Setting a pool in the child instead re-creates the pool that fork shut down: about 40 ms
    of CPU per run with OpenBLAS.)
    """
    import ctypes

    changed = []
    for lib, getter, setter in _native_thread_pools():
        with contextlib.suppress(Exception):
            n = int(getattr(lib, getter)())
            if n > 1:
                getattr(lib, setter)(ctypes.c_int(1))
                changed.append((lib, setter, n))
    try:
        yield
    finally:
        for lib, setter, n in changed:
            with contextlib.suppress(Exception):
                getattr(lib, setter)(ctypes.c_int(n))


def prepare_to_fork() -> None:
    """What the forking process does once before its first run: ``preload_planners``, then the
    look-up of the thread pools ``single_threaded_runs`` sets."""
    preload_planners()
    _native_thread_pools()


def _stamp(files: Iterable[Path]) -> tuple | None:
    try:
        return tuple((str(f), f.stat().st_mtime_ns, f.stat().st_size) for f in files)
    except OSError:
        return None


def load_cached(ref: str) -> Any:
    """``load_problem`` of a reference, cached in this process while none of the files it read
    (``problem_source_files``) changed."""
    path = resolve_problem_ref(ref)
    hit = _LOADED.get(ref)
    if hit is not None:
        stamp = _stamp(hit[2])
        if stamp is not None and stamp == hit[0]:
            return hit[1]
    from motionkit.problems.loader import load_problem

    loaded = load_problem(path)
    files = problem_source_files(loaded) or [path]
    _LOADED[ref] = (_stamp(files), loaded, files)
    return loaded


def solve_loaded(loaded: Any, task: RunTask) -> Result:
    """Run ``task``'s planner on an already loaded problem (in the current process)."""
    from dataclasses import replace

    from motionkit.problems.run import solve_problem

    if task.options is not None:
        # Run exactly the requested options: the problem's planner list becomes this one entry.
        loaded = replace(loaded, planners=[(task.planner_id, dict(task.options))])
    elif task.planner_id not in [pid for pid, _ in loaded.planners]:
        loaded = replace(loaded, planners=[(task.planner_id, {})])
    results = solve_problem(loaded, planner_id=task.planner_id, seed=task.seed, time_limit=task.time_limit)
    if not results:
        return Result(status=Status.ERROR, planner=task.planner_id, seed=task.seed,
                      message="solve_problem returned no result", problem=loaded.name)
    return results[0]


# ---------------------------------------------------------------------------------------------
# Worker processes: fork, solve runs in the worker, collect or kill in the parent


def reference_timings(repeats: int = 5) -> list[float]:
    """``repeats`` times (s) of a fixed single-threaded CPU workload (about 2 ms each).

    Element-wise numpy work plus a Python loop, like a planner's inner loops; no BLAS call,
    whose thread pool makes timings swing on a shared machine. Their spread (max / min) is
    the timing noise of the moment, which ``regress`` uses to decide what "slower" means.
    """
    import numpy as np

    x = np.linspace(0.0, 1.0, 50_000)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        acc = 0.0
        for _ in range(5):
            acc += float(np.sin(x).sum() + np.sqrt(x).sum())
        for i in range(20_000):
            acc += i * 0.5
        out.append(time.perf_counter() - t0)
    return out


def reference_operation_s(repeats: int = 5) -> float:
    """Best of ``reference_timings(repeats)`` (s). Solve times divided by it survive a move to
    a faster or a busier machine."""
    return min(reference_timings(repeats))


def _error_result(task: RunTask, status: Status, message: str, elapsed: float = 0.0) -> Result:
    return Result(status=status, planner=task.planner_id, message=message, seed=task.seed,
                  solve_time_s=elapsed, problem=task.problem_name, params=dict(task.options or {}))


def _mb(n_bytes: int) -> str:
    return f"{n_bytes / 2**20:.0f}"


def _current_address_space() -> int:
    """Virtual size of this process in bytes (Linux ``/proc/self/statm``), 0 if unknown."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 0
    return pages * os.sysconf("SC_PAGE_SIZE")


def _status_kb(field: str) -> int | None:
    """A ``kB`` field of ``/proc/self/status`` in bytes, None if unknown."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _peak_address_space() -> int:
    """Peak virtual size of this process in bytes (``VmPeak`` of ``/proc/self/status``), 0 if unknown."""
    return _status_kb("VmPeak") or 0


@functools.cache
def _libc() -> Any:
    import ctypes

    return ctypes.CDLL(None, use_errno=True)


def _die_with_parent(parent_pid: int) -> None:
    """Ask Linux to SIGKILL this process when its parent dies (no orphaned hung planners)."""
    with contextlib.suppress(Exception):
        pr_set_pdeathsig = 1
        _libc().prctl(pr_set_pdeathsig, signal.SIGKILL)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(71)


def _enter_worker(parent_pid: int) -> None:
    """Once per worker process: die with the parent, own process group (a kill also ends anything
    the planner spawned), default signal handling, one-thread libraries."""
    _die_with_parent(parent_pid)
    os.setpgid(0, 0)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for var in THREAD_ENV_VARS:
        os.environ[var] = "1"


def _redirect_output(log_path: str) -> None:
    """Send this process's stdout and stderr (fds 1 and 2) to the run's log file."""
    log_fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    os.dup2(log_fd, 1)
    os.dup2(log_fd, 2)
    os.close(log_fd)
    # The parent's sys.stdout/err may be objects without a file descriptor (captured output).
    sys.stdout = open(1, "w", buffering=1, closefd=False)  # noqa: SIM115 - lives until os._exit
    sys.stderr = open(2, "w", buffering=1, closefd=False)  # noqa: SIM115
    import faulthandler

    if faulthandler.is_enabled():
        # e.g. under pytest: keep crash tracebacks, but in this run's log, not the parent's stderr
        faulthandler.enable(file=sys.stderr)


def _write_frame(fd: int, obj: Any) -> None:
    """Write ``obj`` pickled, after its length (8 bytes, little endian), to the blocking ``fd``."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(len(data).to_bytes(8, "little") + data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _read_frame(fd: int) -> Any:
    """The next frame ``_write_frame`` wrote to the blocking ``fd``; None at end of file."""
    def exactly(n: int) -> bytes | None:
        parts, left = [], n
        while left:
            chunk = os.read(fd, left)
            if not chunk:
                return None
            parts.append(chunk)
            left -= len(chunk)
        return b"".join(parts)

    head = exactly(8)
    body = None if head is None else exactly(int.from_bytes(head, "little"))
    return None if body is None else pickle.loads(body)


def _worker_main(read_fd: int, write_fd: int, parent_pid: int, max_runs: int | None) -> None:
    """Body of a forked worker: solve the tasks the parent sends, one at a time; never returns.

    Per task it writes ``("started",)`` once the problem is loaded (the time limit counts from
    there) and then ``("done", payload, retiring)``. It exits at the end of its task pipe, after
    ``max_runs`` runs, after a run that ended in an error (a planner that raised may have left
    its libraries in any state: the next run gets a fresh process), or once it maps more than the
    run's memory cap above its size when forked (``_grew_past_cap``)."""
    code = 0
    try:
        _enter_worker(parent_pid)
        runs, forked_vm = 0, _current_address_space()
        while max_runs is None or runs < max_runs:
            message = _read_frame(read_fd)
            if message is None:
                break
            task, log_path = message
            _redirect_output(log_path)
            runs += 1
            payload = _run_task_here(task, write_fd)
            # A problem that did not load (payload "record") leaves nothing behind; a planner error may.
            status = (payload.get("result") or {}).get("status")
            retiring = status == Status.ERROR.value or runs == max_runs or _grew_past_cap(task, forked_vm)
            _write_frame(write_fd, ("done", payload, retiring))
            if retiring:
                break
    except BaseException:  # noqa: BLE001 - the worker must never fall back into the parent's code
        code = 70
        with contextlib.suppress(BaseException):
            traceback.print_exc()
    finally:
        with contextlib.suppress(BaseException):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


def _grew_past_cap(task: RunTask, forked_vm: int) -> bool:
    """Whether this worker now maps more than the run's memory cap above its size when forked: what
    runs keep (caches, leaks) adds up over a worker's life, and each run's own cap is relative to
    the worker, so the worker retires rather than grow without bound."""
    if task.memory_limit_mb is None:
        return False
    return _current_address_space() - forked_vm > task.memory_limit_mb * 2**20


def _run_task_here(task: RunTask, write_fd: int) -> dict[str, Any]:
    """Load (cached) and solve ``task`` in this worker: the payload the parent turns into its record."""
    loaded, record = _prepare(task)
    if record is not None:
        return {"record": record}
    _write_frame(write_fd, ("started",))
    import resource

    start_vm = _current_address_space()
    old_limit = resource.getrlimit(resource.RLIMIT_AS)
    if task.memory_limit_mb is not None:
        limit = start_vm + int(task.memory_limit_mb * 2**20)
        resource.setrlimit(resource.RLIMIT_AS, (limit, old_limit[1]))
    try:
        timings = reference_timings(3) if task.time_reference else None
        start_rss = _reset_peak_rss()
        before = resource.getrusage(resource.RUSAGE_SELF)
        t0 = time.perf_counter()
        result = _solve_guarded(loaded, task, start_vm)
        solve_call_s = time.perf_counter() - t0
        usage = resource.getrusage(resource.RUSAGE_SELF)  # this worker, all its threads
        peak_rss = _peak_rss(usage)
    finally:
        resource.setrlimit(resource.RLIMIT_AS, old_limit)
    cpu = (usage.ru_utime + usage.ru_stime) - (before.ru_utime + before.ru_stime)
    return {"result": result.to_dict(), "solve_call_s": solve_call_s,
            "reference_s": min(timings) if timings else None,
            "reference_spread": max(timings) / min(timings) if timings else None,
            "cpu_s": cpu, "address_space_mb": [round(start_vm / 2**20, 1), round(_peak_address_space() / 2**20, 1)],
            "max_rss_growth_mb": max(0.0, (peak_rss - start_rss) / 2**20), "process_pid": os.getpid()}


def _solve_guarded(loaded: Any, task: RunTask, start_vm: int) -> Result:
    """``solve_loaded``, with whatever the planner raises turned into an error Result."""
    try:
        result = solve_loaded(loaded, task)
    except MemoryError as exc:
        result = _error_result(task, Status.ERROR, f"MemoryError: {exc}")
    except BaseException as exc:  # noqa: BLE001 - everything a planner throws becomes a Result
        tb = traceback.format_exc(limit=-3)
        result = _error_result(task, Status.ERROR, f"{type(exc).__name__}: {exc}")
        result.stats["traceback"] = tb
    if (task.memory_limit_mb is not None and result.status == Status.ERROR
            and result.message.startswith("MemoryError")):
        # solve_problem turns the planner's MemoryError into an error Result: name the cap
        result.message = (f"memory limit exceeded ({task.memory_limit_mb:g} MB above the worker's "
                          f"{_mb(start_vm)} MB; --memory-limit): {result.message}")
    return result


def _reset_peak_rss() -> int:
    """Reset this process's peak resident size to its current one (Linux ``clear_refs`` 5), so a
    worker's later run measures its own peak; returns the resident size now (bytes)."""
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
    rss = _status_kb("VmRSS")
    if rss is not None:
        return rss
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _peak_rss(usage: Any) -> int:
    """Peak resident size (bytes) since ``_reset_peak_rss``; ``ru_maxrss`` (the process's) if unknown."""
    hwm = _status_kb("VmHWM")
    return hwm if hwm is not None else usage.ru_maxrss * 1024


# Seconds a worker may take to load a problem it was not forked with before its run is an error.
_LOAD_LIMIT_S = 600.0


class _Worker:
    """The parent's side of one forked worker process (``_worker_main``) and of its current run.

    Forked from this process, it inherits what this process has loaded (planners, kernels, the
    problems loaded so far); it loads later problems itself. ``max_runs`` (None: no limit) runs
    later it exits; ``max_runs=1`` is a fresh process per run.
    """

    def __init__(self, max_runs: int | None = None) -> None:
        task_r, self._task_w = os.pipe()
        read_fd, write_fd = os.pipe()
        parent_pid = os.getpid()
        with contextlib.suppress(Exception):
            _libc()  # loaded once here, not in every worker
        pid = os.fork()
        if pid == 0:
            os.close(self._task_w)
            os.close(read_fd)
            _worker_main(task_r, write_fd, parent_pid, max_runs)
        os.close(task_r)
        os.close(write_fd)
        os.set_blocking(read_fd, False)
        self.pid, self.fd = pid, read_fd
        self.alive = True
        self.task: RunTask | None = None
        self._buffer = bytearray()

    def submit(self, task: RunTask) -> None:
        """Hand ``task`` to the idle worker; its deadline allows the load, then the time limit."""
        fd, self.log_path = tempfile.mkstemp(prefix="motionkit-run-", suffix=".log")
        os.close(fd)
        self.task, self.payload, self.retiring, self.eof = task, None, False, False
        self.started = time.perf_counter()
        self.started_wall = time.time()
        self.deadline = self.started + _LOAD_LIMIT_S
        _write_frame(self._task_w, (task, self.log_path))

    @property
    def done(self) -> bool:
        """The current run delivered its payload, or the worker's pipe closed."""
        return self.payload is not None or self.eof

    def read_available(self) -> None:
        """Drain whatever the worker has written so far (never blocks) and act on whole frames."""
        while not self.eof:
            try:
                chunk = os.read(self.fd, 1 << 20)
            except BlockingIOError:
                break
            except OSError as exc:
                if exc.errno == errno.EINTR:
                    continue
                raise
            if not chunk:
                self.eof = True
            self._buffer += chunk
        while len(self._buffer) >= 8:
            n = int.from_bytes(self._buffer[:8], "little")
            if len(self._buffer) < 8 + n:
                break
            frame = pickle.loads(bytes(self._buffer[8:8 + n]))
            del self._buffer[:8 + n]
            if frame[0] == "started":
                self.deadline = time.perf_counter() + self.task.time_limit + self.task.grace_s
            else:
                self.payload, self.retiring = frame[1], frame[2]

    def kill(self) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.pid, signal.SIGKILL)
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGKILL)

    def stop(self) -> None:
        """End the worker: idle ones exit at the end of their task pipe, busy ones are killed."""
        if not self.alive:
            return
        if self.task is not None:
            self.kill()
        self._retire()

    def _retire(self) -> None:
        self._close()
        _UNREAPED.append(self.pid)
        reap_finished()

    def _close(self) -> None:
        """The parent's ends of the worker's pipes; the worker serves no further run."""
        self.alive = False
        for fd in (self._task_w, self.fd):
            with contextlib.suppress(OSError):
                os.close(fd)

    def finish(self, timed_out: bool) -> dict[str, Any]:
        """The current run's record (after its payload, EOF, or a kill on timeout); the worker is
        idle again afterwards unless it died, was killed or retired."""
        wait_status = None
        if timed_out or self.payload is None:
            if timed_out:
                self.kill()
            _, wait_status = os.waitpid(self.pid, 0)
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.pid, signal.SIGKILL)  # the group may hold grandchildren
            self._close()
        elif self.retiring:
            self._retire()
        elapsed = time.perf_counter() - self.started
        log_tail = _read_tail(self.log_path)
        with contextlib.suppress(OSError):
            os.unlink(self.log_path)
        task, self.task = self.task, None
        return _run_record(task, self.payload, timed_out, wait_status, elapsed, self.started_wall, log_tail)


def _run_record(task: RunTask, payload: dict[str, Any] | None, timed_out: bool, wait_status: int | None,
                elapsed: float, started_wall: float, log_tail: str) -> dict[str, Any]:
    """The record of one run from its worker's payload, or from how the worker ended."""
    if payload is not None and "record" in payload:
        return payload["record"]  # the problem did not load in the worker: _prepare's record
    payload = payload if not timed_out else None
    if timed_out:
        result = _error_result(task, Status.TIMEOUT, f"killed after {elapsed:.2f} s (time limit "
                               f"{task.time_limit:g} s + grace {task.grace_s:g} s)", elapsed)
        record = result.to_dict()
    elif payload is not None:
        record = payload["result"]
    else:
        message = _describe_exit(wait_status, log_tail)
        if task.memory_limit_mb is not None and os.WIFSIGNALED(wait_status):
            # a native library that cannot allocate under RLIMIT_AS aborts or crashes
            message += f" (memory limit {task.memory_limit_mb:g} MB may have been hit; --memory-limit)"
        record = _error_result(task, Status.ERROR, message, elapsed).to_dict()
    payload = payload or {}
    record["run"] = run_metadata(task, elapsed, started_wall, payload.get("solve_call_s"),
                                 log_tail if record.get("status") != Status.SOLVED.value else "")
    for key in ("reference_s", "reference_spread", "address_space_mb", "cpu_s", "process_pid"):
        record["run"][key] = payload.get(key)
    record["run"]["max_rss_growth_mb"] = payload.get("max_rss_growth_mb")  # how far the run raised its peak RSS
    return record


_UNREAPED: list[int] = []


def reap_finished(block: bool = False) -> None:
    """Collect children that delivered their result and have exited since (all of them if ``block``)."""
    for pid in list(_UNREAPED):
        try:
            done, _ = os.waitpid(pid, 0 if block else os.WNOHANG)
        except ChildProcessError:
            done = pid
        if done:
            _UNREAPED.remove(pid)


atexit.register(reap_finished, True)


def _describe_exit(wait_status: int, log_tail: str) -> str:
    if os.WIFSIGNALED(wait_status):
        sig = os.WTERMSIG(wait_status)
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = str(sig)
        text = f"planner process killed by signal {name}"
        if sig == signal.SIGKILL:
            text += " (out of memory?)"
    else:
        text = f"planner process exited with code {os.WEXITSTATUS(wait_status)} without a result"
    lines = [line.strip() for line in log_tail.splitlines() if line.strip()]
    fatal = [line for line in lines if line.startswith("Fatal Python error")]
    if fatal or lines:
        text += ": " + (fatal[0] if fatal else lines[-1])[:300]
    return text


def _read_tail(path: str, max_bytes: int = 4000) -> str:
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - max_bytes))
            return f.read().decode("utf-8", "replace")
    except OSError:
        return ""


def run_metadata(task: RunTask, wall_time_s: float, started_at: float, solve_call_s: float | None,
                 log_tail: str = "") -> dict[str, Any]:
    """The ``"run"`` block of a record: how and where the run was executed.

    Keys: ``key``, ``fingerprint``, ``problem_ref``, ``problem_name``, ``planner_id``, ``planner_label``,
    ``options``, ``seed``, ``repeat``, ``time_limit_s``, ``grace_s``, ``wall_time_s`` (from
    handing the run to its worker process to its record, s: includes loading the problem when
    the worker had not yet), ``solve_call_s`` (time inside the worker's solve call, s; None when
    it never returned), ``started_at`` (Unix time), ``host``, ``worker_pid`` (the executing
    process: the one that forks the workers), ``process_pid`` (the worker process that ran it;
    None when it never reported), ``log_tail`` (captured
    stdout/stderr of runs that did not solve), ``reference_s`` (set by the executor:
    ``reference_operation_s`` timed in the run's process, with ``RunTask.time_reference``),
    ``reference_spread`` (max / min of those timings: the noise of the moment), ``memory_limit_mb``
    (the cap the run had, MB above its worker's address space; None: none),
    ``address_space_mb`` ([virtual size at the run's start, peak virtual size of its worker
    process so far], MB), ``cpu_s`` (user + system CPU time of the run in its process, all
    threads, s; more than the wall time means the planner ran threads) and ``max_rss_growth_mb``
    (how far the run raised its process's peak resident size, MB; the peak is reset before each run).
    """
    return {
        "key": task.key,
        "fingerprint": task.fingerprint,
        "problem_ref": task.problem,
        "problem_name": task.problem_name,
        "planner_id": task.planner_id,
        "planner_label": task.planner_label,
        "options": task.options,
        "seed": task.seed,
        "repeat": task.repeat,
        "time_limit_s": task.time_limit,
        "grace_s": task.grace_s,
        "wall_time_s": wall_time_s,
        "solve_call_s": solve_call_s,
        "started_at": started_at,
        "host": socket.gethostname(),
        "worker_pid": os.getpid(),
        "log_tail": log_tail[-2000:],
        "reference_s": None,
        "reference_spread": None,
        "memory_limit_mb": task.memory_limit_mb,
        "address_space_mb": None,
        "cpu_s": None,
        "max_rss_growth_mb": None,
        "process_pid": None,
    }


def _prepare(task: RunTask) -> tuple[Any, dict[str, Any] | None]:
    """Load the task's problem in this process; on failure return the error record instead."""
    t0 = time.time()
    try:
        import_plugins(task.imports)
        loaded = load_cached(task.problem)
    except Exception as exc:  # noqa: BLE001 - a bad problem file is the run's error, not the batch's
        result = _error_result(task, Status.ERROR, f"could not load problem: {type(exc).__name__}: {exc}")
        record = result.to_dict()
        record["run"] = run_metadata(task, 0.0, t0, None)
        return None, record
    with contextlib.suppress(Exception):
        # Per-robot work (sphere cover, motion bound, mesh hulls, kernel signatures) once in this
        # process, inherited by every forked run; a robot it fails on is the run's to report.
        from motionkit.planners.warmup import prepare_problem

        prepare_problem(loaded.problem, _task_options(loaded, task))
    return loaded, None


def _task_options(loaded: Any, task: RunTask) -> Any:
    """The validated options ``task``'s planner will run with (as ``solve_loaded`` picks them)."""
    from motionkit.planners.registry import get_planner

    if task.options is not None:
        options = task.options
    else:
        options = next((opts for pid, opts in loaded.planners if pid == task.planner_id), {})
    return get_planner(task.planner_id).options(**dict(options))


def execute_task(task: RunTask) -> dict[str, Any]:
    """Run one task to completion in a fresh worker process of its own (blocking); its record.

    This is what a dask worker runs; the local executor uses the same pieces without blocking.
    """
    loaded, record = _prepare(task)
    if record is not None:
        return record
    prepare_to_fork()
    with single_threaded_runs():
        worker = _Worker(max_runs=1)
    worker.submit(task)
    while True:
        worker.read_available()
        if worker.done:
            return worker.finish(timed_out=False)
        remaining = worker.deadline - time.perf_counter()
        if remaining <= 0:
            return worker.finish(timed_out=True)
        with contextlib.suppress(InterruptedError):
            select.select([worker.fd], [], [], min(remaining, 0.5))


# ---------------------------------------------------------------------------------------------
# Executors


class Executor:
    """Runs tasks and yields ``(task, record)`` as each finishes (in completion order)."""

    workers: int = 1

    def run(self, tasks: Sequence[RunTask]) -> Iterator[tuple[RunTask, dict[str, Any]]]:
        raise TypeError(f"{type(self).__name__} does not implement run()")

    def close(self) -> None:
        """Release workers/cluster; the base executor holds nothing."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class LocalExecutor(Executor):
    """Up to ``workers`` forked worker processes, each solving one run at a time.

    This process imports every planner module and the heavy libraries they use
    (``PRELOAD_MODULES``) and loads a run's problem before it forks a worker for it, so a worker
    starts with everything in memory; it loads later problems itself (cached). A worker serves
    runs until one ends in an error, is killed at its time limit or dies (the next run then gets
    a new worker), or until ``runs_per_worker`` runs (None: no limit; 1: a fresh process per
    run). Each worker is single-threaded (``single_threaded_runs``).

    Why workers are kept: a forked process writes to the pages it shares with its parent as it
    runs (reference counts, caches), and each first write copies a page. A fresh process per run
    paid that and the fork (page tables of a 300-800 MB parent) every run: on 350 catalog-Panda
    MBM runs, 58 ms wall per run for a 39 ms median solve, against 26 ms in one process.
    """

    workers: int = 1
    runs_per_worker: int | None = None
    _busy: dict[int, _Worker] = field(default_factory=dict, init=False, repr=False)
    _idle: list[_Worker] = field(default_factory=list, init=False, repr=False)
    _forked: bool = field(default=False, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.runs_per_worker is not None and self.runs_per_worker < 1:
            raise ValueError(f"runs_per_worker must be >= 1 or None, got {self.runs_per_worker}")

    def run(self, tasks: Sequence[RunTask]) -> Iterator[tuple[RunTask, dict[str, Any]]]:
        """Runs start in the given order; records are yielded as runs finish.

        Free slots are refilled before a finished record is handed to the caller, so the
        caller's work per record (writing files, a progress bar) never keeps a core idle.
        """
        pending = deque(tasks)
        finished: deque[tuple[RunTask, dict[str, Any]]] = deque()
        threads = contextlib.ExitStack()
        try:
            while pending or self._busy or finished:
                while pending and len(self._busy) < self.workers:
                    task = pending.popleft()
                    worker = self._submit(task, finished, threads)
                    if worker is not None:
                        self._busy[worker.fd] = worker
                if finished:
                    yield finished.popleft()
                    continue
                if self._busy:
                    self._collect(finished)
        finally:
            self.close()
            threads.close()

    def _submit(self, task: RunTask, finished: deque, threads: contextlib.ExitStack) -> _Worker | None:
        """Hand ``task`` to an idle worker, or to a new one forked after loading its problem here;
        None, with the error record queued, when the problem does not load."""
        while self._idle:
            worker = self._idle.pop()
            try:
                worker.submit(task)
                return worker
            except OSError:  # it died while idle (EPIPE): retire it and try the next
                worker.stop()
        loaded, record = _prepare(task)
        if record is not None:
            finished.append((task, record))
            return None
        if not self._forked:
            prepare_to_fork()
            threads.enter_context(single_threaded_runs())
            self._forked = True
        worker = _Worker(self.runs_per_worker)
        worker.submit(task)
        return worker

    def _collect(self, finished: deque) -> None:
        """Wait (at most 0.25 s, or to the nearest deadline) and queue the records of finished runs."""
        now = time.perf_counter()
        wait = max(0.0, min(min(w.deadline for w in self._busy.values()) - now, 0.25))
        try:
            ready, _, _ = select.select(list(self._busy), [], [], wait)
        except InterruptedError:
            ready = []
        now = time.perf_counter()
        for fd, worker in list(self._busy.items()):
            if fd in ready:
                worker.read_available()
            if worker.done or now >= worker.deadline:
                if not worker.done:
                    worker.read_available()  # a result may have arrived while we were busy
                del self._busy[fd]
                finished.append((worker.task, worker.finish(timed_out=not worker.done)))
                if worker.alive:
                    self._idle.append(worker)

    def close(self) -> None:
        for worker in [*self._busy.values(), *self._idle]:
            worker.stop()
        self._busy.clear()
        self._idle.clear()
        self._forked = False
        reap_finished(block=True)


class ExecutorConnectError(ConnectionError):
    """The dask scheduler could not be reached (bad address, nothing listening, timeout)."""


class DaskExecutor(Executor):
    """Runs each task as one dask task (``execute_task``) on a dask.distributed cluster.

    ``address``: a scheduler address (``tcp://host:8786``) or ``"local"`` for a LocalCluster of
    ``workers`` single-threaded worker processes on this machine.
    """

    def __init__(self, address: str, workers: int = 2, connect_timeout_s: float = 20.0) -> None:
        from dask.distributed import Client, LocalCluster

        self.address = address
        self._cluster = None
        if address == "local":
            self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None, silence_logs=logging.CRITICAL)
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(address, timeout=connect_timeout_s)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ExecutorConnectError(f"cannot connect to the dask scheduler at {address!r}: "
                                           f"{' '.join(str(exc).split())}") from None
        self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                  self._client.scheduler_info().get("workers", {}).values()))
        with contextlib.suppress(Exception):
            # Every worker imports the planners and their libraries now, all at once, rather
            # than in its first task (a worker that cannot is told so by its runs' errors).
            self._client.run(prepare_to_fork)

    def run(self, tasks: Sequence[RunTask]) -> Iterator[tuple[RunTask, dict[str, Any]]]:
        from dask.distributed import as_completed

        futures = {}
        for i, task in enumerate(tasks):
            # Decreasing priority keeps the given order (longest first) when workers pick tasks.
            fut = self._client.submit(execute_task, task, key=f"motionkit-run-{task.key}-{uuid.uuid4().hex[:12]}",
                                      pure=False, retries=0, priority=len(tasks) - i)
            futures[fut] = task
        try:
            for fut in as_completed(list(futures)):
                task = futures[fut]
                try:
                    record = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker is this run's error
                    message = f"dask task failed: {type(exc).__name__}: {exc}"
                    result = _error_result(task, Status.ERROR, message)
                    record = result.to_dict()
                    record["run"] = run_metadata(task, 0.0, time.time(), None)
                yield task, record
        finally:
            for fut in futures:
                if not fut.done():
                    fut.cancel()

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._client.close()
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close()


def make_executor(workers: int = 1, dask: str | None = None, runs_per_worker: int | None = None) -> Executor:
    """The local process pool, or a dask executor when ``dask`` is an address or ``"local"``
    (``runs_per_worker``: local workers only, see ``LocalExecutor``)."""
    if dask:
        return DaskExecutor(dask, workers=max(1, workers))
    return LocalExecutor(workers=workers, runs_per_worker=runs_per_worker)
