"""TOPP-RA time parameterization of a geometric path, verified and repaired.

The path is a cubic spline through the waypoints in a chord-length parameter s. TOPP-RA
(toppra, Interpolation discretization) gives the squared path speed at the gridpoints;
with constant path acceleration per grid interval (toppra's ConstAccel parametrizer) s(t)
is quadratic on each interval, so q(t) = spline(s(t)) is exactly a degree-6 polynomial
per interval. We build that piecewise polynomial ourselves, which lets the verifier bound
q̈ exactly between gridpoints, where TOPP-RA's limits do not hold. When q̇ or q̈ overshoots,
the trajectory is slowed uniformly in time just enough (exact, no re-solve), or TOPP-RA is
solved again with scaled limits; the safety scaling and achieved margin are reported.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .piecewise import PiecewisePolynomial, TrajectoryError, compose_polynomials


class ToppraFailure(TrajectoryError):
    """TOPP-RA returned no parameterization; the message carries its return code."""


@dataclass
class ToppraResult:
    """Trajectory (piecewise degree 6), the s value of every waypoint, and how it was obtained.

    ``scaling``: effective factor (<= 1) on the limits (time-scaling repair: 1/λ, the
    velocity factor; re-solve: the factor given to TOPP-RA); ``margin``: 1 - max(q̈/amax,
    q̇/vmax) achieved (>= 0 when within limits); ``attempts``: TOPP-RA solves.
    """

    trajectory: PiecewisePolynomial
    waypoint_s: np.ndarray
    waypoint_times: np.ndarray
    scaling: float
    margin: float
    attempts: int
    gridpoints: int


def path_spline(waypoints: np.ndarray):
    """Clamped cubic spline through ``waypoints`` (M, dof) in cumulative chord length s (rad)."""
    from scipy.interpolate import CubicSpline

    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[0] < 2:
        raise TrajectoryError(f"waypoints must be (M>=2, dof), got shape {W.shape}")
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    if np.any(seg <= 1e-12):
        raise TrajectoryError("consecutive waypoints must differ (a zero-length path segment)")
    s = np.concatenate([[0.0], np.cumsum(seg)])
    return CubicSpline(s, W, axis=0, bc_type="clamped"), s


def _to_piecewise(spline, grid: np.ndarray, sd: np.ndarray) -> tuple[PiecewisePolynomial, np.ndarray]:
    """q(t) for constant path acceleration per grid interval: (trajectory, time at each gridpoint)."""
    ds = np.diff(grid)
    x = sd * sd
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    dt = 2.0 * ds / (sd[:-1] + sd[1:])
    times = np.concatenate([[0.0], np.cumsum(dt)])
    knots = spline.x
    piece = np.clip(np.searchsorted(knots, 0.5 * (grid[:-1] + grid[1:]), side="right") - 1, 0, len(knots) - 2)
    c = np.transpose(spline.c[::-1], (1, 0, 2))[piece]        # (N, 4, dof) ascending in (s - knot)
    s_poly = np.stack([grid[:-1] - knots[piece], sd[:-1], 0.5 * u], axis=1)
    coeffs = compose_polynomials(c, s_poly)
    return PiecewisePolynomial(times, coeffs), times


def toppra_parameterize(waypoints, vmax, amax, *, gridpoints: int = 100, repair: str = "time_scaling",
                        max_attempts: int = 4, safety: float = 1e-4) -> ToppraResult:
    """Time-optimal rest-to-rest timing of the spline through ``waypoints`` (M, dof).

    ``vmax``, ``amax``: (dof,) symmetric limits (rad/s, rad/s²); ``gridpoints``: TOPP-RA
    stages (the spline knots are added). When the exact q̇/q̈ maxima exceed the limits
    (TOPP-RA only enforces them at gridpoints), ``repair`` is ``"time_scaling"`` (slow the
    whole trajectory by λ = max(r_v, sqrt(r_a))·(1 + safety): exact, no re-solve) or
    ``"resolve"`` (solve again with limits scaled by (1 - safety)/ratio, up to
    ``max_attempts`` times). Raises ``ToppraFailure`` when TOPP-RA finds no parameterization.
    """
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    W = np.asarray(waypoints, dtype=float)
    vmax = np.broadcast_to(np.asarray(vmax, dtype=float), (W.shape[1],))
    amax = np.broadcast_to(np.asarray(amax, dtype=float), (W.shape[1],))
    finite = np.all(np.isfinite(vmax)) and np.all(np.isfinite(amax))
    if np.any(~(vmax > 0)) or np.any(~(amax > 0)) or not finite:
        raise TrajectoryError("TOPP-RA needs finite positive velocity and acceleration limits")
    if gridpoints < 2:
        raise TrajectoryError("gridpoints must be >= 2")
    if repair not in ("time_scaling", "resolve"):
        raise TrajectoryError(f"repair must be 'time_scaling' or 'resolve', got {repair!r}")
    spline, s_way = path_spline(W)
    path = ta.SplineInterpolator(s_way, W, bc_type="clamped")
    grid = np.unique(np.concatenate([np.linspace(0.0, s_way[-1], gridpoints), s_way]))
    logging.getLogger("toppra").setLevel(logging.ERROR)
    scale = 1.0
    attempts = 0
    while True:
        attempts += 1
        vel = constraint.JointVelocityConstraint(np.stack([-vmax * scale, vmax * scale], axis=1))
        acc = constraint.JointAccelerationConstraint(
            np.stack([-amax * scale, amax * scale], axis=1),
            discretization_scheme=constraint.DiscretizationType.Interpolation)
        inst = algo.TOPPRA([vel, acc], path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        _, sd, _ = inst.compute_parameterization(0.0, 0.0)
        if sd is None or np.any(~np.isfinite(sd)):
            code = getattr(inst.problem_data, "return_code", None)
            raise ToppraFailure(f"TOPP-RA found no parameterization (return code {code})")
        sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
        used_grid = np.asarray(inst.gridpoints, dtype=float)
        traj, times = _to_piecewise(spline, used_grid, sd)
        rv = float(np.max(traj.max_abs(1)[0] / vmax))
        ra = float(np.max(traj.max_abs(2)[0] / amax))
        if max(rv, ra) <= 1.0:
            break
        if repair == "time_scaling":
            lam = max(rv, np.sqrt(ra)) * (1.0 + safety)
            traj = traj.time_scaled(lam)
            times = times * lam
            scale /= lam
            rv, ra = rv / lam, ra / lam**2
            break
        if attempts >= max_attempts:
            raise ToppraFailure(f"TOPP-RA output still exceeds the limits by {100 * (max(rv, ra) - 1):.2f}% "
                                f"after {max_attempts} solves")
        scale *= (1.0 - safety) / max(rv, ra)
    way_t = np.interp(s_way, used_grid, times)
    return ToppraResult(trajectory=traj, waypoint_s=s_way, waypoint_times=way_t, scaling=scale,
                        margin=1.0 - max(rv, ra), attempts=attempts, gridpoints=len(grid))
