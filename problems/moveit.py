"""MoveIt YAML import: PlanningScene -> obstacles, MotionPlanRequest -> start and joint goals.

Only what motionkit can represent is read, and anything it cannot represent is an error
rather than silently dropped: collision objects with ``box`` / ``sphere`` / ``cylinder``
primitives (``dimensions`` as in ``shape_msgs/SolidPrimitive``: box [x, y, z], sphere [r],
cylinder [height, radius]) and ``meshes`` (``vertices`` + ``triangles``), each placed by the
object's ``pose`` (if any) times its ``primitive_poses`` / ``mesh_poses`` entry, in the frame
of the object's ``header.frame_id``. Planes, cones and non-ADD operations are refused.
The other top-level keys of a PlanningScene (robot_state, allowed_collision_matrix, …)
describe the robot, not the world, and are not read; but an octomap or attached collision
objects are refused (they would be obstacles motionkit silently missed). Poses accept lists
(``position: [x, y, z]``, ``orientation: [x, y, z, w]``) or mappings (``{x: .., y: ..}``).

The MotionBenchMaker files (``../shared/mbm``) use frame ``panda_link0`` implicitly (no
header) and a ``fixed_frame_transforms`` entry placing ``world`` at the identity.
"""

from __future__ import annotations

import tarfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import (
    ArrayLengthError,
    FieldTypeError,
    MissingFieldError,
    ProblemError,
    ProblemFileNotFoundError,
    ProblemValidationError,
    QuaternionNormError,
)
from .sources import note_read

BASE_FRAMES = ("", "panda_link0", "world", "base_link")
"""Frame ids taken as the robot base frame when the file does not place them otherwise."""

START_STATE_MAX_BOUNDS_ERROR = 0.05
"""MoveIt's ``start_state_max_bounds_error`` default (rad or m): how far outside its bounds a start
joint may be and still be moved onto the bound (``FixStartStateBounds``)."""

# shape_msgs/SolidPrimitive type constants
_PRIMITIVE_TYPES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone"}
_PRIMITIVE_DIMS = {"box": 3, "sphere": 1, "cylinder": 2}
# moveit_msgs/CollisionObject operation constants
_ADD = (0, "add", "ADD", None)


@dataclass(frozen=True)
class MoveItPoseGoal:
    """A goal given as one position + one orientation constraint on a link.

    ``pose`` (4, 4) in the base frame: the constraint region's centre and the target orientation.
    ``position_tolerance_m``: the radius of the largest ball inside the region (a sphere's radius,
    a box's smallest half side), so a pose within it satisfies MoveIt's region constraint;
    ``orientation_tolerance_rad``: the smallest of the absolute x/y/z axis tolerances.
    """

    link: str
    pose: np.ndarray
    position_tolerance_m: float
    orientation_tolerance_rad: float


@dataclass(frozen=True)
class MoveItRequest:
    """The parts of a MotionPlanRequest motionkit uses.

    ``start``: joint name -> value (rad or m) from ``start_state.joint_state`` (all names in
    the file, fingers included). ``goals``: one dict per ``goal_constraints`` entry, joint name
    -> target value. ``goal_tolerances``: per goal, joint name -> (below, above) tolerance.
    ``planning_time``: ``allowed_planning_time`` in s. ``group``: ``group_name``.
    ``planner_id``: MoveIt's planner name (a hint only). ``file``: where it came from.
    """

    start: dict[str, float]
    goals: list[dict[str, float]]
    planning_time: float
    group: str
    planner_id: str = ""
    goal_tolerances: list[dict[str, tuple[float, float]]] = field(default_factory=list)
    file: str = ""
    pose_goals: list[MoveItPoseGoal] = field(default_factory=list)

    def start_vector(self, joint_names) -> np.ndarray:
        """Start values (n,) in the order of ``joint_names``; extra names (fingers) are not used."""
        return _ordered(self.start, joint_names, "start_state.joint_state", self.file, allow_extra=True)

    def start_within_bounds(self, joint_names, lower, upper, continuous=()) -> tuple[np.ndarray, list[str]]:
        """The start (n,) as MoveIt plans from it for joint bounds ``lower``/``upper`` (n,), and a note
        per value that reading moved.

        MoveIt's ``FixStartStateBounds`` planning-request adapter moves a start joint that lies
        outside its bounds by at most ``start_state_max_bounds_error`` (default 0.05) onto the
        bound; one further out is left as it is (and the planner then rejects it). MBM's Fetch
        starts at ±π where the URDF bound is ±3.14159 (2.65e-6 rad beyond it). A ``continuous``
        joint's value is first wrapped into [−π, π] (the same angle), with a note.
        """
        names = tuple(joint_names)
        q, notes = _wrap_continuous(self.start_vector(names)[None], names, continuous, "start_state")
        q = q[0]
        lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        fixed = np.clip(q, lo, hi)
        moved = (fixed != q) & (np.abs(fixed - q) <= START_STATE_MAX_BOUNDS_ERROR)
        notes += [f"start_state: {names[j]} = {q[j]:.8g} is beyond its bound {fixed[j]:.8g} by "
                  f"{abs(q[j] - fixed[j]):.3g}; moved onto the bound, as MoveIt's FixStartStateBounds does"
                  for j in np.flatnonzero(moved)]
        return np.where(moved, fixed, q), notes

    def goal_vectors(self, joint_names) -> np.ndarray:
        """Joint goals (G, n) in the order of ``joint_names``, as written in the file; every goal
        must name exactly those joints."""
        return np.array(
            [
                _ordered(
                    g, joint_names, f"goal_constraints[{i}].joint_constraints", self.file, allow_extra=False
                )
                for i, g in enumerate(self.goals)
            ]
        ).reshape(len(self.goals), len(tuple(joint_names)))

    def joint_goals(self, joint_names, lower, upper, continuous=()) -> tuple[np.ndarray, list[str]]:
        """Joint goals (G, n) as MoveIt reads them for a robot with joint bounds ``lower``/``upper`` (n,),
        and one note per goal value that reading changed.

        MoveIt's ``JointConstraint::configure`` (moveit_core, kinematic_constraints) replaces a
        bounded joint's constraint position that lies outside the joint's bounds by more than its
        tolerance with the bound itself ("Assuming maximum bounds instead"); within the tolerance
        the position is kept and the bound side of the tolerance band is still acceptable. Both
        come to the value clipped into the bounds, which satisfies the request as MoveIt plans
        it. Infinite bounds leave a value as it is; a ``continuous`` joint's value is first wrapped
        into [−π, π] (the same angle), with a note.
        """
        names = tuple(joint_names)
        G, notes = _wrap_continuous(self.goal_vectors(names), names, continuous, "goal_constraints")
        lo = np.asarray(lower, dtype=float).reshape(-1)
        hi = np.asarray(upper, dtype=float).reshape(-1)
        if lo.shape != (len(names),) or hi.shape != (len(names),):
            raise ValueError(f"joint bounds must have {len(names)} values, got {lo.shape} and {hi.shape}")
        clipped = np.clip(G, lo, hi)
        for i, j in zip(*np.nonzero(clipped != G), strict=True):
            side = "maximum" if G[i, j] > hi[j] else "minimum"
            notes.append(f"goal_constraints[{i}]: {names[j]} = {G[i, j]:.6g} is beyond its {side} bound "
                         f"{clipped[i, j]:.6g} by {abs(G[i, j] - clipped[i, j]):.3g}; the bound is used, "
                         f"as MoveIt does")
        return clipped, notes


def _wrap_continuous(Q: np.ndarray, names: tuple[str, ...], continuous, where: str) -> tuple[np.ndarray, list[str]]:
    """``Q`` (G, n) with the columns of ``continuous`` joints wrapped into [−π, π], and a note per change."""
    from motionkit.robots.urdf import wrap_continuous

    Q = np.array(Q, dtype=float)
    notes = []
    for j, name in enumerate(names):
        if name not in continuous:
            continue
        for i in range(Q.shape[0]):
            w = wrap_continuous(Q[i, j])
            if w != Q[i, j]:
                label = f"{where}[{i}]" if where == "goal_constraints" else where
                notes.append(f"{label}: {name} = {Q[i, j]:.8g} is a continuous joint; read as {w:.8g} "
                             f"(the same angle in [-pi, pi])")
                Q[i, j] = w
    return Q, notes


def _ordered(values: dict[str, float], joint_names, where: str, file: str, allow_extra: bool) -> np.ndarray:
    names = tuple(joint_names)
    missing = [n for n in names if n not in values]
    if missing:
        raise MissingFieldError(
            f"no value for joint(s) {', '.join(missing)}",
            file=file,
            field=where,
            expected="values for " + ", ".join(names),
        )
    extra = sorted(set(values) - set(names))
    if extra and not allow_extra:
        raise ProblemValidationError(
            f"joint(s) {', '.join(extra)} are not joints of the arm",
            file=file,
            field=where,
            expected="only " + ", ".join(names),
        )
    return np.array([values[n] for n in names], dtype=float)


# ---- reading YAML ---------------------------------------------------------------------------


def read_yaml_mapping(path: str | Path, field: str | None = None) -> dict:
    """A YAML file's top-level mapping; typed errors for a missing file, bad YAML, or a non-mapping.

    ``field`` is the field of the *referring* file that named this path (for the not-found error).
    """
    from .loader import parse_yaml, read_yaml_text

    path = Path(path)
    if not path.is_file():
        raise ProblemFileNotFoundError(
            "file not found", file=str(path), field=field, expected="an existing MoveIt YAML file"
        )
    data = parse_yaml(read_yaml_text(path), str(path))
    note_read(path)  # the resume fingerprint covers this file (problems/sources.py)
    if not isinstance(data, dict):
        raise FieldTypeError(
            "top level is not a mapping",
            file=str(path),
            field="(top level)",
            expected="a MoveIt message as a YAML mapping",
            got=type(data).__name__,
        )
    return data


class _Reader:
    """Typed accessors that raise ``ProblemError`` naming the file and the dotted path."""

    def __init__(self, file: str) -> None:
        self.file = file

    def get(self, d: Any, key: str, where: str, default: Any = ..., kind: type | tuple = object) -> Any:
        if not isinstance(d, dict):
            raise FieldTypeError(
                "not a mapping",
                file=self.file,
                field=where or "(top level)",
                expected="a mapping",
                got=type(d).__name__,
            )
        path = f"{where}.{key}" if where else key
        if key not in d:
            if default is ...:
                raise MissingFieldError("missing required field", file=self.file, field=path)
            return default
        value = d[key]
        if not isinstance(value, kind):
            raise FieldTypeError(
                "wrong type", file=self.file, field=path, expected=_kind_name(kind), got=value
            )
        return value

    def number(self, value: Any, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise FieldTypeError(
                "not a finite number", file=self.file, field=where, expected="a number", got=value
            )
        return float(value)

    def numbers(self, value: Any, where: str, n: int | None = None) -> np.ndarray:
        if not isinstance(value, list):
            raise FieldTypeError(
                "not a list", file=self.file, field=where, expected="a list of numbers", got=value
            )
        if n is not None and len(value) != n:
            raise ArrayLengthError(
                "wrong number of entries",
                file=self.file,
                field=where,
                expected=f"{n} numbers",
                got=len(value),
            )
        return np.array([self.number(v, f"{where}[{i}]") for i, v in enumerate(value)], dtype=float)

    def vector3(self, value: Any, where: str, keys=("x", "y", "z")) -> np.ndarray:
        if isinstance(value, dict):
            unknown = sorted(set(value) - set(keys))
            if unknown:
                raise ProblemValidationError(
                    f"unknown key {unknown[0]!r}",
                    file=self.file,
                    field=where,
                    expected="keys " + ", ".join(keys),
                )
            return np.array([self.number(self.get(value, k, where), f"{where}.{k}") for k in keys])
        return self.numbers(value, where, len(keys))

    def pose(self, value: Any, where: str) -> np.ndarray:
        """A geometry_msgs/Pose (position + orientation [x, y, z, w]) as a (4, 4) transform."""
        if not isinstance(value, dict):
            raise FieldTypeError(
                "not a pose",
                file=self.file,
                field=where,
                expected="a mapping with position and orientation",
                got=value,
            )
        unknown = sorted(set(value) - {"position", "orientation"})
        if unknown:
            raise ProblemValidationError(
                f"unknown key {unknown[0]!r}",
                file=self.file,
                field=where,
                expected="keys position, orientation",
            )
        T = np.eye(4)
        T[:3, 3] = self.vector3(value.get("position", [0.0, 0.0, 0.0]), f"{where}.position")
        q = self.vector3(
            value.get("orientation", [0.0, 0.0, 0.0, 1.0]), f"{where}.orientation", keys=("x", "y", "z", "w")
        )
        T[:3, :3] = self.rotation(q, f"{where}.orientation")
        return T

    def transform(self, value: Any, where: str) -> np.ndarray:
        """A geometry_msgs/Transform (translation + rotation [x, y, z, w]) as a (4, 4) transform."""
        T = np.eye(4)
        T[:3, 3] = self.vector3(
            self.get(value, "translation", where, [0.0, 0.0, 0.0]), f"{where}.translation"
        )
        q = self.vector3(
            self.get(value, "rotation", where, [0.0, 0.0, 0.0, 1.0]),
            f"{where}.rotation",
            keys=("x", "y", "z", "w"),
        )
        T[:3, :3] = self.rotation(q, f"{where}.rotation")
        return T

    def rotation(self, q: np.ndarray, where: str) -> np.ndarray:
        from motionkit.robots.spatial import quat_to_matrix

        if np.linalg.norm(q) < 1e-9:
            raise QuaternionNormError(
                "quaternion has zero norm",
                file=self.file,
                field=where,
                expected="a quaternion [x, y, z, w] of non-zero norm",
                got=q.tolist(),
            )
        return quat_to_matrix(q)


def _kind_name(kind: type | tuple) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    names = {list: "a list", dict: "a mapping", str: "a string", int: "an integer", float: "a number"}
    return " or ".join(names.get(k, k.__name__) for k in kinds)


# ---- PlanningScene --------------------------------------------------------------------------


def _frames(r: _Reader, scene: dict) -> dict[str, np.ndarray]:
    """Frame id -> (4, 4) pose in the base frame: the base names plus ``fixed_frame_transforms``."""
    frames = {name: np.eye(4) for name in BASE_FRAMES}
    entries = r.get(scene, "fixed_frame_transforms", "", [], kind=list)
    for i, entry in enumerate(entries):
        where = f"fixed_frame_transforms[{i}]"
        child = r.get(entry, "child_frame_id", where, kind=str)
        parent = r.get(
            r.get(entry, "header", where, {}, kind=dict), "frame_id", f"{where}.header", "", kind=str
        )
        if parent not in frames:
            raise ProblemValidationError(
                f"unknown parent frame {parent!r}",
                file=r.file,
                field=f"{where}.header.frame_id",
                expected=", ".join(sorted(frames)),
            )
        frames[child] = frames[parent] @ r.transform(
            r.get(entry, "transform", where, kind=dict), f"{where}.transform"
        )
    return frames


def _primitive_shape(r: _Reader, prim: Any, where: str):
    from motionkit.robots.geometry import Box, Cylinder, Sphere

    ptype = r.get(prim, "type", where, kind=(str, int))
    if isinstance(ptype, int) and not isinstance(ptype, bool):
        ptype = _PRIMITIVE_TYPES.get(ptype, str(ptype))
    ptype = str(ptype).lower()
    if ptype not in _PRIMITIVE_DIMS:
        raise ProblemValidationError(
            f"unsupported primitive type {ptype!r}",
            file=r.file,
            field=f"{where}.type",
            expected="box, sphere or cylinder",
            got=ptype,
        )
    dims = r.numbers(
        r.get(prim, "dimensions", where, kind=list), f"{where}.dimensions", _PRIMITIVE_DIMS[ptype]
    )
    if np.any(dims <= 0):
        raise ProblemValidationError(
            "dimensions must be positive", file=r.file, field=f"{where}.dimensions", got=dims.tolist()
        )
    from motionkit.robots.geometry import GeometryError

    try:
        if ptype == "box":
            return Box(size=tuple(float(v) for v in dims))
        if ptype == "sphere":
            return Sphere(radius=float(dims[0]))
        # SolidPrimitive cylinder: [height, radius], axis along local z (as python-fcl)
        return Cylinder(radius=float(dims[1]), length=float(dims[0]))
    except GeometryError as exc:  # a size beyond what FCL answers for
        raise ProblemValidationError(str(exc), file=r.file, field=f"{where}.dimensions", got=dims.tolist()) from None


def _mesh_shape(r: _Reader, mesh: Any, where: str, source: str):
    from motionkit.robots.geometry import Mesh

    verts = r.get(mesh, "vertices", where, kind=list)
    tris = r.get(mesh, "triangles", where, kind=list)
    V = np.array([r.vector3(v, f"{where}.vertices[{i}]") for i, v in enumerate(verts)], dtype=float).reshape(
        -1, 3
    )
    F = []
    for i, t in enumerate(tris):
        idx = r.get(t, "vertex_indices", f"{where}.triangles[{i}]", kind=list) if isinstance(t, dict) else t
        tri = r.numbers(idx, f"{where}.triangles[{i}]", 3)
        if np.any(tri != np.round(tri)) or np.any(tri < 0) or np.any(tri >= len(V)):
            raise ProblemValidationError(
                "vertex index out of range",
                file=r.file,
                field=f"{where}.triangles[{i}]",
                expected=f"integers in [0, {len(V) - 1}]",
                got=tri.tolist(),
            )
        F.append(tri.astype(np.int64))
    if not F:
        raise ProblemValidationError("mesh has no triangles", file=r.file, field=f"{where}.triangles")
    from motionkit.robots.geometry import GeometryError

    try:
        return Mesh(vertices=V, faces=np.array(F, dtype=np.int64), source=source)
    except GeometryError as exc:  # non-finite, too far, or degenerate
        raise ProblemValidationError(str(exc), file=r.file, field=f"{where}.{exc.field}") from None


def load_moveit_scene(path: str | Path, field: str | None = None) -> list:
    """Obstacles (``motionkit.planners.scene.Obstacle``) of a MoveIt PlanningScene YAML file.

    Poses are in the robot base frame (m). An object with one shape keeps its ``id`` as the
    obstacle name; with several, shapes are named ``id/0``, ``id/1``, … ``field`` names the
    referring field for a missing-file error (e.g. ``scene.moveit``).
    """
    from motionkit.planners.scene import Obstacle

    path = Path(path)
    data = read_yaml_mapping(path, field)
    r = _Reader(str(path))
    frames = _frames(r, data)
    # a PlanningScene without `world` is most likely not a scene at all (a request, a typo):
    # refused, never read as an empty scene
    world = r.get(data, "world", "", kind=dict)
    objects = r.get(world, "collision_objects", "world", [], kind=list)
    # geometry motionkit cannot represent is refused rather than dropped
    if r.get(world, "octomap", "world", None):
        raise ProblemValidationError("octomaps are not supported", file=r.file, field="world.octomap",
                                     expected="collision_objects only")
    state = r.get(data, "robot_state", "", {}, kind=dict)
    if r.get(state, "attached_collision_objects", "robot_state", []):
        raise ProblemValidationError("attached collision objects are not supported", file=r.file,
                                     field="robot_state.attached_collision_objects",
                                     expected="objects in world.collision_objects")
    obstacles: list = []
    seen: set[str] = set()
    for i, obj in enumerate(objects):
        where = f"world.collision_objects[{i}]"
        oid = r.get(obj, "id", where, kind=str)
        if oid in seen:
            raise ProblemValidationError(
                f"collision object id {oid!r} used twice", file=r.file, field=f"{where}.id"
            )
        seen.add(oid)
        op = r.get(obj, "operation", where, None)
        if op not in _ADD:
            raise ProblemValidationError(
                "only ADD collision objects can be imported",
                file=r.file,
                field=f"{where}.operation",
                expected="0 (ADD)",
                got=op,
            )
        for key in ("planes", "plane_poses"):
            if r.get(obj, key, where, []):
                raise ProblemValidationError(
                    "planes are not supported (infinite)",
                    file=r.file,
                    field=f"{where}.{key}",
                    expected="box, sphere, cylinder or mesh",
                )
        frame = r.get(r.get(obj, "header", where, {}, kind=dict), "frame_id", f"{where}.header", "", kind=str)
        if frame not in frames:
            raise ProblemValidationError(
                f"unknown frame {frame!r}",
                file=r.file,
                field=f"{where}.header.frame_id",
                expected="one of " + ", ".join(repr(f) for f in sorted(frames)),
            )
        T_obj = frames[frame]
        if "pose" in obj:
            T_obj = T_obj @ r.pose(obj["pose"], f"{where}.pose")
        shapes = []
        for key, pose_key in (("primitives", "primitive_poses"), ("meshes", "mesh_poses")):
            items = r.get(obj, key, where, [], kind=list)
            poses = r.get(obj, pose_key, where, [], kind=list)
            if len(poses) != len(items):
                raise ArrayLengthError(
                    f"{len(items)} {key} but {len(poses)} {pose_key}",
                    file=r.file,
                    field=f"{where}.{pose_key}",
                    expected=f"{len(items)} poses",
                    got=len(poses),
                )
            for k, (item, pose) in enumerate(zip(items, poses, strict=True)):
                w = f"{where}.{key}[{k}]"
                shape = (
                    _primitive_shape(r, item, w)
                    if key == "primitives"
                    else _mesh_shape(r, item, w, f"{r.file}#{oid}/{k}")
                )
                shapes.append((shape, T_obj @ r.pose(pose, f"{where}.{pose_key}[{k}]")))
        if not shapes:
            raise ProblemValidationError(
                f"collision object {oid!r} has no primitives or meshes", file=r.file, field=where
            )
        for k, (shape, T) in enumerate(shapes):
            name = oid if len(shapes) == 1 else f"{oid}/{k}"
            obstacles.append(Obstacle(name=name, shape=shape, pose=T))
    return obstacles


# ---- MotionPlanRequest ---------------------------------------------------------------------


def load_moveit_request(path: str | Path, field: str | None = None) -> MoveItRequest:
    """Start state, joint goals, planning time and group of a MoveIt MotionPlanRequest YAML file.

    Only joint goal constraints are supported: a goal with position, orientation or
    visibility constraints is an error (it would otherwise be silently dropped).
    """
    path = Path(path)
    data = read_yaml_mapping(path, field)
    r = _Reader(str(path))
    js = r.get(r.get(data, "start_state", "", kind=dict), "joint_state", "start_state", kind=dict)
    names = r.get(js, "name", "start_state.joint_state", kind=list)
    values = r.numbers(
        r.get(js, "position", "start_state.joint_state", kind=list),
        "start_state.joint_state.position",
        len(names),
    )
    for i, n in enumerate(names):
        if not isinstance(n, str):
            raise FieldTypeError(
                "joint name is not a string",
                file=r.file,
                field=f"start_state.joint_state.name[{i}]",
                expected="a string",
                got=n,
            )
    if len(set(names)) != len(names):
        raise ProblemValidationError(
            "a joint is named twice", file=r.file, field="start_state.joint_state.name"
        )
    start = {n: float(v) for n, v in zip(names, values, strict=True)}

    goals: list[dict[str, float]] = []
    tolerances: list[dict[str, tuple[float, float]]] = []
    constraints = r.get(data, "goal_constraints", "", kind=list)
    if not constraints:
        raise ProblemValidationError(
            "no goal constraints", file=r.file, field="goal_constraints", expected="at least one goal"
        )
    pose_goals: list[MoveItPoseGoal] = []
    for i, gc in enumerate(constraints):
        where = f"goal_constraints[{i}]"
        if r.get(gc, "visibility_constraints", where, []):
            raise ProblemValidationError("visibility_constraints are not supported", file=r.file,
                                         field=f"{where}.visibility_constraints",
                                         expected="joint constraints, or one position + one orientation constraint")
        if r.get(gc, "position_constraints", where, []) or r.get(gc, "orientation_constraints", where, []):
            pose_goals.append(_pose_goal(r, gc, where))
            continue
        goal: dict[str, float] = {}
        tol: dict[str, tuple[float, float]] = {}
        for k, jc in enumerate(r.get(gc, "joint_constraints", where, kind=list)):
            w = f"{where}.joint_constraints[{k}]"
            name = r.get(jc, "joint_name", w, kind=str)
            if name in goal:
                raise ProblemValidationError(f"joint {name!r} constrained twice", file=r.file, field=w)
            goal[name] = r.number(r.get(jc, "position", w), f"{w}.position")
            tol[name] = (
                r.number(r.get(jc, "tolerance_below", w, 0.0), f"{w}.tolerance_below"),
                r.number(r.get(jc, "tolerance_above", w, 0.0), f"{w}.tolerance_above"),
            )
        if not goal:
            raise ProblemValidationError(
                "goal has no joint constraints", file=r.file, field=f"{where}.joint_constraints"
            )
        goals.append(goal)
        tolerances.append(tol)
    time_s = r.number(r.get(data, "allowed_planning_time", "", 5.0), "allowed_planning_time")
    return MoveItRequest(
        start=start,
        goals=goals,
        planning_time=time_s,
        group=r.get(data, "group_name", "", "", kind=str),
        planner_id=r.get(data, "planner_id", "", "", kind=str),
        goal_tolerances=tolerances,
        file=str(path),
        pose_goals=pose_goals,
    )


def _pose_goal(r: _Reader, gc: dict, where: str) -> MoveItPoseGoal:
    """One position + one orientation constraint on the same link, in the base frame, as a pose goal."""
    expected = "one position and one orientation constraint on one link, in the robot's base frame"
    pcs = r.get(gc, "position_constraints", where, [], kind=list)
    ocs = r.get(gc, "orientation_constraints", where, [], kind=list)
    for key, items in (("position_constraints", pcs), ("orientation_constraints", ocs),
                       ("joint_constraints", r.get(gc, "joint_constraints", where, []))):
        if len(items) != (0 if key == "joint_constraints" else 1):
            raise ProblemValidationError(f"a pose goal needs exactly one position and one orientation constraint "
                                         f"and no joint constraints (got {len(items)} {key})", file=r.file,
                                         field=f"{where}.{key}", expected=expected)
    pc, oc = pcs[0], ocs[0]
    pw, ow = f"{where}.position_constraints[0]", f"{where}.orientation_constraints[0]"
    link = r.get(pc, "link_name", pw, kind=str)
    if r.get(oc, "link_name", ow, kind=str) != link:
        raise ProblemValidationError("the position and orientation constraints name different links",
                                     file=r.file, field=f"{ow}.link_name", expected=f"{link!r}")
    for w, c in ((pw, pc), (ow, oc)):
        frame = r.get(r.get(c, "header", w, {}, kind=dict), "frame_id", f"{w}.header", "", kind=str)
        if frame not in BASE_FRAMES:
            raise ProblemValidationError(f"frame {frame!r} is not the robot's base frame", file=r.file,
                                         field=f"{w}.header.frame_id", expected=", ".join(repr(f) for f in BASE_FRAMES))
    if np.any(r.vector3(r.get(pc, "target_point_offset", pw, [0.0, 0.0, 0.0]), f"{pw}.target_point_offset")):
        raise ProblemValidationError("a non-zero target_point_offset is not supported", file=r.file,
                                     field=f"{pw}.target_point_offset", expected="[0, 0, 0]")
    region = r.get(pc, "constraint_region", pw, kind=dict)
    rw = f"{pw}.constraint_region"
    prims = r.get(region, "primitives", rw, kind=list)
    poses = r.get(region, "primitive_poses", rw, kind=list)
    if len(prims) != 1 or len(poses) != 1:
        raise ProblemValidationError("the constraint region must be one primitive with one pose", file=r.file,
                                     field=rw, expected="one sphere or box")
    centre = r.pose(poses[0], f"{rw}.primitive_poses[0]")
    shape = _primitive_shape(r, prims[0], f"{rw}.primitives[0]")
    if hasattr(shape, "size"):  # box: the inscribed ball
        radius = float(min(shape.size)) / 2.0
    elif hasattr(shape, "length"):  # cylinder
        radius = min(float(shape.radius), float(shape.length) / 2.0)
    else:
        radius = float(shape.radius)
    T = np.eye(4)
    T[:3, 3] = centre[:3, 3]
    T[:3, :3] = r.pose({"orientation": r.get(oc, "orientation", ow)}, f"{ow}.orientation")[:3, :3]
    tols = [r.number(r.get(oc, f"absolute_{a}_axis_tolerance", ow), f"{ow}.absolute_{a}_axis_tolerance")
            for a in "xyz"]
    if radius <= 0 or min(tols) <= 0:
        raise ProblemValidationError("pose goal tolerances must be positive", file=r.file, field=where,
                                     expected="a region of positive size and positive axis tolerances")
    return MoveItPoseGoal(link=link, pose=T, position_tolerance_m=radius, orientation_tolerance_rad=min(tols))


# ---- the MotionBenchMaker data --------------------------------------------------------------



def extract_mbm(archive: str | Path, dest: str | Path) -> Path:
    """Unpack the MBM archive into ``dest`` (created if needed); returns ``dest``. Already
    unpacked data is reused."""
    archive, dest = Path(archive), Path(dest)
    if not archive.is_file():
        raise ProblemFileNotFoundError("MBM archive not found", file=str(archive))
    if not any(dest.glob("problems/*/scene*.yaml")):
        dest.mkdir(parents=True, exist_ok=True)
        with tarfile.open(archive, "r:bz2") as tar:
            tar.extractall(dest, filter="data")
    return dest


def mbm_problems(root: str | Path, extract_to: str | Path | None = None,
                 robot: str = "panda") -> list[tuple[str, int, Path, Path]]:
    """Every MBM problem of ``robot`` under ``root`` as ``(family, index, scene_path, request_path)``, sorted.

    ``root`` is a folder holding ``<family>_<robot>/sceneNNNN.yaml`` + ``requestNNNN.yaml``
    (directly or under ``problems/``), or an archive (``mbm_<robot>_dev.tar.bz2``, or the folder
    holding it), in which case it is unpacked into ``extract_to``. ``family`` drops the
    ``_<robot>`` suffix (``bookshelf_small``, ``bookshelf_tall_both_arms_easy``).
    """
    root = Path(root)
    archive = f"mbm_{robot}_dev.tar.bz2"
    if root.is_dir() and (root / archive).is_file() and not any(root.glob(f"**/*_{robot}/scene*.yaml")):
        root = root / archive
    if root.is_file():
        if extract_to is None:
            raise ProblemError(
                "the MBM data is an archive; give extract_to (a folder to unpack it into)", file=str(root)
            )
        root = extract_mbm(root, extract_to)
    if not root.is_dir():
        raise ProblemFileNotFoundError("MBM folder not found", file=str(root))
    from .moveit_import import find_pairs

    suffix = f"_{robot}"
    return [(p.family.removesuffix(suffix), p.index, p.scene, p.request) for p in find_pairs(root)
            if p.family.endswith(suffix)]


# ---- a whole arm_plan problem from a scene + request pair -----------------------------------


def arm_plan_mapping(name: str, scene: str | Path, request: str | Path, *, robot: str | dict = "panda",
                     planners=("arm.rrt_connect",), time_limit: float = 5.0, seed: int = 0) -> dict:
    """The problem-file mapping of an ``arm_plan`` problem for one MoveIt (scene, request) pair.

    Paths are written as given (relative ones are relative to wherever the mapping is loaded).
    ``planners``: ids, or ``(id, options)`` pairs; ``robot``: a catalog name or a ``robot:``
    mapping. The loader reads the request as MoveIt does (its group planned, its start state
    holding the other joints, e.g. the catalog Panda's fingers), so the robot is named as it is.
    """
    entries = []
    for p in planners:
        pid, options = (p, {}) if isinstance(p, str) else (p[0], dict(p[1]))
        entries.append({"id": pid, "options": options})
    return {
        "format_version": 1,
        "name": name,
        "kind": "arm_plan",
        "description": f"MoveIt scene {Path(scene).name} with request {Path(request).name}",
        "robot": robot,
        "scene": {"moveit": str(scene)},
        "planners": entries,
        "time_limit": float(time_limit),
        "seed": int(seed),
        "arm_plan": {"moveit_request": str(request)},
    }


def moveit_problem_data(
    scene_path: str | Path,
    request_path: str | Path,
    planners=("arm.rrt_connect",),
    name: str | None = None,
    time_limit: float | None = None,
    seed: int = 0,
    robot: str | dict = "panda",
) -> dict:
    """``arm_plan_mapping`` with absolute paths, so the mapping loads from anywhere; ``time_limit``
    defaults to the request's ``allowed_planning_time``."""
    scene_path, request_path = Path(scene_path).resolve(), Path(request_path).resolve()
    if time_limit is None:
        time_limit = load_moveit_request(request_path).planning_time
    name = name or f"{scene_path.parent.name.removesuffix('_panda')}/{scene_path.stem.removeprefix('scene')}"
    return arm_plan_mapping(name, scene_path, request_path, robot=robot, planners=planners,
                            time_limit=time_limit, seed=seed)


def load_moveit_problem(scene_path: str | Path, request_path: str | Path, **kwargs):
    """``load_problem`` for the ``arm_plan`` problem of a MoveIt pair (see ``moveit_problem_data``)."""
    import yaml

    from .loader import load_problem_text

    data = moveit_problem_data(scene_path, request_path, **kwargs)
    return load_problem_text(
        yaml.safe_dump(data, sort_keys=False), base_dir=Path(scene_path).parent, file=str(request_path)
    )
