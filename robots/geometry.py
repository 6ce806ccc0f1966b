"""Collision shapes attached to robot links (and reused for scene obstacles).

A shape is described in its own frame; ``CollisionGeometry`` places it on a link with a
fixed 4x4 offset. Conventions follow python-fcl: boxes by full side lengths, cylinders and
capsules along their local z axis, centred on the origin, capsule ``length`` without the caps.

**Sanity at construction.** Every shape checks its own numbers when it is made, so a bad
size never reaches FCL: lengths are finite, positive (a capsule's straight part may be 0)
and at most ``MAX_EXTENT_M``; mesh vertices are finite and within ``MAX_EXTENT_M`` of the
shape origin, faces index existing vertices, and at least one triangle has a positive area.
A violation raises ``GeometryError`` (a ``ValueError``) whose ``field`` names the offending
field (``size[1]``, ``radius``, ``vertices[17]``, …).

Why a cap, and why this one: FCL computes in double precision, so its answers for ordinary
shapes next to very large ones break down. Measured with python-fcl 0.7.0.11 (the experiment
is ``tests/test_geometry_sanity.py::test_fcl_breaks_down_beyond_the_cap``): a unit sphere,
capsule or cube 0.01 m from the face of a cube of half side ``S``, or inside it, gets the right
collision answer and its distance within 1e-6 m for ``S`` up to 1e10 m; at 1e11 the distance is
off by 5.5e-6 m, at 1e14 by 5.6e-3 m, from 1e15 a free sphere is reported colliding with
distance -1, and from 1e100 a capsule inside the box is reported free (distance -1). The error
grows like ``S`` times the double-precision epsilon, so ``MAX_EXTENT_M = 1e5`` m (100 km, far
beyond any workspace) sits a factor 1e5 below the last scale that was right: there the
round-off is ~1e-11 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# Largest length (m) a shape may have, and largest distance of a mesh vertex from its origin.
MAX_EXTENT_M = 1e5


class GeometryError(ValueError):
    """A shape with a size FCL cannot answer for: ``field`` names it (e.g. ``"size[2]"``)."""

    def __init__(self, shape: str, field: str, message: str) -> None:
        super().__init__(f"{shape}.{field}: {message}")
        self.shape = shape
        self.field = field


def _length(shape: str, name: str, value, *, zero_ok: bool = False) -> float:
    """``value`` as a float length (m), checked finite, positive (or 0) and at most MAX_EXTENT_M."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise GeometryError(shape, name, f"expected a length in m (a number), got {str(value)[:40]!r}")
    x = float(value)
    low = "non-negative" if zero_ok else "positive"
    if not math.isfinite(x) or x < 0 or (x == 0 and not zero_ok) or x > MAX_EXTENT_M:
        raise GeometryError(shape, name, f"expected a finite {low} length <= {MAX_EXTENT_M:g} m, got {x!r}")
    return x


@dataclass(frozen=True)
class Box:
    """Axis-aligned box in its frame; ``size`` = full side lengths (x, y, z) in m."""

    size: tuple[float, float, float]

    def __post_init__(self) -> None:
        size = tuple(self.size) if isinstance(self.size, tuple | list | np.ndarray) else (self.size,)
        if len(size) != 3:
            raise GeometryError("Box", "size", f"expected 3 side lengths, got {len(size)}")
        object.__setattr__(self, "size", tuple(_length("Box", f"size[{i}]", v) for i, v in enumerate(size)))


@dataclass(frozen=True)
class Sphere:
    """Sphere about the origin; ``radius`` in m."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _length("Sphere", "radius", self.radius))


@dataclass(frozen=True)
class Cylinder:
    """Cylinder along local z, centred at the origin; ``length`` in m."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _length("Cylinder", "radius", self.radius))
        object.__setattr__(self, "length", _length("Cylinder", "length", self.length))


@dataclass(frozen=True)
class Capsule:
    """Capsule along local z, centred at the origin; ``length`` is the straight part (caps excluded, may be 0)."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _length("Capsule", "radius", self.radius))
        object.__setattr__(self, "length", _length("Capsule", "length", self.length, zero_ok=True))


@dataclass(frozen=True)
class Mesh:
    """Triangle mesh: ``vertices`` (V, 3) in m, ``faces`` (F, 3) int; ``source`` names the file."""

    vertices: np.ndarray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    source: str = ""

    def __post_init__(self) -> None:
        what = f"Mesh({self.source})" if self.source else "Mesh"
        try:
            V = np.asarray(self.vertices, dtype=float)
            F = np.asarray(self.faces)
        except (TypeError, ValueError):
            raise GeometryError(what, "vertices", "expected numeric arrays (V, 3) and (F, 3)") from None
        if V.ndim != 2 or V.shape[1] != 3 or len(V) < 3:
            raise GeometryError(what, "vertices", f"expected shape (V >= 3, 3), got {V.shape}")
        if F.ndim != 2 or F.shape[1] != 3 or len(F) < 1:
            raise GeometryError(what, "faces", f"expected shape (F >= 1, 3), got {F.shape}")
        bad = ~np.isfinite(V).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise GeometryError(what, f"vertices[{i}]", f"non-finite coordinates {V[i].tolist()}")
        far = np.abs(V).max(axis=1) > MAX_EXTENT_M
        if far.any():
            i = int(np.flatnonzero(far)[0])
            raise GeometryError(what, f"vertices[{i}]", f"coordinate beyond {MAX_EXTENT_M:g} m: {V[i].tolist()}")
        if not np.issubdtype(F.dtype, np.integer):
            if not np.all(np.isfinite(F)) or np.any(F != np.round(F)):
                raise GeometryError(what, "faces", "expected integer vertex indices")
        F = F.astype(np.int64)
        if F.min() < 0 or F.max() >= len(V):
            raise GeometryError(what, "faces", f"vertex index outside [0, {len(V) - 1}]")
        area2 = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
        if not area2.max() > 0:
            raise GeometryError(what, "faces", "every triangle is degenerate (zero area)")
        object.__setattr__(self, "vertices", V)
        object.__setattr__(self, "faces", F)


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
