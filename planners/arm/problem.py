"""The arm planning problem: a robot, a scene, a start configuration and a goal.

Goals come in two forms:

- ``JointGoal``: one or more goal configurations (G, dof); reaching any one of them solves the
  problem (a MoveIt MotionPlanRequest with several goal constraints is a goal set).
- ``PoseGoal``: an end-effector pose (4x4, base frame, m) with tolerances; the planner turns it
  into a set of joint goals through IK solutions (see ``goals.goal_configurations``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


class ArmProblemError(ValueError):
    """An arm planning problem is malformed (wrong shapes, non-finite values, no goal)."""


@dataclass(frozen=True)
class JointGoal:
    """Acceptable goal configurations, shape (G, dof), rad; any one of them ends the motion."""

    configurations: np.ndarray

    def __post_init__(self) -> None:
        Q = np.atleast_2d(np.asarray(self.configurations, dtype=float))
        if Q.ndim != 2 or Q.shape[0] == 0:
            raise ArmProblemError(f"joint goal: expected (G, dof) configurations, got shape {Q.shape}")
        if not np.all(np.isfinite(Q)):
            raise ArmProblemError("joint goal: configurations must be finite")
        object.__setattr__(self, "configurations", Q)


@dataclass(frozen=True)
class PoseGoal:
    """An end-effector pose goal (4x4 in the base frame).

    ``position_tolerance_m`` / ``orientation_tolerance_rad`` bound the IK residual accepted for a
    goal configuration (position error norm in m, rotation-vector norm in rad).
    ``max_solutions`` is how many distinct IK solutions become goal configurations.
    """

    pose: np.ndarray
    position_tolerance_m: float = 1e-3
    orientation_tolerance_rad: float = 1e-2
    max_solutions: int = 8

    def __post_init__(self) -> None:
        T = np.asarray(self.pose, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ArmProblemError(f"pose goal: expected a finite 4x4 transform, got shape {T.shape}")
        object.__setattr__(self, "pose", T)
        if self.max_solutions < 1:
            raise ArmProblemError("pose goal: max_solutions must be >= 1")


Goal = JointGoal | PoseGoal


@dataclass(frozen=True, eq=False)
class ArmPlanProblem:
    """Plan a collision-free joint-space motion for ``robot`` in ``scene``.

    ``robot``: an ``ArmModel``; ``scene``: a ``planners.scene.Scene`` (obstacles in the robot's
    base frame), or None for an empty world; ``start``: (dof,) rad; ``goal``: ``JointGoal`` or
    ``PoseGoal``. ``time_limit`` (s) is the limit the problem asks for; a run's actual limit is
    the ``time_limit`` argument the planner is called with. ``name`` and ``metadata`` are for
    reports only.
    """

    robot: Any
    scene: Any
    start: np.ndarray
    goal: Goal
    time_limit: float = 5.0
    name: str = ""
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        dof = self.robot.dof
        q0 = np.asarray(self.start, dtype=float).reshape(-1)
        if q0.shape != (dof,) or not np.all(np.isfinite(q0)):
            raise ArmProblemError(f"start: expected {dof} finite joint values, got shape {q0.shape}")
        object.__setattr__(self, "start", q0)
        if isinstance(self.goal, JointGoal):
            if self.goal.configurations.shape[1] != dof:
                raise ArmProblemError(
                    f"joint goal: expected {dof} joint values per goal, got {self.goal.configurations.shape[1]}"
                )
        elif not isinstance(self.goal, PoseGoal):
            raise ArmProblemError(f"goal: expected JointGoal or PoseGoal, got {type(self.goal).__name__}")
        if not self.time_limit > 0:
            raise ArmProblemError(f"time_limit must be positive, got {self.time_limit}")
        object.__setattr__(self, "scene", _scene_with_robot(self.scene, self.robot))

    @property
    def dof(self) -> int:
        return self.robot.dof


def _scene_with_robot(scene, robot):
    """The scene bound to ``robot`` (an empty one when ``scene`` is None)."""
    from ..scene import Scene

    if scene is None:
        return Scene((), robot=robot)
    if getattr(scene, "robot", None) is robot:
        return scene
    return scene.with_robot(robot)
