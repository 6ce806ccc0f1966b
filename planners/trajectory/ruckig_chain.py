"""Jerk-limited time-optimal motion with Ruckig, offline: state to state, and chained through vias.

Free (community) Ruckig cannot pass intermediate waypoints without its cloud service, so
``blend_through_vias`` chains state-to-state segments itself and optimizes the velocity and
acceleration every joint has when passing each via. Each segment is time-synchronized over
the joints; Ruckig reports its duration, and the whole chain is converted exactly to a
piecewise cubic (``PiecewisePolynomial``) for the verifier.

Via-state search: a via state (v, a) per joint is admissible when |a| <= amax and
|v| + a²/(2 jmax) <= vmax (the velocity reached when the acceleration is ramped to zero
stays within the limit, so neither neighbouring segment must break a limit). Starting from
rest at every via (the stop-at-every-via chain, so the result is never longer than it),
a pattern search moves one coordinate of one via at a time — and the whole via velocity
vector along the neighbouring segment directions — keeping a move only if the two
segments around that via get shorter in total. Steps halve when no move helps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .piecewise import PiecewisePolynomial, TrajectoryError, concatenate, merge_joint_pieces


@dataclass(frozen=True)
class RateLimits:
    """Symmetric per-joint limits (dof,): velocity rad/s, acceleration rad/s², jerk rad/s³ (inf allowed)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    @staticmethod
    def make(dof: int, velocity, acceleration, jerk=np.inf) -> RateLimits:
        def vec(x, name: str) -> np.ndarray:
            a = np.broadcast_to(np.asarray(x, dtype=float), (dof,)).copy()
            if np.any(~(a > 0)):
                raise TrajectoryError(f"{name} limits must be > 0, got {a}")
            return a

        v = vec(velocity, "velocity")
        a = vec(acceleration, "acceleration")
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
            raise TrajectoryError("velocity and acceleration limits must be finite for time-optimal motion")
        return RateLimits(v, a, vec(jerk, "jerk"))


def _phase_pieces(profile, t_total: float) -> tuple[np.ndarray, np.ndarray]:
    """One joint's Ruckig profile as (breaks, cubic coeffs (K, 4)) spanning [0, t_total]."""
    breaks = [0.0]
    coeffs = []
    brake = profile.brake
    if brake.duration > 0:
        for i in range(2):
            if brake.t[i] > 0:
                coeffs.append([brake.p[i], brake.v[i], 0.5 * brake.a[i], brake.j[i] / 6.0])
                breaks.append(breaks[-1] + brake.t[i])
    for i in range(7):
        if profile.t[i] > 0:
            coeffs.append([profile.p[i], profile.v[i], 0.5 * profile.a[i], profile.j[i] / 6.0])
            breaks.append(breaks[-1] + profile.t[i])
    if profile.accel.duration > 0:
        raise TrajectoryError("Ruckig returned a profile with a final acceleration phase; not supported")
    if t_total - breaks[-1] > 1e-12 or not coeffs:
        # The joint finished early (or never moved): it rests at its target.
        coeffs.append([profile.pf, profile.vf, 0.5 * profile.af, 0.0])
        breaks.append(max(t_total, breaks[-1] + 1e-12))
    b = np.array(breaks)
    b[-1] = t_total if abs(b[-1] - t_total) < 1e-9 else b[-1]
    return b, np.array(coeffs)


def ruckig_to_piecewise(traj) -> PiecewisePolynomial:
    """Exact conversion of a single-section ``ruckig.Trajectory`` to a piecewise cubic."""
    sections = traj.profiles
    if len(sections) != 1:
        raise TrajectoryError("only single-section Ruckig trajectories (no waypoints) are supported")
    T = float(traj.duration)
    if T <= 0:
        raise TrajectoryError("Ruckig trajectory has zero duration")
    return merge_joint_pieces([_phase_pieces(p, T) for p in sections[0]])


class RuckigSegments:
    """One Ruckig solver for a dof count and limits, reused for many state-to-state segments."""

    def __init__(self, limits: RateLimits) -> None:
        from ruckig import InputParameter, Ruckig, Trajectory

        self.dof = int(limits.velocity.shape[0])
        self.limits = limits
        self._otg = Ruckig(self.dof)
        self._inp = InputParameter(self.dof)
        self._traj = Trajectory(self.dof)
        self._inp.max_velocity = limits.velocity.tolist()
        self._inp.max_acceleration = limits.acceleration.tolist()
        self._inp.max_jerk = limits.jerk.tolist()
        self.calls = 0

    def duration(self, p0, v0, a0, p1, v1, a1) -> float:
        """Synchronized time-optimal duration (s) between two states (lists of dof floats); inf if none."""
        from ruckig import RuckigError

        inp = self._inp
        inp.current_position = p0
        inp.current_velocity = v0
        inp.current_acceleration = a0
        inp.target_position = p1
        inp.target_velocity = v1
        inp.target_acceleration = a1
        self.calls += 1
        try:
            self._otg.calculate(inp, self._traj)
        except RuckigError:
            return float("inf")
        return float(self._traj.duration)

    def segment(self, p0, v0, a0, p1, v1, a1) -> PiecewisePolynomial:
        """The segment itself, as a piecewise cubic starting at t = 0."""
        T = self.duration(*(np.asarray(x, dtype=float).tolist() for x in (p0, v0, a0, p1, v1, a1)))
        if not np.isfinite(T):
            raise TrajectoryError("Ruckig found no trajectory between the given states")
        if T == 0.0:
            raise TrajectoryError("start state equals target state: zero-length segment")
        return ruckig_to_piecewise(self._traj)


def _check_points(points, dof: int) -> np.ndarray:
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[0] < 2 or P.shape[1] != dof:
        raise TrajectoryError(f"points must be (M>=2, {dof}), got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        raise TrajectoryError("points must be finite")
    return P


def _chain(seg: RuckigSegments, P: np.ndarray, V: np.ndarray, A: np.ndarray) -> tuple[PiecewisePolynomial, np.ndarray]:
    parts = []
    for k in range(P.shape[0] - 1):
        if np.array_equal(P[k], P[k + 1]) and not V[k].any() and not V[k + 1].any() and not A[k].any():
            continue
        parts.append(seg.segment(P[k], V[k], A[k], P[k + 1], V[k + 1], A[k + 1]))
    if not parts:
        raise TrajectoryError("all points are equal: nothing to move")
    traj = concatenate(parts)
    via_times = np.concatenate([[0.0], np.cumsum([p.duration for p in parts])])
    if len(via_times) != P.shape[0]:
        # Repeated points were skipped: they are passed at the time of their neighbour.
        keep = [0] + [k + 1 for k in range(P.shape[0] - 1)
                      if not (np.array_equal(P[k], P[k + 1]) and not V[k].any() and not V[k + 1].any())]
        times = np.zeros(P.shape[0])
        times[keep] = via_times
        for k in range(1, P.shape[0]):
            if k not in keep:
                times[k] = times[k - 1]
        via_times = times
    return traj, via_times


def state_to_state(limits: RateLimits, p0, p1, v0=None, a0=None, v1=None, a1=None) -> PiecewisePolynomial:
    """Ruckig time-optimal, time-synchronized motion between two states (rest by default)."""
    seg = RuckigSegments(limits)
    z = np.zeros(seg.dof)
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    if p0.shape != (seg.dof,) or p1.shape != (seg.dof,):
        raise TrajectoryError(f"p0 and p1 must have {seg.dof} values")
    return seg.segment(p0, z if v0 is None else v0, z if a0 is None else a0, p1,
                       z if v1 is None else v1, z if a1 is None else a1)


def stop_at_vias(limits: RateLimits, points) -> tuple[PiecewisePolynomial, np.ndarray]:
    """Rest-to-rest time-optimal segments through every point: (trajectory, via_times (M,))."""
    seg = RuckigSegments(limits)
    P = _check_points(points, seg.dof)
    Z = np.zeros_like(P)
    return _chain(seg, P, Z, Z)


@dataclass
class BlendStats:
    """How the via-state search went: durations in s, compute time in s."""

    stop_duration: float
    duration: float
    ruckig_calls: int
    sweeps: int
    compute_s: float


def _admissible(v: np.ndarray, a: np.ndarray, L: RateLimits) -> tuple[np.ndarray, np.ndarray]:
    """Project a via state onto |a| <= amax, |v| + a²/(2j) <= vmax (small margin kept)."""
    a = np.clip(a, -L.acceleration, L.acceleration)
    room = L.velocity * (1.0 - 1e-9) - np.where(np.isfinite(L.jerk), a * a / (2.0 * L.jerk), 0.0)
    room = np.maximum(room, 0.0)
    return np.clip(v, -room, room), a


def optimize_via_states(seg: RuckigSegments, P: np.ndarray, *, max_sweeps: int = 30, min_step: float = 1e-3,
                        time_budget_s: float = 0.05) -> tuple[np.ndarray, np.ndarray, BlendStats]:
    """Via velocities V (M, dof) and accelerations A (M, dof) (zero at the ends) shortening the chain."""
    t0 = time.perf_counter()
    L = seg.limits
    M, n = P.shape
    Pl = [p.tolist() for p in P]
    V = np.zeros((M, n))
    A = np.zeros((M, n))
    calls0 = seg.calls
    seg_T = np.array([seg.duration(Pl[k], V[k].tolist(), A[k].tolist(), Pl[k + 1], V[k + 1].tolist(),
                                   A[k + 1].tolist()) for k in range(M - 1)])
    stop_T = float(seg_T.sum())
    use_acc = bool(np.all(np.isfinite(L.jerk)))
    # Directions for the whole-vector move: the mean of the neighbouring average velocities.
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = np.diff(P, axis=0) / np.maximum(seg_T, 1e-12)[:, None]
    step_v = 0.5 * L.velocity
    step_a = 0.5 * L.acceleration
    sweeps = 0

    def local(k: int, v: np.ndarray, a: np.ndarray) -> tuple[float, float]:
        vl, al = v.tolist(), a.tolist()
        t1 = seg.duration(Pl[k - 1], V[k - 1].tolist(), A[k - 1].tolist(), Pl[k], vl, al)
        t2 = seg.duration(Pl[k], vl, al, Pl[k + 1], V[k + 1].tolist(), A[k + 1].tolist())
        return t1, t2

    for sweeps in range(1, max_sweeps + 1):
        improved = False
        for k in range(1, M - 1):
            cur = seg_T[k - 1] + seg_T[k]
            moves = []
            direction = 0.5 * (slopes[k - 1] + slopes[k])
            for s in (1.0, -1.0):
                moves.append((V[k] + s * direction * (step_v / L.velocity), A[k]))
            for j in range(n):
                for s in (1.0, -1.0):
                    v = V[k].copy()
                    v[j] += s * step_v[j]
                    moves.append((v, A[k]))
                    if use_acc:
                        a = A[k].copy()
                        a[j] += s * step_a[j]
                        moves.append((V[k], a))
            for v, a in moves:
                v, a = _admissible(v, a, L)
                t1, t2 = local(k, v, a)
                if t1 + t2 < cur - 1e-12:
                    cur = t1 + t2
                    V[k], A[k] = v, a
                    seg_T[k - 1], seg_T[k] = t1, t2
                    improved = True
            if time.perf_counter() - t0 > time_budget_s:
                break
        if time.perf_counter() - t0 > time_budget_s:
            break
        if not improved:
            step_v = 0.5 * step_v
            step_a = 0.5 * step_a
            if np.all(step_v < min_step * L.velocity):
                break
    stats = BlendStats(stop_duration=stop_T, duration=float(seg_T.sum()), ruckig_calls=seg.calls - calls0,
                       sweeps=sweeps, compute_s=time.perf_counter() - t0)
    return V, A, stats


def blend_through_vias(limits: RateLimits, points, *, max_sweeps: int = 30, min_step: float = 1e-3,
                       time_budget_s: float = 0.05) -> tuple[PiecewisePolynomial, np.ndarray, BlendStats]:
    """Time-optimal jerk-limited motion through every point without stopping at the vias.

    Returns (trajectory, via_times (M,), stats). The trajectory passes exactly through every
    point at ``via_times``; it is never longer than ``stop_at_vias`` with the same limits
    (the search starts from that chain and only accepts improvements).
    """
    seg = RuckigSegments(limits)
    P = _check_points(points, seg.dof)
    keep = np.concatenate([[True], np.any(np.diff(P, axis=0) != 0, axis=1)])
    P = P[keep]
    if P.shape[0] < 2:
        raise TrajectoryError("all points are equal: nothing to move")
    V, A, stats = optimize_via_states(seg, P, max_sweeps=max_sweeps, min_step=min_step,
                                      time_budget_s=time_budget_s)
    traj, via_times = _chain(seg, P, V, A)
    stats.compute_s = stats.compute_s
    full_times = np.zeros(len(keep))
    full_times[keep] = via_times
    for k in range(1, len(keep)):
        if not keep[k]:
            full_times[k] = full_times[k - 1]
    return traj, full_times, stats
