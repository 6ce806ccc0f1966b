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

    def independent_durations(self) -> list[float]:
        """Per-joint minimum durations of the last computed segment (before synchronization)."""
        return self._traj.independent_min_durations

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


class _ViaSearch:
    """Mutable state of the via search: via positions (offsets inside the tolerance), velocities, accelerations."""

    def __init__(self, seg: RuckigSegments, P: np.ndarray, tolerance: float) -> None:
        self.seg = seg
        self.P = P
        self.tol = tolerance
        M, n = P.shape
        self.O = np.zeros((M, n))
        self.V = np.zeros((M, n))
        self.A = np.zeros((M, n))
        self.Pl = [p.tolist() for p in P]
        self.Vl = [[0.0] * n for _ in range(M)]
        self.Al = [[0.0] * n for _ in range(M)]
        self.T = np.zeros(M - 1)
        self.indep = np.zeros((M - 1, n))

    def evaluate_all(self) -> float:
        for k in range(len(self.T)):
            self.T[k] = self.seg.duration(self.Pl[k], self.Vl[k], self.Al[k], self.Pl[k + 1], self.Vl[k + 1],
                                          self.Al[k + 1])
            self.indep[k] = self.seg.independent_durations()
        return float(self.T.sum())

    def set_all(self, V: np.ndarray, A: np.ndarray) -> None:
        self.V, self.A = V.copy(), A.copy()
        self.Vl = [v.tolist() for v in self.V]
        self.Al = [a.tolist() for a in self.A]

    def try_state(self, k: int, o: np.ndarray, v: np.ndarray, a: np.ndarray) -> bool:
        """Replace via k's state if that shortens its two segments; True when accepted."""
        L = self.seg.limits
        v, a = _admissible(v, a, L)
        if self.tol > 0:
            norm = float(np.linalg.norm(o))
            if norm > self.tol:
                o = o * (self.tol / norm)
        pl = (self.P[k] + o).tolist() if self.tol > 0 else self.Pl[k]
        vl, al = v.tolist(), a.tolist()
        cur = self.T[k - 1] + self.T[k]
        t1 = self.seg.duration(self.Pl[k - 1], self.Vl[k - 1], self.Al[k - 1], pl, vl, al)
        if t1 >= cur:
            return False
        i1 = self.seg.independent_durations()
        t2 = self.seg.duration(pl, vl, al, self.Pl[k + 1], self.Vl[k + 1], self.Al[k + 1])
        if t1 + t2 >= cur - 1e-12:
            return False
        self.O[k], self.V[k], self.A[k] = o, v, a
        self.Pl[k], self.Vl[k], self.Al[k] = pl, vl, al
        self.T[k - 1], self.T[k] = t1, t2
        self.indep[k - 1], self.indep[k] = i1, self.seg.independent_durations()
        return True


def optimize_via_states(seg: RuckigSegments, P: np.ndarray, *, tolerance: float = 0.0, max_sweeps: int = 60,
                        min_step: float = 1e-3, time_budget_s: float = 0.05, relevance: float = 0.9,
                        seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, BlendStats]:
    """Via offsets O, velocities V and accelerations A (each (M, dof), zero at the ends) shortening the chain.

    ``tolerance`` (rad): the via positions may move by at most this (Euclidean, joint space);
    0 passes exactly through them. Only joints that nearly limit one of the two segments
    around a via (independent minimum duration >= ``relevance`` x the synchronized one) are
    moved: a joint with slack on both sides cannot shorten either segment. When the pattern
    search has converged, the rest of the time budget goes to random perturbations of one
    via at a time (seeded), accepted only when they shorten the chain.
    """
    t0 = time.perf_counter()
    L = seg.limits
    M, n = P.shape
    S = _ViaSearch(seg, P, tolerance)
    calls0 = seg.calls
    stop_T = S.evaluate_all()
    use_acc = bool(np.all(np.isfinite(L.jerk)))
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = np.diff(P, axis=0) / np.maximum(S.T, 1e-12)[:, None]
    # Starting guesses besides rest: Craig's rule on the stop-chain timing (mean slope, 0 on a
    # sign change), the plain mean slope (overshooting allowed), and full speed where the
    # direction is kept. The best whole chain starts the search.
    mean = 0.5 * (slopes[:-1] + slopes[1:])
    same = np.sign(slopes[:-1]) * np.sign(slopes[1:]) > 0
    best_T, best_V = stop_T, S.V.copy()
    zeros = np.zeros((M, n))
    for g in (np.where(same, mean, 0.0), mean, np.where(same, np.sign(mean) * L.velocity, 0.0)):
        Vg = np.zeros((M, n))
        Vg[1:-1] = _admissible(g, np.zeros_like(g), L)[0]
        S.set_all(Vg, zeros)
        Tg = S.evaluate_all()
        if Tg < best_T:
            best_T, best_V = Tg, Vg
    S.set_all(best_V, zeros)
    S.evaluate_all()
    vmax, amax, jerk = L.velocity, L.acceleration, L.jerk
    step = 0.5
    sweeps = 0

    def out_of_time() -> bool:
        return time.perf_counter() - t0 > time_budget_s

    while sweeps < max_sweeps and step >= min_step and not out_of_time():
        sweeps += 1
        improved = False
        for k in range(1, M - 1):
            direction = 0.5 * (slopes[k - 1] + slopes[k])
            for s in (1.0, -1.0):
                improved |= S.try_state(k, S.O[k], S.V[k] + s * step * direction, S.A[k])
            relevant = (S.indep[k - 1] >= relevance * S.T[k - 1]) | (S.indep[k] >= relevance * S.T[k])
            for j in np.flatnonzero(relevant):
                for s in (1.0, -1.0):
                    v = S.V[k].copy()
                    v[j] += s * step * vmax[j]
                    improved |= S.try_state(k, S.O[k], v, S.A[k])
                    if use_acc:
                        a = S.A[k].copy()
                        a[j] += s * step * amax[j]
                        # Keep the velocity admissible for the new acceleration.
                        room = max(vmax[j] - a[j] ** 2 / (2.0 * jerk[j]), 0.0)
                        v = S.V[k].copy()
                        v[j] = float(np.clip(v[j], -room, room))
                        improved |= S.try_state(k, S.O[k], v, a)
                    if tolerance > 0:
                        o = S.O[k].copy()
                        o[j] += s * step * tolerance
                        improved |= S.try_state(k, o, S.V[k], S.A[k])
            if out_of_time():
                break
        if not improved:
            step *= 0.5
    # Random perturbations of one via at a time with the remaining budget.
    rng = np.random.default_rng(seed)
    sigma = 0.2
    while not out_of_time() and M > 2:
        k = int(rng.integers(1, M - 1))
        mask = rng.random(n) < 0.4
        v = S.V[k] + sigma * vmax * rng.normal(size=n) * mask
        a = S.A[k] + (sigma * amax * rng.normal(size=n) * mask if use_acc else 0.0)
        o = S.O[k] + (sigma * tolerance * rng.normal(size=n) * mask if tolerance > 0 else 0.0)
        if S.try_state(k, o, v, a):
            sigma = min(1.5 * sigma, 0.5)
        else:
            sigma = max(0.98 * sigma, 0.005)
    stats = BlendStats(stop_duration=stop_T, duration=float(S.T.sum()), ruckig_calls=seg.calls - calls0,
                       sweeps=sweeps, compute_s=time.perf_counter() - t0)
    return S.O, S.V, S.A, stats


def blend_through_vias(limits: RateLimits, points, *, tolerance: float = 0.0, max_sweeps: int = 60,
                       min_step: float = 1e-3, time_budget_s: float = 0.012,
                       seed: int = 0) -> tuple[PiecewisePolynomial, np.ndarray, BlendStats]:
    """Time-optimal jerk-limited motion through every point without stopping at the vias.

    Returns (trajectory, via_times (M,), stats). With ``tolerance`` 0 the trajectory passes
    exactly through every point at ``via_times``; otherwise within ``tolerance`` rad
    (Euclidean, joint space) of each interior point. It is never longer than
    ``stop_at_vias`` with the same limits: the search starts from that chain and only
    accepts improvements. The search stops after ``time_budget_s`` s (or on convergence).
    """
    if tolerance < 0:
        raise TrajectoryError(f"tolerance must be >= 0 rad, got {tolerance}")
    seg = RuckigSegments(limits)
    P = _check_points(points, seg.dof)
    keep = np.concatenate([[True], np.any(np.diff(P, axis=0) != 0, axis=1)])
    P = P[keep]
    if P.shape[0] < 2:
        raise TrajectoryError("all points are equal: nothing to move")
    O, V, A, stats = optimize_via_states(seg, P, tolerance=tolerance, max_sweeps=max_sweeps, min_step=min_step,
                                         time_budget_s=time_budget_s, seed=seed)
    traj, via_times = _chain(seg, P + O, V, A)
    full_times = np.zeros(len(keep))
    full_times[keep] = via_times
    for k in range(1, len(keep)):
        if not keep[k]:
            full_times[k] = full_times[k - 1]
    return traj, full_times, stats
