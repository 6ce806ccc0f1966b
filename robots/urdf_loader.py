"""``load_urdf_robot``: any URDF (+ optional SRDF) as a motionkit arm, with MoveIt's planning-group semantics.

The planning group's joints are the arm's configuration; every other movable joint is locked
(``pin.buildReducedModel``) at the value given for it in ``joint_values`` (a MoveIt request's
start state), else at 0 clipped into its bounds. A mimic joint outside the group follows its
driving joint's value (``multiplier · q_driver + offset``), as MoveIt holds it. A continuous
joint is a revolute joint bounded to [−π, π] (the bounds MoveIt's OMPL interface gives it; values
read for it are wrapped into that range). Mimic joints inside a group are refused
(``UnsupportedUrdfError``).

Mesh URIs: pinocchio looks ``package://a/b.stl`` and ``a/b.stl`` up as ``<d>/a/b.stl`` for every
package dir ``d``; the URDF's own folder and its parent are always tried after the caller's dirs,
so a robot folder with ``meshes/`` beside the URDF loads as it is.

Collisions: an SRDF's ``disable_collisions`` pairs are allowed. Without an SRDF, shapes on
adjacent links (a joint between them) are allowed to touch and every other pair is checked;
a ``NoSrdfWarning`` says so.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import threading
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .catalog import freeze_model_arrays
from .srdf import Srdf, SrdfError, group_joint_names, group_tip_link, read_srdf
from .urdf import (
    RobotDataNotFoundError,
    UnsupportedUrdfError,
    UrdfArm,
    load_pinocchio_model,
    urdf_text_without_continuous,
    wrap_continuous,
)


class NoSrdfWarning(UserWarning):
    """A URDF robot loaded without an SRDF: only same-link and adjacent-link shapes may touch."""


def load_urdf_robot(
    urdf: str | Path,
    srdf: str | Path | None = None,
    group: str | None = None,
    *,
    package_dirs: Sequence[str | Path] = (),
    joint_values: Mapping[str, float] | None = None,
    ee_frame: str | None = None,
    name: str | None = None,
    home: Sequence[float] | None = None,
    base_pose=None,
    **limits,
) -> UrdfArm:
    """An ``UrdfArm`` of ``urdf`` planning ``group`` (all movable joints when None).

    ``joint_values`` {joint name: value (rad or m)} fixes the joints outside the group (extra
    names, e.g. joints the URDF does not have, are ignored, as MoveIt ignores them). ``ee_frame``
    defaults to the group's chain tip or end-effector parent link from the SRDF, else the child
    link of the group's last joint. ``home`` defaults to 0 clipped into each joint's bounds.
    ``base_pose`` (4, 4): the URDF root's pose in the world frame (MoveIt's fixed virtual joint;
    default identity). A continuous joint is planned in [−π, π]; its held value is wrapped into it.
    ``limits``: ``velocity``, ``acceleration``, ``jerk`` (dof,) and ``limits_source``, passed to
    ``UrdfArm``. Raises ``RobotDataNotFoundError`` (missing file, URDF that does not parse, mesh
    not found), ``SrdfError`` (bad SRDF, unknown group/link) or ``UnsupportedUrdfError``.
    """
    urdf = Path(urdf)
    if not urdf.is_file():
        raise RobotDataNotFoundError(f"URDF file not found: {urdf}")
    if srdf is not None and not Path(srdf).is_file():
        raise SrdfError(f"SRDF file not found: {srdf}")
    if base_pose is not None:
        limits = {**limits, "base_pose": np.asarray(base_pose, dtype=float)}
    digests = (_file_digest(urdf), _file_digest(srdf))
    key = _cache_key(urdf, srdf, digests, group, package_dirs, _held(urdf, srdf, digests, group, joint_values),
                     ee_frame, name, home, limits)
    with _lock:
        arm = _cache.get(key)
    if arm is None:
        arm = _build(urdf, srdf, group, package_dirs, dict(joint_values or {}), ee_frame, name, home, limits)
        freeze_model_arrays(arm)
        with _lock:
            _cache[key] = arm
    return copy.copy(arm)


# Robots built in this process, by their files' contents and the arguments: a problem suite of one
# robot (MBM: 280 problems) loads its meshes once. Callers get shallow copies with read-only arrays.
_cache: dict[tuple, UrdfArm] = {}
_lock = threading.Lock()


def _file_digest(path: str | Path | None) -> str:
    return "" if path is None else hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _held(urdf: Path, srdf, digests: tuple[str, str], group,
          joint_values: Mapping[str, float] | None) -> dict[str, float]:
    """The values among ``joint_values`` that shape the robot: those of joints outside the planned
    ones (a MoveIt start state names the group's joints too; the MBM UR5 table_under_pick requests
    start each from its own arm pose, and keying on those built one 115 MB robot per problem)."""
    values = dict(joint_values or {})
    planned = _planned_joints(str(urdf.resolve()), digests[0], None if srdf is None else str(srdf), digests[1],
                              group)
    return {k: v for k, v in values.items() if k not in planned}


@functools.lru_cache(maxsize=64)
def _planned_joints(urdf: str, urdf_digest: str, srdf: str | None, srdf_digest: str, group: str | None) -> frozenset:
    """Names of the joints ``_build`` plans (empty when the files do not load: ``_build`` reports that)."""
    try:
        info = None if srdf is None else read_srdf(srdf)
        if group is not None and info is None:
            return frozenset()
        return frozenset(_planned_names(load_pinocchio_model(urdf), Path(urdf), info, group))
    except Exception:  # noqa: BLE001 - any failure here is _build's to report, with its own message
        return frozenset()


def _planned_names(full, urdf: Path, info: Srdf | None, group: str | None) -> tuple[str, ...]:
    """The joints of ``group`` in MoveIt's order, or every movable joint but the mimic ones (no group)."""
    if group is not None:
        return group_joint_names(info, group, full)
    return tuple(full.names[j] for j in range(1, full.njoints) if full.names[j] not in _mimics(urdf))


def _cache_key(urdf, srdf, digests, group, package_dirs, joint_values, ee_frame, name, home, limits) -> tuple:
    def frozen(v):
        return None if v is None else tuple(np.asarray(v, dtype=float).reshape(-1).tolist())

    return (str(urdf.resolve()), digests[0], None if srdf is None else str(Path(srdf).resolve()), digests[1], group,
            tuple(map(str, package_dirs)),
            tuple(sorted((k, float(v)) for k, v in (joint_values or {}).items())), ee_frame, name, frozen(home),
            tuple(sorted((k, v if isinstance(v, str) else frozen(v)) for k, v in limits.items())))


def _build(urdf: Path, srdf, group, package_dirs, joint_values: dict[str, float], ee_frame, name, home,
           limits) -> UrdfArm:
    _check_xml(urdf)
    try:
        full = load_pinocchio_model(str(urdf))
    except RobotDataNotFoundError as exc:
        raise RobotDataNotFoundError(f"cannot parse URDF {urdf}: {_first_line(exc)}") from None
    continuous = urdf_text_without_continuous(str(urdf))[1]
    info = _read_srdf_or_warn(srdf, urdf)
    if group is not None and info is None:
        raise SrdfError(f"group {group!r} given without an SRDF to define it")
    planned = _planned_names(full, urdf, info, group)
    held = {k: wrap_continuous(v) if k in continuous else v for k, v in joint_values.items()}
    locked = _locked_values(full, urdf, planned, held)
    dirs = [str(d) for d in package_dirs] + [str(urdf.parent), str(urdf.parent.parent)]
    frame = ee_frame or _default_ee_frame(info, group, full, planned)
    arm = UrdfArm(
        name or _robot_name(urdf), str(urdf), ee_frame=frame,
        home=_home(full, planned) if home is None else home,
        package_dirs=dirs, locked_joints=locked,
        srdf_path=None if info is None else info.path, **limits,
    )
    arm.planning_group = group
    return arm


def _check_xml(urdf: Path) -> None:
    """Refuse a file that is not a URDF's XML before urdfdom sees it (urdfdom prints its own parse
    errors on the process's stderr)."""
    try:
        root = ET.parse(urdf).getroot()
    except ET.ParseError as exc:
        raise RobotDataNotFoundError(f"cannot parse URDF {urdf}: {exc}") from None
    if root.tag != "robot":
        raise RobotDataNotFoundError(f"cannot parse URDF {urdf}: the root element is <{root.tag}>, not <robot>")


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _robot_name(urdf: Path) -> str:
    try:
        return ET.parse(urdf).getroot().get("name") or urdf.stem
    except ET.ParseError:
        return urdf.stem


def _read_srdf_or_warn(srdf: str | Path | None, urdf: Path) -> Srdf | None:
    if srdf is None:
        warnings.warn(
            f"{urdf.name}: no SRDF given, so shapes on adjacent links may touch and every other pair of "
            "links is checked for self-collision; pass an SRDF to use its disabled pairs",
            NoSrdfWarning, stacklevel=3,
        )
        return None
    return read_srdf(srdf)


def _mimics(urdf: Path) -> dict[str, tuple[str, float, float]]:
    """{mimic joint: (driving joint, multiplier, offset)} from the URDF's ``<mimic>`` tags."""
    out = {}
    for joint in ET.parse(urdf).getroot().iter("joint"):
        m = joint.find("mimic")
        if m is not None and joint.get("type") != "fixed":
            out[joint.get("name")] = (m.get("joint"), float(m.get("multiplier", 1.0)), float(m.get("offset", 0.0)))
    return out


def _locked_values(full, urdf: Path, planned: tuple[str, ...], values: dict[str, float]) -> dict[str, float]:
    """Values (rad or m) of every movable joint outside ``planned``: given, mimicked, or 0 clipped."""
    mimics = _mimics(urdf)
    for joint, (driver, _, _) in mimics.items():
        if joint in planned or driver in planned:
            raise UnsupportedUrdfError(f"{urdf.name}: mimic joint {joint!r} driven by {driver!r} would move with "
                                       "the planning group, which is not supported; leave both out of the group")
    locked = {}
    for j in range(1, full.njoints):
        jname = full.names[j]
        if jname in planned:
            continue
        if jname in mimics and jname not in values:
            driver, mult, offset = mimics[jname]
            base = values.get(driver, _clipped_zero(full, full.getJointId(driver)))
            locked[jname] = mult * float(base) + offset
        else:
            locked[jname] = float(values.get(jname, _clipped_zero(full, j)))
    return locked


def _clipped_zero(full, j: int) -> float:
    jm = full.joints[j]
    if jm.nq != 1:
        raise UnsupportedUrdfError(f"joint {full.names[j]} ({jm.shortname()}) is not a 1-DoF joint")
    lo, hi = full.lowerPositionLimit[jm.idx_q], full.upperPositionLimit[jm.idx_q]
    return float(np.clip(0.0, lo, hi))


def _home(full, planned: tuple[str, ...]) -> np.ndarray:
    return np.array([_clipped_zero(full, full.getJointId(n)) for n in planned])


def _default_ee_frame(info: Srdf | None, group: str | None, full, planned: tuple[str, ...]) -> str:
    if info is not None and group is not None:
        tip = group_tip_link(info, group)
        if tip is not None:
            return tip
    last = max(full.getJointId(n) for n in planned)
    for f in full.frames:
        if f.parentJoint == last and str(f.type).endswith("BODY"):
            return f.name
    return full.names[last]


__all__ = ["NoSrdfWarning", "SrdfError", "load_urdf_robot"]
