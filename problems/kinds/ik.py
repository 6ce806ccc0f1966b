"""The ``ik:`` section: inverse kinematics of one pose, a list of poses or a Cartesian line.

Schema (lengths in m, angles in rad, poses of the end-effector in the robot's base frame)::

    ik:
      # exactly one target source:
      target: {position: [x, y, z], rpy: [r, p, y]}          # or quaternion: [x, y, z, w]
      targets: [{position: ..., rpy: ...}, ...]              # a path of poses
      line: {start: {position: ..., rpy: ...}, end: {...}, steps: 20}   # a Cartesian line
      current: [q1, ..., qn]        # the configuration the arm is in (default: the robot's home)
      weights: [w1, ..., wn]        # F = Σ wᵢ|Δθᵢ| (default: larger for proximal joints)
      selection: weighted           # weighted | linf | limits | manipulability | clearance
      position_tolerance: 1.0e-6    # m
      orientation_tolerance: 1.0e-6 # rad (angle of the residual rotation)
      min_clearance: 0.01           # m, optional: reject solutions closer than this to an obstacle
      max_joint_step: 0.3           # rad, optional: largest joint change between path poses
      position_only: false          # true for arms that cannot set the orientation (planar 2R)
      nominal: [q1, ..., qn]        # optional posture for the NLP "nominal" cost

The scene comes from the file's shared ``scene:`` part.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from motionkit.planners.ik.path import cartesian_line
from motionkit.planners.ik.problem import IKInputError, IKProblem
from pydantic import Field, model_validator
from pydantic_core import PydanticCustomError

from ..errors import ProblemValidationError
from ..types import NonNegativeNumber, PoseSpec, PositiveNumber, StrictModel, Vector
from . import BuildContext, Section, check_in_limits, check_vector, register_kind, require_robot


class LineSpec(StrictModel):
    """A straight Cartesian line from ``start`` to ``end`` in ``steps`` poses (slerp for the rotation)."""

    start: PoseSpec
    end: PoseSpec
    steps: int = Field(default=20, ge=2, le=10000, strict=True)


class IKSection(Section):
    target: PoseSpec | None = None
    targets: list[PoseSpec] | None = Field(None, max_length=10000)  # as many poses as a line may have
    line: LineSpec | None = None
    current: Vector | None = None
    weights: Vector | None = None
    selection: Literal["weighted", "linf", "limits", "manipulability", "clearance"] = "weighted"
    position_tolerance: PositiveNumber = 1e-6
    orientation_tolerance: PositiveNumber = 1e-6
    min_clearance: NonNegativeNumber | None = None
    max_joint_step: PositiveNumber | None = None
    position_only: bool = False
    nominal: Vector | None = None

    @model_validator(mode="after")
    def _one_target_source(self) -> IKSection:
        given = [k for k in ("target", "targets", "line") if getattr(self, k) is not None]
        if len(given) != 1:
            raise PydanticCustomError("ik_target", "give exactly one of 'target', 'targets' or 'line' (got {given})",
                                      {"given": ", ".join(given) or "none"})
        if self.targets is not None and len(self.targets) == 0:
            raise PydanticCustomError("ik_targets", "'targets' must list at least one pose")
        return self


def build(section: IKSection, ctx: BuildContext) -> IKProblem:
    """The planner-layer ``IKProblem`` of an ``ik:`` section."""
    robot = require_robot(ctx)
    if not hasattr(robot, "fk_batch"):
        raise ProblemValidationError("the ik kind needs an arm", field="robot", expected="an arm model",
                                     got=getattr(robot, "name", type(robot).__name__), file=ctx.file)
    n = robot.dof
    if getattr(robot, "planar", False) and n == 2 and not section.position_only:
        raise ProblemValidationError("a planar 2R arm cannot set the end-effector orientation",
                                     field="ik.position_only", expected="true for a 2-joint planar arm",
                                     got=section.position_only, file=ctx.file)
    if section.target is not None:
        targets = section.target.to_matrix()[None]
    elif section.targets is not None:
        targets = np.array([p.to_matrix() for p in section.targets])
    else:
        targets = cartesian_line(section.line.start.to_matrix(), section.line.end.to_matrix(), section.line.steps)
    current = None if section.current is None else check_in_limits(robot, section.current, "ik.current")
    weights = None
    if section.weights is not None:
        weights = check_vector(section.weights, n, "ik.weights")
        if np.any(weights < 0):
            raise ProblemValidationError("weights must be non-negative", field="ik.weights",
                                         expected=f"{n} numbers ≥ 0", got=section.weights, file=ctx.file)
    nominal = None if section.nominal is None else check_vector(section.nominal, n, "ik.nominal")
    if section.selection == "clearance" and (ctx.scene is None or not getattr(ctx.scene, "obstacles", ())):
        raise ProblemValidationError("selection 'clearance' needs obstacles in the scene", field="ik.selection",
                                     expected="a scene with obstacles", got=section.selection, file=ctx.file)
    try:
        return IKProblem(robot=robot, targets=targets, current=current, scene=ctx.scene, weights=weights,
                         position_tol=section.position_tolerance, orientation_tol=section.orientation_tolerance,
                         selection=section.selection, min_clearance=section.min_clearance,
                         max_joint_step=section.max_joint_step, position_only=section.position_only,
                         nominal=nominal, name=ctx.name)
    except IKInputError as exc:
        raise ProblemValidationError(str(exc), field="ik", file=ctx.file) from None


register_kind("ik", IKSection, build, "inverse kinematics: all solutions, cost-weighted choice, paths of poses")
