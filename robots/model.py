"""The interface every arm model offers, whether built from a DH table or from a URDF."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .geometry import CollisionGeometry
from .limits import JointLimits


class ArmModel(ABC):
    """A fixed-base serial arm.

    Frames: every pose is expressed in the arm's base (world) frame, in metres, as a 4x4
    homogeneous transform. ``link_poses`` returns one frame per link, index 0 being the
    base link; ``geometries`` hang their shapes on those link indices. Joint vectors have
    shape (dof,), batches (N, dof).

    Attributes set by subclasses: ``name``, ``joint_names``, ``link_names``, ``limits``,
    ``home`` (a configuration inside the limits and free of self-collision), ``ee_frame``,
    ``geometries``, ``allowed_collisions`` (set of frozenset({geom_a, geom_b}) never checked),
    ``revolute`` (bool (dof,)). ``continuous_joints``: names of joints the robot description
    calls continuous (planned as revolute in [−π, π]; values read for them are wrapped).

    Symbolic kinematics (every catalog arm has both; casadi is imported on first use):
    ``fk_expression(q)`` is the end-effector pose as a casadi 4x4 expression of a symbolic
    ``q`` (SX or MX, dof×1) built from the same table or joint tree as ``fk``, and
    ``casadi_fk`` is the cached casadi Function ``fk(q[dof]) -> T[4x4]``.

    Models from ``load_robot`` are shared: their arrays are read-only; copy before editing.
    """

    name: str
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    limits: JointLimits
    home: np.ndarray
    ee_frame: str
    geometries: tuple[CollisionGeometry, ...]
    allowed_collisions: frozenset[frozenset[str]]
    revolute: np.ndarray
    continuous_joints: tuple[str, ...] = ()

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @abstractmethod
    def fk(self, q) -> np.ndarray:
        """End-effector pose (4, 4) for one configuration ``q`` (dof,)."""

    @abstractmethod
    def fk_batch(self, Q) -> np.ndarray:
        """End-effector poses (N, 4, 4) for configurations ``Q`` (N, dof)."""

    @abstractmethod
    def link_poses(self, q) -> np.ndarray:
        """Poses (L, 4, 4) of every link frame for ``q`` (dof,); L = len(link_names)."""

    @abstractmethod
    def link_poses_batch(self, Q) -> np.ndarray:
        """Poses (N, L, 4, 4) of every link frame for ``Q`` (N, dof)."""

    @abstractmethod
    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian (6, dof) of the end-effector origin, base frame, rows [v; ω]."""

    def allowed(self, a: str, b: str) -> bool:
        """True when the geometry pair (a, b) is excluded from self-collision checks."""
        return a == b or frozenset((a, b)) in self.allowed_collisions

    def check_configuration(self, q) -> np.ndarray:
        """``q`` as a float (dof,) array; ValueError naming the expected length otherwise."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.dof,):
            raise ValueError(
                f"{self.name}: expected a configuration of {self.dof} joints, got shape {q.shape}"
            )
        return q

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, dof={self.dof})"
