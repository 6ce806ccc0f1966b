"""The ``cspace:`` section: which joints of the arm to map, and an optional start/goal for a grid path.

```yaml
kind: cspace
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene: {obstacles: [{name: disc, type: sphere, radius: 0.25, pose: {position: [1.4, 0.7, 0]}}]}
planners: [{id: cspace.grid, options: {resolution: 180}}]
cspace:
  joints: [0, 1]        # indices of the mapped joints (2 or 3; 1 is allowed)
  fixed: [0, 0, 1.0]    # values of all joints (dof); the mapped ones are ignored. Default: home
  start: [0.0, 0.0]     # values of the mapped joints only (rad)
  goal: [2.5, -1.0]
```
"""

from __future__ import annotations

from motionkit.planners.cspace import CSpaceProblem
from pydantic import Field

from ..errors import ProblemValidationError
from ..types import Integer, Vector
from . import BuildContext, Section, check_in_limits, check_vector, register_kind, require_robot


class CSpaceSection(Section):
    joints: list[Integer] = Field(default_factory=lambda: [0, 1], min_length=1, max_length=3)
    fixed: Vector | None = None
    start: Vector | None = None
    goal: Vector | None = None


def build(section: CSpaceSection, ctx: BuildContext) -> CSpaceProblem:
    robot = require_robot(ctx)
    joints = tuple(section.joints)
    for i, j in enumerate(joints):
        if not 0 <= j < robot.dof:
            raise ProblemValidationError("joint index out of range", field=f"cspace.joints[{i}]",
                                         expected=f"an index in [0, {robot.dof})", got=j, file=ctx.file)
    if len(set(joints)) != len(joints):
        raise ProblemValidationError("repeated joint index", field="cspace.joints",
                                     expected="distinct joint indices", got=list(joints), file=ctx.file)
    fixed = None if section.fixed is None else check_in_limits(robot, section.fixed, "cspace.fixed")
    ends = {}
    for key in ("start", "goal"):
        value = getattr(section, key)
        if value is not None:
            arr = check_vector(value, len(joints), f"cspace.{key}")
            for k, j in enumerate(joints):
                lo, hi = robot.limits.lower[j], robot.limits.upper[j]
                if not lo - 1e-9 <= arr[k] <= hi + 1e-9:
                    raise ProblemValidationError("joint value outside its limits", field=f"cspace.{key}[{k}]",
                                                 expected=f"a value in [{lo:.6g}, {hi:.6g}]", got=float(arr[k]),
                                                 file=ctx.file)
            ends[key] = arr
    if len(ends) == 1:
        missing = "goal" if "start" in ends else "start"
        raise ProblemValidationError("a grid path needs both start and goal", field=f"cspace.{missing}",
                                     expected=f"{len(joints)} numbers", file=ctx.file)
    return CSpaceProblem(robot=robot, obstacles=list(ctx.scene.obstacles) if ctx.scene is not None else [],
                         joints=joints, fixed=fixed, start=ends.get("start"), goal=ends.get("goal"),
                         scene=ctx.scene, name=ctx.name)


register_kind("cspace", CSpaceSection, build, "C-space map of an arm over 1-3 joints, with an optional grid path")
