"""The planner-layer trajectory problem, shared by the `trajectory` and `time_parameterization` kinds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...robots.limits import JointLimits
from .piecewise import TrajectoryError


@dataclass
class TrajectoryProblem:
    """Move through ``waypoints`` (M, dof) rad in order, within ``limits``.

    ``times`` (M,) s: when each waypoint is to be passed (polynomial planners use them; the
    time-optimal planners ignore them); ``None`` lets planners choose. ``via_tolerance``:
    largest allowed joint-space distance (rad) from each waypoint. ``kind`` is
    ``"trajectory"`` or ``"time_parameterization"`` (a geometric path to be timed).
    ``scene``/``robot``: when given, sampled positions are also collision-checked.
    ``velocities`` (M, dof) rad/s: velocities at the waypoints, for planners that take them
    (``traj.cubic`` with ``via_velocities: given``). ``torque``: a ``torque.TorqueModel``
    (URDF arms): its limits join the verification and TOPP-RA's constraints.
    """

    waypoints: np.ndarray
    limits: JointLimits
    times: np.ndarray | None = None
    via_tolerance: float = 1e-6
    kind: str = "trajectory"
    name: str = ""
    scene: Any = None
    robot: Any = None
    velocities: np.ndarray | None = None
    torque: Any = None

    def __post_init__(self) -> None:
        W = np.asarray(self.waypoints, dtype=float)
        if W.ndim != 2 or W.shape[0] < 2:
            raise TrajectoryError(f"waypoints must be (M>=2, dof), got shape {W.shape}")
        if W.shape[1] != self.limits.dof:
            raise TrajectoryError(f"waypoints have {W.shape[1]} joints, limits have {self.limits.dof}")
        if not np.all(np.isfinite(W)):
            raise TrajectoryError("waypoints must be finite")
        self.waypoints = W
        if self.times is not None:
            T = np.asarray(self.times, dtype=float).reshape(-1)
            if T.shape[0] != W.shape[0] or not np.all(np.diff(T) > 0):
                raise TrajectoryError("times must be strictly increasing, one per waypoint")
            self.times = T
        if self.velocities is not None:
            V = np.asarray(self.velocities, dtype=float)
            if V.shape != W.shape or not np.all(np.isfinite(V)):
                raise TrajectoryError(f"velocities must be finite, shaped like the waypoints {W.shape}")
            self.velocities = V

    @property
    def dof(self) -> int:
        return int(self.waypoints.shape[1])
