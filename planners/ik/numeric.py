"""Numeric IK: damped least squares / Levenberg–Marquardt with joint limits and random restarts.

Iteration (error e = [p* − p; log(R* Rᵀ)] in base-frame axes, m and rad; J the geometric
Jacobian [v; ω] in the same axes):  Δq = Jᵀ (J Jᵀ + λ I)⁻¹ e with λ = λ₀ ‖e‖² (Levenberg–
Marquardt damping that vanishes at the solution, so the last steps are Gauss–Newton and
converge quadratically), then q ← clip(q + Δq, limits). A run that stalls (no decrease by
``stall_factor`` over ``stall_window`` iterations) or reaches ``max_iterations`` restarts from a
uniformly random configuration within the limits (``numpy.random.default_rng(seed)``).

For URDF arms (``UrdfArm``) pinocchio is called directly (``computeJointJacobians``,
``updateFramePlacement``, ``getFrameJacobian``) on a private data object; any other
``ArmModel`` goes through ``robot.fk`` / ``robot.jacobian``.
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from dataclasses import dataclass, field

import numpy as np

from .angles import wrap_to_pi
from .problem import check_pose


@dataclass
class NumericSolutions:
    """Outcome of ``solve_ik_numeric``.

    ``configurations``: (k, dof) distinct solutions reaching the tolerance (k may be 0);
    ``iterations``: total iterations over all runs; ``restarts``: runs started after the first;
    ``timed_out``: the time limit ended the search; ``best_error``: (position m, orientation
    rad) of the best configuration seen (useful when k = 0).
    """

    configurations: np.ndarray
    iterations: int = 0
    restarts: int = 0
    timed_out: bool = False
    best_error: tuple[float, float] = (np.inf, np.inf)
    notes: list[str] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.configurations.shape[0] > 0


LAMBDA_FLOOR = 1e-12
_kin_lock = threading.Lock()


def _log3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of R (3, 3); accurate near 0, handles angles near π."""
    w = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = np.linalg.norm(w)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    angle = np.arctan2(s, c)
    if s < 1e-12:
        if c > 0:
            return w
        M = 0.5 * (R + np.eye(3))
        axis = M[:, int(np.argmax(np.diag(M)))]
        return np.pi * axis / np.linalg.norm(axis)
    return w * (angle / s)


@dataclass(frozen=True)
class _LimitArrays:
    """Per-robot constants derived from the joint limits (dof,) each; ``finite``: all bounded."""

    source: object
    lo: np.ndarray
    hi: np.ndarray
    span_lo: np.ndarray
    span_hi: np.ndarray
    middle: np.ndarray
    unbounded: np.ndarray
    finite: bool

    @classmethod
    def of(cls, robot) -> _LimitArrays:
        lim = robot.limits
        lo = np.asarray(lim.lower, dtype=float)
        hi = np.asarray(lim.upper, dtype=float)
        fin = np.isfinite(lo) & np.isfinite(hi)
        revolute = np.asarray(getattr(robot, "revolute", np.ones(robot.dof, bool)), dtype=bool)
        return cls(lim, lo, hi, np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi),
                   np.asarray(lim.middle, dtype=float), ~fin & revolute, bool(fin.all()))


class _Kinematics:
    """End-effector pose and Jacobian of one robot (pinocchio directly for URDF arms)."""

    def __init__(self, robot) -> None:
        self.robot = robot
        self._limits: _LimitArrays | None = None
        self.pin = None
        if hasattr(robot, "pin_model") and hasattr(robot, "ee_frame_id"):
            import pinocchio as pin

            self.pin = pin
            self.model = robot.pin_model
            self.data = self.model.createData()
            self.fid = int(robot.ee_frame_id)
            self.frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def limits(self) -> _LimitArrays:
        """The limit constants, rebuilt if ``robot.limits`` was replaced."""
        cur = self._limits
        if cur is None or cur.source is not self.robot.limits:
            cur = self._limits = _LimitArrays.of(self.robot)
        return cur

    def pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(R (3, 3), p (3,), J (6, dof)) of the end-effector at ``q``; J = [v; ω] in base axes."""
        if self.pin is not None:
            pin = self.pin
            pin.computeJointJacobians(self.model, self.data, q)  # runs the FK too
            M = pin.updateFramePlacement(self.model, self.data, self.fid)
            return M.rotation, M.translation, pin.getFrameJacobian(self.model, self.data, self.fid, self.frame)
        T = self.robot.fk(q)
        return T[:3, :3], T[:3, 3], self.robot.jacobian(q)


SEED_TABLE_SIZE = 8192  # restart table size (scrambled Sobol, fixed seed): ~0.1 ms to rank, ~1 MB
SEED_TABLE_TRIES = 32  # restarts taken from the table (nearest poses first) before random ones
# m per rad when ranking table poses: the orientation part weighs like the arm's ~1 m reach.
SEED_TABLE_ANGLE_WEIGHT = 0.5


class _SeedTable:
    """A fixed, well-spread set of configurations with their end-effector poses.

    Restarts begin at the table entries whose pose is nearest the target (position distance
    plus ``SEED_TABLE_ANGLE_WEIGHT`` × chordal rotation distance), which converge far more
    often than uniform random starts for poses near the joint limits. Built once per robot.
    """

    def __init__(self, robot, lo: np.ndarray, hi: np.ndarray) -> None:
        from scipy.stats import qmc

        self.source = robot.limits
        u = qmc.Sobol(d=robot.dof, scramble=True, seed=7).random(SEED_TABLE_SIZE)
        self.Q = lo + u * (hi - lo)
        T = robot.fk_batch(self.Q)
        # Features f = (p, w·vec R): ‖f − f*‖² = ‖p − p*‖² + w²‖R − R*‖_F², so a ranking costs one
        # (K, 12) matrix-vector product with the precomputed ‖f‖² (the constant ‖f*‖² is dropped).
        self.F = np.concatenate([T[:, :3, 3], SEED_TABLE_ANGLE_WEIGHT * T[:, :3, :3].reshape(-1, 9)], axis=1)
        self.F_sq = np.einsum("ij,ij->i", self.F, self.F)
        self.p_sq = np.einsum("ij,ij->i", self.F[:, :3], self.F[:, :3])

    def nearest(self, Rt: np.ndarray, pt: np.ndarray, k: int, position_only: bool) -> np.ndarray:
        """(k, dof) table configurations ranked by pose distance to (Rt (3, 3), pt (3,))."""
        if position_only:
            score = self.p_sq - 2.0 * (self.F[:, :3] @ pt)
        else:
            ft = np.concatenate([pt, SEED_TABLE_ANGLE_WEIGHT * Rt.reshape(9)])
            score = self.F_sq - 2.0 * (self.F @ ft)
        k = min(k, score.shape[0])
        idx = np.argpartition(score, k - 1)[:k]
        return self.Q[idx[np.argsort(score[idx])]]


_table_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _seed_table(robot, lo: np.ndarray, hi: np.ndarray) -> _SeedTable:
    """The seed table of ``robot`` (built once; rebuilt if ``robot.limits`` was replaced)."""
    with _kin_lock:
        t = _table_cache.get(robot)
    if t is None or t.source is not robot.limits:
        t = _SeedTable(robot, lo, hi)
        with _kin_lock:
            _table_cache[robot] = t
    return t


_kin_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _kinematics(robot) -> _Kinematics:
    """The kinematics helper of ``robot``, built once per robot object."""
    with _kin_lock:
        k = _kin_cache.get(robot)
        if k is None:
            k = _Kinematics(robot)
            _kin_cache[robot] = k
    return k


def _distinct(q: np.ndarray, found: list[np.ndarray], tol: float) -> bool:
    return all(np.abs(q - f).max() > tol for f in found)


def solve_ik_numeric(robot, T, *, q0=None, seed: int = 0, time_limit: float = 0.05, num_solutions: int = 1,
                     max_restarts: int = 1000, max_iterations: int = 60, position_tol: float = 1e-6,
                     orientation_tol: float = 1e-6, position_only: bool = False, damping: float = 0.1,
                     max_step: float = 1.0, distinct_tol: float = 1e-3, stall_window: int = 8,
                     stall_factor: float = 0.5, patience: int = 20,
                     locked: dict[int, float] | None = None, seed_table: bool = True) -> NumericSolutions:
    """Find up to ``num_solutions`` distinct configurations reaching pose ``T`` (4, 4).

    ``q0`` (dof,): the first start (default: mid-range of the limits); later starts are random.
    ``time_limit`` (s) bounds the whole search; ``position_tol`` (m) and ``orientation_tol``
    (rad, angle of the residual rotation) define success. ``damping`` λ₀ (λ = λ₀‖e‖²),
    ``max_step`` (rad) caps the largest joint change per iteration. ``locked`` {joint index:
    value} fixes joints (their Jacobian columns are dropped), e.g. to sweep the redundant joint
    of a 7-DoF arm. Solutions differing by less than ``distinct_tol`` (rad, max over joints)
    count once; the search for more stops after ``patience`` converged runs in a row found
    nothing new (the arm may have fewer solutions than asked). With ``seed_table`` the first
    restarts start from a fixed, well-spread table of configurations (built once per robot),
    nearest target pose first; later ones are uniformly random.
    """
    from scipy.linalg.lapack import dposv  # LAPACK Cholesky solve: ~1 µs for 6x6, numpy's solve ~4 µs

    T = check_pose(T)
    n = robot.dof
    kin = _kinematics(robot)
    lim = kin.limits()
    lo, hi, span_lo, span_hi = lim.lo, lim.hi, lim.span_lo, lim.span_hi
    rng = None  # built at the first random restart (default_rng costs ~10 µs; most solves need none)
    locked = dict(locked or {})
    free = np.ones(n, dtype=bool)
    for j in locked:
        if not 0 <= j < n:
            raise ValueError(f"locked joint index {j} outside 0 … {n - 1}")
        free[j] = False
    all_free = not locked
    free_idx = np.flatnonzero(free)
    lof, hif = lo[free_idx], hi[free_idx]
    q = lim.middle.copy() if q0 is None else np.asarray(q0, dtype=float).reshape(n).copy()
    for j, v in locked.items():
        q[j] = v
    q = np.minimum(np.maximum(q, lo), hi)
    pose_and_jacobian = kin.pose_and_jacobian
    log3 = kin.pin.log3 if kin.pin is not None else _log3
    Rt, pt = T[:3, :3].copy(), T[:3, 3].copy()
    m = 3 if position_only else 6
    diag = slice(None, None, m + 1)
    e = np.empty(m)
    found: list[np.ndarray] = []
    iterations = restarts = 0
    best = (np.inf, np.inf)
    use_table = seed_table and lim.finite
    if use_table:
        _seed_table(robot, lo, hi)  # built once per robot, before the clock starts
    clock = time.perf_counter
    deadline = clock() + time_limit
    timed_out = False
    repeats = 0
    table_seeds = None
    while True:
        history: list[float] = []
        converged = False
        at_limit = True  # a start may lie on a bound: check for pinned joints at the first step
        for _ in range(max_iterations):
            R, p, Jfull = pose_and_jacobian(q)
            e[:3] = pt - p
            ep2 = float(e[:3] @ e[:3])
            if position_only:
                ew2 = 0.0
            else:
                e[3:] = log3(Rt @ R.T)
                ew2 = float(e[3:] @ e[3:])
            if ep2 + ew2 < best[0] ** 2 + best[1] ** 2:
                best = (math.sqrt(ep2), math.sqrt(ew2))
            if ep2 <= position_tol**2 and ew2 <= orientation_tol**2:
                converged = True
                break
            J = Jfull[:m]
            if not all_free:
                J = J[:, free_idx]
            err2 = ep2 + ew2
            lam = damping * err2 + LAMBDA_FLOOR
            A = J @ J.T
            A.flat[diag] += lam
            _, x, info = dposv(A, e)
            if info != 0:
                break
            dq = J.T @ x
            qf = q if all_free else q[free_idx]
            # Joints resting on a limit and pushed further out are clamped: drop their columns and
            # re-solve so the other joints take over (keeps a run from stalling at a stop).
            pinned = (((qf <= lof) & (dq < 0)) | ((qf >= hif) & (dq > 0))) if at_limit else None
            if pinned is not None and pinned.any() and not pinned.all():
                keep = ~pinned
                Jk = J[:, keep]
                A = Jk @ Jk.T
                A.flat[diag] += lam
                _, x, info = dposv(A, e)
                if info != 0:
                    break
                dq = np.zeros_like(dq)
                dq[keep] = Jk.T @ x
            big = np.abs(dq).max()
            if big > max_step:
                dq *= max_step / big
            qn = qf + dq
            # Clip only when a joint reaches a bound; then the next step checks for pinned joints.
            at_limit = bool((qn <= lof).any() or (qn >= hif).any())
            if at_limit:
                qn = np.minimum(np.maximum(qn, lof), hif)
            if all_free:
                q = qn
            else:
                q[free_idx] = qn
            iterations += 1
            history.append(err2)
            if len(history) > stall_window and err2 > stall_factor * history[-1 - stall_window]:
                break
            if clock() > deadline:
                break
        if converged:
            if _distinct(q, found, distinct_tol):
                found.append(q.copy())
                repeats = 0
            else:
                repeats += 1
                if repeats >= patience:
                    break
        if len(found) >= num_solutions:
            break
        if clock() > deadline:
            timed_out = True
            break
        if restarts >= max_restarts:
            break
        restarts += 1
        if table_seeds is None and use_table:
            table_seeds = _seed_table(robot, lo, hi).nearest(Rt, pt, SEED_TABLE_TRIES, position_only)
        if table_seeds is not None and restarts <= table_seeds.shape[0]:
            q = table_seeds[restarts - 1].copy()
        else:
            if rng is None:
                rng = np.random.default_rng(seed)
            q = rng.uniform(span_lo, span_hi)
        for j, v in locked.items():
            q[j] = v
    Q = np.array(found).reshape(-1, n)
    if lim.unbounded.any():
        # Free-turning joints may wander off by turns; report them in (-π, π].
        Q = np.where(lim.unbounded, wrap_to_pi(Q), Q)
    return NumericSolutions(configurations=Q, iterations=iterations, restarts=restarts, timed_out=timed_out,
                            best_error=best)
