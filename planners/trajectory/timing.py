"""One call to time a joint path for other planners (arm planning, Cartesian paths): method + verification."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...robots.limits import JointLimits
from .piecewise import PiecewisePolynomial, TrajectoryError
from .verify import TrajectoryReport, verify_trajectory

METHODS = ("toppra", "ruckig_blend", "stop_at_vias")


def time_path(
    path,
    limits: JointLimits,
    *,
    method: str = "ruckig_blend",
    scene: Any = None,
    robot: Any = None,
    **options,
) -> tuple[PiecewisePolynomial, np.ndarray, TrajectoryReport]:
    """Time the joint path ``path`` (M, dof) within ``limits`` and verify it.

    ``method``: ``"toppra"`` (spline through the points, v/a limits only; options
    ``gridpoints``), ``"ruckig_blend"`` (jerk-limited, passes every point without stopping;
    options ``tolerance``, ``max_calls``) or ``"stop_at_vias"`` (jerk-limited, at rest at
    every point). Returns (trajectory, times at which each point is passed (M,), report);
    ``report.valid`` tells whether it may be used. ``scene``/``robot`` add the collision check.
    """
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[0] < 2 or P.shape[1] != limits.dof:
        raise TrajectoryError(f"path must be (M>=2, {limits.dof}), got shape {np.shape(path)}")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-12])
    P = P[keep]
    if P.shape[0] < 2:
        raise TrajectoryError("the path does not move")
    if method == "toppra":
        from .toppra_param import toppra_parameterize

        res = toppra_parameterize(P, limits.velocity, limits.acceleration, **options)
        traj, times = res.trajectory, res.waypoint_times
    elif method in ("ruckig_blend", "stop_at_vias"):
        from .ruckig_chain import RateLimits, blend_through_vias, stop_at_vias

        rl = RateLimits.make(limits.dof, limits.velocity, limits.acceleration, limits.jerk)
        if method == "stop_at_vias":
            traj, times = stop_at_vias(rl, P)
        else:
            traj, times, _ = blend_through_vias(
                rl, P, position_limits=(limits.lower, limits.upper), **options
            )
    else:
        raise TrajectoryError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    tol = float(options.get("tolerance", 0.0)) + 1e-6
    report = verify_trajectory(
        traj, limits, vias=P, via_times=times, via_tolerance=tol, scene=scene, robot=robot
    )
    full = np.zeros(len(keep))
    full[keep] = times
    for k in range(1, len(keep)):
        if not keep[k]:
            full[k] = full[k - 1]
    return traj, full, report
