"""Linear segments with parabolic blends (LSPB), Craig ch. 7.3.

One segment from a given acceleration or blend time (feasibility checked and named when
refused), the synchronized time-optimal trapezoid under velocity/acceleration limits (per joint,
or along the straight segment), and
multi-segment LSPB through via points (first and last segments handled as in Craig), with
optional pseudo-via points so that the motion passes exactly through chosen vias. Positions
rad (or m), times s, accelerations rad/s².
"""

from __future__ import annotations

import numpy as np

from .piecewise import PiecewisePolynomial, TrajectoryError, merge_joint_pieces


class LSPBInfeasibleError(TrajectoryError):
    """The requested LSPB does not exist; ``condition`` names the inequality that failed."""

    def __init__(self, message: str, condition: str, joint: int | None = None) -> None:
        super().__init__(message)
        self.condition = condition
        self.joint = joint


FEASIBILITY = "|acceleration| >= 4*|qf - q0|/tf^2"


def lspb_blend_time(q0: float, qf: float, tf: float, acceleration: float) -> float:
    """Blend time tb = tf/2 - sqrt(a²tf² - 4a|qf-q0|)/(2a) for one joint (Craig eq. 7.24).

    Raises ``LSPBInfeasibleError`` naming ``|acceleration| >= 4*|qf - q0|/tf^2`` when the
    acceleration is too small for the duration.
    """
    d = abs(qf - q0)
    a = abs(acceleration)
    if d == 0.0:
        return 0.0
    if not (a > 0 and tf > 0):
        raise LSPBInfeasibleError(f"LSPB needs a > 0 and tf > 0 (got a={acceleration}, tf={tf})", FEASIBILITY)
    disc = a * a * tf * tf - 4.0 * a * d
    if disc < -1e-12 * a * a * tf * tf:
        raise LSPBInfeasibleError(
            f"LSPB infeasible: acceleration {a:.6g} < 4*|qf-q0|/tf^2 = {4 * d / tf**2:.6g}; "
            f"condition {FEASIBILITY} fails",
            FEASIBILITY,
        )
    return 0.5 * tf - np.sqrt(max(disc, 0.0)) / (2.0 * a)


def _joint_lspb(q0: float, qf: float, tf: float, tb: float) -> tuple[np.ndarray, np.ndarray]:
    """Pieces of one joint's LSPB with blend time tb: (breaks, coeffs (K, 3))."""
    d = qf - q0
    if d == 0.0 or tb <= 0.0:
        return np.array([0.0, tf]), np.array([[q0, 0.0, 0.0]])
    a = d / (tb * (tf - tb))
    v = a * tb
    if tb >= 0.5 * tf * (1 - 1e-12):
        th = 0.5 * tf
        return np.array([0.0, th, tf]), np.array(
            [[q0, 0.0, 0.5 * a], [q0 + 0.5 * a * th * th, a * th, -0.5 * a]]
        )
    qb = q0 + 0.5 * a * tb * tb
    return (
        np.array([0.0, tb, tf - tb, tf]),
        np.array([[q0, 0.0, 0.5 * a], [qb, v, 0.0], [qf - 0.5 * a * tb * tb, v, -0.5 * a]]),
    )


def lspb(q0, qf, tf: float, *, acceleration=None, blend_time=None) -> PiecewisePolynomial:
    """Rest-to-rest LSPB in ``tf`` s per joint, from an acceleration magnitude or a blend time.

    Exactly one of ``acceleration`` (rad/s², scalar or (dof,)) and ``blend_time`` (s, 0 < tb
    <= tf/2) is given. With an acceleration, each joint's blend time follows Craig eq. 7.24.
    """
    q0 = np.atleast_1d(np.asarray(q0, dtype=float))
    qf = np.atleast_1d(np.asarray(qf, dtype=float))
    if q0.shape != qf.shape or q0.ndim != 1:
        raise TrajectoryError(f"q0 and qf must be vectors of the same length, got {q0.shape}, {qf.shape}")
    if not (np.isfinite(tf) and tf > 0):
        raise TrajectoryError(f"tf must be a positive duration in s, got {tf}")
    if (acceleration is None) == (blend_time is None):
        raise TrajectoryError("lspb: give exactly one of acceleration and blend_time")
    n = q0.shape[0]
    pieces = []
    if acceleration is not None:
        acc = np.broadcast_to(np.asarray(acceleration, dtype=float), (n,))
        for j in range(n):
            try:
                tb = lspb_blend_time(q0[j], qf[j], tf, acc[j])
            except LSPBInfeasibleError as err:
                raise LSPBInfeasibleError(f"joint {j}: {err}", err.condition, joint=j) from None
            pieces.append(_joint_lspb(q0[j], qf[j], tf, tb))
    else:
        tbs = np.broadcast_to(np.asarray(blend_time, dtype=float), (n,))
        for j in range(n):
            if not (0.0 < tbs[j] <= 0.5 * tf):
                raise LSPBInfeasibleError(
                    f"joint {j}: blend time {tbs[j]} outside (0, tf/2]", "0 < tb <= tf/2", j
                )
            pieces.append(_joint_lspb(q0[j], qf[j], tf, float(tbs[j])))
    return merge_joint_pieces(pieces)


def trapezoid_min_time(distance, vmax, amax) -> np.ndarray:
    """Shortest rest-to-rest time per joint under |q̇| <= vmax, |q̈| <= amax (s), closed form."""
    d = np.abs(np.asarray(distance, dtype=float))
    v = np.asarray(vmax, dtype=float)
    a = np.asarray(amax, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        cruise = d >= v * v / a
        t = np.where(cruise, d / v + v / a, 2.0 * np.sqrt(d / a))
    return np.where(d == 0, 0.0, t)


def _rest_to_rest(q0, qf, vmax, amax, who: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q0, qf, vmax, amax) as (n,) float arrays, the limits broadcast and checked > 0."""
    q0 = np.atleast_1d(np.asarray(q0, dtype=float))
    qf = np.atleast_1d(np.asarray(qf, dtype=float))
    n = q0.shape[0]
    v = np.broadcast_to(np.asarray(vmax, dtype=float), (n,))
    a = np.broadcast_to(np.asarray(amax, dtype=float), (n,))
    if np.any(~(v > 0)) or np.any(~(a > 0)):
        raise TrajectoryError(f"{who}: velocity and acceleration limits must be > 0")
    return q0, qf, v, a


def lspb_min_time(q0, qf, vmax, amax) -> PiecewisePolynomial:
    """Time-optimal synchronized trapezoid: the slowest joint sets tf, the others blend with amax in tf."""
    q0, qf, v, a = _rest_to_rest(q0, qf, vmax, amax, "lspb_min_time")
    n = q0.shape[0]
    times = trapezoid_min_time(qf - q0, v, a)
    tf = float(np.max(times))
    if tf == 0.0:
        raise TrajectoryError("lspb_min_time: start equals goal, nothing to move")
    pieces = []
    for j in range(n):
        d = abs(qf[j] - q0[j])
        tb = 0.0 if d == 0 else 0.5 * tf - np.sqrt(max(a[j] ** 2 * tf**2 - 4 * a[j] * d, 0.0)) / (2 * a[j])
        pieces.append(_joint_lspb(q0[j], qf[j], tf, tb))
    return merge_joint_pieces(pieces)


def lspb_straight_line(q0, qf, vmax, amax) -> PiecewisePolynomial:
    """Time-optimal rest-to-rest motion along the straight joint-space segment q0 → qf.

    Every joint follows the same normalized trapezoid s(t) ∈ [0, 1], q(t) = q0 + s(t)(qf − q0),
    so the motion stays on the segment (a validated straight edge stays validated), with the
    path limits ṡ ≤ min_j vmax_j / |Δq_j| and |s̈| ≤ min_j amax_j / |Δq_j|: the slowest joint
    at its limits, the others below theirs. Under box limits this is the time-optimal motion
    along the segment (what TOPP-RA converges to on it as its grid is refined), in closed form.
    """
    q0, qf, v, a = _rest_to_rest(q0, qf, vmax, amax, "lspb_straight_line")
    d = np.abs(qf - q0)
    if not d.any():
        raise TrajectoryError("lspb_straight_line: start equals goal, nothing to move")
    moving = d > 0
    # 1e-9 below the limits: the limiting joint's peak must not round above its limit.
    vs = float(np.min(v[moving] / d[moving])) * (1.0 - 1e-9)
    acc = float(np.min(a[moving] / d[moving])) * (1.0 - 1e-9)
    # The trapezoid of s over [0, 1] under (vs, acc), shared by every joint.
    tf = float(trapezoid_min_time(1.0, vs, acc))
    tb = lspb_blend_time(0.0, 1.0, tf, acc)
    return _shared_lspb(q0, qf, tf, tb)


def _shared_lspb(q0: np.ndarray, qf: np.ndarray, tf: float, tb: float) -> PiecewisePolynomial:
    """Every joint's ``_joint_lspb(q0[j], qf[j], tf, tb)`` at once: they share the blend time, so
    their breaks are the same (a joint that does not move holds q0 over each piece) and the
    pieces need no merging. The same numbers as merging the joints' own pieces."""
    d = qf - q0
    moving = (d != 0.0) & (tb > 0.0)
    a = np.where(moving, d / (tb * (tf - tb)), 0.0)
    zero = np.zeros_like(a)
    if tb >= 0.5 * tf * (1 - 1e-12):
        th = 0.5 * tf
        breaks = np.array([0.0, th, tf])
        coeffs = np.stack([np.stack([q0, zero, 0.5 * a]), np.stack([q0 + 0.5 * a * th * th, a * th, -0.5 * a])])
    else:
        v = a * tb
        breaks = np.array([0.0, tb, tf - tb, tf])
        coeffs = np.stack([np.stack([q0, zero, 0.5 * a]), np.stack([q0 + 0.5 * a * tb * tb, v, zero]),
                           np.stack([qf - 0.5 * a * tb * tb, v, -0.5 * a])])
    coeffs[:, 0, ~moving] = q0[~moving]
    coeffs[:, 1:, ~moving] = 0.0  # a joint that does not move: no -0.0 from -0.5 * 0
    return PiecewisePolynomial(breaks, coeffs)


def _multi_joint(
    theta: np.ndarray, td: np.ndarray, acc: np.ndarray, joint: int
) -> tuple[np.ndarray, np.ndarray]:
    """Craig 7.3 multi-segment LSPB for one joint: points (n,), durations (n-1,), |accel| (n,)."""
    n = theta.shape[0]
    if n == 2:
        try:
            tb = lspb_blend_time(theta[0], theta[1], td[0], acc[0])
        except LSPBInfeasibleError as err:
            raise LSPBInfeasibleError(f"joint {joint}: {err}", err.condition, joint) from None
        return _joint_lspb(theta[0], theta[1], td[0], tb)
    T = np.concatenate([[0.0], np.cumsum(td)])
    blend = np.zeros(n)
    vel = np.zeros(n - 1)
    accel = np.zeros(n)
    # First segment.
    d = theta[1] - theta[0]
    if d != 0.0:
        a1 = np.sign(d) * acc[0]
        disc = td[0] ** 2 - 2.0 * d / a1
        if disc < 0:
            raise LSPBInfeasibleError(
                f"joint {joint}: first segment needs |accel| >= 2|q1-q0|/t01^2 = "
                f"{2 * abs(d) / td[0] ** 2:.6g}, "
                f"got {acc[0]:.6g}",
                "|a_0| >= 2|q_1-q_0|/t_01^2",
                joint,
            )
        blend[0] = td[0] - np.sqrt(disc)
        accel[0] = a1
        vel[0] = d / (td[0] - 0.5 * blend[0])
    # Last segment.
    d = theta[-1] - theta[-2]
    if d != 0.0:
        an = np.sign(-d) * acc[-1]
        disc = td[-1] ** 2 + 2.0 * d / an
        if disc < 0:
            raise LSPBInfeasibleError(
                f"joint {joint}: last segment needs |accel| >= 2|qn-qn-1|/t^2 = "
                f"{2 * abs(d) / td[-1] ** 2:.6g}, "
                f"got {acc[-1]:.6g}",
                "|a_n| >= 2|q_n-q_n-1|/t_n-1,n^2",
                joint,
            )
        blend[-1] = td[-1] - np.sqrt(disc)
        accel[-1] = an
        vel[-1] = d / (td[-1] - 0.5 * blend[-1])
    for k in range(1, n - 2):
        vel[k] = (theta[k + 1] - theta[k]) / td[k]
    for k in range(1, n - 1):
        dv = vel[k] - vel[k - 1]
        accel[k] = np.sign(dv) * acc[k]
        blend[k] = dv / accel[k] if dv != 0.0 else 0.0
    # Linear time of each segment must be non-negative.
    for k in range(n - 1):
        if k == 0:
            lin = td[0] - blend[0] - 0.5 * blend[1]
        elif k == n - 2:
            lin = td[k] - blend[-1] - 0.5 * blend[-2]
        else:
            lin = td[k] - 0.5 * blend[k] - 0.5 * blend[k + 1]
        if lin < -1e-12:
            raise LSPBInfeasibleError(
                f"joint {joint}: blends at points {k} and {k + 1} overlap (linear time {lin:.4g} s < 0); "
                f"raise the accelerations or the segment durations",
                "linear segment time >= 0",
                joint,
            )
    # Pieces: [start blend], then for each via: line, blend; final line, end blend.
    breaks = [0.0]
    coeffs = []
    if blend[0] > 0:
        coeffs.append([theta[0], 0.0, 0.5 * accel[0]])
        breaks.append(blend[0])

    # Line k passes through theta[k+1] at T[k+1] (first segment) or theta[k] at T[k] otherwise.
    def line_at(k: int, t: float) -> float:
        if k == 0:
            return theta[1] + vel[0] * (t - T[1])
        return theta[k] + vel[k] * (t - T[k])

    for k in range(1, n - 1):
        ts = T[k] - 0.5 * blend[k]
        if ts > breaks[-1] + 1e-12:
            coeffs.append([line_at(k - 1, breaks[-1]), vel[k - 1], 0.0])
            breaks.append(ts)
        if blend[k] > 0:
            coeffs.append([line_at(k - 1, ts), vel[k - 1], 0.5 * accel[k]])
            breaks.append(T[k] + 0.5 * blend[k])
    te = T[-1] - blend[-1]
    if te > breaks[-1] + 1e-12:
        coeffs.append([line_at(n - 2, breaks[-1]), vel[-1], 0.0])
        breaks.append(te)
    if blend[-1] > 0:
        # q(t) = q_n + a_n (T_n - t)^2 / 2, expanded around the blend start.
        coeffs.append([theta[-1] + 0.5 * accel[-1] * blend[-1] ** 2, vel[-1], 0.5 * accel[-1]])
        breaks.append(T[-1])
    if breaks[-1] < T[-1] - 1e-12:
        coeffs.append([theta[-1], 0.0, 0.0])
        breaks.append(T[-1])
    breaks[-1] = T[-1]
    return np.array(breaks), np.array(coeffs)


def lspb_through_vias(
    points, durations, accelerations, pseudo_vias: bool = False, pseudo_fraction: float = 0.25
) -> tuple[PiecewisePolynomial, np.ndarray, np.ndarray]:
    """Multi-segment LSPB (Craig 7.3) through ``points`` (n, dof) with segment ``durations`` (n-1,) s.

    ``accelerations``: blend acceleration magnitudes, scalar, (dof,) or (n, dof) rad/s². The
    blends round the interior vias (the path passes near, not through them) unless
    ``pseudo_vias``: then each interior via is replaced by two pseudo-vias at ±``pseudo_fraction``
    of the shorter neighbouring segment, placed on a line through the via with Craig's
    heuristic velocity, so the trajectory passes exactly through it at its via time.

    Returns (trajectory, via_times (n,), passed (n,) bool: which points are met exactly).
    """
    P = np.asarray(points, dtype=float)
    if P.ndim == 1:
        P = P[:, None]
    td = np.asarray(durations, dtype=float).reshape(-1)
    n, dof = P.shape
    if n < 2 or td.shape[0] != n - 1 or np.any(~(td > 0)):
        raise TrajectoryError(
            f"need n >= 2 points and n-1 positive durations, got {n} points, durations {td}"
        )
    try:
        acc = np.broadcast_to(np.asarray(accelerations, dtype=float), (n, dof))
    except ValueError:
        raise TrajectoryError(f"accelerations must broadcast to ({n}, {dof})") from None
    if np.any(~(acc > 0)):
        raise TrajectoryError(f"accelerations must be positive, broadcastable to ({n}, {dof})")
    times = np.concatenate([[0.0], np.cumsum(td)])
    passed = np.zeros(n, dtype=bool)
    passed[[0, -1]] = True
    if pseudo_vias and n > 2:
        from .polynomial import heuristic_via_velocities

        V = heuristic_via_velocities(P, times)
        newP = [P[0]]
        newT = [0.0]
        newA = [acc[0]]
        for k in range(1, n - 1):
            delta = pseudo_fraction * min(td[k - 1], td[k])
            for s in (-1.0, 1.0):
                newP.append(P[k] + s * V[k] * delta)
                newT.append(times[k] + s * delta)
                newA.append(acc[k])
        newP.append(P[-1])
        newT.append(times[-1])
        newA.append(acc[-1])
        P2 = np.array(newP)
        td2 = np.diff(np.array(newT))
        A2 = np.array(newA)
        pieces = [_multi_joint(P2[:, j], td2, A2[:, j], j) for j in range(dof)]
        traj = merge_joint_pieces(pieces)
        # The via is met only if no blend reaches it; check by evaluation (exact for quadratics).
        dev = np.linalg.norm(traj.evaluate(times) - P, axis=1)
        passed = dev <= 1e-9 * (1.0 + np.max(np.abs(P)))
        if not passed.all():
            bad = int(np.nonzero(~passed)[0][0])
            raise LSPBInfeasibleError(
                f"pseudo-via blends reach via {bad} (deviation {dev[bad]:.3g}); raise the accelerations or "
                f"lower pseudo_fraction",
                "blend time <= pseudo-via spacing",
            )
        return traj, times, passed
    pieces = [_multi_joint(P[:, j], td, acc[:, j], j) for j in range(dof)]
    traj = merge_joint_pieces(pieces)
    dev = np.linalg.norm(traj.evaluate(times) - P, axis=1)
    passed = dev <= 1e-9 * (1.0 + np.max(np.abs(P)))
    return traj, times, passed


def fit_lspb_through_vias(
    points,
    vmax,
    amax,
    durations=None,
    *,
    pseudo_vias: bool = False,
    pseudo_fraction: float = 0.25,
    max_stretch_steps: int = 30,
    stretch: bool = True,
) -> tuple[PiecewisePolynomial, np.ndarray, np.ndarray, int]:
    """Multi-segment LSPB through ``points`` (n, dof) that respects |q̇| <= vmax with blends at ``amax``.

    ``durations`` (n-1,) s default to each segment's rest-to-rest trapezoid time of its
    slowest joint. While Craig's construction is infeasible (blends overlap) or the linear
    segments are faster than ``vmax``, the durations are stretched (by 10 %, or by the
    velocity excess); ``stretch=False`` refuses instead. Returns (trajectory, via_times,
    passed, stretch_steps); raises ``LSPBInfeasibleError`` naming the failed condition.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim == 1:
        P = P[:, None]
    vmax = np.broadcast_to(np.asarray(vmax, dtype=float), (P.shape[1],))
    amax = np.broadcast_to(np.asarray(amax, dtype=float), (P.shape[1],))
    if durations is None:
        d = np.abs(np.diff(P, axis=0))
        td = np.maximum(np.max(trapezoid_min_time(d, vmax[None, :], amax[None, :]), axis=1), 1e-3)
    else:
        td = np.asarray(durations, dtype=float).copy()
    last: LSPBInfeasibleError | None = None
    for step in range(max_stretch_steps):
        try:
            traj, times, passed = lspb_through_vias(
                P, td, amax, pseudo_vias=pseudo_vias, pseudo_fraction=pseudo_fraction
            )
        except LSPBInfeasibleError as err:
            last = err
            if not stretch:
                raise
            td = td * 1.1
            continue
        ratio = float(np.max(traj.max_abs(1)[0] / vmax))
        if ratio > 1.0 + 1e-12:
            if not stretch:
                raise LSPBInfeasibleError(
                    f"linear segments reach {ratio:.4f} x the velocity limit", "|linear velocity| <= vmax"
                )
            td = td * ratio * (1.0 + 1e-9)
            continue
        return traj, times, passed, step
    if last is not None:
        raise LSPBInfeasibleError(f"{last} (after {max_stretch_steps} stretches)", last.condition, last.joint)
    raise LSPBInfeasibleError(
        f"velocity limit not met after {max_stretch_steps} stretches", "|linear velocity| <= vmax"
    )
