"""Problem kinds `trajectory` / `time_parameterization`, the library, Result contents, export and plots."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from motionkit.planners import Result, get_planner, list_planners
from motionkit.planners.trajectory import (
    TrajectoryProblem,
    cubic,
    export_csv,
    export_json,
    plot_trajectory,
)
from motionkit.problems.errors import ProblemValidationError
from motionkit.problems.loader import load_problem
from motionkit.problems.run import solve_problem
from motionkit.robots.limits import JointLimits

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library" / "trajectory"


def test_planners_are_registered_for_both_kinds():
    ids = {s.id for s in list_planners("trajectory")}
    assert {
        "traj.cubic",
        "traj.quintic",
        "traj.lspb",
        "traj.min_jerk",
        "traj.min_time",
        "traj.toppra",
        "traj.ruckig",
        "traj.ruckig_blend",
        "traj.stop_at_vias",
    } <= ids
    assert ids == {s.id for s in list_planners("time_parameterization")}


@pytest.mark.parametrize("path", sorted(LIBRARY.glob("*.yaml")), ids=lambda p: p.stem)
def test_library_problem_solves_as_expected(path):
    loaded = load_problem(path)
    results = solve_problem(loaded)
    assert results
    for r in results:
        assert r.status.value == loaded.expected.status, (r.planner, r.message)
        assert r.validation is not None and r.validation.valid
        sol = r.solution
        t = np.asarray(sol["times"])
        assert np.allclose(np.diff(t)[:-1], sol["period_s"])
        assert np.asarray(sol["positions"]).shape == (len(t), loaded.problem.dof)
        assert np.asarray(sol["accelerations"]).shape == (len(t), loaded.problem.dof)
        assert r.stats["violations"] == 0
        for name, spec in loaded.expected.for_planner(r.planner).figures.items():
            got = r.stats[name]
            if spec.value is not None:
                assert abs(got - spec.value) <= (spec.abs_tol or 0.0) + (spec.rel_tol or 0.0) * abs(
                    spec.value
                )
            assert spec.min is None or got >= spec.min, (r.planner, name, got)
            assert spec.max is None or got <= spec.max, (r.planner, name, got)


def test_craig_problem_gives_the_textbook_cubic():
    loaded = load_problem(LIBRARY / "craig_cubic_example.yaml")
    r = get_planner("traj.cubic").solve(loaded.problem, {"time_scaling": "none"})
    c = np.asarray(r.solution["coefficients"])[0, :, 0] * 180.0 / np.pi
    np.testing.assert_allclose(c, [15.0, 0.0, 20.0, -40.0 / 9.0], atol=1e-9)


def test_panda_blend_is_shorter_than_stopping():
    loaded = load_problem(LIBRARY / "panda_jerk_limited_vias.yaml")
    assert loaded.problem.limits.jerk[0] == 50.0
    np.testing.assert_allclose(loaded.problem.limits.velocity, loaded.robot.limits.velocity)
    blend, stop = solve_problem(loaded)
    assert blend.solution["duration_s"] < stop.solution["duration_s"]


def _write(tmp_path, section: str, kind: str = "trajectory", robot: str | None = None) -> Path:
    text = f"format_version: 1\nname: t\nkind: {kind}\n"
    if robot:
        text += f"robot: {robot}\n"
    text += "planners:\n  - {id: traj.ruckig}\ntime_limit: 5\nseed: 0\n" + f"{kind}:\n" + section
    p = tmp_path / "p.yaml"
    p.write_text(text)
    return p


def test_kind_rejects_bad_sections(tmp_path):
    with pytest.raises(ProblemValidationError):
        load_problem(_write(tmp_path, "  waypoints: [[0.0, 1.0], [1.0]]\n"))
    with pytest.raises(ProblemValidationError):
        load_problem(_write(tmp_path, "  waypoints: [[0.0], [1.0]]\n  speed: 3\n"))
    with pytest.raises(ProblemValidationError) as err:
        load_problem(
            _write(tmp_path, "  waypoints: [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]]\n", robot="panda")
        )
    assert "7" in str(err.value)
    with pytest.raises(ProblemValidationError) as err:
        load_problem(_write(tmp_path, "  waypoints: [[0.0], [1.0]]\n  limits: {velocity: [1.0, 2.0]}\n"))
    assert "limits.velocity" in str(err.value)
    with pytest.raises(ProblemValidationError) as err:
        load_problem(
            _write(
                tmp_path,
                "  waypoints: [[0.0], [1.0]]\n  limits: {upper: 0.5, velocity: 1, acceleration: 1}\n",
            )
        )
    assert "outside the position limits" in str(err.value)
    with pytest.raises(ProblemValidationError):
        load_problem(
            _write(
                tmp_path,
                "  waypoints: [[0.0], [1.0]]\n  cartesian: {start: [0.0], "
                "line_to: {position: [1, 0, 0], rpy: [0, 0, 0]}}\n",
            )
        )


def test_result_round_trips_through_json():
    L = JointLimits.make([-5.0], [5.0], [1.0], [2.0], [10.0])
    r = get_planner("traj.ruckig").solve(TrajectoryProblem(np.array([[0.0], [1.0]]), L))
    back = Result.from_json(r.to_json())
    assert back.status == r.status and back.validation.valid
    np.testing.assert_allclose(np.asarray(back.solution["positions"]), r.solution["positions"])


def test_infeasible_polynomial_is_not_solved():
    # Given times too short and no time scaling: the verifier must refuse it.
    L = JointLimits.make([-5.0], [5.0], [1.0], [2.0])
    prob = TrajectoryProblem(np.array([[0.0], [2.0]]), L, times=np.array([0.0, 1.0]))
    r = get_planner("traj.cubic").solve(prob, {"time_scaling": "none"})
    assert r.status.value == "failed" and "velocity" in r.message
    r = get_planner("traj.lspb").solve(prob, {"time_scaling": "none"})
    assert r.status.value == "infeasible" and "condition" in r.message


def test_export_csv_json_and_plot(tmp_path):
    tr = cubic([0.0, 1.0], [1.0, -1.0], 2.0)
    p = export_csv(tr, tmp_path / "t.csv", period=0.1)
    rows = list(csv.reader(p.open()))
    assert rows[0][:3] == ["t", "q0", "q1"] and len(rows) == 22
    assert float(rows[11][1]) == pytest.approx(float(tr.evaluate(1.0)[0]), abs=1e-15)
    data = json.loads(export_json(tr, tmp_path / "t.json", period=0.5).read_text())
    assert data["t"] == [0.0, 0.5, 1.0, 1.5, 2.0]
    np.testing.assert_allclose(data["qd"], tr.evaluate(np.array(data["t"]), 1), atol=1e-15)
    L = JointLimits.make([-2, -2], [2, 2], [1, 1], [2, 2], [10, 10])
    png = plot_trajectory(tr, tmp_path / "t.png", L, via_times=[0.0, 2.0])
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("method", ["toppra", "ruckig_blend", "stop_at_vias"])
def test_time_path_for_other_planners(method):
    from motionkit.planners.trajectory import time_path

    P = np.array([[0.0, 0.0], [0.5, 0.2], [0.5, 0.2], [1.0, -0.3]])
    jerk = np.inf if method == "toppra" else 20.0
    L = JointLimits.make([-2, -2], [2, 2], [1, 1], [2, 2], [jerk, jerk])
    traj, times, rep = time_path(P, L, method=method)
    assert rep.valid, rep.violations
    np.testing.assert_allclose(traj.evaluate(times), P, atol=1e-9)


def test_cubic_with_given_via_velocities(tmp_path):
    p = tmp_path / "v.yaml"
    p.write_text(
        "format_version: 1\nname: v\nkind: trajectory\nplanners:\n"
        "  - {id: traj.cubic, options: {via_velocities: given, time_scaling: none}}\n"
        "trajectory:\n  waypoints: [[0.0], [1.0], [0.5]]\n  times: [0.0, 1.0, 2.0]\n"
        "  velocities: [[0.0], [0.3], [0.0]]\n  limits: {velocity: 5.0, acceleration: 20.0}\n"
    )
    loaded = load_problem(p)
    (r,) = solve_problem(loaded)
    assert r.solved
    c = np.asarray(r.solution["coefficients"])
    np.testing.assert_allclose(c[0, 1, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(c[1, 1, 0], 0.3, atol=1e-15)  # velocity at the via, as given
    bad = tmp_path / "b.yaml"
    bad.write_text(p.read_text().replace("[[0.0], [0.3], [0.0]]", "[[0.0], [0.3]]"))
    with pytest.raises(ProblemValidationError):
        load_problem(bad)
