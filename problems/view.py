"""The 3-D replay's scene description: typed input of the viewer page, and its JSON payload.

A ``ViewScene`` holds everything the browser draws, already in world coordinates (the robot's
base frame, m, z up): obstacles placed once, robots as rigid bodies whose parts are shapes fixed
in the body frame, and motions giving every body's 4x4 world pose at each time sample. The
forward kinematics is done here in Python (``view_problem.py``); the page only places bodies.

``scene_payload`` turns a scene into JSON-able data: poses as base64 float32 3x4 rows (the last
row of a rigid transform is implied), meshes as base64 float32 vertices + uint32 faces stored
once in a table keyed by content, so that a report can share one table between problems.
``view_page.py`` builds the HTML around it.
"""

from __future__ import annotations

import base64
import hashlib
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Shape, Sphere

TimeUnit = Literal["s", "path", "solution"]
"""How a motion's ``times`` read: seconds of a timed trajectory; an untimed path shown over
``times[-1]`` s of replay (its samples spread by joint- or x-y arc length); or one frame per
solution (an IK solution set), held, not interpolated."""


@dataclass(frozen=True)
class Prism:
    """A planar outline extruded along z from ``z0`` to ``z1`` (m): a 2-D obstacle or footprint.

    ``outline`` (N, 2) counter-clockwise or not (three.js orients it), ``holes`` a tuple of (K, 2)
    outlines inside it; coordinates in the frame the prism is placed in.
    """

    outline: np.ndarray = field(repr=False)
    z0: float
    z1: float
    holes: tuple[np.ndarray, ...] = field(default=(), repr=False)


ViewShape = Shape | Prism


@dataclass(frozen=True)
class ViewPart:
    """One shape of a body, at ``offset`` (4x4, shape frame in the body frame)."""

    shape: ViewShape
    offset: np.ndarray = field(default_factory=lambda: np.eye(4), repr=False)


@dataclass(frozen=True)
class ViewBody:
    """A rigid body (a robot link, a mobile base): its parts, drawn in the motion's colour."""

    name: str
    parts: tuple[ViewPart, ...]


@dataclass(frozen=True)
class ViewRobot:
    """What a motion moves: bodies, each posed by the motion at every frame."""

    name: str
    bodies: tuple[ViewBody, ...]


@dataclass(frozen=True)
class ViewMotion:
    """One replayed motion of ``scene.robots[robot]``.

    ``times`` (F,) increasing (unit ``time_unit``); ``poses`` (F, B, 4, 4) world pose of each of
    the robot's B bodies at each frame; ``trace`` (F, 3) an optional line drawn along the motion
    (end effector, base centre). ``color`` is a CSS hex colour. ``ghost`` motions (a start or goal
    shown for reference) are drawn translucent. ``group`` names a set of motions toggled together
    in the legend (e.g. a planner); ``note`` is shown beside the label.
    """

    label: str
    robot: int
    times: np.ndarray = field(repr=False)
    poses: np.ndarray = field(repr=False)
    color: str = "#e07b39"
    time_unit: TimeUnit = "s"
    trace: np.ndarray | None = field(default=None, repr=False)
    ghost: bool = False
    group: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float).reshape(-1)
        poses = np.asarray(self.poses, dtype=float)
        if times.size < 1 or np.any(np.diff(times) < 0) or not np.all(np.isfinite(times)):
            raise ValueError(f"motion {self.label!r}: times must be a non-empty increasing finite (F,) array")
        if poses.ndim != 4 or poses.shape[0] != times.size or poses.shape[2:] != (4, 4):
            raise ValueError(f"motion {self.label!r}: poses must be (F={times.size}, B, 4, 4), got {poses.shape}")
        if self.trace is not None and np.asarray(self.trace).shape != (times.size, 3):
            raise ValueError(f"motion {self.label!r}: trace must be (F={times.size}, 3)")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "poses", poses)


@dataclass(frozen=True)
class ViewObstacle:
    """A fixed obstacle: ``shape`` at ``pose`` (4x4, world)."""

    name: str
    shape: ViewShape
    pose: np.ndarray = field(default_factory=lambda: np.eye(4), repr=False)


@dataclass(frozen=True)
class ViewMarker:
    """A frame to show (an IK target): axes of length ``size`` (m) at ``pose`` (4x4, world)."""

    label: str
    pose: np.ndarray = field(repr=False)
    size: float = 0.1


@dataclass(frozen=True)
class ViewScene:
    """Everything one viewer draws. ``camera``: ``"perspective"`` orbits a 3-D scene from the
    front-right; ``"top"`` looks down at a planar one (x right, y up). ``floor_z``: height of
    the grid floor (m), None for none. ``region``: a rectangle (xmin, ymin, xmax, ymax) m outlined
on the floor (a mobile map's bounds). ``notes``: lines shown under the viewer."""

    title: str
    robots: tuple[ViewRobot, ...] = ()
    motions: tuple[ViewMotion, ...] = ()
    obstacles: tuple[ViewObstacle, ...] = ()
    markers: tuple[ViewMarker, ...] = ()
    camera: Literal["perspective", "top"] = "perspective"
    floor_z: float | None = 0.0
    region: tuple[float, float, float, float] | None = None
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for m in self.motions:
            if not 0 <= m.robot < len(self.robots):
                raise ValueError(f"motion {m.label!r}: robot index {m.robot} outside 0..{len(self.robots) - 1}")
            if m.poses.shape[1] != len(self.robots[m.robot].bodies):
                raise ValueError(f"motion {m.label!r}: {m.poses.shape[1]} poses per frame for "
                                 f"{len(self.robots[m.robot].bodies)} bodies")


# ---- JSON payload -----------------------------------------------------------------------------


def _b64(array: np.ndarray, dtype: type) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def _rows12(T: np.ndarray) -> np.ndarray:
    """The top three rows of 4x4 transforms (..., 4, 4) as (..., 12), row-major."""
    return np.asarray(T, dtype=float)[..., :3, :].reshape(*np.shape(T)[:-2], 12)


class MeshTable:
    """Triangle meshes stored once, keyed by a hash of their content (a report shares one)."""

    def __init__(self) -> None:
        self.entries: dict[str, dict[str, object]] = {}

    def key(self, mesh: Mesh) -> str:
        V = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
        F = np.ascontiguousarray(mesh.faces, dtype=np.uint32)
        key = hashlib.sha1(V.tobytes() + F.tobytes()).hexdigest()[:16]
        if key not in self.entries:
            self.entries[key] = {"vertices": _b64(V, np.float32), "faces": _b64(F, np.uint32),
                                 "source": mesh.source.rsplit("/", 1)[-1]}
        return key


def shape_payload(shape: ViewShape, meshes: MeshTable) -> dict[str, object]:
    """One shape as JSON (python-fcl conventions: box full sides, cylinder/capsule along z)."""
    if isinstance(shape, Box):
        return {"type": "box", "size": [float(s) for s in shape.size]}
    if isinstance(shape, Sphere):
        return {"type": "sphere", "radius": float(shape.radius)}
    if isinstance(shape, Cylinder | Capsule):
        return {"type": type(shape).__name__.lower(), "radius": float(shape.radius), "length": float(shape.length)}
    if isinstance(shape, Mesh):
        return {"type": "mesh", "mesh": meshes.key(shape)}
    if isinstance(shape, Prism):
        return {"type": "prism", "outline": np.asarray(shape.outline, dtype=float).round(5).tolist(),
                "holes": [np.asarray(h, dtype=float).round(5).tolist() for h in shape.holes],
                "z0": float(shape.z0), "z1": float(shape.z1)}
    raise TypeError(f"no 3-D view of a {type(shape).__name__}")


def _motion_payload(m: ViewMotion) -> dict[str, object]:
    return {"label": m.label, "robot": m.robot, "color": m.color, "time_unit": m.time_unit,
            "ghost": m.ghost, "group": m.group or m.label, "note": m.note, "frames": int(m.times.size),
            "times": _b64(m.times, np.float32), "poses": _b64(_rows12(m.poses), np.float32),
            "trace": None if m.trace is None else _b64(m.trace, np.float32)}


def scene_payload(scene: ViewScene, meshes: MeshTable | None = None) -> dict[str, object]:
    """The JSON-able description the viewer script reads (its meshes go into ``meshes``; with
    None, a table of its own is made and included as ``"meshes"``)."""
    own = meshes is None
    table = MeshTable() if meshes is None else meshes
    out: dict[str, object] = {
        "version": 1, "title": scene.title, "camera": scene.camera, "floor_z": scene.floor_z,
        "region": None if scene.region is None else [float(v) for v in scene.region],
        "notes": list(scene.notes),
        "obstacles": [{"name": o.name, "shape": shape_payload(o.shape, table), "pose": _rows12(o.pose).tolist()}
                      for o in scene.obstacles],
        "robots": [{"name": r.name, "bodies": [
            {"name": b.name, "parts": [{"shape": shape_payload(p.shape, table), "offset": _rows12(p.offset).tolist()}
                                       for p in b.parts]} for b in r.bodies]} for r in scene.robots],
        "motions": [_motion_payload(m) for m in scene.motions],
        "markers": [{"label": k.label, "pose": _rows12(k.pose).tolist(), "size": float(k.size)}
                    for k in scene.markers],
    }
    if own:
        out["meshes"] = table.entries
    return out
