"""The time limit holds for the whole arm pipeline (search, shortcutting, validation, timing).

Truths: a real clock (``time.perf_counter`` around the call) against the limit plus the stated
margin; the validator's verdict without a deadline (a deadline far away must not change it); an
already-past deadline must raise ``ValidationTimeout`` from each stage of the validator, never
return a verdict.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.arm import ArmPlanProblem, JointGoal, pipeline
from motionkit.planners.budget import (
    POST_SEARCH_MAX_S,
    POST_SEARCH_MIN_S,
    TIME_LIMIT_MARGIN_S,
    RunClock,
    ValidationTimeout,
)
from motionkit.planners.registry import get_planner
from motionkit.planners.result import Status
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import validate_path, validation_deadline
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box
from motionkit.robots.spatial import transform

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.mark.parametrize("limit", [1e-9, 0.0, 0.3, 5.0, 120.0, 1e9, math.inf])
def test_the_clock_reserves_a_bounded_share_for_what_follows_the_search(limit):
    clock = RunClock(limit, start=100.0)
    assert clock.end == 100.0 + limit
    r = clock.reserve_s()
    assert 0.0 <= r <= 0.5 * limit and r <= POST_SEARCH_MAX_S
    if limit >= 2 * POST_SEARCH_MIN_S:
        assert r >= POST_SEARCH_MIN_S
    assert clock.search_end() <= clock.simplify_end() <= clock.end
    if math.isfinite(limit):
        assert clock.search_end() >= 100.0
    clock.observe_validation(0.4)  # a slow validation widens the reserve, within half the limit
    assert clock.reserve_s() == max(r, min(0.8, 0.5 * limit))


def test_a_negative_limit_is_an_expired_clock_and_nan_is_refused():
    assert RunClock(-3.0, start=7.0).end == 7.0
    with pytest.raises(ValueError, match="NaN"):
        RunClock(float("nan"))


def _panda_past_a_plate():
    panda = load_robot("panda")
    plate = Obstacle("plate", Box((0.6, 0.6, 0.02)), transform(p=[0.45, 0.0, 0.35]))
    scene = Scene([plate], panda)
    q0 = panda.home.copy()
    q1 = q0.copy()
    q1[0] += 1.2
    q1[1] -= 0.3
    return scene, np.array([q0, 0.5 * (q0 + q1), q1])


def test_a_far_deadline_changes_no_verdict_and_a_past_one_gives_none():
    scene, path = _panda_past_a_plate()
    free = validate_path(scene, path)
    later = validate_path(scene, path, deadline=time.perf_counter() + 3600.0)
    assert later.valid == free.valid and later.min_clearance_m == free.min_clearance_m
    past = time.perf_counter() - 1.0
    with pytest.raises(ValidationTimeout, match="discrete: 0 of"):
        validate_path(scene, path, deadline=past)
    with pytest.raises(ValidationTimeout, match="continuous"):
        validate_path(scene, path, deadline=past, discrete=False)
    with validation_deadline(past), pytest.raises(ValidationTimeout):
        validate_path(scene, path)  # the enclosing block's deadline
    assert validate_path(scene, path).valid == free.valid  # and none outside it


def _wall_problem():
    robot = load_robot("panda")
    wall = Obstacle("wall", Box((0.05, 1.2, 1.2)), transform(p=[0.55, 0.0, 0.5]))
    start = robot.home.copy()
    goal = start.copy()
    goal[0] += 2.0
    return ArmPlanProblem(robot, Scene([wall], robot), start, JointGoal(goal[None]), name="wall")


def test_a_validation_the_deadline_interrupts_is_a_timeout_never_solved(monkeypatch):
    real = pipeline.validate

    def late(problem, path, eps_m, deadline=None):  # as if the search had used the whole clock
        return real(problem, path, eps_m, time.perf_counter() - 1.0)

    monkeypatch.setattr(pipeline, "validate", late)
    r = get_planner("arm.rrt_connect").solve(_wall_problem(), seed=0, time_limit=5.0)
    assert r.status == Status.TIMEOUT and r.validation is None and not r.solution
    assert "not validated within the time limit" in r.message and "discrete: 0 of" in r.message


def _ur5_cage():
    archive = SHARED / "mbm" / "mbm_ur5_dev.tar.bz2"
    if not archive.is_file():
        pytest.skip(f"MBM archive not found at {archive}")
    import tempfile

    import yaml
    from motionkit.problems.loader import load_problem_text
    from motionkit.problems.moveit import mbm_problems, moveit_problem_data

    spec = {"urdf": str(SHARED / "robots/ur5/ur5.urdf"), "srdf": str(SHARED / "robots/ur5/ur5.srdf")}
    root = Path(tempfile.mkdtemp())
    for family, i, scene_file, request_file in mbm_problems(archive, extract_to=root, robot="ur5"):
        if family == "cage" and i == 1:
            data = moveit_problem_data(scene_file, request_file, robot=spec, time_limit=5.0, name="cage0001")
            return load_problem_text(yaml.safe_dump(data, sort_keys=False), base_dir=scene_file.parent,
                                     file=str(request_file)).problem
    pytest.skip("no cage problem in the UR5 archive")


@pytest.mark.parametrize("limit", [0.05, 0.4, 1.5])
def test_small_limits_on_the_ur5_with_its_gripper_meshes_hold_end_to_end(limit):
    # The UR5 + Robotiq (~100k mesh triangles): the run after set-up ends within limit + margin.
    problem = _ur5_cage()
    spec = get_planner("arm.rrt_connect")
    spec.solve(problem, seed=0, time_limit=0.05)  # set-up of this process (kernels, covers, hulls)
    for seed in range(3):
        t = time.perf_counter()
        r = spec.solve(problem, seed=seed, time_limit=limit)
        wall = time.perf_counter() - t
        after_setup = wall - r.stats.get("setup_time_s", 0.0)
        assert after_setup <= limit + TIME_LIMIT_MARGIN_S, (r.status, r.message, r.stats)
        assert r.status in (Status.SOLVED, Status.FAILED, Status.TIMEOUT)
        if r.status == Status.SOLVED:
            assert r.validation.valid and validate_path(problem.scene, r.solution["path"]).valid


def test_a_long_trajectory_validation_stops_at_its_deadline():
    # 60 000 waypoints (a timed trajectory TOPP-RA stretched to minutes, sampled every 10 ms):
    # set-up and search of the continuous check both read the deadline.
    scene, path = _panda_past_a_plate()
    s = np.linspace(0.0, 1.0, 60_000)[:, None]
    long = path[0] + s * (path[-1] - path[0])
    for kw in ({"clearance": False}, {"discrete": False}, {}):
        t = time.perf_counter()
        with pytest.raises(ValidationTimeout):
            validate_path(scene, long, deadline=t + 0.1, **kw)
        assert time.perf_counter() - t <= 0.1 + TIME_LIMIT_MARGIN_S
