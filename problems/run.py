"""Run the planners of a loaded problem through the registry; every failure becomes a Result."""

from __future__ import annotations

import time

from motionkit.planners.result import Result, Status

from .loader import LoadedProblem, check_planner_options, resolve_planner


def _one_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).strip().splitlines() if line.strip()]
    text = f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__
    return text if len(text) <= 300 else text[:297] + "..."


def solve_problem(
    loaded: LoadedProblem,
    planner_id: str | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
) -> list[Result]:
    """One ``Result`` per planner run, in the file's order (or only ``planner_id``).

    ``seed`` and ``time_limit`` (s) override the file's. A ``planner_id`` not in the file runs
    with its default options; an unknown id, or one that does not accept the problem's kind,
    raises ``UnknownPlannerIdError`` (bad input, nothing was run). Any exception raised inside
    a planner becomes a Result with status ``error`` and a one-line message, so a batch never
    loses a run. ``result.problem`` is set to the problem's name.
    """
    seed = loaded.seed if seed is None else int(seed)
    time_limit = loaded.time_limit if time_limit is None else float(time_limit)
    results = []
    for pid, options in planned_runs(loaded, planner_id):
        results.append(_run_one(loaded, pid, options, seed, time_limit))
    return results


def planned_runs(loaded: LoadedProblem, planner_id: str | None = None) -> list[tuple[str, dict]]:
    """The (planner id, options) pairs ``solve_problem`` runs: the file's, or only ``planner_id``'s
    (its default options when the file does not list it; ``UnknownPlannerIdError`` when it is
    unknown or does not accept the problem's kind)."""
    if planner_id is None:
        return list(loaded.planners)
    resolve_planner(planner_id, loaded.kind, field="planner")
    return [(pid, opts) for pid, opts in loaded.planners if pid == planner_id] or [(planner_id, {})]


def _run_one(loaded: LoadedProblem, planner_id: str, options: dict, seed: int, time_limit: float) -> Result:
    spec = resolve_planner(planner_id, loaded.kind, field="planner")
    check_planner_options(spec, options, field="options")
    t0 = time.perf_counter()
    try:
        result = spec.solve(loaded.problem, dict(options), seed=seed, time_limit=time_limit)
        if not isinstance(result, Result):
            raise TypeError(f"planner returned {type(result).__name__}, not a Result")
    except Exception as exc:  # noqa: BLE001 - a crashing planner is this run's error, not the batch's
        result = Result(
            status=Status.ERROR,
            planner=planner_id,
            message=_one_line(exc),
            params=dict(options),
            seed=seed,
            solve_time_s=time.perf_counter() - t0,
        )
    result.problem = loaded.name
    notes = getattr(loaded.problem, "metadata", {}).get("start_state_notes")
    if notes:  # the start state the run planned from is not all the file's (docs/FORMATS.md)
        result.stats.setdefault("start_state_notes", list(notes))
    return result
