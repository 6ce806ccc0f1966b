"""The collision scene: static obstacles and a robot's link geometries, on python-fcl.

Frames and units: every pose is a 4x4 homogeneous transform in the robot's base (world)
frame, in metres. Shapes follow ``motionkit.robots.geometry`` (python-fcl conventions:
boxes by full side lengths, cylinders and capsules along local z, centred on the origin).

How a query runs. FCL geometry objects are built once per scene (meshes become one
``fcl.BVHModel`` each); a query only moves the robot's objects. A compiled (numba) broad
phase comes first: every robot geometry and every obstacle has a bounding box in its own
frame (exact for boxes, the local AABB for meshes) and a bounding sphere about the box
centre. For each configuration one kernel call places the geometries (link pose times fixed
offset; for URDF arms the link poses come from a compiled walk of the same joint tree
pinocchio uses) and tests every (geometry, obstacle) pair and every self-collision pair
not excluded by the robot's allowed-collision matrix: sphere against sphere, then box
against box by the separating-axis test. Only the pairs whose bounding volumes may touch
reach FCL's narrow phase (``fcl.collide`` on the two placed objects), and only their
geometries get an FCL transform. A pair is dropped only when its bounding volumes are
provably disjoint, so the prefilter never changes an answer. The obstacles also sit in an
``fcl.DynamicAABBTreeCollisionManager`` for free-floating shape queries.
"""

from __future__ import annotations

import functools
import struct
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import fcl
import numpy as np
from motionkit.robots.geometry import MAX_EXTENT_M, Box, Capsule, Cylinder, GeometryError, Mesh, Shape, Sphere
from motionkit.robots.model import ArmModel


class SceneError(ValueError):
    """Bad input to a Scene: wrong pose shape, unknown shape type, duplicate name, no robot."""


class CollisionUndecidedError(RuntimeError):
    """FCL gave answers that contradict each other (e.g. "no collision" and a negative distance).

    Raised instead of a verdict: the collision layer never reports a configuration free when
    FCL cannot decide it. ``pair`` names the two geometries.
    """

    def __init__(self, message: str, pair: tuple[str, str] = ("", "")) -> None:
        super().__init__(message)
        self.pair = pair


# Largest mesh file (bytes) ``load_stl`` reads: checked with ``stat`` before reading. 256 MiB is
# a binary STL of 5.4 million triangles, far beyond any collision mesh; beyond it reading alone
# takes seconds and gigabytes.
MAX_MESH_FILE_BYTES = 256 * 2**20
# Largest distance (m) of an obstacle's origin from the world origin (see robots.geometry.MAX_EXTENT_M).
MAX_POSITION_M = MAX_EXTENT_M


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle: ``shape`` placed at ``pose`` (4, 4) in the world (robot base) frame."""

    name: str
    shape: Shape
    pose: np.ndarray = field(default_factory=lambda: np.eye(4), repr=False)

    def __post_init__(self) -> None:
        pose = np.asarray(self.pose, dtype=float)
        if pose.shape != (4, 4):
            raise SceneError(f"obstacle {self.name!r}: pose must be a 4x4 matrix, got shape {pose.shape}")
        if not np.all(np.isfinite(pose)):
            raise SceneError(f"obstacle {self.name!r}: pose has non-finite entries")
        if np.abs(pose[:3, 3]).max() > MAX_POSITION_M:
            raise SceneError(f"obstacle {self.name!r}: pose position {pose[:3, 3].tolist()} is beyond "
                             f"{MAX_POSITION_M:g} m, where FCL's answers are no longer reliable")
        R = pose[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise SceneError(f"obstacle {self.name!r}: pose rotation is not a proper rotation matrix")
        if not isinstance(self.shape, Box | Sphere | Cylinder | Capsule | Mesh):
            raise SceneError(f"obstacle {self.name!r}: unsupported shape {type(self.shape).__name__}")
        object.__setattr__(self, "pose", pose)


# ---- shapes -> FCL ------------------------------------------------------------------------


def fcl_geometry(shape: Shape) -> fcl.CollisionGeometry:
    """A new python-fcl geometry for ``shape`` (meshes become an OBBRSS ``BVHModel``)."""
    if isinstance(shape, Box):
        return fcl.Box(*map(float, shape.size))
    if isinstance(shape, Sphere):
        return fcl.Sphere(float(shape.radius))
    if isinstance(shape, Cylinder):
        return fcl.Cylinder(float(shape.radius), float(shape.length))
    if isinstance(shape, Capsule):
        return fcl.Capsule(float(shape.radius), float(shape.length))
    if isinstance(shape, Mesh):
        V = np.ascontiguousarray(shape.vertices, dtype=float)
        F = np.ascontiguousarray(shape.faces, dtype=np.int64)
        if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
            raise SceneError(f"mesh {shape.source!r}: need vertices (V, 3) and faces (F, 3), got {V.shape}, {F.shape}")
        m = fcl.BVHModel()
        m.beginModel(len(V), len(F))
        m.addSubModel(V, F)
        m.endModel()
        return m
    raise SceneError(f"unsupported shape {type(shape).__name__}")


# One BVH per robot mesh object, shared by the scenes of every problem of that robot: FCL objects
# carry their own poses, the geometry is read-only. Per scene, the UR5 + Robotiq's 104,185
# triangles cost about 55 MB, so a 280-problem split held 15 GB.
_SHARED_BVH: dict[int, fcl.BVHModel] = {}


def shared_fcl_geometry(shape: Shape) -> fcl.CollisionGeometry:
    """``fcl_geometry`` of ``shape``, built once per ``Mesh`` object while it lives (other shapes: new)."""
    if not isinstance(shape, Mesh):
        return fcl_geometry(shape)
    key = id(shape)
    bvh = _SHARED_BVH.get(key)
    if bvh is None:
        bvh = _SHARED_BVH[key] = fcl_geometry(shape)
        weakref.finalize(shape, _SHARED_BVH.pop, key, None)
    return bvh


def shape_bounding_sphere(shape: Shape) -> tuple[np.ndarray, float]:
    """Centre (3,) in the shape frame and radius (m) of a sphere enclosing ``shape``."""
    if isinstance(shape, Box):
        return np.zeros(3), 0.5 * float(np.linalg.norm(shape.size))
    if isinstance(shape, Sphere):
        return np.zeros(3), float(shape.radius)
    if isinstance(shape, Cylinder):
        return np.zeros(3), float(np.hypot(shape.radius, 0.5 * shape.length))
    if isinstance(shape, Capsule):
        return np.zeros(3), float(shape.radius + 0.5 * shape.length)
    if isinstance(shape, Mesh):
        V = np.asarray(shape.vertices, dtype=float)
        c = 0.5 * (V.min(axis=0) + V.max(axis=0))
        return c, float(np.linalg.norm(V - c, axis=1).max())
    raise SceneError(f"unsupported shape {type(shape).__name__}")


def shape_local_box(shape: Shape) -> tuple[np.ndarray, np.ndarray]:
    """Centre (3,) and half extents (3,) of a box in the shape frame enclosing ``shape``.

    Exact for boxes; spheres, cylinders and capsules get their tight axis-aligned box; meshes
    the axis-aligned box of their vertices (its centre is also ``shape_bounding_sphere``'s).
    """
    if isinstance(shape, Box):
        return np.zeros(3), 0.5 * np.asarray(shape.size, dtype=float)
    if isinstance(shape, Sphere):
        return np.zeros(3), np.full(3, float(shape.radius))
    if isinstance(shape, Cylinder):
        return np.zeros(3), np.array([shape.radius, shape.radius, 0.5 * shape.length], dtype=float)
    if isinstance(shape, Capsule):
        r = float(shape.radius)
        return np.zeros(3), np.array([r, r, 0.5 * shape.length + r])
    if isinstance(shape, Mesh):
        V = np.asarray(shape.vertices, dtype=float)
        lo, hi = V.min(axis=0), V.max(axis=0)
        return 0.5 * (lo + hi), 0.5 * (hi - lo)
    raise SceneError(f"unsupported shape {type(shape).__name__}")


def load_stl(path: str | Path) -> Mesh:
    """Read a binary or ASCII STL file into a ``Mesh`` (vertices merged, units as in the file).

    Files larger than ``MAX_MESH_FILE_BYTES`` are refused before reading (``SceneError``
    naming the file and its size); the mesh is then checked as every ``Mesh`` is
    (``robots.geometry``: finite vertices within the size cap, a non-degenerate triangle),
    a failure raised as ``SceneError`` naming the file and the field.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_MESH_FILE_BYTES:
            raise SceneError(f"{path}: STL file of {size} bytes is larger than the cap of "
                             f"{MAX_MESH_FILE_BYTES} bytes ({MAX_MESH_FILE_BYTES // 2**20} MiB)")
        data = path.read_bytes()
    except OSError as exc:
        raise SceneError(f"cannot read STL file {path}: {exc}") from exc
    tris = None
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * n:
            rec = np.frombuffer(
                data,
                dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                count=n,
                offset=84,
            )
            tris = rec["v"].astype(float)
    if tris is None:
        text = data.decode("ascii", errors="replace")
        if not text.lstrip().lower().startswith("solid"):
            raise SceneError(f"{path}: neither a binary nor an ASCII STL file")
        rows = [line.split()[1:4] for line in text.splitlines() if line.strip().lower().startswith("vertex")]
        try:
            tris = np.asarray(rows, dtype=float).reshape(-1, 3, 3)
        except ValueError as exc:
            raise SceneError(f"{path}: malformed ASCII STL ({exc})") from exc
    if len(tris) == 0:
        raise SceneError(f"{path}: STL file has no triangles")
    V, inverse = np.unique(tris.reshape(-1, 3), axis=0, return_inverse=True)
    try:
        return Mesh(vertices=V, faces=inverse.reshape(-1, 3).astype(np.int64), source=str(path))
    except GeometryError as exc:
        raise SceneError(f"{path}: {exc}") from None


def _set_pose(obj: fcl.CollisionObject, T: np.ndarray) -> None:
    obj.setRotation(T[:3, :3])
    obj.setTranslation(T[:3, 3])


def _penetration(result: fcl.CollisionResult) -> float:
    depths = [c.penetration_depth for c in result.contacts]
    return float(max(depths)) if depths else 0.0


# ---- the scene ---------------------------------------------------------------------------


class Scene:
    """Static obstacles plus (optionally) a robot whose link geometries are placed by FK.

    ``obstacles``: tuple of ``Obstacle`` (unique names). ``robot``: an ``ArmModel`` or None.
    Geometry names are the robot's ``CollisionGeometry.name`` values; pairs that the robot's
    ``allowed(a, b)`` excludes are never reported as self-collisions. Configurations are
    (dof,) arrays, batches (N, dof). Distances in m, negative = penetration depth.
    """

    def __init__(self, obstacles=(), robot: ArmModel | None = None, *, _world=None) -> None:
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        names = [o.name for o in self.obstacles]
        for o in self.obstacles:
            if not isinstance(o, Obstacle):
                raise SceneError(f"scene obstacles must be Obstacle instances, got {type(o).__name__}")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise SceneError(f"duplicate obstacle names: {dup}")
        if _world is None:
            _world = _World(self.obstacles)
        self._world = _world
        self.robot = robot
        self._robot = _RobotGeometry(robot) if robot is not None else None
        self._broad = _BroadPhase(self._robot, self._world) if robot is not None else None

    # ---- construction -------------------------------------------------------------------
    def with_robot(self, robot: ArmModel) -> Scene:
        """The same obstacles (FCL objects shared, not rebuilt) with ``robot`` attached."""
        return Scene(self.obstacles, robot, _world=self._world)

    def __repr__(self) -> str:
        robot = self.robot.name if self.robot is not None else None
        return f"Scene({len(self.obstacles)} obstacles, robot={robot!r})"

    # ---- internal helpers ---------------------------------------------------------------
    def _need_robot(self) -> _RobotGeometry:
        if self._robot is None:
            raise SceneError(
                "this scene has no robot: build it with Scene(obstacles, robot) or scene.with_robot(robot)"
            )
        return self._robot

    def _check_q(self, q) -> np.ndarray:
        rg = self._need_robot()
        q = np.asarray(q, dtype=float)
        if q.shape != (rg.dof,):
            raise SceneError(f"{self.robot.name}: expected a configuration of {rg.dof} joints, got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise SceneError(f"{self.robot.name}: configuration has non-finite values: {q}")
        return q

    def _check_Q(self, Q) -> np.ndarray:
        rg = self._need_robot()
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != rg.dof:
            raise SceneError(f"{self.robot.name}: expected configurations of shape (N, {rg.dof}), got {Q.shape}")
        if not np.all(np.isfinite(Q)):
            raise SceneError(f"{self.robot.name}: configurations contain non-finite values")
        return Q

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """Names of the robot's collision geometries, in ``robot.geometries`` order."""
        return self._need_robot().names

    def geometry_poses(self, q) -> np.ndarray:
        """World poses (G, 4, 4) of the robot's collision geometries at ``q`` (dof,)."""
        return self._need_robot().poses_batch(self._check_q(q)[None])[0]

    def geometry_poses_batch(self, Q) -> np.ndarray:
        """World poses (N, G, 4, 4) of the robot's collision geometries for ``Q`` (N, dof)."""
        return self._need_robot().poses_batch(self._check_Q(Q))

    def geometry_link_name(self, geometry: str) -> str:
        """Name of the link a robot geometry hangs on."""
        rg = self._need_robot()
        return self.robot.link_names[rg.links[rg.index[geometry]]]

    # ---- queries ------------------------------------------------------------------------
    def in_collision(self, q) -> bool:
        """True when ``q`` (dof,) touches an obstacle or self-collides (allowed pairs excluded)."""
        q = self._check_q(q)
        bp = self._broad
        GR, Gp, hit = bp.place_one(q)
        cols = np.flatnonzero(hit[0]).tolist()
        return bool(bp.first_hits(GR, Gp, [0] * len(cols), cols, 1)[0])

    def in_collision_batch(self, Q) -> np.ndarray:
        """(N,) bool: collision of each configuration of ``Q`` (N, dof); one kernel call for the batch."""
        Q = self._check_Q(Q)
        bp = self._broad
        GR, Gp, hit = bp.place(Q)
        rows, cols = np.nonzero(hit)
        return bp.first_hits(GR, Gp, rows.tolist(), cols.tolist(), len(Q))

    def contacts(self, q) -> list[tuple[str, str]]:
        """Every colliding pair at ``q``: (geometry, obstacle) for the world, (geometry, geometry) for self.

        Self-collision pairs allowed by the robot's allowed-collision matrix are never listed.
        World pairs come first, by geometry then obstacle order, then self pairs.
        """
        q = self._check_q(q)
        bp = self._broad
        GR, Gp, hit = bp.place_one(q)
        return [bp.pair_names[c] for c in bp.colliding(GR, Gp, np.flatnonzero(hit[0]).tolist())]

    def min_distance(self, q) -> tuple[float, tuple[str, str]]:
        """Smallest signed distance (m) over robot–world and non-allowed self pairs, and that pair.

        Positive: clearance. Negative: the pair penetrates; the magnitude is FCL's penetration
        depth (exact for primitive pairs, an estimate for meshes). With nothing to compare
        (no obstacles and no self pairs) returns (inf, ("", "")).
        """
        q = self._check_q(q)
        bp = self._broad
        GR, Gp, _, lower = bp.place_one(q, gaps=True)
        objects, first, second, other = self._robot.objects, bp.first, bp.second, bp.other
        placed = [False] * len(objects)
        best, pair = np.inf, ("", "")
        # Bounding-volume lower bounds order the exact computations and prune the hopeless ones.
        for c in np.argsort(lower, kind="stable").tolist():
            lb = lower[c]
            if lb >= best:
                break
            a, b = first[c], second[c]
            for g in (a, b) if b >= 0 else (a,):
                if not placed[g]:
                    objects[g].setRotation(GR[0, g])
                    objects[g].setTranslation(Gp[0, g])
                    placed[g] = True
            # Bounding volumes apart: the pair cannot penetrate, so its distance is FCL's unsigned one.
            names = bp.pair_names[c]
            d = _distance(objects[a], other[c], names) if lb > _APART else _signed_distance(objects[a], other[c], names)
            if d < best:
                best, pair = d, bp.pair_names[c]
        return float(best), pair

    def shape_in_collision(self, shape: Shape, pose) -> bool:
        """True when a free-floating ``shape`` at ``pose`` (4, 4) touches any obstacle (robot ignored)."""
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (4, 4):
            raise SceneError(f"shape pose must be a 4x4 matrix, got shape {pose.shape}")
        obj = fcl.CollisionObject(fcl_geometry(shape))
        _set_pose(obj, pose)
        return bool(self._world.colliding_with(obj, first_only=True))

    def shape_distance(self, shape: Shape, pose) -> tuple[float, str]:
        """Signed distance (m) from a free ``shape`` at ``pose`` to the nearest obstacle, and its name."""
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (4, 4):
            raise SceneError(f"shape pose must be a 4x4 matrix, got shape {pose.shape}")
        obj = fcl.CollisionObject(fcl_geometry(shape))
        _set_pose(obj, pose)
        best, name = np.inf, ""
        for o, wobj in enumerate(self._world.objects):
            d = _signed_distance(obj, wobj, ("shape", self.obstacles[o].name))
            if d < best:
                best, name = d, self.obstacles[o].name
        return float(best), name


def _signed_distance(o1: fcl.CollisionObject, o2: fcl.CollisionObject, pair: tuple[str, str] = ("", "")) -> float:
    """Signed distance (m) between two placed FCL objects; negative = penetration.

    Separated pairs: FCL's unsigned distance (exact for sphere/box pairs, GJK-accurate to
    ~1e-4 m for capsules and cylinders). Penetrating pairs: minus the largest contact depth of
    ``fcl.collide`` (exact for sphere–sphere, sphere–box, box–box, capsule–sphere and
    capsule–capsule, checked; only an estimate for capsule–box and meshes, at least 1e-9 so
    the sign is always right). FCL's signed-distance mode is not used: it is off by ~1e-4 m
    for separated pairs and hangs (EPA) on degenerate contacts such as a sphere centred on a
    capsule's axis. Contradicting answers (no collision but a negative or non-finite distance,
    or a non-finite depth) raise ``CollisionUndecidedError`` naming ``pair``.
    """
    d = float(fcl.distance(o1, o2, fcl.DistanceRequest(), fcl.DistanceResult()))
    if d > 0 and np.isfinite(d):
        return d  # apart: FCL's distance routines report overlap as a value <= 0, never > 0
    res = fcl.CollisionResult()
    if fcl.collide(o1, o2, _CONTACTS, res):
        depth = _penetration(res)
        if not np.isfinite(depth):
            raise CollisionUndecidedError(f"FCL: {pair[0]} and {pair[1]} collide with a non-finite depth", pair)
        return -max(depth, 1e-9)
    if d == 0:
        return 0.0  # touching without overlap: a contact of depth 0
    return _distance(o1, o2, pair)  # raises: no collision, yet a negative or non-finite distance


def _distance(o1: fcl.CollisionObject, o2: fcl.CollisionObject, pair: tuple[str, str] = ("", "")) -> float:
    """FCL's unsigned distance (m) between two placed objects known not to collide.

    FCL returns a negative distance when it finds the objects overlapping; after a collision
    test that said they do not, that (or a non-finite value) is a contradiction and raises
    ``CollisionUndecidedError``: neither "free" nor "colliding" can be trusted.
    """
    d = float(fcl.distance(o1, o2, fcl.DistanceRequest(), fcl.DistanceResult()))
    if not d >= 0 or not np.isfinite(d):
        raise CollisionUndecidedError(
            f"FCL cannot decide {pair[0]!r} against {pair[1]!r}: no collision reported, yet distance {d!r} "
            "(inconsistent answers, typically from shapes too large or too far for double precision)", pair)
    return d


# Bounding volumes at least this far apart (m) are certainly disjoint: no collision test needed.
_APART = 1e-6


_CONTACTS = fcl.CollisionRequest(num_max_contacts=16, enable_contact=True)


class _World:
    """The static obstacles as FCL objects in a broad-phase manager, plus their bounding boxes."""

    def __init__(self, obstacles: tuple[Obstacle, ...]) -> None:
        self.objects = []
        self.names = tuple(o.name for o in obstacles)
        self._index: dict[int, int] = {}
        for i, o in enumerate(obstacles):
            geom = fcl_geometry(o.shape)
            obj = fcl.CollisionObject(geom)
            _set_pose(obj, o.pose)
            self.objects.append(obj)
            self._index[id(geom)] = i
        self.count = len(self.objects)
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        if self.objects:
            self.manager.registerObjects(self.objects)
            self.manager.setup()
        # Bounding boxes for the compiled broad phase: world rotation (row-major), centre, half extents.
        self.box = np.zeros((self.count, 15))
        for i, o in enumerate(obstacles):
            c, h = shape_local_box(o.shape)
            R = o.pose[:3, :3]
            self.box[i] = np.concatenate([R.reshape(-1), R @ c + o.pose[:3, 3], h])
        self.box_radius = np.linalg.norm(self.box[:, 12:15], axis=1)

    def colliding_with(self, obj: fcl.CollisionObject, first_only: bool = False) -> list[int]:
        """Indices of the obstacles that ``obj`` (already placed) collides with."""
        if not self.count:
            return []
        # Contacts are only requested when the obstacle must be named: they are what maps the
        # callback's anonymous objects back to our geometries.
        request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=not first_only)
        data = fcl.CollisionData(request=request)
        hits: list[int] = []
        index = self._index

        def callback(o1, o2, cdata):
            res = fcl.CollisionResult()
            if fcl.collide(o1, o2, cdata.request, res):
                if first_only:
                    hits.append(-1)
                    cdata.done = True
                else:
                    c = res.contacts[0]
                    hits.append(index.get(id(c.o1), index.get(id(c.o2), -1)))
            return cdata.done

        self.manager.collide(obj, data, callback)
        return hits



class _RobotGeometry:
    """A robot's collision geometries as FCL objects (built once) and their bounding volumes."""

    def __init__(self, robot: ArmModel) -> None:
        if not isinstance(robot, ArmModel):
            raise SceneError(f"robot must be an ArmModel, got {type(robot).__name__}")
        geoms = tuple(robot.geometries)
        self.robot = robot
        self.dof = robot.dof
        self.names = tuple(g.name for g in geoms)
        if len(set(self.names)) != len(self.names):
            raise SceneError(f"{robot.name}: collision geometry names are not unique")
        self.index = {n: i for i, n in enumerate(self.names)}
        self.count = len(geoms)
        self.links = np.array([g.link for g in geoms], dtype=int)
        self.offsets = np.array([np.asarray(g.offset, dtype=float) for g in geoms]).reshape(-1, 4, 4)
        self.objects = [fcl.CollisionObject(shared_fcl_geometry(g.shape)) for g in geoms]
        # Bounding-sphere radii; their centres (geometry frame) are the local box centres below.
        self.sphere_radii = np.array([shape_bounding_sphere(g.shape)[1] for g in geoms])
        self.pairs = [
            (a, b)
            for a in range(self.count)
            for b in range(a + 1, self.count)
            if not robot.allowed(self.names[a], self.names[b])
        ]
        # Tables of the compiled broad phase (see _broad_phase_kernel).
        self.link_count = len(robot.link_names)
        self.offset_table = np.ascontiguousarray(self.offsets[:, :3, :])
        boxes = [shape_local_box(g.shape) for g in geoms]
        self.box = np.array([np.concatenate(b) for b in boxes]).reshape(-1, 6)
        # Bounding spheres about the box centre (the mesh sphere centre is its box centre too).
        self.box_radius = np.array(
            [min(float(np.linalg.norm(h)), r) for (_, h), r in zip(boxes, self.sphere_radii, strict=True)]
        )
        self.tree = _joint_tree(robot)

    def link_frames(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Link rotations (N, L, 3, 3) and positions (N, L, 3) for ``Q`` (N, dof), C-contiguous."""
        if self.tree is not None:
            parent, place, axis, prismatic = self.tree
            N = len(Q)
            LR = np.empty((N, self.link_count, 3, 3))
            Lp = np.empty((N, self.link_count, 3))
            _kernels()[0](np.ascontiguousarray(Q), parent, place, axis, prismatic, LR, Lp)
            return LR, Lp
        L = self.robot.link_poses_batch(Q)
        return np.ascontiguousarray(L[..., :3, :3]), np.ascontiguousarray(L[..., :3, 3])

    def poses_batch(self, Q: np.ndarray) -> np.ndarray:
        """(N, G, 4, 4) geometry poses: link pose times the geometry's fixed offset."""
        return self.robot.link_poses_batch(Q)[:, self.links] @ self.offsets


def _joint_tree(robot: ArmModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(parent (J,), placement (J, 3, 4), axis (J, 3), prismatic (J,)) of a URDF arm, else None.

    The joint tree ``UrdfArm`` itself walks in its batch FK (read from pinocchio's model):
    link j + 1 = link parent[j] · placement[j] · motion of joint j. Other arms (DH chains) go
    through their own ``link_poses_batch``.
    """
    from motionkit.robots.urdf import UrdfArm

    if not isinstance(robot, UrdfArm):
        return None
    return robot.joint_tree()


class _BroadPhase:
    """The candidate-pair tables of one (robot, world) pairing and the FCL narrow phase over them.

    Pair c < G·O is (geometry c // O, obstacle c % O); pair G·O + k is the k-th non-allowed
    self pair of the robot. ``place`` runs the compiled kernel; ``first_hits`` and
    ``colliding`` run ``fcl.collide`` on the candidate pairs only, setting each geometry's
    FCL transform once per configuration.
    """

    def __init__(self, robot: _RobotGeometry, world: _World) -> None:
        G, O = robot.count, world.count
        self.robot, self.world = robot, world
        world_pairs = [(g, G + o) for g in range(G) for o in range(O)]
        self.pair = np.array(world_pairs + list(robot.pairs), dtype=np.int64).reshape(-1, 2)
        self.first = [a for a, _ in self.pair.tolist()]
        # The second geometry of a self pair (-1 for an obstacle), and the FCL object on that side.
        self.second = [-1] * len(world_pairs) + [b for _, b in robot.pairs]
        self.other = [world.objects[o] for _ in range(G) for o in range(O)]
        self.other += [robot.objects[b] for _, b in robot.pairs]
        self.pair_names = [(robot.names[g], world.names[o]) for g in range(G) for o in range(O)]
        self.pair_names += [(robot.names[a], robot.names[b]) for a, b in robot.pairs]
        self.request = fcl.CollisionRequest()
        # Buffers of the single-configuration query (a scene is not meant to be queried from two threads).
        self._one = (
            np.empty((1, robot.link_count, 3, 3)),
            np.empty((1, robot.link_count, 3)),
            np.empty((1, G, 3, 3)),
            np.empty((1, G, 3)),
            np.empty((1, len(self.pair)), dtype=np.bool_),
            np.zeros((1, G)),
            np.empty((1, len(self.pair))),
        )

    def place(self, Q: np.ndarray, grow: np.ndarray | None = None):
        """Geometry rotations (N, G, 3, 3), positions (N, G, 3) and candidate pairs (N, C) bool for ``Q`` (N, dof).

        ``grow`` (N, G) m enlarges every geometry's bounding volumes (None: 0).
        """
        rg = self.robot
        LR, Lp = rg.link_frames(Q)
        return self.place_links(LR, Lp, grow)

    def place_links(self, LR: np.ndarray, Lp: np.ndarray, grow: np.ndarray | None = None):
        """``place`` from link rotations (N, L, 3, 3) and positions (N, L, 3)."""
        rg, W = self.robot, self.world
        N = len(LR)
        GR = np.empty((N, rg.count, 3, 3))
        Gp = np.empty((N, rg.count, 3))
        hit = np.empty((N, len(self.pair)), dtype=np.bool_)
        if grow is None:
            grow = np.zeros((N, rg.count))
        _kernels()[1](LR, Lp, rg.links, rg.offset_table, rg.box, rg.box_radius, grow, W.box, W.box_radius,
                      self.pair, _TOLERANCE, GR, Gp, hit, _NO_GAPS)
        return GR, Gp, hit

    def place_gaps(self, Q: np.ndarray, grow: np.ndarray):
        """Geometry rotations (N, G, 3, 3), positions (N, G, 3) and every pair's gap (N, C) m for ``Q`` (N, dof).

        The gap of pair c at configuration n is a lower bound on the distance between its two
        geometries' bounding volumes, each robot geometry's grown by ``grow`` (N, G) m (≤ 0
        when they overlap; see ``_broad_phase_kernel``).
        """
        rg, W = self.robot, self.world
        LR, Lp = rg.link_frames(Q)
        N = len(Q)
        GR = np.empty((N, rg.count, 3, 3))
        Gp = np.empty((N, rg.count, 3))
        hit = np.empty((N, len(self.pair)), dtype=np.bool_)
        gap = np.empty((N, len(self.pair)))
        _kernels()[1](LR, Lp, rg.links, rg.offset_table, rg.box, rg.box_radius, np.ascontiguousarray(grow, dtype=float),
                      W.box, W.box_radius, self.pair, _TOLERANCE, GR, Gp, hit, gap)
        return GR, Gp, gap

    def place_one(self, q: np.ndarray, gaps: bool = False):
        """``place`` for one configuration (dof,), into reused buffers (valid until the next call).

        With ``gaps``, also every pair's lower bound on its distance (C,) m (see the kernel).
        """
        rg, W = self.robot, self.world
        LR, Lp, GR, Gp, hit, grow, gap = self._one
        tree_kernel, broad_kernel = _kernels()
        if rg.tree is not None:
            parent, place, axis, prismatic = rg.tree
            tree_kernel(np.ascontiguousarray(q)[None], parent, place, axis, prismatic, LR, Lp)
        else:
            LR, Lp = rg.link_frames(q[None])
        broad_kernel(LR, Lp, rg.links, rg.offset_table, rg.box, rg.box_radius, grow, W.box, W.box_radius,
                     self.pair, _TOLERANCE, GR, Gp, hit, gap if gaps else _NO_GAPS)
        return (GR, Gp, hit, gap[0]) if gaps else (GR, Gp, hit)

    def poses_one(self, q: np.ndarray):
        """Geometry rotations (1, G, 3, 3) and positions (1, G, 3) for one configuration (dof,), into
        reused buffers (valid until the next call of this or ``place_one``): ``place_one`` without
        the pair tests, by a kernel of few arguments (the clearance search's placements need the
        poses only; numba's dispatch of the broad phase's 15 arrays was most of its call)."""
        rg = self.robot
        LR, Lp, GR, Gp, _, _, _ = self._one
        if rg.tree is not None:
            parent, place, axis, prismatic = rg.tree
            _kernels()[0](np.ascontiguousarray(q)[None], parent, place, axis, prismatic, LR, Lp)
        else:
            LR, Lp = rg.link_frames(q[None])
        _pose_kernel()(LR, Lp, rg.links, rg.offset_table, GR, Gp)
        return GR, Gp

    def first_hits(self, GR: np.ndarray, Gp: np.ndarray, rows: list[int], cols: list[int], N: int) -> np.ndarray:
        """(N,) bool: whether any candidate pair ``cols`` of configuration ``rows`` (sorted) collides."""
        out = np.zeros(N, dtype=bool)
        objects, first, second, other, req = self.robot.objects, self.first, self.second, self.other, self.request
        placed = [-1] * len(objects)
        done = -1
        for n, c in zip(rows, cols, strict=True):
            if n == done:
                continue
            a, b = first[c], second[c]
            if placed[a] != n:
                objects[a].setRotation(GR[n, a])
                objects[a].setTranslation(Gp[n, a])
                placed[a] = n
            if b >= 0 and placed[b] != n:
                objects[b].setRotation(GR[n, b])
                objects[b].setTranslation(Gp[n, b])
                placed[b] = n
            if fcl.collide(objects[a], other[c], req, fcl.CollisionResult()):
                out[n] = True
                done = n
        return out

    def colliding(self, GR: np.ndarray, Gp: np.ndarray, cols: list[int]) -> list[int]:
        """The candidate pairs ``cols`` of one configuration (row 0) that collide."""
        objects, first, second, other, req = self.robot.objects, self.first, self.second, self.other, self.request
        for g in {first[c] for c in cols} | {second[c] for c in cols if second[c] >= 0}:
            objects[g].setRotation(GR[0, g])
            objects[g].setTranslation(Gp[0, g])
        return [c for c in cols if fcl.collide(objects[first[c]], other[c], req, fcl.CollisionResult())]


# Broad-phase slack (m): bounding volumes closer than this are kept as candidates.
_TOLERANCE = 1e-9
# The kernel's "no gaps wanted" output.
_NO_GAPS = np.empty((0, 0))


@functools.cache
def _kernels():
    """The compiled (tree poses, broad phase) kernels; numba is imported on first use only."""
    from numba import njit

    return njit(cache=True)(_tree_poses_kernel), njit(cache=True)(_broad_phase_kernel)


@functools.cache
def _pose_kernel():
    """The compiled ``_geometry_poses_kernel``."""
    from numba import njit

    return njit(cache=True)(_geometry_poses_kernel)


# ---- compiled kernels (numba; compiled, or loaded from numba's on-disk cache, on first use) ----------


def _geometry_poses_kernel(LR, Lp, g_link, g_off, GR, Gp):
    """Geometry rotations ``GR`` (N, G, 3, 3) and positions ``Gp`` (N, G, 3) from link poses ``LR``
    (N, L, 3, 3), ``Lp`` (N, L, 3), each geometry g fixed to link ``g_link[g]`` at ``g_off[g]``
    (3, 4): the same products, in the same order, as ``_broad_phase_kernel``'s."""
    for n in range(LR.shape[0]):
        for g in range(g_link.shape[0]):
            k = g_link[g]
            for r in range(3):
                p = Lp[n, k, r]
                for c in range(3):
                    v = LR[n, k, r, 0] * g_off[g, 0, c] + LR[n, k, r, 1] * g_off[g, 1, c]
                    v += LR[n, k, r, 2] * g_off[g, 2, c]
                    GR[n, g, r, c] = v
                    p += LR[n, k, r, c] * g_off[g, c, 3]
                Gp[n, g, r] = p


def _tree_poses_kernel(Q, parent, place, axis, prismatic, LR, Lp):
    """Link rotations ``LR`` (N, J+1, 3, 3) and positions ``Lp`` (N, J+1, 3) of a joint tree at ``Q`` (N, J).

    Link 0 is the base (identity); link j + 1 = link ``parent[j]`` · ``place[j]`` (3, 4) · motion
    of joint j: a rotation by q_j about the unit ``axis[j]`` (Rodrigues) or, when ``prismatic[j]``,
    a translation by q_j along it. This is pinocchio's ``oMi[i] = oMi[parent] · jointPlacement · M(q)``.
    """
    N, J = Q.shape
    A = np.empty((3, 3))
    M = np.empty((3, 3))
    for n in range(N):
        for r in range(3):
            for c in range(3):
                LR[n, 0, r, c] = 1.0 if r == c else 0.0
            Lp[n, 0, r] = 0.0
        for j in range(J):
            k = parent[j]
            for r in range(3):
                p = Lp[n, k, r]
                for c in range(3):
                    v = LR[n, k, r, 0] * place[j, 0, c] + LR[n, k, r, 1] * place[j, 1, c]
                    A[r, c] = v + LR[n, k, r, 2] * place[j, 2, c]
                    p += LR[n, k, r, c] * place[j, c, 3]
                Lp[n, j + 1, r] = p
            q = Q[n, j]
            ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
            if prismatic[j]:
                for r in range(3):
                    Lp[n, j + 1, r] += (A[r, 0] * ux + A[r, 1] * uy + A[r, 2] * uz) * q
                    for c in range(3):
                        LR[n, j + 1, r, c] = A[r, c]
            else:
                s, v = np.sin(q), 1.0 - np.cos(q)
                # Rodrigues: I + s K + v K², K the cross-product matrix of u (unit).
                M[0, 0] = 1.0 - v * (uy * uy + uz * uz)
                M[1, 1] = 1.0 - v * (ux * ux + uz * uz)
                M[2, 2] = 1.0 - v * (ux * ux + uy * uy)
                M[0, 1] = -s * uz + v * ux * uy
                M[1, 0] = s * uz + v * ux * uy
                M[0, 2] = s * uy + v * ux * uz
                M[2, 0] = -s * uy + v * ux * uz
                M[1, 2] = -s * ux + v * uy * uz
                M[2, 1] = s * ux + v * uy * uz
                for r in range(3):
                    for c in range(3):
                        LR[n, j + 1, r, c] = A[r, 0] * M[0, c] + A[r, 1] * M[1, c] + A[r, 2] * M[2, c]


def _broad_phase_kernel(LR, Lp, g_link, g_off, g_box, g_rad, grow, o_box, o_rad, pair, tol, GR, Gp, hit, gap):
    """Geometry poses and the candidate pairs of every configuration (exact-cover tests only).

    Inputs: link poses ``LR`` (N, L, 3, 3), ``Lp`` (N, L, 3); per robot geometry g its link
    ``g_link`` (G,), fixed offset ``g_off`` (G, 3, 4) in the link frame, local bounding box
    ``g_box`` (G, 6) (centre, half extents) and bounding-sphere radius ``g_rad`` (G,) about that
    centre; ``grow`` (N, G) m added to both (0 for a static query, a motion bound for a sweep);
    obstacles ``o_box`` (O, 15) (world rotation row-major, centre, half extents) and ``o_rad``
    (O,). ``pair`` (C, 2) indexes boxes: 0 … G-1 the robot geometries, G … G+O-1 the obstacles.
    Outputs: geometry rotations ``GR`` (N, G, 3, 3), positions ``Gp`` (N, G, 3), and ``hit``
    (N, C), false only when the two bounding volumes are more than ``tol`` apart. The gap of a
    pair is the larger of the sphere gap and the box gap of the separating-axis test (15 axes;
    on each unit axis the projections' gap, rotations padded by 1e-9 against round-off): both
    are lower bounds on the distance between the boxes, hence between the shapes inside. When
    ``gap`` has N rows it receives every pair's gap (m, ≤ 0 when the volumes overlap); otherwise
    a pair's tests stop at the first that exceeds ``tol``.
    """
    N = LR.shape[0]
    G = g_link.shape[0]
    O = o_box.shape[0]
    C = pair.shape[0]
    BR = np.empty((G + O, 3, 3))
    BC = np.empty((G + O, 3))
    BH = np.empty((G + O, 3))
    BS = np.empty(G + O)
    for o in range(O):
        for r in range(3):
            for c in range(3):
                BR[G + o, r, c] = o_box[o, 3 * r + c]
            BC[G + o, r] = o_box[o, 9 + r]
            BH[G + o, r] = o_box[o, 12 + r]
        BS[G + o] = o_rad[o]
    Rm = np.empty((3, 3))
    AR = np.empty((3, 3))
    t = np.empty(3)
    full = gap.shape[0] == N
    for n in range(N):
        for g in range(G):
            k = g_link[g]
            for r in range(3):
                p = Lp[n, k, r]
                for c in range(3):
                    v = LR[n, k, r, 0] * g_off[g, 0, c] + LR[n, k, r, 1] * g_off[g, 1, c]
                    v += LR[n, k, r, 2] * g_off[g, 2, c]
                    GR[n, g, r, c] = v
                    BR[g, r, c] = v
                    p += LR[n, k, r, c] * g_off[g, c, 3]
                Gp[n, g, r] = p
            for r in range(3):
                BC[g, r] = Gp[n, g, r] + GR[n, g, r, 0] * g_box[g, 0] + GR[n, g, r, 1] * g_box[g, 1]
                BC[g, r] += GR[n, g, r, 2] * g_box[g, 2]
                BH[g, r] = g_box[g, 3 + r] + grow[n, g]
            BS[g] = g_rad[g] + grow[n, g]
        for c in range(C):
            i, k = pair[c, 0], pair[c, 1]
            d0, d1, d2 = BC[k, 0] - BC[i, 0], BC[k, 1] - BC[i, 1], BC[k, 2] - BC[i, 2]
            best = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - BS[i] - BS[k]
            if best > tol and not full:
                hit[n, c] = False
                continue
            # Box k in the frame of box i: Rm = Ri^T Rk, t = Ri^T (ck - ci).
            for a in range(3):
                for b in range(3):
                    s = BR[i, 0, a] * BR[k, 0, b] + BR[i, 1, a] * BR[k, 1, b] + BR[i, 2, a] * BR[k, 2, b]
                    Rm[a, b] = s
                    AR[a, b] = abs(s) + 1e-9
                t[a] = BR[i, 0, a] * d0 + BR[i, 1, a] * d1 + BR[i, 2, a] * d2
            for a in range(3):
                rb = BH[k, 0] * AR[a, 0] + BH[k, 1] * AR[a, 1] + BH[k, 2] * AR[a, 2]
                best = max(best, abs(t[a]) - BH[i, a] - rb)
            if best <= tol or full:
                for b in range(3):
                    ra = BH[i, 0] * AR[0, b] + BH[i, 1] * AR[1, b] + BH[i, 2] * AR[2, b]
                    best = max(best, abs(t[0] * Rm[0, b] + t[1] * Rm[1, b] + t[2] * Rm[2, b]) - ra - BH[k, b])
            if best <= tol or full:
                for a in range(3):
                    a1, a2 = (a + 1) % 3, (a + 2) % 3
                    for b in range(3):
                        # |A_a x B_b| = sin of their angle; near-parallel edges are covered by the face axes.
                        length = np.sqrt(max(1.0 - Rm[a, b] * Rm[a, b], 0.0))
                        if length < 1e-6:
                            continue
                        b1, b2 = (b + 1) % 3, (b + 2) % 3
                        ra = BH[i, a1] * AR[a2, b] + BH[i, a2] * AR[a1, b]
                        rb = BH[k, b1] * AR[a, b2] + BH[k, b2] * AR[a, b1]
                        best = max(best, (abs(t[a2] * Rm[a1, b] - t[a1] * Rm[a2, b]) - ra - rb) / length)
            hit[n, c] = best <= tol
            if full:
                gap[n, c] = best
