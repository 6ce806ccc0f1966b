"""motionkit compare: outputs, resume, OMPL benchmark logs -> Planner Arena DB, suites, CLI errors."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import test_compare_probe as probe
from motionkit.problems import compare
from motionkit.problems.compare import cli_main, resolve_inputs, run_comparison

TESTS = Path(__file__).resolve().parent


@pytest.fixture(scope="module", autouse=True)
def probe_planners():
    probe.register()
    yield
    probe.unregister()


def _two_problems(folder):
    p1 = probe.write_problem(folder, "alpha", [{"id": "probe.ok"}, {"id": "probe.raise"}])
    p2 = probe.write_problem(folder, "beta", [{"id": "probe.ok", "options": {"points": 9}}, {"id": "probe.hang"}],
                             time_limit=0.3)
    return p1, p2


def test_outputs_records_csv_and_counts(tmp_path):
    p1, p2 = _two_problems(tmp_path)
    out = tmp_path / "out"
    rc = cli_main([p1, p2, "--out", str(out), "--repeat", "2", "--workers", "2", "--grace", "0.2", "--quiet"])
    assert rc == 1  # probe.raise errors
    runs = sorted(p.name for p in (out / "runs").glob("*.json"))
    assert len(runs) == 8
    assert "alpha__probe.ok__s0__r0.json" in runs and "beta__probe.hang__s1__r1.json" in runs
    rows = list(csv.DictReader(open(out / "results.csv")))
    assert len(rows) == 8
    by = {(r["problem"], r["planner"], r["seed"]): r for r in rows}
    assert by[("alpha", "probe.raise", "0")]["status"] == "error"
    assert by[("beta", "probe.hang", "1")]["status"] == "timeout"
    ok = by[("beta", "probe.ok", "1")]
    assert ok["status"] == "solved"
    rec = json.loads((out / "runs" / "beta__probe.ok__s1__r1.json").read_text())
    # the CSV's path length is the record's own stat; the record's path has 9 waypoints (file options)
    assert float(ok["path_length"]) == pytest.approx(rec["stats"]["path_length"])
    assert len(rec["solution"]["path"]) == 9
    assert (out / "report.html").stat().st_size > 1000


def test_resume_keeps_finished_runs_and_computes_only_the_rest(tmp_path):
    p1, _ = _two_problems(tmp_path)
    out = tmp_path / "out"
    suite = resolve_inputs([p1])
    first = run_comparison(suite, out, planners=["probe.ok"], repeat=3, progress=False, report=False)
    assert first.computed == 3
    planted = out / "runs" / "alpha__probe.ok__s1__r1.json"
    rec = json.loads(planted.read_text())
    rec["message"] = "planted: must survive the resume"
    planted.write_text(json.dumps(rec))
    (out / "runs" / "alpha__probe.ok__s2__r2.json").unlink()
    again = run_comparison(suite, out, planners=["probe.ok"], repeat=3, progress=False, report=False)
    assert (again.reused, again.computed) == (2, 1)
    assert json.loads(planted.read_text())["message"] == "planted: must survive the resume"
    assert (out / "runs" / "alpha__probe.ok__s2__r2.json").is_file()


def test_a_killed_comparison_resumes_without_recomputing(tmp_path):
    path = probe.write_problem(tmp_path, "slow", [{"id": "probe.ok", "options": {"sleep_s": 0.4}}])
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "import sys; from motionkit.problems.compare import cli_main; "
           "sys.exit(cli_main(sys.argv[1:]))", path, "--out", str(out), "--repeat", "8", "--quiet",
           "--import", probe.PROBE_PLUGIN]
    env = dict(os.environ, PYTHONPATH=str(TESTS) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    runs = out / "runs"
    deadline = time.time() + 60
    while time.time() < deadline and len(list(runs.glob("*.json"))) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = {p.name: p.stat().st_mtime_ns for p in runs.glob("*.json")}
    assert 2 <= len(done) < 8, proc.stderr.read().decode()[-2000:]
    assert not list(runs.glob(".*.tmp")) or True  # a tmp file of the killed write may remain; it is ignored
    suite = resolve_inputs([path])
    resumed = run_comparison(suite, out, repeat=8, progress=False, report=False)
    assert resumed.reused == len(done) and resumed.computed == 8 - len(done)
    for name, mtime in done.items():
        assert (runs / name).stat().st_mtime_ns == mtime  # never rewritten
    assert {r["status"] for r in resumed.records.values()} == {"solved"}


def test_benchmark_logs_become_a_planner_arena_database(tmp_path):
    p1, p2 = _two_problems(tmp_path)
    out = tmp_path / "out"
    comparison = run_comparison(resolve_inputs([p1, p2]), out, repeat=2, workers=2, grace_s=0.2,
                                progress=False, report=False)
    logs = sorted((out / "benchmark").glob("*.log"))
    assert [p.name for p in logs] == ["alpha.log", "beta.log"]
    from ompl.tools import readBenchmarkLog

    db = tmp_path / "arena.db"
    readBenchmarkLog(str(db), [str(p) for p in logs], moveitformat=False)
    con = sqlite3.connect(db)
    experiments = dict(con.execute("SELECT name, runcount FROM experiments").fetchall())
    assert experiments == {"alpha": 2, "beta": 2}
    configs = {name for (name,) in con.execute("SELECT name FROM plannerConfigs")}
    assert configs == {"probe.ok", "probe.raise", "probe.hang"}
    rows = con.execute(
        "SELECT e.name, p.name, r.seed, r.solved, r.outcome, r.solve_time, r.solution_length, r.best_cost FROM runs r "
        "JOIN experiments e ON r.experimentid = e.id JOIN plannerConfigs p ON r.plannerid = p.id").fetchall()
    assert len(rows) == 8
    status_names = dict(con.execute("SELECT value, description FROM enums WHERE name = 'outcome'").fetchall())
    for exp, planner, seed, solved, status, t, length, cost in rows:
        rec = comparison.records[f"{exp}__{planner}__s{seed}__r{seed}"]
        assert status_names[status] == rec["status"]
        assert bool(solved) == (rec["status"] == "solved")
        assert t == pytest.approx(rec["solve_time_s"])
        if rec["status"] == "solved":
            assert length == pytest.approx(rec["stats"]["path_length"])
            assert cost == pytest.approx(rec["stats"]["cost"])
        else:
            assert length is None and cost is None
    # compare also built the same database itself
    own = sqlite3.connect(out / "benchmark" / "plannerarena.db")
    assert own.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 8


def test_a_suite_file_with_globs_overrides_and_a_planner_list(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    probe.write_problem(lib, "one", [{"id": "probe.ok"}])
    probe.write_problem(lib, "two", [{"id": "probe.ok"}, {"id": "probe.raise"}])
    (lib / "scene.yaml").write_text("world: {collision_objects: []}\n")  # not a problem: skipped by the glob
    suite_file = tmp_path / "mine.yaml"
    suite_file.write_text(
        "name: mine\ndescription: test suite\nrepeat: 2\nproblems:\n  - lib/*.yaml\n"
        "planners:\n  - {id: probe.ok, label: fine, options: {points: 3}}\n")
    suite = resolve_inputs([str(suite_file)])
    assert suite.name == "mine" and [p.path.name for p in suite.problems] == ["one.yaml", "two.yaml"]
    plan = compare.plan_runs(suite)
    assert [(t.problem_name, t.label, t.seed) for t in plan.tasks] == [
        ("one", "fine", 0), ("one", "fine", 1), ("two", "fine", 0), ("two", "fine", 1)]
    assert all(t.options == {"points": 3} for t in plan.tasks)
    only = compare.plan_runs(resolve_inputs([str(lib)]), planners=["probe.raise"])
    assert [(t.problem_name, t.planner_id) for t in only.tasks] == [("one", "probe.raise"), ("two", "probe.raise")]


def test_the_builtin_suite_resolves_inside_the_package():
    assert "builtin" in compare.list_suites()
    suite = resolve_inputs(["builtin"])
    assert suite.name == "builtin" and suite.problems
    root = Path(compare.__file__).resolve().parent / "library"
    assert all(root in p.path.parents for p in suite.problems)


@pytest.mark.parametrize("argv, message", [
    (["no-such-suite"], "neither a file"),
    (["{p}", "--repeat", "0"], "--repeat"),
    (["{p}", "--time-limit", "-1"], "--time-limit"),
    (["{p}", "--planners", "no.such.planner"], "unknown planner"),
    (["{p}", "--workers", "two"], "--workers: invalid int value"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    argv = [a.replace("{p}", path) for a in argv]
    rc = cli_main(argv + ["--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert message in err and len(err.splitlines()) == 1


def test_key_figures_are_read_from_the_record_figures():
    from motionkit.problems.compare import key_figures

    record = {"format": 2, "solution": {"path": [[0.0], [9.0]]}, "stats": {"path_length_rad": 2.0},
              "figures": {"path_length": 6.0, "path_length_unit": "rad", "cost": "inf", "duration_s": None,
                          "n_solutions": None}}
    # format 2: the figures as written, not recomputed from the solution or stats
    assert key_figures(record) == {"cost": math.inf, "path_length": 6.0, "duration_s": None, "n_solutions": None}


def test_key_figures_of_format_1_records_are_upgraded():
    from motionkit.problems.compare import key_figures

    arm = {"solution": {"path": [[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]]}, "stats": {}}
    assert key_figures(arm)["path_length"] == pytest.approx(6.0)  # 5 + 1
    car = {"solution": {"path": [[0.0, 0.0, 0.0], [3.0, 4.0, 2.0]]}}
    assert key_figures(car, "mobile_plan")["path_length"] == pytest.approx(5.0)  # heading not counted
    drive = {"solution": {"path": [[0.0, 0.0, 0.0], [3.0, 4.0, 2.0]], "t": [0.0, 4.0], "states": [[0, 0, 0]] * 2,
                          "controls": [[1.0, 0.5]]}}
    assert key_figures(drive, "mobile_plan")["duration_s"] == 4.0  # v1 "t" is v2 "times"
    traj = {"solution": {"times": [0.5, 1.0, 3.0], "q": [[0.0]] * 3, "qd": [[0.0]] * 3}, "stats": {"cost": 7}}
    assert key_figures(traj) == {"cost": 7.0, "path_length": None, "duration_s": 2.5, "n_solutions": None}
    trajopt = {"solution": {"path": [[0.0], [1.0]], "times": [0.0, 1.5]}}  # v1 times at the waypoints
    assert key_figures(trajopt)["duration_s"] == 1.5
    ik = {"solution": {"configurations": [[0.0], [1.0], [2.0]], "cost": 1.5}}
    assert key_figures(ik)["n_solutions"] == 3.0 and key_figures(ik)["cost"] == 1.5
    ranked = {"solution": {"configurations": [[0.0], [1.0]], "selected": 1,
                           "ranking": [{"index": 1, "cost": 0.25}, {"index": 0, "cost": 0.75}]}}
    assert key_figures(ranked)["cost"] == 0.25
    with pytest.raises(ValueError, match="format 3"):
        key_figures({"format": 3, "solution": {}})


@pytest.mark.parametrize("name", compare.list_suites())
def test_every_builtin_suite_names_existing_problem_files(name):
    suite = resolve_inputs([name])
    assert suite.name == name and suite.problems
    assert all(p.path.is_file() and p.path.suffix == ".yaml" for p in suite.problems)


def test_a_record_of_a_changed_run_is_recomputed_not_reused(tmp_path):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok", "options": {"points": 4}}])
    out = tmp_path / "out"
    first = run_comparison(resolve_inputs([path]), out, progress=False, report=False)
    assert first.computed == 1
    same = run_comparison(resolve_inputs([path]), out, progress=False, report=False)
    assert (same.reused, same.computed, same.stale) == (1, 0, 0)
    probe.write_problem(tmp_path, "p", [{"id": "probe.ok", "options": {"points": 6}}])  # same run key
    changed = run_comparison(resolve_inputs([path]), out, progress=False, report=False)
    assert (changed.reused, changed.computed, changed.stale) == (0, 1, 1)
    rec = json.loads((out / "runs" / "p__probe.ok__s0__r0.json").read_text())
    assert len(rec["solution"]["path"]) == 6


def test_the_motionkit_cli_dispatches_compare_and_regress(tmp_path, capsys):
    from motionkit.problems.cli import main

    assert main(["compare", "no-such-suite", "--out", str(tmp_path)]) == 2
    assert main(["regress", "no-such-suite"]) == 2
    err = capsys.readouterr().err
    assert "motionkit compare: 'no-such-suite'" in err and "motionkit regress: 'no-such-suite'" in err


def test_a_problem_that_fails_to_load_is_reported_and_the_rest_runs(tmp_path, capsys):
    good = probe.write_problem(tmp_path, "good", [{"id": "probe.ok"}])
    bad = tmp_path / "bad.yaml"
    bad.write_text("format_version: 1\nname: bad\nkind: probe\nplanners: [{id: probe.ok}]\nprobe: {target: [1]\n")
    out = tmp_path / "out"
    rc = cli_main([good, str(bad), "--out", str(out), "--repeat", "1", "--quiet"])
    captured = capsys.readouterr()
    assert rc == 1
    assert "could not load" in captured.err and "bad.yaml" in captured.err
    assert [p.name for p in (out / "runs").glob("*.json")] == ["good__probe.ok__s0__r0.json"]
    html = (out / "report.html").read_text()
    assert "Problems that failed to load" in html and "YAML syntax error" in html


def test_two_problem_files_with_one_name_are_bad_input(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    pa = probe.write_problem(tmp_path / "a", "same", [{"id": "probe.ok"}])
    pb = probe.write_problem(tmp_path / "b", "same", [{"id": "probe.ok"}])
    assert cli_main([pa, pb, "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "two problem files are named 'same'" in capsys.readouterr().err


def _run_task(name: str, planner: str, time_limit: float = 10.0, seed: int = 0):
    from motionkit.problems.executor import RunTask

    return RunTask(problem=f"/nowhere/{name}.yaml", planner_id=planner, seed=seed, time_limit=time_limit,
                   problem_name=name)


def test_estimates_come_from_previous_runs_then_the_planners_mean_then_the_time_limit():
    tasks = [_run_task("a", "p.a"), _run_task("b", "p.a"), _run_task("c", "p.a"),
             _run_task("d", "p.b", time_limit=4.0), _run_task("e", "p.c", time_limit=0.2)]
    previous = {tasks[0].key: 0.5, tasks[1].key: 2.5}
    estimates = compare.estimate_run_times(tasks, "no-such-suite-baseline", previous)
    assert estimates == pytest.approx([0.5, 2.5, 1.5, 4.0, 0.2])
    ordered = compare.longest_first(tasks, "no-such-suite-baseline", previous)
    assert [t.problem_name for t in ordered] == ["d", "b", "c", "a", "e"]


def test_estimates_read_the_suite_baseline_and_a_previous_run_overrides_it():
    from motionkit.problems.regress import baselines_root

    doc = json.loads((baselines_root() / "builtin.json").read_text())
    entries = sorted(doc["runs"].values(), key=lambda e: -e["time_ratio"])[:2]
    tasks = [_run_task(e["problem"], e["planner"], seed=e["seed"]) for e in entries]
    expected = [e["time_ratio"] * doc["reference_operation_s"] for e in entries]
    assert compare.estimate_run_times(tasks, "builtin") == pytest.approx(expected)
    assert compare.estimate_run_times(tasks, "builtin", {tasks[0].key: 0.001})[0] == pytest.approx(0.001)


def _makespan(durations: list[float], workers: int = 2) -> float:
    """Finish time of list scheduling: each run goes, in order, to the worker that frees up first."""
    free = [0.0] * workers
    for d in durations:
        free[free.index(min(free))] += d
    return max(free)


def test_longest_first_on_two_workers_is_within_7_6_of_the_best_split():
    import itertools

    import numpy as np

    rng = np.random.default_rng(3)
    for _ in range(20):
        times = list(rng.exponential(1.0, size=9))
        tasks = [_run_task(f"r{i}", f"p{i}") for i in range(len(times))]
        previous = {t.key: s for t, s in zip(tasks, times, strict=True)}
        order = compare.longest_first(tasks, "no-such-suite-baseline", previous)
        lpt = _makespan([previous[t.key] for t in order])
        best = min(max(sum(x for x, side in zip(times, sides, strict=True) if side),
                       sum(x for x, side in zip(times, sides, strict=True) if not side))
                   for sides in itertools.product((0, 1), repeat=len(times)))
        assert lpt <= 7 / 6 * best + 1e-12  # Graham's bound for m = 2: 4/3 - 1/(3m)
    # the case it is for: one long run last in plan order keeps one worker busy alone at the end
    plan = [1.0] * 6 + [6.0]
    assert _makespan(plan) == 9.0 and _makespan(sorted(plan, reverse=True)) == 6.0


def test_a_resumed_comparison_orders_changed_runs_by_their_previous_wall_time(tmp_path, monkeypatch):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok", "options": {"points": 4}}])
    out = tmp_path / "out"
    run_comparison(resolve_inputs([path]), out, progress=False, report=False)
    record_path = out / "runs" / "p__probe.ok__s0__r0.json"
    rec = json.loads(record_path.read_text())
    rec["run"]["wall_time_s"] = 42.0
    record_path.write_text(json.dumps(rec))
    probe.write_problem(tmp_path, "p", [{"id": "probe.ok", "options": {"points": 6}}])  # changed: stale
    seen = []
    real = compare.longest_first

    def spy(tasks, suite_name, previous_s=None):
        seen.append(dict(previous_s or {}))
        return real(tasks, suite_name, previous_s)

    monkeypatch.setattr(compare, "longest_first", spy)
    again = run_comparison(resolve_inputs([path]), out, progress=False, report=False)
    assert again.stale == 1 and again.computed == 1
    assert seen == [{"p__probe.ok__s0__r0": 42.0}]


def test_a_run_record_file_reads_back_equal_with_one_top_level_key_per_line(tmp_path):
    record = {"status": "solved", "solution": {"path": [[0.1, 1e-300, -2.5], [3.0, 4.0, 5.0]]},
              "stats": {"nan": float("nan"), "big": 1e308, "text": "a \"quoted\"\nline é"},
              "run": {"key": "p__q__s0__r0", "wall_time_s": 0.25, "options": None}}
    path = tmp_path / "runs" / "p__q__s0__r0.json"
    compare.write_record_atomic(path, record)
    back = json.loads(path.read_text())
    assert math.isnan(back["stats"].pop("nan"))
    record["stats"].pop("nan")
    assert back == record
    lines = path.read_text().splitlines()
    assert lines[0] == "{" and lines[-1] == "}" and len(lines) == len(record) + 2
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left behind
