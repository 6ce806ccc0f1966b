"""The time parameterization stage: a validated timed trajectory along a validated path.

First TOPP-RA (``trajectory.toppra_param``: a cubic spline through the waypoints, rest to rest,
under the robot's velocity and acceleration limits). The spline leaves the straight segments at
the corners, so the sampled trajectory is validated again (FCL, continuous, plus the rate
limits); when that fails, each straight segment is timed rest to rest by the closed-form
time-optimal trapezoid (``lspb_straight_line``), which stays on the validated path, and that is
validated in turn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .problem import ArmPlanProblem
from .settings import TimingSettings

METHODS = ("toppra spline", "trapezoid per segment")


@dataclass(frozen=True)
class TimedPath:
    """A validated trajectory sampled every period: ``times`` (N,) s, ``positions``, ``velocities``,
    ``accelerations`` (N, dof) in rad, rad/s, rad/s²; ``waypoint_times`` (M,) s at the path's
    waypoints; ``duration_s`` the trajectory's duration (s); ``method`` one of ``METHODS``;
    ``attempts`` methods tried (1 or 2)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    waypoint_times: np.ndarray
    duration_s: float
    method: str
    attempts: int

    def solution_entries(self) -> dict:
        """Its entries of an ``arm_plan`` solution (docs/FORMATS.md)."""
        return {"time_parameterized": True, "times": self.times, "positions": self.positions,
                "velocities": self.velocities, "accelerations": self.accelerations,
                "waypoint_times": self.waypoint_times}


@dataclass(frozen=True)
class Untimed:
    """Why the path got no trajectory (the path stays the solution)."""

    reason: str


def _timed(path: np.ndarray, lim, method: int):
    """(trajectory, waypoint times) along ``path`` by TOPP-RA (0) or a trapezoid per segment (1)."""
    from ..trajectory.lspb import lspb_straight_line
    from ..trajectory.piecewise import concatenate
    from ..trajectory.toppra_param import toppra_parameterize

    if method == 0:
        res = toppra_parameterize(path, lim.velocity, lim.acceleration)
        return res.trajectory, res.waypoint_times
    parts, waypoint_times, t_end = [], [0.0], 0.0
    for a, b in zip(path[:-1], path[1:], strict=True):
        piece = lspb_straight_line(a, b, lim.velocity, lim.acceleration)
        parts.append(piece.shifted(t_end - piece.t_start))
        t_end += piece.duration
        waypoint_times.append(t_end)
    return concatenate(parts), np.array(waypoint_times)


def time_parameterize(problem: ArmPlanProblem, path: np.ndarray, settings: TimingSettings,
                      eps_m: float) -> TimedPath | Untimed:
    """The first of ``METHODS`` whose trajectory along ``path`` (M, dof) passes ``validate_trajectory``
    (FCL at resolution ``eps_m`` m, continuous, and the rate limits), sampled every
    ``settings.period_s``; ``Untimed`` with the reason otherwise."""
    from ..trajectory.piecewise import TrajectoryError
    from ..validate import validate_trajectory

    lim = problem.robot.limits
    if not (np.all(np.isfinite(lim.velocity)) and np.all(np.isfinite(lim.acceleration))):
        return Untimed("skipped: the robot has no finite velocity and acceleration limits")
    check = None
    for method in range(len(METHODS)):
        try:
            traj, waypoint_times = _timed(path, lim, method)
        except TrajectoryError as exc:
            return Untimed(f"TOPP-RA failed: {exc}")
        t, q, qd, qdd = traj.sample(settings.period_s)
        check = validate_trajectory(problem.scene, t, q, qd, qdd, eps_m=eps_m, continuous=True, clearance=False)
        if check.valid:
            return TimedPath(t, q, qd, qdd, waypoint_times, float(traj.duration), METHODS[method], method + 1)
    return Untimed(f"the timed trajectory failed validation: {check.details.get('stage')}")
