"""Goal configurations of an arm planning problem.

A ``JointGoal`` already is a set of configurations. A ``PoseGoal`` becomes one through IK: a
damped-least-squares iteration on the robot's geometric Jacobian from seeded random restarts
inside the joint limits, keeping distinct solutions whose residual meets the goal's tolerances.
(This is a self-contained stand-in until the IK layer offers a goal-set API; it only needs
``fk`` and ``jacobian`` of the ``ArmModel``.)
"""

from __future__ import annotations

import time

import numpy as np

from .problem import ArmPlanProblem, JointGoal, PoseGoal


def _pose_error(T: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(6,) error [position (m); rotation vector (rad)] taking ``T`` to ``target``, base frame."""
    dp = target[:3, 3] - T[:3, 3]
    R = target[:3, :3] @ T[:3, :3].T
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        w = 0.5 * v
    elif np.pi - angle < 1e-6:
        # Near pi the antisymmetric part vanishes; take the axis from the symmetric part.
        axis = np.sqrt(np.clip((np.diag(R) + 1.0) / 2.0, 0.0, None))
        k = int(np.argmax(axis))
        axis = (R[:, k] + R[k, :]) / 2.0
        axis[k] = axis[k] if axis[k] > 0 else 1.0
        w = angle * axis / np.linalg.norm(axis)
    else:
        w = angle / (2.0 * np.sin(angle)) * v
    return np.concatenate([dp, w])


def solve_pose_ik(robot, goal: PoseGoal, rng: np.random.Generator, deadline: float,
                  seeds: np.ndarray | None = None, iterations: int = 200, damping: float = 1e-2,
                  max_restarts: int | None = None) -> np.ndarray:
    """Distinct IK solutions (K, dof), K <= ``goal.max_solutions``, within the goal's tolerances.

    Restarts from ``seeds`` (rows, tried first) then uniform samples in the limits, until
    ``deadline`` (``time.perf_counter()``), enough solutions, or ``max_restarts`` restarts
    (default 6 per wanted solution: an arm may have fewer distinct solutions than asked).
    Iterates stay in the limits; two solutions closer than 1e-3 rad (L2) count as one.
    """
    lim = robot.limits
    found: list[np.ndarray] = []
    queue = [np.asarray(s, dtype=float) for s in (seeds if seeds is not None else [])]
    restarts = 0
    cap = max_restarts if max_restarts is not None else 6 * goal.max_solutions
    while len(found) < goal.max_solutions and time.perf_counter() < deadline and restarts < cap:
        restarts += 1
        q = queue.pop(0) if queue else lim.sample(rng, 1)[0]
        for _ in range(iterations):
            e = _pose_error(robot.fk(q), goal.pose)
            if np.linalg.norm(e[:3]) <= goal.position_tolerance_m and np.linalg.norm(e[3:]) <= \
                    goal.orientation_tolerance_rad:
                if all(np.linalg.norm(q - f) > 1e-3 for f in found):
                    found.append(q.copy())
                break
            J = robot.jacobian(q)
            dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), e)
            q = np.clip(q + dq, lim.lower, lim.upper)
    return np.array(found).reshape(-1, robot.dof)


def goal_configurations(problem: ArmPlanProblem, seed: int, deadline: float) -> np.ndarray:
    """The goal as configurations (G, dof); empty (0, dof) when a pose goal has no IK solution."""
    goal = problem.goal
    if isinstance(goal, JointGoal):
        return goal.configurations
    rng = np.random.default_rng(seed)
    # Spend at most a third of the remaining time on IK: the search needs the rest.
    ik_deadline = time.perf_counter() + max(0.0, deadline - time.perf_counter()) / 3.0
    return solve_pose_ik(problem.robot, goal, rng, ik_deadline, seeds=np.array([problem.start]))
