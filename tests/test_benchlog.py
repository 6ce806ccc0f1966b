"""Planner Arena parity of the benchmark logs: OMPL's own writer, reader and views are the truth."""

from __future__ import annotations

import importlib.metadata
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from motionkit.problems.benchlog import OMPL_STATUS_ENUM, RUN_PROPERTIES
from motionkit.problems.compare import resolve_inputs, run_comparison
from motionkit.problems.executor import library_root

PROBLEM = library_root() / "arm" / "planar2r_around_disc.yaml"
PLANNERS = ["arm.rrt_connect", "arm.ompl.rrt_star", "arm.ompl.bit_star"]


def _ompl_own_log(tmp_path: Path) -> str:
    """A log written by OMPL's ``Benchmark`` itself: RRT* on a unit square around a disc."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import tools as ot
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: (s[0] - 0.5) ** 2 + (s[1] - 0.5) ** 2 > 0.04)
    a, b = space.allocState(), space.allocState()
    a[0], a[1], b[0], b[1] = 0.1, 0.1, 0.9, 0.9
    ss.setStartAndGoalStates(a, b, 0.01)
    si = ss.getSpaceInformation()
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    bench = ot.Benchmark(ss, "disc")
    bench.addPlanner(og.RRTstar(si))
    req = ot.Request(0.1, 1000.0, 1)
    req.displayProgress = False
    bench.benchmark(req)
    path = tmp_path / "ompl.log"
    bench.saveResultsToFile(str(path))
    return path.read_text()


def _property_types(log: str) -> dict[str, str]:
    """name -> SQL type of the first planner's run properties in a benchmark log."""
    lines = log.splitlines()
    i = next(k for k, line in enumerate(lines) if line.endswith("properties for each run"))
    n = int(lines[i].split()[0])
    return {" ".join(line.split()[:-1]): line.split()[-1] for line in lines[i + 1:i + 1 + n]}


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "out"
    return run_comparison(resolve_inputs([str(PROBLEM)]), out, planners=PLANNERS, repeat=1, workers=2,
                          progress=False)


def test_shared_attribute_names_have_ompl_types_and_the_status_enum_is_ompls(tmp_path, comparison, monkeypatch):
    monkeypatch.chdir(tmp_path)  # OMPL's Benchmark writes a .console file into the working directory
    ompl_log = _ompl_own_log(tmp_path)
    ompl_types = _property_types(ompl_log)
    ours = {name: sql for name, sql, _ in RUN_PROPERTIES}
    shared = set(ours) & set(ompl_types)
    # the attributes Planner Arena users look for carry OMPL's name and type
    for name in ("time", "solved", "status", "approximate solution", "correct solution", "solution length",
                 "simplified solution length", "simplification time", "solution segments", "solution clearance",
                 "best cost", "iterations", "memory"):
        assert name in shared, name
        assert ours[name] == ompl_types[name], name
    ompl_enum = next(line for line in ompl_log.splitlines() if line.startswith("status|"))
    assert ompl_enum.split("|")[1:] == list(OMPL_STATUS_ENUM)
    log = next((comparison.out_dir / "benchmark").glob("*.log")).read_text()
    assert ompl_enum in log.splitlines()


def test_ompl_benchmark_statistics_reads_our_logs_with_views_and_progress(tmp_path, comparison):
    logs = sorted(str(p) for p in (comparison.out_dir / "benchmark").glob("*.log"))
    db = tmp_path / "stats.db"
    script = Path(sys.executable).with_name("ompl_benchmark_statistics")
    done = subprocess.run([str(script), "-d", str(db), *logs], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    for database in (db, comparison.out_dir / "benchmark" / "plannerarena.db"):
        con = sqlite3.connect(database)
        views = {n for (n,) in con.execute("SELECT name FROM sqlite_master WHERE type = 'view'")}
        assert views == {"bestPlannerConfigs", "bestPlannerConfigsPerExperiment"}
        assert len(con.execute("SELECT * FROM bestPlannerConfigs").fetchall()) == len(PLANNERS)
        progress = dict(con.execute(
            "SELECT p.name, COUNT(g.time) FROM plannerConfigs p JOIN runs r ON r.plannerid = p.id "
            "LEFT JOIN progress g ON g.runid = r.id GROUP BY p.name").fetchall())
        assert progress["arm.ompl.rrt_star"] >= 3 and progress["arm.ompl.bit_star"] >= 3
        assert progress["arm.rrt_connect"] == 0  # not an anytime planner
        version, host, unit = con.execute("SELECT version, hostname, length_unit FROM experiments").fetchone()
        assert version == f"MotionKit {importlib.metadata.version('motionkit')}"
        assert host == "unspecified" and unit == "rad"


def test_time_is_the_search_stage_and_the_other_stages_are_their_own_attributes(comparison):
    con = sqlite3.connect(comparison.out_dir / "benchmark" / "plannerarena.db")
    con.row_factory = sqlite3.Row
    rows = con.execute("SELECT p.name AS planner, r.* FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id")
    enums = {(n, v): d for n, v, d in con.execute("SELECT name, value, description FROM enums")}
    seen = 0
    for row in rows:
        rec = comparison.records[f"arm_planar2r_around_disc__{row['planner']}__s0__r0"]
        st = rec["stats"]
        assert rec["status"] == "solved" and enums[("outcome", row["outcome"])] == "solved"
        assert enums[("status", row["status"])] == "Exact solution" and row["solved"] == 1
        assert row["time"] == pytest.approx(st["search_time_s"])
        assert row["setup_time"] == pytest.approx(st["setup_time_s"])
        assert row["validation_time"] == pytest.approx(st["validation_time_s"])
        assert row["simplification_time"] == pytest.approx(st["simplify_time_s"])
        assert row["solve_time"] == pytest.approx(rec["solve_time_s"])
        assert row["time"] + row["setup_time"] + row["validation_time"] < row["solve_time"]
        assert row["solution_length"] == pytest.approx(st["raw_path_length_rad"])
        assert row["simplified_solution_length"] == pytest.approx(st["path_length_rad"])
        assert row["solution_segments"] == len(rec["solution"]["path"]) - 1
        assert row["correct_solution"] == 1 and row["approximate_solution"] == 0
        assert row["memory"] is not None and row["memory"] >= 0.0
        seen += 1
    assert seen == len(PLANNERS)
    # best cost over time never rises (anytime planners), and its last value is the run's best cost
    for planner in ("arm.ompl.rrt_star", "arm.ompl.bit_star"):
        samples = con.execute(
            "SELECT g.time, g.best_cost, r.best_cost FROM progress g JOIN runs r ON g.runid = r.id "
            "JOIN plannerConfigs p ON r.plannerid = p.id WHERE p.name = ? ORDER BY g.time", (planner,)).fetchall()
        costs = [c for _, c, _ in samples if c is not None]
        assert costs and all(b <= a + 1e-12 for a, b in zip(costs, costs[1:], strict=False))
        assert costs[-1] == pytest.approx(samples[0][2])
        times = [t for t, _, _ in samples]
        assert times == sorted(times) and times[-1] <= row_time(con, planner) + 1e-6


def row_time(con: sqlite3.Connection, planner: str) -> float:
    return con.execute("SELECT r.time FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id WHERE p.name = ?",
                       (planner,)).fetchone()[0]


def test_no_host_name_or_absolute_path_in_the_logs(comparison):
    text = "".join(p.read_text() for p in (comparison.out_dir / "benchmark").glob("*.log"))
    assert f"Running on {socket.gethostname()}" not in text
    assert str(library_root()) not in text and str(Path.home()) not in text


def test_planner_arenas_own_loader_reads_the_database(comparison):
    database = pytest.importorskip("plannerarena.database", reason="plannerarena (pip) not installed")
    data = database.load_database(comparison.out_dir / "benchmark" / "plannerarena.db")
    assert data["problem_names"] == ["arm_planar2r_around_disc"]
    assert set(data["planner_configs"]["planner"].cast(str).to_list()) == set(PLANNERS)
    assert {"time", "solution length", "best cost", "memory", "status"} <= set(data["attributes"])
    assert data["runs"].height == len(PLANNERS) and data["progress"].height > 0
    assert {"kind", "length unit"} <= set(data["parameters"])


def test_the_report_draws_the_anytime_planners_best_cost_over_time(comparison):
    from motionkit.problems.report import plot_progress

    records = list(comparison.records.values())
    assert plot_progress([r for r in records if r["planner"] == "arm.rrt_connect"], "rad") is None
    assert plot_progress(records, "rad") is not None
    assert 'alt="arm_planar2r_around_disc: best cost over time"' in comparison.report.read_text()


def test_values_that_are_not_one_number_are_written_as_null():
    from motionkit.problems.benchlog import RunView, format_benchmark_log

    row = {"planner": "p", "status": "solved", "seed": 3, "solve_time_s": 0.5, "valid": True}
    record = {"stats": {"iterations": [10, 12], "search_time_s": "nan", "waypoints": 4}}
    log = format_benchmark_log("x", [RunView(row, record)])
    line = next(ln for ln in log.splitlines() if ln.count("; ") == len(RUN_PROPERTIES))
    values = dict(zip([name for name, _, _ in RUN_PROPERTIES], line.split("; "), strict=False))
    assert values["iterations"] == "" and values["time"] == "" and values["solution segments"] == "3"
    assert values["seed"] == "3" and values["solve time"] == "0.5" and values["correct solution"] == "1"
