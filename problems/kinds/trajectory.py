"""The ``trajectory:`` and ``time_parameterization:`` sections: timing motion through waypoints.

Schema (one section, named after the kind)::

    trajectory:                          # or time_parameterization:
      waypoints: [[q1, ..., qn], ...]    # >= 2 rows, n = robot dof (any n without a robot)
      # or, instead of waypoints, a Cartesian path turned into joint waypoints by IK tracking:
      cartesian:
        start: [q1, ..., qn]             # joint start; the path starts at its end-effector pose
        line_to: {position: [x, y, z], rpy: [r, p, y]}     # or quaternion: [x, y, z, w]
        # arc: {center: [x, y, z], axis: [x, y, z], angle: 1.0}   (instead of line_to)
        poses: 40                        # samples along the path (SLERP orientation)
        max_joint_step: 0.25             # rad between consecutive poses (branch-flip check)
        # closed-form arms: the least-motion consistent branch over every IK solution;
        # others (Panda): damped-least-squares tracking from start
      units: rad                         # or deg (waypoints and position limits converted to rad)
      times: [0.0, 1.0, ...]             # optional: when each waypoint is passed (s)
      velocities: [[...], ...]           # optional: velocity at each waypoint (traj.cubic, given)
      limits:                            # optional; each entry a number (all joints) or a list,
        lower: ..., upper: ...           #   omitted = from the robot (position, velocity,
        velocity: 1.0                    #   acceleration) or unbounded without a robot
        acceleration: 2.0
        jerk: 10.0                       # jerk is never taken from the robot unless robot_jerk
      robot_jerk: false                  # use the robot's jerk limits
      torque_limits: false               # true: the URDF arm's effort limits (N·m); or a list;
                                         #   checked by inverse dynamics, and a TOPP-RA constraint
      via_tolerance: 1.0e-6              # rad, allowed joint-space distance from each waypoint
      check_collisions: true             # sampled positions through the scene/robot validator

Velocity, acceleration and jerk in rad/s, rad/s², rad/s³ (deg/… when ``units: deg``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator
from pydantic_core import PydanticCustomError

from ..errors import ProblemValidationError
from ..types import NonNegativeNumber, Number, PoseSpec, StrictModel, Vector
from . import BuildContext, Section, register_kind


class LimitsSpec(StrictModel):
    """Per-joint bounds: a single number for every joint or a list of dof numbers."""

    lower: Number | Vector | None = None
    upper: Number | Vector | None = None
    velocity: Number | Vector | None = None
    acceleration: Number | Vector | None = None
    jerk: Number | Vector | None = None


class ArcSpec(StrictModel):
    """A circular arc of the end effector: ``center`` [x, y, z] m, ``axis`` [x, y, z], ``angle`` rad."""

    center: Vector
    axis: Vector
    angle: Number


class CartesianSpec(StrictModel):
    """A Cartesian path from the end-effector pose at ``start`` (joint values): a straight
    line to ``line_to`` or an ``arc``, orientation by SLERP, ``poses`` samples, turned into
    joints with at most ``max_joint_step`` rad between consecutive poses."""

    start: Vector
    line_to: PoseSpec | None = None
    arc: ArcSpec | None = None
    poses: int = Field(40, ge=2, le=2000, strict=True)
    max_joint_step: NonNegativeNumber = 0.25

    @model_validator(mode="after")
    def _one_shape(self) -> CartesianSpec:
        if (self.line_to is None) == (self.arc is None):
            raise PydanticCustomError("cartesian", "give exactly one of 'line_to' and 'arc'")
        return self


class TrajectorySection(Section):
    waypoints: list[Vector] | None = Field(None, max_length=10000)
    cartesian: CartesianSpec | None = None
    units: Literal["rad", "deg"] = "rad"
    times: Vector | None = None
    velocities: list[Vector] | None = None
    limits: LimitsSpec = Field(default_factory=LimitsSpec)
    robot_jerk: bool = False
    torque_limits: bool | Vector = False
    via_tolerance: NonNegativeNumber = 1e-6
    check_collisions: bool = True

    @model_validator(mode="after")
    def _shape(self) -> TrajectorySection:
        if (self.waypoints is None) == (self.cartesian is None):
            raise PydanticCustomError("waypoints", "give exactly one of 'waypoints' and 'cartesian'")
        if self.cartesian is not None:
            if self.times is not None:
                raise PydanticCustomError("times", "'times' cannot be given with 'cartesian'")
            return self
        if len(self.waypoints) < 2:
            raise PydanticCustomError(
                "waypoints", "give at least 2 waypoints (got {n})", {"n": len(self.waypoints)}
            )
        n = {len(w) for w in self.waypoints}
        if len(n) != 1 or 0 in n:
            raise PydanticCustomError("waypoints", "every waypoint must have the same, non-zero length")
        if self.times is not None and len(self.times) != len(self.waypoints):
            raise PydanticCustomError(
                "times",
                "give one time per waypoint ({t} times, {w} waypoints)",
                {"t": len(self.times), "w": len(self.waypoints)},
            )
        return self


def _vector(
    value, dof: int, field: str, file: str | None, default: np.ndarray, scale: float = 1.0
) -> np.ndarray:
    if value is None:
        return default
    arr = np.full(dof, float(value)) if isinstance(value, float | int) else np.asarray(value, dtype=float)
    if arr.shape != (dof,):
        raise ProblemValidationError(
            "wrong number of joint values",
            field=field,
            expected=f"1 or {dof} numbers",
            got=len(value),
            file=file,
        )
    return arr * scale


def _cartesian_waypoints(section: TrajectorySection, robot, ctx: BuildContext) -> np.ndarray:
    """The joint path of the section's Cartesian line or arc from ``start`` (consistent IK or DLS)."""
    from motionkit.planners.trajectory.cartesian import CartesianPathError, arc_poses, joint_path, line_poses

    kind = ctx.kind
    spec = section.cartesian
    if robot is None:
        raise ProblemValidationError("a Cartesian path needs an arm robot", field="robot", file=ctx.file)
    scale = np.pi / 180.0 if section.units == "deg" else 1.0
    q0 = _vector(spec.start, robot.dof, f"{kind}.cartesian.start", ctx.file, np.zeros(robot.dof), scale)
    T0 = robot.fk(q0)
    if spec.line_to is not None:
        poses = line_poses(T0, spec.line_to.to_matrix(), spec.poses)
    else:
        for name, v in (("center", spec.arc.center), ("axis", spec.arc.axis)):
            if len(v) != 3:
                raise ProblemValidationError(
                    "expected 3 numbers",
                    field=f"{kind}.cartesian.arc.{name}",
                    expected="3 numbers",
                    got=len(v),
                    file=ctx.file,
                )
        try:
            poses = arc_poses(T0, spec.arc.center, spec.arc.axis, spec.arc.angle, spec.poses)
        except ValueError as err:
            raise ProblemValidationError(str(err), field=f"{kind}.cartesian.arc", file=ctx.file) from None
    try:
        return joint_path(robot, poses, q0, max_joint_step=spec.max_joint_step)[0]
    except CartesianPathError as err:
        raise ProblemValidationError(
            f"the Cartesian path cannot be followed: {err}", field=f"{kind}.cartesian", file=ctx.file
        ) from None


def _build(section: TrajectorySection, ctx: BuildContext):
    from motionkit.planners.trajectory.problem import TrajectoryProblem
    from motionkit.robots.limits import JointLimits

    kind = ctx.kind
    robot = ctx.robot if hasattr(ctx.robot, "joint_names") else None
    if section.cartesian is not None:
        W = _cartesian_waypoints(section, robot, ctx)
    else:
        W = np.asarray(section.waypoints, dtype=float)
    dof = W.shape[1]
    if robot is not None and dof != robot.dof:
        raise ProblemValidationError(
            f"waypoints have {dof} joints, robot {robot.name} has {robot.dof}",
            field=f"{kind}.waypoints",
            expected=f"{robot.dof} numbers per waypoint",
            got=dof,
            file=ctx.file,
        )
    scale = np.pi / 180.0 if section.units == "deg" else 1.0
    if section.cartesian is None:
        W = W * scale
    inf = np.full(dof, np.inf)
    base = robot.limits if robot is not None else None
    lim = section.limits
    f = f"{kind}.limits"
    lower = _vector(lim.lower, dof, f + ".lower", ctx.file, base.lower if base is not None else -inf, scale)
    upper = _vector(lim.upper, dof, f + ".upper", ctx.file, base.upper if base is not None else inf, scale)
    vel = _vector(
        lim.velocity, dof, f + ".velocity", ctx.file, base.velocity if base is not None else inf, scale
    )
    acc = _vector(
        lim.acceleration,
        dof,
        f + ".acceleration",
        ctx.file,
        base.acceleration if base is not None else inf,
        scale,
    )
    jerk_default = base.jerk if (base is not None and section.robot_jerk) else inf
    jerk = _vector(lim.jerk, dof, f + ".jerk", ctx.file, jerk_default, scale)
    for name, arr in (("velocity", vel), ("acceleration", acc), ("jerk", jerk)):
        if np.any(~(arr > 0)):
            raise ProblemValidationError(
                f"{name} limits must be > 0",
                field=f"{f}.{name}",
                expected="positive numbers",
                got=arr.tolist(),
                file=ctx.file,
            )
    if np.any(lower > upper):
        raise ProblemValidationError("lower position limit above upper", field=f + ".lower", file=ctx.file)
    limits = JointLimits.make(lower, upper, vel, acc, jerk, source=f"problem {ctx.name}")
    outside = ~((W >= lower - 1e-9) & (W <= upper + 1e-9))
    if outside.any():
        i, j = map(int, np.argwhere(outside)[0])
        raise ProblemValidationError(
            f"waypoint {i}, joint {j} is outside the position limits",
            field=f"{kind}.waypoints[{i}]",
            expected=f"[{lower[j]:.4g}, {upper[j]:.4g}]",
            got=float(W[i, j]),
            file=ctx.file,
        )
    times = None
    if section.times is not None:
        times = np.asarray(section.times, dtype=float)
        if not np.all(np.diff(times) > 0):
            raise ProblemValidationError(
                "times must increase strictly", field=f"{kind}.times", got=section.times, file=ctx.file
            )
    torque = None
    if section.torque_limits is not False:
        from motionkit.planners.trajectory.piecewise import TrajectoryError
        from motionkit.planners.trajectory.torque import TorqueModel

        given = None if section.torque_limits is True else section.torque_limits
        try:
            torque = TorqueModel.for_robot(robot, given)
        except TrajectoryError as err:
            raise ProblemValidationError(str(err), field=f"{kind}.torque_limits", file=ctx.file) from None
    velocities = None
    if section.velocities is not None:
        V = np.asarray(section.velocities, dtype=float) if section.velocities else np.zeros((0, dof))
        if V.ndim != 2 or V.shape != W.shape:
            raise ProblemValidationError(
                "one velocity vector per waypoint",
                field=f"{kind}.velocities",
                expected=f"{W.shape[0]} x {dof} numbers",
                got=list(V.shape),
                file=ctx.file,
            )
        velocities = V * scale
    use_checks = section.check_collisions
    scene = (
        ctx.scene if (use_checks and ctx.scene is not None and getattr(ctx.scene, "obstacles", ())) else None
    )
    return TrajectoryProblem(
        waypoints=W,
        limits=limits,
        times=times,
        via_tolerance=float(section.via_tolerance),
        kind=kind,
        name=ctx.name,
        scene=scene,
        robot=robot if (use_checks and robot is not None) else None,
        velocities=velocities,
        torque=torque,
    )


register_kind(
    "trajectory",
    TrajectorySection,
    _build,
    "timed joint motion through waypoints (polynomials, LSPB, Ruckig chains, TOPP-RA)",
)
register_kind(
    "time_parameterization", TrajectorySection, _build, "time-optimal timing of a geometric joint path"
)
