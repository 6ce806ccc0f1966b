"""Torque limits (URDF arms): inverse dynamics under time scaling, torque-limited TOPP-RA."""

import numpy as np
import pytest
from motionkit.planners import get_planner
from motionkit.planners.trajectory import TrajectoryError, TrajectoryProblem, verify_trajectory
from motionkit.planners.trajectory.toppra_param import ToppraFailure, toppra_parameterize
from motionkit.planners.trajectory.torque import TorqueModel, time_scale_for_torque, torque_profile
from motionkit.robots.catalog import load_robot
from motionkit.robots.limits import JointLimits

W = np.array(
    [
        [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        [0.5, -0.3, 0.3, -2.0, 0.2, 1.9, 0.4],
        [0.9, 0.1, 0.1, -1.5, -0.3, 2.2, 1.0],
    ]
)
TAU = np.array([8.0, 38.0, 9.3, 26.5, 1.0, 3.2, 0.5])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_time_scaling_divides_inertial_torque_by_lambda_squared(panda):
    tm = TorqueModel.for_robot(panda)
    res = toppra_parameterize(W, panda.limits.velocity, panda.limits.acceleration)
    tr = res.trajectory
    _, tau, g = torque_profile(tm, tr, hz=200.0)
    _, tau2, g2 = torque_profile(tm, tr.time_scaled(1.7), hz=200.0 / 1.7)
    n = min(len(tau), len(tau2))
    np.testing.assert_allclose(g2[:n], g[:n], atol=1e-9)
    np.testing.assert_allclose(tau2[:n], (tau[:n] - g[:n]) / 1.7**2 + g[:n], atol=1e-8)


def test_torque_limited_toppra_respects_torques(panda):
    L = panda.limits
    tm = TorqueModel.for_robot(panda, TAU)
    free = toppra_parameterize(W, L.velocity, L.acceleration)
    _, tau_free, _ = torque_profile(tm, free.trajectory)
    assert np.max(np.abs(tau_free) / TAU) > 1.1  # the limits bind on this path
    res = toppra_parameterize(W, L.velocity, L.acceleration, torque=tm)
    assert res.torque_ratio <= 1.0 + 1e-9
    assert res.trajectory.duration > free.trajectory.duration
    limits = JointLimits.make(L.lower, L.upper, L.velocity, L.acceleration)
    rep = verify_trajectory(res.trajectory, limits, vias=W, via_times=res.waypoint_times, torque=tm)
    assert rep.within_limits, rep.violations
    # The verifier flags the unconstrained timing.
    rep = verify_trajectory(free.trajectory, limits, torque=tm)
    assert any("torque" in v for v in rep.violations)


def test_gravity_beyond_limits_fails_with_reason(panda):
    tm = TorqueModel.for_robot(panda, TAU * 0.5)
    with pytest.raises(ToppraFailure, match="not controllable|no parameterization"):
        toppra_parameterize(W, panda.limits.velocity, panda.limits.acceleration, torque=tm)
    free = toppra_parameterize(W, panda.limits.velocity, panda.limits.acceleration)
    with pytest.raises(TrajectoryError, match="gravity"):
        time_scale_for_torque(tm, free.trajectory)
    prob = TrajectoryProblem(
        W,
        JointLimits.make(
            panda.limits.lower, panda.limits.upper, panda.limits.velocity, panda.limits.acceleration
        ),
        torque=tm,
    )
    r = get_planner("traj.toppra").solve(prob)
    assert r.status.value == "failed" and "parameterization" in r.message


def test_torque_model_needs_a_dynamic_model():
    with pytest.raises(TrajectoryError, match="URDF"):
        TorqueModel.for_robot(load_robot("puma560"))
