"""Arm planners on MotionBenchMaker Panda problems (the shared dev split), end to end.

Truth: every solved path is re-validated here with the FCL validator (discrete + continuous),
its endpoints compared with the request's start and goal, and its waypoints with the joint
limits; problems whose start or goal the Panda model puts in collision (or outside its limits)
must come back ``infeasible`` naming the same contact pair / joint that FCL ``Scene.contacts``
/ ``JointLimits.violations`` report for that configuration.
"""

from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.arm import ArmPlanProblem, JointGoal
from motionkit.planners.registry import get_planner
from motionkit.planners.result import Status
from motionkit.planners.scene import Scene
from motionkit.planners.validate import validate_path
from motionkit.robots.catalog import load_robot

MBM_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "mbm"
ARCHIVE = MBM_DIR / "mbm_panda_dev.tar.bz2"

# 30 problems, all seven families (table_under_pick 3: a goal beyond joint 4's URDF limit, read as the
# bound, as MoveIt does; the cage goals are grasps that clear the cube only with the request's finger
# opening of 0.065 m).
FIXED_SET = [
    ("table_pick", (1, 2, 3, 4, 6, 8)),
    ("table_under_pick", (1, 2, 3, 5, 6)),
    ("box", (1, 2, 7)),
    ("bookshelf_small", (1, 4, 7)),
    ("bookshelf_tall", (3, 4, 7, 8)),
    ("bookshelf_thin", (1, 2, 9)),
    ("cage", (1, 2, 4, 6, 7, 8)),
]
TIME_LIMIT = 10.0  # generous: the machine is shared; failures are still failures


@pytest.fixture(scope="module")
def mbm(tmp_path_factory):
    if not ARCHIVE.is_file():
        pytest.skip(f"MBM archive not found at {ARCHIVE}")
    from motionkit.problems.moveit import load_moveit_request, load_moveit_scene, mbm_problems

    root = tmp_path_factory.mktemp("mbm")
    index = {(fam, i): (scene, req) for fam, i, scene, req in mbm_problems(ARCHIVE, extract_to=root)}
    def problem(family: str, i: int, as_written: bool = False) -> ArmPlanProblem:
        """The problem as MoveIt reads it (goal values beyond a bound become the bound), or with
        ``as_written`` the goals exactly as the request file has them."""
        scene_file, request_file = index[(family, i)]
        req = load_moveit_request(request_file)
        # The request's finger state (0.065 m in MBM) shapes the hand: build the Panda with it.
        robot = load_robot("panda", finger_opening=req.start["panda_finger_joint1"])
        lim = robot.limits
        goals = (req.goal_vectors(robot.joint_names) if as_written
                 else req.joint_goals(robot.joint_names, lim.lower, lim.upper)[0])
        return ArmPlanProblem(robot, Scene(load_moveit_scene(scene_file)), req.start_vector(robot.joint_names),
                              JointGoal(goals), name=f"{family}{i:04d}")

    return problem


def _fixed_problems():
    return [(fam, i) for fam, ids in FIXED_SET for i in ids]


def check_result(problem: ArmPlanProblem, result) -> None:
    """Solved: FCL-valid (re-checked), exact endpoints, within limits. Infeasible: named cause."""
    robot, scene = problem.robot, problem.scene
    goals = problem.goal.configurations
    if result.status == Status.SOLVED:
        path = np.asarray(result.solution["path"])
        assert np.array_equal(path[0], problem.start)
        assert min(np.abs(path[-1] - g).max() for g in goals) == 0.0
        assert robot.limits.within(path).all()
        check = validate_path(scene, path, continuous=True)
        assert check.valid, check.details
        assert result.validation.valid and "continuous" in result.validation.checked_at
    elif result.status == Status.INFEASIBLE:
        bad_goal = [g for g in goals if scene.contacts(g) or robot.limits.violations(g)]
        start_bad = bool(scene.contacts(problem.start) or robot.limits.violations(problem.start))
        assert start_bad or len(bad_goal) == len(goals)
        where = problem.start if start_bad else bad_goal[0]
        pairs = scene.contacts(where)
        if pairs:
            a, b = pairs[0]
            assert f"{a} <-> {b}" in result.message
        else:
            joint = robot.joint_names[robot.limits.violations(where)[0][0]]
            assert joint in result.message
    else:
        pytest.fail(f"{problem.name}: {result.status.value}: {result.message}")


@pytest.mark.parametrize(("family", "index"), _fixed_problems())
def test_default_planner_on_the_fixed_set(mbm, family, index):
    problem = mbm(family, index)
    result = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=TIME_LIMIT)
    check_result(problem, result)


def test_fixed_set_has_thirty_problems_from_all_families():
    assert len(_fixed_problems()) >= 30
    assert len({f for f, _ in FIXED_SET}) == 7


FAST = {"search": {"improve_time_s": 0.05}}
OTHER_PLANNERS = [
    ("arm.ompl.rrt_connect", {}),
    ("arm.ompl.rrt_star", FAST),
    ("arm.ompl.informed_rrt_star", FAST),
    ("arm.ompl.bit_star", FAST),
    ("arm.ompl.prm_star", {"search": {"cost_threshold": 1e6}}),
    ("arm.ompl.kpiece1", {"search": {"range": 0.5}}),
    ("arm.ompl.fmt", {"search": {"num_samples": 150}}),
    ("arm.ompl.aorrtc", FAST),
    ("arm.ompl.rrt_connect_naive", {}),
]


@pytest.mark.parametrize(("planner", "options"), OTHER_PLANNERS)
def test_other_planners_solved_paths_are_valid(mbm, planner, options):
    problem = mbm("table_pick", 2)
    result = get_planner(planner).solve(problem, options, seed=0, time_limit=2.0)
    assert result.status in (Status.SOLVED, Status.FAILED)
    if result.status == Status.FAILED:
        # Never solved with an invalid path: a failure either ran out of time or names the
        # contact that made the final validation reject every path found.
        assert "time limit" in result.message or (
            "failed final FCL validation" in result.message and result.validation.details["collision"]["pairs"])
    else:
        check_result(problem, result)


@pytest.mark.parametrize("planner", ["arm.rrt_connect", "arm.ompl.rrt_connect"])
def test_same_seed_same_path_different_seed_different_path(mbm, planner):
    problem = mbm("box", 2)  # no straight start-goal edge: the search's samples decide the path
    spec = get_planner(planner)
    a, b, c = (spec.solve(problem, seed=s, time_limit=TIME_LIMIT) for s in (3, 3, 4))
    assert a.solved and b.solved and c.solved
    pa, pb, pc = (np.asarray(r.solution["path"]) for r in (a, b, c))
    assert pa.shape == pb.shape and np.array_equal(pa, pb)
    assert pa.shape != pc.shape or not np.allclose(pa, pc)


def test_cage_goals_are_feasible_with_the_requests_finger_opening(mbm):
    problem = mbm("cage", 1)
    goal = problem.goal.configurations[0]
    assert not problem.scene.contacts(goal)
    # With the fingers at the URDF's 0.04 m the same grasp puts them inside the cube.
    narrow = Scene(problem.scene.obstacles, load_robot("panda"))
    assert narrow.contacts(goal)
    result = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=TIME_LIMIT)
    check_result(problem, result)
    assert result.status == Status.SOLVED


def test_infeasible_goal_names_the_joint_without_searching(mbm):
    problem = mbm("table_under_pick", 3, as_written=True)
    bad = problem.robot.limits.violations(problem.goal.configurations[0])
    assert bad, "table_under_pick 3's goal is expected beyond a joint limit"
    result = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=TIME_LIMIT)
    assert result.status == Status.INFEASIBLE
    assert "search_time_s" not in result.stats
    assert problem.robot.joint_names[bad[0][0]] in result.message


def test_goal_beyond_a_bound_is_read_as_the_bound_and_solves(mbm):
    # table_under_pick 3 asks for panda_joint4 = -0.0428, above its URDF bound -0.0698; MoveIt's
    # JointConstraint plans to the bound instead, and so does our reading of the request.
    raw = mbm("table_under_pick", 3, as_written=True).goal.configurations[0]
    problem = mbm("table_under_pick", 3)
    goal = problem.goal.configurations[0]
    upper = problem.robot.limits.upper
    assert goal[3] == upper[3] and raw[3] > upper[3]
    assert np.array_equal(np.delete(goal, 3), np.delete(raw, 3))
    result = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=TIME_LIMIT)
    check_result(problem, result)
    assert result.status == Status.SOLVED
