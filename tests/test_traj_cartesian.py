"""Cartesian lines and arcs: SLERP, IK tracking with the joint-jump check, timing."""

import numpy as np
import pytest
from motionkit.planners.trajectory.cartesian import (
    CartesianPathError,
    arc_poses,
    line_poses,
    slerp,
    time_cartesian_path,
    track_poses,
)
from motionkit.robots.catalog import load_robot
from motionkit.robots.limits import JointLimits
from motionkit.robots.spatial import matrix_to_rotvec, rotz

Q0 = np.array([0.3, -1.4, 1.6, -1.8, -1.57, 0.2])


def test_slerp_constant_rate_about_one_axis():
    R0 = rotz(0.2)
    R1 = rotz(1.4)
    Rs = slerp(R0, R1, np.linspace(0, 1, 7))
    angles = [matrix_to_rotvec(R @ R0.T)[2] for R in Rs]
    np.testing.assert_allclose(angles, np.linspace(0.0, 1.2, 7), atol=1e-12)


def test_line_and_arc_geometry():
    T0 = np.eye(4)
    T1 = np.eye(4)
    T1[:3, 3] = [0.3, 0.0, 0.1]
    T1[:3, :3] = rotz(0.5)
    P = line_poses(T0, T1, 11)
    np.testing.assert_allclose(P[5, :3, 3], [0.15, 0.0, 0.05], atol=1e-12)
    np.testing.assert_allclose(P[5, :3, :3], rotz(0.25), atol=1e-12)
    T0[:3, 3] = [1.0, 0.0, 0.2]
    A = arc_poses(T0, [0.5, 0.0, 0.2], [0, 0, 1], np.pi / 2, 9)
    r = np.linalg.norm(A[:, :3, 3] - [0.5, 0.0, 0.2], axis=1)
    np.testing.assert_allclose(r, 0.5, atol=1e-12)
    np.testing.assert_allclose(A[-1, :3, 3], [0.5, 0.5, 0.2], atol=1e-12)
    np.testing.assert_allclose(A[-1, :3, :3], rotz(np.pi / 2), atol=1e-12)


def test_ur5_line_is_followed_and_timed_within_limits():
    robot = load_robot("ur5")
    T0 = robot.fk(Q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.1, -0.08, 0.06]
    poses = line_poses(T0, T1, 30)
    Q = track_poses(robot, poses, Q0)
    P = robot.fk_batch(Q)
    np.testing.assert_allclose(P[:, :3, 3], poses[:, :3, 3], atol=1e-6)
    L = JointLimits.make(robot.limits.lower, robot.limits.upper, np.ones(6), np.full(6, 2.0))
    ct = time_cartesian_path(robot, poses, Q0, L)
    assert ct.max_position_deviation < 1e-4  # the joint spline between poses stays near the line
    from motionkit.planners.trajectory import verify_trajectory

    assert verify_trajectory(ct.trajectory, L).within_limits


def test_unreachable_pose_and_joint_jump_are_reported():
    robot = load_robot("planar2r", l1=1.0, l2=1.0)
    q0 = np.array([0.3, 0.6])
    T0 = robot.fk(q0)
    far = T0.copy()
    far[:3, 3] = [3.0, 0.0, 0.0]  # outside the 2 m reach
    with pytest.raises(CartesianPathError) as err:
        track_poses(robot, line_poses(T0, far, 20), q0)
    assert err.value.pose > 0
    # A coarse path: two poses far apart make the joints jump more than allowed.
    T1 = robot.fk(np.array([2.0, -1.0]))
    with pytest.raises(CartesianPathError, match="joint jump"):
        track_poses(robot, np.stack([T0, T1]), q0, max_joint_step=0.1)


def test_consistent_closed_form_path_equals_dls_tracking():
    # Two independent routes to the joint path: every analytic IK solution + least-motion DP,
    # and damped-least-squares tracking from the start configuration.
    from motionkit.planners.trajectory.cartesian import joint_path

    robot = load_robot("ur5")
    T0 = robot.fk(Q0)
    arc = arc_poses(T0, T0[:3, 3] + [0.08, 0.0, 0.0], [0, 0, 1], 0.8, 25)
    Qc, how_c = joint_path(robot, arc, Q0)
    Qd, how_d = joint_path(robot, arc, Q0, method="dls")
    assert (how_c, how_d) == ("consistent", "dls")
    np.testing.assert_allclose(Qc, Qd, atol=1e-6)
    panda = load_robot("panda")
    Tp = panda.fk(panda.home)
    Tq = Tp.copy()
    Tq[:3, 3] += [0.05, 0.0, -0.03]
    Qp, how = joint_path(panda, line_poses(Tp, Tq, 10), panda.home)
    assert how == "dls"  # no closed form for the redundant arm
    np.testing.assert_allclose(panda.fk_batch(Qp)[:, :3, 3], line_poses(Tp, Tq, 10)[:, :3, 3], atol=1e-6)
    with pytest.raises(CartesianPathError, match="start configuration"):
        track_poses(panda, line_poses(T0, T0, 2), panda.home)  # a pose far from the start
