"""Serial chains from standard Denavit–Hartenberg tables.

Convention (standard / distal DH, Craig's "classic" form as used by Corke's toolbox):
link i's transform is ``A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``. For a revolute
joint θ_i = q_i + offset_i and d_i is fixed; for a prismatic joint d_i = q_i + offset_i and
θ_i is fixed. Frame i is attached at the distal end of link i; frame 0 is the base.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from math import cos, sin

import numpy as np

from .geometry import CollisionGeometry
from .limits import JointLimits
from .model import ArmModel


@dataclass(frozen=True)
class DHJoint:
    """One row of a standard DH table. Lengths in m, angles in rad."""

    a: float = 0.0
    alpha: float = 0.0
    d: float = 0.0
    theta: float = 0.0
    offset: float = 0.0
    prismatic: bool = False
    name: str = ""


_IDENTITY = np.eye(4)


def dh_transform(theta, d, a: float, alpha: float) -> np.ndarray:
    """Standard DH transforms Rz(θ)·Tz(d)·Tx(a)·Rx(α) -> (..., 4, 4); ``theta`` and ``d`` broadcast."""
    theta, d = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(d, dtype=float))
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    A = np.zeros(theta.shape + (4, 4))
    A[..., 0, 0] = ct
    A[..., 0, 1] = -st * ca
    A[..., 0, 2] = st * sa
    A[..., 0, 3] = a * ct
    A[..., 1, 0] = st
    A[..., 1, 1] = ct * ca
    A[..., 1, 2] = -ct * sa
    A[..., 1, 3] = a * st
    A[..., 2, 1] = sa
    A[..., 2, 2] = ca
    A[..., 2, 3] = d
    A[..., 3, 3] = 1.0
    return A


@dataclass(eq=False, repr=False)
class SerialChain(ArmModel):
    """An arm defined by a standard DH table, with optional fixed base and tool transforms.

    The end-effector pose is ``base · A_1 ⋯ A_n · tool``. ``link_poses`` returns the n+1
    frames ``base · A_1 ⋯ A_i`` (i = 0 … n), the tool excluded.
    """

    name: str
    joints: tuple[DHJoint, ...]
    limits: JointLimits
    home: np.ndarray
    geometries: tuple[CollisionGeometry, ...] = ()
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    ee_frame: str = "tool"
    allowed_collisions: frozenset = frozenset()
    planar: bool = False

    def __post_init__(self) -> None:
        self.joints = tuple(self.joints)
        n = len(self.joints)
        if self.limits.dof != n:
            raise ValueError(f"{self.name}: {n} DH rows but limits for {self.limits.dof} joints")
        self.home = np.asarray(self.home, dtype=float).reshape(n)
        self.base = np.asarray(self.base, dtype=float)
        self.tool = np.asarray(self.tool, dtype=float)
        self.joint_names = tuple(j.name or f"joint{i + 1}" for i, j in enumerate(self.joints))
        self.link_names = ("base",) + tuple(f"link{i + 1}" for i in range(n))
        self.revolute = np.array([not j.prismatic for j in self.joints])
        if not self.allowed_collisions:
            self.allowed_collisions = self._adjacent_pairs()

    # ---- table as arrays -------------------------------------------------------------
    @cached_property
    def _table(self) -> dict[str, np.ndarray]:
        J = self.joints
        return {
            "a": np.array([j.a for j in J]),
            "alpha": np.array([j.alpha for j in J]),
            "d": np.array([j.d for j in J]),
            "theta": np.array([j.theta for j in J]),
            "offset": np.array([j.offset for j in J]),
            "prismatic": np.array([j.prismatic for j in J]),
        }

    def _joint_params(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """θ and d arrays (..., n) for configurations Q (..., n)."""
        t = self._table
        qo = Q + t["offset"]
        theta = np.where(t["prismatic"], t["theta"], qo)
        d = np.where(t["prismatic"], qo, t["d"])
        return theta, d

    def _adjacent_pairs(self) -> frozenset:
        """Geometries on the same or neighbouring links never collide with each other."""
        pairs = set()
        for g in self.geometries:
            for h in self.geometries:
                if g.name != h.name and abs(g.link - h.link) <= 1:
                    pairs.add(frozenset((g.name, h.name)))
        return frozenset(pairs)

    # ---- kinematics ------------------------------------------------------------------
    # Both paths below use the column form of T_i = T_{i-1} · A_i: with x, y, z the rotation
    # columns of frame i-1 and c, s = cos θ_i, sin θ_i,
    #   x' = c·x + s·y,  y₁ = c·y − s·x,  p' = p + a_i·x' + d_i·z,
    #   y' = cos α_i·y₁ + sin α_i·z,  z' = cos α_i·z − sin α_i·y₁,
    # which costs a few multiply-adds per joint instead of a 4x4 product.
    @cached_property
    def _rows(self) -> tuple[tuple[float, float, float, float, float, float, bool], ...]:
        """Per joint (a, cos α, sin α, d, θ, offset, prismatic) as Python floats."""
        return tuple(
            (float(j.a), float(np.cos(j.alpha)), float(np.sin(j.alpha)), float(j.d), float(j.theta),
             float(j.offset), bool(j.prismatic))
            for j in self.joints
        )

    def _check_batch(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.dof:
            raise ValueError(f"{self.name}: expected configurations of shape (N, {self.dof}), got {Q.shape}")
        return Q

    def _walk_batch(self, Q: np.ndarray, keep: bool) -> list[tuple[np.ndarray, ...]]:
        """Frames as (x, y, z, p) column arrays (N, 3) each; all n+1 frames if ``keep``, else the last."""
        N = Q.shape[0]
        theta, d = self._joint_params(Q)
        ct, st = np.cos(theta), np.sin(theta)
        B = self.base
        x, y, z, p = (np.broadcast_to(B[:3, k], (N, 3)) for k in range(4))
        frames = [(x, y, z, p)]
        for i, (a, ca, sa, _, _, _, prismatic) in enumerate(self._rows):
            c, s = ct[:, i, None], st[:, i, None]
            x1 = c * x + s * y
            y1 = c * y - s * x
            if a != 0.0:
                p = p + a * x1
            if prismatic or self._rows[i][3] != 0.0:
                p = p + d[:, i, None] * z
            if sa == 0.0:
                y2, z2 = (y1, z) if ca > 0 else (-y1, -z)
            else:
                y2 = ca * y1 + sa * z
                z2 = ca * z - sa * y1
            x, y, z = x1, y2, z2
            if keep:
                frames.append((x, y, z, p))
        return frames if keep else [(x, y, z, p)]

    @staticmethod
    def _assemble(frames: list[tuple[np.ndarray, ...]]) -> np.ndarray:
        """(N, len(frames), 4, 4) homogeneous transforms from column arrays."""
        N = frames[0][0].shape[0]
        out = np.zeros((N, len(frames), 4, 4))
        for k, (x, y, z, p) in enumerate(frames):
            out[:, k, :3, 0] = x
            out[:, k, :3, 1] = y
            out[:, k, :3, 2] = z
            out[:, k, :3, 3] = p
        out[:, :, 3, 3] = 1.0
        return out

    def _walk(self, q: np.ndarray) -> list[tuple[tuple[float, float, float], ...]]:
        """The n+1 frames (x, y, z, p) of one configuration, in plain Python floats (fast for n ≈ 6)."""
        B = self.base
        x, y, z, p = (tuple(float(v) for v in B[:3, k]) for k in range(4))
        frames = [(x, y, z, p)]
        for (a, ca, sa, d0, th0, off, prismatic), qi in zip(self._rows, q.tolist(), strict=True):
            th, d = (th0, qi + off) if prismatic else (qi + off, d0)
            c, s = cos(th), sin(th)
            x1 = (c * x[0] + s * y[0], c * x[1] + s * y[1], c * x[2] + s * y[2])
            y1 = (c * y[0] - s * x[0], c * y[1] - s * x[1], c * y[2] - s * x[2])
            p = (p[0] + a * x1[0] + d * z[0], p[1] + a * x1[1] + d * z[1], p[2] + a * x1[2] + d * z[2])
            y2 = (ca * y1[0] + sa * z[0], ca * y1[1] + sa * z[1], ca * y1[2] + sa * z[2])
            z = (ca * z[0] - sa * y1[0], ca * z[1] - sa * y1[1], ca * z[2] - sa * y1[2])
            x, y = x1, y2
            frames.append((x, y, z, p))
        return frames

    @staticmethod
    def _matrix(frame) -> np.ndarray:
        x, y, z, p = frame
        return np.array([[x[0], y[0], z[0], p[0]], [x[1], y[1], z[1], p[1]], [x[2], y[2], z[2], p[2]],
                         [0.0, 0.0, 0.0, 1.0]])

    def link_poses_batch(self, Q) -> np.ndarray:
        Q = self._check_batch(Q)
        if Q.shape[0] <= 2:
            # The vectorized walk has a fixed cost; one or two configurations are cheaper in floats.
            return np.array([self.link_poses(q) for q in Q]).reshape(Q.shape[0], -1, 4, 4)
        return self._assemble(self._walk_batch(Q, keep=True))

    def link_poses(self, q) -> np.ndarray:
        return np.array([self._matrix(f) for f in self._walk(self.check_configuration(q))])

    def fk_batch(self, Q) -> np.ndarray:
        T = self._assemble(self._walk_batch(self._check_batch(Q), keep=False))[:, 0]
        # Checked on every call (not cached) so that a reassigned ``tool`` is always honoured.
        return T if np.array_equal(self.tool, _IDENTITY) else T @ self.tool

    def fk(self, q) -> np.ndarray:
        return self._matrix(self._walk(self.check_configuration(q))[-1]) @ self.tool

    def jacobian(self, q) -> np.ndarray:
        frames = self._walk(self.check_configuration(q))
        x, y, z, p = frames[-1]
        t = self.tool[:3, 3].tolist()
        pe = tuple(p[k] + x[k] * t[0] + y[k] * t[1] + z[k] * t[2] for k in range(3))
        J = np.zeros((6, self.dof))
        for i in range(self.dof):
            _, _, z, o = frames[i]
            if self.joints[i].prismatic:
                J[:3, i] = z
            else:
                r = (pe[0] - o[0], pe[1] - o[1], pe[2] - o[2])
                J[:3, i] = (z[1] * r[2] - z[2] * r[1], z[2] * r[0] - z[0] * r[2], z[0] * r[1] - z[1] * r[0])
                J[3:, i] = z
        return J

    # ---- casadi ----------------------------------------------------------------------
    def fk_expression(self, q):
        """End-effector pose as a casadi 4x4 expression of the symbolic ``q`` (SX or MX, dof×1)."""
        import casadi as ca

        t = self._table
        T = ca.DM(self.base)
        for i in range(self.dof):
            qi = q[i] + float(t["offset"][i])
            theta = float(t["theta"][i]) if t["prismatic"][i] else qi
            d = qi if t["prismatic"][i] else float(t["d"][i])
            ct, st = ca.cos(theta), ca.sin(theta)
            c, s = float(np.cos(t["alpha"][i])), float(np.sin(t["alpha"][i]))
            a = float(t["a"][i])
            A = ca.vertcat(
                ca.horzcat(ct, -st * c, st * s, a * ct),
                ca.horzcat(st, ct * c, -ct * s, a * st),
                ca.horzcat(0, s, c, d),
                ca.horzcat(0, 0, 0, 1),
            )
            T = ca.mtimes(T, A)
        return ca.mtimes(T, ca.DM(self.tool))

    @cached_property
    def casadi_fk(self):
        """casadi Function ``fk(q[dof]) -> T[4x4]``, built once per chain."""
        import casadi as ca

        q = ca.SX.sym("q", self.dof)
        return ca.Function("fk", [q], [self.fk_expression(q)], ["q"], ["T"])
