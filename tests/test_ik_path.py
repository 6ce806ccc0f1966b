"""Path-consistent IK: the nearest-solution rule jumps branches on a constructed PUMA line while
the layered-graph method keeps every step below the limit; the DP equals brute force; breaks."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from motionkit.planners.ik import (
    IKProblem,
    cartesian_line,
    consistent_path,
    greedy_path,
    joint_difference,
    solve_ik_analytic,
)
from motionkit.planners.ik.pose import pose_errors
from motionkit.planners.registry import get_planner
from motionkit.robots.catalog import load_robot

# A line near the PUMA wrist singularity (q5 changes sign along it), found by search and fixed.
QA = np.array([1.224, 2.156, -1.912, 0.305, -0.384, -1.549])
QB = np.array([1.685, 2.249, -0.856, 0.75, 0.437, -2.195])
STEP = 0.3


@pytest.fixture(scope="module")
def puma_line():
    robot = load_robot("puma560")
    line = cartesian_line(robot.fk(QA), robot.fk(QB), 25)
    sols = [solve_ik_analytic(robot, T).configurations for T in line]
    return robot, line, sols


def test_cartesian_line_is_straight_with_constant_rotation_rate():
    robot = load_robot("puma560")
    T0, T1 = robot.fk(QA), robot.fk(QB)
    line = cartesian_line(T0, T1, 11)
    assert np.allclose(line[0], T0) and np.allclose(line[-1], T1)
    p = line[:, :3, 3]
    assert np.allclose(p[5], 0.5 * (T0[:3, 3] + T1[:3, 3]))
    _, steps = pose_errors(line[1:], line[:-1])
    assert np.allclose(steps, steps[0])


def test_nearest_rule_jumps_branches_and_consistent_path_does_not(puma_line):
    robot, line, sols = puma_line
    greedy = greedy_path(robot, sols, current=QA, max_joint_step=STEP)
    good = consistent_path(robot, sols, max_joint_step=STEP, current=QA)
    assert any("branch jump" in b["reason"] for b in greedy.breaks)
    assert np.nanmax(greedy.max_step) > 1.0
    assert good.consistent
    assert np.max(good.max_step) <= STEP
    # Independent re-check of the steps and of the poses.
    d = np.abs(joint_difference(robot, good.path[1:], good.path[:-1])).max(axis=1)
    assert d.max() <= STEP
    dp, dr = pose_errors(robot.fk_batch(good.path), line)
    assert max(dp.max(), dr.max()) < 1e-9


def test_planners_on_the_line(puma_line):
    robot, line, _ = puma_line
    problem = IKProblem(robot=robot, targets=line, current=QA, max_joint_step=STEP)
    nearest = get_planner("ik.analytic").solve(problem)
    path = get_planner("ik.path").solve(problem)
    assert nearest.solved and nearest.solution["jumps"]
    assert path.solved and path.validation.valid
    assert path.solution["configurations"].shape == (25, 6)
    assert path.stats["largest_step_rad"] <= STEP < nearest.stats["largest_step_rad"]


def test_dynamic_programme_equals_brute_force():
    robot = load_robot("planar2r")
    rng = np.random.default_rng(4)
    sols = [rng.uniform(-1.5, 1.5, size=(rng.integers(1, 4), 2)) for _ in range(5)]
    w = np.array([2.0, 1.0])
    current = np.zeros(2)
    step = 1.4
    best = np.inf
    for combo in itertools.product(*[range(len(S)) for S in sols]):
        P = np.array([sols[m][k] for m, k in enumerate(combo)])
        if np.abs(P[1:] - P[:-1]).max() > step:
            continue
        cost = np.abs(P[0] - current) @ w + (np.abs(P[1:] - P[:-1]) @ w).sum()
        best = min(best, cost)
    choice = consistent_path(robot, sols, max_joint_step=step, weights=w, current=current)
    if np.isfinite(best):
        assert choice.consistent and choice.cost == pytest.approx(best)
    else:
        assert not choice.consistent


def test_break_reported_where_no_consistent_branch_exists():
    robot = load_robot("planar2r")
    sols = [np.array([[0.0, 0.0]]), np.array([[0.1, 0.0]]), np.array([[2.0, 0.0]]), np.array([[2.1, 0.0]]),
            np.zeros((0, 2))]
    choice = consistent_path(robot, sols, max_joint_step=0.5)
    poses = [b["pose"] for b in choice.breaks]
    assert poses == [2, 4]
    assert "no consistent branch" in choice.breaks[0]["reason"]
    assert "no IK solution" in choice.breaks[1]["reason"]
    assert np.allclose(choice.path[:4, 0], [0.0, 0.1, 2.0, 2.1])


def test_path_planner_needs_a_step_limit():
    robot = load_robot("puma560")
    problem = IKProblem(robot=robot, targets=cartesian_line(robot.fk(QA), robot.fk(QB), 3), current=QA)
    res = get_planner("ik.path").solve(problem)
    assert res.status.value == "error" and "maximum joint step" in res.message


def test_path_planner_on_a_redundant_arm_uses_numeric_solutions():
    robot = load_robot("panda")
    q0 = np.array([0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.6])
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.15, 0.05]
    line = cartesian_line(T0, T1, 6)
    problem = IKProblem(robot=robot, targets=line, current=q0, max_joint_step=0.5)
    res = get_planner("ik.path").solve(problem, {"numeric_solutions": 3}, seed=0, time_limit=3.0)
    assert res.solved, res.message
    assert res.solution["source"] == "numeric"
    path = res.solution["configurations"]
    dp, dr = pose_errors(robot.fk_batch(path), line)
    assert dp.max() <= 1e-6 and dr.max() <= 1e-6
    assert np.abs(np.diff(path, axis=0)).max() <= 0.5
    nearest = get_planner("ik.numeric").solve(problem, {"num_solutions": 2}, seed=0, time_limit=3.0)
    assert nearest.solved and nearest.solution["configurations"].shape == (6, 7)
