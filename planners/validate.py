"""The one validator every planner's final check goes through (python-fcl).

A path is a sequence of waypoints (M, dof), joined by straight lines in joint space. It is
valid when every waypoint is within the joint limits (inclusive: MBM goals sit exactly on a
limit; straight segments between in-limit waypoints stay in the limit box) and the whole
motion is collision-free, self-collision included, with the robot's allowed-collision matrix.

**Resolution from the robot.** For a revolute joint j, a point p beyond it moves at speed
``|q̇_j| · dist(p, axis_j) ≤ |q̇_j| · |p − x_j|`` (x_j any point of the axis), a prismatic
joint moves it at ``|q̇_j|``. ``joint_reach`` bounds ``|p − x_j|`` over every configuration
and every collision-geometry point beyond joint j, using that consecutive joint-axis points
are fixed in the body between them: ``R_j = max(reach of body j from x_j, |x_{j+1} − x_j| +
R_{j+1})``. So a joint step Δq moves no point more than ``Σ_j R_j |Δq_j|`` (m), and a segment
is sampled with ``ceil(Σ_j R_j |Δq_j| / eps)`` steps: no point moves more than ``eps``
between two samples (two links approach each other by at most 2·eps).

**Continuous check.** Each segment is cut into sub-segments over which no point moves more
than ``ccd_step_m`` (default 0.02 m); on each, every robot geometry is swept with
``fcl.continuousCollide`` (screw motion between its two poses, conservative advancement)
against the obstacles and the non-allowed robot geometries it may reach (moving pairs are
swept together). Which pairs may touch is decided by the scene's compiled broad phase with
every geometry's bounding box and sphere grown by ``geometry_weights · |Δq|``, the bound on
how far any of its points moves over the sub-segment: a pair is swept only when the grown
volumes overlap at both ends of the sub-segment (the true motion stays inside both). FCL
is approximate in two places, handled so:
(1) the true motion of a link between two configurations is not a screw motion, but over a
sub-segment both the true and the screw trajectory of every point stay within
``ccd_step_m`` of its start, and the dense discrete samples (spacing ``eps``) cover the rest;
(2) FCL's conservative advancement misses rotating BVH meshes (checked: a rotating mesh
cube crossing a 1 mm wall is reported free with linear and screw motion), so in the
continuous check every mesh, on the robot or in the world, is replaced by its convex hull
(``fcl.Convex``), which encloses it: this can only add collisions, never remove one.
Screw motion was checked to catch a rotating convex body and two crossing moving bodies.

Frames and units: the robot base frame, metres, radians. ``Validation.details`` names the
first failure: ``stage`` ("limits" | "discrete" | "continuous" | "velocity" | …), the
``segment`` index (waypoint i → i+1), the ``configuration``, the ``pair`` of names, or the
violated ``joint`` with its value and limit.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import fcl
import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Shape, Sphere
from motionkit.robots.model import ArmModel

from .result import Validation
from .scene import Scene, fcl_geometry, shape_bounding_sphere


class ValidationInputError(ValueError):
    """A path, trajectory or configuration batch of the wrong shape, or non-finite values."""


# ---- motion bound from the robot -----------------------------------------------------------


@dataclass(frozen=True)
class MotionBound:
    """Per-joint displacement weights of a robot.

    ``weights`` (dof,): a joint step Δq moves no collision-geometry point more than
    ``weights · |Δq|`` metres. ``geometry_weights`` (G, dof): the same, restricted to the
    joints that move geometry g (zero for joints that do not move it).
    """

    weights: np.ndarray
    geometry_weights: np.ndarray

    def displacement(self, dq) -> float:
        """Upper bound (m) on how far any point moves for the joint step ``dq`` (dof,)."""
        return float(self.weights @ np.abs(np.asarray(dq, dtype=float)))


_BOUNDS: dict[tuple[str, int], tuple[tuple, MotionBound]] = {}


def _extreme_points(shape: Shape, pose: np.ndarray) -> tuple[np.ndarray, float]:
    """Points (P, 3) in the world and a radius r such that the shape lies within r of their hull."""
    R, p = pose[:3, :3], pose[:3, 3]
    if isinstance(shape, Box):
        h = 0.5 * np.asarray(shape.size, dtype=float)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        return corners @ R.T + p, 0.0
    if isinstance(shape, Sphere):
        return p[None], float(shape.radius)
    if isinstance(shape, Cylinder | Capsule):
        ends = np.array([[0, 0, -0.5 * shape.length], [0, 0, 0.5 * shape.length]])
        return ends @ R.T + p, float(shape.radius)
    if isinstance(shape, Mesh):
        return np.asarray(shape.vertices, dtype=float) @ R.T + p, 0.0
    c, r = shape_bounding_sphere(shape)
    return (R @ c + p)[None], r


def motion_bound(robot: ArmModel) -> MotionBound:
    """The displacement weights of ``robot`` (computed once per robot object, then cached).

    Joint axes are found from the robot's own ``link_poses`` (a finite rotation of joint j
    about its axis leaves the axis fixed), so this works for DH and URDF arms alike, serial
    chains and trees (Baxter's two arms) alike.
    """
    # Catalog robots are shallow copies sharing one geometry tuple: key the cache on it.
    key = (robot.name, id(robot.geometries))
    hit = _BOUNDS.get(key)
    if hit is not None and hit[0] is robot.geometries:
        return hit[1]
    bound = _compute_motion_bound(robot)
    _BOUNDS[key] = (robot.geometries, bound)
    return bound


def _compute_motion_bound(robot: ArmModel) -> MotionBound:
    n = robot.dof
    lo, hi = robot.limits.lower, robot.limits.upper
    q0 = np.asarray(robot.home, dtype=float)
    L0 = np.asarray(robot.link_poses(q0))
    geoms = robot.geometries
    G = len(geoms)
    pts = [_extreme_points(g.shape, L0[g.link] @ np.asarray(g.offset, dtype=float)) for g in geoms]
    moved: list[set[int]] = []
    axis_dir = np.zeros((n, 3))
    cands: list[np.ndarray] = []  # candidate points x_j on each axis (fixed in the bodies around it)
    for j in range(n):
        q1 = q0.copy()
        q1[j] += 0.5 if robot.revolute[j] else 0.05
        L1 = np.asarray(robot.link_poses(q1))
        change = np.abs(L1 - L0).reshape(len(L0), -1).max(axis=1) > 1e-9
        links = set(np.flatnonzero(change).tolist())
        if not links:
            raise ValueError(f"{robot.name}: joint {robot.joint_names[j]} moves no link")
        moved.append(links)
        k = min(links)
        if robot.revolute[j]:
            D = L1[k] @ np.linalg.inv(L0[k])
            R = D[:3, :3]
            # Points x with R x + t = x lie on the rotation axis; lstsq gives the one nearest the origin.
            a0 = np.linalg.lstsq(np.eye(3) - R, D[:3, 3], rcond=None)[0]
            u = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
            u /= np.linalg.norm(u)
            axis_dir[j] = u
            origins = L0[:, :3, 3]
            # Project every link origin on the axis: one of them sits near the physical joint.
            cands.append(np.vstack([a0, a0 + np.outer((origins - a0) @ u, u)]))
        else:
            cands.append(L0[k][:3, 3][None])
    children = _joint_children(robot, moved)
    # Prismatic joints slide the bodies beyond them: distances measured at q0 grow by the travel.
    travel = np.where(robot.revolute, 0.0, np.maximum(hi - q0, q0 - lo))

    def body(j: int) -> list[int]:
        beyond = set().union(*(moved[c] for c in children[j]))
        return [i for i, g in enumerate(geoms) if g.link in moved[j] and g.link not in beyond]

    # point_reach[j][c]: max |p - x| over every geometry point beyond joint j and every
    # configuration, x = cands[j][c]. The axis points of a joint and of each child joint are fixed
    # in the body between them, so the triangle inequality through any x' on a child's axis gives
    # a configuration-free bound (a tree: each child branch is bounded on its own).
    point_reach: list[np.ndarray] = [np.zeros(0)] * n
    weights = np.ones(n)
    for j in sorted(range(n), key=lambda k: len(moved[k])):  # leaves first
        X = cands[j]
        own = np.zeros(len(X))
        own_line = 0.0
        for i in body(j):
            P, r = pts[i]
            own = np.maximum(own, np.linalg.norm(P[None] - X[:, None], axis=2).max(axis=1) + r)
            if robot.revolute[j]:
                rel = P - X[0]
                perp = rel - np.outer(rel @ axis_dir[j], axis_dir[j])
                own_line = max(own_line, float(np.linalg.norm(perp, axis=1).max()) + r)
        reach = own
        for c in children[j]:
            Xn = cands[c]
            through = np.linalg.norm(X[:, None] - Xn[None], axis=2) + travel[c] + point_reach[c][None]
            reach = np.maximum(reach, through.min(axis=1))
            if robot.revolute[j]:
                rel = Xn - X[0]
                perp = np.linalg.norm(rel - np.outer(rel @ axis_dir[j], axis_dir[j]), axis=1)
                own_line = max(own_line, float((perp + travel[c] + point_reach[c]).min()))
        point_reach[j] = reach
        # A revolute joint moves a point at |q̇| times its distance to the axis line.
        weights[j] = own_line if robot.revolute[j] else 1.0
    gw = np.zeros((G, n))
    for i, g in enumerate(geoms):
        for j in range(n):
            if g.link in moved[j]:
                gw[i, j] = weights[j]
    return MotionBound(weights=weights, geometry_weights=gw)


def _joint_children(robot: ArmModel, moved: list[set[int]]) -> list[list[int]]:
    """The joints directly beyond each joint of a tree: k is a child of j when j moves every link k
    moves and no joint lies between them. The moved-link sets of a tree's joints are nested or
    disjoint; anything else (a closed loop, a joint model we misread) raises ValueError."""
    n = len(moved)
    for a in range(n):
        for b in range(a + 1, n):
            if moved[a] & moved[b] and not (moved[a] <= moved[b] or moved[b] <= moved[a]):
                raise ValueError(f"{robot.name}: not a kinematic tree (joints {robot.joint_names[a]} and "
                                 f"{robot.joint_names[b]} move overlapping but unnested sets of links)")
    below = [[k for k in range(n) if k != j and moved[k] < moved[j]] for j in range(n)]
    return [[k for k in below[j] if not any(moved[k] < moved[m] for m in below[j])] for j in range(n)]


def joint_step_for(robot: ArmModel, eps_m: float) -> float:
    """Largest joint step (rad or m, applied to every joint at once) moving no point more than ``eps_m``."""
    if not eps_m > 0:
        raise ValidationInputError(f"eps_m must be positive, got {eps_m}")
    return float(eps_m / motion_bound(robot).weights.sum())


def densify_path(robot: ArmModel, path, eps_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples of ``path`` (M, dof) such that no point moves more than ``eps_m`` between two.

    Returns ``samples`` (K, dof), ``segment`` (K,) int (the segment each sample starts or lies
    on; the last waypoint gets M-2) and ``fraction`` (K,) in [0, 1] along that segment.
    """
    path = np.asarray(path, dtype=float)
    if len(path) == 1:
        return path.copy(), np.zeros(1, dtype=int), np.zeros(1)
    w = motion_bound(robot).weights
    dq = np.diff(path, axis=0)
    steps = np.maximum(1, np.ceil(np.abs(dq) @ w / eps_m).astype(int))
    seg = np.repeat(np.arange(len(dq)), steps)
    start = np.repeat(np.cumsum(steps) - steps, steps)
    frac = (np.arange(steps.sum()) - start) / steps[seg]
    samples = path[seg] + frac[:, None] * dq[seg]
    samples = np.vstack([samples, path[-1]])
    return samples, np.append(seg, len(dq) - 1), np.append(frac, 1.0)


# ---- inputs -------------------------------------------------------------------------------


def _as_scene(scene_or_robot) -> Scene:
    if isinstance(scene_or_robot, Scene):
        if scene_or_robot.robot is None:
            raise ValidationInputError("the scene has no robot: use scene.with_robot(robot)")
        return scene_or_robot
    if isinstance(scene_or_robot, ArmModel):
        return Scene((), scene_or_robot)
    raise ValidationInputError(f"expected a Scene with a robot or an ArmModel, got {type(scene_or_robot).__name__}")


def _as_path(robot: ArmModel, path, what: str = "path") -> np.ndarray:
    try:
        P = np.asarray(path, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValidationInputError(f"{what}: not a numeric array ({exc})") from None
    if P.ndim != 2 or P.shape[1] != robot.dof or P.shape[0] < 1:
        raise ValidationInputError(f"{what}: expected shape (M, {robot.dof}) with M >= 1, got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise ValidationInputError(f"{what}: contains non-finite values")
    return P


def _limit_failure(robot: ArmModel, P: np.ndarray, label: str = "waypoint") -> dict | None:
    ok = robot.limits.within(P)
    if np.all(ok):
        return None
    i = int(np.flatnonzero(~ok)[0])
    j, value, lo, hi = robot.limits.violations(P[i])[0]
    return {
        "stage": "limits",
        label: i,
        "joint": robot.joint_names[j],
        "value": value,
        "lower": lo,
        "upper": hi,
        "configuration": P[i].tolist(),
    }


# ---- public validators ----------------------------------------------------------------------


def validate_configurations(scene_or_robot, Q, *, clearance: bool = True) -> Validation:
    """Limits and collision of each configuration of ``Q`` (N, dof) (or one (dof,)).

    With an ``ArmModel`` instead of a Scene, self-collision is still checked (no obstacles).
    ``min_clearance_m`` is the smallest signed distance over the configurations (when
    ``clearance``). ``details["colliding"]`` lists the indices in collision.
    """
    scene = _as_scene(scene_or_robot)
    robot = scene.robot
    Q = np.asarray(Q, dtype=float)
    P = _as_path(robot, Q[None] if Q.ndim == 1 else Q, "configurations")
    details: dict = {}
    fail = _limit_failure(robot, P, "index")
    within = fail is None
    if fail:
        details.update(fail)
    hits = scene.in_collision_batch(P)
    free = not hits.any()
    if not free:
        k = int(np.flatnonzero(hits)[0])
        details.setdefault("stage", "collision")
        details["colliding"] = np.flatnonzero(hits).tolist()
        details["first_colliding"] = {
            "index": k,
            "configuration": P[k].tolist(),
            "pairs": scene.contacts(P[k]),
        }
    min_clear = None
    if clearance:
        d = [scene.min_distance(q) for q in P]
        k = int(np.argmin([x[0] for x in d]))
        min_clear = float(d[k][0])
        details["closest_pair"] = list(d[k][1])
    return Validation(
        valid=bool(within and free),
        collision_free=bool(free),
        min_clearance_m=min_clear,
        within_limits=bool(within),
        checked_at="fcl:discrete(configurations)",
        details=details,
    )


def validate_path(
    scene_or_robot,
    path,
    *,
    eps_m: float = 0.005,
    continuous: bool = True,
    discrete: bool = True,
    ccd_step_m: float = 0.02,
    clearance: bool = True,
) -> Validation:
    """Validate the piecewise-linear joint path ``path`` (M, dof); see the module docstring.

    ``eps_m`` (m): discrete resolution (no point moves more than this between samples).
    ``continuous``: FCL continuous collision per sub-segment of at most ``ccd_step_m`` (m)
    of point motion. ``discrete=False`` runs the continuous check alone (used by tests to
    show each check on its own). ``min_clearance_m`` is the smallest signed distance at the
    waypoints (negative at the first colliding sample when the path collides).
    """
    scene = _as_scene(scene_or_robot)
    robot = scene.robot
    P = _as_path(robot, path)
    if not eps_m > 0 or not ccd_step_m > 0:
        raise ValidationInputError(f"eps_m and ccd_step_m must be positive, got {eps_m}, {ccd_step_m}")
    how = []
    if discrete:
        how.append(f"discrete(eps={eps_m:g} m)")
    if continuous:
        how.append(f"continuous(screw, step={ccd_step_m:g} m)")
    if not how:
        raise ValidationInputError("validate_path: enable discrete and/or continuous checking")
    checked_at = "fcl:" + "+".join(how)
    details: dict = {"waypoints": len(P)}
    fail = _limit_failure(robot, P)
    within = fail is None
    if fail:
        details.update(fail)
    collision = None
    if discrete:
        samples, seg, frac = densify_path(robot, P, eps_m)
        details["samples"] = len(samples)
        hits = scene.in_collision_batch(samples)
        if hits.any():
            k = int(np.flatnonzero(hits)[0])
            collision = {
                "stage": "discrete",
                "segment": int(seg[k]),
                "fraction": float(frac[k]),
                "configuration": samples[k].tolist(),
                "pairs": scene.contacts(samples[k]),
            }
    if continuous and collision is None and len(P) > 1:
        collision = _sweeper(scene).first_collision(P, ccd_step_m)
    free = collision is None
    if collision:
        details.setdefault("stage", collision["stage"])
        details["collision"] = collision
    min_clear = None
    if clearance:
        if collision is not None and collision["stage"] == "discrete":
            d, pair = scene.min_distance(np.asarray(collision["configuration"]))
            min_clear, details["closest_pair"] = float(min(d, 0.0)), list(pair)
        else:
            dist, pairs = clearance_profile(scene, P)
            k = int(np.argmin(dist))
            min_clear, details["closest_pair"] = float(dist[k]), list(pairs[k])
            if collision is not None:
                min_clear = min(min_clear, 0.0)
    return Validation(
        valid=bool(within and free),
        collision_free=bool(free),
        min_clearance_m=min_clear,
        within_limits=bool(within),
        checked_at=checked_at,
        details=details,
    )


def validate_trajectory(
    scene_or_robot,
    times,
    positions,
    velocities=None,
    accelerations=None,
    jerks=None,
    *,
    eps_m: float = 0.005,
    continuous: bool = True,
    rate_tolerance: float = 1e-6,
    clearance: bool = True,
) -> Validation:
    """Validate a timed trajectory sampled at ``times`` (K,) s with ``positions`` (K, dof).

    ``velocities``/``accelerations``/``jerks`` (K, dof), when given, are checked against the
    robot's limits (inclusive, relative tolerance ``rate_tolerance``); when omitted, the
    velocity is checked by finite differences of the positions (which bound the mean speed
    between samples, so sample densely). The positions are then validated as a path (straight
    segments between samples) with ``validate_path``. Times must increase strictly.
    """
    scene = _as_scene(scene_or_robot)
    robot = scene.robot
    P = _as_path(robot, positions, "positions")
    t = np.asarray(times, dtype=float).reshape(-1)
    if t.shape != (len(P),) or not np.all(np.isfinite(t)):
        raise ValidationInputError(f"times: expected {len(P)} finite values, got shape {t.shape}")
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise ValidationInputError("times must increase strictly")
    lim = robot.limits
    rate_checks = []
    if velocities is not None:
        rate_checks.append(("velocity", _as_path(robot, velocities, "velocities"), lim.velocity, t))
    elif len(P) > 1:
        rate_checks.append(("velocity", np.diff(P, axis=0) / np.diff(t)[:, None], lim.velocity, t[:-1]))
    if accelerations is not None:
        rate_checks.append(("acceleration", _as_path(robot, accelerations, "accelerations"), lim.acceleration, t))
    if jerks is not None:
        rate_checks.append(("jerk", _as_path(robot, jerks, "jerks"), lim.jerk, t))
    rate_fail = None
    for name, values, bound, tt in rate_checks:
        if len(values) != len(tt):
            raise ValidationInputError(f"{name}: expected {len(tt)} rows, got {len(values)}")
        over = np.abs(values) > bound * (1.0 + rate_tolerance) + 1e-12
        if over.any():
            i, j = map(int, np.argwhere(over)[0])
            rate_fail = {
                "stage": name,
                "time": float(tt[i]),
                "index": i,
                "joint": robot.joint_names[j],
                "value": float(values[i, j]),
                "limit": float(bound[j]),
            }
            break
    v = validate_path(scene, P, eps_m=eps_m, continuous=continuous, clearance=clearance)
    details = dict(v.details)
    within = bool(v.within_limits) and rate_fail is None
    if rate_fail:
        details.setdefault("stage", rate_fail["stage"])
        details["rate_violation"] = rate_fail
    return Validation(
        valid=bool(within and v.collision_free),
        collision_free=v.collision_free,
        min_clearance_m=v.min_clearance_m,
        within_limits=within,
        checked_at=v.checked_at + "+limits(position,rates)",
        details=details,
    )


def clearance_profile(scene: Scene, path) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """Signed minimum distance (M,) m at each waypoint of ``path`` (M, dof) and the closest pair of each."""
    scene = _as_scene(scene)
    P = _as_path(scene.robot, path)
    out = [scene.min_distance(q) for q in P]
    return np.array([d for d, _ in out]), [pair for _, pair in out]


# ---- continuous collision -------------------------------------------------------------------


def _hull(shape: Mesh) -> fcl.Convex:
    """The convex hull of a mesh as an ``fcl.Convex`` (encloses the mesh)."""
    from scipy.spatial import ConvexHull

    V = np.asarray(shape.vertices, dtype=float)
    hull = ConvexHull(V)
    remap = -np.ones(len(V), dtype=int)
    remap[hull.vertices] = np.arange(len(hull.vertices))
    faces = remap[hull.simplices]
    # Outward orientation: FCL's GJK support functions only need the vertices, but keep faces consistent.
    centre = V[hull.vertices].mean(axis=0)
    HV = V[hull.vertices]
    normals = np.cross(HV[faces[:, 1]] - HV[faces[:, 0]], HV[faces[:, 2]] - HV[faces[:, 0]])
    flip = np.einsum("ij,ij->i", normals, HV[faces[:, 0]] - centre) < 0
    faces[flip] = faces[flip][:, ::-1]
    flat = np.hstack([np.full((len(faces), 1), 3), faces]).reshape(-1)
    return fcl.Convex(HV, len(faces), flat)


def _ccd_geometry(shape: Shape):
    """The geometry swept in continuous checks: primitives as they are, meshes as their hull."""
    if not isinstance(shape, Mesh):
        return fcl_geometry(shape)
    from scipy.spatial import QhullError

    try:
        return _hull(shape)
    except QhullError:
        # A flat or degenerate mesh has no 3-D hull: sweep its (slightly thickened) bounding box.
        V = np.asarray(shape.vertices, dtype=float)
        lo, hi = V.min(axis=0) - 1e-6, V.max(axis=0) + 1e-6
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        return _hull(Mesh(vertices=corners, faces=np.zeros((0, 3), dtype=int), source=shape.source))


def _transform(T: np.ndarray) -> fcl.Transform:
    return fcl.Transform(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


_SWEEPERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _sweeper(scene: Scene) -> _Sweeper:
    s = _SWEEPERS.get(scene)
    if s is None:
        s = _SWEEPERS[scene] = _Sweeper(scene)
    return s


class _Sweeper:
    """Continuous-collision objects of one scene, built once (hulls for meshes).

    The broad phase is the scene's compiled one (``scene._broad``) with every geometry's
    bounding box and sphere grown by its motion bound over the sub-segment: the true motion
    keeps every point of geometry g within that bound of both its start and its end position,
    so a pair is swept only when the grown volumes overlap at both ends. The hulls lie inside
    the same bounding boxes as the meshes they replace.
    """

    def __init__(self, scene: Scene) -> None:
        robot = scene.robot
        # No reference back to the scene: it keys the weak cache of sweepers.
        self.bound = motion_bound(robot)
        self.robot_objects = [fcl.CollisionObject(_ccd_geometry(g.shape)) for g in robot.geometries]
        self.world_objects = []
        self.world_end = []
        for o in scene.obstacles:
            obj = fcl.CollisionObject(_ccd_geometry(o.shape))
            obj.setRotation(o.pose[:3, :3])
            obj.setTranslation(o.pose[:3, 3])
            self.world_objects.append(obj)
            self.world_end.append(_transform(o.pose))
        broad = scene._broad
        self.broad = broad
        G, O = len(self.robot_objects), len(self.world_objects)
        # Per candidate pair c (the scene's pair table): the moving object, and the other side
        # (a static obstacle with its fixed end transform, or a second moving geometry).
        self.first = broad.first
        self.second = broad.second
        self.other = [self.world_objects[o] for _ in range(G) for o in range(O)]
        self.other += [self.robot_objects[b] for b in broad.second[G * O :]]
        self.other_end = [self.world_end[o] for _ in range(G) for o in range(O)] + [None] * (len(broad.second) - G * O)
        self.request = fcl.ContinuousCollisionRequest(
            ccd_motion_type=fcl.CCDMotionType.CCDM_SCREW,
            ccd_solver_type=fcl.CCDSolverType.CCDC_CONSERVATIVE_ADVANCEMENT,
        )

    def first_collision(self, P: np.ndarray, step_m: float) -> dict | None:
        """The first contact along path ``P`` (M, dof), or None when every sub-segment sweeps free."""
        gw = self.bound.geometry_weights  # (G, dof)
        dq = np.diff(P, axis=0)
        n_sub = np.maximum(1, np.ceil((np.abs(dq) @ self.bound.weights) / step_m).astype(int))
        seg = np.repeat(np.arange(len(dq)), n_sub)
        start = np.repeat(np.cumsum(n_sub) - n_sub, n_sub)
        f0 = (np.arange(n_sub.sum()) - start) / n_sub[seg]
        f1 = f0 + 1.0 / n_sub[seg]
        # Sub-segment s runs from boundary s to boundary s + 1: FK once per boundary.
        Qb = np.vstack([P[seg] + f0[:, None] * dq[seg], P[-1]])
        delta = np.abs(np.diff(Qb, axis=0)) @ gw.T  # (S, G): no point of geometry g moves farther on s
        LR, Lp = self.broad.robot.link_frames(Qb)
        R0, p0, hit0 = self.broad.place_links(LR[:-1], Lp[:-1], delta)
        R1, p1, hit1 = self.broad.place_links(LR[1:], Lp[1:], delta)
        rows, cols = np.nonzero(hit0 & hit1)
        objects, first, second = self.robot_objects, self.first, self.second
        other, other_end, request = self.other, self.other_end, self.request
        placed = [-1] * len(objects)
        ends: list = [None] * len(objects)
        for s, c in zip(rows.tolist(), cols.tolist(), strict=True):
            a, b = first[c], second[c]
            for g in (a, b) if b >= 0 else (a,):
                if placed[g] != s:
                    objects[g].setRotation(R0[s, g])
                    objects[g].setTranslation(p0[s, g])
                    ends[g] = fcl.Transform(R1[s, g], p1[s, g])
                    placed[g] = s
            res = fcl.ContinuousCollisionResult()
            fcl.continuousCollide(objects[a], ends[a], other[c], ends[b] if b >= 0 else other_end[c], request, res)
            if res.is_collide:
                pair = self.broad.pair_names[c]
                return self._report(P, seg[s], f0[s], f1[s], float(res.time_of_contact), pair)
        return None

    @staticmethod
    def _report(P, seg, f0, f1, toc, pair) -> dict:
        f = float(f0 + toc * (f1 - f0))
        q = P[seg] + f * (P[seg + 1] - P[seg])
        return {
            "stage": "continuous",
            "segment": int(seg),
            "fraction": f,
            "configuration": q.tolist(),
            "pair": pair,
            "pairs": [pair],
        }
