"""Wall time of the built-in suite: 1 vs 2 local workers and a 2-worker dask LocalCluster.

    python bench/suite.py            # at most 40 runs of the built-in suite per configuration
    python bench/suite.py --full     # every run of the suite, plus the end-to-end compare

Prints, per configuration, the wall time of executing the runs (problems already loaded,
no output files), the speed-up over one worker, and the scheduling overhead per run:
``wall × workers − Σ solve-call time`` divided by the number of runs, i.e. everything that is
not the planner itself (fork, result transfer, waiting in the scheduler loop, dask's task
round trip). Targets (issue 8): speed-up ≥ 1.8 from 1 to 2 workers, overhead ≤ 20 ms per run.
With ``--full`` it also times ``motionkit compare builtin --workers 2`` end to end (planning,
runs, CSV, benchmark logs, HTML report; target < 10 min on 2 cores).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path


def _execute(executor, tasks) -> tuple[float, list[dict]]:
    t0 = time.perf_counter()
    records = [rec for _, rec in executor.run(tasks)]
    return time.perf_counter() - t0, records


def _overheads_ms(wall: float, workers: int, records: list[dict]) -> tuple[float, float]:
    """(isolation cost per run: fork to reap minus the solve call, ms; idle per run: worker time
    spent on no run at all — dispatch, result round trip, load imbalance at the end — ms)."""
    n = max(len(records), 1)
    run_wall = sum(r["run"]["wall_time_s"] for r in records)
    solve = sum(r["run"].get("solve_call_s") or r["run"]["wall_time_s"] for r in records)
    return 1000.0 * (run_wall - solve) / n, 1000.0 * (wall * workers - run_wall) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="every run of the suite + end-to-end compare")
    parser.add_argument("--suite", default="builtin")
    parser.add_argument("--max-runs", type=int, default=40)
    args = parser.parse_args()

    from motionkit.problems.compare import longest_first, plan_runs, resolve_inputs
    from motionkit.problems.executor import DaskExecutor, LocalExecutor, preload_planners

    t0 = time.perf_counter()
    suite = resolve_inputs([args.suite])
    plan = plan_runs(suite)
    preload_planners()
    tasks = plan.tasks if args.full else plan.tasks[: args.max_runs]
    tasks = longest_first(tasks, suite.name)  # the order compare uses (from the suite's baseline)
    print(f"suite {suite.name}: {len(plan.problems)} problems loaded in {time.perf_counter() - t0:.1f} s; "
          f"{len(tasks)} of {len(plan.tasks)} runs per configuration")
    if plan.load_failures:
        print(f"  ({len(plan.load_failures)} problems failed to load: "
              + ", ".join(Path(f.path).name for f in plan.load_failures) + ")")

    import os

    print(f"load average before (1/5/15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())} on "
          f"{os.cpu_count()} CPUs; another busy process on the machine takes a core from 2 workers")
    rows = []
    wall1, recs1 = _execute(LocalExecutor(workers=1), tasks)
    rows.append(("local, 1 worker", 1, wall1, recs1, None))
    wall2, recs2 = _execute(LocalExecutor(workers=2), tasks)
    rows.append(("local, 2 workers", 2, wall2, recs2, None))
    t_start = time.perf_counter()
    with DaskExecutor("local", workers=2) as dask_ex:
        start_s = time.perf_counter() - t_start
        wall_c, recs_c = _execute(dask_ex, tasks)
        wall_d, recs_d = _execute(dask_ex, tasks)
    rows.append(("dask 2 workers, cold", 2, wall_c, recs_c, f"+{start_s:.1f} s cluster start; workers load"))
    rows.append(("dask 2 workers, warm", 2, wall_d, recs_d, "same cluster, second pass"))

    print()
    print(f"{'configuration':<24} {'wall (s)':>9} {'speed-up':>9} {'isolation/run (ms)':>19} "
          f"{'idle/run (ms)':>14} {'solved':>8}")
    for name, workers, wall, recs, note in rows:
        solved = sum(r["status"] == "solved" for r in recs)
        iso, idle = _overheads_ms(wall, workers, recs)
        print(f"{name:<24} {wall:>9.2f} {wall1 / wall:>9.2f} {iso:>19.1f} {idle:>14.1f} "
              f"{solved:>4}/{len(recs):<3} {note or ''}")
    # Scheduling overhead alone: the suite's cheapest run, repeated, so that solve time is small.
    from dataclasses import replace

    cheapest_key = min(((r["run"].get("solve_call_s") or 1e9), r["run"]["key"]) for r in recs1)[1]
    cheapest = next(t for t in tasks if t.key == cheapest_key)
    n_micro = 40
    micro = [replace(cheapest, repeat=i) for i in range(n_micro)]
    print(f"\nscheduling overhead: {n_micro} x the cheapest run ({cheapest.problem_name} / {cheapest.planner_label})")
    print(f"{'configuration':<24} {'per run (ms)':>13} {'solve call (ms)':>16} {'overhead (ms)':>14}")
    micro_rows = [("local, 1 worker", LocalExecutor(workers=1))]
    for name, ex in micro_rows:
        wall, recs = _execute(ex, micro)
        solve = sum(r["run"].get("solve_call_s") or 0.0 for r in recs) / n_micro
        print(f"{name:<24} {1000 * wall / n_micro:>13.1f} {1000 * solve:>16.1f} "
              f"{1000 * (wall / n_micro - solve):>14.1f}")
    with DaskExecutor("local", workers=1) as dask_ex:
        _execute(dask_ex, micro[:2])  # warm: the worker loads the problem
        wall, recs = _execute(dask_ex, micro)
    solve = sum(r["run"].get("solve_call_s") or 0.0 for r in recs) / n_micro
    print(f"{'dask, 1 worker, warm':<24} {1000 * wall / n_micro:>13.1f} {1000 * solve:>16.1f} "
          f"{1000 * (wall / n_micro - solve):>14.1f}")

    total_solve = sum(r["run"].get("solve_call_s") or 0.0 for r in recs1)
    total_cpu = sum(r["run"].get("cpu_s") or 0.0 for r in recs1)
    print(f"\nsum of solve-call times (1 worker): {total_solve:.2f} s, CPU time of the runs {total_cpu:.2f} s "
          f"(single-threaded runs: CPU ~ wall); load average after: "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("targets: speed-up >= 1.8 (2 workers), scheduling overhead <= 20 ms per run")

    if args.full:
        from motionkit.problems.compare import run_comparison

        out = Path(tempfile.mkdtemp(prefix="motionkit-bench-"))
        try:
            t0 = time.perf_counter()
            comp = run_comparison(suite, out, workers=2, progress=False)
            print(f"end to end: motionkit compare {args.suite} --workers 2: {time.perf_counter() - t0:.1f} s "
                  f"for {len(comp.records)} runs (target < 600 s)")
        finally:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
