"""The ``arm_plan:`` section: a joint-space motion from a start to a goal among obstacles.

Schema (all angles in rad, poses in the robot's base frame)::

    arm_plan:
      start: [q1, ..., qn]                 # required unless moveit_request gives it
      # exactly one goal source:
      goal: [q1, ..., qn]                  # one goal configuration
      goals: [[...], [...]]                # a goal set: reaching any one solves the problem
      goal_pose: {position: [x, y, z], rpy: [r, p, y]   # or quaternion: [x, y, z, w]
                  position_tolerance: 0.001, orientation_tolerance: 0.01, max_solutions: 8}
      moveit_request: request0001.yaml     # a MoveIt MotionPlanRequest, relative to this file:
                                           # its start state (unless start is given) and its
                                           # joint goal constraints (each one a goal; a value
                                           # beyond a joint bound is read as the bound, as
                                           # MoveIt does, noted in the problem's metadata)

A start (given or from the request) whose planned joints lie outside their position limits is
refused (``JointLimitError`` naming the joint). Joints of the request outside the planning group
(the Panda's fingers) keep the request's values, as MoveIt does, even beyond the URDF's bounds;
``metadata["start_state_notes"]`` says so, and every run's Result repeats it in its stats.

The scene comes from the file's shared ``scene:`` part (``moveit: scene0001.yaml`` included).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field, model_validator
from pydantic_core import PydanticCustomError

from ..errors import JointLimitError, ProblemFileNotFoundError, ProblemValidationError
from ..types import Number, PoseSpec, PositiveNumber, StrictModel, Vector
from . import BuildContext, Section, check_in_limits, register_kind


class GoalPoseSpec(StrictModel):
    """An end-effector pose goal with the accepted IK residual (m, rad)."""

    position: list[Number]
    quaternion: list[Number] | None = None
    rpy: list[Number] | None = None
    position_tolerance: PositiveNumber = 1e-3
    orientation_tolerance: PositiveNumber = 1e-2
    max_solutions: int = Field(default=8, ge=1, le=64, strict=True)

    def pose(self) -> PoseSpec:
        return PoseSpec(position=self.position, quaternion=self.quaternion, rpy=self.rpy)


class ArmPlanSection(Section):
    start: Vector | None = None
    goal: Vector | None = None
    goals: list[Vector] | None = None
    goal_pose: GoalPoseSpec | None = None
    moveit_request: str | None = None

    @model_validator(mode="after")
    def _one_goal_source(self) -> ArmPlanSection:
        given = [k for k in ("goal", "goals", "goal_pose", "moveit_request") if getattr(self, k) is not None]
        if len(given) != 1:
            raise PydanticCustomError(
                "arm_plan_goal",
                "give exactly one of 'goal', 'goals', 'goal_pose' or 'moveit_request' (got {given})",
                {"given": ", ".join(given) or "none"},
            )
        if self.start is None and self.moveit_request is None:
            raise PydanticCustomError("missing", "'start' is required unless 'moveit_request' gives it")
        if self.goals is not None and len(self.goals) == 0:
            raise PydanticCustomError("arm_plan_goals", "'goals' must list at least one configuration")
        return self


def _joint_vector(values, dof: int, field: str, file: str | None) -> np.ndarray:
    if len(values) != dof:
        raise ProblemValidationError(f"expected {dof} joint values", field=field, expected=f"{dof} numbers",
                                     got=len(values), file=file)
    return np.asarray(values, dtype=float)


def _require_joints(values: dict[str, float], robot, field: str, file: str | None) -> None:
    missing = [n for n in robot.joint_names if n not in values]
    if missing:
        raise ProblemValidationError("the MoveIt request does not set every arm joint", field=field,
                                     expected=", ".join(robot.joint_names), got=sorted(values), file=file)


def _from_names(values: dict[str, float], robot, field: str, file: str | None) -> np.ndarray:
    """A (dof,) vector from a name -> value map (extra names, e.g. finger joints, are ignored),
    each planned joint inside its position limits (``JointLimitError`` naming it otherwise)."""
    _require_joints(values, robot, field, file)
    q = np.array([float(values[n]) for n in robot.joint_names])
    bad = robot.limits.violations(q)
    if bad:
        i, value, lo, hi = bad[0]
        raise JointLimitError(f"start joint {robot.joint_names[i]} outside its position limits", file=file,
                              field=f"{field}.{robot.joint_names[i]}", expected=f"a value in [{lo:.6g}, {hi:.6g}]",
                              got=value)
    return q


def _outside_group_notes(values: dict[str, float], robot) -> list[str]:
    """One note per start joint of the request that the planning group does not contain."""
    return [f"start joint {n} = {v:.6g} is outside the planning group: kept as the request gives it, as "
            f"MoveIt does" for n, v in values.items() if n not in robot.joint_names]


def robot_hints(raw_section, base_dir: Path):
    """The MoveIt request's planning group and start state, for loading the robot as MoveIt does
    (joints outside the group held at their start values); None without a readable request (its
    errors are raised, naming the field, when the section is built)."""
    from ..errors import ProblemError
    from ..moveit import load_moveit_request
    from ..robot_spec import RobotHints

    request = raw_section.get("moveit_request") if isinstance(raw_section, dict) else None
    if not isinstance(request, str) or not (Path(base_dir) / request).is_file():
        return None
    try:
        req = load_moveit_request(Path(base_dir) / request)
    except ProblemError:
        return None
    return RobotHints(group=req.group or None, joint_values=dict(req.start), source=str(request),
                      ee_frame=req.pose_goals[0].link if req.pose_goals else None)


def _held_joints(robot, start_state: dict[str, float]) -> dict[str, float]:
    """Joints of the start state outside the planned ones that the robot holds (locked URDF joints)."""
    locked = getattr(robot, "locked_joints", {})
    return {n: float(v) for n, v in locked.items() if n in start_state}


def _request_goal(req, robot, ctx: BuildContext):
    """The request's goal: joint goals as MoveIt reads them (a value beyond a bound is the bound), or
    its one pose goal (a position + an orientation constraint on the robot's end-effector link)."""
    from motionkit.planners.arm.problem import JointGoal, PoseGoal

    if req.pose_goals:
        if req.goals or len(req.pose_goals) > 1:
            raise ProblemValidationError("a request with a pose goal must have exactly one goal constraint",
                                         field="goal_constraints", file=req.file,
                                         expected="one pose goal, or joint goals only")
        pg = req.pose_goals[0]
        if pg.link != robot.ee_frame:
            raise ProblemValidationError(
                f"the pose goal constrains link {pg.link!r}, not the robot's end-effector frame",
                field="goal_constraints[0].position_constraints[0].link_name", file=req.file,
                expected=f"{robot.ee_frame!r} (set robot.ee_frame for a URDF robot)", got=pg.link)
        return PoseGoal(pg.pose, position_tolerance_m=pg.position_tolerance_m,
                        orientation_tolerance_rad=pg.orientation_tolerance_rad), []
    if not req.goals:
        raise ProblemValidationError("the MoveIt request has no goal constraints",
                                     field="arm_plan.moveit_request", file=ctx.file)
    # Errors name the request file and its field (goal_constraints[i].joint_constraints).
    goals, notes = req.joint_goals(robot.joint_names, robot.limits.lower, robot.limits.upper,
                                   robot.continuous_joints)
    return JointGoal(goals), notes


def build(section: ArmPlanSection, ctx: BuildContext):
    """The ``ArmPlanProblem`` for this section (robot and scene from the shared part)."""
    from motionkit.planners.arm.problem import ArmPlanProblem, ArmProblemError, JointGoal, PoseGoal

    robot = ctx.robot
    if robot is None or not hasattr(robot, "joint_names"):
        raise ProblemValidationError("arm_plan needs an arm robot", field="robot", file=ctx.file)
    dof = robot.dof
    start = None
    if section.start is not None:
        start = check_in_limits(robot, _joint_vector(section.start, dof, "arm_plan.start", ctx.file),
                                "arm_plan.start")
    metadata: dict = {}
    if section.moveit_request is not None:
        from ..moveit import load_moveit_request

        path = Path(ctx.base_dir) / section.moveit_request
        if not path.is_file():
            raise ProblemFileNotFoundError(f"MoveIt request file not found: {path}", field="arm_plan.moveit_request",
                                           file=ctx.file)
        req = load_moveit_request(path)
        if start is None:
            where = "arm_plan.moveit_request.start_state"
            _require_joints(req.start, robot, where, ctx.file)
            # As MoveIt's FixStartStateBounds: a joint within 0.05 of its bound is moved onto it; then
            # every planned joint must lie within its limits.
            q, start_notes = req.start_within_bounds(robot.joint_names, robot.limits.lower, robot.limits.upper,
                                                     robot.continuous_joints)
            start = _from_names({**req.start, **dict(zip(robot.joint_names, q, strict=True))}, robot, where,
                                ctx.file)
            if start_notes:
                metadata["moveit_start_adjustments"] = start_notes
            if outside := _outside_group_notes(req.start, robot):
                metadata["start_state_notes"] = outside
        goal, notes = _request_goal(req, robot, ctx)
        metadata["moveit_request"] = str(path)
        held = _held_joints(robot, req.start)
        if held:
            metadata["held_joints"] = held
        if notes:
            metadata["moveit_goal_adjustments"] = notes
        metadata["allowed_planning_time"] = req.planning_time
    elif section.goal is not None:
        goal = JointGoal(_joint_vector(section.goal, dof, "arm_plan.goal", ctx.file)[None])
    elif section.goals is not None:
        goal = JointGoal(np.array([_joint_vector(g, dof, f"arm_plan.goals[{i}]", ctx.file)
                                   for i, g in enumerate(section.goals)]))
    else:
        gp = section.goal_pose
        try:
            pose = gp.pose().to_matrix()
        except ValueError as exc:
            raise ProblemValidationError(str(exc), field="arm_plan.goal_pose", file=ctx.file) from None
        goal = PoseGoal(pose, position_tolerance_m=gp.position_tolerance,
                        orientation_tolerance_rad=gp.orientation_tolerance, max_solutions=gp.max_solutions)
    try:
        return ArmPlanProblem(robot=robot, scene=ctx.scene, start=start, goal=goal, name=ctx.name,
                              metadata=metadata)
    except ArmProblemError as exc:
        raise ProblemValidationError(str(exc), field="arm_plan", file=ctx.file) from None


def moveit_problem_yaml(name: str, scene_file: str | Path, request_file: str | Path, *, robot: str | dict = "panda",
                        planners: tuple[str, ...] = ("arm.rrt_connect",), time_limit: float = 5.0,
                        seed: int = 0) -> str:
    """The text of an ``arm_plan`` problem file for one MoveIt (scene, request) pair, e.g. an MBM problem.

    Paths are written as given (absolute paths work from anywhere; relative ones are relative
    to wherever the text is saved or loaded with ``load_problem_text(base_dir=...)``). ``robot``:
    a catalog name or a ``robot:`` mapping (``{urdf: ..., srdf: ...}``). The loader reads the
    request as MoveIt does: its group is planned, its start state holds the other joints (the
    catalog Panda's ``finger_opening`` from ``panda_finger_joint1``, 0.065 m in MBM).
    """
    import yaml

    from ..moveit import arm_plan_mapping

    data = arm_plan_mapping(name, scene_file, request_file, robot=robot, planners=planners,
                            time_limit=time_limit, seed=seed)
    return yaml.safe_dump(data, sort_keys=False)


register_kind("arm_plan", ArmPlanSection, build, "joint-space motion planning for an arm among obstacles",
              robot_hints=robot_hints)
