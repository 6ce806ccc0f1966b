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

**Continuous check and clearance along the motion.** ``planners.clearance`` runs a
branch and bound on FCL's exact distances (the real geometry: a mesh as its BVH model, or as
its convex hull only where the mesh is convex; hulls of the others serve as cheap lower bounds)
over every segment and every candidate pair, with the Lipschitz
constant these same weights give (a pair's distance changes by at most ``gw · |Δq|`` per unit
of the segment fraction). It finds the smallest signed distance along the whole motion to
within ``clearance_tol_m`` (``Validation.min_clearance_m``, where it occurs, and a certified
lower bound), and so decides the continuous motion: free when the bound is positive, colliding
at an instant only where FCL's exact check at that instant finds a contact. (It replaces
``fcl.continuousCollide``: conservative advancement missed rotating BVH meshes, and on
convex hulls, which enclose the meshes, it reported contacts, such as the UR5's forearm
against its wrist, at instants the exact check finds free.) With ``clearance=False`` the
search stops at the first contact found (a yes/no continuous check).

Frames and units: the robot base frame, metres, radians. ``Validation.details`` names the
first failure: ``stage`` ("limits" | "discrete" | "continuous" | "velocity" | …), the
``segment`` index (waypoint i → i+1), the ``configuration``, the ``pair`` of names, or the
violated ``joint`` with its value and limit.
"""

from __future__ import annotations

import contextlib
import contextvars
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Shape, Sphere
from motionkit.robots.model import ArmModel

from .budget import ValidationTimeout
from .clearance import CLEARANCE_TOLERANCE_M, motion_clearance
from .payloads import ValidationFailure
from .result import Validation
from .scene import Scene, shape_bounding_sphere


class ValidationInputError(ValueError):
    """A path, trajectory or configuration batch of the wrong shape, or non-finite values."""


# The deadline (``time.perf_counter`` value) of the validations run inside ``validation_deadline``.
_DEADLINE: contextvars.ContextVar[float | None] = contextvars.ContextVar("validation_deadline", default=None)
# Discrete samples checked per kernel call between two reads of the deadline.
_DISCRETE_CHUNK = 2048
# The discrete check's first pass takes every this many samples (``_first_discrete_hit``).
_DISCRETE_STRIDE = 8


@contextlib.contextmanager
def validation_deadline(deadline: float | None) -> Iterator[None]:
    """Every ``validate_path`` (and ``validate_trajectory``) call inside the block that is given no
    ``deadline`` of its own uses this one: a stage that validates through code it does not own
    (time parameterization) still ends with the run. The innermost block wins."""
    token = _DEADLINE.set(deadline)
    try:
        yield
    finally:
        _DEADLINE.reset(token)


# ---- motion bound from the robot -----------------------------------------------------------


@dataclass(frozen=True)
class MotionBound:
    """Per-joint displacement weights of a robot.

    ``weights`` (dof,): a joint step Δq moves no collision-geometry point more than
    ``weights · |Δq|`` metres. ``geometry_weights`` (G, dof): the same for the points of
    geometry g alone (its largest distance to each axis; zero for joints that do not move it),
    so never above ``weights``. ``geometry_moves`` (G, dof) bool: joint j moves geometry g.
    """

    weights: np.ndarray
    geometry_weights: np.ndarray
    geometry_moves: np.ndarray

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
    moves = np.array([[g.link in moved[j] for j in range(n)] for g in geoms], dtype=bool).reshape(G, n)
    parent = {c: j for j in range(n) for c in children[j]}
    gw = np.zeros((G, n))
    for i in range(G):
        gw[i] = _geometry_reach(robot, pts[i], moves[i], cands, axis_dir, travel, parent)
    return MotionBound(weights=weights, geometry_weights=gw, geometry_moves=moves)


def _geometry_reach(robot: ArmModel, points, moves: np.ndarray, cands: list, axis_dir: np.ndarray,
                    travel: np.ndarray, parent: dict[int, int]) -> np.ndarray:
    """Per joint j moving one geometry, the largest distance of its points to axis j (m; 1 for prismatic).

    The recursion of ``_compute_motion_bound`` restricted to this geometry's points ``(P, r)``:
    from the joint of its own body down to the base along its ancestors (``parent``: joint ->
    the joint directly before it; a tree's other branches do not move it), through the axis
    points fixed in the bodies between (a configuration-free bound).
    """
    n = len(moves)
    out = np.zeros(n)
    if not moves.any():
        return out
    P, r = points
    # the joint whose body carries the geometry: the one moving it that has no descendant moving it
    k = next(j for j in np.flatnonzero(moves) if not any(parent.get(m) == j for m in np.flatnonzero(moves)))
    reach = np.linalg.norm(P[None] - cands[k][:, None], axis=2).max(axis=1) + r  # per candidate x_k
    if robot.revolute[k]:
        rel = P - cands[k][0]
        out[k] = float(np.linalg.norm(rel - np.outer(rel @ axis_dir[k], axis_dir[k]), axis=1).max()) + r
    else:
        out[k] = 1.0
    c = k
    while c in parent:
        j = parent[c]
        X, Xn = cands[j], cands[c]
        if robot.revolute[j]:
            rel = Xn - X[0]
            perp = np.linalg.norm(rel - np.outer(rel @ axis_dir[j], axis_dir[j]), axis=1)
            out[j] = float((perp + travel[c] + reach).min())
        else:
            out[j] = 1.0
        reach = (np.linalg.norm(X[:, None] - Xn[None], axis=2) + travel[c] + reach[None]).min(axis=1)
        c = j
    return out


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


def prepare_validation(scene: Scene) -> None:
    """Build what every validation of ``scene`` reuses: the robot's motion bound and the scene's
    FCL objects for distance queries (mesh hulls and their convexity, once per mesh content).
    Planners call it in their set-up, before their clock starts; a validation without it builds
    the same objects on first use."""
    from .clearance import prepare_objects

    scene = _as_scene(scene)
    motion_bound(scene.robot)
    prepare_objects(scene)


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
    min_clear, pair = None, None
    if clearance:
        d = [scene.min_distance(q) for q in P]
        k = int(np.argmin([x[0] for x in d]))
        min_clear, pair = float(d[k][0]), list(d[k][1])
        details["closest_index"] = k
        _check_consistent(free, min_clear, pair)
    return Validation(
        valid=bool(within and free),
        collision_free=bool(free),
        min_clearance_m=min_clear,
        within_limits=bool(within),
        checked_at="fcl:discrete(configurations)",
        details=details,
        min_clearance_pair=pair,
    )


def _check_consistent(free: bool, clearance: float, pair) -> None:
    """A "free" verdict with a negative clearance is FCL contradicting itself: raise, never report it."""
    from .scene import CollisionUndecidedError

    if free and clearance < 0:
        raise CollisionUndecidedError(
            f"FCL reports no collision but a distance of {clearance:.6g} m between {pair[0]!r} and {pair[1]!r}: "
            "its answers are inconsistent (shapes too large or too far for double precision?)", tuple(pair))


def validate_path(
    scene_or_robot,
    path,
    *,
    eps_m: float = 0.005,
    continuous: bool = True,
    discrete: bool = True,
    clearance: bool = True,
    clearance_tol_m: float = CLEARANCE_TOLERANCE_M,
    deadline: float | None = None,
) -> Validation:
    """Validate the piecewise-linear joint path ``path`` (M, dof); see the module docstring.

    ``eps_m`` (m): discrete resolution (no point moves more than this between samples).
    ``continuous``: the exact-distance branch and bound over the whole motion
    (``planners.clearance``). ``discrete=False`` runs the continuous check alone (used by tests
    to show each check on its own). ``clearance``: ``min_clearance_m`` is the smallest signed
    distance over the whole motion, found to within ``clearance_tol_m`` (m), with where it occurs
    (``min_clearance_segment``, ``_fraction``, ``_pair``) and the certified ``min_clearance_bound_m``;
    for a colliding path, the deepest penetration found (negative). Computing it is itself a
    continuous check: a contact it finds makes the path invalid even with ``continuous=False``.
    An FCL answer that contradicts itself raises ``scene.CollisionUndecidedError``.
    ``deadline`` (a ``time.perf_counter`` value; None: the enclosing ``validation_deadline``'s,
    if any): past it the check stops and raises ``budget.ValidationTimeout``, never a verdict.
    """
    if deadline is None:
        deadline = _DEADLINE.get()
    scene = _as_scene(scene_or_robot)
    robot = scene.robot
    P = _as_path(robot, path)
    if not eps_m > 0 or not clearance_tol_m > 0:
        raise ValidationInputError(f"eps_m and clearance_tol_m must be positive, got {eps_m}, {clearance_tol_m}")
    how = []
    if discrete:
        how.append(f"discrete(eps={eps_m:g} m)")
    if continuous or clearance:
        tol = f", tol={clearance_tol_m:g} m" if clearance else ""
        how.append(f"continuous(exact distance, Lipschitz bound{tol})")
    if not discrete and not continuous:
        raise ValidationInputError("validate_path: enable discrete and/or continuous checking")
    details: dict = {"waypoints": len(P)}
    fail = _limit_failure(robot, P)
    within = fail is None
    if fail:
        details.update(fail)
    collision = None
    if discrete:
        samples, seg, frac = densify_path(robot, P, eps_m)
        details["samples"] = len(samples)
        k = _first_discrete_hit(scene, samples, deadline)
        if k is not None:
            collision = ValidationFailure("discrete", int(seg[k]), float(frac[k]), samples[k].tolist(),
                                          scene.contacts(samples[k]))
    where: dict = {}
    if clearance or (continuous and collision is None):
        mc = _motion_clearance(scene, P, clearance_tol_m if clearance else None, deadline)
        details["distance_queries"] = mc.evaluations
        if collision is None and mc.contact is not None:
            c = mc.contact
            collision = ValidationFailure("continuous", c["segment"], c["fraction"], c["configuration"].tolist(),
                                          [c["pair"]], pair=c["pair"])
        if clearance:
            where = {"min_clearance_m": mc.distance_m, "min_clearance_segment": mc.segment,
                     "min_clearance_fraction": mc.fraction, "min_clearance_pair": list(mc.pair),
                     "min_clearance_bound_m": mc.lower_bound_m if collision is None else None}
    free = collision is None
    if collision:
        details.setdefault("stage", collision.stage)
        details["collision"] = collision.to_dict()
    return Validation(
        valid=bool(within and free),
        collision_free=bool(free),
        within_limits=bool(within),
        checked_at="fcl:" + "+".join(how),
        details=details,
        **where,
    )


@dataclass(frozen=True)
class _Clearance:
    """``clearance.MotionClearance`` fields for a path of one waypoint (no motion)."""

    distance_m: float
    lower_bound_m: float
    segment: int | None
    fraction: float | None
    pair: tuple[str, str]
    contact: dict | None
    evaluations: int


def _first_discrete_hit(scene: Scene, samples: np.ndarray, deadline: float | None) -> int | None:
    """Index of the first colliding sample of ``samples`` (K, dof), None when all are free.

    Every ``_DISCRETE_STRIDE``-th sample is checked first: a colliding stretch is usually many
    samples long, so a colliding path is found after a fraction of its samples. The samples
    before that hit are then checked in order, so the index is the first colliding one, and a
    free path costs the same checks as in order (each sample once)."""
    K = len(samples)
    coarse = np.arange(0, K, _DISCRETE_STRIDE)
    hit = _first_hit_of(scene, samples, coarse, deadline)
    end = K if hit is None else int(coarse[hit])
    rest = np.setdiff1d(np.arange(end), coarse, assume_unique=True)
    early = _first_hit_of(scene, samples, rest, deadline)
    if early is not None:
        return int(rest[early])
    return None if hit is None else end


def _first_hit_of(scene: Scene, samples: np.ndarray, rows: np.ndarray, deadline: float | None) -> int | None:
    """Position in ``rows`` of the first colliding one of ``samples[rows]``, None when all are free;
    checked in chunks of ``_DISCRETE_CHUNK`` with the deadline read between them."""
    for i in range(0, len(rows), _DISCRETE_CHUNK):
        if deadline is not None and time.perf_counter() > deadline:
            raise ValidationTimeout(f"discrete: {i} of {len(rows)} samples of a pass checked")
        hits = scene.in_collision_batch(samples[rows[i:i + _DISCRETE_CHUNK]])
        if hits.any():
            return i + int(np.flatnonzero(hits)[0])
    return None


def _motion_clearance(scene: Scene, P: np.ndarray, tol_m: float | None, deadline: float | None = None):
    """The motion's clearance search (``tol_m`` None: stop at the first contact)."""
    if len(P) == 1:
        d, pair = scene.min_distance(P[0])
        contact = {"segment": 0, "fraction": 0.0, "pair": pair, "configuration": P[0]} if d <= 0 else None
        return _Clearance(d, d, 0, 0.0, pair, contact, 1)
    bound = motion_bound(scene.robot)
    if tol_m is None:
        return motion_clearance(scene, P, bound, stop_at_contact=True, deadline=deadline)
    return motion_clearance(scene, P, bound, tol_m=tol_m, deadline=deadline)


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
    geometry: bool = True,
) -> Validation:
    """Validate a timed trajectory sampled at ``times`` (K,) s with ``positions`` (K, dof).

    ``velocities``/``accelerations``/``jerks`` (K, dof), when given, are checked against the
    robot's limits (inclusive, relative tolerance ``rate_tolerance``); when omitted, the
    velocity is checked by finite differences of the positions (which bound the mean speed
    between samples, so sample densely). The positions are then validated as a path (straight
    segments between samples) with ``validate_path``. Times must increase strictly.
    ``geometry=False`` leaves out that FCL pass (position and rate limits only): only for a
    trajectory that stays on the segments of a path already validated (a trapezoid per segment).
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
    if not geometry:
        fail = _limit_failure(robot, P, "sample")
        v = Validation(valid=fail is None, within_limits=fail is None, details=fail or {},
                       checked_at="")
    else:
        v = validate_path(scene, P, eps_m=eps_m, continuous=continuous, clearance=clearance)
    if v.min_clearance_segment is not None and len(t) > 1:
        k, f = v.min_clearance_segment, v.min_clearance_fraction
        v.min_clearance_time_s = float(t[k] + f * (t[k + 1] - t[k]))
    details = dict(v.details)
    within = bool(v.within_limits) and rate_fail is None
    if rate_fail:
        details.setdefault("stage", rate_fail["stage"])
        details["rate_violation"] = rate_fail
    free = v.collision_free if geometry else True
    return replace(v, valid=bool(within and free), within_limits=within,
                   checked_at=(v.checked_at + "+limits(position,rates)" if geometry
                               else "limits(position,rates); geometry: the validated path it stays on"),
                   details=details)


def clearance_profile(scene: Scene, path) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """Signed minimum distance (M,) m at each waypoint of ``path`` (M, dof) and the closest pair of each."""
    scene = _as_scene(scene)
    P = _as_path(scene.robot, path)
    out = [scene.min_distance(q) for q in P]
    return np.array([d for d, _ in out]), [pair for _, pair in out]
