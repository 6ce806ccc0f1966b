"""Numeric IK: damped least squares / Levenberg–Marquardt with joint limits and random restarts.

Iteration (error e = [p* − p; log(R* Rᵀ)] in base-frame axes, m and rad; J the geometric
Jacobian [v; ω] in the same axes):  Δq = Jᵀ (J Jᵀ + λ I)⁻¹ e with λ = λ₀ ‖e‖² (Levenberg–
Marquardt damping that vanishes at the solution, so the last steps are Gauss–Newton and
converge quadratically), then q ← clip(q + Δq, limits); joints resting on a stop and pushed
outwards are dropped from the step. A run that stalls (no decrease by ``stall_factor`` over
``stall_window`` iterations) or reaches ``max_iterations`` restarts: first from the seed table
(well-spread configurations, nearest end-effector pose first), then from uniformly random
configurations within the limits (``numpy.random.default_rng(seed)``).

Speed is what decides the success rate under a time limit: the poses that fail at 5 ms are the
ones that need many restarts (near a joint limit or a singularity, up to ~35 restarts on the
Panda). For URDF arms whose joints are all 1-DoF (revolute or prismatic, any axis) a run is one
call of a numba-compiled kernel on a chain table read from the pinocchio model once (checked
against pinocchio when built): ~1 µs per iteration instead of ~25 µs through pinocchio's Python
bindings. Any other ``ArmModel`` runs the same step (compiled) with the pose and Jacobian from
``robot.fk`` / ``robot.jacobian`` (pinocchio for other URDF arms). The clock is checked between
runs and every ``RUN_STEP_BUDGET`` compiled steps, so a result depends on timing only through a
time-out.
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from dataclasses import dataclass, field

import numpy as np
from motionkit.robots.dh import SerialChain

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
RUN_STEP_BUDGET = 64  # compiled steps between two clock checks
RANDOM_START_BLOCK = 16  # random restart configurations drawn at a time
_kin_lock = threading.Lock()


# ---- compiled kernels --------------------------------------------------------------------------
# Plain functions compiled by ``_kernels`` on first use (numba is imported there, so importing this
# module stays light). They call one another through module globals, which ``_kernels`` rebinds to
# the compiled dispatchers before the first call compiles the callers.

RUN_CONVERGED, RUN_ENDED, RUN_PAUSED = 1, 0, 2  # outcomes of one call of the run kernel
KIND_REVOLUTE, KIND_PRISMATIC, KIND_FIXED = 0, 1, 2


def _log3_kernel(R, out):
    """Rotation vector (3,) of R (3, 3) into ``out``; accurate near 0 and near π."""
    w0 = 0.5 * (R[2, 1] - R[1, 2])
    w1 = 0.5 * (R[0, 2] - R[2, 0])
    w2 = 0.5 * (R[1, 0] - R[0, 1])
    s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    if c > -0.99:  # angle below ~172°: w θ / sin θ is well conditioned
        f = 0.0 if s == 0.0 else math.atan2(s, c) / s
        out[0], out[1], out[2] = f * w0, f * w1, f * w2
        return
    # Near π, sin θ carries no direction: (R + Rᵀ)/2 = c I + (1 − c) a aᵀ gives the axis a.
    c = max(c, -1.0)
    theta = math.atan2(s, c)
    i = 0
    if R[1, 1] > R[i, i]:
        i = 1
    if R[2, 2] > R[i, i]:
        i = 2
    a0 = 0.5 * (R[0, i] + R[i, 0])
    a1 = 0.5 * (R[1, i] + R[i, 1])
    a2 = 0.5 * (R[2, i] + R[i, 2])
    if i == 0:
        a0 = R[0, 0] - c
    elif i == 1:
        a1 = R[1, 1] - c
    else:
        a2 = R[2, 2] - c
    na = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    if a0 * w0 + a1 * w1 + a2 * w2 < 0.0:
        na = -na
    f = theta / na
    out[0], out[1], out[2] = f * a0, f * a1, f * a2


def _cholesky_solve(A, b, m, x):
    """Solve A[:m, :m] x = b[:m] (A symmetric positive definite, overwritten by its Cholesky
    factor); False when A is not numerically positive definite."""
    for j in range(m):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if d <= 0.0:
            return False
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, m):
            v = A[i, j]
            for k in range(j):
                v -= A[i, k] * A[j, k]
            A[i, j] = v / d
    for i in range(m):
        v = b[i]
        for k in range(i):
            v -= A[i, k] * x[k]
        x[i] = v / A[i, i]
    for i in range(m - 1, -1, -1):
        v = x[i]
        for k in range(i + 1, m):
            v -= A[k, i] * x[k]
        x[i] = v / A[i, i]
    return True


def _damped_solve(J, e, m, use, lam, A, x, dq):
    """dq (n,) = J_useᵀ (J_use J_useᵀ + λ I)⁻¹ e over the joints with ``use`` (zero elsewhere);
    J (6, n), e (6,), first ``m`` rows. False when the system is not positive definite."""
    n = dq.shape[0]
    for r in range(m):
        for c in range(r + 1):
            v = 0.0
            for j in range(n):
                if use[j]:
                    v += J[r, j] * J[c, j]
            A[r, c] = v
            A[c, r] = v
        A[r, r] += lam
    if not _cholesky_solve(A, e, m, x):
        return False
    for j in range(n):
        v = 0.0
        if use[j]:
            for r in range(m):
                v += J[r, j] * x[r]
        dq[j] = v
    return True


def _damped_step(J, e, m, q, free, lo, hi, lam, max_step, check_pinned, A, x, dq, use):
    """One limited damped-least-squares step on q (n,), in place.

    Joints resting on a limit and pushed further out are clamped: when ``check_pinned`` their
    columns are dropped and the step re-solved so the other joints take over (keeps a run from
    stalling at a stop). The largest joint change is capped at ``max_step`` (rad or m), then q is
    clipped to [lo, hi]. Returns −1 (system not positive definite), 1 (some free joint reached a
    bound: check for pinned joints at the next step) or 0.
    """
    n = q.shape[0]
    n_free = 0
    for j in range(n):
        use[j] = free[j]
        n_free += free[j]
    if not _damped_solve(J, e, m, use, lam, A, x, dq):
        return -1
    if check_pinned:
        n_pinned = 0
        for j in range(n):
            if free[j] and ((q[j] <= lo[j] and dq[j] < 0.0) or (q[j] >= hi[j] and dq[j] > 0.0)):
                use[j] = False
                n_pinned += 1
        if 0 < n_pinned < n_free:
            if not _damped_solve(J, e, m, use, lam, A, x, dq):
                return -1
    big = 0.0
    for j in range(n):
        big = max(big, abs(dq[j]))
    scale = max_step / big if big > max_step else 1.0
    at_limit = 0
    for j in range(n):
        if free[j]:
            v = q[j] + scale * dq[j]
            if v <= lo[j]:
                v = lo[j]
                at_limit = 1
            elif v >= hi[j]:
                v = hi[j]
                at_limit = 1
            q[j] = v
    return at_limit


def _chain_pose_jacobian(q, chain_f, chain_i, Rw, pw, J):
    """Forward kinematics of a chain table and the end-effector Jacobian.

    Row k of the table is pinocchio joint k (row 0 the universe, the last row the end-effector
    frame): ``chain_f[k]`` = placement rotation (9, row-major) and translation (3) in the parent
    frame, unit axis (3) in the joint frame; ``chain_i[k]`` = (parent row, kind, q index, on the
    path to the end effector). Fills the world rotations Rw (rows, 3, 3) and positions pw
    (rows, 3), and J (6, n) = [v; ω] in base axes (columns of joints off the path are zero).
    """
    rows = chain_f.shape[0]
    Rw[0, :, :] = 0.0
    Rw[0, 0, 0] = Rw[0, 1, 1] = Rw[0, 2, 2] = 1.0
    pw[0, :] = 0.0
    for k in range(1, rows):
        par = chain_i[k, 0]
        for r in range(3):
            for c in range(3):
                Rw[k, r, c] = (Rw[par, r, 0] * chain_f[k, c] + Rw[par, r, 1] * chain_f[k, 3 + c]
                               + Rw[par, r, 2] * chain_f[k, 6 + c])
            pw[k, r] = pw[par, r] + (Rw[par, r, 0] * chain_f[k, 9] + Rw[par, r, 1] * chain_f[k, 10]
                                     + Rw[par, r, 2] * chain_f[k, 11])
        kind = chain_i[k, 1]
        if kind == KIND_FIXED:
            continue
        qv = q[chain_i[k, 2]]
        ax, ay, az = chain_f[k, 12], chain_f[k, 13], chain_f[k, 14]
        if kind == KIND_PRISMATIC:
            for r in range(3):
                pw[k, r] += qv * (Rw[k, r, 0] * ax + Rw[k, r, 1] * ay + Rw[k, r, 2] * az)
            continue
        # Rodrigues: Rot(a, q) = I + sin q [a]x + (1 − cos q) [a]x²; Rw ← Rw · Rot.
        s, c1 = math.sin(qv), 1.0 - math.cos(qv)
        m00, m01, m02 = 1.0 - c1 * (ay * ay + az * az), -s * az + c1 * ax * ay, s * ay + c1 * ax * az
        m10, m11, m12 = s * az + c1 * ax * ay, 1.0 - c1 * (ax * ax + az * az), -s * ax + c1 * ay * az
        m20, m21, m22 = -s * ay + c1 * ax * az, s * ax + c1 * ay * az, 1.0 - c1 * (ax * ax + ay * ay)
        for r in range(3):
            a, b, d = Rw[k, r, 0], Rw[k, r, 1], Rw[k, r, 2]
            Rw[k, r, 0] = a * m00 + b * m10 + d * m20
            Rw[k, r, 1] = a * m01 + b * m11 + d * m21
            Rw[k, r, 2] = a * m02 + b * m12 + d * m22
    ee = rows - 1
    J[:, :] = 0.0
    for k in range(1, ee):
        if chain_i[k, 3] == 0:
            continue
        j = chain_i[k, 2]
        ax, ay, az = chain_f[k, 12], chain_f[k, 13], chain_f[k, 14]
        wx = Rw[k, 0, 0] * ax + Rw[k, 0, 1] * ay + Rw[k, 0, 2] * az
        wy = Rw[k, 1, 0] * ax + Rw[k, 1, 1] * ay + Rw[k, 1, 2] * az
        wz = Rw[k, 2, 0] * ax + Rw[k, 2, 1] * ay + Rw[k, 2, 2] * az
        if chain_i[k, 1] == KIND_PRISMATIC:
            J[0, j], J[1, j], J[2, j] = wx, wy, wz
        else:
            rx, ry, rz = pw[ee, 0] - pw[k, 0], pw[ee, 1] - pw[k, 1], pw[ee, 2] - pw[k, 2]
            J[0, j], J[1, j], J[2, j] = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
            J[3, j], J[4, j], J[5, j] = wx, wy, wz


def _lm_run_chain(q, free, lo, hi, chain_f, chain_i, target, fpar, ipar, hist, state, best):
    """Levenberg–Marquardt iterations from q (n,) in place, on a chain table (see
    ``_chain_pose_jacobian``) towards ``target`` (12,) = (R* row-major, p*).

    ``fpar`` = (position tol² m², orientation tol² rad², damping λ₀, max step, stall factor,
    λ floor); ``ipar`` = (error rows m: 3 or 6, max iterations, stall window, step budget of this
    call). ``hist`` (max iterations,) holds the run's squared errors and ``state`` = (iteration of
    the run, at-limit flag, steps taken by this call) carries a paused run over to the next call;
    ``best`` = (position², orientation²) of the best pose seen, updated. Returns RUN_CONVERGED,
    RUN_ENDED (stalled, iteration cap, singular system) or RUN_PAUSED (budget used up).
    """
    n = q.shape[0]
    rows = chain_f.shape[0]
    m, max_iterations, stall_window, budget = ipar[0], ipar[1], ipar[2], ipar[3]
    tol_p2, tol_w2, damping, max_step, stall_factor, lam_floor = fpar[0], fpar[1], fpar[2], fpar[3], fpar[4], fpar[5]
    Rw = np.empty((rows, 3, 3))
    pw = np.empty((rows, 3))
    J = np.empty((6, n))
    e = np.zeros(6)
    Re = np.empty((3, 3))
    A = np.empty((6, 6))
    x = np.empty(6)
    dq = np.empty(n)
    use = np.empty(n, np.bool_)
    w = np.empty(3)
    it = state[0]
    at_limit = state[1]
    steps = 0
    ee = rows - 1
    status = RUN_ENDED
    while it < max_iterations:
        _chain_pose_jacobian(q, chain_f, chain_i, Rw, pw, J)
        e[0], e[1], e[2] = target[9] - pw[ee, 0], target[10] - pw[ee, 1], target[11] - pw[ee, 2]
        ep2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
        ew2 = 0.0
        if m == 6:
            for r in range(3):  # Re = R* Rᵀ
                for c in range(3):
                    Re[r, c] = (target[3 * r] * Rw[ee, c, 0] + target[3 * r + 1] * Rw[ee, c, 1]
                                + target[3 * r + 2] * Rw[ee, c, 2])
            _log3_kernel(Re, w)
            e[3], e[4], e[5] = w[0], w[1], w[2]
            ew2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
        if ep2 + ew2 < best[0] + best[1]:
            best[0], best[1] = ep2, ew2
        if ep2 <= tol_p2 and ew2 <= tol_w2:
            status = RUN_CONVERGED
            break
        if steps >= budget:
            status = RUN_PAUSED
            break
        err2 = ep2 + ew2
        r = _damped_step(J, e, m, q, free, lo, hi, damping * err2 + lam_floor, max_step, at_limit != 0,
                         A, x, dq, use)
        if r < 0:
            break
        at_limit = r
        hist[it] = err2
        it += 1
        steps += 1
        if it > stall_window and err2 > stall_factor * hist[it - 1 - stall_window]:
            break
    state[0], state[1], state[2] = it, at_limit, steps
    return status


_KERNEL_NAMES = ("_log3_kernel", "_cholesky_solve", "_damped_solve", "_damped_step", "_chain_pose_jacobian",
                 "_lm_run_chain")
_compiled = False
_compile_lock = threading.Lock()


def _kernels() -> None:
    """Compile the kernels (or load them from numba's on-disk cache) once, in call order."""
    global _compiled
    if _compiled:  # without the lock: a process forked while another thread held it would hang
        return
    with _compile_lock:
        if _compiled:
            return
        from numba import njit

        g = globals()
        for name in _KERNEL_NAMES:
            g[name] = njit(cache=True, nogil=True)(g[name])
        _compiled = True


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
        lo = np.array(lim.lower, dtype=float)  # own writeable copies: one numba specialization
        hi = np.array(lim.upper, dtype=float)
        fin = np.isfinite(lo) & np.isfinite(hi)
        revolute = np.asarray(getattr(robot, "revolute", np.ones(robot.dof, bool)), dtype=bool)
        return cls(lim, lo, hi, np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi),
                   np.asarray(lim.middle, dtype=float), ~fin & revolute, bool(fin.all()))


def _pin_chain(model, frame_id: int, dof: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The chain table of ``_chain_pose_jacobian`` for a pinocchio model, or None when some joint
    is not a 1-DoF revolute / prismatic joint (the caller then uses pinocchio itself)."""
    if model.nq != dof or model.nv != dof:
        return None
    nj = model.njoints
    chain_f = np.zeros((nj + 1, 15))
    chain_i = np.zeros((nj + 1, 4), dtype=np.int64)
    for k in range(1, nj):
        jm = model.joints[k]
        short = jm.shortname()
        if jm.nq != 1 or jm.nv != 1:
            return None
        if len(short) == 12 and short[:10] == "JointModel" and short[10] in "RP" and short[11] in "XYZ":
            axis = np.eye(3)[ord(short[11]) - ord("X")]
            kind = KIND_PRISMATIC if short[10] == "P" else KIND_REVOLUTE
        elif short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            axis = np.array(jm.extract().axis, dtype=float)
            axis = axis / np.linalg.norm(axis)
            kind = KIND_PRISMATIC if short == "JointModelPrismaticUnaligned" else KIND_REVOLUTE
        else:
            return None
        M = model.jointPlacements[k]
        chain_f[k] = np.concatenate([np.asarray(M.rotation).reshape(9), M.translation, axis])
        chain_i[k] = (int(model.parents[k]), kind, int(jm.idx_q), 0)
    frame = model.frames[frame_id]
    chain_f[nj, :12] = np.concatenate([np.asarray(frame.placement.rotation).reshape(9), frame.placement.translation])
    chain_i[nj] = (int(frame.parentJoint), KIND_FIXED, 0, 0)
    j = int(frame.parentJoint)
    while j > 0:
        chain_i[j, 3] = 1
        j = int(model.parents[j])
    return chain_f, chain_i


def _placement(R: np.ndarray, p) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = R
    M[:3, 3] = p
    return M


def _rot_z(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _dh_chain(robot) -> tuple[np.ndarray, np.ndarray]:
    """The chain table of a standard-DH ``SerialChain`` (``base · A_1 ⋯ A_n · tool``).

    ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`` splits into the joint's motion about (revolute) or
    along (prismatic) the z axis of frame i−1, a fixed part before it (Rz(offset) or Rz(θ) Tz(offset))
    and one after it, which joins the placement of the next row (the tool for the last).
    """
    n = len(robot.joints)
    chain_f = np.zeros((n + 2, 15))
    chain_i = np.zeros((n + 2, 4), dtype=np.int64)
    after = np.asarray(robot.base, dtype=float)
    for i, jt in enumerate(robot.joints):
        if jt.prismatic:
            before = _placement(_rot_z(jt.theta), [0.0, 0.0, jt.offset])
            post = _placement(_rot_x(jt.alpha), [jt.a, 0.0, 0.0])
        else:
            before = _placement(_rot_z(jt.offset), [0.0, 0.0, 0.0])
            post = _placement(_rot_x(jt.alpha), [jt.a, 0.0, 0.0])
            post[2, 3] = jt.d  # Tz(d) Tx(a) Rx(α): the translations add up
        M = after @ before
        chain_f[i + 1] = np.concatenate([M[:3, :3].reshape(9), M[:3, 3], [0.0, 0.0, 1.0]])
        chain_i[i + 1] = (i, KIND_PRISMATIC if jt.prismatic else KIND_REVOLUTE, i, 1)
        after = post
    M = after @ np.asarray(robot.tool, dtype=float)
    chain_f[n + 1, :12] = np.concatenate([M[:3, :3].reshape(9), M[:3, 3]])
    chain_i[n + 1] = (n, KIND_FIXED, 0, 0)
    return chain_f, chain_i


class _Kinematics:
    """End-effector pose and Jacobian of one robot: a compiled chain table for URDF arms whose
    joints are all 1-DoF and for DH chains (checked once against the robot's own FK and
    Jacobian; a DH table is rebuilt when ``base``, ``tool`` or ``joints`` is replaced),
    pinocchio for other URDF arms, ``robot.fk`` / ``robot.jacobian`` for any other ``ArmModel``."""

    def __init__(self, robot) -> None:
        self.robot = robot
        self._limits: _LimitArrays | None = None
        self.pin = None
        self._chain = None
        self._dh_source = None
        if isinstance(robot, SerialChain):
            self._build_dh_chain()
        elif hasattr(robot, "pin_model") and hasattr(robot, "ee_frame_id"):
            import pinocchio as pin

            self.pin = pin
            self.model = robot.pin_model
            self.data = self.model.createData()
            self.fid = int(robot.ee_frame_id)
            self.frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            chain = _pin_chain(self.model, self.fid, robot.dof)
            if chain is not None and self._chain_matches(chain):
                self._chain = chain

    def _build_dh_chain(self) -> None:
        r = self.robot
        self._dh_source = (r.joints, np.array(r.base, dtype=float), np.array(r.tool, dtype=float))
        chain = _dh_chain(r)
        self._chain = chain if self._chain_matches(chain) else None

    @property
    def chain(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(chain_f, chain_i) of the compiled kinematics, or None (pose_and_jacobian is used)."""
        src = self._dh_source
        if src is not None:
            r = self.robot
            if not (r.joints is src[0] and np.array_equal(r.base, src[1]) and np.array_equal(r.tool, src[2])):
                self._build_dh_chain()
        return self._chain

    def _chain_matches(self, chain) -> bool:
        """The chain table reproduces the robot's own pose and Jacobian (pinocchio, or the DH
        walk) at a fixed configuration: a guard against a model the table misreads."""
        _kernels()
        chain_f, chain_i = chain
        q = np.linspace(-0.9, 1.1, self.robot.dof)
        Rw, pw, J = np.empty((chain_f.shape[0], 3, 3)), np.empty((chain_f.shape[0], 3)), np.empty((6, self.robot.dof))
        _chain_pose_jacobian(q, chain_f, chain_i, Rw, pw, J)
        R, p, Jp = self.pose_and_jacobian(q)
        return bool(np.allclose(Rw[-1], R, atol=1e-12) and np.allclose(pw[-1], p, atol=1e-12)
                    and np.allclose(J, Jp, atol=1e-12))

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


def _python_run(kin: _Kinematics, q, free, lo, hi, target, fpar, ipar, hist, state, best) -> int:
    """``_lm_run_chain`` with the pose and Jacobian from ``kin.pose_and_jacobian`` (any model)."""
    m, max_iterations, stall_window, budget = (int(v) for v in ipar)
    tol_p2, tol_w2, damping, max_step, stall_factor, lam_floor = (float(v) for v in fpar)
    Rt, pt = target[:9].reshape(3, 3), target[9:]
    n = q.shape[0]
    e, w = np.zeros(6), np.empty(3)
    A, x, dq, use = np.empty((6, 6)), np.empty(6), np.empty(n), np.empty(n, dtype=bool)
    it, at_limit, steps = int(state[0]), int(state[1]), 0
    status = RUN_ENDED
    while it < max_iterations:
        R, p, Jfull = kin.pose_and_jacobian(q)
        e[:3] = pt - p
        ep2 = float(e[:3] @ e[:3])
        ew2 = 0.0
        if m == 6:
            _log3_kernel(np.ascontiguousarray(Rt @ np.transpose(R)), w)
            e[3:] = w
            ew2 = float(w @ w)
        if ep2 + ew2 < best[0] + best[1]:
            best[0], best[1] = ep2, ew2
        if ep2 <= tol_p2 and ew2 <= tol_w2:
            status = RUN_CONVERGED
            break
        if steps >= budget:
            status = RUN_PAUSED
            break
        err2 = ep2 + ew2
        r = _damped_step(np.ascontiguousarray(Jfull, dtype=float), e, m, q, free, lo, hi,
                         damping * err2 + lam_floor, max_step, at_limit != 0, A, x, dq, use)
        if r < 0:
            break
        at_limit = r
        hist[it] = err2
        it += 1
        steps += 1
        if it > stall_window and err2 > stall_factor * hist[it - 1 - stall_window]:
            break
    state[0], state[1], state[2] = it, at_limit, steps
    return status


SEED_TABLE_SIZE = 8192  # restart table size (scrambled Sobol, fixed seed): ~0.1 ms to rank, ~1 MB
SEED_TABLE_TRIES = 32  # restarts taken from the table (nearest poses first) before random ones
# m per rad when ranking table poses: the orientation part weighs like the arm's ~1 m reach.
SEED_TABLE_ANGLE_WEIGHT = 0.5


def sobol_unit_points(dof: int, n: int, seed: int) -> np.ndarray:
    """``qmc.Sobol(d=dof, scramble=True, seed=seed).random(n)``: (n, dof) points in [0, 1).

    Cached on disk (``$MOTIONKIT_CACHE_DIR`` or ``~/.cache/motionkit``, ``seed_tables/``, keyed by
    the arguments and the scipy and numpy versions, which fix the points): importing
    ``scipy.stats`` costs 0.5-1 s per process, inside the first IK call's time limit. An entry
    that cannot be read or has the wrong shape is recomputed; an unwritable cache is skipped."""
    import os
    import tempfile

    import scipy

    from .._cover_cache import cache_dir

    path = cache_dir() / "seed_tables" / f"sobol_d{dof}_n{n}_s{seed}_scipy{scipy.__version__}_np{np.__version__}.npy"
    try:
        u = np.load(path, allow_pickle=False)
        if u.shape == (n, dof) and u.dtype == np.float64:
            return u
    except (OSError, ValueError):
        pass
    from scipy.stats import qmc

    u = qmc.Sobol(d=dof, scramble=True, seed=seed).random(n)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.save(f, u, allow_pickle=False)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only home: the points are still right, only recomputed next time
    return u


class _SeedTable:
    """A fixed, well-spread set of configurations with their end-effector poses.

    Restarts begin at the table entries whose pose is nearest the target (position distance
    plus ``SEED_TABLE_ANGLE_WEIGHT`` × chordal rotation distance), which converge far more
    often than uniform random starts for poses near the joint limits. Built once per robot.
    """

    def __init__(self, robot, lo: np.ndarray, hi: np.ndarray) -> None:
        self.source = robot.limits
        u = sobol_unit_points(robot.dof, SEED_TABLE_SIZE, 7)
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


_CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}


def _distinct(q: np.ndarray, found: list[np.ndarray], tol: float) -> bool:
    return all(np.abs(q - f).max() > tol for f in found)


def solve_ik_numeric(robot, T, *, q0=None, seed: int = 0, time_limit: float = 0.05, num_solutions: int = 1,
                     max_restarts: int = 1000, max_iterations: int = 60, position_tol: float = 1e-6,
                     orientation_tol: float = 1e-6, position_only: bool = False, damping: float = 0.1,
                     max_step: float = 1.0, distinct_tol: float = 1e-3, stall_window: int = 8,
                     stall_factor: float = 0.5, patience: int = 20,
                     locked: dict[int, float] | None = None, seed_table: bool = True,
                     clock: str = "wall") -> NumericSolutions:
    """Find up to ``num_solutions`` distinct configurations reaching pose ``T`` (4, 4).

    ``q0`` (dof,): the first start (default: mid-range of the limits).
    ``time_limit`` (s) bounds the whole search; ``position_tol`` (m) and ``orientation_tol``
    (rad, angle of the residual rotation) define success. ``damping`` λ₀ (λ = λ₀‖e‖²),
    ``max_step`` (rad) caps the largest joint change per iteration. ``locked`` {joint index:
    value} fixes joints (their Jacobian columns are dropped), e.g. to sweep the redundant joint
    of a 7-DoF arm. Solutions differing by less than ``distinct_tol`` (rad, max over joints)
    count once; the search for more stops after ``patience`` converged runs in a row found
    nothing new (the arm may have fewer solutions than asked). With ``seed_table`` the first
    restarts start from a fixed, well-spread table of configurations (built once per robot),
    nearest target pose first; later ones are uniformly random. ``clock`` says what
    ``time_limit`` measures: ``"wall"`` (elapsed time) or ``"cpu"`` (CPU time of the calling
    thread: on a loaded machine the time the thread waits descheduled does not count, so the
    answer does not depend on the load).
    """
    if clock not in _CLOCKS:
        raise ValueError(f"clock must be one of {sorted(_CLOCKS)}, got {clock!r}")
    T = check_pose(T)
    n = robot.dof
    kin = _kinematics(robot)
    _kernels()
    lim = kin.limits()
    lo, hi, span_lo, span_hi = lim.lo, lim.hi, lim.span_lo, lim.span_hi
    rng = None  # built at the first random restart (default_rng costs ~10 µs; most solves need none)
    locked = dict(locked or {})
    free = np.ones(n, dtype=bool)
    for j in locked:
        if not 0 <= j < n:
            raise ValueError(f"locked joint index {j} outside 0 … {n - 1}")
        free[j] = False
    q = lim.middle.copy() if q0 is None else np.asarray(q0, dtype=float).reshape(n).copy()
    for j, v in locked.items():
        q[j] = v
    q = np.minimum(np.maximum(q, lo), hi)
    Rt, pt = T[:3, :3].copy(), T[:3, 3].copy()
    target = np.concatenate([Rt.reshape(9), pt])
    fpar = np.array([position_tol**2, orientation_tol**2, damping, max_step, stall_factor, LAMBDA_FLOOR])
    # Compiled runs check the clock every RUN_STEP_BUDGET steps (~0.1 ms); the Python fallback
    # (~20 µs per step) after every step.
    chain = kin.chain
    budget = RUN_STEP_BUDGET if chain is not None else 1
    ipar = np.array([3 if position_only else 6, max_iterations, stall_window, budget], dtype=np.int64)
    hist = np.empty(max(int(max_iterations), 1))
    state = np.zeros(3, dtype=np.int64)
    best2 = np.full(2, np.inf)
    if chain is not None:
        chain_f, chain_i = chain

        def run(q):
            return _lm_run_chain(q, free, lo, hi, chain_f, chain_i, target, fpar, ipar, hist, state, best2)
    else:

        def run(q):
            return _python_run(kin, q, free, lo, hi, target, fpar, ipar, hist, state, best2)

    found: list[np.ndarray] = []
    iterations = restarts = 0
    use_table = seed_table and lim.finite
    if use_table:
        _seed_table(robot, lo, hi)  # built once per robot, before the clock starts
    now = _CLOCKS[clock]
    deadline = now() + time_limit
    timed_out = False
    repeats = 0
    table_seeds = None
    span_width = span_hi - span_lo
    random_starts, drawn = np.empty((0, n)), 0
    while True:
        state[0], state[1] = 0, 1  # a start may lie on a bound: check for pinned joints at the first step
        while True:
            status = run(q)
            iterations += int(state[2])
            if status != RUN_PAUSED or now() > deadline:
                break
        if status == RUN_CONVERGED:
            if _distinct(q, found, distinct_tol):
                found.append(q.copy())
                repeats = 0
            else:
                repeats += 1
                if repeats >= patience:
                    break
        if len(found) >= num_solutions:
            break
        if now() > deadline:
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
            if drawn >= random_starts.shape[0]:
                # Blocks of uniform starts: the same numbers as one rng.uniform(lo, hi) per start
                # (same stream, same arithmetic), ~10x cheaper than that call with array bounds.
                random_starts = span_lo + span_width * rng.random((RANDOM_START_BLOCK, n))
                drawn = 0
            q = random_starts[drawn].copy()
            drawn += 1
        for j, v in locked.items():
            q[j] = v
    Q = np.array(found).reshape(-1, n)
    if lim.unbounded.any():
        # Free-turning joints may wander off by turns; report them in (-π, π].
        Q = np.where(lim.unbounded, wrap_to_pi(Q), Q)
    best = (math.sqrt(best2[0]), math.sqrt(best2[1]))
    return NumericSolutions(configurations=Q, iterations=iterations, restarts=restarts, timed_out=timed_out,
                            best_error=best)
