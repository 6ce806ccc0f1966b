"""The arm pipeline's time parameterization stage (``planners.arm.timing``).

Truths: the closed-form rest-to-rest trapezoid per segment (``lspb_straight_line``, summed by
hand here); TOPP-RA's own answer on the same path; limits written into the test.
"""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.arm.problem import ArmPlanProblem, JointGoal
from motionkit.planners.arm.settings import TimingSettings
from motionkit.planners.arm.timing import time_parameterize
from motionkit.planners.scene import Scene
from motionkit.planners.trajectory.lspb import lspb_straight_line
from motionkit.planners.trajectory.toppra_param import toppra_parameterize
from motionkit.planners.validate import validate_trajectory
from motionkit.robots import load_robot

# A path the catalog Panda's RRT-Connect returned on MBM bookshelf_small 0001: TOPP-RA timed it
# in 554 s (a near-zero path speed 5 cm before the end), its trapezoids take 2.6 s.
SLOW_FOR_TOPPRA = np.array([
    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    [-0.11902562584629528, -0.5244983960516003, -1.2598550277441438, -2.1731310808887376, 0.5252553172950764,
     1.7572358146703817, 0.9830143257247268],
    [-0.07409023333035938, -0.4373510020345031, -1.667239900261123, -2.12458293428547, 0.7689913577572207,
     1.8341818574162752, 1.039408173562805],
    [0.82244608599109, -0.25009184252263345, -2.409685173629967, -2.139460883737673, 1.9347429356871537,
     2.137736902622995, 1.067619446719495],
    [1.3922299407845864, -0.15699026060439852, -2.7582027402085667, -2.1653402946234355, 2.6138822883367436,
     2.3100900700683034, 1.067230431881938],
    [1.4401554221271062, -0.15524728901864188, -2.8023106625880243, -2.1701241413796164, 2.6470192952440112,
     2.3222222196766267, 1.0576776030471706],
    [1.48904932702624, -0.1466710603206631, -2.884974659739898, -2.17455683759071, 2.709922823933047,
     2.353209641613885, 1.06196398075046],
])


@pytest.fixture(scope="module")
def panda_problem():
    robot = load_robot("panda")
    path = SLOW_FOR_TOPPRA
    return ArmPlanProblem(robot=robot, scene=Scene((), robot), start=path[0], goal=JointGoal(path[-1:])), robot


def _trapezoid_duration(path, lim) -> float:
    return sum(lspb_straight_line(a, b, lim.velocity, lim.acceleration).duration
               for a, b in zip(path[:-1], path[1:], strict=True))


def test_the_stage_never_returns_a_trajectory_slower_than_stopping_at_every_waypoint(panda_problem):
    problem, robot = panda_problem
    lim = robot.limits
    toppra = toppra_parameterize(SLOW_FOR_TOPPRA, lim.velocity, lim.acceleration)
    trapezoids = _trapezoid_duration(SLOW_FOR_TOPPRA, lim)
    assert toppra.trajectory.duration > 10 * trapezoids  # the TOPP-RA answer this guards against
    timed = time_parameterize(problem, SLOW_FOR_TOPPRA, TimingSettings(), eps_m=0.005)
    assert timed.method == "trapezoid per segment"
    assert timed.duration_s == pytest.approx(trapezoids, rel=1e-9)
    np.testing.assert_allclose(timed.positions[-1], SLOW_FOR_TOPPRA[-1], atol=1e-9)


def test_a_trajectory_on_a_validated_path_is_still_checked_against_its_limits(panda_problem):
    problem, robot = panda_problem
    timed = time_parameterize(problem, SLOW_FOR_TOPPRA, TimingSettings(), eps_m=0.005)
    args = (problem.scene, timed.times, timed.positions, timed.velocities, timed.accelerations)
    ok = validate_trajectory(*args, geometry=False)
    assert ok.valid and "geometry: the validated path" in ok.checked_at
    fast = validate_trajectory(problem.scene, timed.times, timed.positions, 1.5 * timed.velocities,
                               timed.accelerations, geometry=False)
    assert not fast.valid and fast.details["stage"] == "velocity"
    beyond = timed.positions.copy()
    beyond[3, 3] = robot.limits.upper[3] + 0.1
    out = validate_trajectory(problem.scene, timed.times, beyond, geometry=False)
    assert not out.valid and not out.within_limits


def test_the_closed_form_trapezoid_duration_equals_the_built_trajectorys(panda_problem):
    from motionkit.planners.arm.timing import _DURATION_MARGIN, _timed
    from motionkit.planners.arm.timing import _trapezoid_duration as closed_form

    _, robot = panda_problem
    lim = robot.limits
    rng = np.random.default_rng(3)
    for _ in range(30):
        path = lim.sample(rng, int(rng.integers(2, 12)))
        path[1:, rng.integers(0, robot.dof)] = path[0, 0]  # a joint that does not move on some segments
        built = _timed(path, lim, 1)[0].duration
        assert closed_form(path, lim) == pytest.approx(built, rel=1e-12)
        assert abs(closed_form(path, lim) - built) < 1e-3 * _DURATION_MARGIN * built
        assert closed_form(path, lim) == pytest.approx(_trapezoid_duration(path, lim), rel=1e-12)
    repeated = np.vstack([SLOW_FOR_TOPPRA[:2], SLOW_FOR_TOPPRA[1:2]])
    assert closed_form(repeated, lim) is None  # lspb_straight_line refuses a zero-length segment


def test_trapezoids_are_built_only_when_they_are_needed(panda_problem, monkeypatch):
    from motionkit.planners.arm import timing

    problem, robot = panda_problem
    built = []
    real = timing._timed
    monkeypatch.setattr(timing, "_timed", lambda path, lim, method: built.append(method) or real(path, lim, method))
    d = np.array([0.3, 0.2, 0.3, 0.25, 0.3, 0.2, 0.3])
    short = np.array([robot.home, robot.home + d, robot.home + 2 * d + 0.02, robot.home + 3 * d])
    toppra = toppra_parameterize(short, robot.limits.velocity, robot.limits.acceleration).trajectory.duration
    assert toppra < 0.8 * _trapezoid_duration(short, robot.limits)  # near-straight corners: no stops
    timed = time_parameterize(problem, short, TimingSettings(), eps_m=0.005)
    assert timed.method == "toppra spline" and built == [0]
    assert timed.duration_s == pytest.approx(toppra, rel=1e-12)
    built.clear()
    assert time_parameterize(problem, SLOW_FOR_TOPPRA, TimingSettings(), eps_m=0.005).method == "trapezoid per segment"
    assert built == [0, 1]
    built.clear()
    repeated = np.vstack([short[:2], short[1:]])
    assert "no rest-to-rest timing" in time_parameterize(problem, repeated, TimingSettings(), eps_m=0.005).reason
    assert built == [1]  # reported before TOPP-RA runs, as before


def test_a_path_with_a_tiny_segment_is_left_untimed_with_the_reason_not_an_exception():
    # 1e-13 rad apart: the trapezoids can time it, the spline cannot be built (zero-length chord).
    from motionkit.planners.arm import timing
    from motionkit.planners.arm.problem import ArmPlanProblem, JointGoal
    from motionkit.planners.arm.settings import TimingSettings
    from motionkit.planners.scene import Obstacle, Scene
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Box

    robot = load_robot("panda")
    q0 = np.array(robot.home, dtype=float)
    scene = Scene([Obstacle("b", Box((0.1, 0.1, 0.1)), np.eye(4))], robot)
    problem = ArmPlanProblem(robot, scene, q0, JointGoal((q0 + 0.1)[None]))
    out = timing.time_parameterize(problem, np.vstack([q0, q0 + 1e-13, q0 + 0.2, q0 + 0.3]), TimingSettings(), 0.005)
    assert isinstance(out, timing.Untimed) and "zero-length" in out.reason


def test_a_spline_fcl_cannot_decide_is_not_taken_and_the_trapezoids_are(monkeypatch):
    from motionkit.planners import validate as validate_module
    from motionkit.planners.scene import CollisionUndecidedError

    robot = load_robot("panda")
    # a smooth three-waypoint path TOPP-RA times faster than the trapezoids, in free space
    path = np.array([robot.home, robot.home + [0.4, 0.2, 0.0, 0.2, 0.0, 0.1, 0.0],
                     robot.home + [0.8, 0.3, 0.1, 0.3, 0.1, 0.2, 0.1]])
    problem = ArmPlanProblem(robot=robot, scene=Scene((), robot), start=path[0], goal=JointGoal(path[-1:]))
    assert time_parameterize(problem, path, TimingSettings(), eps_m=0.005).method == "toppra spline"
    real = validate_module.validate_trajectory

    def undecided_geometry(*args, geometry=True, **kwargs):
        if geometry:
            raise CollisionUndecidedError("FCL cannot decide 'a' against 'b': planted", ("a", "b"))
        return real(*args, geometry=geometry, **kwargs)

    monkeypatch.setattr(validate_module, "validate_trajectory", undecided_geometry)
    timed = time_parameterize(problem, path, TimingSettings(), eps_m=0.005)
    assert timed.method == "trapezoid per segment"
    np.testing.assert_allclose(timed.positions[-1], path[-1], atol=1e-9)
