"""Minimum-jerk QP (OSQP) and minimum-time NLP (casadi) through vias, against independent truths."""

import numpy as np
import pytest
from motionkit.planners.trajectory import (
    RateLimits,
    blend_through_vias,
    quintic,
    stop_at_vias,
    verify_trajectory,
)
from motionkit.planners.trajectory.min_jerk import MinJerkQP, min_jerk_through_vias
from motionkit.planners.trajectory.min_time import min_time_through_vias
from motionkit.robots.limits import JointLimits


def _limits(n, v, a, j=np.inf):
    inf = np.full(n, np.inf)
    return JointLimits.make(-inf, inf, np.full(n, v), np.full(n, a), np.full(n, j))


def test_min_jerk_rest_to_rest_is_the_quintic():
    # The minimum-jerk rest-to-rest motion is the quintic 10s^3 - 15s^4 + 6s^5 (Flash & Hogan).
    W = np.array([[0.0, 1.0], [1.2, -0.4]])
    res = min_jerk_through_vias(W, _limits(2, 10.0, 100.0), duration=2.0)
    ref = quintic(W[0], W[1], 2.0)
    t = np.linspace(0.0, 2.0, 51)
    np.testing.assert_allclose(res.trajectory.evaluate(t), ref.evaluate(t), atol=1e-5)
    assert res.repair_scale == 1.0


def test_min_jerk_through_vias_meets_limits_and_passes_vias():
    W = np.random.default_rng(2).uniform(-1.5, 1.5, (5, 6))
    L = _limits(6, 1.0, 2.0, 10.0)
    res = min_jerk_through_vias(W, L)
    rep = verify_trajectory(res.trajectory, L, vias=W, via_times=res.via_times, via_tolerance=1e-9)
    assert rep.within_limits, rep.violations
    for order in (0, 1, 2, 3):  # C3 at the vias
        assert np.max(res.trajectory.jumps(order)) < 1e-9
    # A limit is active (the time search pushed until something binds).
    assert max(rep.worst_ratio("velocity"), rep.worst_ratio("acceleration"), rep.worst_ratio("jerk")) > 0.99
    # Fixed longer durations only lower the jerk cost.
    slow = min_jerk_through_vias(W, L, duration=1.5 * res.trajectory.duration)
    assert slow.cost < res.cost


def test_min_jerk_qp_is_built_once_and_only_bounds_change():
    qp = MinJerkQP(np.array([0.5, 0.5]))
    w = np.array([0.0, 1.0, 0.0])
    c1, _ = qp.solve_joint(w, 4.0, 1.0, 2.0, 10.0)
    c2, _ = qp.solve_joint(-w, 4.0, 1.0, 2.0, 10.0)
    assert qp.solves == 2
    np.testing.assert_allclose(c2, -c1, atol=1e-6)  # same matrices, mirrored bounds
    none, cost = qp.solve_joint(np.array([0.0, 5.0, 0.0]), 1.0, 1.0, 2.0, 10.0)
    assert none is None and cost == np.inf  # 5 rad in 0.5 s at 1 rad/s: infeasible


def test_min_time_nlp_improves_or_matches_its_warm_start():
    W = np.random.default_rng(0).uniform(-1.0, 1.0, (4, 3))
    L = _limits(3, 1.0, 2.0, 10.0)
    rl = RateLimits.make(3, 1.0, 2.0, 10.0)
    warm, wt, _ = blend_through_vias(rl, W, max_calls=300)
    res = min_time_through_vias(W, L, warm, wt, intervals=10)
    rep = verify_trajectory(res.trajectory, L, vias=W, via_times=res.via_times, via_tolerance=1e-6)
    assert rep.within_limits, rep.violations
    assert res.status == "Solve_Succeeded"
    assert res.trajectory.duration <= stop_at_vias(rl, W)[0].duration
    assert res.trajectory.duration == pytest.approx(warm.duration, rel=0.05)


def test_min_time_one_joint_equals_the_double_s_time():
    # Rest to rest in one segment: the NLP's optimum is the time-optimal double-S (Ruckig).
    W = np.array([[0.0], [1.0]])
    L = _limits(1, 1.0, 2.0, 10.0)
    rl = RateLimits.make(1, 1.0, 2.0, 10.0)
    warm, wt = stop_at_vias(rl, W)
    res = min_time_through_vias(W, L, warm.time_scaled(1.2), wt * 1.2, intervals=14)
    assert res.trajectory.duration == pytest.approx(warm.duration, rel=0.02)
    assert res.trajectory.duration >= warm.duration * (1 - 1e-6)
