"""Stages of the arm pipeline on their own.

Truths: forward kinematics and ``robots.spatial.pose_error`` for the pose-goal stage (every
configuration it returns must reach the pose within the stated tolerances); FCL contacts of the
scene for the endpoint stage; the edge-step formula n = max(1, ceil(Σ w_j |Δq_j| / step)) with the
validator's weights for ``MotionChecker.with_step``; arithmetic for the combined search stats.
"""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.arm import ArmPlanProblem, JointGoal, PoseGoal
from motionkit.planners.arm.checkers import motion_checker
from motionkit.planners.arm.endpoints import check_endpoints
from motionkit.planners.arm.goals import goal_configurations
from motionkit.planners.arm.ompl_planners import OMPLStats
from motionkit.planners.arm.repair import Candidate, plan_repair
from motionkit.planners.arm.rrt_connect import RRTConnectStats
from motionkit.planners.arm.settings import CheckerSettings
from motionkit.planners.result import Validation
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import motion_bound
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Cylinder
from motionkit.robots.spatial import pose_error, transform


def test_a_pose_goal_becomes_distinct_ik_solutions_within_its_tolerances():
    robot = load_robot("planar3r")
    target = robot.fk(np.array([0.7, 0.9, -1.1]))
    goal = PoseGoal(target, position_tolerance_m=1e-3, orientation_tolerance_rad=1e-2, max_solutions=8)
    problem = ArmPlanProblem(robot, None, np.zeros(3), goal)
    Q = goal_configurations(problem, seed=0, deadline=1e18)
    # A planar 3R arm reaches a reachable planar pose with the elbow up and with it down (the
    # tolerances admit a small patch around each, so a branch may give more than one solution).
    assert 2 <= len(Q) <= 8
    assert set(np.sign(Q[:, 1]).astype(int)) == {-1, 1}
    for i, q in enumerate(Q):
        e = pose_error(robot.fk(q), target)
        assert np.linalg.norm(e[:3]) <= 1e-3 and np.linalg.norm(e[3:]) <= 1e-2
        assert robot.limits.within(q)
        assert all(np.abs(q - Q[j]).max() > 1e-3 for j in range(i))
    # Same seed, same goals.
    np.testing.assert_array_equal(Q, goal_configurations(problem, seed=0, deadline=1e18))


def test_an_unreachable_pose_goal_has_no_configurations():
    robot = load_robot("planar3r")
    far = transform(p=[10.0, 0.0, 0.0])
    problem = ArmPlanProblem(robot, None, np.zeros(3), PoseGoal(far))
    assert goal_configurations(problem, seed=0, deadline=1e18).shape == (0, 3)


def _post_problem(goals):
    robot = load_robot("planar2r")
    scene = Scene([Obstacle("post", Cylinder(0.15, 0.3), transform(p=[1.5, 0.0, 0.0]))], robot)
    return ArmPlanProblem(robot, scene, [0.0, 1.2], JointGoal(np.asarray(goals, dtype=float)))


def test_endpoint_stage_keeps_the_fcl_free_goals_and_names_the_contact_otherwise():
    problem = _post_problem([[0.0, 0.0], [1.0, 0.0]])  # the first reaches straight into the post
    assert problem.scene.contacts(problem.goal.configurations[0]) and not problem.scene.contacts(
        problem.goal.configurations[1])
    usable = check_endpoints(problem, problem.goal.configurations)
    assert usable.infeasible is None
    np.testing.assert_array_equal(usable.goals, [[1.0, 0.0]])
    blocked = check_endpoints(problem, problem.goal.configurations[:1])
    assert blocked.infeasible is not None and blocked.infeasible.stats["infeasible_at"] == "goal"
    assert "post" in blocked.infeasible.message
    assert ["post"] in [sorted(set(p) & {"post"}) for p in blocked.infeasible.stats["contacts"]]


def test_with_step_gives_a_new_checker_and_leaves_the_old_one_as_it_was():
    problem = _post_problem([[1.0, 0.0]])
    checker = motion_checker(problem, CheckerSettings(kind="fcl", edge_resolution_m=0.05))
    finer = checker.with_step(0.01)
    assert checker.step == 0.05 and finer.step == 0.01 and finer is not checker
    w = motion_bound(problem.robot).weights
    dq = np.array([[0.8, -0.3]])
    for c in (checker, finer):
        assert c.sample_counts(dq)[0] == max(1, int(np.ceil(np.abs(dq[0]) @ w / c.step)))
    a, b = np.array([1.0, 0.0]), np.array([-1.0, 0.0])  # through the post at q1 = 0
    assert not checker.edge_valid(a, b)
    calls = checker.calls
    assert not finer.edge_valid(a, b)
    assert finer.calls > 0 and checker.calls == calls  # counters are per checker


def test_a_repair_widens_to_valid_waypoints_and_a_failure_inside_a_fresh_repair_is_not_repaired():
    problem = _post_problem([[1.0, 0.0]])
    checker = motion_checker(problem, CheckerSettings(kind="fcl"))
    path = np.array([[0.0, 1.2], [0.5, 0.4], [0.0, 0.0], [0.6, -0.2], [1.0, 0.0]])
    assert not checker.valid(path[2]) and checker.valid(path[1]) and checker.valid(path[3])
    failed = Validation(valid=False, details={"collision": {"segment": 2}})
    repair = plan_repair(problem, Candidate(path, path), failed, checker)
    assert (repair.lo, repair.hi) == (1, 3)
    spliced = repair.splice(np.array([path[1], [0.9, 0.5], path[3]]))
    assert spliced.spliced == (1, 3) and len(spliced.path) == 5
    np.testing.assert_array_equal(spliced.path[[0, 1, 3, 4]], path[[0, 1, 3, 4]])
    assert plan_repair(problem, spliced, Validation(valid=False, details={"collision": {"segment": 1}}),
                       checker) is None
    assert plan_repair(problem, Candidate(path, path), Validation(valid=False, details={}), checker) is None


@pytest.mark.parametrize("n", [1, 3])
def test_search_stats_add_counters_and_keep_the_latest_values(n):
    rrt = [RRTConnectStats(iterations=10 * (k + 1), nodes_start_tree=k, nodes_goal_tree=1, direct=k == n - 1)
           for k in range(n)]
    total = rrt[0]
    for s in rrt[1:]:
        total = total.then(s)
    assert total.as_dict() == {"iterations": 10 * n * (n + 1) // 2, "tree_nodes": n, "direct": True}
    ompl = OMPLStats(5, "Exact solution", 2.0, 3.0).then(OMPLStats(7, "Timeout"))
    assert ompl.as_dict() == {"edges_checked": 12, "ompl_status": "Timeout", "ompl_cost": 2.0,
                              "ompl_first_cost": 3.0}


def test_a_candidate_fcl_cannot_decide_is_not_valid_and_the_attempts_go_on(monkeypatch):
    from motionkit.planners.arm import pipeline
    from motionkit.planners.registry import get_planner
    from motionkit.planners.scene import CollisionUndecidedError

    robot = load_robot("panda")
    scene = Scene([Obstacle("post", Cylinder(0.08, 1.0), transform(p=[0.45, 0.0, 0.5]))], robot)
    goal = robot.home + np.array([1.2, 0.2, 0.0, 0.3, 0.0, -0.2, 0.0])
    problem = ArmPlanProblem(robot, scene, robot.home, JointGoal(goal[None]))
    real, calls = pipeline.validate, []

    def contradicting_once(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise CollisionUndecidedError("FCL cannot decide 'a' against 'b': planted", ("a", "b"))
        return real(*args, **kwargs)

    monkeypatch.setattr(pipeline, "validate", contradicting_once)
    res = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=10.0)
    assert res.status.value == "solved" and res.validation.valid
    assert len(calls) >= 2 and res.stats["attempts"] >= 2
    # a run whose every candidate is undecided fails and says why; it is never "solved"
    monkeypatch.setattr(pipeline, "validate", lambda *a, **k: (_ for _ in ()).throw(
        CollisionUndecidedError("FCL cannot decide 'a' against 'b': planted", ("a", "b"))))
    res = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=3.0)
    assert res.status.value == "failed" and "undecided" in res.message
