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
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from ...robots.mobile import circumscribed_radius
from ..cspace.minkowski import convex_decomposition
from ..result import Validation
from .paths import interpolate_se2
from .world import PolygonWorld, WorldError


def _prism(xy: np.ndarray, z0: float, z1: float) -> fcl.Convex:
    """An upright prism z ∈ [z0, z1] over the convex CCW polygon ``xy`` (n, 2)."""
    xy = np.asarray(xy, dtype=float)
    n = len(xy)
    verts = np.vstack([np.column_stack([xy, np.full(n, z0)]), np.column_stack([xy, np.full(n, z1)])])
    i = np.arange(n)
    j = (i + 1) % n
    sides = np.column_stack([np.full(n, 4), i, j, j + n, i + n]).ravel()
    flat = np.concatenate([[n], i[::-1], [n], i + n, sides]).astype(np.int32)
    return fcl.Convex(verts, n + 2, flat)


def _ccw(p: Polygon) -> np.ndarray:
    return np.asarray(orient(p, 1.0).exterior.coords)[:-1]


def _rotz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _tf(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(_rotz(float(pose[2])), np.array([pose[0], pose[1], 0.0]))


def _placed(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Robot-frame points (n, 2) placed at ``pose`` (x m, y m, yaw rad): world points (n, 2)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return xy @ np.array([[c, s], [-s, c]]) + pose[:2]


def _hull_ccw(pts: np.ndarray) -> np.ndarray:
    """Convex hull (K, 2) of points (n, 2), counter-clockwise (Andrew's monotone chain)."""
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(seq):
        out: list = []
        for q in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    rows = pts.tolist()
    lower, upper = half(rows), half(rows[::-1])
    return np.array(lower[:-1] + upper[:-1])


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
        self._obstacles, self._names = _world_objects(world)
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(self._obstacles)
        self._manager.setup()
        self.queries = 0  # FCL distance queries made so far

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
        tf = _tf(pose)
        best = math.inf
        for o in self._exact:
            o.setTransform(tf)
            best = min(best, self._distance(o))
        return float(best)

    def _sweep_objects(self, a: np.ndarray, b: np.ndarray) -> list[tuple[fcl.CollisionObject, float]]:
        """Per piece: its hull placed at poses ``a`` and ``b`` (an FCL object) and the excess (m) of the
        turn, ``r_P Δ² / 8`` (the module docstring)."""
        turn = (float(b[2] - a[2]) + math.pi) % (2 * math.pi) - math.pi
        out = []
        for v, r in zip(self._pieces, self._piece_radius, strict=True):
            hull = _hull_ccw(np.vstack([_placed(v, a), _placed(v, b)]))
            out.append((fcl.CollisionObject(_prism(hull, -0.25, 0.25), fcl.Transform()), r * turn * turn / 8))
        return out

    def sweep_bound(self, a: np.ndarray, b: np.ndarray) -> float:
        """A lower bound (m) on the exact footprint's distance to every obstacle and edge over the straight
        SE2 motion from pose ``a`` to pose ``b`` (3,) (yaw the short way); exact for a translation.
        ``> 0`` proves the motion free; ``≤ 0`` proves nothing for a turn."""
        best = math.inf
        for o, excess in self._sweep_objects(a, b):
            d = self._distance(o)
            best = min(best, d - excess if d > 0 else min(d, 0.0) - excess)
        return float(best)

    def sweep_contact(self, a: np.ndarray, b: np.ndarray) -> str:
        """The obstacle or edge nearest to (or touching) the swept hulls of the motion from ``a`` to ``b``."""
        objs = [o for o, _ in self._sweep_objects(a, b)]
        d = [self._distance(o) for o in objs]
        return self._name_of(objs[int(np.argmin(d))])

    def _distance(self, o: fcl.CollisionObject) -> float:
        """FCL distance (m) from the placed object ``o`` to the nearest obstacle or edge (≤ 0: touching)."""
        self.queries += 1
        data = fcl.DistanceData()
        self._manager.distance(o, data, fcl.defaultDistanceCallback)
        return float(data.result.min_distance)


def _world_objects(world: PolygonWorld) -> tuple[list[fcl.CollisionObject], list[str]]:
    """FCL prisms of the obstacles' convex pieces and four walls along the map edges, with their names."""
    objects: list[fcl.CollisionObject] = []
    names: list[str] = []
    for k, ob in enumerate(world.obstacles):
        for piece in convex_decomposition(ob):
            objects.append(fcl.CollisionObject(_prism(_ccw(piece), -1.0, 1.0), fcl.Transform()))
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
    return objects, names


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


def first_contact(chk: FootprintChecker, a: np.ndarray, step: np.ndarray, length_m: float) -> float | None:
    """The earliest fraction u ∈ [0, 1] of the motion ``a + u · step`` where the footprint may touch an
    obstacle (to ``CONTACT_RESOLUTION_M`` of motion; ``length_m`` bounds any point's motion over it),
    or None when ``sweep_bound`` proves it free. Depth first, earlier halves first."""
    stack = [(0.0, 1.0)]
    while stack:
        u0, u1 = stack.pop()
        if chk.sweep_bound(a + u0 * step, a + u1 * step) > 0:
            continue
        if length_m * (u1 - u0) <= CONTACT_RESOLUTION_M:
            return u1
        um = 0.5 * (u0 + u1)
        stack += [(um, u1), (u0, um)]
    return None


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
    step, length = _segment_steps(path, chk.radius)
    roots = np.array([chk.sweep_bound(path[i], path[i + 1]) for i in range(len(step))])
    hit = chk.collision(path[0]) if len(path) == 1 else None
    if hit is not None:
        return _invalid(chk, how, 0, path[0], hit, len(path))
    for i in np.flatnonzero(roots <= 0):
        u = first_contact(chk, path[i], step[i], float(length[i]))
        if u is not None:
            pose = path[i] + u * step[i]
            near = max(0.0, u - CONTACT_RESOLUTION_M / max(float(length[i]), 1e-300))
            return _invalid(chk, how, int(i), pose, chk.sweep_contact(path[i] + near * step[i], pose), len(path))
    # The clearance search starts from the waypoints: the hull bounds settle most segments unsplit.
    clear = np.array([chk.clearance(p) for p in path])
    best, bound, k, u = clearance_along(chk, path, clear, clearance_tol_m, roots)
    return Validation(valid=True, collision_free=True, min_clearance_m=best, within_limits=True,
                      checked_at=how + f"+clearance(tol={clearance_tol_m:g} m)",
                      details={"segments": max(len(path) - 1, 0), "evaluations": chk.queries - spent},
                      min_clearance_segment=min(k, max(len(path) - 2, 0)),
                      min_clearance_fraction=float(u if k < len(path) - 1 else 1.0 if len(path) > 1 else 0.0),
                      min_clearance_bound_m=bound)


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


def clearance_along(chk: FootprintChecker, dense: np.ndarray, clear: np.ndarray, tol_m: float,
                    roots: np.ndarray | None = None) -> tuple[float, float, int, float]:
    """Smallest exact-footprint distance (m) along the motion through the poses ``dense`` (S, 3).

    ``clear`` (S,): the distances at those poses; ``roots`` (S-1,): each segment's ``sweep_bound``
    (computed here when None). Between poses k and k + 1 the pose moves linearly (yaw the short way)
    and no footprint point moves more than ``L_k = |Δxy| + r |Δyaw|`` (r the footprint's circumscribed
    radius), so the distance is ``L_k``-Lipschitz in the fraction u and ``d ≥ (d_a + d_b − L_k (u_b − u_a)) / 2``
    on an interval; the interval's ``sweep_bound`` is a second lower bound (exact for translations). A
    branch and bound on intervals keyed by the larger of the two finds the minimum to within ``tol_m``.
    Returns (distance, certified lower bound, sample index k, fraction u in [0, 1] towards sample k + 1).
    """
    import heapq

    k = int(np.argmin(clear))
    best, at = float(clear[k]), (k, 0.0)
    if len(dense) == 1:
        return best, best, k, 0.0
    step, L = _segment_steps(dense, chk.radius)
    if roots is None:
        roots = np.array([chk.sweep_bound(dense[i], dense[i + 1]) for i in range(len(L))])
    # Nodes: (lower bound, segment, u0, u1, d(u0), d(u1), sweep bound included?).
    heap = [(max(roots[i], 0.5 * (clear[i] + clear[i + 1] - L[i])), i, 0.0, 1.0, clear[i], clear[i + 1], True)
            for i in range(len(L))]
    heapq.heapify(heap)
    lower = best
    while heap and heap[0][0] < best - tol_m:
        bound, i, u0, u1, d0, d1, swept = heapq.heappop(heap)
        if not swept:  # the hull bound only for the nodes the search reaches
            b = max(bound, chk.sweep_bound(dense[i] + u0 * step[i], dense[i] + u1 * step[i]))
            heapq.heappush(heap, (b, i, u0, u1, d0, d1, True))
            continue
        if L[i] * (u1 - u0) <= 1e-9:
            lower = min(lower, bound)
            continue
        um = 0.5 * (u0 + u1)
        dm = chk.clearance(dense[i] + um * step[i])
        if dm < best:
            best, at = dm, (i, um)
        for a, b, da, db in ((u0, um, d0, dm), (um, u1, dm, d1)):
            heapq.heappush(heap, (max(bound, 0.5 * (da + db - L[i] * (b - a))), i, a, b, da, db, False))
    if heap:
        lower = min(lower, heap[0][0])
    return float(best), float(min(lower, best)), at[0], at[1]
