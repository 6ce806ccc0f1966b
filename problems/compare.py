"""``motionkit compare``: run planners on a suite of problem files and write a comparison.

Output directory layout (``--out DIR``):

- ``runs/KEY.json``: one record per run (``Result.to_dict()`` plus a ``"run"`` block, see
  ``executor.run_metadata``), written atomically (tmp file + ``os.replace``). A record that is
  already there is kept and never recomputed: re-running the same command resumes. (A record
  of the same key whose ``fingerprint`` differs — another problem file, MoveIt scene or
  request, mesh, robot URDF/SRDF, options, seed, time limit or motionkit version; see
  ``executor.run_fingerprint`` — is recomputed.)
- Every run has a memory cap (``executor.DEFAULT_MEMORY_LIMIT_MB`` of address space above its
  worker's, ``--memory-limit MB`` to change it, ``0`` for none); a run past it is an ``error``
  whose message says "memory limit", and the batch goes on.
- ``results.csv``: one row per run with the key figures (``CSV_COLUMNS``).
- ``benchmark/PROBLEM.log``: an OMPL benchmark log per problem, and ``benchmark/plannerarena.db``
  built from them by ``ompl.tools.readBenchmarkLog`` (open it in Planner Arena).
- ``report.html``: the self-contained HTML report (``report.write_report``).

Suites are YAML files (``problems/suites/NAME.yaml``): ``name``, ``description``, ``problems``
(paths or glob patterns relative to the problem library, or ``{path, planners}`` entries) and
optional ``planners`` (planner overrides), ``repeat``, ``seed``, ``time_limit`` and
``volatile`` (planners whose answers depend on timing; see ``regress``).
"""

from __future__ import annotations

import argparse
import csv
import glob
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from motionkit.planners.payloads import Figures, path_length_unit, upgrade_v1
from motionkit.problems.errors import ProblemError
from motionkit.problems.executor import (
    DEFAULT_MEMORY_LIMIT_MB,
    ExecutorConnectError,
    RunTask,
    inputs_digest,
    load_cached,
    make_executor,
    problem_ref_for,
    problem_source_files,
    run_fingerprint,
)
from pydantic import BaseModel, ConfigDict, Field, ValidationError


class CompareInputError(ValueError):
    """Bad input to ``compare``/``regress``: unknown suite, missing file, bad option value."""


# ---------------------------------------------------------------------------------------------
# Suites


class PlannerChoice(BaseModel):
    """A planner to run: registry ``id``, optional ``options`` and a ``label`` for reports."""

    model_config = ConfigDict(extra="forbid")
    id: str
    options: dict[str, Any] | None = None
    label: str | None = None


class SuiteEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")
    path: str
    planners: list[PlannerChoice] | None = None


class SuiteFile(BaseModel):
    """Schema of ``problems/suites/NAME.yaml`` (unknown keys are errors)."""

    model_config = ConfigDict(extra="forbid")
    name: str
    description: str = ""
    problems: list[str | SuiteEntry] = Field(min_length=1)
    planners: list[PlannerChoice] | None = None
    repeat: int | None = Field(default=None, ge=1)
    seed: int | None = None
    time_limit: float | None = Field(default=None, gt=0)
    volatile: list[str] = Field(default_factory=list)
    """Planner ids (or ``"PROBLEM | PLANNER"``) whose answers depend on timing (time-budgeted
    searches): ``regress`` checks them loosely (status and figures within 25 %, no hash)."""


@dataclass
class SuiteProblem:
    path: Path
    planners: list[PlannerChoice] | None = None


@dataclass
class Suite:
    """A resolved suite: problem files (absolute) and the suite-level settings."""

    name: str
    description: str = ""
    problems: list[SuiteProblem] = field(default_factory=list)
    planners: list[PlannerChoice] | None = None
    repeat: int | None = None
    seed: int | None = None
    time_limit: float | None = None
    source: str = ""
    volatile: list[str] = field(default_factory=list)


def suites_root() -> Path:
    """Folder of the built-in suites inside the installed package."""
    return Path(__file__).resolve().parent / "suites"


def list_suites() -> list[str]:
    """Names of the built-in suites."""
    return sorted(p.stem for p in suites_root().glob("*.yaml"))


def _is_problem_file(path: Path) -> bool:
    """True for a YAML file with a top-level ``kind`` (scene files and the like are skipped)."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return True  # let the loader report the real error
    return isinstance(data, dict) and "kind" in data


def _is_glob(pattern: str) -> bool:
    return any(c in pattern for c in "*?[")


def _expand(pattern: str, base: Path, *, where: str) -> list[Path]:
    if _is_glob(pattern):
        hits = sorted(Path(p) for p in glob.glob(str(base / pattern), recursive=True))
        return [p.resolve() for p in hits if p.is_file() and _is_problem_file(p)]
    path = base / pattern
    if not path.is_file():
        raise CompareInputError(f"{where}: problem file {pattern!r} not found (looked in {base})")
    return [path.resolve()]


def load_suite(path: Path) -> Suite:
    """Parse a suite file.

    Problem paths and glob patterns of a built-in suite are relative to the library; those of
    any other suite file are relative to its folder (a plain path not found there is looked up
    in the library).
    """
    from motionkit.problems.executor import library_root

    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise CompareInputError(f"{path}: not valid YAML: {exc}".splitlines()[0]) from None
    try:
        spec = SuiteFile.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        raise CompareInputError(f"{path}: {loc}: {err['msg']}") from None
    suite = Suite(name=spec.name, description=spec.description, planners=spec.planners,
                  repeat=spec.repeat, seed=spec.seed, time_limit=spec.time_limit, source=str(path),
                  volatile=list(spec.volatile))
    root = library_root()
    for item in spec.problems:
        entry = SuiteEntry(path=item) if isinstance(item, str) else item
        here = Path(path).resolve().parent
        if here == suites_root() or not ((here / entry.path).exists() or _is_glob(entry.path)):
            base = root
        else:
            base = here
        for p in _expand(entry.path, base, where=str(path)):
            suite.problems.append(SuiteProblem(path=p, planners=entry.planners))
    if not suite.problems:
        raise CompareInputError(f"{path}: the suite matches no problem file")
    return suite


def resolve_inputs(items: list[str]) -> Suite:
    """Suite names, suite files, problem files or folders of problem files -> one suite."""
    if not items:
        raise CompareInputError("no suite or problem file given")
    suites: list[Suite] = []
    loose: list[SuiteProblem] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            found = [p.resolve() for p in sorted(path.rglob("*.yaml")) if _is_problem_file(p)]
            if not found:
                raise CompareInputError(f"{item}: no problem files in this folder")
            loose.extend(SuiteProblem(path=p) for p in found)
        elif path.is_file():
            try:
                data = yaml.safe_load(path.read_text()) if path.suffix in (".yaml", ".yml") else None
            except (yaml.YAMLError, UnicodeDecodeError):
                data = None  # not a suite; the problem loader reports what is wrong with it
            if isinstance(data, dict) and "problems" in data and "kind" not in data:
                suites.append(load_suite(path))
            else:
                loose.append(SuiteProblem(path=path.resolve()))
        elif (suites_root() / f"{item}.yaml").is_file():
            suites.append(load_suite(suites_root() / f"{item}.yaml"))
        else:
            known = ", ".join(list_suites()) or "none"
            raise CompareInputError(f"{item!r} is neither a file, a folder nor a built-in suite "
                                    f"(built-in suites: {known})")
    if len(suites) == 1 and not loose:
        return suites[0]
    merged = Suite(name=suites[0].name if len(suites) == 1 else "comparison",
                   description="; ".join(s.description for s in suites if s.description))
    for s in suites:
        merged.problems.extend(
            SuiteProblem(p.path, p.planners if p.planners is not None else s.planners) for p in s.problems)
        merged.repeat = merged.repeat or s.repeat
        merged.time_limit = merged.time_limit or s.time_limit
        merged.seed = merged.seed if merged.seed is not None else s.seed
        merged.volatile.extend(s.volatile)
    merged.problems.extend(loose)
    seen: set[Path] = set()
    merged.problems = [p for p in merged.problems if not (p.path in seen or seen.add(p.path))]
    return merged


# ---------------------------------------------------------------------------------------------
# Planning the runs


@dataclass
class LoadFailure:
    path: str
    message: str


@dataclass
class RunPlan:
    tasks: list[RunTask]
    problems: dict[str, Any]  # problem ref -> LoadedProblem
    load_failures: list[LoadFailure]
    skipped: list[str]  # "problem: reason"


def _planner_kinds(planner_id: str) -> tuple[str, ...] | None:
    from motionkit.planners.registry import get_planner

    try:
        return get_planner(planner_id).kinds
    except KeyError:
        return None


def plan_runs(suite: Suite, *, planners: list[str] | None = None, repeat: int | None = None,
              seed: int | None = None, time_limit: float | None = None, grace_s: float = 2.0,
              memory_limit_mb: float | None = DEFAULT_MEMORY_LIMIT_MB, imports: tuple[str, ...] = (),
              time_reference: bool = False) -> RunPlan:
    """Load every problem of ``suite`` and list its runs.

    Planners per problem: ``planners`` (ids; each one that accepts the problem's kind, with the
    problem file's options for it when it names it) or else the suite entry's/suite's choices
    (those accepting the kind) or else the problem file's own list. Seeds: ``seed`` (else the
    suite's, else the problem's, else 0) plus the repeat index. Time limit: ``time_limit``,
    else the suite's, else the problem's, else 10 s. ``memory_limit_mb``: each run's cap, MB of
    address space above its worker's (None: no cap).
    """
    from motionkit.problems.executor import import_plugins

    import_plugins(imports)
    if planners:
        unknown = [p for p in planners if _planner_kinds(p) is None]
        if unknown:
            from motionkit.planners.registry import list_planners

            known = ", ".join(s.id for s in list_planners())
            raise CompareInputError(f"unknown planner id(s) {', '.join(unknown)}; known: {known}")
    n_repeat = repeat or suite.repeat or 1
    tasks: list[RunTask] = []
    problems: dict[str, Any] = {}
    failures: list[LoadFailure] = []
    skipped: list[str] = []
    for entry in suite.problems:
        ref = problem_ref_for(entry.path)
        try:
            loaded = load_cached(ref)
        except Exception as exc:  # noqa: BLE001 - one bad problem file must not stop the comparison
            message = str(exc) if isinstance(exc, ProblemError) else f"{type(exc).__name__}: {exc}"
            failures.append(LoadFailure(str(entry.path), " ".join(message.split())))
            continue
        clash = next((p for p in problems.values() if p.name == loaded.name), None)
        if clash is not None:
            raise CompareInputError(f"two problem files are named {loaded.name!r}: {clash.path} and {entry.path} "
                                    "(run keys and reports go by name)")
        problems[ref] = loaded
        own = {pid: opts for pid, opts in loaded.planners}
        if planners:
            choices = [PlannerChoice(id=p, options=own.get(p)) for p in planners
                       if loaded.kind in (_planner_kinds(p) or ())]
        elif entry.planners is not None or suite.planners is not None:
            pool = entry.planners if entry.planners is not None else suite.planners
            choices = [c if c.options is not None or c.id not in own else
                       PlannerChoice(id=c.id, options=own[c.id], label=c.label)
                       for c in pool if loaded.kind in (_planner_kinds(c.id) or ())]
        else:
            choices = [PlannerChoice(id=pid, options=opts) for pid, opts in loaded.planners]
        if not choices:
            skipped.append(f"{loaded.name}: no selected planner accepts kind {loaded.kind!r}")
            continue
        labels = _unique_labels(choices)
        digest = inputs_digest(problem_source_files(loaded) or [entry.path])
        base_seed = seed if seed is not None else suite.seed if suite.seed is not None else (loaded.seed or 0)
        limit = time_limit or suite.time_limit or loaded.time_limit or 10.0
        for choice, label in zip(choices, labels, strict=True):
            for r in range(n_repeat):
                tasks.append(RunTask(problem=ref, planner_id=choice.id, seed=int(base_seed) + r, repeat=r,
                                     time_limit=float(limit), options=choice.options, label=label,
                                     grace_s=grace_s, memory_limit_mb=memory_limit_mb, imports=imports,
                                     problem_name=loaded.name, time_reference=time_reference,
                                     fingerprint=run_fingerprint(digest, choice.id, choice.options,
                                                                 int(base_seed) + r, float(limit))))
    return RunPlan(tasks=tasks, problems=problems, load_failures=failures, skipped=skipped)


def _unique_labels(choices: list[PlannerChoice]) -> list[str]:
    """Labels for reports: the given label, else the id, numbered when an id appears twice."""
    base = [c.label or c.id for c in choices]
    labels = []
    for i, lab in enumerate(base):
        same = [j for j, other in enumerate(base) if other == lab]
        labels.append(f"{lab}#{same.index(i) + 1}" if len(same) > 1 else lab)
    return labels


# ---------------------------------------------------------------------------------------------
# Key figures of a run (shared with regress and the report)

def _number(value: Any) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            return None
    if isinstance(value, int | float):
        return float(value)
    return None


def key_figures(record: dict[str, Any], kind: str = "") -> dict[str, float | None]:
    """``cost``, ``path_length``, ``duration_s``, ``n_solutions`` of a run record (None if absent).

    Read from the record's ``figures`` (``payloads.figures_of``, written by every run); a format-1
    record (no ``figures``) is upgraded first (``payloads.upgrade_v1``; ``kind``: the problem's kind,
    which sets the path-length unit, m over x-y for ``mobile_plan``).
    """
    f = Figures.from_dict(upgrade_v1(record, kind).get("figures"))
    return {"cost": f.cost, "path_length": f.path_length, "duration_s": f.duration_s, "n_solutions": f.n_solutions}


CSV_COLUMNS = ("problem", "kind", "planner", "planner_id", "seed", "repeat", "status", "solve_time_s",
               "wall_time_s", "cost", "path_length", "path_length_unit", "duration_s", "n_solutions", "valid",
               "min_clearance_m", "checked_at", "message", "key")


def record_row(record: dict[str, Any], kind: str = "") -> dict[str, Any]:
    """One CSV/report row of a run record."""
    run = record.get("run") or {}
    validation = record.get("validation") or {}
    row = {
        "problem": run.get("problem_name") or record.get("problem", ""),
        "kind": kind,
        "planner": run.get("planner_label") or record.get("planner", ""),
        "planner_id": run.get("planner_id") or record.get("planner", ""),
        "seed": run.get("seed", record.get("seed")),
        "repeat": run.get("repeat", 0),
        "status": record.get("status", ""),
        "solve_time_s": _number(record.get("solve_time_s")),
        "wall_time_s": _number(run.get("wall_time_s")),
        "valid": validation.get("valid") if validation else None,
        "min_clearance_m": _number(validation.get("min_clearance_m")) if validation else None,
        "checked_at": validation.get("checked_at", "") if validation else "",
        "message": (record.get("message") or "").replace("\n", " ")[:300],
        "key": run.get("key", ""),
        "path_length_unit": path_length_unit(kind),
    }
    row.update(key_figures(record, kind))
    return row


# ---------------------------------------------------------------------------------------------
# Running


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON so that a reader never sees a half-written file (tmp + ``os.replace``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_record_atomic(path: Path, record: dict[str, Any]) -> None:
    """Write a run record like ``write_json_atomic``, one top-level key per line.

    Each value is encoded by ``json.dumps`` without indentation, i.e. by the json module's C
    encoder; the indented encoder is pure Python. On the built-in suite's records that halves
    the scheduling process's CPU time per record (3.4 -> 1.6 ms, fsync included), time it
    would otherwise take from the 2 workers it shares the cores with.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "{\n" + ",\n".join(f" {json.dumps(str(k))}: {json.dumps(v)}" for k, v in record.items()) + "\n}\n"
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_record(path: Path) -> dict[str, Any] | None:
    """A finished run record in Result format 2, or None when missing, unreadable or of an unknown
    format (then it is recomputed)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or "status" not in data:
        return None
    try:
        return upgrade_v1(data)  # a format-1 record reads as format 2 (docs/FORMATS.md §2)
    except ValueError:
        return None  # a format this motionkit does not read: recomputed like an unreadable record


@dataclass
class Comparison:
    """What a comparison produced: records by run key, in plan order, and where they are."""

    suite: Suite
    plan: RunPlan
    records: dict[str, dict[str, Any]]
    out_dir: Path
    reused: int = 0
    computed: int = 0
    stale: int = 0  # records found but made by another problem file/options/seed/time limit: recomputed
    wall_time_s: float = 0.0
    workers: int = 1
    executor: str = "local"
    report: Path | None = None

    def rows(self) -> list[dict[str, Any]]:
        kinds = {ref: p.kind for ref, p in self.plan.problems.items()}
        return [record_row(self.records[t.key], kinds.get(t.problem, "")) for t in self.plan.tasks
                if t.key in self.records]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for rec in self.records.values():
            out[rec.get("status", "?")] = out.get(rec.get("status", "?"), 0) + 1
        return out


class _Progress:
    """A rich progress bar with solved/failed/timeout/error counts and the time left.

    Refreshed by hand (no background thread), because the local executor forks children and a
    thread holding a console lock at fork time could deadlock a child that prints.
    """

    def __init__(self, total: int, done: dict[str, int], enabled: bool) -> None:
        self.counts = dict(done)
        self.enabled = enabled
        self._progress = None
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(
            TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[counts]}"), TimeElapsedColumn(), TextColumn("ETA"),
            TimeRemainingColumn(), console=Console(stderr=True), auto_refresh=False, transient=False)
        self._task = self._progress.add_task("runs", total=total, completed=sum(done.values()),
                                             counts=self._text())
        self._progress.start()
        self._last = 0.0

    def _text(self) -> str:
        c = self.counts
        failed = c.get("failed", 0) + c.get("infeasible", 0)
        return (f"[green]solved {c.get('solved', 0)}[/] [yellow]failed {failed}[/] "
                f"[magenta]timeout {c.get('timeout', 0)}[/] [red]error {c.get('error', 0)}[/]")

    def advance(self, status: str) -> None:
        self.counts[status] = self.counts.get(status, 0) + 1
        if self._progress is not None:
            self._progress.update(self._task, advance=1, counts=self._text())
            self._progress.refresh()

    def close(self) -> None:
        if self._progress is not None:
            self._progress.refresh()
            self._progress.stop()


def estimate_run_times(tasks: list[RunTask], suite_name: str,
                       previous_s: dict[str, float] | None = None) -> list[float]:
    """An estimate of each task's wall time in s, for ordering (never for results).

    First found wins: ``previous_s[task.key]`` (the wall time of an earlier record of the same
    run, e.g. in the output directory being resumed); the suite's regression baseline (its
    ``time_ratio`` times its ``reference_operation_s``); the mean of the estimates found so far
    for the same planner id; the task's time limit (an upper bound: an unknown run goes early).
    """
    from motionkit.problems.regress import baselines_root, entry_key

    previous_s = previous_s or {}
    try:
        doc = json.loads((baselines_root() / f"{suite_name}.json").read_text())
        runs = doc.get("runs", {}) if isinstance(doc, dict) else {}
        reference_s = float(doc.get("reference_operation_s") or 0.0)
    except (OSError, ValueError, TypeError, AttributeError):
        runs, reference_s = {}, 0.0
    known: list[float | None] = []
    for task in tasks:
        value = previous_s.get(task.key)
        if value is None and reference_s > 0:
            entry = runs.get(entry_key(task.problem_name, task.planner_label, task.seed))
            ratio = entry.get("time_ratio") if isinstance(entry, dict) else None
            value = float(ratio) * reference_s if isinstance(ratio, int | float) else None
        known.append(value if value is not None and math.isfinite(value) and value >= 0 else None)
    by_planner: dict[str, list[float]] = {}
    for task, value in zip(tasks, known, strict=True):
        if value is not None:
            by_planner.setdefault(task.planner_id, []).append(value)
    return [value if value is not None else
            (sum(by_planner[t.planner_id]) / len(by_planner[t.planner_id]) if t.planner_id in by_planner
             else float(t.time_limit))
            for t, value in zip(tasks, known, strict=True)]


def longest_first(tasks: list[RunTask], suite_name: str,
                  previous_s: dict[str, float] | None = None) -> list[RunTask]:
    """``tasks`` ordered by ``estimate_run_times``, longest first (ties keep plan order).

    Longest-processing-time-first scheduling: the long runs start at once and the short ones
    fill the gaps at the end, so the workers finish together instead of one waiting out a long
    last run (with exact times, the finish is within 4/3 - 1/(3 workers) of the optimum: 7/6
    for 2 workers).
    """
    estimates = estimate_run_times(tasks, suite_name, previous_s)
    order = sorted(range(len(tasks)), key=lambda i: -estimates[i])
    return [tasks[i] for i in order]


def run_comparison(suite: Suite, out_dir: Path, *, planners: list[str] | None = None,
                   repeat: int | None = None, seed: int | None = None, time_limit: float | None = None,
                   workers: int = 1, dask: str | None = None, grace_s: float = 2.0,
                   memory_limit_mb: float | None = DEFAULT_MEMORY_LIMIT_MB, imports: tuple[str, ...] = (),
                   progress: bool = True, report: bool = True, time_reference: bool = False,
                   runs_per_worker: int | None = None) -> Comparison:
    """Run (or resume) a comparison into ``out_dir`` and write CSV, benchmark logs and report.
    ``runs_per_worker``: see ``executor.LocalExecutor`` (local workers only)."""
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    plan = plan_runs(suite, planners=planners, repeat=repeat, seed=seed, time_limit=time_limit,
                     grace_s=grace_s, memory_limit_mb=memory_limit_mb, imports=imports,
                     time_reference=time_reference)
    records: dict[str, dict[str, Any]] = {}
    todo: list[RunTask] = []
    stale = 0
    previous_s: dict[str, float] = {}
    for task in plan.tasks:
        rec = read_record(runs_dir / f"{task.key}.json")
        if rec is not None and (rec.get("run") or {}).get("fingerprint", "") == task.fingerprint:
            records[task.key] = rec
        else:
            stale += rec is not None
            todo.append(task)
            wall = (rec.get("run") or {}).get("wall_time_s") if rec is not None else None
            if isinstance(wall, int | float) and math.isfinite(wall):
                previous_s[task.key] = float(wall)  # a changed run still takes about as long
    done_counts: dict[str, int] = {}
    for rec in records.values():
        done_counts[rec["status"]] = done_counts.get(rec["status"], 0) + 1
    comparison = Comparison(suite=suite, plan=plan, records=records, out_dir=out_dir, reused=len(records),
                            workers=workers, executor=f"dask:{dask}" if dask else "local", stale=stale)
    bar = _Progress(len(plan.tasks), done_counts, enabled=progress and bool(todo))
    try:
        if todo:
            with make_executor(workers=workers, dask=dask, runs_per_worker=runs_per_worker) as executor:
                comparison.workers = executor.workers
                for task, record in executor.run(longest_first(todo, suite.name, previous_s)):
                    write_record_atomic(runs_dir / f"{task.key}.json", record)
                    records[task.key] = record
                    comparison.computed += 1
                    bar.advance(record.get("status", "error"))
    finally:
        bar.close()
        comparison.wall_time_s = time.perf_counter() - t0
    write_outputs(comparison, report=report)
    return comparison


def write_outputs(comparison: Comparison, report: bool = True) -> None:
    """results.csv, the OMPL benchmark logs (+ Planner Arena DB) and the HTML report."""
    from motionkit.problems.benchlog import write_benchmark_logs

    out_dir = comparison.out_dir
    rows = comparison.rows()
    tmp = out_dir / ".results.csv.tmp"
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(CSV_COLUMNS))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row.get(k)) for k in CSV_COLUMNS})
    os.replace(tmp, out_dir / "results.csv")
    write_benchmark_logs(comparison, out_dir / "benchmark")
    if report:
        from motionkit.problems.report import write_report

        comparison.report = write_report(comparison, out_dir / "report.html")


def _csv_value(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return "" if v is None else v


# ---------------------------------------------------------------------------------------------
# CLI


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose errors are one line (``CompareInputError``), not usage + message."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        raise CompareInputError(" ".join(message.split()))


def parse_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace | int:
    """The parsed arguments, or the exit status of ``--help`` (0)."""
    try:
        return parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0) if isinstance(exc.code, int | None) else 2


def build_parser(prog: str = "motionkit compare") -> argparse.ArgumentParser:
    p = ArgumentParser(prog=prog, description="Run planners on problem files and write a "
                                "comparison (run JSONs, CSV, OMPL benchmark logs, HTML report).")
    p.add_argument("inputs", nargs="+", metavar="SUITE_OR_FILES",
                   help="built-in suite names, suite files, problem files or folders")
    p.add_argument("--out", required=True, type=Path, help="output directory (resumes if it has runs)")
    add_run_arguments(p)
    return p


DEFAULT_CLI_REPEAT = 5
"""Runs per problem and planner of ``motionkit compare`` when neither ``--repeat`` nor the suite
says: five solve times give a box plot a median and quartiles, on a machine whose timings vary."""


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--planners", nargs="+", default=None, metavar="ID",
                   help="planner ids to run (each where it accepts the problem's kind; comma lists ok)")
    p.add_argument("--repeat", type=int, default=None,
                   help="runs per problem and planner (seeds S..S+N-1; compare: the suite's, else 5)")
    p.add_argument("--seed", type=int, default=None, help="base seed (default: the suite's or problem's)")
    p.add_argument("--time-limit", type=float, default=None, help="time limit per run, s")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel runs (default: the number of CPUs, at most 8; 2 with --dask local)")
    p.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run on a dask.distributed scheduler at ADDRESS, or 'local' for a LocalCluster")
    p.add_argument("--grace", type=float, default=2.0, help="seconds past the time limit before a hard kill")
    p.add_argument("--runs-per-worker", type=int, default=None, metavar="N",
                   help="local workers are replaced after N runs (default: only after a run that errs, "
                        "times out or dies; 1: a fresh process per run, as dask runs always get)")
    p.add_argument("--memory-limit", type=float, default=DEFAULT_MEMORY_LIMIT_MB, metavar="MB",
                   help="address space a run may add to its worker's, MB; exceeding it is an error "
                        f"(default {DEFAULT_MEMORY_LIMIT_MB:g}; 0: no limit)")
    p.add_argument("--import", dest="imports", action="append", default=[], metavar="MODULE",
                   help="import MODULE in every worker first (plugins registering kinds/planners)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def default_workers(dask: str | None) -> int:
    """Parallel runs when ``--workers`` is not given: 2 on a LocalCluster, else the CPU count (<= 8)."""
    if dask == "local":
        return 2
    return max(1, min(8, os.cpu_count() or 1))


def check_run_arguments(args: argparse.Namespace) -> None:
    if args.repeat is not None and args.repeat < 1:
        raise CompareInputError(f"--repeat must be >= 1, got {args.repeat}")
    if args.time_limit is not None and not (args.time_limit > 0 and math.isfinite(args.time_limit)):
        raise CompareInputError(f"--time-limit must be a positive number of seconds, got {args.time_limit}")
    if args.workers is not None and args.workers < 1:
        raise CompareInputError(f"--workers must be >= 1, got {args.workers}")
    if args.grace < 0:
        raise CompareInputError(f"--grace must be >= 0, got {args.grace}")
    if args.runs_per_worker is not None and args.runs_per_worker < 1:
        raise CompareInputError(f"--runs-per-worker must be >= 1, got {args.runs_per_worker}")
    if args.runs_per_worker is not None and args.dask:
        raise CompareInputError("--runs-per-worker is for local workers; every dask run gets a fresh process")
    if not (args.memory_limit >= 0 and math.isfinite(args.memory_limit)):
        raise CompareInputError(f"--memory-limit must be >= 0 MB (0: no limit), got {args.memory_limit}")
    args.memory_limit = args.memory_limit or None
    if args.planners:
        args.planners = [p for item in args.planners for p in item.split(",") if p]


def cli_main(argv: list[str] | None = None) -> int:
    """``motionkit compare``: 0 when every run ended without ``error``, 1 otherwise, 2 bad input."""
    try:
        args = parse_args(build_parser(), argv)
        if isinstance(args, int):
            return args
        check_run_arguments(args)
        suite = resolve_inputs(args.inputs)
        workers = args.workers or default_workers(args.dask)
        comparison = run_comparison(
            suite, args.out, planners=args.planners, seed=args.seed,
            repeat=args.repeat or suite.repeat or DEFAULT_CLI_REPEAT,
            time_limit=args.time_limit, workers=workers, dask=args.dask, grace_s=args.grace,
            memory_limit_mb=args.memory_limit, imports=tuple(args.imports), progress=not args.quiet,
            runs_per_worker=args.runs_per_worker)
    except (CompareInputError, ExecutorConnectError) as exc:
        print(f"motionkit compare: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        print(f"motionkit compare: cannot import {exc.name!r}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("motionkit compare: interrupted; finished runs are kept, run again to resume",
              file=sys.stderr)
        return 1
    for failure in comparison.plan.load_failures:
        print(f"motionkit compare: could not load {failure.path}: {failure.message}", file=sys.stderr)
    if not comparison.plan.tasks:
        print("motionkit compare: nothing to run" + (" (every problem failed to load)"
              if comparison.plan.load_failures else ""), file=sys.stderr)
        return 2
    print_summary(comparison)
    counts = comparison.counts()
    return 1 if counts.get("error", 0) or comparison.plan.load_failures else 0


def print_summary(comparison: Comparison) -> None:
    """One line per problem × planner on stdout, then where the outputs are."""
    from motionkit.problems.report import summarize

    groups = summarize(comparison.rows())
    width = max([len(g["problem"]) for g in groups] + [7])
    pw = max([len(g["planner"]) for g in groups] + [7])
    print(f"{'problem':<{width}}  {'planner':<{pw}}  solved  median time (s)")
    for g in groups:
        med = "-" if g["median_time"] is None else f"{g['median_time']:.3f}"
        print(f"{g['problem']:<{width}}  {g['planner']:<{pw}}  {g['n_solved']:>2}/{g['n']:<3}  {med}")
    c = comparison.counts()
    print(f"{len(comparison.records)} runs ({comparison.computed} computed, {comparison.reused} resumed) in "
          f"{comparison.wall_time_s:.1f} s: " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
    if comparison.report:
        print(f"report: {comparison.report}")
