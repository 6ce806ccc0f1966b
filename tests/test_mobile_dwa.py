"""The Dynamic Window Approach planner (``mobile.dwa``) on the library's field of posts.

Truths: the FCL footprint validator re-run at a finer sampling; the base's own inverse kinematics for
the wheel speeds; the limits themselves, checked control period by control period; the exact arc
geometry (chord = v dt · sinc(ω dt / 2)) linking the states to the controls; a wall clock for the time
limit; the loader's typed errors for options out of bounds.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.mobile.dwa import DWAParams, plan_dwa
from motionkit.planners.mobile.paths import wrap_angle
from motionkit.planners.mobile.problem import MobilePlanProblem
from motionkit.planners.mobile.registered import DWAOptions, mobile_planner
from motionkit.planners.mobile.validate import validate_se2_path
from motionkit.planners.result import Status
from motionkit.problems import PlannerOptionsError
from motionkit.problems.loader import load_problem, load_problem_text
from motionkit.robots import mobile as M
from pydantic import ValidationError

LIB = Path(__file__).resolve().parents[1] / "problems" / "library" / "mobile"


@pytest.fixture(scope="module")
def dwa_run():
    loaded = load_problem(LIB / "dwa_sensor.yaml")
    pid, opts = loaded.planners[0]
    assert pid == "mobile.dwa"
    result = mobile_planner(pid).solve(loaded.problem, opts, 0, loaded.time_limit)
    return loaded.problem, DWAOptions(**opts), result


def test_dwa_reaches_the_goal_collision_free_by_fcl(dwa_run):
    problem, opts, res = dwa_run
    assert res.status == Status.SOLVED, res.message
    assert res.validation.valid and res.validation.collision_free
    states = res.solution["positions"]
    np.testing.assert_allclose(states[0], problem.start)
    assert np.hypot(*(states[-1, :2] - problem.goal[:2])) <= opts.goal_tolerance
    # An independent re-check: the exact footprint swept along the dense path at a finer sampling.
    fine = validate_se2_path(problem.world, problem.footprint, res.solution["path"], eps_m=0.004)
    assert fine.valid and fine.min_clearance_m > 0


def test_dwa_velocities_and_accelerations_within_limits_sample_by_sample(dwa_run):
    problem, opts, res = dwa_run
    U = res.solution["controls"]
    dt = opts.dt
    v, w = U[:, 0], U[:, 1]
    tol = 1e-9
    assert np.all(v <= opts.v_max + tol) and np.all(v >= opts.v_min - tol)
    assert np.all(np.abs(w) <= opts.w_max + tol)
    # From rest, to rest: the commands with a zero command before and after.
    full = np.vstack([[0.0, 0.0], U, [0.0, 0.0]])
    dv, dw = np.diff(full[:, 0]) / dt, np.diff(full[:, 1]) / dt
    assert np.all(np.abs(dv) <= opts.acc_v + tol), np.abs(dv).max()
    assert np.all(np.abs(dw) <= opts.acc_w + tol), np.abs(dw).max()
    # Wheel speeds by the base's inverse kinematics, one twist at a time.
    for vk, wk, s in zip(v, w, res.solution["positions"][:-1], strict=True):
        th = float(s[2])
        phi = problem.base.inverse_kinematics([vk * math.cos(th), vk * math.sin(th), wk], theta=th)
        assert np.all(np.abs(phi) <= opts.wheel_speed_max + 1e-9)


def test_dwa_states_follow_the_commanded_arcs(dwa_run):
    _, opts, res = dwa_run
    S, U, dt = res.solution["positions"], res.solution["controls"], opts.dt
    np.testing.assert_allclose(np.diff(res.solution["times"]), dt)
    dth = wrap_angle(np.diff(S[:, 2]))
    np.testing.assert_allclose(dth, U[:, 1] * dt, atol=1e-9)
    chord = np.hypot(*np.diff(S[:, :2], axis=0).T)
    half = U[:, 1] * dt / 2
    sinc = np.where(np.abs(half) < 1e-12, 1.0, np.sin(half) / np.where(half == 0, 1.0, half))
    np.testing.assert_allclose(chord, np.abs(U[:, 0]) * dt * sinc, atol=1e-9)
    # The dense path starts and ends where the states do and passes through every state.
    P = res.solution["path"]
    np.testing.assert_allclose(P[::4], np.column_stack([S[:, :2], wrap_angle(S[:, 2])]), atol=1e-9)


def test_dwa_is_deterministic_and_honours_the_time_limit():
    loaded = load_problem(LIB / "dwa_sensor.yaml")
    prm = DWAParams(**loaded.planners[0][1]) if loaded.planners[0][1] else DWAParams()
    a = plan_dwa(loaded.problem.world, loaded.problem.inflation, loaded.problem.start, loaded.problem.goal, prm,
                 base=loaded.problem.base)
    b = plan_dwa(loaded.problem.world, loaded.problem.inflation, loaded.problem.start, loaded.problem.goal, prm,
                 base=loaded.problem.base)
    assert a.reached and np.array_equal(a.path, b.path)
    t0 = time.perf_counter()
    res = mobile_planner("mobile.dwa").solve(loaded.problem, loaded.planners[0][1], 0, 0.05)
    assert time.perf_counter() - t0 < 2.0
    assert res.status == Status.TIMEOUT and "time limit" in res.message


def test_dwa_unicycle_without_wheels_and_refuses_a_car():
    world_problem = load_problem(LIB / "dwa_sensor.yaml").problem
    uni = MobilePlanProblem(world=world_problem.world, start=[1, 1, 0], goal=[4, 1.5, 0],
                            footprint=world_problem.footprint, base=None)
    res = mobile_planner("mobile.dwa").solve(uni, {"v_min": -0.2}, 0, 10.0)
    assert res.status == Status.SOLVED and res.validation.valid
    car = MobilePlanProblem(world=world_problem.world, start=[1, 1, 0], goal=[4, 1.5, 0],
                            footprint=M.car().footprint, base=M.car())
    res = mobile_planner("mobile.dwa").solve(car, None, 0, 10.0)
    assert res.status == Status.INFEASIBLE and "differential-drive or unicycle" in res.message


def test_dwa_options_are_bounded_at_load():
    with pytest.raises(ValidationError, match="braking time"):
        DWAOptions(v_max=1.0, acc_v=0.2, horizon=2.0)
    with pytest.raises(ValidationError):
        DWAOptions(v_max=-1.0)
    with pytest.raises(ValidationError):
        DWAOptions(n_w=1)
    text = (LIB / "dwa_sensor.yaml").read_text().replace("acc_v: 0.5,", "acc_v: -0.5,")
    with pytest.raises(PlannerOptionsError) as e:
        load_problem_text(text, file="dwa_bad.yaml")
    assert "planners[0].options.acc_v" in str(e.value) and "dwa_bad.yaml" in str(e.value)


def test_dwa_reports_a_local_minimum_and_a_start_too_close():
    trap = load_problem(LIB / "potential_u_trap.yaml").problem  # a U facing the start, goal behind it
    res = mobile_planner("mobile.dwa").solve(trap, None, 0, 60.0)
    assert res.status == Status.FAILED and "local minimum" in res.message
    assert res.stats["goal_error_m"] > 3.0  # it is still in front of the U (the goal is 4 m away)
    world = load_problem(LIB / "dwa_sensor.yaml").problem
    # 0.36 m + 1 cm from the map edge: inside the problem's free region, not inside DWA's padded one
    close = MobilePlanProblem(world=world.world, start=[world.inflation + 0.01, 5, 0], goal=[4, 5, 0],
                              footprint=world.footprint, base=world.base)
    res = mobile_planner("mobile.dwa").solve(close, None, 0, 10.0)
    assert res.status == Status.FAILED and "start is within" in res.message
