"""Each run in its own process: crashes, hangs, exits and memory hogs are contained."""

from __future__ import annotations

import time

import pytest
import test_compare_probe as probe
from motionkit.problems.executor import LocalExecutor, RunTask, execute_task, problem_ref_for


@pytest.fixture(scope="module", autouse=True)
def probe_planners():
    probe.register()
    yield
    probe.unregister()


def _task(path, planner_id, **kw):
    kw.setdefault("time_limit", 0.5)
    kw.setdefault("grace_s", 0.3)
    return RunTask(problem=problem_ref_for(path), planner_id=planner_id, problem_name="p", **kw)


def test_bad_planners_become_error_or_timeout_and_the_batch_goes_on(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    tasks = [_task(path, "probe.ok", seed=1), _task(path, "probe.raise"), _task(path, "probe.hang"),
             _task(path, "probe.exit"), _task(path, "probe.segfault"),
             _task(path, "probe.hog", options={"mb": 4000.0}, memory_limit_mb=300.0),
             _task(path, "probe.ok", seed=2)]
    t0 = time.perf_counter()
    out = {(t.planner_id, t.seed): rec for t, rec in LocalExecutor(workers=2).run(tasks)}
    elapsed = time.perf_counter() - t0
    assert len(out) == len(tasks)
    assert out[("probe.ok", 1)]["status"] == "solved"
    assert out[("probe.ok", 2)]["status"] == "solved"
    assert out[("probe.raise", 0)]["status"] == "error"
    assert "planted failure" in out[("probe.raise", 0)]["message"]
    hang = out[("probe.hang", 0)]
    assert hang["status"] == "timeout"
    # killed at time limit + grace (0.8 s), not after the planner's 1000 s sleep
    assert 0.8 <= hang["run"]["wall_time_s"] < 30.0
    assert out[("probe.exit", 0)]["status"] == "error"
    assert "exited with code 3" in out[("probe.exit", 0)]["message"]
    assert out[("probe.segfault", 0)]["status"] == "error"
    assert "SIGSEGV" in out[("probe.segfault", 0)]["message"]
    hog = out[("probe.hog", 0)]
    assert hog["status"] == "error" and "MemoryError" in hog["message"]
    assert elapsed < 60.0  # the batch did not wait for the hung planner


def test_the_same_hog_without_a_memory_limit_runs(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.hog"}])
    rec = execute_task(_task(path, "probe.hog", options={"mb": 50.0}, time_limit=5.0))
    assert rec["status"] == "solved"
    assert rec["stats"]["sum"] == pytest.approx(50 * 2**20 / 8)


def test_a_child_result_equals_the_in_process_solve(tmp_path):
    from motionkit.problems.executor import load_cached, solve_loaded

    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok", "options": {"points": 7}}])
    task = _task(path, "probe.ok", seed=5, options={"points": 7, "jitter": 0.1})
    rec = execute_task(task)
    direct = solve_loaded(load_cached(task.problem), task).to_dict()
    assert rec["solution"] == direct["solution"]
    assert rec["stats"] == direct["stats"]
    assert rec["run"]["seed"] == 5 and rec["run"]["key"] == task.key


def test_a_problem_that_does_not_load_is_that_runs_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format_version: 1\nname: bad\nkind: probe\nplanners: [{id: probe.ok}]\nprobe: {nope: 1}\n")
    rec = execute_task(_task(bad, "probe.ok"))
    assert rec["status"] == "error"
    assert rec["message"].startswith("could not load problem")
    assert "nope" in rec["message"]


def _children_of(pid: int) -> list[int]:
    from pathlib import Path

    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def test_a_hung_run_dies_with_its_supervisor(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    path = probe.write_problem(tmp_path, "p", [{"id": "probe.hang"}], time_limit=60.0)
    code = ("import sys, test_compare_probe as probe; probe.register(); "
            "from motionkit.problems.executor import RunTask, execute_task, problem_ref_for; "
            f"execute_task(RunTask(problem=problem_ref_for({path!r}), planner_id='probe.hang', time_limit=60.0))")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parent) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-c", code], env=env)
    deadline = time.time() + 30
    children: list[int] = []
    while time.time() < deadline and not children:
        time.sleep(0.05)
        children = _children_of(proc.pid)
    assert children, "the supervisor never forked its run"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 5
    while time.time() < deadline and any(Path(f"/proc/{c}").exists() for c in children):
        time.sleep(0.05)
    alive = [c for c in children if Path(f"/proc/{c}").exists()
             and Path(f"/proc/{c}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"]
    assert not alive


def test_the_next_run_starts_while_the_caller_still_handles_a_finished_one(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    tasks = [_task(path, "probe.ok", seed=s, time_limit=5.0) for s in (1, 2)]
    runs = LocalExecutor(workers=1).run(tasks)
    _, first = next(runs)
    handed_over = time.time()
    time.sleep(0.6)  # a slow caller: writing the record, drawing the progress bar
    _, second = next(runs)
    runs.close()
    assert first["status"] == second["status"] == "solved"
    # forked before the first record was handed over, not after the caller's 0.6 s
    assert second["run"]["started_at"] < handed_over + 0.3


def _numpy_openblas() -> str | None:
    import glob
    import os

    import numpy

    libs = glob.glob(os.path.join(os.path.dirname(numpy.__file__) + ".libs", "*openblas*.so*"))
    return libs[0] if libs else None


def _openblas_threads() -> int:
    """numpy's OpenBLAS thread count, from OpenBLAS's own getter."""
    import ctypes

    lib = ctypes.CDLL(_numpy_openblas())
    getter = next(getattr(lib, s) for s in ("scipy_openblas_get_num_threads64_", "openblas_get_num_threads")
                  if hasattr(lib, s))
    return int(getter())


def solve_report_threads(problem, options, seed, time_limit):
    """Test planner: what the run's process sees of its thread pools."""
    import os

    from motionkit.planners.result import Result, Status, Validation

    return Result(status=Status.SOLVED, planner="probe.threads", validation=Validation(valid=True, checked_at="t"),
                  stats={"openblas_threads": _openblas_threads(), "omp_env": os.environ.get("OMP_NUM_THREADS"),
                         "openblas_env": os.environ.get("OPENBLAS_NUM_THREADS")})


@pytest.fixture
def thread_probe():
    from motionkit.planners import registry

    registry.register_planner("probe.threads", kinds=("probe",), options=probe.NoOptions,
                              summary="test: report thread pools")(solve_report_threads)
    yield
    registry._REGISTRY.pop("probe.threads", None)


@pytest.mark.skipif(_numpy_openblas() is None, reason="numpy is not linked to a bundled OpenBLAS here")
@pytest.mark.parametrize("workers", [1, 2])
def test_every_run_is_single_threaded_whatever_the_worker_count(tmp_path, thread_probe, workers):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.threads"}])
    before = _openblas_threads()
    tasks = [_task(path, "probe.threads", seed=s, time_limit=5.0) for s in range(2)]
    recs = [rec for _, rec in LocalExecutor(workers=workers).run(tasks)]
    recs.append(execute_task(_task(path, "probe.threads", seed=9, time_limit=5.0)))
    for rec in recs:
        assert rec["status"] == "solved", rec["message"]
        assert rec["stats"]["openblas_threads"] == 1
        assert rec["stats"]["omp_env"] == "1" and rec["stats"]["openblas_env"] == "1"
    assert _openblas_threads() == before  # this process gets its own pool back after the batch


def test_preload_imports_the_heavy_libraries_once_for_every_fork():
    import sys

    from motionkit.problems.executor import PRELOAD_MODULES, preload_planners

    preload_planners()
    missing = [m for m in PRELOAD_MODULES if m not in sys.modules]
    assert not missing, f"PRELOAD_MODULES names modules that did not import: {missing}"


def _pids(recs):
    return [rec["run"]["process_pid"] for rec in recs]


def test_a_worker_serves_runs_one_after_another_unless_told_otherwise(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    tasks = [_task(path, "probe.ok", seed=s, time_limit=5.0) for s in range(3)]
    kept = [rec for _, rec in LocalExecutor(workers=1).run(tasks)]
    fresh = [rec for _, rec in LocalExecutor(workers=1, runs_per_worker=1).run(tasks)]
    assert len(set(_pids(kept))) == 1
    assert len(set(_pids(fresh))) == 3
    # the same answers either way, and the in-process one
    from motionkit.problems.executor import load_cached, solve_loaded

    for task, a, b in zip(tasks, kept, fresh, strict=True):
        assert a["solution"] == b["solution"] == solve_loaded(load_cached(task.problem), task).to_dict()["solution"]


def test_after_an_error_a_timeout_or_a_dead_worker_the_next_run_gets_a_fresh_process(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    names = ["probe.ok", "probe.raise", "probe.ok", "probe.hang", "probe.ok", "probe.exit", "probe.ok"]
    tasks = [_task(path, pid, seed=k) for k, pid in enumerate(names)]
    recs = [rec for _, rec in LocalExecutor(workers=1).run(tasks)]
    assert [r["status"] for r in recs] == ["solved", "error", "solved", "timeout", "solved", "error", "solved"]
    pids = _pids(recs)
    assert pids[0] == pids[1]  # the worker that ran the first run also ran the one that raised ...
    assert pids[2] != pids[1]  # ... and then retired
    assert pids[3] is None and pids[4] != pids[2]  # killed at its time limit
    assert pids[5] is None and pids[6] != pids[4]  # died without a result


def test_a_worker_loads_a_problem_it_was_not_forked_with_and_reports_a_bad_one(tmp_path):
    good = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    other = probe.write_problem(tmp_path, "q", [{"id": "probe.ok"}], target=(3.0, 0.0))
    bad = tmp_path / "bad.yaml"
    bad.write_text("format_version: 1\nname: bad\nkind: probe\nplanners: [{id: probe.ok}]\nprobe: {nope: 1}\n")
    tasks = [_task(good, "probe.ok", time_limit=5.0), _task(bad, "probe.ok"), _task(other, "probe.ok", time_limit=5.0)]
    recs = [rec for _, rec in LocalExecutor(workers=1).run(tasks)]
    assert recs[0]["status"] == "solved" and recs[2]["status"] == "solved"
    assert recs[1]["status"] == "error" and "nope" in recs[1]["message"]
    assert recs[2]["solution"]["path"][-1] == [3.0, 0.0]
    assert recs[0]["run"]["process_pid"] == recs[2]["run"]["process_pid"]


def test_each_run_measures_its_own_peak_memory_in_a_kept_worker(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.hog"}])
    tasks = [_task(path, "probe.hog", options={"mb": 200.0}, time_limit=5.0),
             _task(path, "probe.hog", options={"mb": 1.0}, time_limit=5.0)]
    big, small = [rec for _, rec in LocalExecutor(workers=1).run(tasks)]
    assert big["run"]["process_pid"] == small["run"]["process_pid"]
    assert big["run"]["max_rss_growth_mb"] >= 150.0
    assert small["run"]["max_rss_growth_mb"] < 50.0


def test_a_worker_that_keeps_growing_is_replaced_before_it_passes_the_cap(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.leak"}])
    # Each run keeps 60 MB; the cap is 150 MB above the worker: no run exceeds it on its own, but
    # the worker passes it during its third run, so it is replaced after that one (without the
    # check, the fifth run would hold 300 MB).
    tasks = [_task(path, "probe.leak", seed=k, options={"mb": 60.0}, memory_limit_mb=150.0, time_limit=5.0)
             for k in range(5)]
    recs = [rec for _, rec in LocalExecutor(workers=1).run(tasks)]
    assert all(r["status"] == "solved" for r in recs), [r["message"] for r in recs]
    held = [r["stats"]["held_mb"] for r in recs]
    assert max(held) <= 180.0  # never more than three runs' worth in one worker
    assert len(set(_pids(recs))) >= 2
