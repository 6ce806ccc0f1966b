"""The goal stage: the goal of an arm planning problem as configurations.

A ``JointGoal`` already is a set of configurations. A ``PoseGoal`` becomes one through the IK
layer's numeric solver (``planners.ik.numeric.solve_ik_numeric``: Levenberg–Marquardt with joint
limits, restarts from the problem's start, then a fixed table of spread configurations, then
seeded random ones), keeping up to ``max_solutions`` distinct solutions whose residual meets the
goal's tolerances (position error norm in m, residual rotation angle in rad).
"""

from __future__ import annotations

import time

import numpy as np

from .problem import ArmPlanProblem, JointGoal, PoseGoal

# Share of the run's remaining time the IK of a pose goal may take: the search needs the rest.
IK_TIME_SHARE = 1.0 / 3.0
# Restarts of the pose goal's IK: a count, not the clock, ends the search for more solutions, so
# the goal set (and the planned path) is the same on a fast or a slow, loaded machine.
IK_RESTARTS = 64


def pose_goal_configurations(robot, goal: PoseGoal, start: np.ndarray, seed: int, time_limit: float) -> np.ndarray:
    """Distinct IK solutions (K, dof), K ≤ ``goal.max_solutions``, within the goal's tolerances.

    At most ``IK_RESTARTS`` restarts, so the answer does not depend on the machine's speed;
    ``time_limit`` (s of thread CPU time) only guards against a slow robot model. The solver
    stops earlier once ``max_solutions`` are found or its restarts stop finding new ones.
    """
    from ..ik.numeric import solve_ik_numeric

    found = solve_ik_numeric(robot, goal.pose, q0=start, seed=seed, time_limit=time_limit,
                             num_solutions=goal.max_solutions, max_restarts=IK_RESTARTS,
                             position_tol=goal.position_tolerance_m,
                             orientation_tol=goal.orientation_tolerance_rad, clock="cpu")
    return np.asarray(found.configurations, dtype=float).reshape(-1, robot.dof)


def goal_configurations(problem: ArmPlanProblem, seed: int, deadline: float) -> np.ndarray:
    """The goal as configurations (G, dof); empty (0, dof) when a pose goal has no IK solution.

    ``deadline`` is the run's ``time.perf_counter()`` deadline; a pose goal's IK may use
    ``IK_TIME_SHARE`` of the time left.
    """
    goal = problem.goal
    if isinstance(goal, JointGoal):
        return goal.configurations
    budget = max(0.0, deadline - time.perf_counter()) * IK_TIME_SHARE
    return pose_goal_configurations(problem.robot, goal, problem.start, seed, budget)
