"""The one verifier every trajectory goes through before it may be called solved.

It bounds position, velocity, acceleration and jerk twice: on a fixed-rate sampling
(1 kHz by default) and exactly, from the analytic extrema of the polynomial pieces. A jump
of a derivative at an interior break makes the next derivative unbounded (a Dirac), which
is a violation whenever that next derivative has a finite limit. It also measures how far
the trajectory passes from each via point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...robots.limits import JointLimits
from ..result import Validation
from .piecewise import PiecewisePolynomial, TrajectoryError

DERIVATIVES = ("velocity", "acceleration", "jerk")


@dataclass
class TrajectoryReport:
    """What the verifier found. Arrays are per joint, shape (dof,), unless stated.

    ``max_abs[name]``: exact max |q̇|, |q̈|, |q⃛| (rad/s, rad/s², rad/s³; ``inf`` when the
    derivative is unbounded because the previous one jumps). ``ratio[name]``: max_abs/limit
    (0 where the limit is infinite). ``sampled_max_abs[name]``: the same maxima on the
    fixed-rate samples only (NaN for jerk when no joint has a jerk limit: not sampled).
    ``position_min/max``: exact extrema of q; ``position_margin``: min over time of the
    distance to the nearer position limit (negative = outside).
    ``via_deviation`` (M,): Euclidean joint-space distance (rad) from each via to the
    trajectory (at its via time when known, else the closest sampled-and-refined point).
    ``violations``: one line per broken limit; empty means the trajectory is within limits.
    """

    duration: float
    max_abs: dict[str, np.ndarray]
    ratio: dict[str, np.ndarray]
    sampled_max_abs: dict[str, np.ndarray]
    position_min: np.ndarray
    position_max: np.ndarray
    position_margin: np.ndarray
    via_deviation: np.ndarray
    violations: list[str] = field(default_factory=list)
    sample_hz: float = 1000.0
    collision: Validation | None = None
    torque_ratio: np.ndarray | None = None

    @property
    def within_limits(self) -> bool:
        return not self.violations

    @property
    def valid(self) -> bool:
        return self.within_limits and (self.collision is None or self.collision.valid)

    def worst_ratio(self, name: str) -> float:
        """Largest max|derivative|/limit over the joints for ``name`` in velocity/acceleration/jerk."""
        r = self.ratio[name]
        return float(np.max(r)) if r.size else 0.0

    @property
    def max_via_deviation(self) -> float:
        return float(np.max(self.via_deviation)) if self.via_deviation.size else 0.0

    def summary(self) -> dict[str, Any]:
        """Plain numbers for Result.stats."""
        out: dict[str, Any] = {"duration_s": self.duration}
        for name in DERIVATIVES:
            out[f"max_{name}_ratio"] = self.worst_ratio(name)
        out["min_position_margin"] = float(np.min(self.position_margin))
        out["max_via_deviation"] = self.max_via_deviation
        if self.torque_ratio is not None:
            out["max_torque_ratio"] = float(np.max(self.torque_ratio))
        out["violations"] = len(self.violations)
        return out

    def to_validation(self) -> Validation:
        """The Result's Validation: limits from this report, collision from engineer B's validator if run."""
        details: dict[str, Any] = self.summary()
        details["violation_list"] = list(self.violations)
        details["max_abs"] = {k: v.tolist() for k, v in self.max_abs.items()}
        checked = f"trajectory:analytic-extrema+{self.sample_hz:g}Hz"
        collision_free = None
        clearance = None
        if self.collision is not None:
            collision_free = self.collision.collision_free
            clearance = self.collision.min_clearance_m
            checked += "+" + self.collision.checked_at
            details["collision"] = self.collision.details
        # Where: by time (the validator's segments join internal samples, not the user's vias).
        where = {} if self.collision is None else {
            k: getattr(self.collision, k) for k in ("min_clearance_time_s", "min_clearance_pair",
                                                   "min_clearance_bound_m")}
        return Validation(
            valid=self.valid,
            collision_free=collision_free,
            min_clearance_m=clearance,
            within_limits=self.within_limits,
            checked_at=checked,
            details=details,
            **where,
        )


def _closest_time(traj: PiecewisePolynomial, via: np.ndarray, t: np.ndarray, q: np.ndarray) -> float:
    """Distance from ``via`` to the trajectory: best sample, then a golden-section refinement around it."""
    d = np.linalg.norm(q - via, axis=1)
    i = int(np.argmin(d))
    lo = t[max(i - 1, 0)]
    hi = t[min(i + 1, len(t) - 1)]
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    for _ in range(40):
        c1 = b - g * (b - a)
        c2 = a + g * (b - a)
        f1 = np.linalg.norm(traj.evaluate(c1) - via)
        f2 = np.linalg.norm(traj.evaluate(c2) - via)
        if f1 < f2:
            b = c2
        else:
            a = c1
    return float(min(d[i], np.linalg.norm(traj.evaluate(0.5 * (a + b)) - via)))


def verify_trajectory(
    traj: PiecewisePolynomial,
    limits: JointLimits,
    *,
    vias: np.ndarray | None = None,
    via_times: np.ndarray | None = None,
    via_tolerance: float = 1e-6,
    sample_hz: float = 1000.0,
    rel_tol: float = 1e-6,
    scene: Any = None,
    robot: Any = None,
    eps_m: float = 0.005,
    torque: Any = None,
) -> TrajectoryReport:
    """Check ``traj`` against ``limits`` and the via points.

    ``vias`` (M, dof) rad; ``via_times`` (M,) s when the planner knows when each via is
    passed. ``via_tolerance`` (rad, Euclidean in joint space) is the largest allowed via
    deviation. A derivative may exceed its limit by the relative ``rel_tol`` (rounding of
    solvers that sit exactly on a limit). With a ``scene`` (planners.scene.Scene) the
    sampled positions also go through ``planners.validate.validate_path``; with only a
    ``robot``, through ``validate_path`` on the robot alone (self-collision); both on samples
    at >= 100 Hz, dense enough that the chords stay within 1e-4 rad of the curve. With a
    ``torque`` (``torque.TorqueModel``) the inverse-dynamics torques are checked against its
    limits on the ``sample_hz`` samples (torques are not polynomials: no exact bound).
    """
    if traj.dof != limits.dof:
        raise TrajectoryError(f"trajectory has {traj.dof} joints but the limits have {limits.dof}")
    if not sample_hz > 0:
        raise TrajectoryError(f"sample_hz must be > 0, got {sample_hz}")
    violations: list[str] = []
    period = 1.0 / sample_hz
    t = np.concatenate([traj.t_start + period * np.arange(int(traj.duration * sample_hz) + 1), [traj.t_end]])
    # Jerk samples only matter against a finite jerk limit (the exact extrema are computed anyway).
    orders = (0, 1, 2, 3) if np.any(np.isfinite(limits.jerk)) else (0, 1, 2)
    sampled_d = traj.evaluate_many(t, orders)
    q = sampled_d[0]

    qmin, qmax, tqmin, tqmax = traj.extrema(0)
    qmin = np.minimum(qmin, q.min(axis=0))
    qmax = np.maximum(qmax, q.max(axis=0))
    margin = np.minimum(qmin - limits.lower, limits.upper - qmax)
    pos_tol = limits.tol
    for i in np.nonzero(margin < -pos_tol)[0]:
        side = "lower" if qmin[i] - limits.lower[i] < limits.upper[i] - qmax[i] else "upper"
        val, when = (qmin[i], tqmin[i]) if side == "lower" else (qmax[i], tqmax[i])
        bound = limits.lower[i] if side == "lower" else limits.upper[i]
        violations.append(f"joint {i}: position {val:.6g} beyond {side} limit {bound:.6g} at t={when:.4f} s")
    jump0 = traj.jumps(0)
    if jump0.size and np.max(jump0) > 1e-9 * (1.0 + np.max(np.abs(q))):
        k, i = np.unravel_index(np.argmax(jump0), jump0.shape)
        violations.append(f"joint {i}: position jumps by {jump0[k, i]:.3g} at t={traj.breaks[k + 1]:.4f} s")

    max_abs: dict[str, np.ndarray] = {}
    sampled: dict[str, np.ndarray] = {}
    ratio: dict[str, np.ndarray] = {}
    bounds = {"velocity": limits.velocity, "acceleration": limits.acceleration, "jerk": limits.jerk}
    unbounded_next = np.zeros(traj.dof, dtype=bool)
    jump_at = np.zeros(traj.dof)
    for order, name in enumerate(DERIVATIVES, start=1):
        exact, when = traj.max_abs(order)
        s = np.max(np.abs(sampled_d[order]), axis=0) if order < len(sampled_d) else np.full(traj.dof, np.nan)
        sampled[name] = s
        m = np.fmax(exact, s)
        m = np.where(unbounded_next, np.inf, m)
        max_abs[name] = m
        lim = bounds[name]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(lim), m / lim, 0.0)
        r = np.where(np.isfinite(lim) & (lim == 0) & (m == 0), 0.0, r)
        ratio[name] = r
        for i in np.nonzero(r > 1.0 + rel_tol)[0]:
            if unbounded_next[i]:
                violations.append(
                    f"joint {i}: {name} unbounded (the lower derivative jumps at t={jump_at[i]:.4f} s) "
                    f"but its limit is {lim[i]:.6g}"
                )
            else:
                violations.append(
                    f"joint {i}: {name} {m[i]:.6g} exceeds limit {lim[i]:.6g} "
                    f"(ratio {r[i]:.4f}) at t={when[i]:.4f} s"
                )
        jumps = traj.jumps(order)
        if jumps.size:
            tol = 1e-6 * (1.0 + np.where(np.isfinite(m), m, 0.0))
            bad = jumps > tol[None, :]
            unbounded_next = bad.any(axis=0)
            first = np.argmax(bad, axis=0)
            jump_at = traj.breaks[1:-1][first]
        else:
            unbounded_next = np.zeros(traj.dof, dtype=bool)

    via_dev = np.zeros(0)
    if vias is not None:
        vias = np.atleast_2d(np.asarray(vias, dtype=float))
        if vias.shape[1] != traj.dof:
            raise TrajectoryError(f"vias must be (M, {traj.dof}), got {vias.shape}")
        if via_times is not None:
            via_times = np.asarray(via_times, dtype=float).reshape(-1)
            if via_times.shape[0] != vias.shape[0]:
                raise TrajectoryError("via_times and vias differ in length")
            via_dev = np.linalg.norm(traj.evaluate(via_times) - vias, axis=1)
        else:
            via_dev = np.array([_closest_time(traj, v, t, q) for v in vias])
        for k in np.nonzero(via_dev > via_tolerance)[0]:
            violations.append(f"via {k}: missed by {via_dev[k]:.3g} rad (tolerance {via_tolerance:.3g})")

    torque_ratio = None
    if torque is not None:
        tau = torque.torques(*sampled_d[:3])
        torque_ratio = np.max(np.abs(tau), axis=0) / torque.limits
        for i in np.nonzero(torque_ratio > 1.0 + rel_tol)[0]:
            k = int(np.argmax(np.abs(tau[:, i])))
            violations.append(
                f"joint {i}: torque {tau[k, i]:.6g} exceeds limit {torque.limits[i]:.6g} at t={t[k]:.4f} s"
            )

    collision = None
    if scene is not None or robot is not None:
        from .. import validate as _validate

        # A straight segment between samples dt apart deviates from the curve by at most
        # max|q̈| dt²/8 per joint: sample at >= 100 Hz and finely enough to keep that <= 1e-4 rad.
        acc = float(np.max(np.where(np.isfinite(max_abs["acceleration"]), max_abs["acceleration"], 0.0)))
        hz = max(100.0, np.sqrt(acc / (8.0 * 1e-4)))
        tc = np.linspace(traj.t_start, traj.t_end, max(2, int(np.ceil(traj.duration * hz)) + 1))
        qc = traj.evaluate(tc)
        if scene is not None:
            if robot is not None and getattr(scene, "robot", None) is None:
                scene = scene.with_robot(robot)
            collision = _validate.validate_path(scene, qc, eps_m=eps_m)
        else:
            collision = _validate.validate_path(robot, qc, eps_m=eps_m)
        if collision.min_clearance_segment is not None and len(tc) > 1:
            k, f = collision.min_clearance_segment, collision.min_clearance_fraction
            collision.min_clearance_time_s = float(tc[k] + f * (tc[k + 1] - tc[k]))
    return TrajectoryReport(
        duration=traj.duration,
        max_abs=max_abs,
        ratio=ratio,
        sampled_max_abs=sampled,
        position_min=qmin,
        position_max=qmax,
        position_margin=margin,
        via_deviation=via_dev,
        violations=violations,
        sample_hz=sample_hz,
        collision=collision,
        torque_ratio=torque_ratio,
    )
