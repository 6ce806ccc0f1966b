"""All closed-form IK solutions of an arm: dispatch by kinematic structure, single pose and batch.

Supported structures: planar 2R and 3R (SerialChain, all α = 0, d = 0), PUMA-560-type 6R
(SerialChain with the PUMA α pattern) and UR-type 6R (a UR SerialChain, or the UR5 URDF
model whose base and tool frames are calibrated once against the model's own FK).

Frames: target poses are the end-effector pose in the robot's base frame, as ``robot.fk``
returns it (base and tool transforms included).
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass, field

import numpy as np
from motionkit.robots.dh import dh_transform

from .angles import TWO_PI, _copy_range, wrap_to_pi
from .closed_form_common import (
    ELBOW,
    FOLDED,
    OK,
    REASON_TEXT,
    SHOULDER,
    WRIST,
    BatchSolutions,
    NoClosedFormError,
    inv_transform,
    singular_names,
    translation_z,
)
from .closed_form_planar import solve_2r_batch, solve_3r_batch
from .closed_form_puma import solve_puma_batch, solve_puma_one
from .closed_form_ur import solve_ur_batch, solve_ur_one
from .problem import IKSolutions, check_pose, check_poses

# UR5 standard DH (Universal Robots' published parameters), m.
UR5_DH = {"d1": 0.089159, "a2": -0.425, "a3": -0.39225, "d4": 0.10915, "d5": 0.09465, "d6": 0.0823}

_HALF_PI = np.pi / 2
_COPY_TOL = 1e-9  # rad: a copy this close outside a limit is clamped onto it


def _revolute(robot) -> np.ndarray:
    return np.asarray(getattr(robot, "revolute", np.ones(robot.dof, bool)), dtype=bool)


@dataclass
class ClosedFormSolver:
    """A closed-form solver bound to one robot: ``kind`` names the structure.

    ``pre``/``post`` map a robot end-effector pose T to the chain pose ``pre · T · post``;
    ``offset`` (dof,) is subtracted from the chain's joint angles to give robot joint values.
    """

    kind: str
    dof: int
    params: dict
    pre: np.ndarray
    post: np.ndarray
    offset: np.ndarray
    notes: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.has_offset = bool(np.any(self.offset))

    def solve_batch(self, T: np.ndarray, nominal: np.ndarray) -> BatchSolutions:
        """Every branch for robot end-effector poses T (N, 4, 4); one pose takes a scalar path."""
        if T.shape[0] == 1 and self.kind in ("puma", "ur"):
            return self.solve_one(T[0], nominal)
        Tc = self.pre @ T @ self.post
        nom = np.asarray(nominal, dtype=float) + self.offset
        if self.kind == "planar2r":
            out = solve_2r_batch(Tc, (self.params["a1"], self.params["a2"]), nom)
        elif self.kind == "planar3r":
            out = solve_3r_batch(Tc, (self.params["a1"], self.params["a2"], self.params["a3"]), nom)
        elif self.kind == "puma":
            p = self.params
            out = solve_puma_batch(Tc, p["a2"], p["a3"], p["d23"], p["d4"], nom)
        else:
            p = self.params
            out = solve_ur_batch(Tc, p["a2"], p["a3"], p["d4"], p["d5"], p["d6"], nom)
        if self.has_offset:
            out.q = wrap_to_pi(out.q - self.offset)
        return out

    def solve_one(self, T: np.ndarray, nominal: np.ndarray) -> BatchSolutions:
        """One pose (4, 4) of a 6R arm through the scalar ``math`` solver (no numpy per branch)."""
        Tc = self.pre.dot(T).dot(self.post).tolist()  # 2-D dot: ~1 µs, half of the @ on (1, 4, 4)
        p = self.params
        if self.kind == "puma":
            out = solve_puma_one(Tc, p["a2"], p["a3"], p["d23"], p["d4"], float(nominal[3]) + float(self.offset[3]))
        else:
            out = solve_ur_one(Tc, p["a2"], p["a3"], p["d4"], p["d5"], p["d6"],
                               float(nominal[5]) + float(self.offset[5]))
        if self.has_offset:
            out.q = wrap_to_pi(out.q - self.offset)
        return out


def _close(x: float, y: float, tol: float = 1e-12) -> bool:
    return abs(x - y) <= tol


def _rows(robot) -> list:
    return list(robot.joints)


def _planar_solver(robot) -> ClosedFormSolver | None:
    rows = _rows(robot)
    if len(rows) not in (2, 3) or any(j.prismatic or not _close(j.alpha, 0) or not _close(j.d, 0) for j in rows):
        return None
    a = {f"a{i + 1}": float(j.a) for i, j in enumerate(rows)}
    if any(v <= 0 for v in a.values()):
        return None
    if len(rows) == 2 and np.abs(robot.tool[:3, 3]).max() > 1e-12:
        return None  # a 2R tool offset couples position to the unknown heading
    offset = np.array([j.offset for j in rows])
    kind = "planar2r" if len(rows) == 2 else "planar3r"
    notes = ["planar 2R: only the target position is used (the heading is set by the arm)"] if kind == "planar2r" \
        else []
    return ClosedFormSolver(kind, len(rows), a, inv_transform(robot.base), inv_transform(robot.tool), offset, notes)


def _puma_solver(robot) -> ClosedFormSolver | None:
    rows = _rows(robot)
    if len(rows) != 6 or any(j.prismatic for j in rows):
        return None
    al = [j.alpha for j in rows]
    pattern = [_HALF_PI, 0.0, -_HALF_PI, _HALF_PI, -_HALF_PI]
    if not all(_close(x, y) for x, y in zip(al[:5], pattern, strict=True)):
        return None
    if not (_close(rows[0].a, 0) and _close(rows[3].a, 0) and _close(rows[4].a, 0) and _close(rows[4].d, 0)):
        return None
    # d1 commutes with Rz(q1): fold it into the base. Row 6 minus Rz(q6) is constant: fold into the tool.
    pre = inv_transform(robot.base @ translation_z(rows[0].d))
    c6 = dh_transform(0.0, rows[5].d, rows[5].a, rows[5].alpha)
    post = inv_transform(c6 @ robot.tool)
    params = {"a2": rows[1].a, "a3": rows[2].a, "d23": rows[1].d + rows[2].d, "d4": rows[3].d}
    if _close(params["a2"], 0):
        return None
    return ClosedFormSolver("puma", 6, params, pre, post, np.array([j.offset for j in rows]))


def _ur_solver_dh(robot) -> ClosedFormSolver | None:
    rows = _rows(robot)
    if len(rows) != 6 or any(j.prismatic for j in rows):
        return None
    pattern = [_HALF_PI, 0.0, 0.0, _HALF_PI, -_HALF_PI]
    if not all(_close(j.alpha, y) for j, y in zip(rows[:5], pattern, strict=True)):
        return None
    if not all(_close(rows[k].a, 0) for k in (0, 3, 4)) or _close(rows[5].d, 0):
        return None
    pre = inv_transform(robot.base @ translation_z(rows[0].d))
    post = inv_transform(dh_transform(0.0, 0.0, rows[5].a, rows[5].alpha) @ robot.tool)
    params = {"a2": rows[1].a, "a3": rows[2].a, "d4": rows[1].d + rows[2].d + rows[3].d, "d5": rows[4].d,
              "d6": rows[5].d}
    return ClosedFormSolver("ur", 6, params, pre, post, np.array([j.offset for j in rows]))


def _ur_dh_fk(Q: np.ndarray, dh: dict) -> np.ndarray:
    """UR standard-DH forward kinematics (N, 4, 4), frame 0 at the base (d1 included)."""
    table = [(dh["d1"], 0.0, _HALF_PI), (0.0, dh["a2"], 0.0), (0.0, dh["a3"], 0.0),
             (dh["d4"], 0.0, _HALF_PI), (dh["d5"], 0.0, -_HALF_PI), (dh["d6"], 0.0, 0.0)]
    T = np.broadcast_to(np.eye(4), (Q.shape[0], 4, 4))
    for i, (d, a, alpha) in enumerate(table):
        T = T @ dh_transform(Q[:, i], d, a, alpha)
    return T


def _ur_solver_urdf(robot, dh: dict) -> ClosedFormSolver:
    """Calibrate the URDF model's base and tool frames against the UR DH chain.

    The URDF pose is U(q) = B · F_DH(q) · T with B a rotation about the base z axis (the URDF
    base_link differs from the DH frame 0 by a quarter or half turn) and T constant. B is found
    among the four quarter turns, T = (B F(0))⁻¹ U(0), and the pair is verified on random
    configurations against the model's own FK (pinocchio); a mismatch raises NoClosedFormError.
    """
    rng = np.random.default_rng(0)
    Qcheck = rng.uniform(-np.pi, np.pi, size=(8, 6))
    U0 = robot.fk(np.zeros(6))
    Uc = robot.fk_batch(Qcheck)
    Fc = _ur_dh_fk(Qcheck, dh)
    F0 = _ur_dh_fk(np.zeros((1, 6)), dh)[0]
    for k in range(4):
        B = dh_transform(k * _HALF_PI, 0.0, 0.0, 0.0)
        T = inv_transform(B @ F0) @ U0
        if np.abs(B @ Fc @ T - Uc).max() < 1e-8:
            pre = inv_transform(B @ translation_z(dh["d1"]))
            params = {key: dh[key] for key in ("a2", "a3", "d4", "d5", "d6")}
            note = f"UR5 URDF: base = Rz({k}·π/2) · DH frame 0, tool calibrated against the model FK"
            return ClosedFormSolver("ur", 6, params, pre, inv_transform(T), np.zeros(6), [note])
    raise NoClosedFormError(f"{robot.name}: the model does not match the UR5 DH chain under any base rotation")


_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_lock = threading.Lock()


def _build(robot) -> ClosedFormSolver | None:
    if hasattr(robot, "joints") and hasattr(robot, "base"):
        return _planar_solver(robot) or _puma_solver(robot) or _ur_solver_dh(robot)
    if robot.name.lower().startswith("ur5") and robot.dof == 6:
        return _ur_solver_urdf(robot, UR5_DH)
    return None


def closed_form_for(robot) -> ClosedFormSolver:
    """The closed-form solver for ``robot`` (built once per robot object and cached).

    Raises NoClosedFormError when the arm matches none of the supported structures.
    """
    with _lock:
        solver = _cache.get(robot)
    if solver is not None:
        return solver
    solver = _build(robot)
    if solver is None:
        raise NoClosedFormError(
            f"{robot.name}: no closed-form IK for this arm (supported: planar 2R/3R, PUMA-560-type and "
            "UR-type 6R chains); use ik.numeric or ik.nlp")
    with _lock:
        _cache[robot] = solver
    return solver


def has_closed_form(robot) -> bool:
    """True when ``closed_form_for(robot)`` would succeed."""
    try:
        closed_form_for(robot)
    except NoClosedFormError:
        return False
    return True


def solve_ik_analytic_batch(robot, T, nominal=None) -> BatchSolutions:
    """Every closed-form branch for N poses at once, vectorized.

    ``T``: (N, 4, 4) or (4, 4) end-effector poses in the base frame. ``nominal``: (dof,) values
    used for joints a singular pose leaves free (default: ``robot.home``). Returns a
    ``BatchSolutions`` with ``q`` (N, S, dof) wrapped to (-π, π] (limits not applied; see
    ``solve_ik_analytic`` for the 2π copies inside the limits), ``valid``, ``singular``, ``reason``.
    Poses are not checked for rigidity here (speed); pass proper rotation matrices.
    """
    T = np.asarray(T, dtype=float)
    solver = closed_form_for(robot)
    nom = robot.home if nominal is None else np.asarray(nominal, dtype=float)
    if T.shape == (4, 4) and solver.kind in ("puma", "ur"):
        return solver.solve_one(T, nom)  # the scalar path, without the (1, 4, 4) detour
    if T.ndim == 2:
        T = T[None]
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise ValueError(f"expected poses of shape (N, 4, 4), got {T.shape}")
    return solver.solve_batch(T, nom)


def _singular_notes(kind: str, bits: int, q: np.ndarray, nominal: np.ndarray) -> list[str]:
    notes = []
    if bits & WRIST:
        if kind == "puma":
            notes.append(f"wrist aligned (q5 = {q[4]:.3g}): only q4 ± q6 is determined; q4 fixed at {nominal[3]:.6g}")
        else:
            notes.append(f"wrist aligned (q5 = {q[4]:.3g}): q6 is free; fixed at {nominal[5]:.6g}")
    if bits & SHOULDER:
        if kind.startswith("planar"):
            notes.append(f"target at the base: q1 is free; fixed at {nominal[0]:.6g}")
        else:
            notes.append("shoulder singular: the two shoulder branches coincide")
    if bits & ELBOW:
        notes.append(f"{'folded' if bits & FOLDED else 'fully stretched'}: the two elbow branches coincide")
    return notes


def _dedupe(Q: np.ndarray, tol: float = 1e-8) -> list[int]:
    """Indices of the first of every group of coincident rows of Q (k, dof) (wrapped distance ≤ tol)."""
    close = np.abs(wrap_to_pi(Q[:, None, :] - Q[None, :, :])).max(axis=2) <= tol
    # Row i is a duplicate when it is close to an earlier row.
    dup = np.triu(close, k=1).any(axis=0)
    return [int(i) for i in np.flatnonzero(~dup)]


def _branch_copies(Q: np.ndarray, kmin: np.ndarray, kmax: np.ndarray, lim, revolute) -> tuple[np.ndarray, np.ndarray]:
    """Every 2π copy inside the limits of every branch Q (k, dof) at once: (copies (M, dof),
    branch row (M,)), row by row in ``copies_within_limits``' order (the last joint's turn
    varies fastest). ``kmin``/``kmax`` (k, dof) from ``_copy_range``, kmax ≥ kmin everywhere.

    The same values as ``copies_within_limits`` per branch: free-turning joints are wrapped
    when a branch has several copies (a single copy keeps q + 2πk as it is); clipped onto the
    limits within the copy tolerance.
    """
    lo = np.asarray(lim.lower, dtype=float)
    hi = np.asarray(lim.upper, dtype=float)
    free = np.asarray(revolute, dtype=bool) & ~(np.isfinite(lo) & np.isfinite(hi))
    counts = kmax - kmin + 1
    per_row = counts.prod(axis=1)
    row_of = np.repeat(np.arange(Q.shape[0]), per_row)
    first = np.cumsum(per_row) - per_row
    local = np.arange(row_of.shape[0]) - first[row_of]  # copy index within its branch
    # Mixed-radix digits of the copy index: joint j's stride is the product of the later counts.
    stride = np.concatenate([np.cumprod(counts[:, :0:-1], axis=1)[:, ::-1], np.ones((Q.shape[0], 1), int)], axis=1)
    turns = kmin[row_of] + (local[:, None] // stride[row_of]) % counts[row_of]
    base = np.where(free & (per_row > 1)[:, None], wrap_to_pi(Q), Q)
    return np.clip(base[row_of] + TWO_PI * turns, lo, hi), row_of


def solve_ik_analytic(robot, T, *, within_limits: bool = True, nominal=None) -> IKSolutions:
    """All closed-form solutions of one pose ``T`` (4, 4) (base frame, m / rad).

    With ``within_limits`` every 2π copy of every branch that lies inside the joint limits is
    returned (a UR5 joint spanning ±2π gives two copies); branches with no copy inside are
    listed in ``rejected``. Without it, one representative per branch, wrapped to (-π, π].
    Coincident branches (singular poses) are returned once. Unreachable poses give
    ``status == "infeasible"`` with the reason; never an exception for a reachable-or-not pose.
    Raises NoClosedFormError for an arm without a closed form and IKInputError for a bad pose.
    """
    T = check_pose(T)
    solver = closed_form_for(robot)
    nom = np.asarray(robot.home if nominal is None else nominal, dtype=float)
    out = solver.solve_batch(T[None], nom)
    valid = out.valid[0]
    notes = list(solver.notes)
    if not valid.any():
        codes = [c for c in out.reason[0] if c != OK]
        reason = REASON_TEXT[max(set(codes), key=codes.count)]
        return IKSolutions(configurations=np.zeros((0, robot.dof)), status="infeasible", reason=reason, notes=notes)
    idx = [int(i) for i in np.flatnonzero(valid)]
    idx = [idx[k] for k in _dedupe(out.q[0, idx])]
    rejected, names_of = [], []
    lim = robot.limits
    revolute = _revolute(robot)
    Qc = out.q[0, idx]
    # The 2π-copy ranges of every branch in one vectorized pass: (k, dof) turn counts.
    kmin, kmax = _copy_range(Qc, lim.lower, lim.upper, revolute, _COPY_TOL)
    keep = np.ones(len(idx), dtype=bool)
    for row, i in enumerate(idx):
        q = Qc[row]
        bits = int(out.singular[0, i])
        names_of.append(singular_names(bits))
        if bits:
            for note in _singular_notes(solver.kind, bits, q, nom):
                if note not in notes:
                    notes.append(note)
        if within_limits and np.any(kmax[row] < kmin[row]):
            bad = [f"joint {j + 1} = {q[j]:.4f}: no 2π copy inside [{lim.lower[j]:.4f}, {lim.upper[j]:.4f}]"
                   for j in np.flatnonzero(kmax[row] < kmin[row])]
            rejected.append({"branch": out.branches[i], "configuration": q, "reason": "; ".join(bad)})
            keep[row] = False
    rows = np.flatnonzero(keep)
    if within_limits:
        configs, row_of = _branch_copies(Qc[rows], kmin[rows], kmax[rows], lim, revolute)
        row_of = rows[row_of]
    else:
        configs, row_of = Qc, np.arange(len(idx))
    branches = [out.branches[idx[r]] for r in row_of.tolist()]
    singular = [names_of[r] for r in row_of.tolist()]
    if not len(configs):
        return IKSolutions(configurations=np.zeros((0, robot.dof)), status="infeasible",
                           reason="no solution within the joint limits", notes=notes, rejected=rejected)
    return IKSolutions(configurations=configs, branches=branches, singular=singular, notes=notes,
                       rejected=rejected)


def solve_ik_analytic_many(robot, T, *, within_limits: bool = True, nominal=None) -> list[IKSolutions]:
    """``solve_ik_analytic`` for a stack of poses (N, 4, 4): one IKSolutions per pose."""
    T = check_poses(T)
    return [solve_ik_analytic(robot, T[k], within_limits=within_limits, nominal=nominal) for k in range(T.shape[0])]
