"""FCL validation of SE2 paths for a base footprint among polygon obstacles (the final check).

The footprint (cut into convex pieces) becomes extruded convex prisms z ∈ [-0.25, 0.25] m; each obstacle
(cut into convex pieces) a prism z ∈ [-1, 1] m; the map edges four walls. Convex prisms make FCL's GJK
report containment, not only surface crossings.

Motion model between waypoints: x, y and yaw (shortest way) interpolated linearly.

**Swept-hull bound.** On a piece of a segment from pose ``a`` to pose ``b`` (yaw change ``Δ``), a
point ``p`` of a convex footprint piece P moves along ``x(t) = R(θa + tΔ) p + (1 − t) ta + t tb``. The
straight chord between its two end positions, ``(1 − t) x(0) + t x(1)``, lies in
``H = conv(P_a ∪ P_b)`` (the hull of the piece placed at both ends), and ``x(t)`` stays within
``|p| Δ² / 8`` of it (the translation is linear; ``|x''(t)| = |p| Δ²`` and linear interpolation errs
by at most ``max |x''| / 8``). So the whole sweep of P lies in ``H`` grown by ``r_P Δ² / 8``
(``r_P`` = P's largest vertex radius), and

    distance over the motion ≥ FCL distance(H, obstacles) − r_P Δ² / 8,

exact for a translation (``Δ = 0``: the sweep *is* ``H``). One FCL query per piece proves a whole
straight run free, however long; turns are split in halves (the excess falls 4× per halving) until
proved free or until a contact is located to ``CONTACT_RESOLUTION_M`` of motion (a graze closer than
FCL can decide counts as a contact: conservative).

**Disc bound.** Every footprint point lies within the circumscribed radius ``R`` of the reference point,
and the reference point moves straight between waypoints, so whatever the yaw does the motion over a
stretch of the path stays in the stadium of radius ``R + s`` around the chord between its ends (``s``:
the farthest waypoint in between from that chord): one FCL capsule query, certified like the hulls.
It is asked first, and the hull only when it does not settle the interval: a point planner's path, in
the region grown by ``R`` plus a margin, is proved free by capsules alone, turns in place included
(where the disc is about as tight as the footprint's sweep), and the clearance search asks the hull
bound only for the intervals the disc leaves open.

Why not ``fcl.continuousCollide``: with python-fcl 0.7.0.11 its conservative advancement on convex prisms
gave answers that depended on unrelated earlier work in the process (a 2 mm wall crossed by a moving box
was reported or missed depending on whether a shapely buffer had run before), and on BVH meshes it
missed that crossing outright. The hull bound above needs only FCL's static distance.
"""

from __future__ import annotations

import math
import threading

import fcl
import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from ...robots.mobile import circumscribed_radius
from ..cspace.minkowski import convex_decomposition
from ..result import Validation
from .paths import interpolate_se2
from .world import PolygonWorld, WorldError

# Face lists of the n-gon prisms (bottom face clockwise seen from above, top face, n side quads), by n:
# the same for every prism of n vertices, so built once.
_PRISM_FACES: dict[int, np.ndarray] = {}


def _prism(xy: np.ndarray, z0: float, z1: float) -> fcl.Convex:
    """An upright prism z ∈ [z0, z1] over the convex CCW polygon ``xy`` (n, 2)."""
    xy = np.asarray(xy, dtype=float)
    n = len(xy)
    flat = _PRISM_FACES.get(n)
    if flat is None:
        i = np.arange(n)
        j = (i + 1) % n
        sides = np.column_stack([np.full(n, 4), i, j, j + n, i + n]).ravel()
        flat = _PRISM_FACES[n] = np.concatenate([[n], i[::-1], [n], i + n, sides]).astype(np.int32)
    verts = np.empty((2 * n, 3))
    verts[:n, :2] = xy
    verts[n:, :2] = xy
    verts[:n, 2] = z0
    verts[n:, 2] = z1
    return fcl.Convex(verts, n + 2, flat)


def _ccw(p: Polygon) -> np.ndarray:
    return np.asarray(orient(p, 1.0).exterior.coords)[:-1]


def _tf(pose: np.ndarray) -> fcl.Transform:
    """The FCL transform of the planar pose (3,) (x m, y m, yaw rad): a turn about z (quaternion w, x, y, z)."""
    h = 0.5 * float(pose[2])
    return fcl.Transform(np.array([math.cos(h), 0.0, 0.0, math.sin(h)]), np.array([pose[0], pose[1], 0.0]))


def _placed(xy: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Robot-frame points (n, 2) placed at each of ``poses`` (K, 3) (x m, y m, yaw rad): world points (K·n, 2)."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    rot = np.empty((len(poses), 2, 2))  # row vectors: p @ [[c, s], [-s, c]] = R(yaw) p
    rot[:, 0, 0] = c
    rot[:, 0, 1] = s
    rot[:, 1, 0] = -s
    rot[:, 1, 1] = c
    return (xy @ rot + poses[:, None, :2]).reshape(-1, 2)


def _hull_ccw(pts: np.ndarray) -> np.ndarray:
    """Convex hull (K, 2) of points (n, 2) with positive area, counter-clockwise (GEOS)."""
    ring = shapely.get_coordinates(shapely.convex_hull(shapely.multipoints(pts)))[:-1]
    # A convex ring turns one way at every vertex: the first corner tells which.
    (ax, ay), (bx, by), (cx, cy) = ring[:3].tolist()
    return ring if (bx - ax) * (cy - by) - (by - ay) * (cx - bx) > 0 else ring[::-1]


# A contact is located to this much motion (m) of any footprint point; a graze that FCL cannot
# separate from touching at that scale counts as a contact (a conservative answer).
CONTACT_RESOLUTION_M = 1e-6


class FootprintChecker:
    """FCL objects for one world and one footprint, built once and queried many times.

    ``grow_m``: the footprint used for the pose queries ``collision``/``in_collision`` is offset outward by
    this much (mitred); ``clearance`` and ``sweep_bound`` always use the exact footprint.
    """

    def __init__(self, world: PolygonWorld, footprint: np.ndarray, grow_m: float = 0.0) -> None:
        if grow_m < 0:
            raise ValueError(f"grow_m must be >= 0 m, got {grow_m}")
        self.world = world
        self.footprint = np.asarray(footprint, dtype=float)
        self.grow_m = float(grow_m)
        self.radius = circumscribed_radius(self.footprint)
        exact = Polygon(self.footprint)
        # Convex pieces (robot frame, CCW) and each one's largest vertex radius (m), for sweep_bound.
        self._pieces = [_ccw(p) for p in convex_decomposition(exact)]
        self._piece_radius = [float(np.max(np.hypot(v[:, 0], v[:, 1]))) for v in self._pieces]
        self._exact = [fcl.CollisionObject(_prism(v, -0.25, 0.25), fcl.Transform()) for v in self._pieces]
        grown = exact.buffer(grow_m, join_style="mitre", mitre_limit=10.0) if grow_m > 0 else exact
        self._robot = self._robot_objects(grown) if grow_m > 0 else self._exact
        self._obstacles, self._names, self._outlines = _world_objects(world)
        self._lo = np.array([v.min(axis=0) for v in self._outlines])  # (K, 2) boxes of the outlines
        self._hi = np.array([v.max(axis=0) for v in self._outlines])
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(self._obstacles)
        self._manager.setup()
        self._request = fcl.DistanceRequest(enable_nearest_points=True)
        self.queries = 0  # FCL distance queries made so far
        # Where the last query came closest: the robot-side point (m, world frame) of its smallest FCL
        # distance; for the last hull_bound, with the index of the piece that set the bound.
        self.nearest: tuple[float, float] | None = None
        self.hull_nearest: tuple[int, tuple[float, float]] | None = None

    @staticmethod
    def _robot_objects(poly: Polygon) -> list[fcl.CollisionObject]:
        return [fcl.CollisionObject(_prism(_ccw(p), -0.25, 0.25), fcl.Transform()) for p in convex_decomposition(poly)]

    def _name_of(self, o: fcl.CollisionObject) -> str:
        """The obstacle or edge nearest to (or touching) the placed object ``o``."""
        d = [fcl.distance(o, ob, fcl.DistanceRequest(), fcl.DistanceResult()) for ob in self._obstacles]
        return self._names[int(np.argmin(d))] if d else "obstacle"

    def collision(self, pose: np.ndarray) -> str | None:
        """Name of an obstacle the (grown) footprint at ``pose`` (3,) touches, or None when free."""
        tf = _tf(pose)
        for o in self._robot:
            o.setTransform(tf)
            data = fcl.CollisionData()
            self._manager.collide(o, data, fcl.defaultCollisionCallback)
            if data.result.is_collision:
                # Name the obstacle (only on failure, so the per-object loop costs nothing normally).
                for ob, name in zip(self._obstacles, self._names, strict=True):
                    if fcl.collide(o, ob, fcl.CollisionRequest(), fcl.CollisionResult()):
                        return name
                return "obstacle"
        return None

    def in_collision(self, poses: np.ndarray) -> np.ndarray:
        """(N,) bool for (N, 3) poses."""
        return np.array([self.collision(p) is not None for p in np.asarray(poses, dtype=float).reshape(-1, 3)])

    def clearance(self, pose: np.ndarray) -> float:
        """Distance (m) from the exact footprint at ``pose`` to the nearest obstacle or edge (≤ 0 if touching)."""
        return self.clearance_bounds(pose)[0]

    def clearance_bounds(self, pose: np.ndarray) -> tuple[float, float]:
        """FCL's distance (m) of the exact footprint at ``pose`` (3,) and a certified lower bound on it
        (``certified_distance``)."""
        tf = _tf(pose)
        pose = np.asarray(pose, dtype=float)[None]
        est, low = math.inf, math.inf
        for o, v in zip(self._exact, self._pieces, strict=True):
            o.setTransform(tf)
            e, lo = self.certified_distance(o, _placed(v, pose))
            est, low = min(est, e), min(low, lo)
        return float(est), float(low)

    def certified_distance(self, o: fcl.CollisionObject, outline: np.ndarray) -> tuple[float, float]:
        """(FCL's distance, a certified lower bound) (m) from the placed convex prism ``o``, whose outline
        is ``outline`` (n, 2) (world frame), to the nearest obstacle or edge; both ≤ 0 when touching.

        FCL's GJK distance is the gap between two points of the shapes, so never below the true one,
        but it can stop above it (2e-5 m seen on hulls with nearly parallel edges). The bound: the
        pieces in increasing order of their bounding-box gap (a lower bound), each certified by the
        slab between the two outlines across FCL's nearest-point direction n (any unit n gives
        ``min n·b − max n·a ≤`` the distance), until the next box gap is above the smallest bound.
        """
        return self._certified(o, outline.min(axis=0), outline.max(axis=0), outline)

    def _certified(self, o: fcl.CollisionObject, lo: np.ndarray, hi: np.ndarray,
                   shape: np.ndarray | tuple[float, float, float, float, float]) -> tuple[float, float]:
        """``certified_distance`` for a placed convex object ``o`` whose plane section lies in the box
        [lo, hi] (2,) and is ``shape``: an outline (n, 2), or a stadium (ax, ay, bx, by, r) (m, world
        frame): the points within r of the segment from a to b."""
        self.queries += 1
        g = np.maximum(np.maximum(self._lo - hi, lo - self._hi), 0.0)  # (K, 2) per-axis gaps of the boxes
        gap = np.hypot(g[:, 0], g[:, 1])
        est = low = math.inf
        req = self._request
        for k in np.argsort(gap, kind="stable").tolist():
            if gap[k] >= low:
                break
            res = fcl.DistanceResult()
            d = float(fcl.distance(o, self._obstacles[k], req, res))
            if d <= 0:
                return d, d
            p, q = res.nearest_points
            nx, ny = float(q[0] - p[0]), float(q[1] - p[1])
            norm = math.hypot(nx, ny)
            slab = 0.0
            if norm > 0:
                n = np.array((nx, ny))
                if isinstance(shape, tuple):  # a stadium's support: its farther end plus r along n
                    ax, ay, bx, by, r = shape
                    top = max(ax * nx + ay * ny, bx * nx + by * ny) + r * norm
                else:
                    top = float((shape @ n).max())
                slab = (float((self._outlines[k] @ n).min()) - top) / norm
            if d < est:
                self.nearest = (float(p[0]), float(p[1]))
            est, low = min(est, d), min(low, max(slab, float(gap[k])))
        return est, min(low, est)

    def disc_bound(self, a: np.ndarray, b: np.ndarray, spread: float = 0.0) -> float:
        """A lower bound (m) on the exact footprint's distance to every obstacle and edge over any motion
        whose reference point stays within ``spread`` (m) of the straight segment from pose ``a`` to pose
        ``b`` (3,), whatever the yaw does (``spread = 0``: the reference point moves along ab).

        Every footprint point lies within ``radius`` (the circumscribed radius about the reference point)
        of it, so the motion stays in the stadium of radius ``radius + spread`` around ab: one FCL capsule
        (its axis in the plane; against the upright prisms its distance is the planar one), certified
        like every other distance. Never above the swept hulls' bound of a translation, often equal to
        the exact distance during a turn in place; ``> 0`` proves the motion free.
        """
        ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
        length, r = math.hypot(bx - ax, by - ay), self.radius + spread
        if length > 1e-9:
            # The quaternion (w, x, y, z) of the quarter turn about z × u that takes the capsule's axis
            # (local z) onto the segment's direction u.
            h = math.sqrt(0.5)
            q = np.array([h, -h * (by - ay) / length, h * (bx - ax) / length, 0.0])
            o = fcl.CollisionObject(fcl.Capsule(r, length), fcl.Transform(q, np.array([(ax + bx) / 2,
                                                                                      (ay + by) / 2, 0.0])))
        else:  # (almost) a turn in place: a ball covers the stadium
            r += length
            o = fcl.CollisionObject(fcl.Sphere(r), fcl.Transform(np.array([ax, ay, 0.0])))
        lo = np.array([min(ax, bx) - r, min(ay, by) - r])
        hi = np.array([max(ax, bx) + r, max(ay, by) + r])
        d = self._certified(o, lo, hi, (ax, ay, bx, by, r))[1]
        return float(d if d > 0 else min(d, 0.0))

    def _sweep_objects(self, poses: np.ndarray, turn2: float) -> list[tuple[fcl.CollisionObject, float]]:
        """Per piece: the hull of the piece placed at every pose (K, 3) (an FCL object) and the excess (m)
        ``r_P · turn2 / 8``, ``turn2`` the largest squared yaw change (rad²) of a segment between them."""
        out = []
        for v, r in zip(self._pieces, self._piece_radius, strict=True):
            hull = _hull_ccw(_placed(v, np.asarray(poses, dtype=float)))
            out.append((fcl.CollisionObject(_prism(hull, -0.25, 0.25), fcl.Transform()), r * turn2 / 8, hull))
        return out

    def sweep_bound(self, a: np.ndarray, b: np.ndarray) -> float:
        """A lower bound (m) on the exact footprint's distance to every obstacle and edge over the straight
        SE2 motion from pose ``a`` to pose ``b`` (3,) (yaw the short way); exact for a translation.
        ``> 0`` proves the motion free; ``≤ 0`` proves nothing for a turn."""
        turn = (float(b[2] - a[2]) + math.pi) % (2 * math.pi) - math.pi
        return self.hull_bound(np.array([a, b]), turn * turn)

    def hull_bound(self, poses: np.ndarray, turn2: float) -> float:
        """A lower bound (m) on the exact footprint's distance over a motion through the poses (K, 3),
        straight between consecutive ones with squared yaw changes ≤ ``turn2`` (rad²): every position
        of a piece lies in the hull of its placements at the poses, grown by ``r_P · turn2 / 8``."""
        best = math.inf
        self.hull_nearest = None
        for i, (o, excess, hull) in enumerate(self._sweep_objects(poses, turn2)):
            self.nearest = None
            d = self.certified_distance(o, hull)[1]
            if (d if d > 0 else min(d, 0.0)) - excess < best:
                best = (d if d > 0 else min(d, 0.0)) - excess
                self.hull_nearest = None if self.nearest is None else (i, self.nearest)
        return float(best)

    def sweep_contact(self, a: np.ndarray, b: np.ndarray) -> str:
        """The obstacle or edge nearest to (or touching) the swept hulls of the motion from ``a`` to ``b``."""
        objs = self._sweep_objects(np.array([a, b]), 0.0)
        d = [self.certified_distance(o, hull)[0] for o, _, hull in objs]
        return self._name_of(objs[int(np.argmin(d))][0])


def _world_objects(world: PolygonWorld) -> tuple[list[fcl.CollisionObject], list[str], list[np.ndarray]]:
    """FCL prisms of the obstacles' convex pieces and four walls along the map edges, with their names
    and outlines (n, 2) (m, world frame)."""
    objects: list[fcl.CollisionObject] = []
    names: list[str] = []
    outlines: list[np.ndarray] = []
    for k, ob in enumerate(world.obstacles):
        for piece in convex_decomposition(ob):
            outlines.append(_ccw(piece))
            objects.append(fcl.CollisionObject(_prism(outlines[-1], -1.0, 1.0), fcl.Transform()))
            names.append(f"obstacle[{k}]")
    x0, y0, x1, y1 = world.bounds
    t = max(1.0, world.size)
    walls = {"edge[xmin]": (x0 - t / 2, (y0 + y1) / 2, t, y1 - y0 + 2 * t),
             "edge[xmax]": (x1 + t / 2, (y0 + y1) / 2, t, y1 - y0 + 2 * t),
             "edge[ymin]": ((x0 + x1) / 2, y0 - t / 2, x1 - x0 + 2 * t, t),
             "edge[ymax]": ((x0 + x1) / 2, y1 + t / 2, x1 - x0 + 2 * t, t)}
    for name, (cx, cy, sx, sy) in walls.items():
        objects.append(fcl.CollisionObject(fcl.Box(sx, sy, 2.0), fcl.Transform(np.array([cx, cy, 0.0]))))
        names.append(name)
        outlines.append(np.array([[cx - sx / 2, cy - sy / 2], [cx + sx / 2, cy - sy / 2], [cx + sx / 2, cy + sy / 2],
                                  [cx - sx / 2, cy + sy / 2]]))
    return objects, names, outlines


def checker_for(world: PolygonWorld, footprint: np.ndarray) -> FootprintChecker:
    """The exact-footprint ``FootprintChecker`` of ``world``, built once per world, footprint and thread.

    Its FCL objects are moved by every query, so one checker must not serve two threads at once: the
    cache (kept on the world, dropped with it) is keyed by the thread too.
    """
    fp = np.ascontiguousarray(footprint, dtype=float)
    key = (fp.shape, fp.tobytes(), threading.get_ident())
    cache = world.__dict__.setdefault("_checkers", {})
    chk = cache.get(key)
    if chk is None:
        if len(cache) > 16:
            cache.clear()
        chk = cache[key] = FootprintChecker(world, fp)
    return chk


# The mobile clearance is found to 0.1 mm by default, like the arm validator's: with the swept-hull
# bound a straight run costs a query or two at any tolerance; turns next to an obstacle cost more.
MOBILE_CLEARANCE_TOL_M = 1e-4


def _segment_steps(path: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Per segment of ``path`` (M, 3): the step (M-1, 3) (yaw wrapped, the short way) and the motion
    bound ``L = |Δxy| + r |Δyaw|`` (M-1,) (m): no footprint point moves more than that over it."""
    step = np.diff(path, axis=0)
    step[:, 2] = (step[:, 2] + math.pi) % (2 * math.pi) - math.pi
    return step, np.linalg.norm(step[:, :2], axis=1) + radius * np.abs(step[:, 2])


def _spread(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance (m) of ``points`` (K, 2) from the segment ab (0 for K = 0)."""
    if len(points) == 0:
        return 0.0
    d = points - a
    ab = b - a
    den = float(ab @ ab)
    if den > 0:
        d -= np.clip(d @ (ab / den), 0.0, 1.0)[:, None] * ab
    return math.sqrt(float(np.einsum("ij,ij->i", d, d).max()))


# An interval over more segments than this is split without asking its hull bound (its disc bound
# first): the hull of placements around a corner of the path crosses the obstacle the path turns
# around, so the query rarely settles it and costs more the more waypoints it spans.
_HULL_SEGMENTS = 3

# Nor is it asked for a part of a turn sweeping more than this (rad): its hull takes up to
# _MAX_SUB_POSES placements (tens of vertices, the dearest FCL object here), while the halves a split
# makes are settled by their disc and Lipschitz bounds, or by the hull once they turn less.
_HULL_TURN_RAD = 0.1

# A turning interval's hull takes placements at most this far apart in yaw (rad), up to _MAX_SUB_POSES.
_SUB_TURN_RAD = 0.05
_MAX_SUB_POSES = 32


class PathSearch:
    """Bounds on the motion along an SE2 path (M >= 2, 3), over intervals of the path parameter
    τ ∈ [0, M − 1] (τ = segment index + fraction of it).

    Two lower bounds per interval, both cached, the cheap one asked first: ``disc`` (the stadium the
    circumscribed disc sweeps: one capsule per segment, or per part of a segment) and ``bound``
    (``hull_bound`` of the poses at its ends and at the waypoints inside it, the largest squared turn of
    the parts of segments it covers). An interval spanning several waypoints is split at its middle
    waypoint, one inside a segment at its midpoint, so a run of the path far from every obstacle is
    settled by one hull query however many waypoints it has, and a path that keeps its circumscribed
    disc off the obstacles (a point planner's, in the region grown by that radius) by one capsule per
    segment, turns included.
    """

    def __init__(self, chk: FootprintChecker, path: np.ndarray) -> None:
        self.chk, self.path = chk, path
        self.step, self.length = _segment_steps(path, chk.radius)
        self.turn2 = self.step[:, 2] ** 2
        self._in_place = (self.step[:, 0] == 0.0) & (self.step[:, 1] == 0.0)  # segments that only turn
        # Prefix counts of the segments that turn and of the waypoints where the direction changes (the
        # joins of segments k-1 and k, k >= 1), so ``straight`` is two look-ups.
        d = self.step[:, :2]
        cross = d[1:, 0] * d[:-1, 1] - d[1:, 1] * d[:-1, 0]
        bent = (np.abs(cross) > 1e-12 * self.length[1:] * self.length[:-1]) | (np.sum(d[1:] * d[:-1], axis=1) <= 0)
        self._bends = np.concatenate([[0], np.cumsum(self.turn2 > 0)])
        self._joins = np.concatenate([[0], np.cumsum(bent)])
        self._bounds: dict[tuple[float, float], float] = {}
        self._discs: dict[tuple[float, float], float] = {}
        self._probes: dict[tuple[float, float], float | None] = {}  # translations: where they come closest
        self._clear: dict[float, float] = {}

    def pose(self, tau: float) -> np.ndarray:
        s = min(int(tau), len(self.step) - 1)
        return self.path[s] + (tau - s) * self.step[s]

    def where(self, tau: float) -> tuple[int, float]:
        """(segment, fraction) of τ."""
        s = min(int(tau), len(self.step) - 1)
        return s, float(tau - s)

    def width(self, t0: float, t1: float) -> float:
        """A bound (m) on how far any footprint point moves over [t0, t1]."""
        s0, s1 = self.where(t0), self.where(t1)
        if s0[0] == s1[0]:
            return float(self.length[s0[0]] * (s1[1] - s0[1]))
        inner = float(self.length[s0[0] + 1:s1[0]].sum())
        return float(self.length[s0[0]] * (1 - s0[1]) + inner + self.length[s1[0]] * s1[1])

    def straight(self, t0: float, t1: float) -> bool:
        """Whether the motion over [t0, t1] is one translation: no segment it touches turns, and each
        goes on in the direction of the one before (a straight run of waypoints, e.g. along a grid row)."""
        s0, s1 = math.floor(t0), min(math.ceil(t1), len(self.step)) - 1
        return bool(self._bends[s1 + 1] - self._bends[s0] == 0 and self._joins[s1] - self._joins[s0] == 0)

    def hull_worth(self, t0: float, t1: float) -> bool:
        """Whether the hull bound of [t0, t1] is asked: when it touches at most ``_HULL_SEGMENTS`` segments
        (unless it lies in one that turns more than ``_HULL_TURN_RAD`` over it) or is straight (there
        the hull is exact: two placements however many waypoints lie between)."""
        k0, k1 = math.floor(t0), math.ceil(t1)
        if k1 - k0 == 1:
            return bool(self.turn2[k0] * (t1 - t0) ** 2 <= _HULL_TURN_RAD**2)
        return k1 - k0 <= _HULL_SEGMENTS or self.straight(t0, t1)

    def split(self, t0: float, t1: float) -> float:
        """The middle waypoint strictly inside (t0, t1), else the midpoint."""
        k0, k1 = math.floor(t0) + 1, math.ceil(t1) - 1
        return float((k0 + k1) // 2) if k0 <= k1 else 0.5 * (t0 + t1)

    def bound(self, t0: float, t1: float) -> float:
        """``hull_bound`` (m) of the motion over [t0, t1] (cached)."""
        key = (t0, t1)
        hit = self._bounds.get(key)
        if hit is None:
            k0, k1 = math.floor(t0) + 1, math.ceil(t1) - 1
            (s0, u0), (s1, u1) = self.where(t0), self.where(t1)
            if s1 > s0 and u1 == 0.0:
                s1, u1 = s1 - 1, 1.0  # t1 is the waypoint ending segment s1 - 1: nothing of s1 is covered
            # The squared turn of each (part of a) segment covered: a fraction f of a segment turns f Δ.
            frac = np.ones(s1 - s0 + 1)
            frac[0] -= u0
            frac[-1] -= 1.0 - u1  # (when s0 == s1 this leaves u1 - u0)
            turn2 = float((self.turn2[s0:s1 + 1] * frac**2).max(initial=0.0))
            if s0 == s1 and turn2 > _SUB_TURN_RAD**2:
                # Within one turning segment: the hull of placements every _SUB_TURN_RAD or less of it, so
                # the excess r Δ² / 8 is that of the sub-steps (more hull vertices cost GJK almost nothing).
                m = min(_MAX_SUB_POSES, math.ceil(math.sqrt(turn2) / _SUB_TURN_RAD))
                poses = self.path[s0] + (np.linspace(t0, t1, m + 1) - s0)[:, None] * self.step[s0]
                turn2 /= m * m
            elif self.straight(t0, t1):  # the inner placements lie in the hull of the two end ones
                poses = np.vstack([self.pose(t0), self.pose(t1)])
            else:
                poses = np.vstack([self.pose(t0), self.path[k0:k1 + 1], self.pose(t1)])
            hit = self._bounds[key] = self.chk.hull_bound(poses, turn2)
            if s0 == s1 and turn2 == 0.0 and self.chk.hull_nearest is not None:
                self._probes[key] = self._probe(t0, t1, *self.chk.hull_nearest)
        return hit

    def _probe(self, t0: float, t1: float, piece: int, point: tuple[float, float]) -> float | None:
        """For [t0, t1] inside one translation: the τ whose placement of ``piece`` holds ``point`` (its
        hull's point nearest an obstacle: where the motion comes closest), None at an end. The piece at
        fraction f is P_a + f v, so f is fixed by P's half-planes n·(x − f v) ≤ n·p_i."""
        a = self.pose(t0)
        v = self.pose(t1)[:2] - a[:2]
        ring = _placed(self.chk._pieces[piece], a[None])
        edge = np.roll(ring, -1, axis=0) - ring
        n = np.column_stack([edge[:, 1], -edge[:, 0]])  # outward normals of the CCW ring
        lhs, rhs = n @ v, n @ np.asarray(point) - np.einsum("ij,ij->i", n, ring)
        lo = max([0.0, *(rhs[lhs > 0] / lhs[lhs > 0]).tolist()])
        hi = min([1.0, *(rhs[lhs < 0] / lhs[lhs < 0]).tolist()])
        f = 0.5 * (lo + hi)
        return t0 + f * (t1 - t0) if lo <= hi + 1e-9 and 1e-3 < f < 1 - 1e-3 else None

    def clearance(self, tau: float) -> tuple[float, float]:
        """The exact footprint's distance (m) at τ and a certified lower bound on it (cached)."""
        hit = self._clear.get(tau)
        if hit is None:
            hit = self._clear[tau] = self.chk.clearance_bounds(self.pose(tau))
        return hit

    def disc(self, t0: float, t1: float) -> float:
        """``disc_bound`` (m) of the motion over [t0, t1] (cached): the stadium around the chord from
        the reference point at t0 to the one at t1, widened by the farthest waypoint inside from the
        chord (distance to a segment is convex, so the polyline between the waypoints is no farther)."""
        k0 = math.floor(t0)
        if math.ceil(t1) - k0 == 1 and self._in_place[k0]:
            t0, t1 = float(k0), float(k0 + 1)  # in a turn in place every part has the same ball
        key = (t0, t1)
        hit = self._discs.get(key)
        if hit is None:
            a, b = self.pose(t0), self.pose(t1)
            inner = self.path[math.floor(t0) + 1:math.ceil(t1), :2]
            hit = self._discs[key] = self.chk.disc_bound(a, b, _spread(inner, a[:2], b[:2]))
        return hit

    def first_contact(self) -> float | None:
        """The earliest τ where the footprint may touch an obstacle (to ``CONTACT_RESOLUTION_M`` of motion),
        or None when the bounds prove the whole motion free. Depth first, earlier halves first; an
        interval is free when its disc bound or (asked only then) its hull bound is positive."""
        stack = [(0.0, float(len(self.step)))]
        while stack:
            t0, t1 = stack.pop()
            if self.disc(t0, t1) > 0 or (self.hull_worth(t0, t1) and self.bound(t0, t1) > 0):
                continue
            if self.split(t0, t1) == 0.5 * (t0 + t1) and self.width(t0, t1) <= CONTACT_RESOLUTION_M:
                return t1
            tm = self.split(t0, t1)
            stack += [(tm, t1), (t0, tm)]
        return None

    def min_clearance(self, tol_m: float) -> tuple[float, float, float]:
        """(distance, certified lower bound, τ of the distance): the smallest exact-footprint distance (m)
        along the motion, to within ``tol_m``, by branch and bound on intervals keyed by the largest of
        the Lipschitz bound ``(d(t0) + d(t1) − width) / 2`` (distance is 1-Lipschitz in the motion of the
        footprint's points), the disc bound and the hull bound, the latter two asked only for the nodes
        the search reaches, in that order. Call after ``first_contact`` found none."""
        import heapq

        end = float(len(self.step))
        (d0, c0), (d1, c1) = self.clearance(0.0), self.clearance(end)
        best, at = (d0, 0.0) if d0 <= d1 else (d1, end)
        # Nodes: (lower bound, t0, t1, certified d(t0), certified d(t1), bounds included: 0 Lipschitz,
        # 1 + disc, 2 + hull).
        heap = [(0.5 * (c0 + c1 - self.width(0.0, end)), 0.0, end, c0, c1, 0)]
        lower = math.inf  # the smallest bound of the nodes settled without splitting
        while heap and heap[0][0] < best - tol_m:
            b, t0, t1, e0, e1, stage = heapq.heappop(heap)
            if stage < 2:
                more = self.disc(t0, t1) if stage == 0 else self.bound(t0, t1) if self.hull_worth(t0, t1) else -math.inf
                heapq.heappush(heap, (max(b, more), t0, t1, e0, e1, stage + 1))
                continue
            if self.width(t0, t1) <= 1e-9:
                lower = min(lower, b)
                continue
            tm = self._probes.get((t0, t1)) or self.split(t0, t1)
            dm, em = self.clearance(tm)
            if dm < best:
                best, at = dm, tm
            for a, c, ea, ec in ((t0, tm, e0, em), (tm, t1, em, e1)):
                lip = 0.5 * (ea + ec - self.width(a, c))
                heapq.heappush(heap, (max(b, lip), a, c, ea, ec, 0))
        if heap:
            lower = min(lower, heap[0][0])
        return float(best), float(min(lower, best)), at


def validate_se2_path(world: PolygonWorld, footprint: np.ndarray, path: np.ndarray, *, eps_m: float = 0.01,
                      continuous: bool = True, clearance_tol_m: float = MOBILE_CLEARANCE_TOL_M) -> Validation:
    """Validate an SE2 path (M, 3) for ``footprint`` in ``world`` by FCL.

    ``continuous=True``: every segment's whole motion is proved free by the swept-hull bound (module
    docstring) for the exact footprint, or its first contact is located (to ``CONTACT_RESOLUTION_M``).
    ``continuous=False``: the exact footprint at samples ``eps_m`` (m) of motion apart only (a naive
    check that thin obstacles between samples can defeat). ``details`` names the first failing
    segment, its pose and the obstacle. ``min_clearance_m`` is the exact footprint's smallest distance to
    an obstacle or edge along the whole motion, found to within ``clearance_tol_m`` (m)
    (``clearance_along``), with ``min_clearance_segment``/``_fraction`` and the certified
    ``min_clearance_bound_m``; for a colliding path, the distance at the contact (≤ 0).
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != 3 or len(path) < 1 or not np.all(np.isfinite(path)):
        raise WorldError(f"an SE2 path must be a finite (M>=1, 3) array, got shape {path.shape}")
    if eps_m <= 0 or clearance_tol_m <= 0:
        raise ValueError(f"eps_m and clearance_tol_m must be > 0 m, got {eps_m}, {clearance_tol_m}")
    chk = checker_for(world, footprint)
    spent = chk.queries
    if not continuous:
        return _validate_sampled(chk, path, eps_m)
    how = f"fcl:swept-hull(exact footprint, contact to {CONTACT_RESOLUTION_M:g} m)"
    if len(path) == 1:
        hit = chk.collision(path[0])
        if hit is not None:
            return _invalid(chk, how, 0, path[0], hit, 1)
        d = chk.clearance(path[0])
        return Validation(valid=True, collision_free=True, min_clearance_m=d, within_limits=True,
                          checked_at=how + f"+clearance(tol={clearance_tol_m:g} m)", details={"segments": 0},
                          min_clearance_segment=0, min_clearance_fraction=0.0, min_clearance_bound_m=d)
    search = PathSearch(chk, path)
    tau = search.first_contact()
    if tau is not None:
        s, u = search.where(tau)
        back = search.pose(max(float(s), tau - CONTACT_RESOLUTION_M / max(float(search.length[s]), 1e-300)))
        return _invalid(chk, how, s, search.pose(tau), chk.sweep_contact(back, search.pose(tau)), len(path))
    best, bound, tau = search.min_clearance(clearance_tol_m)
    s, u = search.where(tau)
    return Validation(valid=True, collision_free=True, min_clearance_m=best, within_limits=True,
                      checked_at=how + f"+clearance(tol={clearance_tol_m:g} m)",
                      details={"segments": len(path) - 1, "evaluations": chk.queries - spent},
                      min_clearance_segment=s, min_clearance_fraction=u, min_clearance_bound_m=bound)


def _invalid(chk: FootprintChecker, how: str, segment: int, pose: np.ndarray, contact: str, n: int) -> Validation:
    return Validation(valid=False, collision_free=False, min_clearance_m=min(chk.clearance(pose), 0.0),
                      within_limits=True, checked_at=how,
                      details={"segment": segment, "pose": np.asarray(pose).tolist(), "contact": contact,
                               "waypoints": n})


def _validate_sampled(chk: FootprintChecker, path: np.ndarray, eps_m: float) -> Validation:
    """The naive check: the exact footprint at samples ``eps_m`` (m) of motion apart, nothing between."""
    dense, seg = interpolate_se2(path, eps_m, chk.radius)
    how = f"fcl:discrete({eps_m:g} m)"
    for pose, s in zip(dense, seg, strict=True):
        hit = chk.collision(pose)
        if hit is not None:
            return _invalid(chk, how, int(s), pose, hit, len(path))
    clear = min(chk.clearance(p) for p in dense)
    return Validation(valid=True, collision_free=True, min_clearance_m=float(clear), within_limits=True,
                      checked_at=how, details={"samples": len(dense), "segments": max(len(path) - 1, 0)})
