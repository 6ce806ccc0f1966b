"""The time parameterization stage: a validated timed trajectory along a validated path.

First TOPP-RA (``trajectory.toppra_param``: a cubic spline through the waypoints, rest to rest,
under the robot's velocity and acceleration limits). The spline leaves the straight segments at
the corners, so the sampled trajectory is validated again (FCL, continuous, plus the rate
limits); when that fails, when TOPP-RA's trajectory is no faster than stopping at every
waypoint, or when a first coarse FCL pass over the spline's curve already finds a contact (then
TOPP-RA is not run), each straight segment is timed rest to rest by the closed-form time-optimal trapezoid
(``lspb_straight_line``). That stays on the validated path's segments, so the path's FCL check
covers its geometry and only its position and rate limits are checked again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..payloads import SampledTrajectory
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

    def sampled(self) -> SampledTrajectory:
        """Its samples as the payload an ``arm_plan`` solution carries (docs/FORMATS.md §2)."""
        return SampledTrajectory(self.times, self.positions, self.velocities, self.accelerations)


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


# How close (relative) TOPP-RA's duration and the trapezoids' closed-form one may be before the
# trapezoids are built to compare their exact durations: far above the ~1e-15 relative rounding
# between the closed form and the built trajectory's breaks (``test_arm_timing`` pins it).
_DURATION_MARGIN = 1e-6


def _trapezoid_duration(path: np.ndarray, lim) -> float | None:
    """The duration (s) of the trapezoid per segment along ``path`` (M, dof), in closed form as
    ``lspb_straight_line`` times each segment (its path-speed limits and trapezoid), summed;
    None where ``lspb_straight_line`` would raise (a zero-length segment, a limit not > 0)."""
    from ..trajectory.lspb import trapezoid_min_time

    v, a = np.asarray(lim.velocity, dtype=float), np.asarray(lim.acceleration, dtype=float)
    d = np.abs(np.diff(path, axis=0))
    if not (np.all(v > 0) and np.all(a > 0)) or not d.any(axis=1).all():
        return None
    with np.errstate(divide="ignore"):
        vs = np.min(np.where(d > 0, v / d, np.inf), axis=1) * (1.0 - 1e-9)
        acc = np.min(np.where(d > 0, a / d, np.inf), axis=1) * (1.0 - 1e-9)
    return float(np.sum(trapezoid_min_time(np.ones(len(d)), vs, acc)))


def time_parameterize(problem: ArmPlanProblem, path: np.ndarray, settings: TimingSettings,
                      eps_m: float) -> TimedPath | Untimed:
    """The TOPP-RA spline along ``path`` (M, dof) when it is faster than the trapezoids and passes
    ``validate_trajectory`` (FCL at resolution ``eps_m`` m, continuous, and the rate limits), else the
    trapezoid per segment (on the validated path: its limits checked), sampled every
    ``settings.period_s``; ``Untimed`` with the reason otherwise."""
    from ..trajectory.piecewise import TrajectoryError

    lim = problem.robot.limits
    if not (np.all(np.isfinite(lim.velocity)) and np.all(np.isfinite(lim.acceleration))):
        return Untimed("skipped: the robot has no finite velocity and acceleration limits")
    closed_form = _trapezoid_duration(path, lim)
    try:
        # A path the trapezoids cannot time (no closed form) is reported first, as before.
        trapezoid = _timed(path, lim, 1) if closed_form is None else None
    except TrajectoryError as exc:
        return Untimed(f"no rest-to-rest timing along the path: {exc}")
    if _spline_collides(problem, path, eps_m):
        return _trapezoids(problem, trapezoid or _timed(path, lim, 1), settings, eps_m)
    try:
        spline = _timed(path, lim, 0)
    except TrajectoryError as exc:
        return Untimed(f"TOPP-RA failed: {exc}")
    # The trapezoids are built (about 1 ms a segment) only when they are the answer or their
    # duration is too close to TOPP-RA's to compare in closed form.
    if trapezoid is None and not _far_apart(spline[0].duration, closed_form):
        trapezoid = _timed(path, lim, 1)
    slower = spline[0].duration >= trapezoid[0].duration if trapezoid else spline[0].duration > closed_form
    # Stopping at every waypoint no slower means TOPP-RA's answer is poor (seen: a 554 s trajectory
    # for a 4.8 rad path whose trapezoids take 2.6 s): then the trapezoids are the answer.
    timed = None if slower else _validated(problem, spline, 0, settings, eps_m)
    if isinstance(timed, TimedPath):
        return timed
    return _trapezoids(problem, trapezoid or _timed(path, lim, 1), settings, eps_m)


def _trapezoids(problem: ArmPlanProblem, timed: tuple, settings: TimingSettings, eps_m: float) -> TimedPath | Untimed:
    """The validated trapezoids ``timed`` = (trajectory, waypoint times), or why they failed."""
    checked = _validated(problem, timed, 1, settings, eps_m)
    return checked if isinstance(checked, TimedPath) else Untimed(f"the timed trajectory failed validation: {checked}")


# Points per path segment where the spline's curve is sampled for ``_spline_collides``.
_CURVE_POINTS = 16


def _spline_collides(problem: ArmPlanProblem, path: np.ndarray, eps_m: float) -> bool:
    """Whether FCL finds a contact on the curve TOPP-RA's trajectory would trace (``path_spline``
    through ``path``), checked on the validator's first discrete pass (every
    ``validate._DISCRETE_STRIDE``-th sample at ``eps_m``): then TOPP-RA is not run and the
    trapezoids are the answer, as they would be after its trajectory failed validation. Only a
    choice between the two timings: whichever is chosen is validated in full."""
    from ..trajectory.piecewise import TrajectoryError
    from ..trajectory.toppra_param import path_spline
    from ..validate import _DISCRETE_STRIDE, densify_path

    if problem.scene is None or len(path) < 3:  # two waypoints: the spline is the straight segment
        return False
    try:
        spline, s = path_spline(path)
    except TrajectoryError:
        return False  # TOPP-RA then fails on the same spline and says why
    steps = np.arange(_CURVE_POINTS) / _CURVE_POINTS
    grid = np.append((s[:-1, None] + np.diff(s)[:, None] * steps).ravel(), s[-1])
    samples = densify_path(problem.robot, spline(grid), eps_m)[0][::_DISCRETE_STRIDE]
    return bool(problem.scene.in_collision_batch(samples).any())


def _validated(problem: ArmPlanProblem, timed: tuple, method: int, settings: TimingSettings,
               eps_m: float) -> TimedPath | str:
    """The ``TimedPath`` of ``timed`` = (trajectory, waypoint times) by ``METHODS[method]`` when it
    passes ``validate_trajectory``, else the failing stage ("undecided" where FCL contradicted
    itself). The trapezoids (method 1) stay on the
    path's straight segments, which the path's own FCL check (discrete + continuous) validated:
    only their limits are left to check."""
    from ..scene import CollisionUndecidedError
    from ..validate import validate_trajectory

    traj, waypoint_times = timed
    t, q, qd, qdd = traj.sample(settings.period_s)
    try:
        check = validate_trajectory(problem.scene, t, q, qd, qdd, eps_m=eps_m, continuous=True, clearance=False,
                                    geometry=method == 0)
    except CollisionUndecidedError as exc:  # FCL contradicted itself: not valid (never "free")
        return f"undecided ({exc})"
    if not check.valid:
        return str(check.details.get("stage"))
    return TimedPath(t, q, qd, qdd, waypoint_times, float(traj.duration), METHODS[method], method + 1)


def _far_apart(duration: float, closed_form: float) -> bool:
    """Whether TOPP-RA's ``duration`` (s) and the trapezoids' closed-form one differ by more than
    ``_DURATION_MARGIN``: then the closed form orders them as the built trajectory would."""
    return abs(duration - closed_form) > _DURATION_MARGIN * closed_form
