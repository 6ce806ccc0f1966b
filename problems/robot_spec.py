"""The ``robot:`` part of a problem file → a robot model: a catalog robot or any URDF (+ SRDF).

MoveIt semantics: when the kind's section names a MoveIt request (``arm_plan.moveit_request``),
its ``group_name`` is the planning group (unless ``robot.group`` says so already; the two must
agree) and its start state fixes every joint outside the group, e.g. the MBM Panda's fingers at
0.065 m. For the catalog Panda the start state's finger value becomes its ``finger_opening``
unless ``params`` sets one.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ProblemFileNotFoundError, ProblemValidationError, UnknownRobotError
from .schema import RobotSpec


@dataclass(frozen=True)
class RobotHints:
    """What a kind's section says about the robot: the planning ``group``, joint values (rad or m)
    for joints outside it (a MoveIt request's start state), the ``ee_frame`` a pose goal
    constrains; ``source``: where from."""

    group: str | None = None
    joint_values: dict[str, float] = field(default_factory=dict)
    source: str = ""
    ee_frame: str | None = None  # the link a pose goal constrains


def load_robot_spec(spec: RobotSpec | None, base_dir: Path, hints: RobotHints | None = None) -> Any:
    """The robot model of ``spec`` (None when the file has no robot); ``ProblemError`` naming the field."""
    if spec is None:
        return None
    hints = hints or RobotHints()
    if spec.urdf is not None:
        return _urdf_robot(spec, base_dir, hints)
    return _catalog_robot(spec, hints)


def _catalog_robot(spec: RobotSpec, hints: RobotHints) -> Any:
    from motionkit.robots import catalog

    params = {**catalog.state_params(spec.name, hints.joint_values), **spec.params}
    try:
        return catalog.load_robot(spec.name, **params)
    except catalog.UnknownRobotError:
        raise UnknownRobotError(
            f"unknown robot {spec.name!r}",
            field="robot.name" if spec.params else "robot",
            expected="one of " + ", ".join(catalog.list_robots()) + ", or {urdf: FILE}",
            got=spec.name,
        ) from None
    except catalog.RobotParameterError as exc:
        raise ProblemValidationError(f"bad robot parameters: {_one_line(exc)}", field="robot.params") from None


def _resolve(base_dir: Path, path: str, field_name: str, what: str) -> Path:
    p = Path(path)
    p = p if p.is_absolute() else Path(base_dir) / p
    if not p.is_file():
        raise ProblemFileNotFoundError(f"{what} file not found: {p}", field=field_name)
    return p


def _group(spec: RobotSpec, hints: RobotHints) -> str | None:
    if spec.group and hints.group and spec.group != hints.group:
        raise ProblemValidationError(
            f"robot.group {spec.group!r} differs from the MoveIt request's group_name {hints.group!r}",
            field="robot.group", expected=f"{hints.group!r} or no robot.group", got=spec.group)
    return spec.group or hints.group


def _urdf_robot(spec: RobotSpec, base_dir: Path, hints: RobotHints) -> Any:
    from motionkit.robots.srdf import SrdfError
    from motionkit.robots.urdf import RobotDataNotFoundError, UnsupportedUrdfError
    from motionkit.robots.urdf_loader import NoSrdfWarning, load_urdf_robot

    urdf = _resolve(base_dir, spec.urdf, "robot.urdf", "URDF")
    srdf = None if spec.srdf is None else _resolve(base_dir, spec.srdf, "robot.srdf", "SRDF")
    dirs = [str(p if Path(p).is_absolute() else Path(base_dir) / p) for p in spec.package_dirs]
    group = _group(spec, hints)
    try:
        with warnings.catch_warnings():
            # The file may leave the SRDF out on purpose; FORMATS.md documents the default.
            warnings.simplefilter("ignore", NoSrdfWarning)
            return load_urdf_robot(urdf, srdf, group, package_dirs=dirs, joint_values=hints.joint_values,
                                   ee_frame=spec.ee_frame or hints.ee_frame,
                                   base_pose=None if spec.base_pose is None else spec.base_pose.to_matrix())
    except SrdfError as exc:
        field_name = "robot.group" if group is not None and "group" in str(exc) else "robot.srdf"
        raise ProblemValidationError(_one_line(exc), field=field_name) from None
    except (RobotDataNotFoundError, UnsupportedUrdfError) as exc:
        field_name = "robot.ee_frame" if "end-effector frame" in str(exc) else "robot.urdf"
        raise ProblemValidationError(_one_line(exc), field=field_name) from None


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
