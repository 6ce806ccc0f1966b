"""Jerk-limited time-optimal motion with Ruckig, offline: state to state, and chained through vias.

Free (community) Ruckig cannot pass intermediate waypoints without its cloud service, so
``blend_through_vias`` chains state-to-state segments itself and optimizes the velocity and
acceleration every joint has when passing each via. Each segment is time-synchronized over
the joints; Ruckig reports its duration, and the whole chain is converted exactly to a
piecewise cubic (``PiecewisePolynomial``) for the verifier.

Why this is the right decomposition: any trajectory through the vias splits at the via
passing times into segments, each no shorter than the time-optimal motion between its end
states. So the minimum time through the vias is exactly the minimum over via states of
the sum of time-optimal segment durations; Ruckig gives those exactly and fast.

Via-state search: a via state (v, a) per joint is admissible when |a| <= amax and
|v| + a²/(2 jmax) <= vmax (the velocity reached when the acceleration is ramped to zero
stays within the limit, so neither neighbouring segment must break a limit). The search
starts from the best of four whole chains (rest at every via — the stop-at-every-via chain,
so the result is never longer than it —, Craig's heuristic velocities, the mean slopes,
full speed where the direction is kept). A pattern search then moves, at one via at a time,
the whole velocity vector along the neighbouring slopes, and the velocity and acceleration
(and, with a blend tolerance, the position inside the tolerance ball) of each joint that
nearly limits one of the two segments around it; a move is kept only if those two
segments get shorter in total; steps halve when nothing helps. Leftover budget goes to
seeded random perturbations of one via at a time. Budgets are counted in Ruckig calls, so
results are deterministic.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .piecewise import PiecewisePolynomial, TrajectoryError, concatenate, integrate_jerk, merge_joint_pieces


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
    """Exact conversion of a single-section ``ruckig.Trajectory`` to a piecewise cubic.

    The phases' jerks and durations are integrated from the start state, so the result is
    continuous in position, velocity and acceleration to rounding; Ruckig's own phase-start
    positions agree with that integration to about 1e-9 rad.
    """
    sections = traj.profiles
    if len(sections) != 1:
        raise TrajectoryError("only single-section Ruckig trajectories (no waypoints) are supported")
    T = float(traj.duration)
    if T <= 0:
        raise TrajectoryError("Ruckig trajectory has zero duration")
    return integrate_jerk(merge_joint_pieces([_phase_pieces(p, T) for p in sections[0]]))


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


def _chain(
    seg: RuckigSegments, P: np.ndarray, V: np.ndarray, A: np.ndarray
) -> tuple[PiecewisePolynomial, np.ndarray]:
    """Ruckig segments between consecutive states, joined and integrated into one continuous cubic."""
    moves = [
        not (np.array_equal(P[k], P[k + 1]) and not V[k].any() and not V[k + 1].any() and not A[k].any())
        for k in range(P.shape[0] - 1)
    ]
    parts = [
        seg.segment(P[k], V[k], A[k], P[k + 1], V[k + 1], A[k + 1]) for k in range(len(moves)) if moves[k]
    ]
    if not parts:
        raise TrajectoryError("all points are equal: nothing to move")
    traj = integrate_jerk(concatenate(parts))
    durations = iter([p.duration for p in parts])
    times = np.zeros(P.shape[0])
    for k, moving in enumerate(moves):
        # A repeated point is passed at the time of its neighbour.
        times[k + 1] = times[k] + (next(durations) if moving else 0.0)
    return traj, times


def state_to_state(limits: RateLimits, p0, p1, v0=None, a0=None, v1=None, a1=None) -> PiecewisePolynomial:
    """Ruckig time-optimal, time-synchronized motion between two states (rest by default)."""
    seg = RuckigSegments(limits)
    z = np.zeros(seg.dof)
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    if p0.shape != (seg.dof,) or p1.shape != (seg.dof,):
        raise TrajectoryError(f"p0 and p1 must have {seg.dof} values")
    return seg.segment(
        p0,
        z if v0 is None else v0,
        z if a0 is None else a0,
        p1,
        z if v1 is None else v1,
        z if a1 is None else a1,
    )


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
    via_state_scale: float = 1.0


def _admissible(v: np.ndarray, a: np.ndarray, L: RateLimits) -> tuple[np.ndarray, np.ndarray]:
    """Project a via state onto |a| <= amax, |v| + a²/(2j) <= vmax (small margin kept)."""
    a = np.clip(a, -L.acceleration, L.acceleration)
    room = L.velocity * (1.0 - 1e-9) - np.where(np.isfinite(L.jerk), a * a / (2.0 * L.jerk), 0.0)
    room = np.maximum(room, 0.0)
    return np.clip(v, -room, room), a


class _ViaSearch:
    """Mutable state of the via search: via offsets (inside the tolerance), velocities, accelerations.

    States are plain Python lists (dof floats): the search makes thousands of tiny moves and
    numpy's per-call overhead would cost more than Ruckig itself. Two Ruckig inputs keep the
    fixed side of the segments around the via being moved, so a trial sets only one state.
    """

    def __init__(self, seg: RuckigSegments, P: np.ndarray, tolerance: float) -> None:
        from ruckig import InputParameter

        self.seg = seg
        self.P = P
        self.tol = tolerance
        M, n = P.shape
        self.n = n
        L = seg.limits
        self.vmax = (L.velocity * (1.0 - 1e-9)).tolist()
        self.amax = L.acceleration.tolist()
        self.half_inv_j = [0.0 if not np.isfinite(j) else 0.5 / j for j in L.jerk]
        self.O = [[0.0] * n for _ in range(M)]
        self.Pl = [p.tolist() for p in P]
        self.V = [[0.0] * n for _ in range(M)]
        self.A = [[0.0] * n for _ in range(M)]
        self.T = [0.0] * (M - 1)
        self.indep = [[0.0] * n for _ in range(M - 1)]
        self._in = InputParameter(n)
        self._out = InputParameter(n)
        for inp in (self._in, self._out):
            inp.max_velocity = L.velocity.tolist()
            inp.max_acceleration = L.acceleration.tolist()
            inp.max_jerk = L.jerk.tolist()
        self._k = -1

    def evaluate_all(self) -> float:
        for k in range(len(self.T)):
            self.T[k] = self.seg.duration(
                self.Pl[k], self.V[k], self.A[k], self.Pl[k + 1], self.V[k + 1], self.A[k + 1]
            )
            self.indep[k] = list(self.seg.independent_durations())
        self._k = -1
        return float(sum(self.T))

    def set_all(self, V: np.ndarray, A: np.ndarray) -> None:
        self.V = [v.tolist() for v in V]
        self.A = [a.tolist() for a in A]
        self._k = -1

    def project(self, v: list[float], a: list[float]) -> tuple[list[float], list[float]]:
        """|a| <= amax and |v| + a²/(2j) <= vmax, element by element."""
        vo, ao = [], []
        for vi, ai, vm, am, hj in zip(v, a, self.vmax, self.amax, self.half_inv_j, strict=True):
            ai = am if ai > am else (-am if ai < -am else ai)
            room = vm - ai * ai * hj
            room = room if room > 0.0 else 0.0
            vo.append(room if vi > room else (-room if vi < -room else vi))
            ao.append(ai)
        return vo, ao

    def _prepare(self, k: int) -> None:
        """Fix the outer states of the two segments around via k in the two Ruckig inputs."""
        i, o = self._in, self._out
        i.current_position, i.current_velocity, i.current_acceleration = (
            self.Pl[k - 1],
            self.V[k - 1],
            self.A[k - 1],
        )
        o.target_position, o.target_velocity, o.target_acceleration = (
            self.Pl[k + 1],
            self.V[k + 1],
            self.A[k + 1],
        )
        self._k = k

    def _time(self, inp) -> float:
        from ruckig import RuckigError

        seg = self.seg
        seg.calls += 1
        try:
            seg._otg.calculate(inp, seg._traj)
        except RuckigError:
            return float("inf")
        return float(seg._traj.duration)

    def try_state(self, k: int, o: list[float] | None, v: list[float], a: list[float]) -> bool:
        """Replace via k's state if that shortens its two segments; True when accepted."""
        if self._k != k:
            self._prepare(k)
        v, a = self.project(v, a)
        if self.tol > 0 and o is not None:
            norm = float(np.sqrt(sum(x * x for x in o)))
            if norm > self.tol:
                o = [x * (self.tol / norm) for x in o]
            pl = [p + x for p, x in zip(self.P[k].tolist(), o, strict=True)]
        else:
            o, pl = self.O[k], self.Pl[k]
        cur = self.T[k - 1] + self.T[k]
        i = self._in
        i.target_position, i.target_velocity, i.target_acceleration = pl, v, a
        t1 = self._time(i)
        if t1 >= cur:
            return False
        i1 = list(self.seg._traj.independent_min_durations)
        out = self._out
        out.current_position, out.current_velocity, out.current_acceleration = pl, v, a
        t2 = self._time(out)
        if t1 + t2 >= cur - 1e-12:
            return False
        self.O[k], self.V[k], self.A[k], self.Pl[k] = o, v, a, pl
        self.T[k - 1], self.T[k] = t1, t2
        self.indep[k - 1], self.indep[k] = i1, list(self.seg._traj.independent_min_durations)
        # Neighbouring vias see a new outer state.
        self._k = -1
        return True


def optimize_via_states(
    seg: RuckigSegments,
    P: np.ndarray,
    *,
    tolerance: float = 0.0,
    max_sweeps: int = 60,
    min_step: float = 1e-3,
    time_budget_s: float = 1.0,
    relevance: float = 0.9,
    seed: int = 0,
    max_calls: int | None = None,
    initial_step: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, BlendStats]:
    """Via offsets O, velocities V and accelerations A (each (M, dof), zero at the ends) shortening the chain.

    ``tolerance`` (rad): the via positions may move by at most this (Euclidean, joint space);
    0 passes exactly through them. Only joints that nearly limit one of the two segments
    around a via (independent minimum duration >= ``relevance`` x the synchronized one) are
    moved: a joint with slack on both sides cannot shorten either segment. When the pattern
    search has converged, the rest of the budget goes to random perturbations of one via at
    a time (seeded), accepted only when they shorten the chain.

    The search stops after ``max_calls`` Ruckig evaluations (deterministic: same input and
    seed, same result on any machine) or ``time_budget_s`` s, whichever comes first.
    ``max_calls=None`` takes 400 with jerk limits and 2000 without (those calls are about
    2.5x cheaper) for up to three vias, and proportionally more for more vias (with jerk
    limits, the mean blend/stop duration ratio over 12 random 6-joint cases was 0.872 with 400
    calls and 0.871 with 800).
    """
    t0 = time.perf_counter()
    L = seg.limits
    M, n = P.shape
    S = _ViaSearch(seg, P, tolerance)
    calls0 = seg.calls
    stop_T = S.evaluate_all()
    use_acc = bool(np.all(np.isfinite(L.jerk)))
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = np.diff(P, axis=0) / np.maximum(np.array(S.T), 1e-12)[:, None]
    # Starting guesses besides rest: Craig's rule on the stop-chain timing (mean slope, 0 on a
    # sign change), the plain mean slope (overshooting allowed), and full speed where the
    # direction is kept. The best whole chain starts the search.
    mean = 0.5 * (slopes[:-1] + slopes[1:])
    same = np.sign(slopes[:-1]) * np.sign(slopes[1:]) > 0
    best_T, best_V = stop_T, np.zeros((M, n))
    zeros = np.zeros((M, n))
    for g in (np.where(same, mean, 0.0), mean, np.where(same, np.sign(mean) * L.velocity, 0.0)):
        Vg = np.zeros((M, n))
        for k in range(1, M - 1):
            Vg[k] = S.project(g[k - 1].tolist(), [0.0] * n)[0]
        S.set_all(Vg, zeros)
        Tg = S.evaluate_all()
        if Tg < best_T:
            best_T, best_V = Tg, Vg
    S.set_all(best_V, zeros)
    S.evaluate_all()
    vmax, amax = L.velocity.tolist(), L.acceleration.tolist()
    directions = [(0.5 * (slopes[k - 1] + slopes[k])).tolist() for k in range(1, M - 1)]
    # Pattern step as a fraction of the limits; smaller first steps did better with jerk limits
    # (mean over 12 random 6-joint cases), larger ones without.
    step = (0.25 if use_acc else 0.5) if initial_step is None else initial_step
    sweeps = 0

    if max_calls is None:
        max_calls = int((400 if use_acc else 2000) * max(1.0, (M - 2) / 3.0))
    call_limit = calls0 + max_calls

    def out_of_time() -> bool:
        return seg.calls >= call_limit or time.perf_counter() - t0 > time_budget_s

    while sweeps < max_sweeps and step >= min_step and not out_of_time():
        sweeps += 1
        improved = False
        for k in range(1, M - 1):
            d = directions[k - 1]
            for s in (step, -step):
                v = [x + s * y for x, y in zip(S.V[k], d, strict=True)]
                improved |= S.try_state(k, None, v, S.A[k])
            Tin, Tout = S.T[k - 1] * relevance, S.T[k] * relevance
            relevant = [j for j in range(n) if S.indep[k - 1][j] >= Tin or S.indep[k][j] >= Tout]
            for j in relevant:
                if out_of_time():
                    break
                for s in (step, -step):
                    v = list(S.V[k])
                    v[j] += s * vmax[j]
                    improved |= S.try_state(k, None, v, S.A[k])
                    if use_acc:
                        a = list(S.A[k])
                        a[j] += s * amax[j]
                        improved |= S.try_state(k, None, S.V[k], a)
                    if tolerance > 0:
                        o = list(S.O[k])
                        o[j] += s * tolerance
                        improved |= S.try_state(k, o, S.V[k], S.A[k])
            if out_of_time():
                break
        if not improved:
            step *= 0.5
    # Random perturbations of one via at a time with the remaining budget.
    rng = np.random.default_rng(seed)
    sigma = 0.2
    va = L.velocity
    aa = L.acceleration
    while not out_of_time() and M > 2:
        k = int(rng.integers(1, M - 1))
        mask = rng.random(n) < 0.4
        v = (np.array(S.V[k]) + sigma * va * rng.normal(size=n) * mask).tolist()
        a = (np.array(S.A[k]) + sigma * aa * rng.normal(size=n) * mask).tolist() if use_acc else S.A[k]
        o = (
            (np.array(S.O[k]) + sigma * tolerance * rng.normal(size=n) * mask).tolist()
            if tolerance > 0
            else None
        )
        if S.try_state(k, o, v, a):
            sigma = min(1.5 * sigma, 0.5)
        else:
            sigma = max(0.98 * sigma, 0.005)
    stats = BlendStats(
        stop_duration=stop_T,
        duration=float(sum(S.T)),
        ruckig_calls=seg.calls - calls0,
        sweeps=sweeps,
        compute_s=time.perf_counter() - t0,
    )
    O = np.array(S.O) if tolerance > 0 else np.zeros((M, n))
    return O, np.array(S.V), np.array(S.A), stats


def blend_through_vias(
    limits: RateLimits,
    points,
    *,
    tolerance: float = 0.0,
    max_sweeps: int = 60,
    min_step: float = 1e-3,
    time_budget_s: float = 1.0,
    seed: int = 0,
    max_calls: int | None = None,
    position_limits: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[PiecewisePolynomial, np.ndarray, BlendStats]:
    """Time-optimal jerk-limited motion through every point without stopping at the vias.

    Returns (trajectory, via_times (M,), stats). With ``tolerance`` 0 the trajectory passes
    exactly through every point at ``via_times``; otherwise within ``tolerance`` rad
    (Euclidean, joint space) of each interior point. It is never longer than
    ``stop_at_vias`` with the same limits: the search starts from that chain and only
    accepts improvements. The search stops after ``max_calls`` Ruckig evaluations
    (deterministic), ``time_budget_s`` s (a safety cap) or on convergence.

    Ruckig does not enforce position limits. With ``position_limits`` (lower, upper) (dof,)
    a chain that overshoots them is retried with the via velocities and accelerations scaled
    by 0.75, 0.5, 0.25 and finally 0 (the stop-at-every-via chain); ``stats.via_state_scale``
    records the factor used.
    """
    if tolerance < 0:
        raise TrajectoryError(f"tolerance must be >= 0 rad, got {tolerance}")
    seg = RuckigSegments(limits)
    P = _check_points(points, seg.dof)
    keep = np.concatenate([[True], np.any(np.diff(P, axis=0) != 0, axis=1)])
    P = P[keep]
    if P.shape[0] < 2:
        raise TrajectoryError("all points are equal: nothing to move")
    O, V, A, stats = optimize_via_states(
        seg,
        P,
        tolerance=tolerance,
        max_sweeps=max_sweeps,
        min_step=min_step,
        time_budget_s=time_budget_s,
        seed=seed,
        max_calls=max_calls,
    )
    traj, via_times = _chain(seg, P + O, V, A)
    if position_limits is not None:
        lo, hi = (np.asarray(x, dtype=float) for x in position_limits)
        for factor in (0.75, 0.5, 0.25, 0.0):
            qmin, qmax, _, _ = traj.extrema(0)
            if np.all(qmin >= lo - 1e-9) and np.all(qmax <= hi + 1e-9):
                break
            O = O * factor
            traj, via_times = _chain(seg, P + O, V * factor, A * factor)
            stats.via_state_scale = factor
            stats.duration = traj.duration
    full_times = np.zeros(len(keep))
    full_times[keep] = via_times
    for k in range(1, len(keep)):
        if not keep[k]:
            full_times[k] = full_times[k - 1]
    return traj, full_times, stats
