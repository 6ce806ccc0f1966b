"""Collision shapes attached to robot links (and reused for scene obstacles).

A shape is described in its own frame; ``CollisionGeometry`` places it on a link with a
fixed 4x4 offset. Conventions follow python-fcl: boxes by full side lengths, cylinders and
capsules along their local z axis, centred on the origin, capsule ``length`` without the caps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Box:
    """Axis-aligned box in its frame; ``size`` = full side lengths (x, y, z) in m."""

    size: tuple[float, float, float]


@dataclass(frozen=True)
class Sphere:
    radius: float


@dataclass(frozen=True)
class Cylinder:
    """Cylinder along local z, centred at the origin; ``length`` in m."""

    radius: float
    length: float


@dataclass(frozen=True)
class Capsule:
    """Capsule along local z, centred at the origin; ``length`` is the straight part (caps excluded)."""

    radius: float
    length: float


@dataclass(frozen=True)
class Mesh:
    """Triangle mesh: ``vertices`` (V, 3) in m, ``faces`` (F, 3) int; ``source`` names the file."""

    vertices: np.ndarray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    source: str = ""


Shape = Box | Sphere | Cylinder | Capsule | Mesh


@dataclass(frozen=True)
class CollisionGeometry:
    """One collision shape fixed to a link.

    ``link`` indexes the model's link frames as returned by ``ArmModel.link_poses`` (0 = base).
    ``offset`` is the 4x4 pose of the shape frame in the link frame.
    """

    name: str
    link: int
    shape: Shape
    offset: np.ndarray = field(default_factory=lambda: np.eye(4), repr=False)


def capsule_between(name: str, link: int, p0, p1, radius: float) -> CollisionGeometry:
    """A capsule on ``link`` whose axis joins points ``p0`` and ``p1`` (link frame, m)."""
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    T = np.eye(4)
    T[:3, 3] = 0.5 * (p0 + p1)
    if length > 1e-12:
        z = axis / length
        # Any orthonormal frame whose z is the axis.
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        T[:3, :3] = np.column_stack([x, y, z])
    return CollisionGeometry(name=name, link=link, shape=Capsule(radius=radius, length=length), offset=T)
