"""Cartesian straight lines and circular arcs with SLERP orientation, converted to joint space.

Poses are 4x4 transforms in the robot's base frame (m, rad). The joint path is found by
damped-least-squares IK tracking: each pose starts from the previous pose's solution, so
the branch never changes silently; a joint step above ``max_joint_step`` between consecutive
poses (a branch flip or a singularity) or an unmet pose raises ``CartesianPathError`` naming
the pose. For arms with a closed-form IK, ``joint_path`` instead takes every solution of
every pose and the least-motion consistent branch through them (the IK package's
``consistent_path``), with the same checks. The joint path is then timed like any
geometric path (TOPP-RA by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...robots.limits import JointLimits
from ...robots.spatial import matrix_to_rotvec, pose_error, rotvec_to_matrix
from .piecewise import PiecewisePolynomial, TrajectoryError


class CartesianPathError(TrajectoryError):
    """The Cartesian path cannot be followed: ``pose`` is the first failing pose index."""

    def __init__(self, message: str, pose: int) -> None:
        super().__init__(message)
        self.pose = pose


def slerp(R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Rotations (n, 3, 3) at fractions ``s`` (n,) along the shortest rotation from R0 to R1."""
    w = matrix_to_rotvec(R1 @ R0.T)
    return np.array([rotvec_to_matrix(w * si) @ R0 for si in np.atleast_1d(s)])


def line_poses(T0, T1, n: int) -> np.ndarray:
    """``n`` poses (n, 4, 4): straight-line position from T0 to T1, SLERP orientation, equal steps."""
    T0 = np.asarray(T0, dtype=float)
    T1 = np.asarray(T1, dtype=float)
    if n < 2:
        raise TrajectoryError(f"a Cartesian line needs n >= 2 poses, got {n}")
    s = np.linspace(0.0, 1.0, n)
    out = np.tile(np.eye(4), (n, 1, 1))
    out[:, :3, 3] = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    out[:, :3, :3] = slerp(T0[:3, :3], T1[:3, :3], s)
    return out


def arc_poses(T0, center, axis, angle: float, n: int, R_end=None) -> np.ndarray:
    """``n`` poses (n, 4, 4) on the circle through T0's origin about ``axis`` (3,) through ``center`` (3,) m.

    The position turns by ``angle`` rad (right-hand rule about ``axis``). Orientation goes by
    SLERP from T0's to ``R_end`` (3, 3), by default T0's rotated with the position.
    """
    T0 = np.asarray(T0, dtype=float)
    c = np.asarray(center, dtype=float)
    a = np.asarray(axis, dtype=float)
    if n < 2 or np.linalg.norm(a) < 1e-12:
        raise TrajectoryError("an arc needs n >= 2 poses and a non-zero axis")
    a = a / np.linalg.norm(a)
    r0 = T0[:3, 3] - c
    if np.linalg.norm(r0 - a * (a @ r0)) < 1e-9:
        raise TrajectoryError("the arc's start lies on its axis: zero radius")
    R_end = rotvec_to_matrix(a * angle) @ T0[:3, :3] if R_end is None else np.asarray(R_end, dtype=float)
    s = np.linspace(0.0, 1.0, n)
    out = np.tile(np.eye(4), (n, 1, 1))
    for i, si in enumerate(s):
        out[i, :3, 3] = c + rotvec_to_matrix(a * angle * si) @ r0
    out[:, :3, :3] = slerp(T0[:3, :3], R_end, s)
    return out


def track_poses(
    robot,
    poses: np.ndarray,
    q_start,
    *,
    max_joint_step: float = 0.25,
    tol: float = 1e-7,
    max_iterations: int = 100,
    damping: float = 1e-3,
) -> np.ndarray:
    """Joint path (n, dof) following ``poses`` (n, 4, 4) from ``q_start`` (dof,), one IK per pose.

    Damped least squares on the geometric Jacobian, started at the previous solution; each
    pose must be met to ``tol`` (norm of [m; rad] pose error) within the joint limits, and no
    joint may move more than ``max_joint_step`` rad between consecutive poses.
    """
    q = robot.check_configuration(np.asarray(q_start, dtype=float)).copy()
    lim = robot.limits
    out = np.zeros((len(poses), robot.dof))
    for i, T in enumerate(poses):
        q_prev = q.copy()
        err = pose_error(robot.fk(q), T)
        for _ in range(max_iterations):
            if np.linalg.norm(err) <= tol:
                break
            J = robot.jacobian(q)
            lam = damping * (1.0 + np.linalg.norm(err))
            dq = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(6), err)
            step = np.max(np.abs(dq))
            if step > 0.2:
                dq *= 0.2 / step
            q = np.clip(q + dq, lim.lower, lim.upper)
            err = pose_error(robot.fk(q), T)
        if np.linalg.norm(err) > tol:
            raise CartesianPathError(
                f"pose {i}: IK residual {np.linalg.norm(err):.3g} > {tol:g} "
                f"(unreachable, a joint limit, or a singularity)",
                i,
            )
        jump = float(np.max(np.abs(q - q_prev)))
        if jump > max_joint_step:
            origin = f"pose {i - 1}" if i > 0 else "the start configuration"
            raise CartesianPathError(
                f"pose {i}: joint jump of {jump:.3g} rad > {max_joint_step:g} rad from "
                f"{origin} (branch change or singularity)",
                i,
            )
        out[i] = q
    return out


def joint_path(
    robot, poses: np.ndarray, q_start, *, max_joint_step: float = 0.25, method: str = "auto"
) -> tuple[np.ndarray, str]:
    """Joint path (n, dof) through ``poses`` starting at ``q_start``, and the method used.

    ``method``: ``"consistent"`` — every closed-form IK solution of every pose and the least
    total joint motion through them with no step above ``max_joint_step`` (the IK package's
    ``consistent_path``); ``"dls"`` — damped-least-squares tracking (``track_poses``);
    ``"auto"`` — consistent when the arm has a closed form, else DLS. Either way a branch
    change or an unreachable pose raises ``CartesianPathError`` naming the pose.
    """
    q0 = robot.check_configuration(np.asarray(q_start, dtype=float))
    if method not in ("auto", "consistent", "dls"):
        raise TrajectoryError(f"method must be 'auto', 'consistent' or 'dls', got {method!r}")
    if method != "dls":
        from ..ik import consistent_path, has_closed_form, solve_ik_analytic

        if has_closed_form(robot):
            sols = [solve_ik_analytic(robot, T).configurations for T in poses]
            for i, S in enumerate(sols):
                if len(S) == 0:
                    raise CartesianPathError(f"pose {i}: no IK solution within the joint limits", i)
            choice = consistent_path(robot, sols, max_joint_step=max_joint_step, current=q0)
            if not choice.consistent:
                b = choice.breaks[0]
                raise CartesianPathError(f"pose {b['pose']}: {b['reason']}", int(b["pose"]))
            Q = np.asarray(choice.path, dtype=float)
            jump = float(np.max(np.abs(Q[0] - q0)))
            if jump > max_joint_step:
                raise CartesianPathError(
                    f"pose 0: the consistent branch starts {jump:.3g} rad away from the start configuration",
                    0,
                )
            return Q, "consistent"
        if method == "consistent":
            raise CartesianPathError(f"{robot.name} has no closed-form IK for the consistent path", 0)
    return track_poses(robot, poses, q0, max_joint_step=max_joint_step), "dls"


@dataclass
class CartesianTrajectory:
    """Timed joint trajectory of a Cartesian path, its joint path, and the Cartesian deviation (m)."""

    trajectory: PiecewisePolynomial
    joint_path: np.ndarray
    waypoint_times: np.ndarray
    max_position_deviation: float


def position_deviation(robot, traj: PiecewisePolynomial, poses: np.ndarray, hz: float = 200.0) -> float:
    """Largest distance (m) of the sampled end-effector position from the polyline of the pose positions."""
    t = np.linspace(traj.t_start, traj.t_end, max(2, int(traj.duration * hz) + 1))
    P = robot.fk_batch(traj.evaluate(t))[:, :3, 3]
    A = poses[:-1, :3, 3]
    B = poses[1:, :3, 3]
    AB = B - A
    L2 = np.maximum(np.sum(AB * AB, axis=1), 1e-300)
    s = np.clip(np.einsum("nkd,kd->nk", P[:, None, :] - A[None], AB) / L2[None], 0.0, 1.0)
    closest = A[None] + s[..., None] * AB[None]
    return float(np.max(np.min(np.linalg.norm(P[:, None, :] - closest, axis=2), axis=1)))


def time_cartesian_path(
    robot,
    poses: np.ndarray,
    q_start,
    limits: JointLimits | None = None,
    *,
    gridpoints: int = 200,
    max_joint_step: float = 0.25,
) -> CartesianTrajectory:
    """Joint path for ``poses`` (``joint_path``), then TOPP-RA timing under ``limits`` (default: robot's)."""
    from .toppra_param import toppra_parameterize

    Q, _ = joint_path(robot, poses, q_start, max_joint_step=max_joint_step)
    L = robot.limits if limits is None else limits
    keep = np.concatenate([[True], np.linalg.norm(np.diff(Q, axis=0), axis=1) > 1e-12])
    res = toppra_parameterize(Q[keep], L.velocity, L.acceleration, gridpoints=gridpoints)
    dev = position_deviation(robot, res.trajectory, poses)
    return CartesianTrajectory(
        trajectory=res.trajectory, joint_path=Q, waypoint_times=res.waypoint_times, max_position_deviation=dev
    )
