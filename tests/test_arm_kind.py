"""The ``arm_plan`` problem kind: schema, building, and the library examples' expected outcomes."""

from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.arm import JointGoal, PoseGoal
from motionkit.planners.result import Status
from motionkit.problems.errors import ProblemError, ProblemValidationError
from motionkit.problems.loader import load_problem, load_problem_text
from motionkit.problems.run import solve_problem

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library" / "arm"

BASE = """
format_version: 1
name: t
kind: arm_plan
robot: planar2r
planners: [{id: arm.rrt_connect}]
time_limit: 1.0
"""


def test_wrong_start_length_names_the_field():
    with pytest.raises(ProblemValidationError) as err:
        load_problem_text(BASE + "arm_plan: {start: [0.0, 0.1, 0.2], goal: [1.0, 0.0]}\n")
    assert err.value.field == "arm_plan.start" and err.value.got == 3


def test_wrong_goal_set_entry_names_its_index():
    with pytest.raises(ProblemValidationError) as err:
        load_problem_text(BASE + "arm_plan: {start: [0.0, 0.1], goals: [[1.0, 0.0], [1.0]]}\n")
    assert err.value.field == "arm_plan.goals[1]"


@pytest.mark.parametrize("section", [
    "arm_plan: {start: [0.0, 0.1]}",
    "arm_plan: {start: [0.0, 0.1], goal: [1.0, 0.0], goals: [[1.0, 0.0]]}",
    "arm_plan: {goal: [1.0, 0.0]}",
    "arm_plan: {start: [0.0, 0.1], goal: [1.0, 0.0], speed: 3}",
])
def test_ambiguous_or_incomplete_sections_are_rejected(section):
    with pytest.raises(ProblemError):
        load_problem_text(BASE + section + "\n")


def test_moveit_request_gives_start_and_a_goal_set():
    loaded = load_problem(LIBRARY / "panda_table_moveit.yaml")
    problem = loaded.problem
    assert isinstance(problem.goal, JointGoal) and problem.goal.configurations.shape == (2, 7)
    assert np.allclose(problem.start, [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    assert len(problem.scene.obstacles) == 3


def test_a_moveit_pair_becomes_a_problem_file():
    from motionkit.problems.kinds.arm_plan import moveit_problem_yaml

    text = moveit_problem_yaml("pair", "moveit/panda_table_scene.yaml", "moveit/panda_table_request.yaml")
    loaded = load_problem_text(text, base_dir=LIBRARY)
    direct = load_problem(LIBRARY / "panda_table_moveit.yaml")
    assert np.array_equal(loaded.problem.start, direct.problem.start)
    assert np.array_equal(loaded.problem.goal.configurations, direct.problem.goal.configurations)
    assert [o.name for o in loaded.problem.scene.obstacles] == [o.name for o in direct.problem.scene.obstacles]


def test_an_mbm_pair_builds_the_panda_with_the_requests_fingers(tmp_path):
    from motionkit.problems.kinds.arm_plan import moveit_problem_yaml

    request = (LIBRARY / "moveit" / "panda_table_request.yaml").read_text().replace("0.04, 0.04]", "0.065, 0.065]")
    (tmp_path / "request.yaml").write_text(request)
    (tmp_path / "scene.yaml").write_text((LIBRARY / "moveit" / "panda_table_scene.yaml").read_text())
    loaded = load_problem_text(moveit_problem_yaml("wide", "scene.yaml", "request.yaml"), base_dir=tmp_path)
    narrow = load_problem(LIBRARY / "panda_table_moveit.yaml").robot

    def finger_origin(robot):
        g = next(g for g in robot.geometries if g.name == "panda_leftfinger_0")
        return (robot.link_poses(robot.home)[g.link] @ g.offset)[:3, 3]

    # Each finger sits 0.065 m from the hand's centre plane instead of 0.04 m: 2.5 cm further out.
    assert abs(np.linalg.norm(finger_origin(loaded.robot) - finger_origin(narrow)) - 0.025) < 1e-9


def test_pose_goal_builds_a_pose_goal():
    loaded = load_problem(LIBRARY / "planar3r_pose_goal.yaml")
    goal = loaded.problem.goal
    assert isinstance(goal, PoseGoal)
    assert np.allclose(goal.pose[:3, 3], [0.2, 1.9, 0.0])


@pytest.mark.parametrize("name", sorted(p.name for p in LIBRARY.glob("*.yaml")))
def test_library_problem_meets_its_expected_status(name):
    loaded = load_problem(LIBRARY / name)
    assert loaded.expected is not None and loaded.expected.status
    # The first planner of each file is enough here (every planner's validity is tested on MBM).
    result = solve_problem(loaded, planner_id=loaded.planners[0][0])[0]
    assert result.status.value == loaded.expected.status, result.message
    if result.status == Status.SOLVED:
        path = np.asarray(result.solution["path"])
        assert np.array_equal(path[0], loaded.problem.start)
        assert result.validation.valid
        goal = loaded.problem.goal
        if isinstance(goal, PoseGoal):
            T = loaded.robot.fk(path[-1])
            assert np.linalg.norm(T[:3, 3] - goal.pose[:3, 3]) <= goal.position_tolerance_m
        else:
            assert min(np.abs(path[-1] - g).max() for g in goal.configurations) == 0.0
        if result.solution.get("time_parameterized"):
            check_trajectory(loaded, result.solution)
    if result.status == Status.INFEASIBLE:
        assert "<->" in result.message


def check_trajectory(loaded, solution) -> None:
    """The TOPP-RA trajectory: from the path's start to its end, within the rate limits, FCL-valid."""
    from motionkit.planners.validate import validate_trajectory

    t, q = np.asarray(solution["times"]), np.asarray(solution["positions"])
    qd, qdd = np.asarray(solution["velocities"]), np.asarray(solution["accelerations"])
    lim = loaded.robot.limits
    path = np.asarray(solution["path"])
    assert np.all(np.diff(t) > 0)
    assert np.allclose(q[0], path[0], atol=1e-9) and np.allclose(q[-1], path[-1], atol=1e-9)
    assert np.allclose(qd[0], 0.0, atol=1e-9) and np.allclose(qd[-1], 0.0, atol=1e-6)
    assert np.all(np.abs(qd) <= lim.velocity * (1 + 1e-6)) and np.all(np.abs(qdd) <= lim.acceleration * (1 + 1e-6))
    # Finite differences of the sampled positions agree with the reported velocities.
    mid = 0.5 * (qd[1:] + qd[:-1])
    assert np.allclose(np.diff(q, axis=0) / np.diff(t)[:, None], mid, atol=0.05 * lim.velocity.max())
    assert validate_trajectory(loaded.scene, t, q, qd, qdd).valid


def test_enclosed_goal_fails_at_the_time_limit_and_really_has_no_path():
    from scipy import ndimage

    loaded = load_problem(LIBRARY / "planar2r_enclosed_goal.yaml")
    problem = loaded.problem
    # Independent truth: on a 2-degree grid of the joint space (FCL, the arm's own limits), start
    # and goal lie in different free components; the blocked band is far wider than a grid cell.
    g = np.linspace(-np.pi, np.pi, 181)
    grid = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    occupied = problem.scene.in_collision_batch(grid).reshape(181, 181)
    labels, _ = ndimage.label(~occupied)

    def cell(q):
        return tuple(np.round((q + np.pi) / (2 * np.pi) * 180).astype(int))

    goal = problem.goal.configurations[0]
    assert labels[cell(problem.start)] and labels[cell(goal)]
    assert labels[cell(problem.start)] != labels[cell(goal)]
    result = solve_problem(loaded, time_limit=0.3)[0]
    assert result.status == Status.FAILED and "time limit" in result.message
    # The search used its whole share of the clock: all but the reserve kept for validation.
    from motionkit.planners.budget import RunClock

    assert result.solve_time_s >= 0.3 - RunClock(0.3).reserve_s()


def test_sphere_filter_with_fcl_confirmation_gives_fcls_answers():
    from motionkit.planners.arm import ArmPlanProblem
    from motionkit.planners.arm.checkers import motion_checker, sphere_checker
    from motionkit.planners.arm.settings import CheckerSettings
    from motionkit.planners.scene import Obstacle, Scene
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Box
    from motionkit.robots.spatial import transform

    robot = load_robot("planar2r")
    scene = Scene([Obstacle("block", Box((0.4, 0.3, 0.2)), transform(p=[1.1, 0.6, 0.0]))], robot)
    problem = ArmPlanProblem(robot, scene, [0.0, 0.0], JointGoal(np.array([[1.0, 0.0]])))
    Q = robot.limits.sample(np.random.default_rng(3), 2000)
    truth = scene.in_collision_batch(Q)
    spheres = sphere_checker(problem).in_collision_batch(Q)
    assert not np.any(truth & ~spheres) and np.any(spheres & ~truth)  # conservative, not exact
    checker = motion_checker(problem, CheckerSettings(kind="spheres_fcl", edge_resolution_m=0.05))
    np.testing.assert_array_equal(checker.valid_batch(Q), ~truth)
    assert 0 < checker.confirmed_states == spheres.sum()  # FCL saw only what the spheres flagged


def test_a_segment_the_validator_rejects_is_replanned_and_the_result_is_fcl_valid():
    from motionkit.planners.arm import ArmPlanProblem
    from motionkit.planners.registry import get_planner
    from motionkit.planners.scene import Obstacle, Scene
    from motionkit.planners.validate import validate_path
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Box
    from motionkit.robots.spatial import rotz, transform

    robot = load_robot("planar2r")
    # A 1 mm radial wall at 0.35 rad, radius 1.5 to 2.2 m: the straight swing 0 -> 0.7 rad crosses it
    # between the samples of a coarse edge check (0.3 m of motion apart).
    wall = Obstacle("wall", Box((0.7, 0.001, 0.5)), transform(rotz(0.35), [1.85 * np.cos(0.35),
                                                                          1.85 * np.sin(0.35), 0.0]))
    problem = ArmPlanProblem(robot, Scene([wall], robot), [0.0, 0.0], JointGoal(np.array([[0.7, 0.0]])))
    assert not validate_path(problem.scene, np.array([[0.0, 0.0], [0.7, 0.0]])).valid
    options = {"checker": {"edge_resolution_m": 0.3}, "timing": {"enabled": False}, "validation": {"max_attempts": 8}}
    once = get_planner("arm.rrt_connect").solve(problem, dict(options, validation={"max_attempts": 1}), seed=0,
                                                time_limit=5.0)
    assert once.status == Status.FAILED and "wall" in str(once.message)
    result = get_planner("arm.rrt_connect").solve(problem, options, seed=0, time_limit=5.0)
    assert result.status == Status.SOLVED and result.stats["segment_repairs"] >= 1
    path = np.asarray(result.solution["path"])
    assert np.array_equal(path[0], [0.0, 0.0]) and np.array_equal(path[-1], [0.7, 0.0])
    assert validate_path(problem.scene, path).valid
