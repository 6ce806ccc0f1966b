"""The shared part of a problem file (everything but the kind's own section), as pydantic models.

A problem file is YAML::

    format_version: 1
    name: reach_left
    kind: ik
    description: ...
    robot: planar2r                      # or {name: planar2r, params: {l1: 1.0, l2: 0.8}}
                                         # or {urdf: my_arm.urdf, srdf: my_arm.srdf, group: arm}
    scene:
      obstacles:
        - {name: post, type: box, size: [0.1, 0.1, 1.0], pose: {position: [0.5, 0, 0.5], rpy: [0, 0, 0]}}
      moveit: scenes/table.yaml          # optional, relative to this file
    planners:
      - {id: ik.analytic, options: {}}
    time_limit: 5.0                      # s, per planner run
    seed: 0
    expected: {status: solved}
    ik: {...}                            # the kind's section, validated by problems/kinds/ik.py

Unknown keys are rejected at every level. docs/FORMATS.md is the reference.
"""

from __future__ import annotations

import math
import types
import typing
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, BeforeValidator, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .types import Integer, NonNegativeNumber, Number, PoseSpec, PositiveNumber, StrictModel, fixed_vector

FORMAT_VERSIONS = (1,)
"""The ``format_version`` values this code reads."""

Name = Annotated[str, Field(strict=True, min_length=1)]
PositiveVec3 = fixed_vector(3, PositiveNumber)
StatusName = Literal["solved", "failed", "infeasible", "timeout", "error"]


def _robot_from_name(value: Any) -> Any:
    return {"name": value} if isinstance(value, str) else value


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _numeric_params(params: dict[str, Any]) -> dict[str, Any]:
    """Robot ``params``: each a finite number or a list of them (a strict number, as everywhere)."""
    for key, v in params.items():
        if not (_is_number(v) or (isinstance(v, list) and all(_is_number(x) for x in v))):
            raise PydanticCustomError("float_type", "a finite number or a list of them",
                                      {"field": str(key), "value": v})
    return params


class RobotSpec(StrictModel):
    """The robot: a catalog one (``name`` as in ``motionkit list robots``, ``params`` passed to
    ``load_robot``) or any URDF (``urdf``, optional ``srdf``, ``group``, ``package_dirs``,
    ``ee_frame``, ``base_pose``: the URDF root's pose in the world frame, in which the scene and
    pose goals are then given; paths relative to the problem file), loaded by ``robots.load_urdf_robot``.
    ``params``: each a strict number or a list of them; the robot's builder checks names and ranges.
    """

    name: Name | None = None
    params: Annotated[dict[str, Any], AfterValidator(_numeric_params)] = Field(default_factory=dict)
    urdf: Name | None = None
    srdf: Name | None = None
    group: Name | None = None
    package_dirs: list[Name] = Field(default_factory=list)
    ee_frame: Name | None = None
    base_pose: PoseSpec | None = None

    @model_validator(mode="after")
    def _one_source(self) -> RobotSpec:
        if (self.name is None) == (self.urdf is None):
            raise PydanticCustomError("robot_source", "give exactly one of 'name' (a catalog robot) or 'urdf'")
        urdf_only = [k for k in ("srdf", "group", "ee_frame", "base_pose") if getattr(self, k) is not None]
        if self.package_dirs:
            urdf_only.append("package_dirs")
        if self.name is not None and urdf_only:
            raise PydanticCustomError("robot_source", "{keys} only go with 'urdf', not with a catalog 'name'",
                                      {"keys": ", ".join(urdf_only)})
        if self.urdf is not None and self.params:
            raise PydanticCustomError("robot_source", "'params' only go with a catalog 'name', not with 'urdf'")
        return self


RobotField = Annotated[RobotSpec, BeforeValidator(_robot_from_name)]

# which size fields each obstacle type needs (all others are refused)
SHAPE_FIELDS: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "mesh": ("file",),
}
_OPTIONAL_SHAPE_FIELDS = {"mesh": ("scale",)}


class ObstacleSpec(StrictModel):
    """One obstacle, in the robot's base frame.

    ``box``: ``size`` full side lengths [x, y, z] m. ``sphere``: ``radius``. ``cylinder`` and
    ``capsule``: ``radius`` and ``length`` along the local z axis (a capsule's length excludes
    its caps). ``mesh``: ``file`` (STL, relative to the problem file) and optional ``scale``
    [sx, sy, sz]. ``pose`` defaults to the identity.
    """

    name: Name
    type: Literal["box", "sphere", "cylinder", "capsule", "mesh"]
    size: PositiveVec3 | None = None
    radius: PositiveNumber | None = None
    length: PositiveNumber | None = None
    file: Name | None = None
    scale: PositiveVec3 | None = None
    pose: PoseSpec = Field(default_factory=PoseSpec.identity)

    @model_validator(mode="after")
    def _fields_for_type(self) -> ObstacleSpec:
        needed = SHAPE_FIELDS[self.type]
        allowed = needed + _OPTIONAL_SHAPE_FIELDS.get(self.type, ())
        for key in needed:
            if getattr(self, key) is None:
                raise PydanticCustomError("missing", f"a {self.type} needs '{key}'", {"field": key})
        for key in ("size", "radius", "length", "file", "scale"):
            if key not in allowed and getattr(self, key) is not None:
                raise PydanticCustomError(
                    "extra_forbidden", f"'{key}' does not apply to a {self.type}", {"field": key}
                )
        return self


class SceneSpec(StrictModel):
    """Obstacles listed here, plus (optionally) those of a MoveIt PlanningScene YAML file."""

    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    moveit: Name | None = None

    @model_validator(mode="after")
    def _unique_names(self) -> SceneSpec:
        seen: set[str] = set()
        for i, ob in enumerate(self.obstacles):
            if ob.name in seen:
                raise PydanticCustomError(
                    "duplicate_name",
                    f"obstacle name {ob.name!r} used twice",
                    {"field": f"obstacles[{i}].name"},
                )
            seen.add(ob.name)
        return self


class PlannerEntry(StrictModel):
    """A planner to run: its registry ``id`` and ``options`` (checked against its options model)."""

    id: Name
    options: dict[str, Any] = Field(default_factory=dict)


class FigureSpec(StrictModel):
    """An expected figure of a Result (a ``stats`` entry or ``solve_time_s``) for regression.

    Either ``value`` with ``abs_tol`` and/or ``rel_tol``, or bounds ``min`` / ``max``.
    """

    value: Number | None = None
    abs_tol: NonNegativeNumber | None = None
    rel_tol: NonNegativeNumber | None = None
    min: Number | None = None
    max: Number | None = None

    @model_validator(mode="after")
    def _something_to_check(self) -> FigureSpec:
        if self.value is None and self.min is None and self.max is None:
            raise PydanticCustomError("figure_empty", "give 'value' (with abs_tol/rel_tol) or 'min'/'max'")
        if self.value is None and (self.abs_tol is not None or self.rel_tol is not None):
            raise PydanticCustomError("figure_tol", "'abs_tol'/'rel_tol' need a 'value'")
        return self


class PlannerExpectation(StrictModel):
    status: StatusName | None = None
    figures: dict[str, FigureSpec] = Field(default_factory=dict)


class ExpectedSpec(StrictModel):
    """The expected outcome, for regression: ``status`` and ``figures`` for every planner run,
    ``planners: {id: {status, figures}}`` to override per planner."""

    status: StatusName | None = None
    figures: dict[str, FigureSpec] = Field(default_factory=dict)
    planners: dict[str, PlannerExpectation] = Field(default_factory=dict)

    def for_planner(self, planner_id: str) -> PlannerExpectation:
        """The expectation that applies to one planner's run (per-planner entries win)."""
        own = self.planners.get(planner_id)
        figures = dict(self.figures)
        if own is not None:
            figures.update(own.figures)
        status = own.status if own is not None and own.status is not None else self.status
        return PlannerExpectation(status=status, figures=figures)


class ProblemFile(StrictModel):
    """The shared part of a problem file. The kind's section is validated separately."""

    format_version: Integer
    name: Name
    kind: Name
    description: str = ""
    robot: RobotField | None = None
    scene: SceneSpec = Field(default_factory=SceneSpec)
    planners: list[PlannerEntry] = Field(min_length=1)
    time_limit: PositiveNumber = 10.0
    seed: Annotated[int, Field(strict=True, ge=0)] = 0
    expected: ExpectedSpec | None = None

    @field_validator("format_version")
    @classmethod
    def _known_version(cls, v: int) -> int:
        if v not in FORMAT_VERSIONS:
            raise PydanticCustomError(
                "format_version",
                "unsupported format_version",
                {"expected": " or ".join(map(str, FORMAT_VERSIONS)), "value": v},
            )
        return v


def _core_type(tp: Any) -> Any:
    """Strip Annotated / Optional wrappers; for a union keep its first model or container member."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
            continue
        if origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
            tp = models[0] if models else args[0]
            continue
        return tp


def allowed_keys(model: type[BaseModel], loc: tuple) -> list[str] | None:
    """The keys a mapping at ``loc`` (a pydantic error location) accepts, or None if unknown."""
    tp: Any = model
    for part in loc:
        tp = _core_type(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if not isinstance(part, str) or part not in tp.model_fields:
                return None
            tp = tp.model_fields[part].annotation
        elif typing.get_origin(tp) in (list, tuple) and isinstance(part, int):
            tp = typing.get_args(tp)[0]
        elif typing.get_origin(tp) is dict:
            tp = typing.get_args(tp)[1]
        else:
            return None
    tp = _core_type(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return list(tp.model_fields)
    return None
