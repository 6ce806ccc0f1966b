"""Serial chains from standard Denavit–Hartenberg tables.

Convention (standard / distal DH, Craig's "classic" form as used by Corke's toolbox):
link i's transform is ``A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``. For a revolute
joint θ_i = q_i + offset_i and d_i is fixed; for a prismatic joint d_i = q_i + offset_i and
θ_i is fixed. Frame i is attached at the distal end of link i; frame 0 is the base.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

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


def _dh_matrices(theta: np.ndarray, d: np.ndarray, a: float, alpha: float) -> np.ndarray:
    """Stack of DH transforms (..., 4, 4) for arrays ``theta``, ``d`` of equal shape."""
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
    def link_poses_batch(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.dof:
            raise ValueError(f"{self.name}: expected configurations of shape (N, {self.dof}), got {Q.shape}")
        N = Q.shape[0]
        theta, d = self._joint_params(Q)
        t = self._table
        out = np.empty((N, self.dof + 1, 4, 4))
        out[:, 0] = self.base
        for i in range(self.dof):
            A = _dh_matrices(theta[:, i], d[:, i], t["a"][i], t["alpha"][i])
            np.matmul(out[:, i], A, out=out[:, i + 1])
        return out

    def link_poses(self, q) -> np.ndarray:
        return self.link_poses_batch(self.check_configuration(q)[None])[0]

    def fk_batch(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.dof:
            raise ValueError(f"{self.name}: expected configurations of shape (N, {self.dof}), got {Q.shape}")
        theta, d = self._joint_params(Q)
        t = self._table
        T = np.broadcast_to(self.base, (Q.shape[0], 4, 4))
        for i in range(self.dof):
            T = T @ _dh_matrices(theta[:, i], d[:, i], t["a"][i], t["alpha"][i])
        return T @ self.tool

    def fk(self, q) -> np.ndarray:
        q = self.check_configuration(q)
        theta, d = self._joint_params(q)
        t = self._table
        T = self.base.copy()
        for i in range(self.dof):
            T = T @ _dh_matrices(np.asarray(theta[i]), np.asarray(d[i]), t["a"][i], t["alpha"][i])
        return T @ self.tool

    def jacobian(self, q) -> np.ndarray:
        frames = self.link_poses(q)
        p_ee = (frames[-1] @ self.tool)[:3, 3]
        J = np.zeros((6, self.dof))
        for i in range(self.dof):
            z = frames[i][:3, 2]
            o = frames[i][:3, 3]
            if self.joints[i].prismatic:
                J[:3, i] = z
            else:
                J[:3, i] = np.cross(z, p_ee - o)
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
