"""OMPL-style benchmark logs of a comparison, one per problem, for Planner Arena.

The format is the one OMPL's ``Benchmark::saveResultsToFile`` writes and
``ompl.tools.readBenchmarkLog(db, files, moveitformat=False)`` reads: a header (library
version, experiment name, host, date, setup and CPU blocks, seed, time and memory limit, runs
per planner, total time, enum types), then per planner its settings, the run properties with
their SQL types and one line of ``value; `` per run, closed by a ``.`` line. A missing value
is written as an empty field (read as NULL).

Run properties (column names in the ``runs`` table): ``time`` (solve time, s), ``solved``,
``status`` (enum: solved, failed, infeasible, timeout, error), ``valid``, ``cost``,
``path_length``, ``duration`` (s), ``n_solutions``, ``min_clearance`` (m), ``wall_time`` (s,
including process start), ``seed``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import math
import platform
import socket
from collections.abc import Iterable
from pathlib import Path
from typing import Any

STATUS_ENUM = ("solved", "failed", "infeasible", "timeout", "error")

RUN_PROPERTIES: tuple[tuple[str, str, str], ...] = (
    # (name in the log, SQL type, row key)
    ("time", "REAL", "solve_time_s"),
    ("solved", "BOOLEAN", "_solved"),
    ("status", "ENUM", "_status"),
    ("valid", "BOOLEAN", "valid"),
    ("cost", "REAL", "cost"),
    ("path length", "REAL", "path_length"),
    ("duration", "REAL", "duration_s"),
    ("n solutions", "INTEGER", "n_solutions"),
    ("min clearance", "REAL", "min_clearance_m"),
    ("wall time", "REAL", "wall_time_s"),
    ("seed", "INTEGER", "seed"),
)


def _one_token(text: str) -> str:
    """OMPL reads the experiment name and host as the last space-separated token."""
    return "_".join(str(text).split()) or "unnamed"


def _field(value: Any, sql_type: str) -> str:
    if value is None:
        return ""
    if sql_type == "BOOLEAN":
        return "1" if value else "0"
    if sql_type in ("INTEGER", "ENUM"):
        return str(int(value))
    value = float(value)
    return "" if not math.isfinite(value) else repr(value)


def _cpu_info() -> str:
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def format_benchmark_log(experiment: str, rows: Iterable[dict[str, Any]], *, setup: str = "",
                         settings: dict[str, dict[str, Any]] | None = None, seed: int = 0,
                         time_limit_s: float = 0.0, memory_limit_mb: float = 0.0,
                         total_time_s: float = 0.0, version: str = "0.1.0") -> str:
    """The text of one OMPL benchmark log.

    ``rows``: run rows (``compare.record_row``) of one problem; their ``planner`` groups them.
    ``settings``: per planner label, option name -> value (written as common properties).
    """
    rows = list(rows)
    by_planner: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        by_planner.setdefault(str(row["planner"]), []).append(row)
    runs_per_planner = max((len(v) for v in by_planner.values()), default=0)
    now = _dt.datetime.now().strftime("%Y-%m-%d %H:%M:%S")
    out = io.StringIO()
    w = out.write
    w(f"MotionKit version {version}\n")
    w(f"Experiment {_one_token(experiment)}\n")
    w("0 experiment properties\n")
    w(f"Running on {_one_token(socket.gethostname())}\n")
    w(f"Starting at {now}\n")
    w("<<<|\n" + (setup.rstrip("\n") + "\n" if setup else "") + "|>>>\n")
    w("<<<|\n" + _cpu_info() + "\n|>>>\n")
    w(f"{int(seed)} is the random seed\n")
    w(f"{float(time_limit_s)!r} seconds per run\n")
    w(f"{float(memory_limit_mb)!r} MB per run\n")
    w(f"{runs_per_planner} runs per planner\n")
    w(f"{float(total_time_s)!r} seconds spent to collect the data\n")
    w("1 enum types\n")
    w("status|" + "|".join(STATUS_ENUM) + "\n")
    w(f"{len(by_planner)} planners\n")
    for planner, planner_rows in by_planner.items():
        w(_one_token(planner) + "\n")
        opts = (settings or {}).get(planner) or {}
        w(f"{len(opts)} common properties\n")
        for k in sorted(opts):
            w(f"{_one_token(k)} = {' '.join(str(opts[k]).split())}\n")
        w(f"{len(RUN_PROPERTIES)} properties for each run\n")
        for name, sql_type, _ in RUN_PROPERTIES:
            w(f"{name} {sql_type}\n")
        w(f"{len(planner_rows)} runs\n")
        for row in planner_rows:
            status = str(row.get("status", "error"))
            values = dict(row)
            values["_solved"] = status == "solved"
            values["_status"] = STATUS_ENUM.index(status if status in STATUS_ENUM else "error")
            w("".join(_field(values.get(key), t) + "; " for _, t, key in RUN_PROPERTIES) + "\n")
        w(".\n")
    return out.getvalue()


def write_benchmark_logs(comparison: Any, folder: Path) -> list[Path]:
    """One ``PROBLEM.log`` per problem of ``comparison`` and ``plannerarena.db`` built from them."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows_by_problem: dict[str, list[dict[str, Any]]] = {}
    for row in comparison.rows():
        rows_by_problem.setdefault(row["problem"], []).append(row)
    tasks_by_problem: dict[str, list[Any]] = {}
    for task in comparison.plan.tasks:
        tasks_by_problem.setdefault(task.problem_name, []).append(task)
    loaded_by_name = {p.name: p for p in comparison.plan.problems.values()}
    paths = []
    for problem, rows in rows_by_problem.items():
        tasks = tasks_by_problem.get(problem, [])
        loaded = loaded_by_name.get(problem)
        settings: dict[str, dict[str, Any]] = {}
        for t in tasks:
            rec = comparison.records.get(t.key) or {}
            settings.setdefault(t.planner_label, rec.get("params") or t.options or {})
        setup = ""
        if loaded is not None:
            robot = getattr(loaded, "robot", None)
            setup = (f"problem {loaded.name} (kind {loaded.kind}) from {getattr(loaded, 'path', '')}\n"
                     f"robot {type(robot).__name__ if robot is not None else '-'}\n"
                     + (getattr(loaded, "description", "") or ""))
        total = sum(float(r.get("wall_time_s") or 0.0) for r in rows)
        text = format_benchmark_log(
            problem, rows, setup=setup, settings=settings,
            seed=min((t.seed for t in tasks), default=0),
            time_limit_s=max((t.time_limit for t in tasks), default=0.0),
            memory_limit_mb=max((t.memory_limit_mb or 0.0 for t in tasks), default=0.0),
            total_time_s=total)
        path = folder / f"{_one_token(problem).replace('/', '-')}.log"
        tmp = path.with_suffix(".log.tmp")
        tmp.write_text(text)
        tmp.replace(path)
        paths.append(path)
    if paths:
        to_planner_arena_db(paths, folder / "plannerarena.db")
    return paths


def to_planner_arena_db(logs: list[Path], db_path: Path) -> Path | None:
    """Build a Planner Arena SQLite database from logs with OMPL's own reader (None without OMPL)."""
    try:
        from ompl.tools import readBenchmarkLog
    except ImportError:
        return None
    tmp = db_path.with_suffix(".db.tmp")
    tmp.unlink(missing_ok=True)
    with contextlib.redirect_stdout(io.StringIO()):  # the reader prints a line per file/planner
        readBenchmarkLog(str(tmp), [str(p) for p in logs], moveitformat=False)
    tmp.replace(db_path)
    return db_path
