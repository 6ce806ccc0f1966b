"""The compiled RRT-Connect and shortcutting on the sphere model against the numpy loops they replace.

Truth: the classic numpy RRT-Connect loop (``arm_reference.classic_rrt_connect``) and the numpy
passes of ``shortcut_path`` on the same sphere checker, with the same random numbers (a second,
independent implementation of each algorithm); every returned path is re-checked edge by edge with the sphere checker's
own batched ``edges_free`` (swept) and, finally, with the FCL validator.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from arm_reference import classic_rrt_connect
from motionkit.planners.arm import ArmPlanProblem, JointGoal, MotionChecker
from motionkit.planners.arm import rrt_connect as rrt_module
from motionkit.planners.arm.checkers import motion_checker
from motionkit.planners.arm.kernel_tables import Domain
from motionkit.planners.arm.rrt_connect import plan_rrt_connect
from motionkit.planners.arm.settings import CheckerSettings
from motionkit.planners.arm.shortcut import shortcut_path
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import motion_bound, validate_path
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box, Cylinder, Sphere
from motionkit.robots.spatial import transform


@pytest.fixture(scope="module")
def problems():
    robot = load_robot("panda")
    scene = Scene([
        Obstacle("shelf", Box((0.4, 0.9, 0.03)), transform(p=[0.55, 0.0, 0.45])),
        Obstacle("post", Cylinder(0.06, 0.9), transform(p=[0.35, 0.45, 0.45])),
        Obstacle("ball", Sphere(0.12), transform(p=[0.3, -0.45, 0.7])),
    ], robot)
    rng = np.random.default_rng(5)
    checker = motion_checker(ArmPlanProblem(robot, scene, robot.home, JointGoal(robot.home[None])), SPHERES)
    out = []
    while len(out) < 6:
        q0, q1 = robot.limits.sample(rng, 2)
        # Free ends whose straight edge is blocked, so the search has to work.
        if checker.valid_batch(np.vstack([q0, q1])).all() and not checker.edge_valid(q0, q1):
            out.append(ArmPlanProblem(robot, scene, q0, JointGoal(q1[None])))
    return out


SPHERES = CheckerSettings(kind="spheres", edge_resolution_m=0.05)


def _checkers(problem):
    compiled = motion_checker(problem, SPHERES)
    # The same tests without the compiled tables: the numpy loops run on them.
    numpy_loop = MotionChecker(compiled._collide, compiled.lower, compiled.upper, compiled.step,
                               weights=compiled.weights, edges_free=compiled._edges_free,
                               first_hit=compiled._first_hit)
    assert compiled.sphere_search is not None and numpy_loop.sphere_search is None
    return compiled, numpy_loop


def _sphere_valid(checker, path: np.ndarray) -> bool:
    """Every edge swept-free, or (a greedy connect's prefix) free at each of its samples."""
    spheres, swept = checker.sphere_search
    A, B = path[:-1], path[1:]
    counts = checker.sample_counts(B - A)
    ok = spheres.edges_free(A, B, counts=counts, swept=swept)
    return bool((ok | (spheres.edges_first_hit(A, B, counts) == counts)).all())


GROWTH_RULES = [dict(), dict(extend_prefix=True), dict(domain=Domain(0.8, 0.05, 0.3)),
                dict(extend_prefix=True, domain=Domain(1.5, 0.01, 0.5))]


@pytest.mark.parametrize("rules", GROWTH_RULES, ids=["classic", "prefix", "domain", "prefix+domain"])
def test_compiled_search_finds_the_numpy_loops_path(problems, rules):
    for k, problem in enumerate(problems):
        compiled, numpy_loop = _checkers(problem)
        args = dict(step_range=1.0, try_direct=False, max_iterations=3000, **rules)
        a, sa = plan_rrt_connect(problem.start, problem.goal.configurations, compiled, np.random.default_rng(k),
                                 time.perf_counter() + 30, **args)
        b, sb = classic_rrt_connect(problem.start, problem.goal.configurations, numpy_loop, np.random.default_rng(k),
                                    step_range=1.0, max_iterations=3000, **rules)
        assert sa.iterations == sb.iterations
        assert (a is None) == (b is None)
        if a is None:
            continue
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, atol=1e-9)
        assert np.array_equal(a[0], problem.start) and np.allclose(a[-1], problem.goal.configurations[0])
        assert _sphere_valid(compiled, a)
        assert (sa.nodes_start_tree, sa.nodes_goal_tree, sa.goal_index) == (sb.nodes_start_tree,
                                                                              sb.nodes_goal_tree, sb.goal_index)


def test_compiled_search_grows_its_trees_and_honours_the_budget(problems, monkeypatch):
    args = dict(step_range=1.0, try_direct=False)
    for k, problem in enumerate(problems):
        compiled, _ = _checkers(problem)
        free, _ = plan_rrt_connect(problem.start, problem.goal.configurations, compiled, np.random.default_rng(k),
                                   time.perf_counter() + 30, max_iterations=3000, **args)
        if free is not None:
            break
    # Trees that start with room for 2 nodes must grow many times over and find the same path.
    original = rrt_module._Tree.__init__
    monkeypatch.setattr(rrt_module._Tree, "__init__", lambda self, roots, capacity=0: original(self, roots, 2))
    grown, st = plan_rrt_connect(problem.start, problem.goal.configurations, compiled, np.random.default_rng(k),
                                 time.perf_counter() + 30, max_iterations=3000, **args)
    assert free is not None and st.nodes_start_tree + st.nodes_goal_tree > 8
    np.testing.assert_array_equal(free, grown)
    # A budget of 2 iterations (1 sample each with batch=1), found or not.
    _, st = plan_rrt_connect(problem.start, problem.goal.configurations, compiled, np.random.default_rng(1),
                             time.perf_counter() + 30, max_iterations=2, **args)
    assert st.iterations <= 2


def test_compiled_shortcut_returns_the_numpy_passes_path(problems):
    for k, problem in enumerate(problems):
        compiled, numpy_loop = _checkers(problem)
        raw, _ = plan_rrt_connect(problem.start, problem.goal.configurations, compiled, np.random.default_rng(k),
                                  time.perf_counter() + 30, step_range=0.5, try_direct=False, max_iterations=3000)
        if raw is None:
            continue
        a = shortcut_path(raw, compiled, np.random.default_rng(100 + k), rounds=12, candidates=8)
        b = shortcut_path(raw, numpy_loop, np.random.default_rng(100 + k), rounds=12, candidates=8)
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, atol=1e-9)
        assert np.array_equal(a[0], raw[0]) and np.array_equal(a[-1], raw[-1])
        assert len(a) <= len(raw)
        assert _sphere_valid(compiled, a)
        # The sphere model is conservative and swept: the shortcut path is free for FCL too.
        assert validate_path(problem.scene, a, continuous=True).valid


def test_compiled_edges_use_the_validators_motion_bound(problems):
    # One long edge: the kernel's step count is the motion bound over the resolution, as numpy's.
    problem = problems[0]
    compiled, _ = _checkers(problem)
    w = motion_bound(problem.robot).weights
    dq = problem.goal.configurations[0] - problem.start
    assert compiled.sample_counts(dq[None])[0] == max(1, int(np.ceil(np.abs(dq) @ w / 0.05)))


def test_a_start_the_spheres_flag_is_left_along_an_fcl_checked_edge():
    # A ball 1.2 mm from link 6 at home: FCL calls home free, the conservative sphere model does not.
    from motionkit.planners.registry import get_planner
    from motionkit.planners.spheres import SphereChecker

    robot = load_robot("panda")
    scene = Scene([Obstacle("ball", Sphere(0.03), transform(p=[0.357, -0.053, 0.742]))], robot)
    start = robot.home
    goal = robot.home + np.array([1.5, 0.3, 0.0, 0.4, 0.0, 0.0, 0.0])
    assert not scene.in_collision(start) and SphereChecker(scene).in_collision(start)
    result = get_planner("arm.rrt_connect").solve(ArmPlanProblem(robot, scene, start, JointGoal(goal[None])), seed=0,
                                                  time_limit=10.0)
    assert result.solved, result.message
    assert result.stats["sphere_first"] == "found" and result.stats["sphere_first_escapes"] == 1
    path = np.asarray(result.solution["path"])
    assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)
    assert validate_path(scene, path, continuous=True).valid

