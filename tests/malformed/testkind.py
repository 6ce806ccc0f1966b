"""A test-only problem kind and planners, registered by the problem-file and CLI tests.

Kind ``mk_test_reach``: a section ``{start: [joint values], target: PoseSpec (optional)}``
built into ``ReachProblem`` (start checked against the robot's length and limits).
Planner ``mk_test.check_start``: solved when the start is within limits and collision-free in
the scene (a real check through ``Scene``), failed otherwise; ``mode: crash`` raises, to test
that a crashing planner becomes an ``error`` Result. ``mk_test.other_kind_only`` accepts only
problems of a kind no file uses (for the "planner does not accept the kind" error), so it
never joins a run of real problems.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from motionkit.planners.registry import _REGISTRY, PlannerOptions, register_planner
from motionkit.planners.result import Result, Status, Validation
from motionkit.problems.kinds import _KINDS, Section, check_in_limits, register_kind, require_robot
from motionkit.problems.types import PoseSpec, PositiveNumber, Vector

KIND = "mk_test_reach"


class ReachSection(Section):
    start: Vector
    target: PoseSpec | None = None


@dataclass
class ReachProblem:
    robot: object
    scene: object
    start: np.ndarray
    target: np.ndarray | None


def build(section: ReachSection, ctx) -> ReachProblem:
    robot = require_robot(ctx)
    start = check_in_limits(robot, section.start, f"{KIND}.start")
    target = section.target.to_matrix() if section.target is not None else None
    return ReachProblem(robot=robot, scene=ctx.scene, start=start, target=target)


class CheckStartOptions(PlannerOptions):
    gain: PositiveNumber = 1.0
    mode: Literal["check", "crash"] = "check"


def check_start(problem: ReachProblem, options: CheckStartOptions, seed: int, time_limit: float) -> Result:
    if options.mode == "crash":
        raise RuntimeError("planner crashed on purpose\nsecond line of the message")
    within = bool(problem.robot.limits.within(problem.start))
    free = not problem.scene.in_collision(problem.start)
    ok = within and free
    return Result(
        status=Status.SOLVED if ok else Status.FAILED,
        planner="",
        message="" if ok else "start in collision" if not free else "start outside limits",
        solution={"q": problem.start},
        validation=Validation(valid=ok, collision_free=free, within_limits=within, checked_at="fcl:discrete"),
        stats={"seed_used": seed, "time_limit": time_limit},
    )


class NoOptions(PlannerOptions):
    pass


def other_kind_only(problem, options, seed, time_limit) -> Result:
    return Result(status=Status.FAILED, planner="", message="accepts only mk_test_other problems")


def register() -> None:
    """Register the kind and planners once per process."""
    if KIND not in _KINDS:
        register_kind(KIND, ReachSection, build, "test-only: check a start configuration")
    if "mk_test.check_start" not in _REGISTRY:
        register_planner("mk_test.check_start", kinds=(KIND,), options=CheckStartOptions)(check_start)
    if "mk_test.other_kind_only" not in _REGISTRY:
        register_planner("mk_test.other_kind_only", kinds=("mk_test_other",), options=NoOptions)(other_kind_only)
