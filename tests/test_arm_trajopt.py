"""casadi trajectory optimization for arms.

Truths: numeric forward kinematics (``link_poses_batch``) for the casadi link frames; the exact
box distance (closed form) for the smooth signed distance; the FCL validator for the optimized
path; the cost function evaluated on the sampling planner's shortcut path for the comparison.
"""

import numpy as np
import pytest
from motionkit.planners.arm import ArmPlanProblem, JointGoal
from motionkit.planners.arm.link_expressions import link_pose_function
from motionkit.planners.arm.trajopt import resample_by_arc_length, smoothness_cost
from motionkit.planners.registry import get_planner
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import validate_path
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Sphere


@pytest.mark.parametrize("name", ["planar3r", "puma560", "panda"])
def test_casadi_link_frames_match_numeric_fk(name):
    robot = load_robot(name)
    f = link_pose_function(robot)
    Q = robot.limits.sample(np.random.default_rng(5), 4)
    ref = robot.link_poses_batch(Q)
    for n in range(len(Q)):
        got = np.array([np.array(F) for F in f(Q[n])])
        assert np.allclose(got, ref[n], atol=1e-10)


def test_smooth_box_distance_is_close_to_the_exact_one():
    import casadi as ca
    from motionkit.planners.arm.trajopt import _smooth_sdf_terms

    eps = 0.004
    sabs, box_like = _smooth_sdf_terms(ca, eps)
    half = np.array([0.3, 0.2, 0.1])
    p = ca.SX.sym("p", 3)
    f = ca.Function("sdf", [p], [box_like(ca.vertcat(*[sabs(p[i]) - half[i] for i in range(3)]))])
    rng = np.random.default_rng(0)
    for x in rng.uniform(-0.6, 0.6, (200, 3)):
        d = np.abs(x) - half
        exact = np.linalg.norm(np.maximum(d, 0)) + min(d.max(), 0.0)
        assert abs(float(f(x)) - exact) <= 3 * eps


def test_resample_keeps_endpoints_and_spacing():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    Q = resample_by_arc_length(path, 7)
    assert np.array_equal(Q[0], path[0]) and np.array_equal(Q[-1], path[-1])
    assert np.allclose(np.linalg.norm(np.diff(Q, axis=0), axis=1), 0.5)


@pytest.fixture(scope="module")
def clipped_problem():
    """Planar 2R whose straight joint-space motion sweeps link 2 through a small sphere."""
    robot = load_robot("planar2r")
    scene = Scene([Obstacle("ball", Sphere(0.1), np.array([[1, 0, 0, 1.3], [0, 1, 0, 0.66], [0, 0, 1, 0],
                                                            [0, 0, 0, 1.0]]))])
    start, goal = np.array([0.0, 0.6]), np.array([1.0, -0.6])
    return ArmPlanProblem(robot, scene, start, JointGoal(goal[None]), name="clipped")


def test_trajopt_from_a_colliding_straight_line_is_fcl_free_and_no_costlier_than_the_sampling_path(
        clipped_problem):
    problem = clipped_problem
    straight = np.vstack([problem.start, problem.goal.configurations[0]])
    assert not validate_path(problem.scene, straight).valid
    result = get_planner("arm.trajopt").solve(problem, {"initial": "straight", "waypoints": 16}, seed=0,
                                             time_limit=60.0)
    assert result.solved, result.message
    path = np.asarray(result.solution["path"])
    check = validate_path(problem.scene, path, continuous=True)
    assert check.valid, check.details
    assert np.array_equal(path[0], problem.start) and np.array_equal(path[-1], problem.goal.configurations[0])
    st = result.stats
    assert st["constraint_violation"] <= 1e-6 and st["iterations"] > 0
    sampling = get_planner("arm.rrt_connect").solve(problem, seed=0, time_limit=5.0)
    assert sampling.solved
    reference = smoothness_cost(resample_by_arc_length(sampling.solution["path"], 16), 0.05)
    assert st["cost"] == pytest.approx(smoothness_cost(path, 0.05))
    assert st["cost"] <= reference
    # The velocity limits hold at the optimized duration.
    dt = st["duration_s"] / (len(path) - 1)
    assert np.all(np.abs(np.diff(path, axis=0)) / dt <= problem.robot.limits.velocity + 1e-6)


def test_trajopt_warm_started_from_sampling_reuses_the_solver_and_lowers_the_cost(clipped_problem):
    spec = get_planner("arm.trajopt")
    opts = {"initial": "sampling", "waypoints": 16}
    first = spec.solve(clipped_problem, opts, seed=1, time_limit=60.0)
    second = spec.solve(clipped_problem, opts, seed=2, time_limit=60.0)
    assert first.solved and second.solved
    assert second.stats["solver_reused"] and second.stats["build_time_s"] == 0.0
    for r in (first, second):
        assert r.stats["cost"] <= r.stats["initial_cost"] + 1e-9
        assert validate_path(clipped_problem.scene, r.solution["path"]).valid
