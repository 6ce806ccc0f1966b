"""Run planner runs in isolated processes with a hard time limit, locally or on dask.distributed.

A *run* is one planner on one problem file with one seed (``RunTask``). Whoever executes it —
the local scheduler in this process or a dask worker — loads the problem itself (cached per
process), then forks a fresh child that only solves it. The parent kills the child's process
group at ``time_limit + grace_s``; a child that raises, calls ``os._exit``, dies of a signal or
exceeds its memory limit becomes a Result with status ``error`` (or ``timeout``) carrying the
reason, and the batch goes on. Every run is single-threaded (its BLAS/OpenMP pools set to one
thread), so parallel runs do not oversubscribe the cores and answers do not depend on the
number of workers.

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
# One isolated run: fork, solve in the child, collect or kill in the parent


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


def _peak_address_space() -> int:
    """Peak virtual size of this process in bytes (``VmPeak`` of ``/proc/self/status``), 0 if unknown."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmPeak:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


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


def _child_main(task: RunTask, loaded: Any, write_fd: int, log_path: str, parent_pid: int) -> None:
    """Body of the forked child; never returns (``os._exit``)."""
    code = 0
    try:
        _die_with_parent(parent_pid)
        os.setpgid(0, 0)  # own process group, so a kill also ends anything the planner spawned
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        for var in THREAD_ENV_VARS:
            os.environ[var] = "1"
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
        start_vm = _current_address_space()
        if task.memory_limit_mb is not None:
            import resource

            limit = start_vm + int(task.memory_limit_mb * 2**20)
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        timings = reference_timings(3) if task.time_reference else None
        import resource

        peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # Linux: KiB
        t0 = time.perf_counter()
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
                              f"{_mb(start_vm)} MB; --memory-limit): "
                              f"{result.message}")
        usage = resource.getrusage(resource.RUSAGE_SELF)  # this child only, all its threads
        payload = {"result": result.to_dict(), "solve_call_s": time.perf_counter() - t0,
                   "reference_s": min(timings) if timings else None,
                   "reference_spread": max(timings) / min(timings) if timings else None,
                   "cpu_s": usage.ru_utime + usage.ru_stime,
                   "address_space_mb": [round(start_vm / 2**20, 1), round(_peak_address_space() / 2**20, 1)],
                   "max_rss_growth_mb": (usage.ru_maxrss - peak_kb) / 1024.0}
        data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        view = memoryview(data)
        while view:
            n = os.write(write_fd, view)
            view = view[n:]
        os.close(write_fd)
    except BaseException:  # noqa: BLE001 - the child must never fall back into the parent's code
        code = 70
        with contextlib.suppress(BaseException):
            traceback.print_exc()
    finally:
        with contextlib.suppress(BaseException):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


class _ChildRun:
    """A forked child solving one task; the parent side of the pipe and the deadline."""

    def __init__(self, task: RunTask, loaded: Any) -> None:
        self.task = task
        fd, self.log_path = tempfile.mkstemp(prefix="motionkit-run-", suffix=".log")
        os.close(fd)
        read_fd, write_fd = os.pipe()
        self.started = time.perf_counter()
        self.started_wall = time.time()
        parent_pid = os.getpid()
        with contextlib.suppress(Exception):
            _libc()  # loaded once here, not in every child
        pid = os.fork()
        if pid == 0:
            os.close(read_fd)
            _child_main(task, loaded, write_fd, self.log_path, parent_pid)
        os.close(write_fd)
        os.set_blocking(read_fd, False)
        self.pid = pid
        self.fd = read_fd
        self.chunks: list[bytes] = []
        self.eof = False
        self.deadline = self.started + task.time_limit + task.grace_s

    def read_available(self) -> None:
        """Drain whatever the child has written so far (never blocks)."""
        while not self.eof:
            try:
                chunk = os.read(self.fd, 1 << 20)
            except BlockingIOError:
                return
            except OSError as exc:
                if exc.errno == errno.EINTR:
                    continue
                raise
            if not chunk:
                self.eof = True
                os.close(self.fd)
            else:
                self.chunks.append(chunk)

    def kill(self) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.pid, signal.SIGKILL)
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGKILL)

    def _payload(self) -> dict[str, Any] | None:
        data = b"".join(self.chunks)
        if not data:
            return None
        try:
            return pickle.loads(data)
        except Exception:  # noqa: BLE001 - a truncated payload means the child died mid-write
            return None

    def finish(self, timed_out: bool) -> dict[str, Any]:
        """Build the run record (after EOF, or after a kill on timeout) and reap the child.

        A child that delivered its result is reaped later (``reap_finished``): its exit (the
        teardown of a large address space takes milliseconds) then overlaps the next run.
        """
        payload = None
        if timed_out:
            self.kill()
            _, wait_status = os.waitpid(self.pid, 0)
            # The group may hold grandchildren that still have the pipe open.
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.pid, signal.SIGKILL)
        else:
            payload = self._payload()
            if payload is None:
                _, wait_status = os.waitpid(self.pid, 0)
            else:
                _UNREAPED.append(self.pid)
                reap_finished()
        if not self.eof:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.eof = True
        elapsed = time.perf_counter() - self.started
        log_tail = _read_tail(self.log_path)
        with contextlib.suppress(OSError):
            os.unlink(self.log_path)
        task = self.task
        solve_call_s = None
        reference_s = reference_spread = address_space_mb = None
        cpu_s = growth_mb = None
        if timed_out:
            result = _error_result(task, Status.TIMEOUT,
                                   f"killed after {elapsed:.2f} s (time limit {task.time_limit:g} s "
                                   f"+ grace {task.grace_s:g} s)", elapsed)
            record = result.to_dict()
        elif payload is not None:
            record = payload["result"]
            solve_call_s = payload["solve_call_s"]
            reference_s = payload.get("reference_s")
            reference_spread = payload.get("reference_spread")
            address_space_mb = payload.get("address_space_mb")
            cpu_s = payload.get("cpu_s")
            growth_mb = payload.get("max_rss_growth_mb")
        else:
            message = _describe_exit(wait_status, log_tail)
            if task.memory_limit_mb is not None and os.WIFSIGNALED(wait_status):
                # a native library that cannot allocate under RLIMIT_AS aborts or crashes
                message += f" (memory limit {task.memory_limit_mb:g} MB may have been hit; --memory-limit)"
            result = _error_result(task, Status.ERROR, message, elapsed)
            record = result.to_dict()
        record["run"] = run_metadata(task, elapsed, self.started_wall, solve_call_s,
                                     log_tail if record.get("status") != Status.SOLVED.value else "")
        record["run"]["reference_s"] = reference_s
        record["run"]["reference_spread"] = reference_spread
        record["run"]["address_space_mb"] = address_space_mb
        record["run"]["cpu_s"] = cpu_s
        record["run"]["max_rss_growth_mb"] = growth_mb  # how far the solve raised the process's peak RSS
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
    ``options``, ``seed``, ``repeat``, ``time_limit_s``, ``grace_s``, ``wall_time_s`` (fork to
    reap, s), ``solve_call_s`` (time inside the child's solve call, s; None when it never
    returned), ``started_at`` (Unix time), ``host``, ``worker_pid``, ``log_tail`` (captured
    stdout/stderr of runs that did not solve), ``reference_s`` (set by the executor:
    ``reference_operation_s`` timed in the run's process, with ``RunTask.time_reference``),
    ``reference_spread`` (max / min of those timings: the noise of the moment), ``memory_limit_mb``
    (the cap the run had, MB above its worker's address space; None: none),
    ``address_space_mb`` ([virtual size at the run's start, peak virtual size], MB) and
    ``cpu_s`` (user + system CPU time of the run's process, all threads, s; more than the wall
    time means the planner ran threads).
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
    """Run one task to completion in an isolated child (blocking); returns its record.

    This is what a dask worker runs; the local executor uses the same pieces without blocking.
    """
    loaded, record = _prepare(task)
    if record is not None:
        return record
    prepare_to_fork()
    with single_threaded_runs():
        run = _ChildRun(task, loaded)
    while True:
        run.read_available()
        if run.eof:
            return run.finish(timed_out=False)
        remaining = run.deadline - time.perf_counter()
        if remaining <= 0:
            return run.finish(timed_out=True)
        with contextlib.suppress(InterruptedError):
            select.select([run.fd], [], [], min(remaining, 0.5))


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
    """Up to ``workers`` forked children at once, scheduled from this process.

    This process loads each problem once (cache) and imports every planner module and the
    heavy libraries they use (``PRELOAD_MODULES``) before the first fork, so a child starts
    with everything in memory: the cost per run is one fork (about 5 ms of this process's
    CPU, most of it copying page tables). Each child is single-threaded (``single_threaded_runs``).
    """

    workers: int = 1
    _running: dict[int, _ChildRun] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")

    def run(self, tasks: Sequence[RunTask]) -> Iterator[tuple[RunTask, dict[str, Any]]]:
        """Runs start in the given order; records are yielded as runs finish.

        Free slots are refilled before a finished record is handed to the caller, so the
        caller's work per record (writing files, a progress bar) never keeps a core idle.
        """
        pending = deque(tasks)
        finished: deque[tuple[RunTask, dict[str, Any]]] = deque()
        forked = False
        threads = contextlib.ExitStack()
        try:
            while pending or self._running or finished:
                while pending and len(self._running) < self.workers:
                    task = pending.popleft()
                    loaded, record = _prepare(task)
                    if record is not None:
                        finished.append((task, record))
                        continue
                    if not forked:
                        prepare_to_fork()
                        threads.enter_context(single_threaded_runs())
                        forked = True
                    child = _ChildRun(task, loaded)
                    self._running[child.fd] = child
                if finished:
                    yield finished.popleft()
                    continue
                if not self._running:
                    continue
                now = time.perf_counter()
                wait = max(0.0, min(min(c.deadline for c in self._running.values()) - now, 0.25))
                try:
                    ready, _, _ = select.select(list(self._running), [], [], wait)
                except InterruptedError:
                    ready = []
                for fd in ready:
                    child = self._running[fd]
                    child.read_available()
                    if child.eof:
                        del self._running[fd]
                        finished.append((child.task, child.finish(timed_out=False)))
                now = time.perf_counter()
                for fd, child in list(self._running.items()):
                    if now >= child.deadline:
                        child.read_available()  # a result may have arrived while we were busy
                        del self._running[fd]
                        finished.append((child.task, child.finish(timed_out=not child.eof)))
        finally:
            self.close()
            threads.close()

    def close(self) -> None:
        for child in self._running.values():
            child.kill()
            with contextlib.suppress(ChildProcessError):
                os.waitpid(child.pid, 0)
            with contextlib.suppress(OSError):
                os.close(child.fd)
            with contextlib.suppress(OSError):
                os.unlink(child.log_path)
        self._running.clear()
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


def make_executor(workers: int = 1, dask: str | None = None) -> Executor:
    """The local process pool, or a dask executor when ``dask`` is an address or ``"local"``."""
    if dask:
        return DaskExecutor(dask, workers=max(1, workers))
    return LocalExecutor(workers=workers)
