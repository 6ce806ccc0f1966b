"""Wall time of the built-in suite: 1 vs 2 local workers and a 2-worker dask LocalCluster.

    python bench/suite.py               # the whole built-in suite, 2 rounds (about 1 min)
    python bench/suite.py --rounds 3    # more rounds
    python bench/suite.py --max-runs 30 # a subset (the first runs of the plan), for quick checks
    python bench/suite.py --full        # also: motionkit compare builtin --workers 2, end to end

Each round runs the same runs (problems already loaded, no output files, longest first as
``compare`` orders them) with 1 local worker, 2 local workers and a 2-worker LocalCluster back
to back, so that the three see about the same machine; the table shows every round. Columns:

- ``wall s (other cores)``: time to execute every run, per round; in parentheses the CPU time
  used meanwhile by processes that are not this benchmark's, divided by the wall time
  (``/proc/stat`` busy time minus this process tree's; approximate, clipped at 0). On a
  2-core machine every core another process takes is one the 2 workers lack, so a round's
  speed-up is only meaningful next to a small number there.
- ``median``: median wall over the rounds.
- ``speed-up (median)``: median over the rounds of that round's 1-worker wall / this wall;
  ``(best)``: best 1-worker wall / best wall of this configuration (the least disturbed runs).
- ``isolation/run (ms)``: fork to reap of a run minus its solve call (the child's start,
  result transfer, exit), averaged over the runs.
- ``idle/run (ms)``: worker time spent on no run (``wall × workers − Σ run wall``) per run:
  dispatch, the parent's own work, load imbalance at the end.

Each round then starts its own LocalCluster (2 single-threaded workers) and closes it before
the next round; its start, when the workers import the planners, is not timed. The cluster
runs the runs twice: ``cold`` (each worker also loads the problem files, as in every
``motionkit compare --dask local``) and ``warm`` (problems already loaded in the workers).

Then the scheduling overhead alone: the suite's cheapest run repeated 40 times, per-run wall
minus solve call (local and warm dask). Targets (issue 8): speed-up >= 1.8 from 1 to 2
workers, scheduling overhead <= 20 ms per run; end to end compare < 10 min on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path


def _busy_s() -> float:
    """Busy CPU time of the whole machine so far, s (``/proc/stat``: all but idle and iowait)."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:9]]
    return (sum(values) - values[3] - values[4]) / os.sysconf("SC_CLK_TCK")


def _descendants_cpu_s() -> float:
    """CPU time (s) of this process's live descendants, with the children each has reaped."""
    me = os.getpid()
    parent: dict[int, int] = {}
    cpu: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        pid = int(stat.parent.name)
        parent[pid] = int(fields[1])
        cpu[pid] = sum(int(x) for x in fields[11:15]) / tick  # utime stime cutime cstime
    total = 0.0
    for pid in cpu:
        p = parent.get(pid)
        while p and p != me and p in parent:
            p = parent[p]
        if p == me and pid != me:
            total += cpu[pid]
    return total


def _own_cpu_s() -> float:
    """CPU time (s) of this process tree: itself, its reaped children and its live descendants."""
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime + _descendants_cpu_s()


@dataclass
class Pass:
    """One configuration's pass over the runs."""

    wall_s: float
    records: list[dict]
    other_cores: float
    workers: int

    def isolation_ms(self) -> float:
        n = max(len(self.records), 1)
        return 1000.0 * sum(r["run"]["wall_time_s"] - (r["run"].get("solve_call_s") or r["run"]["wall_time_s"])
                            for r in self.records) / n

    def idle_ms(self) -> float:
        n = max(len(self.records), 1)
        return 1000.0 * (self.wall_s * self.workers - sum(r["run"]["wall_time_s"] for r in self.records)) / n


def _execute(executor, tasks, workers: int) -> Pass:
    busy0, own0 = _busy_s(), _own_cpu_s()
    t0 = time.perf_counter()
    records = [rec for _, rec in executor.run(tasks)]
    wall = time.perf_counter() - t0
    other = (_busy_s() - busy0) - (_own_cpu_s() - own0)
    return Pass(wall, records, max(0.0, other) / wall, workers)


@dataclass
class Row:
    name: str
    passes: list[Pass] = field(default_factory=list)

    def median(self, figure) -> float:
        """Median over the passes of ``figure(pass)``."""
        return statistics.median(figure(p) for p in self.passes)


def _statuses(p: Pass) -> dict[str, str]:
    return {r["run"]["key"]: r["status"] for r in p.records}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also time motionkit compare end to end")
    parser.add_argument("--suite", default="builtin")
    parser.add_argument("--rounds", type=int, default=2, help="back-to-back rounds of the configurations")
    parser.add_argument("--max-runs", type=int, default=0, help="only the first N runs of the plan (0: all)")
    args = parser.parse_args()

    from motionkit.problems.compare import longest_first, plan_runs, resolve_inputs
    from motionkit.problems.executor import DaskExecutor, LocalExecutor, prepare_to_fork

    t0 = time.perf_counter()
    suite = resolve_inputs([args.suite])
    plan = plan_runs(suite)
    prepare_to_fork()
    tasks = plan.tasks[: args.max_runs] if args.max_runs else list(plan.tasks)
    tasks = longest_first(tasks, suite.name)  # the order compare uses
    print(f"suite {suite.name}: {len(plan.problems)} problems loaded in {time.perf_counter() - t0:.1f} s; "
          f"{len(tasks)} of {len(plan.tasks)} runs per pass, {args.rounds} rounds, {os.cpu_count()} CPUs")
    if plan.load_failures:
        print(f"  ({len(plan.load_failures)} problems failed to load: "
              + ", ".join(Path(f.path).name for f in plan.load_failures) + ")")
    print(f"load average before (1/5/15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}")

    rows = [Row("local, 1 worker"), Row("local, 2 workers"), Row("LocalCluster 2, cold"),
            Row("LocalCluster 2, warm")]
    cluster_s = []
    for k in range(args.rounds):
        rows[0].passes.append(_execute(LocalExecutor(workers=1), tasks, 1))
        rows[1].passes.append(_execute(LocalExecutor(workers=2), tasks, 2))
        # A cluster per round, closed before the next local passes, so that those never share
        # the machine with a cluster's processes (heartbeats, memory monitor).
        t_start = time.perf_counter()
        with DaskExecutor("local", workers=2) as dask_ex:
            cluster_s.append(time.perf_counter() - t_start)  # includes the workers' prepare_to_fork
            rows[2].passes.append(_execute(dask_ex, tasks, 2))
            rows[3].passes.append(_execute(dask_ex, tasks, 2))
        print(f"  round {k + 1}: " + ", ".join(f"{r.name} {r.passes[-1].wall_s:.2f} s" for r in rows), flush=True)

    base = [p.wall_s for p in rows[0].passes]
    best1 = min(base)
    print()
    print(f"{'configuration':<24} {'wall s (other cores), each round':>34} {'median':>7} {'speed-up':>9} "
          f"{'best':>6} {'isolation/run':>14} {'idle/run':>9} {'solved':>7}")
    print(f"{'':<24} {'':>34} {'(s)':>7} {'(median)':>9} {'(best)':>6} {'(ms)':>14} {'(ms)':>9}")
    for row in rows:
        walls = "  ".join(f"{p.wall_s:.2f} ({p.other_cores:.2f})" for p in row.passes)
        ratios = [b / p.wall_s for b, p in zip(base, row.passes, strict=True)]
        solved = sum(r["status"] == "solved" for r in row.passes[-1].records)
        print(f"{row.name:<24} {walls:>34} {row.median(lambda p: p.wall_s):>7.2f} {statistics.median(ratios):>9.2f} "
              f"{best1 / min(p.wall_s for p in row.passes):>6.2f} {row.median(Pass.isolation_ms):>14.1f} "
              f"{row.median(Pass.idle_ms):>9.1f} {solved:>3}/{len(tasks)}")
    print(f"(speed-up (median): median over rounds of that round's 1-worker wall / this wall; (best): best "
          f"1-worker wall / best wall here; LocalCluster start {statistics.median(cluster_s):.1f} s not included)")
    reference = _statuses(rows[0].passes[0])
    differ = sorted({key for row in rows for p in row.passes for key, st in _statuses(p).items()
                     if st != reference.get(key)})
    print("statuses: the same in every pass" if not differ else
          f"statuses differ between passes for {len(differ)} runs (timing-dependent planners on a busy machine?):")
    for key in differ:
        seen = [_statuses(p).get(key, "-") for row in rows for p in row.passes]
        print(f"  {key}: {' '.join(seen)}")

    one = rows[0].passes[0]
    cheapest_key = min(((r["run"].get("solve_call_s") or 1e9), r["run"]["key"]) for r in one.records)[1]
    cheapest = next(t for t in tasks if t.key == cheapest_key)
    n_micro = 40
    micro = [replace(cheapest, repeat=i) for i in range(n_micro)]
    print(f"\nscheduling overhead: {n_micro} x the cheapest run ({cheapest.problem_name} / {cheapest.planner_label})")
    print(f"{'configuration':<24} {'per run (ms)':>13} {'solve call (ms)':>16} {'overhead (ms)':>14}")
    micro_passes = [("local, 1 worker", _execute(LocalExecutor(workers=1), micro, 1))]
    with DaskExecutor("local", workers=1) as dask_ex:
        _execute(dask_ex, micro[:2], 1)  # warm: the worker imports and loads the problem
        micro_passes.append(("LocalCluster, 1 worker", _execute(dask_ex, micro, 1)))
    for name, p in micro_passes:
        solve = sum(r["run"].get("solve_call_s") or 0.0 for r in p.records) / n_micro
        print(f"{name:<24} {1000 * p.wall_s / n_micro:>13.1f} {1000 * solve:>16.1f} "
              f"{1000 * (p.wall_s / n_micro - solve):>14.1f}")

    total_solve = sum(r["run"].get("solve_call_s") or 0.0 for r in one.records)
    total_cpu = sum(r["run"].get("cpu_s") or 0.0 for r in one.records)
    longest = max(r["run"]["wall_time_s"] for r in one.records)
    print(f"\n1 worker: sum of solve calls {total_solve:.2f} s, CPU of the runs {total_cpu:.2f} s, longest run "
          f"{longest:.2f} s (2 workers cannot beat max(longest, sum / 2)); load average after: "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("targets: speed-up >= 1.8 (2 workers), scheduling overhead <= 20 ms per run")

    if args.full:
        from motionkit.problems.compare import run_comparison

        print(f"\nend to end, motionkit compare {args.suite} (plan + runs, then CSV/benchmark logs/HTML report "
              "written by this process after the runs):")
        ends = {}
        for workers in (1, 2):
            out = Path(tempfile.mkdtemp(prefix="motionkit-bench-"))
            try:
                t0 = time.perf_counter()
                comp = run_comparison(suite, out, workers=workers, progress=False)
                total = time.perf_counter() - t0
            finally:
                shutil.rmtree(out, ignore_errors=True)
            ends[workers] = comp.wall_time_s
            print(f"  --workers {workers}: {total:.1f} s = plan + runs {comp.wall_time_s:.1f} s + outputs "
                  f"{total - comp.wall_time_s:.1f} s, {len(comp.records)} runs (target < 600 s)")
        print(f"  plan + runs speed-up: {ends[1] / ends[2]:.2f} (includes loading the problems once, "
              "which does not parallelize)")


if __name__ == "__main__":
    main()
