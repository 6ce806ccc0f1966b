"""casadi expressions of every link frame of a serial arm, identified from its numeric FK.

``ArmModel`` offers casadi only for the end-effector pose, while trajectory optimization needs
every link frame (the collision spheres hang on them). For a serial chain, link i's frame is
``F_i(q) = F_{i-1}(q) · X_i(q_i)`` with ``X_i`` depending on joint i alone: a rigid screw
motion. Revolute: ``X_i(q) = X_i(0) · [Rot(ω, q), (I - Rot(ω, q)) p]`` (axis ω through point p,
in the frame ``X_i(0)``); prismatic: ``X_i(q) = X_i(0) · Trans(v q)``. ω, p, v are read off
``link_poses`` at q = 0 and q_i = 1, and the expressions are checked against ``link_poses_batch``
at random configurations before use (``LinkExpressionError`` on any mismatch).
"""

from __future__ import annotations

import numpy as np


class LinkExpressionError(RuntimeError):
    """The arm's link frames do not follow the serial-chain structure this module assumes."""


def _inv(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def _rotation_axis(R: np.ndarray) -> tuple[np.ndarray, float]:
    angle = float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    n = np.linalg.norm(v)
    return (v / n if n > 1e-12 else np.zeros(3)), angle


def identify_joint_screws(robot) -> list[dict]:
    """Per joint i: ``X0`` (4, 4) = F_{i-1}(0)^-1 F_i(0), and the screw (``omega``, ``point``) or ``v``."""
    dof = robot.dof
    q0 = np.clip(np.zeros(dof), -np.inf, np.inf)
    F0 = robot.link_poses_batch(q0[None])[0]
    if F0.shape[0] != dof + 1:
        raise LinkExpressionError(f"{robot.name}: expected {dof + 1} link frames, got {F0.shape[0]}")
    Q1 = np.eye(dof)
    F1 = robot.link_poses_batch(Q1)
    screws = []
    for i in range(dof):
        X0 = _inv(F0[i]) @ F0[i + 1]
        X1 = _inv(F1[i, i]) @ F1[i, i + 1]
        Y = _inv(X0) @ X1
        if robot.revolute[i]:
            omega, angle = _rotation_axis(Y[:3, :3])
            if abs(angle - 1.0) > 1e-6:
                raise LinkExpressionError(f"{robot.name}: joint {i} is not a unit-rate revolute joint")
            # (I - R) p = t has a one-dimensional family of solutions (p along the axis): take the
            # least-squares one.
            p = np.linalg.lstsq(np.eye(3) - Y[:3, :3], Y[:3, 3], rcond=None)[0]
            screws.append({"X0": X0, "omega": omega, "point": p, "revolute": True})
        else:
            screws.append({"X0": X0, "v": Y[:3, 3], "revolute": False})
    return screws


def link_pose_expressions(robot, q):
    """List of dof+1 casadi 4x4 expressions ``F_i(q)`` (i = 0 is the base frame) of symbolic ``q``."""
    import casadi as ca

    screws = identify_joint_screws(robot)
    base = robot.link_poses_batch(np.zeros((1, robot.dof)))[0, 0]
    frames = [ca.DM(base)]
    for i, s in enumerate(screws):
        if s["revolute"]:
            w = s["omega"]
            K = ca.DM(np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]))
            R = ca.DM.eye(3) + ca.sin(q[i]) * K + (1 - ca.cos(q[i])) * ca.mtimes(K, K)
            t = ca.mtimes(ca.DM.eye(3) - R, ca.DM(s["point"]))
        else:
            R = ca.DM.eye(3)
            t = ca.DM(s["v"]) * q[i]
        X = ca.vertcat(ca.horzcat(R, t), ca.DM([[0, 0, 0, 1]]))
        frames.append(ca.mtimes(ca.mtimes(frames[-1], ca.DM(s["X0"])), X))
    return frames


def link_pose_function(robot, samples: int = 5, seed: int = 0, tol: float = 1e-8):
    """casadi Function ``q (dof) -> [F_0 … F_dof]`` (each 4x4), verified against ``link_poses_batch``."""
    import casadi as ca

    q = ca.SX.sym("q", robot.dof)
    frames = link_pose_expressions(robot, q)
    f = ca.Function("link_poses", [q], frames)
    Q = robot.limits.sample(np.random.default_rng(seed), samples)
    ref = robot.link_poses_batch(Q)
    for n in range(samples):
        got = [np.array(F) for F in f(Q[n])]
        err = max(float(np.abs(g - ref[n, i]).max()) for i, g in enumerate(got))
        if err > tol:
            raise LinkExpressionError(f"{robot.name}: casadi link frames differ from link_poses by {err:.2e}")
    return f
