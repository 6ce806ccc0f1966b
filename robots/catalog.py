"""The built-in robots, by name: ``load_robot("puma560")``, ``list_robots()``.

Models are built once per (name, parameters) and cached. Every call returns a shallow copy
whose arrays (home, limits, DH base/tool, geometry offsets, mesh data) are read-only, so a
caller can neither change the cached model nor another caller's copy: assigning an
attribute changes only the caller's own copy, and writing into an array raises ValueError.
"""

from __future__ import annotations

import copy
import inspect
import threading
from collections.abc import Callable, Sequence
from math import pi

import numpy as np

from .dh import DHJoint, SerialChain
from .geometry import CollisionGeometry, Mesh, Sphere, capsule_between
from .limits import JointLimits
from .model import ArmModel


class UnknownRobotError(KeyError):
    """A robot name that the catalog does not know; the message lists the known names."""

    def __init__(self, name: str, known: Sequence[str]) -> None:
        self.name = name
        self.known = tuple(known)
        super().__init__(name)

    def __str__(self) -> str:
        return f"unknown robot {self.name!r}; known robots: {', '.join(self.known)}"


class RobotParameterError(ValueError):
    """A parameter that a catalog robot does not accept, or a value it cannot use."""


# Planar toy arms: nominal rate limits so trajectory examples have finite bounds. They are
# not a real robot's data; pass velocity=/acceleration=/jerk= to change them.
_PLANAR_RATES = {"velocity": 2.0, "acceleration": 5.0, "jerk": 50.0}


def _dh_link_capsules(joints: Sequence[DHJoint], radius: float, prefix: str) -> list[CollisionGeometry]:
    """Capsules along the physical segments of each standard-DH link.

    Link i (frame i) carries the segment from the origin of frame i-1 along z_{i-1} by d_i
    (the elbow point) and then along x_i by a_i to the origin of frame i. In frame i the
    origin of frame i-1 is -(a, d·sin α, d·cos α) and the elbow point is (-a, 0, 0);
    neither depends on θ_i, so the capsules are rigid in the link frame. Zero-length
    segments are skipped (prismatic links use their offset as the nominal d).
    """
    out: list[CollisionGeometry] = []
    for i, j in enumerate(joints, start=1):
        d = j.offset if j.prismatic else j.d
        start = -np.array([j.a, d * np.sin(j.alpha), d * np.cos(j.alpha)])
        elbow = np.array([-j.a, 0.0, 0.0])
        if abs(d) > 1e-9:
            out.append(capsule_between(f"{prefix}link{i}_d", i, start, elbow, radius))
        if abs(j.a) > 1e-9:
            out.append(capsule_between(f"{prefix}link{i}_a", i, elbow, np.zeros(3), radius))
    return out


def _number(v, what: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise RobotParameterError(f"{what} must be a number, got {v!r}") from None
    if not np.isfinite(x):
        raise RobotParameterError(f"{what} must be finite, got {v!r}")
    return x


def _vector(v, n: int, what: str) -> np.ndarray:
    """``v`` (a number or n numbers) as a float (n,) array, or RobotParameterError."""
    try:
        arr = np.asarray(v, dtype=float)
        return np.broadcast_to(arr, (n,)).copy()
    except (TypeError, ValueError):
        raise RobotParameterError(f"{what}: expected a number or {n} numbers, got {v!r}") from None


def _rate_limits(n: int, velocity, acceleration, jerk) -> dict[str, np.ndarray]:
    out = {}
    for what, v in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
        arr = _vector(v, n, what)
        if np.any(np.isnan(arr)) or np.any(arr <= 0):
            raise RobotParameterError(f"{what} limits must be positive, got {arr.tolist()}")
        out[what] = arr
    return out


def _planar(
    lengths: Sequence[float],
    name: str,
    lower=None,
    upper=None,
    radius: float = 0.05,
    velocity=_PLANAR_RATES["velocity"],
    acceleration=_PLANAR_RATES["acceleration"],
    jerk=_PLANAR_RATES["jerk"],
) -> SerialChain:
    n = len(lengths)
    lengths = [_number(v, f"{name}: link length l{k}") for k, v in enumerate(lengths, start=1)]
    for k, length in enumerate(lengths, start=1):
        if length <= 0:
            raise RobotParameterError(f"{name}: link length l{k} must be positive (m), got {length}")
    radius = _number(radius, f"{name}: radius")
    if radius <= 0:
        raise RobotParameterError(f"{name}: radius must be positive, got {radius}")
    lo = np.full(n, -pi) if lower is None else _vector(lower, n, f"{name}: lower")
    hi = np.full(n, pi) if upper is None else _vector(upper, n, f"{name}: upper")
    if np.any(lo >= hi):
        raise RobotParameterError(f"{name}: every lower limit must be below its upper limit, got {lo} / {hi}")
    given = lower is not None or upper is not None
    limits = JointLimits.make(
        lo, hi, **_rate_limits(n, velocity, acceleration, jerk),
        source=("position: " + ("given by the caller" if given else "±π default")
                + "; velocity/acceleration/jerk: nominal values for this toy arm (not a real robot)"),
    )
    joints = tuple(DHJoint(a=float(length), name=f"joint{k}") for k, length in enumerate(lengths, start=1))
    home = np.clip(np.zeros(n), lo, hi)
    return SerialChain(
        name=name, joints=joints, limits=limits, home=home,
        geometries=tuple(_dh_link_capsules(joints, radius, "")), ee_frame="tool", planar=True,
    )


def _planar2r(l1: float = 1.0, l2: float = 1.0, lower=None, upper=None, radius: float = 0.05,
              velocity=_PLANAR_RATES["velocity"], acceleration=_PLANAR_RATES["acceleration"],
              jerk=_PLANAR_RATES["jerk"]) -> SerialChain:
    """Planar 2R arm in the x-y plane, joints about z; ``l1``, ``l2`` in m."""
    return _planar((l1, l2), "planar2r", lower, upper, radius, velocity, acceleration, jerk)


def _planar3r(l1: float = 1.0, l2: float = 1.0, l3: float = 1.0, lower=None, upper=None,
              radius: float = 0.05, velocity=_PLANAR_RATES["velocity"],
              acceleration=_PLANAR_RATES["acceleration"], jerk=_PLANAR_RATES["jerk"]) -> SerialChain:
    """Planar 3R arm in the x-y plane, joints about z; ``l1``, ``l2``, ``l3`` in m."""
    return _planar((l1, l2, l3), "planar3r", lower, upper, radius, velocity, acceleration, jerk)


# Opening of each Panda finger (m) when the fingers are locked: fully open, the URDF upper limit
# (the MBM start states say 0.065, beyond that limit).
PANDA_FINGER_OPENING = 0.04

# Corke's joint limits (deg): roboticstoolbox-python 1.5 models.DH.Puma560 and the MATLAB
# toolbox's mdl_puma560; (lower, upper) per joint.
_PUMA_QLIM_DEG = ((-160.0, 160.0), (-45.0, 225.0), (-225.0, 45.0), (-110.0, 170.0), (-100.0, 100.0),
                  (-266.0, 266.0))


def _puma560(radius: float = 0.05) -> SerialChain:
    """Unimation PUMA 560, standard DH (Corke, roboticstoolbox-python ``models.DH.Puma560``).

    Table (a, α, d) per joint, θ = q, no offsets, d1 = 0 so frame 0 is at the shoulder:
    (0, π/2, 0), (0.4318, 0, 0), (0.0203, −π/2, 0.15005), (0, π/2, 0.4318), (0, −π/2, 0),
    (0, 0, 0). The end-effector is frame 6 (the wrist centre; no tool transform).
    roboticstoolbox's model has d1 = 0.6718 (the shoulder height); here d1 = 0, so frame 0
    sits at the shoulder and its poses are ``Tz(−0.6718)`` times the toolbox's.
    """
    radius = _number(radius, "puma560: radius")
    if radius <= 0:
        raise RobotParameterError(f"puma560: radius must be positive, got {radius}")
    joints = (
        DHJoint(a=0.0, alpha=pi / 2, d=0.0, name="joint1"),
        DHJoint(a=0.4318, alpha=0.0, d=0.0, name="joint2"),
        DHJoint(a=0.0203, alpha=-pi / 2, d=0.15005, name="joint3"),
        DHJoint(a=0.0, alpha=pi / 2, d=0.4318, name="joint4"),
        DHJoint(a=0.0, alpha=-pi / 2, d=0.0, name="joint5"),
        DHJoint(a=0.0, alpha=0.0, d=0.0, name="joint6"),
    )
    qlim = np.deg2rad(np.array(_PUMA_QLIM_DEG))
    limits = JointLimits.make(
        qlim[:, 0], qlim[:, 1],
        source=("position: Corke, roboticstoolbox-python 1.5 models.DH.Puma560 qlim (= MATLAB RTB "
                "mdl_puma560): [-160,160], [-45,225], [-225,45], [-110,170], [-100,100], [-266,266] deg; "
                "velocity/acceleration/jerk: not in that model, unknown (inf)"),
    )
    geoms = _dh_link_capsules(joints, radius, "")
    # Links 4-6 form a spherical wrist whose frames share one origin; a sphere there stands
    # for the wrist/flange and touches links 4 and 5 by construction.
    geoms.append(CollisionGeometry(name="link6_wrist", link=6, shape=Sphere(radius=radius)))
    allowed = set()
    for g in geoms:
        for h in geoms:
            same_or_next = abs(g.link - h.link) <= 1
            wrist = g.link >= 4 and h.link >= 4
            if g.name != h.name and (same_or_next or wrist):
                allowed.add(frozenset((g.name, h.name)))
    return SerialChain(
        name="puma560", joints=joints, limits=limits, home=np.zeros(6), geometries=tuple(geoms),
        ee_frame="link6", allowed_collisions=frozenset(allowed),
    )


def _ur5() -> ArmModel:
    from .urdf import build_ur5

    return build_ur5()


def _panda(finger_opening: float = PANDA_FINGER_OPENING) -> ArmModel:
    from .urdf import PANDA_MAX_FINGER_OPENING, build_panda

    opening = _number(finger_opening, "panda: finger_opening")
    if not 0.0 <= opening <= PANDA_MAX_FINGER_OPENING:
        raise RobotParameterError(
            f"panda: finger_opening must lie in [0, {PANDA_MAX_FINGER_OPENING}] m, got {opening}")
    return build_panda(finger_opening=opening)


_BUILDERS: dict[str, Callable[..., ArmModel]] = {
    "planar2r": _planar2r,
    "planar3r": _planar3r,
    "puma560": _puma560,
    "ur5": _ur5,
    "panda": _panda,
}

_cache: dict[tuple, ArmModel] = {}
_lock = threading.Lock()


# Catalog parameters that a start state sets (MoveIt semantics: joints outside the planning group
# keep their start values): robot -> {start-state joint name: parameter}.
_STATE_PARAMS: dict[str, dict[str, str]] = {"panda": {"panda_finger_joint1": "finger_opening"}}


def state_params(name: str, joint_values: dict[str, float]) -> dict[str, float]:
    """The ``load_robot`` parameters that the joint values of a start state fix for catalog robot ``name``
    (the Panda's ``finger_opening`` from ``panda_finger_joint1``, m); {} for the others."""
    table = _STATE_PARAMS.get(name, {})
    return {param: float(joint_values[joint]) for joint, param in table.items() if joint in joint_values}


def list_robots() -> list[str]:
    """Names accepted by ``load_robot``, sorted."""
    return sorted(_BUILDERS)


def freeze_model_arrays(model: ArmModel) -> None:
    """Make every array the model exposes read-only (in place)."""

    def ro(a):
        if isinstance(a, np.ndarray):
            a.setflags(write=False)

    for attr in ("home", "base", "tool", "revolute"):
        ro(getattr(model, attr, None))
    lim = model.limits
    for attr in ("lower", "upper", "velocity", "acceleration", "jerk"):
        ro(getattr(lim, attr))
    for g in model.geometries:
        ro(g.offset)
        if isinstance(g.shape, Mesh):
            ro(g.shape.vertices)
            ro(g.shape.faces)
    if isinstance(model, SerialChain):
        # Warm the lazily built tables so that every copy shares them.
        for arr in model._table.values():
            ro(arr)
        model._rows  # noqa: B018
    for joint in getattr(model, "_chain", ()):
        ro(joint.placement)
        ro(joint.axis)


def _param_key(params: dict) -> tuple:
    def hashable(v):
        if isinstance(v, np.ndarray | list | tuple):
            return tuple(hashable(x) for x in np.asarray(v, dtype=float).reshape(-1))
        return v

    return tuple(sorted((k, hashable(v)) for k, v in params.items()))


def load_robot(name: str, **params) -> ArmModel:
    """The catalog robot ``name`` built with ``params`` (e.g. ``load_robot("planar2r", l1=1.0, l2=0.8)``).

    Parameters by robot: planar2r ``l1, l2``; planar3r ``l1, l2, l3`` (m, default 1.0; also
    ``lower``, ``upper`` joint limits in rad (default ±π), ``radius`` of the link capsules,
    ``velocity``, ``acceleration``, ``jerk``); puma560 ``radius``; ur5 none; panda
    ``finger_opening`` (m per finger). Raises ``UnknownRobotError`` for an unknown name and
    ``RobotParameterError`` for a parameter the robot does not take or a bad value.
    """
    if not isinstance(name, str) or name not in _BUILDERS:
        raise UnknownRobotError(str(name), list_robots())
    try:
        key = (name, _param_key(params))
        hash(key)
    except (TypeError, ValueError) as exc:
        raise RobotParameterError(f"{name}: parameters must be numbers or number lists: {exc}") from None
    builder = _BUILDERS[name]
    signature = inspect.signature(builder)
    try:
        signature.bind(**params)
    except TypeError:
        accepted = ", ".join(signature.parameters) or "none"
        raise RobotParameterError(
            f"{name}: unknown parameter(s) {sorted(set(params) - set(signature.parameters))}; "
            f"accepted: {accepted}"
        ) from None
    with _lock:
        model = _cache.get(key)
        if model is None:
            model = builder(**params)
            freeze_model_arrays(model)
            _cache[key] = model
    return copy.copy(model)
