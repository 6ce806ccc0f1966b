"""FCL validation of SE2 paths for a base footprint among polygon obstacles (the final check).

The footprint (cut into convex pieces) becomes extruded convex prisms z ∈ [-0.25, 0.25] m; each obstacle
(cut into convex pieces) a prism z ∈ [-1, 1] m; the map edges four walls. Convex prisms make FCL's GJK
report containment, not only surface crossings.

Motion model between waypoints: x, y and yaw (shortest way) interpolated linearly. The path is sampled
so that no footprint point travels more than ``eps_m`` between samples; every point of the swept body is
then within ``eps_m / 2`` of its place at the nearer sample, so checking the footprint *grown* by
``eps_m / 2`` (mitred, containing the round offset) at every sample proves the whole motion free —
a continuous guarantee, conservative by ``eps_m / 2``.

Why not ``fcl.continuousCollide``: with python-fcl 0.7.0.11 its conservative advancement on convex prisms
gave answers that depended on unrelated earlier work in the process (a 2 mm wall crossed by a moving box
was reported or missed depending on whether a shapely buffer had run before), and on BVH meshes it
missed that crossing outright. The sampled swept check above does not depend on it.
"""

from __future__ import annotations

import math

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
    xy = np.asarray(xy, dtype=float)
    n = len(xy)
    verts = np.vstack([np.column_stack([xy, np.full(n, z0)]), np.column_stack([xy, np.full(n, z1)])])
    faces = [list(range(n))[::-1], list(range(n, 2 * n))]
    faces += [[i, (i + 1) % n, (i + 1) % n + n, i + n] for i in range(n)]
    flat = np.concatenate([[len(f)] + f for f in faces]).astype(np.int32)
    return fcl.Convex(verts, len(faces), flat)


def _ccw(p: Polygon) -> np.ndarray:
    return np.asarray(orient(p, 1.0).exterior.coords)[:-1]


def _rotz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _tf(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(_rotz(float(pose[2])), np.array([pose[0], pose[1], 0.0]))


class FootprintChecker:
    """FCL objects for one world and one footprint, built once and queried many times.

    ``grow_m``: the footprint used for collision queries is offset outward by this much (mitred);
    ``clearance`` always measures the exact footprint.
    """

    def __init__(self, world: PolygonWorld, footprint: np.ndarray, grow_m: float = 0.0) -> None:
        if grow_m < 0:
            raise ValueError(f"grow_m must be >= 0 m, got {grow_m}")
        self.world = world
        self.footprint = np.asarray(footprint, dtype=float)
        self.grow_m = float(grow_m)
        self.radius = circumscribed_radius(self.footprint)
        exact = Polygon(self.footprint)
        self._exact = self._robot_objects(exact)
        grown = exact.buffer(grow_m, join_style="mitre", mitre_limit=10.0) if grow_m > 0 else exact
        self._robot = self._robot_objects(grown) if grow_m > 0 else self._exact
        self._obstacles: list[fcl.CollisionObject] = []
        self._names: list[str] = []
        for k, ob in enumerate(world.obstacles):
            for piece in convex_decomposition(ob):
                self._obstacles.append(fcl.CollisionObject(_prism(_ccw(piece), -1.0, 1.0), fcl.Transform()))
                self._names.append(f"obstacle[{k}]")
        x0, y0, x1, y1 = world.bounds
        t = max(1.0, world.size)
        walls = {"edge[xmin]": (x0 - t / 2, (y0 + y1) / 2, t, y1 - y0 + 2 * t),
                 "edge[xmax]": (x1 + t / 2, (y0 + y1) / 2, t, y1 - y0 + 2 * t),
                 "edge[ymin]": ((x0 + x1) / 2, y0 - t / 2, x1 - x0 + 2 * t, t),
                 "edge[ymax]": ((x0 + x1) / 2, y1 + t / 2, x1 - x0 + 2 * t, t)}
        for name, (cx, cy, sx, sy) in walls.items():
            self._obstacles.append(fcl.CollisionObject(fcl.Box(sx, sy, 2.0), fcl.Transform(np.array([cx, cy, 0.0]))))
            self._names.append(name)
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(self._obstacles)
        self._manager.setup()

    @staticmethod
    def _robot_objects(poly: Polygon) -> list[fcl.CollisionObject]:
        return [fcl.CollisionObject(_prism(_ccw(p), -0.25, 0.25), fcl.Transform()) for p in convex_decomposition(poly)]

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
            data = fcl.DistanceData()
            self._manager.distance(o, data, fcl.defaultDistanceCallback)
            best = min(best, data.result.min_distance)
        return float(best)


# The mobile clearance is found to 1 mm by default (the arm validator's is 0.1 mm): a base often
# drives along a wall at a nearly constant distance, where the Lipschitz search needs about
# (path length) / (2 tol) distance queries; 1 mm keeps a grid planner's validation near 0.1 s.
MOBILE_CLEARANCE_TOL_M = 1e-3


def validate_se2_path(world: PolygonWorld, footprint: np.ndarray, path: np.ndarray, *, eps_m: float = 0.01,
                      continuous: bool = True, clearance_tol_m: float = MOBILE_CLEARANCE_TOL_M) -> Validation:
    """Validate an SE2 path (M, 3) for ``footprint`` in ``world`` by FCL.

    ``continuous=True``: the swept check (footprint grown by ``eps_m / 2`` at samples ``eps_m`` apart),
    which covers the motion between samples. ``continuous=False``: the exact footprint at the samples
    only (a naive check that thin obstacles between samples can defeat). ``details`` names the first
    failing segment, its pose and the obstacle. ``min_clearance_m`` is the exact footprint's smallest
    distance to an obstacle or edge along the whole motion, found to within ``clearance_tol_m`` (m)
    (``clearance_along``), with ``min_clearance_segment``/``_fraction`` and the certified
    ``min_clearance_bound_m``; for a colliding path, the distance at the first colliding sample.
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != 3 or len(path) < 1 or not np.all(np.isfinite(path)):
        raise WorldError(f"an SE2 path must be a finite (M>=1, 3) array, got shape {path.shape}")
    if eps_m <= 0 or clearance_tol_m <= 0:
        raise ValueError(f"eps_m and clearance_tol_m must be > 0 m, got {eps_m}, {clearance_tol_m}")
    chk = FootprintChecker(world, footprint, grow_m=eps_m / 2 if continuous else 0.0)
    dense, seg = interpolate_se2(path, eps_m, chk.radius)
    how = f"fcl:swept(samples {eps_m:g} m, footprint +{eps_m / 2:g} m)" if continuous else \
        f"fcl:discrete({eps_m:g} m)"
    for pose, s in zip(dense, seg, strict=True):
        hit = chk.collision(pose)
        if hit is not None:
            return Validation(valid=False, collision_free=False, min_clearance_m=min(chk.clearance(pose), 0.0),
                              within_limits=True, checked_at=how,
                              details={"segment": int(s), "pose": pose.tolist(), "contact": hit,
                                       "samples": len(dense)})
    # The clearance search starts from the waypoints, not the dense samples: most of a path is far
    # from every obstacle, and the Lipschitz bound settles those segments without a query inside.
    clear = np.array([chk.clearance(p) for p in path])
    best, bound, k, u = clearance_along(chk, path, clear, clearance_tol_m)
    return Validation(valid=True, collision_free=True, min_clearance_m=best, within_limits=True,
                      checked_at=how + f"+clearance(tol={clearance_tol_m:g} m)",
                      details={"samples": len(dense), "segments": max(len(path) - 1, 0)},
                      min_clearance_segment=min(k, max(len(path) - 2, 0)),
                      min_clearance_fraction=float(u if k < len(path) - 1 else 1.0 if len(path) > 1 else 0.0),
                      min_clearance_bound_m=bound)


def clearance_along(chk: FootprintChecker, dense: np.ndarray, clear: np.ndarray,
                    tol_m: float) -> tuple[float, float, int, float]:
    """Smallest exact-footprint distance (m) along the motion through the poses ``dense`` (S, 3).

    ``clear`` (S,): the distances at those poses. Between poses k and k + 1 the pose moves
    linearly (yaw the short way) and no footprint point moves more than ``L_k = |Δxy| + r |Δyaw|``
    (r the footprint's circumscribed radius), so the distance is ``L_k``-Lipschitz in the fraction u
    and ``d ≥ (d_a + d_b − L_k (u_b − u_a)) / 2`` on an interval: a branch and bound on these
    intervals finds the minimum to within ``tol_m``. Returns (distance, certified lower bound,
    sample index k, fraction u in [0, 1] towards sample k + 1) of the minimum.
    """
    import heapq

    k = int(np.argmin(clear))
    best, at = float(clear[k]), (k, 0.0)
    if len(dense) == 1:
        return best, best, k, 0.0
    step = np.diff(dense, axis=0)
    step[:, 2] = (step[:, 2] + math.pi) % (2 * math.pi) - math.pi
    L = np.linalg.norm(step[:, :2], axis=1) + chk.radius * np.abs(step[:, 2])
    heap = [(0.5 * (clear[i] + clear[i + 1] - L[i]), i, 0.0, 1.0, clear[i], clear[i + 1]) for i in range(len(L))]
    heapq.heapify(heap)
    lower = best
    while heap and heap[0][0] < best - tol_m:
        bound, i, u0, u1, d0, d1 = heapq.heappop(heap)
        if L[i] * (u1 - u0) <= 1e-9:
            lower = min(lower, bound)
            continue
        um = 0.5 * (u0 + u1)
        dm = chk.clearance(dense[i] + um * step[i])
        if dm < best:
            best, at = dm, (i, um)
        for a, b, da, db in ((u0, um, d0, dm), (um, u1, dm, d1)):
            heapq.heappush(heap, (max(bound, 0.5 * (da + db - L[i] * (b - a))), i, a, b, da, db))
    if heap:
        lower = min(lower, heap[0][0])
    return float(best), float(min(lower, best)), at[0], at[1]
