"""OMPL-style benchmark logs of a comparison, one per problem, and the Planner Arena database.

The format is the one OMPL's ``Benchmark::saveResultsToFile`` writes and
``ompl.tools.readBenchmarkLog(db, files, moveitformat=False)`` reads: a header (library
version, experiment name, experiment properties, host, date, setup and CPU blocks, seed, time
and memory limit, runs per planner, total time, enum types), then per planner its settings, the
run properties with their SQL types, one line of ``value; `` per run and, for planners that
recorded them, the progress properties and one line of ``value,...,;`` samples per run, closed
by a ``.`` line. A missing value is an empty field (read as NULL).

Run properties carry OMPL's names where the meaning matches (``time``, ``solved``, ``status``
with OMPL's ``PlannerStatus`` enum, ``approximate solution``, ``correct solution``, ``solution
length``, ``simplified solution length``, ``simplification time``, ``solution segments``,
``solution clearance``, ``best cost``, ``iterations``, ``memory``) and our own names for the
rest; ``RUN_PROPERTIES`` lists them and docs/FORMATS.md section 4 says what each one holds.
``time`` is the planner's search stage only (OMPL's ``time`` is the time inside
``Planner::solve``); our set-up, validation and time parameterization are separate properties.
The database is built with OMPL's own reader and ``computeViews`` (the
``bestPlannerConfigs`` and ``bestPlannerConfigsPerExperiment`` views Planner Arena reads).

No host name and no absolute path is written unless ``reveal_host=True``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import math
import platform
import socket
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

OMPL_STATUS_ENUM = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
                    "Approximate solution", "Exact solution", "Crash", "Unknown status", "Unknown status")
"""``ompl::base::PlannerStatus::StatusType`` in order, as OMPL's own logs write the ``status`` enum."""

OUTCOME_ENUM = ("solved", "failed", "infeasible", "timeout", "error")
"""motionkit's ``Status`` values: the ``outcome`` enum."""

# our status -> OMPL's PlannerStatus; "failed" (no valid solution, for any other reason) has no
# OMPL counterpart and is "Unknown status"; "infeasible" is an invalid start or goal.
_TO_OMPL_STATUS = {"solved": "Exact solution", "timeout": "Timeout", "error": "Crash",
                   "failed": "Unknown status", "infeasible": "Invalid goal"}

PROGRESS_INTERVAL_S = 0.05
"""Time between progress samples of the anytime OMPL planners (OMPL's ``timeBetweenUpdates``)."""


@dataclass(frozen=True)
class RunView:
    """One run as the log sees it: its CSV/report row (``compare.record_row``) and its record
    (the Result JSON with the ``run`` block)."""

    row: dict[str, Any]
    record: dict[str, Any]

    @property
    def stats(self) -> dict[str, Any]:
        return self.record.get("stats") or {}

    def stat(self, *keys: str) -> Any:
        """The first of ``keys`` present in the Result's stats, else None."""
        return next((self.stats[k] for k in keys if self.stats.get(k) is not None), None)


def _ompl_status(run: RunView) -> int:
    status = str(run.row.get("status", "error"))
    name = _TO_OMPL_STATUS.get(status, "Unknown status")
    if status == "infeasible" and str(run.stat("infeasible_at") or "") == "start":
        name = "Invalid start"
    return OMPL_STATUS_ENUM.index(name)


def _search_time(run: RunView) -> Any:
    """The search stage's time (s) when the planner records its stages, else its whole solve time."""
    return run.stat("search_time_s") if run.stat("search_time_s") is not None else run.row.get("solve_time_s")


def _solution_length(run: RunView) -> Any:
    """The length of the path the search returned (before simplification when there was one)."""
    if run.row.get("status") != "solved":
        return None
    raw = run.stat("raw_path_length_rad", "raw_path_length_m", "raw_path_length")
    return raw if raw is not None else run.row.get("path_length")


def _simplified_length(run: RunView) -> Any:
    if run.row.get("status") != "solved" or run.stat("raw_path_length_rad", "raw_path_length_m") is None:
        return None
    return run.row.get("path_length")


def _segments(run: RunView) -> Any:
    waypoints = run.stat("waypoints")
    if run.row.get("status") != "solved" or waypoints is None:
        return None
    return max(int(waypoints) - 1, 0)


def _best_cost(run: RunView) -> Any:
    """The planner's best cost at the end (the last finite progress sample, as OMPL's ``best
    cost`` property), else the run's cost, else the OMPL path's length."""
    finite = [c for _, c in _progress(run) if math.isfinite(c)]
    if finite:
        return finite[-1]
    if run.row.get("status") != "solved":
        return None
    return run.row.get("cost") if run.row.get("cost") is not None else run.stat("ompl_cost")


def _solved_only(key: str) -> Callable[[RunView], Any]:
    return lambda run: run.row.get(key) if run.row.get("status") == "solved" else None


RUN_PROPERTIES: tuple[tuple[str, str, Callable[[RunView], Any]], ...] = (
    # (name in the log -> column name with "_" for " ", SQL type, value)
    ("time", "REAL", _search_time),
    ("solved", "BOOLEAN", lambda r: r.row.get("status") == "solved"),
    ("status", "ENUM", _ompl_status),
    ("outcome", "ENUM", lambda r: OUTCOME_ENUM.index(s) if (s := r.row.get("status")) in OUTCOME_ENUM
     else OUTCOME_ENUM.index("error")),
    ("approximate solution", "BOOLEAN", lambda r: False),
    ("correct solution", "BOOLEAN", lambda r: r.row.get("valid")),
    ("solution length", "REAL", _solution_length),
    ("simplified solution length", "REAL", _simplified_length),
    ("simplification time", "REAL", lambda r: r.stat("simplify_time_s") or 0.0),
    ("solution segments", "INTEGER", _segments),
    ("solution clearance", "REAL", lambda r: r.row.get("min_clearance_m")),
    ("best cost", "REAL", _best_cost),
    ("iterations", "INTEGER", lambda r: r.stat("iterations")),
    ("memory", "REAL", lambda r: (r.record.get("run") or {}).get("max_rss_growth_mb")),
    ("setup time", "REAL", lambda r: r.stat("setup_time_s")),
    ("validation time", "REAL", lambda r: r.stat("validation_time_s")),
    ("time parameterization time", "REAL", lambda r: r.stat("trajectory_time_s")),
    ("solve time", "REAL", lambda r: r.row.get("solve_time_s")),
    ("wall time", "REAL", lambda r: r.row.get("wall_time_s")),
    ("trajectory duration", "REAL", _solved_only("duration_s")),
    ("ik solutions", "INTEGER", _solved_only("n_solutions")),
    ("seed", "INTEGER", lambda r: r.row.get("seed")),
)

PROGRESS_PROPERTIES: tuple[tuple[str, str], ...] = (("best cost", "REAL"), ("time", "REAL"))
"""Per progress sample: the best cost so far and the time since the search started (s), read
from ``Result.stats["progress"]`` ([[time_s, best_cost], ...])."""


def _one_token(text: str) -> str:
    """OMPL reads the experiment name and host as the last space-separated token."""
    return "_".join(str(text).split()) or "unnamed"


def _field(value: Any, sql_type: str) -> str:
    """One value as the log writes it; empty (NULL) for None, non-finite numbers and values that
    are not one number (a planner's stat may be a list, e.g. iterations per restart)."""
    if value is None:
        return ""
    if sql_type == "BOOLEAN":
        return "1" if value else "0"
    try:
        number = float(value)
    except (TypeError, ValueError):
        return ""
    if not math.isfinite(number):
        return ""
    return str(int(number)) if sql_type in ("INTEGER", "ENUM") else repr(number)


def _cpu_info() -> str:
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def package_version(name: str = "motionkit") -> str:
    """The installed version of distribution ``name`` (importlib.metadata), or "unknown"."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "unknown"


def _progress(run: RunView) -> list[tuple[float, float]]:
    samples = run.stats.get("progress")
    if not isinstance(samples, list):
        return []
    out = []
    for s in samples:
        with contextlib.suppress(TypeError, ValueError, IndexError):
            out.append((float(s[0]), float(s[1])))
    return out


def _write_planner(w: Callable[[str], Any], planner: str, runs: list[RunView], opts: dict[str, Any]) -> None:
    w(_one_token(planner) + "\n")
    w(f"{len(opts)} common properties\n")
    for k in sorted(opts):
        w(f"{_one_token(k)} = {' '.join(str(opts[k]).split())}\n")
    w(f"{len(RUN_PROPERTIES)} properties for each run\n")
    for name, sql_type, _ in RUN_PROPERTIES:
        w(f"{name} {sql_type}\n")
    w(f"{len(runs)} runs\n")
    for run in runs:
        w("".join(_field(value(run), t) + "; " for _, t, value in RUN_PROPERTIES) + "\n")
    progress = [_progress(run) for run in runs]
    if any(progress):
        w(f"{len(PROGRESS_PROPERTIES)} progress properties for each run\n")
        for name, sql_type in PROGRESS_PROPERTIES:
            w(f"{name} {sql_type}\n")
        w(f"{len(runs)} runs\n")
        for samples in progress:
            # one sample per time: the reader's primary key is (run, time)
            unique = {round(t, 9): c for t, c in samples}
            w("".join(f"{_field(c, 'REAL')},{_field(t, 'REAL')},;" for t, c in sorted(unique.items())) + "\n")
    w(".\n")


def format_benchmark_log(experiment: str, runs: Iterable[RunView], *, setup: str = "",
                         properties: dict[str, str] | None = None,
                         settings: dict[str, dict[str, Any]] | None = None, seed: int = 0,
                         time_limit_s: float = 0.0, memory_limit_mb: float = 0.0,
                         total_time_s: float = 0.0, host: str | None = None) -> str:
    """The text of one OMPL benchmark log.

    ``runs``: the runs of one problem; their row's ``planner`` groups them. ``properties``:
    experiment properties (name -> text, e.g. ``length_unit``). ``settings``: per planner
    label, option name -> value (written as common properties). ``host``: written as the host
    name when given, else "unspecified".
    """
    by_planner: dict[str, list[RunView]] = {}
    for run in runs:
        by_planner.setdefault(str(run.row["planner"]), []).append(run)
    runs_per_planner = max((len(v) for v in by_planner.values()), default=0)
    now = _dt.datetime.now().strftime("%Y-%m-%d %H:%M:%S")
    out = io.StringIO()
    w = out.write
    w(f"MotionKit version {package_version()}\n")
    w(f"Experiment {_one_token(experiment)}\n")
    props = properties or {}
    w(f"{len(props)} experiment properties\n")
    for name in sorted(props):
        w(f"{_one_token(name)} VARCHAR(128) = {' '.join(str(props[name]).split())}\n")
    w(f"Running on {_one_token(host) if host else 'unspecified'}\n")
    w(f"Starting at {now}\n")
    w("<<<|\n" + (setup.rstrip("\n") + "\n" if setup else "") + "|>>>\n")
    w("<<<|\n" + _cpu_info() + "\n|>>>\n")
    w(f"{int(seed)} is the random seed\n")
    w(f"{float(time_limit_s)!r} seconds per run\n")
    w(f"{float(memory_limit_mb)!r} MB per run\n")
    w(f"{runs_per_planner} runs per planner\n")
    w(f"{float(total_time_s)!r} seconds spent to collect the data\n")
    w("2 enum types\n")
    w("status|" + "|".join(OMPL_STATUS_ENUM) + "\n")
    w("outcome|" + "|".join(OUTCOME_ENUM) + "\n")
    w(f"{len(by_planner)} planners\n")
    for planner, planner_runs in by_planner.items():
        _write_planner(w, planner, planner_runs, (settings or {}).get(planner) or {})
    return out.getvalue()


def _setup_text(loaded: Any, reveal_host: bool) -> str:
    """The log's setup block: the problem, where it came from (library name, or file name only
    unless ``reveal_host``), the robot, the libraries' versions and the description."""
    from motionkit.problems.compare import path_length_unit

    if loaded is None:
        return ""
    path = Path(str(getattr(loaded, "path", "") or ""))
    where = str(path) if reveal_host else path.name
    robot = getattr(loaded, "robot", None)
    return (f"problem {loaded.name} (kind {loaded.kind}) from {where}\n"
            f"robot {getattr(robot, 'name', type(robot).__name__) if robot is not None else '-'}\n"
            f"solution length unit: {path_length_unit(loaded.kind) or '-'}\n"
            f"motionkit {package_version()}, ompl {package_version('ompl')}\n"
            + (getattr(loaded, "description", "") or ""))


def write_benchmark_logs(comparison: Any, folder: Path, *, reveal_host: bool = False) -> list[Path]:
    """One ``PROBLEM.log`` per problem of ``comparison`` and ``plannerarena.db`` built from them.

    ``reveal_host``: also write the host name and the problem files' absolute paths.
    """
    from motionkit.problems.compare import path_length_unit

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    runs_by_problem: dict[str, list[RunView]] = {}
    for row in comparison.rows():
        record = comparison.records.get(row["key"]) or {}
        runs_by_problem.setdefault(row["problem"], []).append(RunView(row, record))
    tasks_by_problem: dict[str, list[Any]] = {}
    for task in comparison.plan.tasks:
        tasks_by_problem.setdefault(task.problem_name, []).append(task)
    loaded_by_name = {p.name: p for p in comparison.plan.problems.values()}
    paths = []
    for problem, runs in runs_by_problem.items():
        tasks = tasks_by_problem.get(problem, [])
        loaded = loaded_by_name.get(problem)
        settings: dict[str, dict[str, Any]] = {}
        for t in tasks:
            rec = comparison.records.get(t.key) or {}
            settings.setdefault(t.planner_label, rec.get("params") or t.options or {})
        kind = runs[0].row.get("kind") or ""
        text = format_benchmark_log(
            problem, runs, setup=_setup_text(loaded, reveal_host), settings=settings,
            properties={"kind": kind or "-", "length_unit": path_length_unit(kind) or "-"},
            seed=min((t.seed for t in tasks), default=0),
            time_limit_s=max((t.time_limit for t in tasks), default=0.0),
            memory_limit_mb=max((t.memory_limit_mb or 0.0 for t in tasks), default=0.0),
            total_time_s=sum(float(r.row.get("wall_time_s") or 0.0) for r in runs),
            host=socket.gethostname() if reveal_host else None)
        path = folder / f"{_one_token(problem).replace('/', '-')}.log"
        tmp = path.with_suffix(".log.tmp")
        tmp.write_text(text)
        tmp.replace(path)
        paths.append(path)
    if paths:
        to_planner_arena_db(paths, folder / "plannerarena.db")
    return paths


def to_planner_arena_db(logs: list[Path], db_path: Path) -> Path | None:
    """Build a Planner Arena SQLite database from logs with OMPL's own reader, then its views
    (``computeViews``, as ``ompl_benchmark_statistics`` does); None without OMPL."""
    try:
        from ompl.tools import computeViews, readBenchmarkLog
    except ImportError:
        return None
    tmp = db_path.with_suffix(".db.tmp")
    tmp.unlink(missing_ok=True)
    with contextlib.redirect_stdout(io.StringIO()):  # the reader prints a line per file/planner
        readBenchmarkLog(str(tmp), [str(p) for p in logs], moveitformat=False)
        computeViews(str(tmp), False)
    tmp.replace(db_path)
    return db_path
