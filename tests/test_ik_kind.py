"""The ``ik:`` problem kind: the library problems load, run and meet their expectations; bad
sections are rejected with the field named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.ik import IKProblem
from motionkit.planners.ik.pose import pose_errors
from motionkit.problems.errors import ProblemError
from motionkit.problems.loader import load_problem, load_problem_text
from motionkit.problems.run import solve_problem

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library" / "ik"
FILES = sorted(LIBRARY.glob("*.yaml"))


def test_library_has_six_to_eight_problems():
    assert 6 <= len(FILES) <= 8


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_library_problem_meets_expectation(path):
    loaded = load_problem(path)
    assert isinstance(loaded.problem, IKProblem)
    spec = loaded.expected
    for (pid, _), res in zip(loaded.planners, solve_problem(loaded), strict=True):
        want = spec.for_planner(pid)
        assert res.status.value == want.status, f"{pid}: {res.message}"
        for name, fig in want.figures.items():
            value = res.stats[name]
            if fig.value is not None:
                assert abs(value - fig.value) <= (fig.abs_tol or 0.0) + 1e-12, name
            if fig.min is not None:
                assert value >= fig.min, name
            if fig.max is not None:
                assert value <= fig.max, name
        if res.solved:
            Q = res.solution["configurations"]
            targets = loaded.problem.targets if loaded.problem.is_path else loaded.problem.target
            dp, dr = pose_errors(loaded.problem.robot.fk_batch(Q), targets)
            assert dp.max() <= loaded.problem.position_tol
            if not loaded.problem.position_only:
                assert dr.max() <= loaded.problem.orientation_tol


def test_collision_problem_names_the_contact_pair():
    loaded = load_problem(LIBRARY / "planar2r_collision_rejects_nearest.yaml")
    (res,) = solve_problem(loaded)
    (rej,) = res.solution["rejected"]
    assert rej["branch"] == "elbow up" and any("disc" in pair for pair in rej["contacts"])


BASE = """
format_version: 1
name: t
kind: ik
robot: puma560
planners: [{id: ik.analytic}]
ik:
"""


@pytest.mark.parametrize("section, field", [
    ("  target: {position: [0.5, 0, 0.3], rpy: [0, 0, 0]}\n  current: [0, 0, 0]\n", "ik.current"),
    ("  target: {position: [0.5, 0, 0.3], rpy: [0, 0, 0]}\n  weights: [1, 1]\n", "ik.weights"),
    ("  target: {position: [0.5, 0, 0.3], rpy: [0, 0, 0]}\n  current: [9, 0, 0, 0, 0, 0]\n", "ik.current[0]"),
    ("  current: [0, 0, 0, 0, 0, 0]\n", "ik"),
    ("  target: {position: [0.5, 0, 0.3]}\n", "ik.target"),
    ("  target: {position: [0.5, 0, 0.3], rpy: [0, 0, 0]}\n  selection: cheapest\n", "ik.selection"),
])
def test_bad_sections_name_the_field(section, field):
    with pytest.raises(ProblemError) as err:
        load_problem_text(BASE + section)
    assert err.value.field is not None and err.value.field.startswith(field)


def test_line_section_builds_a_path():
    text = BASE + ("  line: {start: {position: [0.4, -0.2, 0.3], rpy: [0, 1.5, 0]}, "
                   "end: {position: [0.4, 0.2, 0.3], rpy: [0, 1.5, 0]}, steps: 9}\n  max_joint_step: 0.4\n")
    loaded = load_problem_text(text)
    assert loaded.problem.targets.shape == (9, 4, 4)
    assert np.allclose(loaded.problem.targets[4, :3, 3], [0.4, 0.0, 0.3])
    assert loaded.problem.max_joint_step == 0.4


def test_planar2r_must_be_position_only():
    text = BASE.replace("robot: puma560", "robot: planar2r") + "  target: {position: [1.0, 0.5, 0], rpy: [0, 0, 0]}\n"
    with pytest.raises(ProblemError) as err:
        load_problem_text(text)
    assert err.value.field == "ik.position_only"
