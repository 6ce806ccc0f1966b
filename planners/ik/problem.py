"""The planner-layer IK problem and the closed-form answer type.

Frames and units: target poses are 4x4 homogeneous transforms of the end-effector frame in the
robot's base frame (m, rad); configurations are (dof,) joint vectors (rad / m).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class IKInputError(ValueError):
    """A malformed IK input: wrong array shape, a non-rigid target pose, bad weights."""


def check_pose(T, what: str = "target") -> np.ndarray:
    """``T`` as a float (4, 4) rigid transform; IKInputError naming ``what`` otherwise."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise IKInputError(f"{what}: expected a 4x4 pose, got shape {T.shape}")
    if not np.isfinite(T).all():
        raise IKInputError(f"{what}: pose contains non-finite values")
    # Scalar arithmetic on 16 floats: several times cheaper than numpy calls on 3x3 arrays.
    (a, b, c, _), (d, e, f, _), (g, h, i, _), last = T.tolist()
    gram = (a * a + d * d + g * g - 1.0, b * b + e * e + h * h - 1.0, c * c + f * f + i * i - 1.0,
            a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i)
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if max(abs(x) for x in gram) > 1e-6 or det < 0:
        raise IKInputError(f"{what}: the rotation part is not a proper rotation matrix")
    if max(abs(last[0]), abs(last[1]), abs(last[2]), abs(last[3] - 1.0)) > 1e-12:
        raise IKInputError(f"{what}: last row must be [0, 0, 0, 1]")
    return T


def check_poses(T, what: str = "targets") -> np.ndarray:
    """``T`` as a float (N, 4, 4) stack (a single (4, 4) becomes N = 1)."""
    T = np.asarray(T, dtype=float)
    if T.ndim == 2:
        T = T[None]
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise IKInputError(f"{what}: expected poses of shape (N, 4, 4), got {T.shape}")
    for k in range(T.shape[0]):
        check_pose(T[k], f"{what}[{k}]")
    return T


def default_weights(dof: int) -> np.ndarray:
    """Weights (dof,) decreasing from the base: w_i = (dof - i) / dof, i = 0 … dof-1.

    The notes' rule: a heavy proximal joint costs more to move than a light distal one.
    """
    return (dof - np.arange(dof)) / dof


@dataclass
class IKProblem:
    """An inverse-kinematics query.

    ``robot``: an ``ArmModel``. ``targets``: (N, 4, 4) end-effector poses (N = 1 for a single
    pose; N > 1 for a path solved with branch consistency). ``current``: (dof,) configuration
    the selector measures displacement from (default: the robot's home). ``scene``: a
    planners ``Scene`` or None. ``weights``: (dof,) for F = Σ wᵢ|Δθᵢ| (default
    ``default_weights``). ``position_tol`` (m) and ``orientation_tol`` (rad, rotation angle of
    the error) define success. ``selection``: the ranking rule name (see ``select.RULES``) or a
    callable ``cost(q, current) -> float`` (lower is better).
    ``min_clearance``: candidates closer than this to an obstacle are rejected (m, None = off).
    ``max_joint_step``: the largest allowed joint change between consecutive path poses (rad).
    ``position_only``: ignore orientation (used for arms that cannot set it, e.g. planar 2R).
    """

    robot: Any
    targets: np.ndarray
    current: np.ndarray | None = None
    scene: Any = None
    weights: np.ndarray | None = None
    position_tol: float = 1e-6
    orientation_tol: float = 1e-6
    selection: str | Callable = "weighted"
    min_clearance: float | None = None
    max_joint_step: float | None = None
    position_only: bool = False
    nominal: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        n = self.robot.dof
        self.targets = check_poses(self.targets)
        self.current = (np.asarray(self.robot.home, dtype=float).copy() if self.current is None
                        else np.asarray(self.current, dtype=float).reshape(-1))
        if self.current.shape != (n,):
            raise IKInputError(f"current: expected {n} joint values, got {self.current.shape[0]}")
        self.weights = default_weights(n) if self.weights is None else np.asarray(self.weights, dtype=float)
        if self.weights.shape != (n,) or np.any(self.weights < 0) or not np.all(np.isfinite(self.weights)):
            raise IKInputError(f"weights: expected {n} non-negative finite numbers, got {self.weights!r}")
        if self.nominal is not None:
            self.nominal = np.asarray(self.nominal, dtype=float).reshape(-1)
            if self.nominal.shape != (n,):
                raise IKInputError(f"nominal: expected {n} joint values, got {self.nominal.shape[0]}")
        if self.position_tol <= 0 or self.orientation_tol <= 0:
            raise IKInputError("position_tol and orientation_tol must be positive")

    @property
    def target(self) -> np.ndarray:
        """The first (or only) target pose (4, 4)."""
        return self.targets[0]

    @property
    def is_path(self) -> bool:
        return self.targets.shape[0] > 1


@dataclass
class IKSolutions:
    """Every closed-form solution of one pose.

    ``configurations``: (k, dof). ``branches``: a label per solution (e.g. "shoulder right,
    elbow up, wrist flip"). ``singular``: per solution, the names of the singular conditions met
    ("wrist aligned", "shoulder over base", "fully stretched" (elbow cosine +1) or "folded"
    (elbow cosine −1)); where a sum of joints is free,
    the split chosen is stated in ``notes``. ``status`` is "solved" (k ≥ 1) or "infeasible";
    ``reason`` says why (out of reach, orientation not attainable, no solution within limits).
    ``rejected``: canonical solutions dropped by the joint limits, with the reason.
    """

    configurations: np.ndarray
    branches: list[str] = field(default_factory=list)
    singular: list[list[str]] = field(default_factory=list)
    status: str = "solved"
    reason: str = ""
    notes: list[str] = field(default_factory=list)
    rejected: list[dict] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.configurations.shape[0])

    @property
    def solved(self) -> bool:
        return self.status == "solved" and len(self) > 0
