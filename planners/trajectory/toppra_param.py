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

import functools
import importlib
import logging
import sys
import types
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
    torque_ratio: float | None = None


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


class _Deferred(types.ModuleType):
    """Stands in for a module while toppra is imported; the real module is imported on the first
    attribute read (by then the stand-in is out of ``sys.modules``)."""

    def __getattr__(self, attr: str):
        return getattr(importlib.import_module(self.__name__), attr)


def _toppra_algorithm():
    """``toppra.algorithm``, imported without importing matplotlib.

    toppra imports ``matplotlib.pyplot`` at import time for its plotting helpers only, which we
    never call; that import is most of toppra's (0.5-1 s of a CLI solve). While toppra is
    imported, ``matplotlib`` and ``matplotlib.pyplot`` are ``_Deferred`` stand-ins (removed from
    ``sys.modules`` right after), so toppra's ``plt`` still works: it imports the real pyplot on
    first use. When matplotlib is already imported, toppra gets the real one."""
    algo = sys.modules.get("toppra.algorithm")
    if algo is not None:
        return algo
    if "matplotlib" in sys.modules:
        return importlib.import_module("toppra.algorithm")
    mpl, plt = _Deferred("matplotlib"), _Deferred("matplotlib.pyplot")
    mpl.pyplot = plt  # ``import matplotlib.pyplot as plt`` reads the attribute off the package
    stand_ins = {"matplotlib": mpl, "matplotlib.pyplot": plt}
    sys.modules.update(stand_ins)
    try:
        return importlib.import_module("toppra.algorithm")
    finally:
        for name, module in stand_ins.items():
            if sys.modules.get(name) is module:
                del sys.modules[name]


def _spline_path(spline, s_way: np.ndarray):
    """A toppra geometric path on our own spline (toppra's SplineInterpolator would build a second one)."""
    _toppra_algorithm()
    from toppra.interpolator import AbstractGeometricPath

    knots = spline.x
    c = np.transpose(spline.c[::-1], (1, 0, 2))  # (K, 4, dof) ascending in (s - knot)

    class SplinePath(AbstractGeometricPath):
        def __call__(self, path_positions, order: int = 0):
            sv = np.atleast_1d(np.asarray(path_positions, dtype=float))
            i = np.clip(np.searchsorted(knots, sv, side="right") - 1, 0, len(knots) - 2)
            x = (sv - knots[i])[:, None]
            cc = c[i]
            if order == 0:
                out = ((cc[:, 3] * x + cc[:, 2]) * x + cc[:, 1]) * x + cc[:, 0]
            elif order == 1:
                out = (3 * cc[:, 3] * x + 2 * cc[:, 2]) * x + cc[:, 1]
            elif order == 2:
                out = 6 * cc[:, 3] * x + 2 * cc[:, 2]
            elif order == 3:
                out = np.broadcast_to(6 * cc[:, 3], (len(sv), c.shape[2])).copy()
            else:
                out = np.zeros((len(sv), c.shape[2]))
            return out[0] if np.ndim(path_positions) == 0 else out

        @property
        def dof(self) -> int:
            return int(c.shape[2])

        @property
        def path_interval(self):
            return np.array([s_way[0], s_way[-1]])

    return SplinePath()


@functools.lru_cache(maxsize=32)
def _constraints(vmax: tuple[float, ...], amax: tuple[float, ...]):
    """toppra's joint velocity/acceleration constraints, cached: building them formats arrays (slow)."""
    _toppra_algorithm()
    import toppra.constraint as constraint

    v = np.asarray(vmax)
    a = np.asarray(amax)
    vel = constraint.JointVelocityConstraint(np.stack([-v, v], axis=1))
    acc = constraint.JointAccelerationConstraint(
        np.stack([-a, a], axis=1), discretization_scheme=constraint.DiscretizationType.Interpolation
    )
    return vel, acc


def _to_piecewise(spline, grid: np.ndarray, sd: np.ndarray) -> tuple[PiecewisePolynomial, np.ndarray]:
    """q(t) for constant path acceleration per grid interval: (trajectory, time at each gridpoint)."""
    ds = np.diff(grid)
    x = sd * sd
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    dt = 2.0 * ds / (sd[:-1] + sd[1:])
    times = np.concatenate([[0.0], np.cumsum(dt)])
    knots = spline.x
    piece = np.clip(np.searchsorted(knots, 0.5 * (grid[:-1] + grid[1:]), side="right") - 1, 0, len(knots) - 2)
    c = np.transpose(spline.c[::-1], (1, 0, 2))[piece]  # (N, 4, dof) ascending in (s - knot)
    s_poly = np.stack([grid[:-1] - knots[piece], sd[:-1], 0.5 * u], axis=1)
    coeffs = compose_polynomials(c, s_poly)
    return PiecewisePolynomial(times, coeffs), times


def _time_at(sv: np.ndarray, grid: np.ndarray, sd: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Invert s(t) (quadratic on each grid interval) at path parameters ``sv``."""
    i = np.clip(np.searchsorted(grid, sv, side="right") - 1, 0, len(grid) - 2)
    ds = sv - grid[i]
    u = (sd[i + 1] ** 2 - sd[i] ** 2) / (2.0 * (grid[i + 1] - grid[i]))
    root = np.sqrt(np.maximum(sd[i] ** 2 + 2.0 * u * ds, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(sd[i] + root > 0, 2.0 * ds / (sd[i] + root), 0.0)
    return times[i] + tau


def _reduce(values: np.ndarray, svals: np.ndarray, valid: np.ndarray):
    """Per joint min/max over (candidates, intervals): values, svals, valid (C, N, dof)."""
    n = values.shape[2]
    v = values.reshape(-1, n)
    sv = svals.reshape(-1, n)
    ok = valid.reshape(-1, n)
    lo = np.where(ok, v, np.inf)
    hi = np.where(ok, v, -np.inf)
    il, ih = np.argmin(lo, axis=0), np.argmax(hi, axis=0)
    cols = np.arange(n)
    return lo[il, cols], hi[ih, cols], sv[il, cols], sv[ih, cols]


def _path_extrema(spline, grid: np.ndarray, sd: np.ndarray, times: np.ndarray) -> dict:
    """Exact extrema of q, q̇, q̈ over the timed path, computed in the path parameter s.

    On a grid interval x = ṡ² is linear in s and u = s̈ constant, so with the spline's
    cubic q(σ) (σ = s - knot): q̇ = q'(σ) √x and q̈ = q''(σ) x + q'(σ) u is a quadratic in σ.
    Extrema of q are the spline's (s(t) is monotonic); of q̇ at the roots of q̈ (quadratic);
    of q̈ at the vertex of its parabola. Returns {order: (lo, hi, t_lo, t_hi)} for 0, 1, 2.
    """
    knots = spline.x
    c = np.transpose(spline.c, (1, 0, 2))  # (K, 4, dof) descending in σ
    ds = np.diff(grid)
    x = sd * sd
    u = (x[1:] - x[:-1]) / (2.0 * ds)  # (N,)
    piece = np.clip(np.searchsorted(knots, 0.5 * (grid[:-1] + grid[1:]), side="right") - 1, 0, len(knots) - 2)
    c0, c1, c2, c3 = (c[piece, k, :] for k in range(4))  # (N, dof)
    s0 = (grid[:-1] - knots[piece])[:, None]
    s1 = (grid[1:] - knots[piece])[:, None]
    uu = u[:, None]
    alpha = x[:-1, None] - 2.0 * uu * s0
    beta = 2.0 * uu
    # q̈(σ) = A2 σ² + A1 σ + A0
    A2 = 6 * c0 * beta + 3 * uu * c0
    A1 = 6 * c0 * alpha + 2 * c1 * beta + 2 * uu * c1
    A0 = 2 * c1 * alpha + uu * c2
    disc = A1 * A1 - 4 * A2 * A0
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        qv = -0.5 * (A1 + np.where(A1 >= 0, 1.0, -1.0) * sq)
        r1 = np.where(A2 != 0, qv / A2, -A0 / A1)
        r2 = np.where(qv != 0, A0 / qv, np.nan)
        vertex = np.where(A2 != 0, -A1 / (2 * A2), np.nan)
    ends = [np.broadcast_to(s0, A2.shape), np.broadcast_to(s1, A2.shape)]

    def inside(z):
        return np.isfinite(z) & (z >= s0) & (z <= s1)

    def qd(z):
        dq = (3 * c0 * z + 2 * c1) * z + c2
        return dq * np.sqrt(np.maximum(alpha + beta * z, 0.0))

    def qdd(z):
        return (A2 * z + A1) * z + A0

    out = {}
    for order, fn, extra in ((1, qd, [r1, r2]), (2, qdd, [vertex])):
        zs = np.stack(ends + extra)
        valid = inside(zs)
        zz = np.where(valid, zs, s0[None])
        lo, hi, slo, shi = _reduce(fn(zz), zz + knots[piece][None, :, None], valid)
        out[order] = (lo, hi, _time_at(slo, grid, sd, times), _time_at(shi, grid, sd, times))
    # Position: the spline's own extrema on its pieces.
    hk = np.diff(knots)[:, None]
    C0, C1, C2, C3 = (c[:, k, :] for k in range(4))
    a, b, cc = 3 * C0, 2 * C1, C2
    disc = b * b - 4 * a * cc
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        qv = -0.5 * (b + np.where(b >= 0, 1.0, -1.0) * sq)
        p1 = np.where(a != 0, qv / a, -cc / b)
        p2 = np.where(qv != 0, cc / qv, np.nan)
    zs = np.stack([np.zeros_like(C0), np.broadcast_to(hk, C0.shape), p1, p2])
    valid = np.isfinite(zs) & (zs >= 0) & (zs <= hk[None])
    zz = np.where(valid, zs, 0.0)
    val = ((C0 * zz + C1) * zz + C2) * zz + C3
    lo, hi, slo, shi = _reduce(val, zz + knots[:-1][None, :, None], valid)
    out[0] = (lo, hi, _time_at(slo, grid, sd, times), _time_at(shi, grid, sd, times))
    return out


def toppra_parameterize(
    waypoints,
    vmax,
    amax,
    *,
    gridpoints: int = 100,
    repair: str = "time_scaling",
    max_attempts: int = 4,
    safety: float = 1e-4,
    torque=None,
) -> ToppraResult:
    """Time-optimal rest-to-rest timing of the spline through ``waypoints`` (M, dof).

    ``vmax``, ``amax``: (dof,) symmetric limits (rad/s, rad/s²); ``gridpoints``: TOPP-RA
    stages (the spline knots are added). When the exact q̇/q̈ maxima exceed the limits
    (TOPP-RA only enforces them at gridpoints), ``repair`` is ``"time_scaling"`` (slow the
    whole trajectory by λ = max(r_v, sqrt(r_a))·(1 + safety): exact, no re-solve) or
    ``"resolve"`` (solve again with limits scaled by (1 - safety)/ratio, up to
    ``max_attempts`` times). Raises ``ToppraFailure`` when TOPP-RA finds no parameterization.

    ``torque``: a ``torque.TorqueModel`` adds its torque limits as a TOPP-RA constraint
    (inverse dynamics by pinocchio); torques are then checked on 1 kHz samples and, if they
    overshoot between gridpoints, repaired by the uniform time stretch that bounds them
    (``torque.time_scale_for_torque``).
    """
    algo = _toppra_algorithm()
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
    path = _spline_path(spline, s_way)
    grid = np.unique(np.concatenate([np.linspace(0.0, s_way[-1], gridpoints), s_way]))
    toppra_log = logging.getLogger("toppra")
    if toppra_log.level != logging.ERROR:  # setLevel clears every logger's cache: ~1 ms a call
        toppra_log.setLevel(logging.ERROR)
    scale = 1.0
    attempts = 0
    while True:
        attempts += 1
        vel, acc = _constraints(tuple((vmax * scale).tolist()), tuple((amax * scale).tolist()))
        constraints = [vel, acc]
        if torque is not None:
            import toppra.constraint as constraint

            tl = torque.limits * scale
            constraints.append(
                constraint.JointTorqueConstraint(
                    torque.inverse_dynamics,
                    np.stack([-tl, tl], axis=1),
                    np.zeros(len(tl)),
                    discretization_scheme=constraint.DiscretizationType.Interpolation,
                )
            )
        inst = algo.TOPPRA(constraints, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        _, sd, _ = inst.compute_parameterization(0.0, 0.0)
        if sd is None or np.any(~np.isfinite(sd)):
            code = getattr(inst.problem_data, "return_code", None)
            raise ToppraFailure(f"TOPP-RA found no parameterization (return code {code})")
        sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
        used_grid = np.asarray(inst.gridpoints, dtype=float)
        traj, times = _to_piecewise(spline, used_grid, sd)
        # Exact and cheap in the path parameter (in time they need degree-5 and -4 roots).
        traj._extrema.update(_path_extrema(spline, used_grid, sd, times))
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
            raise ToppraFailure(
                f"TOPP-RA output still exceeds the limits by {100 * (max(rv, ra) - 1):.2f}% "
                f"after {max_attempts} solves"
            )
        scale *= (1.0 - safety) / max(rv, ra)
    if torque is not None:
        from .torque import time_scale_for_torque

        lam_tau = time_scale_for_torque(torque, traj)
        if lam_tau > 1.0:
            lam_tau *= 1.0 + safety
            traj = traj.time_scaled(lam_tau)
            times = times * lam_tau
            rv, ra = rv / lam_tau, ra / lam_tau**2
            scale /= lam_tau
    torque_ratio = None
    if torque is not None:
        from .torque import torque_profile

        _, tau, _ = torque_profile(torque, traj)
        torque_ratio = float(np.max(np.abs(tau) / torque.limits[None, :]))
    way_t = np.interp(s_way, used_grid, times)
    return ToppraResult(
        trajectory=traj,
        waypoint_s=s_way,
        waypoint_times=way_t,
        scaling=scale,
        margin=1.0 - max(rv, ra),
        attempts=attempts,
        gridpoints=len(grid),
        torque_ratio=torque_ratio,
    )
