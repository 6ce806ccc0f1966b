"""The collision scene: static obstacles and a robot's link geometries, on python-fcl.

Frames and units: every pose is a 4x4 homogeneous transform in the robot's base (world)
frame, in metres. Shapes follow ``motionkit.robots.geometry`` (python-fcl conventions:
boxes by full side lengths, cylinders and capsules along local z, centred on the origin).

How a query runs. FCL geometry objects are built once per scene (meshes become one
``fcl.BVHModel`` each); a query only moves the robot's objects. A cheap, exact-cover
broad phase in numpy comes first: every robot geometry has a bounding sphere and every
obstacle a world-axis-aligned box, so for a whole batch of configurations the candidate
(geometry, world) contacts and candidate self-collision pairs are found with a few array
operations. Only the geometries that may touch something get their FCL transform set;
each is then tested against the world through FCL's ``DynamicAABBTreeCollisionManager``
and against its candidate self-collision partners (pairs excluded by the robot's
allowed-collision matrix are never tested). The prefilter only removes pairs whose
bounding volumes are disjoint, so it never changes an answer.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import fcl
import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Shape, Sphere
from motionkit.robots.model import ArmModel


class SceneError(ValueError):
    """Bad input to a Scene: wrong pose shape, unknown shape type, duplicate name, no robot."""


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


def shape_world_aabb(shape: Shape, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners (3,) of the world-axis-aligned box enclosing ``shape`` at ``pose``."""
    R, p = pose[:3, :3], pose[:3, 3]
    if isinstance(shape, Box):
        h = np.abs(R) @ (0.5 * np.asarray(shape.size, dtype=float))
    elif isinstance(shape, Sphere):
        h = np.full(3, float(shape.radius))
    elif isinstance(shape, Cylinder | Capsule):
        z = R[:, 2]
        half = 0.5 * shape.length
        if isinstance(shape, Cylinder):
            # A disc of radius r with normal z spans r*sqrt(1 - z_i^2) along world axis i.
            h = np.abs(z) * half + shape.radius * np.sqrt(np.clip(1.0 - z * z, 0.0, 1.0))
        else:
            h = np.abs(z) * half + shape.radius
    elif isinstance(shape, Mesh):
        W = np.asarray(shape.vertices, dtype=float) @ R.T + p
        return W.min(axis=0), W.max(axis=0)
    else:
        raise SceneError(f"unsupported shape {type(shape).__name__}")
    return p - h, p + h


def load_stl(path: str | Path) -> Mesh:
    """Read a binary or ASCII STL file into a ``Mesh`` (vertices merged, units as in the file)."""
    path = Path(path)
    try:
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
    return Mesh(vertices=V, faces=inverse.reshape(-1, 3).astype(np.int64), source=str(path))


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

    # ---- construction -------------------------------------------------------------------
    def with_robot(self, robot: ArmModel) -> Scene:
        """The same obstacles (FCL objects shared, not rebuilt) with ``robot`` attached."""
        return Scene(self.obstacles, robot, _world=self._world)

    def with_obstacles(self, extra) -> Scene:
        """A new scene with ``extra`` obstacles added (the robot kept)."""
        return Scene(self.obstacles + tuple(extra), self.robot)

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
        return bool(self._collide_batch(q[None], first_only=True)[0])

    def in_collision_batch(self, Q) -> np.ndarray:
        """(N,) bool: collision of each configuration of ``Q`` (N, dof); FK is run once for the batch."""
        Q = self._check_Q(Q)
        return self._collide_batch(Q, first_only=True)

    def contacts(self, q) -> list[tuple[str, str]]:
        """Every colliding pair at ``q``: (geometry, obstacle) for the world, (geometry, geometry) for self.

        Self-collision pairs allowed by the robot's allowed-collision matrix are never listed.
        """
        q = self._check_q(q)
        rg = self._robot
        poses = rg.poses_batch(q[None])[0]
        wcand, scand = self._candidates(poses[None])
        pairs: list[tuple[str, str]] = []
        for g in np.flatnonzero(wcand[0]):
            _set_pose(rg.objects[g], poses[g])
            for o in self._world.colliding_with(rg.objects[g]):
                pairs.append((rg.names[g], self.obstacles[o].name))
        for k in np.flatnonzero(scand[0]):
            a, b = rg.pairs[k]
            _set_pose(rg.objects[a], poses[a])
            _set_pose(rg.objects[b], poses[b])
            if fcl.collide(rg.objects[a], rg.objects[b], fcl.CollisionRequest(), fcl.CollisionResult()):
                pairs.append((rg.names[a], rg.names[b]))
        return pairs

    def min_distance(self, q) -> tuple[float, tuple[str, str]]:
        """Smallest signed distance (m) over robot–world and non-allowed self pairs, and that pair.

        Positive: clearance. Negative: the pair penetrates; the magnitude is FCL's penetration
        depth (exact for primitive pairs, an estimate for meshes). With nothing to compare
        (no obstacles and no self pairs) returns (inf, ("", "")).
        """
        q = self._check_q(q)
        rg = self._robot
        poses = rg.poses_batch(q[None])[0]
        for g in range(rg.count):
            _set_pose(rg.objects[g], poses[g])
        best, pair = np.inf, ("", "")
        # Bounding-sphere lower bounds order the exact computations and prune the hopeless ones.
        lower_w = self._world_lower_bounds(poses)  # (G, O)
        lower_s = self._self_lower_bounds(poses)  # (P,)
        jobs = [(lower_w[g, o], 0, g, o) for g, o in zip(*np.nonzero(np.isfinite(lower_w)), strict=True)]
        jobs += [(lower_s[k], 1, *rg.pairs[k]) for k in range(len(rg.pairs))]
        jobs.sort(key=lambda j: j[0])
        for lb, kind, a, b in jobs:
            if lb >= best:
                break
            if kind == 0:
                d = _signed_distance(rg.objects[a], self._world.objects[b])
                names = (rg.names[a], self.obstacles[b].name)
            else:
                d = _signed_distance(rg.objects[a], rg.objects[b])
                names = (rg.names[a], rg.names[b])
            if d < best:
                best, pair = d, names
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
            d = _signed_distance(obj, wobj)
            if d < best:
                best, name = d, self.obstacles[o].name
        return float(best), name

    # ---- broad phase ---------------------------------------------------------------------
    def _centres(self, poses: np.ndarray) -> np.ndarray:
        """Bounding-sphere centres (..., G, 3) of the robot geometries for geometry poses (..., G, 4, 4)."""
        c = self._robot.sphere_centres
        return np.einsum("...gij,gj->...gi", poses[..., :3, :3], c) + poses[..., :3, 3]

    def _candidates(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate world contacts (N, G) bool and candidate self pairs (N, P) bool."""
        rg = self._robot
        C = self._centres(poses)
        r = rg.sphere_radii
        W = self._world
        if W.count:
            # Distance from each sphere centre to each obstacle AABB, compared with the radius.
            gap = np.maximum(np.abs(C[:, :, None, :] - W.aabb_centre) - W.aabb_half, 0.0)
            wcand = (np.einsum("ngok,ngok->ngo", gap, gap) <= (r[None, :, None] + 1e-9) ** 2).any(axis=2)
        else:
            wcand = np.zeros(C.shape[:2], dtype=bool)
        if len(rg.pairs):
            a, b = rg.pair_index
            d = C[:, a] - C[:, b]
            scand = np.einsum("npk,npk->np", d, d) <= (r[a] + r[b] + 1e-9) ** 2
        else:
            scand = np.zeros((C.shape[0], 0), dtype=bool)
        return wcand, scand

    def _world_lower_bounds(self, poses: np.ndarray) -> np.ndarray:
        """(G, O) lower bounds on geometry–obstacle distance (bounding sphere to obstacle AABB)."""
        rg, W = self._robot, self._world
        if not W.count:
            return np.full((rg.count, 0), np.inf)
        C = self._centres(poses)
        gap = np.maximum(np.abs(C[:, None, :] - W.aabb_centre) - W.aabb_half, 0.0)
        return np.linalg.norm(gap, axis=2) - rg.sphere_radii[:, None]

    def _self_lower_bounds(self, poses: np.ndarray) -> np.ndarray:
        rg = self._robot
        if not len(rg.pairs):
            return np.zeros(0)
        C = self._centres(poses)
        a, b = rg.pair_index
        return np.linalg.norm(C[a] - C[b], axis=1) - rg.sphere_radii[a] - rg.sphere_radii[b]

    def _collide_batch(self, Q: np.ndarray, first_only: bool) -> np.ndarray:
        rg = self._robot
        poses = rg.poses_batch(Q)
        wcand, scand = self._candidates(poses)
        out = np.zeros(len(Q), dtype=bool)
        objects, pairs, world = rg.objects, rg.pairs, self._world
        req = fcl.CollisionRequest()
        for n in np.flatnonzero(wcand.any(axis=1) | scand.any(axis=1)):
            P = poses[n]
            placed = set()
            hit = False
            for g in np.flatnonzero(wcand[n]):
                _set_pose(objects[g], P[g])
                placed.add(g)
                if world.colliding_with(objects[g], first_only=True):
                    hit = True
                    break
            if not hit:
                for k in np.flatnonzero(scand[n]):
                    a, b = pairs[k]
                    for g in (a, b):
                        if g not in placed:
                            _set_pose(objects[g], P[g])
                            placed.add(g)
                    if fcl.collide(objects[a], objects[b], req, fcl.CollisionResult()):
                        hit = True
                        break
            out[n] = hit
        return out


def _signed_distance(o1: fcl.CollisionObject, o2: fcl.CollisionObject) -> float:
    """Signed distance (m) between two placed FCL objects; negative = penetration.

    Separated pairs: FCL's unsigned distance (exact for sphere/box pairs, GJK-accurate to
    ~1e-4 m for capsules and cylinders). Penetrating pairs: minus the largest contact depth of
    ``fcl.collide`` (exact for sphere–sphere, sphere–box, box–box, capsule–sphere and
    capsule–capsule, checked; only an estimate for capsule–box and meshes, at least 1e-9 so
    the sign is always right). FCL's signed-distance mode is not used: it is off by ~1e-4 m
    for separated pairs and hangs (EPA) on degenerate contacts such as a sphere centred on a
    capsule's axis.
    """
    res = fcl.CollisionResult()
    if fcl.collide(o1, o2, _CONTACTS, res):
        return -max(_penetration(res), 1e-9)
    return float(fcl.distance(o1, o2, fcl.DistanceRequest(), fcl.DistanceResult()))


_CONTACTS = fcl.CollisionRequest(num_max_contacts=16, enable_contact=True)


class _World:
    """The static obstacles as FCL objects in a broad-phase manager, plus their world AABBs."""

    def __init__(self, obstacles: tuple[Obstacle, ...]) -> None:
        self.objects = []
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
        lo = np.array([shape_world_aabb(o.shape, o.pose)[0] for o in obstacles]).reshape(-1, 3)
        hi = np.array([shape_world_aabb(o.shape, o.pose)[1] for o in obstacles]).reshape(-1, 3)
        self.aabb_centre = 0.5 * (lo + hi)
        self.aabb_half = 0.5 * (hi - lo)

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
    """A robot's collision geometries as FCL objects (built once) and their bounding spheres."""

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
        self.objects = [fcl.CollisionObject(fcl_geometry(g.shape)) for g in geoms]
        spheres = [shape_bounding_sphere(g.shape) for g in geoms]
        # Centres in the geometry frame; the geometry pose already includes the link offset.
        self.sphere_centres = np.array([c for c, _ in spheres]).reshape(-1, 3)
        self.sphere_radii = np.array([r for _, r in spheres])
        self.pairs = [
            (a, b)
            for a in range(self.count)
            for b in range(a + 1, self.count)
            if not robot.allowed(self.names[a], self.names[b])
        ]
        self.pair_index = (
            np.array([p[0] for p in self.pairs], dtype=int),
            np.array([p[1] for p in self.pairs], dtype=int),
        )

    def poses_batch(self, Q: np.ndarray) -> np.ndarray:
        """(N, G, 4, 4) geometry poses: link pose times the geometry's fixed offset."""
        return self.robot.link_poses_batch(Q)[:, self.links] @ self.offsets
