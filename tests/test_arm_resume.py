"""RRT-Connect continuing the trees of an earlier search (the sphere-only search's, in the pipeline).

Truth: on the planar 2R arm around a disc, the closed-form segment–disc test of
``test_arm_search`` checked densely along every tree edge and every path; on the Panda, the
parent walk of every node recomputed by brute force, and the FCL validator (discrete +
continuous) on the pipeline's answer.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from motionkit.planners.arm import ArmPlanProblem, JointGoal, MotionChecker
from motionkit.planners.arm.checkers import motion_checker
from motionkit.planners.arm.rrt_connect import (
    RRTConnectSearch,
    RRTConnectSearchSettings,
    RRTConnectTrees,
    plan_rrt_connect,
)
from motionkit.planners.arm.search import SearchRequest
from motionkit.planners.arm.settings import CheckerSettings
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import validate_path
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box
from motionkit.robots.spatial import transform
from test_arm_search import GOAL, HIGH, LOW, START, dense_free, in_collision


@pytest.fixture
def checker():
    return MotionChecker(in_collision, LOW, HIGH, step=0.01)


def _tree_edges_free(tree) -> bool:
    """Every node of ``tree`` joined to its parent by a densely collision-free segment."""
    for i in range(tree.n):
        p = int(tree.parent[i])
        if p >= 0 and not dense_free(np.vstack([tree.nodes[p], tree.nodes[i]]), step=2e-3):
            return False
    return True


def test_a_search_without_a_path_hands_back_trees_a_second_one_continues(checker):
    search = RRTConnectSearch(RRTConnectSearchSettings(range=0.3, batch=1, continue_trees=True))
    first = search(SearchRequest(START, GOAL[None], checker, seed=3, deadline=time.perf_counter() + 5,
                                 max_iterations=3))
    assert first.path is None and isinstance(first.resume, RRTConnectTrees)
    trees = first.resume
    before = [t.nodes[: t.n].copy() for t in (trees.start, trees.goals)]
    assert before[0].shape[0] + before[1].shape[0] > 2
    later = search(SearchRequest(START, GOAL[None], checker, seed=4, deadline=time.perf_counter() + 5,
                                 resume=trees))
    assert later.path is not None and later.resume is None
    assert np.allclose(later.path[0], START) and np.allclose(later.path[-1], GOAL)
    assert dense_free(later.path, step=2e-3)
    # The earlier nodes are still there, in place: the second search grew the same trees.
    for old, t in zip(before, (trees.start, trees.goals), strict=True):
        assert t.n >= len(old)
        np.testing.assert_array_equal(t.nodes[: len(old)], old)
        assert _tree_edges_free(t)
    assert not later.stats.direct  # the direct edge was tried by the first search already


def test_continued_trees_give_the_same_path_for_the_same_seeds(checker):
    def run():
        search = RRTConnectSearch(RRTConnectSearchSettings(range=0.3, batch=4, continue_trees=True))
        first = search(SearchRequest(START, GOAL[None], checker, seed=11, deadline=time.perf_counter() + 5,
                                     max_iterations=2))
        return search(SearchRequest(START, GOAL[None], checker, seed=12, deadline=time.perf_counter() + 5,
                                    resume=first.resume)).path

    a, b = run(), run()
    assert a is not None and np.array_equal(a, b)


def test_trees_of_other_ends_are_refused(checker):
    trees = RRTConnectTrees.rooted(START, GOAL[None])
    with pytest.raises(ValueError, match="rooted"):
        plan_rrt_connect(START + 0.1, GOAL[None], checker, np.random.default_rng(0), time.perf_counter() + 1,
                         trees=trees)
    with pytest.raises(ValueError, match="rooted"):
        plan_rrt_connect(START, np.vstack([GOAL, GOAL + 0.1]), checker, np.random.default_rng(0),
                         time.perf_counter() + 1, trees=trees)


@pytest.fixture(scope="module")
def panda_wall():
    """The Panda in front of a wall with a slot: a start and two goals on the far side."""
    robot = load_robot("panda")
    scene = Scene([Obstacle("wall_low", Box((0.05, 1.2, 0.5)), transform(p=[0.45, 0.0, 0.25])),
                   Obstacle("wall_high", Box((0.05, 1.2, 0.4)), transform(p=[0.45, 0.0, 0.95]))], robot)
    rng = np.random.default_rng(2)
    checker = motion_checker(ArmPlanProblem(robot, scene, robot.home, JointGoal(robot.home[None])),
                             CheckerSettings(kind="spheres"))
    while True:
        q = robot.limits.sample(rng, 3)
        if checker.valid_batch(q).all() and not checker.edges_valid(q[:1].repeat(2, 0), q[1:]).any():
            return robot, scene, q[0], q[1:]


def test_compiled_trees_continue_in_the_batched_loop_with_their_roots(panda_wall):
    robot, scene, start, goals = panda_wall
    problem = ArmPlanProblem(robot, scene, start, JointGoal(goals))
    quick = motion_checker(problem, CheckerSettings(kind="spheres"))
    confirmed = motion_checker(problem, CheckerSettings(kind="spheres_fcl"))
    assert quick.sphere_search is not None and confirmed.sphere_search is None
    trees = RRTConnectTrees.rooted(start, goals)
    path, _ = plan_rrt_connect(start, goals, quick, np.random.default_rng(0), time.perf_counter() + 30,
                               try_direct=False, max_iterations=20, trees=trees)
    assert path is None and trees.goals.n > len(goals)
    path, st = plan_rrt_connect(start, goals, confirmed, np.random.default_rng(1), time.perf_counter() + 60,
                                try_direct=False, batch=16, trees=trees)
    assert path is not None
    # Root ids (the compiled loop keeps none) equal the parent walk of each node.
    t = trees.goals
    for i in range(t.n):
        r = i
        while t.parent[r] >= 0:
            r = int(t.parent[r])
        assert t.root_id[i] == r
    assert np.array_equal(path[0], start) and np.allclose(path[-1], goals[st.goal_index])
    assert validate_path(scene, path, continuous=True).valid


def test_the_pipeline_continues_the_sphere_only_trees_with_fcl_and_validates(panda_wall):
    from motionkit.planners.registry import get_planner

    robot, scene, start, goals = panda_wall
    problem = ArmPlanProblem(robot, scene, start, JointGoal(goals[:1]))
    # One iteration (16 samples) of classic extensions on the sphere model alone finds no way
    # through the slot.
    options = {"search": {"sphere_first_iterations": 1, "continue_trees": True, "extend_prefix": False},
               "timing": {"enabled": False}}
    runs = [get_planner("arm.rrt_connect").solve(problem, options, seed=3, time_limit=20.0) for _ in range(2)]
    for result in runs:
        assert result.solved, result.message
        assert result.stats["sphere_first"].startswith("not found; its trees continued with FCL")
        path = np.asarray(result.solution["path"])
        assert np.array_equal(path[0], start) and np.array_equal(path[-1], goals[0])
        assert validate_path(scene, path, continuous=True).valid
    np.testing.assert_array_equal(runs[0].solution["path"], runs[1].solution["path"])


def test_a_false_contact_stretch_is_confirmed_in_doubling_windows():
    # Truth: the plain checker on the exact test (every sample, in order). The screen (the disc
    # grown by 0.15) flags a long free stretch before the edge reaches the disc; confirming one
    # flagged sample per round would call the exact test once per sample of the stretch.
    from test_arm_search import _screen, _screen_edges_free, _screen_first_hit

    calls = []

    def exact_counted(Q):
        calls.append(len(Q))
        return in_collision(Q)

    exact = MotionChecker(in_collision, LOW, HIGH, step=0.0005, stride=1)
    screened = MotionChecker(_screen, LOW, HIGH, step=0.0005, confirm=exact_counted, first_hit=_screen_first_hit,
                             edges_free=_screen_edges_free)
    a, b = np.array([0.0, 0.2]), np.array([0.6, 0.2])  # the tip sweeps into the disc
    n = exact.sample_counts((b - a)[None])[0]
    Q = a + ((np.arange(n) + 1) / n)[:, None] * (b - a)
    free_flagged = int(np.sum(_screen(Q) & ~in_collision(Q) & (np.cumsum(in_collision(Q)) == 0)))
    assert free_flagged > 40 and in_collision(Q).any()
    assert screened.edges_valid_fraction(a[None], b[None])[0] == exact.edges_valid_fraction(a[None], b[None])[0]
    assert len(calls) <= int(np.ceil(np.log2(free_flagged))) + 3 < free_flagged


def test_trees_are_not_continued_unless_asked(checker, panda_wall):
    from motionkit.planners.registry import get_planner

    search = RRTConnectSearch(RRTConnectSearchSettings(range=0.3, batch=1, continue_trees=False))
    first = search(SearchRequest(START, GOAL[None], checker, seed=3, deadline=time.perf_counter() + 5,
                                 max_iterations=3))
    assert first.path is None and first.resume is None
    robot, scene, start, goals = panda_wall
    result = get_planner("arm.rrt_connect").solve(
        ArmPlanProblem(robot, scene, start, JointGoal(goals[:1])),
        {"search": {"sphere_first_iterations": 1, "continue_trees": False, "extend_prefix": False},
         "timing": {"enabled": False}}, seed=3, time_limit=20.0)
    assert result.solved and result.stats["sphere_first"] == "not found"
