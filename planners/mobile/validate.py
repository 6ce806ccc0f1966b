"""FCL validation of SE2 paths for a base footprint among polygon obstacles (the final check).

The footprint (cut into convex pieces) becomes extruded convex prisms z ∈ [-0.25, 0.25] m; each obstacle
(cut into convex pieces) becomes a prism z ∈ [-1, 1] m, and the map edges become four walls. Convex
prisms make FCL's GJK report containment, not only surface crossings. A path is checked
(1) discretely along the validator's motion model — x, y and yaw interpolated linearly between
waypoints — so that no footprint point moves more than ``eps_m`` between samples, and (2) continuously:
``fcl.continuousCollide`` with linear motion (``CCDM_LINEAR``: translation and rotation interpolated
about the reference point, the same motion model) by conservative advancement, per waypoint segment,
against every obstacle piece whose box overlaps the segment's swept box.
"""

from __future__ import annotations

import math

import fcl
import numpy as np
from shapely.geometry import Polygon

from ...robots.mobile import circumscribed_radius
from ..cspace.minkowski import convex_decomposition
from ..result import Validation
from .paths import interpolate_se2, wrap_angle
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
    from shapely.geometry.polygon import orient

    return np.asarray(orient(p, 1.0).exterior.coords)[:-1]


def _rotz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _tf(pose: np.ndarray) -> fcl.Transform:
    return fcl.Transform(_rotz(float(pose[2])), np.array([pose[0], pose[1], 0.0]))


class FootprintChecker:
    """FCL objects for one world and one footprint, built once and queried many times."""

    def __init__(self, world: PolygonWorld, footprint: np.ndarray) -> None:
        self.world = world
        self.footprint = np.asarray(footprint, dtype=float)
        self.radius = circumscribed_radius(self.footprint)
        self._robot = [fcl.CollisionObject(_prism(_ccw(p), -0.25, 0.25), fcl.Transform())
                       for p in convex_decomposition(Polygon(self.footprint))]
        self._obstacles: list[fcl.CollisionObject] = []
        self._names: list[str] = []
        self._boxes: list[np.ndarray] = []
        for k, ob in enumerate(world.obstacles):
            for piece in convex_decomposition(ob):
                self._obstacles.append(fcl.CollisionObject(_prism(_ccw(piece), -1.0, 1.0), fcl.Transform()))
                self._names.append(f"obstacle[{k}]")
                self._boxes.append(np.array(piece.bounds))
        x0, y0, x1, y1 = world.bounds
        t = max(1.0, world.size)
        walls = {"edge[xmin]": (x0 - t / 2, (y0 + y1) / 2, t, y1 - y0 + 2 * t),
                 "edge[xmax]": (x1 + t / 2, (y0 + y1) / 2, t, y1 - y0 + 2 * t),
                 "edge[ymin]": ((x0 + x1) / 2, y0 - t / 2, x1 - x0 + 2 * t, t),
                 "edge[ymax]": ((x0 + x1) / 2, y1 + t / 2, x1 - x0 + 2 * t, t)}
        for name, (cx, cy, sx, sy) in walls.items():
            self._obstacles.append(fcl.CollisionObject(fcl.Box(sx, sy, 2.0), fcl.Transform(np.array([cx, cy, 0.0]))))
            self._names.append(name)
            self._boxes.append(np.array([cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2]))
        self._boxes_arr = np.array(self._boxes)
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(self._obstacles)
        self._manager.setup()

    def _place(self, pose: np.ndarray) -> None:
        tf = _tf(pose)
        for o in self._robot:
            o.setTransform(tf)

    def collision(self, pose: np.ndarray) -> str | None:
        """Name of an obstacle the footprint at ``pose`` (3,) touches, or None when free."""
        self._place(pose)
        for o in self._robot:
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
        """Distance (m) from the footprint at ``pose`` to the nearest obstacle or edge (≤ 0 if touching)."""
        self._place(pose)
        best = math.inf
        for o in self._robot:
            data = fcl.DistanceData()
            self._manager.distance(o, data, fcl.defaultDistanceCallback)
            best = min(best, data.result.min_distance)
        return float(best)

    def segment_collision(self, p0: np.ndarray, p1: np.ndarray, confirm_m: float = 1e-3,
                          fine_m: float = 5e-4) -> tuple[str | None, int]:
        """Continuous check of the linear SE2 motion p0 → p1: (name of an obstacle hit or None, false alarms).

        FCL's conservative advancement on convex prisms occasionally reports a contact on a motion that
        stays clear (its result depended on earlier queries in our runs). A reported hit is therefore
        confirmed: the footprint at the time of contact must be within ``confirm_m`` of that obstacle, or a
        discrete re-check of the segment every ``fine_m`` must find the contact; otherwise it is counted
        as a false alarm and ignored.
        """
        r = self.radius
        lo = np.minimum(p0[:2], p1[:2]) - r
        hi = np.maximum(p0[:2], p1[:2]) + r
        b = self._boxes_arr
        near = np.nonzero((b[:, 0] <= hi[0]) & (b[:, 2] >= lo[0]) & (b[:, 1] <= hi[1]) & (b[:, 3] >= lo[1]))[0]
        if len(near) == 0:
            return None, 0
        p1u = np.array([p1[0], p1[1], p0[2] + wrap_angle(p1[2] - p0[2])])
        t0, t1 = _tf(p0), _tf(p1u)
        req = fcl.ContinuousCollisionRequest()
        req.ccd_motion_type = fcl.CCDMotionType.CCDM_LINEAR
        req.ccd_solver_type = fcl.CCDSolverType.CCDC_CONSERVATIVE_ADVANCEMENT
        alarms = 0
        for o in self._robot:
            for k in near:
                o.setTransform(t0)
                res = fcl.ContinuousCollisionResult()
                fcl.continuousCollide(o, t1, self._obstacles[k], self._obstacles[k].getTransform(), req, res)
                if not res.is_collide:
                    continue
                if self._confirm(o, k, p0, p1u, float(res.time_of_contact), confirm_m, fine_m):
                    return self._names[k], alarms
                alarms += 1
        return None, alarms

    def _confirm(self, o, k: int, p0: np.ndarray, p1: np.ndarray, toc: float, confirm_m: float,
                 fine_m: float) -> bool:
        ob = self._obstacles[k]
        if 0.0 <= toc <= 1.0:
            o.setTransform(_tf(p0 + toc * (p1 - p0)))
            if fcl.distance(o, ob, fcl.DistanceRequest(), fcl.DistanceResult()) <= confirm_m:
                return True
        dense, _ = interpolate_se2(np.vstack([p0, p1]), fine_m, self.radius)
        for q in dense:
            o.setTransform(_tf(q))
            if fcl.collide(o, ob, fcl.CollisionRequest(), fcl.CollisionResult()):
                return True
        return False


def validate_se2_path(world: PolygonWorld, footprint: np.ndarray, path: np.ndarray, *, eps_m: float = 0.01,
                      continuous: bool = True, checker: FootprintChecker | None = None) -> Validation:
    """Validate an SE2 path (M, 3) for ``footprint`` in ``world`` by FCL (discrete + continuous).

    ``details`` names the first failing segment, its pose and the obstacle hit; ``min_clearance_m``
    is the smallest footprint–obstacle distance over the discrete samples.
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[1] != 3 or len(path) < 1 or not np.all(np.isfinite(path)):
        raise WorldError(f"an SE2 path must be a finite (M>=1, 3) array, got shape {path.shape}")
    chk = checker or FootprintChecker(world, footprint)
    dense, seg = interpolate_se2(path, eps_m, chk.radius)
    how = f"fcl:discrete({eps_m:g} m)" + ("+continuous(linear SE2)" if continuous else "")
    min_clear = math.inf
    for pose, s in zip(dense, seg, strict=True):
        hit = chk.collision(pose)
        if hit is not None:
            return Validation(valid=False, collision_free=False, min_clearance_m=0.0, within_limits=True,
                              checked_at=how, details={"segment": int(s), "pose": pose.tolist(), "contact": hit,
                                                       "samples": len(dense)})
        min_clear = min(min_clear, chk.clearance(pose))
    alarms = 0
    if continuous:
        for s in range(len(path) - 1):
            hit, n = chk.segment_collision(path[s], path[s + 1])
            alarms += n
            if hit is not None:
                return Validation(valid=False, collision_free=False, min_clearance_m=min_clear, within_limits=True,
                                  checked_at=how, details={"segment": s, "contact": hit, "mode": "continuous"})
    return Validation(valid=True, collision_free=True, min_clearance_m=float(min_clear), within_limits=True,
                      checked_at=how, details={"samples": len(dense), "segments": max(len(path) - 1, 0),
                                               "ccd_false_alarms": alarms})
