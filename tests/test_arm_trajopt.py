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
    """Planar 2R (1 m links) whose straight joint-space motion stretches the arm into a small ball.

    Half way, the straight line has q2 = 0 (tip 2.0 m from the base, at 0.5 rad); the ball sits
    2.1 m out at that angle, so bending the elbow a little clears it.
    """
    robot = load_robot("planar2r")
    centre = 2.1 * np.array([np.cos(0.5), np.sin(0.5), 0.0])
    pose = np.eye(4)
    pose[:3, 3] = centre
    scene = Scene([Obstacle("ball", Sphere(0.1), pose)])
    start, goal = np.array([0.0, 0.6]), np.array([1.0, -0.6])
    return ArmPlanProblem(robot, scene, start, JointGoal(goal[None]), name="clipped")


def test_trajopt_from_a_colliding_straight_line_is_fcl_free_and_no_costlier_than_the_sampling_path(
        clipped_problem):
    problem = clipped_problem
    straight = np.vstack([problem.start, problem.goal.configurations[0]])
    assert not validate_path(problem.scene, straight).valid
    result = get_planner("arm.trajopt").solve(problem, {"warm_start": {"initial": "straight"},
                                                        "search": {"waypoints": 12}}, seed=0,
                                             time_limit=60.0)
    assert result.solved, result.message
    path = np.asarray(result.solution["path"])
    check = validate_path(problem.scene, path, continuous=True)
    assert check.valid, check.details
    assert np.array_equal(path[0], problem.start) and np.array_equal(path[-1], problem.goal.configurations[0])
    st = result.stats
    assert st["constraint_violation"] <= 1e-6 and st["iterations"] > 0
    # The sampling path with the clearance the optimization keeps (the planner's warm start).
    from motionkit.planners.arm.trajopt import TrajOptOptions

    sampling = get_planner("arm.rrt_connect").solve(problem, TrajOptOptions().warm_start_options(), seed=0,
                                                    time_limit=5.0)
    assert sampling.solved
    reference = smoothness_cost(resample_by_arc_length(sampling.solution["path"], len(path)), 0.05)
    assert st["cost"] == pytest.approx(smoothness_cost(path, 0.05))
    assert st["cost"] <= reference
    # The velocity limits hold at the optimized duration.
    dt = st["duration_s"] / (len(path) - 1)
    assert np.all(np.abs(np.diff(path, axis=0)) / dt <= problem.robot.limits.velocity + 1e-6)


def test_trajopt_warm_started_from_sampling_lowers_the_cost(clipped_problem):
    spec = get_planner("arm.trajopt")
    warm = spec.solve(clipped_problem, {"warm_start": {"initial": "sampling"}, "search": {"waypoints": 12}}, seed=1,
                      time_limit=60.0)
    assert warm.solved, warm.message
    assert warm.stats["cost"] <= warm.stats["initial_cost"] + 1e-9
    assert validate_path(clipped_problem.scene, warm.solution["path"]).valid



def test_the_solver_is_built_once_per_robot_and_problem_size():
    from motionkit.planners.arm.trajopt import TrajOptOptions, trajopt_solver

    robot = load_robot("planar2r")
    opts = TrajOptOptions().search
    a, built_a = trajopt_solver(robot, 10, 1, 1, 1, 2, opts)
    b, built_b = trajopt_solver(robot, 10, 1, 1, 1, 2, opts)
    c, built_c = trajopt_solver(robot, 11, 1, 1, 1, 2, opts)
    assert built_a and not built_b and built_c
    assert a is b and c is not a
