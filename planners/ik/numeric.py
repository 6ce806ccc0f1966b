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


class _Kinematics:
    """End-effector pose and Jacobian of one robot (pinocchio directly for URDF arms)."""

    def __init__(self, robot) -> None:
        self.robot = robot
        self.pin = None
        if hasattr(robot, "pin_model") and hasattr(robot, "ee_frame_id"):
            import pinocchio as pin

            self.pin = pin
            self.model = robot.pin_model
            self.data = self.model.createData()
            self.fid = int(robot.ee_frame_id)
            self.frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(R (3, 3), p (3,), J (6, dof)) of the end-effector at ``q``; J = [v; ω] in base axes."""
        if self.pin is not None:
            pin = self.pin
            pin.computeJointJacobians(self.model, self.data, q)  # runs the FK too
            M = pin.updateFramePlacement(self.model, self.data, self.fid)
            return M.rotation, M.translation, pin.getFrameJacobian(self.model, self.data, self.fid, self.frame)
        T = self.robot.fk(q)
        return T[:3, :3], T[:3, 3], self.robot.jacobian(q)


_kin_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_kin_lock = threading.Lock()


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
                     locked: dict[int, float] | None = None) -> NumericSolutions:
    """Find up to ``num_solutions`` distinct configurations reaching pose ``T`` (4, 4).

    ``q0`` (dof,): the first start (default: mid-range of the limits); later starts are random.
    ``time_limit`` (s) bounds the whole search; ``position_tol`` (m) and ``orientation_tol``
    (rad, angle of the residual rotation) define success. ``damping`` λ₀ (λ = λ₀‖e‖²),
    ``max_step`` (rad) caps the largest joint change per iteration. ``locked`` {joint index:
    value} fixes joints (their Jacobian columns are dropped), e.g. to sweep the redundant joint
    of a 7-DoF arm. Solutions differing by less than ``distinct_tol`` (rad, max over joints)
    count once; the search for more stops after ``patience`` converged runs in a row found
    nothing new (the arm may have fewer solutions than asked).
    """
    from scipy.linalg.lapack import dposv  # LAPACK Cholesky solve: ~1 µs for 6x6, numpy's solve ~4 µs

    T = check_pose(T)
    n = robot.dof
    lo = np.asarray(robot.limits.lower, dtype=float)
    hi = np.asarray(robot.limits.upper, dtype=float)
    span_lo = np.where(np.isfinite(lo), lo, -np.pi)
    span_hi = np.where(np.isfinite(hi), hi, np.pi)
    rng = np.random.default_rng(seed)
    locked = dict(locked or {})
    free = np.ones(n, dtype=bool)
    for j in locked:
        if not 0 <= j < n:
            raise ValueError(f"locked joint index {j} outside 0 … {n - 1}")
        free[j] = False
    free_idx = np.flatnonzero(free)
    all_free = bool(free.all())
    lof, hif = lo[free_idx], hi[free_idx]
    q = robot.limits.middle.copy() if q0 is None else np.asarray(q0, dtype=float).reshape(n).copy()
    for j, v in locked.items():
        q[j] = v
    q = np.clip(q, lo, hi)
    kin = _kinematics(robot)
    pose_and_jacobian = kin.pose_and_jacobian
    log3 = kin.pin.log3 if kin.pin is not None else _log3
    Rt, pt = T[:3, :3].copy(), T[:3, 3].copy()
    m = 3 if position_only else 6
    diag = slice(None, None, m + 1)
    e = np.empty(m)
    found: list[np.ndarray] = []
    iterations = restarts = 0
    best = (np.inf, np.inf)
    clock = time.perf_counter
    deadline = clock() + time_limit
    timed_out = False
    repeats = 0
    while True:
        history: list[float] = []
        converged = False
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
            pinned = ((qf <= lof) & (dq < 0)) | ((qf >= hif) & (dq > 0))
            if pinned.any() and not pinned.all():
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
            if all_free:
                q = np.minimum(np.maximum(q + dq, lo), hi)
            else:
                q[free_idx] = np.minimum(np.maximum(qf + dq, lof), hif)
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
        q = rng.uniform(span_lo, span_hi)
        for j, v in locked.items():
            q[j] = v
    Q = np.array(found).reshape(-1, n)
    # Free-turning joints may wander off by turns; report them in (-π, π].
    revolute = np.asarray(getattr(robot, "revolute", np.ones(n, bool)), dtype=bool)
    unbounded = ~(np.isfinite(lo) & np.isfinite(hi)) & revolute
    Q = np.where(unbounded, wrap_to_pi(Q), Q)
    return NumericSolutions(configurations=Q, iterations=iterations, restarts=restarts, timed_out=timed_out,
                            best_error=best)
