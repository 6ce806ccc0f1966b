"""Pydantic field types shared by the problem file and every kind section.

Numbers are strict: ``1`` and ``1.5`` are numbers, ``"1.5"``, ``true`` and ``.nan`` are
errors (a quoted number in a problem file is more likely a mistake than an intent).
Vectors are plain lists of numbers; their length against a robot's dof is checked in a
kind's ``build`` with ``motionkit.problems.kinds.check_vector``.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from motionkit.robots.spatial import quat_to_matrix, rpy_to_matrix
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
"""A finite number (int or float in YAML; strings and booleans rejected)."""

PositiveNumber = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0.0)]
NonNegativeNumber = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0.0)]
Integer = Annotated[int, Field(strict=True)]
"""An integer (``2.0`` and ``true`` rejected)."""

Vector = list[Number]
"""A list of numbers of any length (check its length in ``build``)."""


def exact_length(n: int):
    """An after-validator refusing a list whose length is not ``n`` (error type ``array_length``)."""

    def check(values: list) -> list:
        if len(values) != n:
            raise PydanticCustomError(
                "array_length", f"expected {n} numbers", {"expected": f"{n} numbers", "actual": len(values)}
            )
        return values

    return AfterValidator(check)


def fixed_vector(n: int, item: Any = None) -> Any:
    """The type of a list of exactly ``n`` numbers (``item``: the element type, default ``Number``)."""
    return Annotated[list[item if item is not None else Number], exact_length(n)]


Vec2 = fixed_vector(2)
Vec3 = fixed_vector(3)
Quaternion = fixed_vector(4)
"""A quaternion as [x, y, z, w] (scalar last, the ROS / MoveIt order)."""

# below this norm a quaternion names no rotation
QUATERNION_MIN_NORM = 1e-9


class StrictModel(BaseModel):
    """Base of every schema model here: unknown keys are errors, never ignored."""

    model_config = ConfigDict(extra="forbid")


class PoseSpec(StrictModel):
    """A pose: ``position`` [x, y, z] in m plus exactly one of ``quaternion`` [x, y, z, w]
    (any non-zero norm; normalised) or ``rpy`` [roll, pitch, yaw] in rad, meaning
    ``Rz(yaw) · Ry(pitch) · Rx(roll)`` (the URDF convention, ``motionkit.robots.spatial``).
    Expressed in the robot's base frame unless a kind says otherwise."""

    position: Vec3
    quaternion: Quaternion | None = None
    rpy: Vec3 | None = None

    @model_validator(mode="after")
    def _one_orientation(self) -> PoseSpec:
        if (self.quaternion is None) == (self.rpy is None):
            raise PydanticCustomError(
                "pose_orientation",
                "give exactly one of 'quaternion' [x, y, z, w] or 'rpy' [roll, pitch, yaw] (rad)",
            )
        if self.quaternion is not None:
            n = float(np.linalg.norm(self.quaternion))
            if n < QUATERNION_MIN_NORM:
                raise PydanticCustomError(
                    "quaternion_norm",
                    "quaternion has zero norm",
                    {"field": "quaternion", "value": list(self.quaternion)},
                )
            self.quaternion = [float(v) / n for v in self.quaternion]
        return self

    def rotation(self) -> np.ndarray:
        """Rotation matrix (3, 3)."""
        if self.quaternion is not None:
            return quat_to_matrix(self.quaternion)
        return rpy_to_matrix(self.rpy)

    def to_matrix(self) -> np.ndarray:
        """Homogeneous transform (4, 4), metres."""
        T = np.eye(4)
        T[:3, :3] = self.rotation()
        T[:3, 3] = self.position
        return T

    @staticmethod
    def identity() -> PoseSpec:
        return PoseSpec(position=[0.0, 0.0, 0.0], quaternion=[0.0, 0.0, 0.0, 1.0])
