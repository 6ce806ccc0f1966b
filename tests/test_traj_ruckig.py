"""Time-optimal motion: closed-form trapezoid and double-S durations, exact Ruckig conversion, via chains."""

import numpy as np
import pytest
from motionkit.planners.trajectory import (
    RateLimits,
    blend_through_vias,
    ruckig_to_piecewise,
    state_to_state,
    stop_at_vias,
    verify_trajectory,
)
from motionkit.robots.limits import JointLimits


def trapezoid_time(h, v, a):
    """Rest-to-rest minimum time with |v| <= v, |a| <= a (closed form)."""
    return h / v + v / a if h >= v * v / a else 2.0 * np.sqrt(h / a)


def double_s_time(h, v, a, j):
    """Rest-to-rest minimum time with velocity, acceleration, jerk limits.

    Biagiotti & Melchiorri, Trajectory Planning for Automatic Machines and Robots, sec. 3.4
    (symmetric case, v0 = v1 = 0).
    """
    # Is the maximum velocity reached?
    if v * j >= a * a:
        ta = a / j + v / a
    else:
        ta = 2.0 * np.sqrt(v / j)
    tv = h / v - ta
    if tv > 0:
        return 2.0 * ta + tv
    # Not reached: is the maximum acceleration reached?
    tj = a / j
    ta = (a * a / j + np.sqrt((a * a / j) ** 2 + 4.0 * a * h)) / (2.0 * a)
    if ta < 2.0 * tj:
        tj = (h / (2.0 * j)) ** (1.0 / 3.0)
        ta = 2.0 * tj
    return 2.0 * ta


CASES = [  # h, v, a, j: cruise reached / not, acceleration saturated / not
    (3.0, 1.0, 2.0, 10.0),
    (0.3, 1.0, 2.0, 10.0),
    (0.01, 1.0, 2.0, 10.0),
    (2.0, 1.0, 4.0, 5.0),
    (5.0, 2.0, 1.0, 100.0),
]


@pytest.mark.parametrize("h,v,a,j", CASES)
def test_one_joint_double_s_duration_matches_closed_form(h, v, a, j):
    tr = state_to_state(RateLimits.make(1, v, a, j), [0.0], [h])
    assert tr.duration == pytest.approx(double_s_time(h, v, a, j), abs=1e-9)


@pytest.mark.parametrize("h,v,a,j", CASES)
def test_one_joint_trapezoid_duration_matches_closed_form(h, v, a, j):
    tr = state_to_state(RateLimits.make(1, v, a, np.inf), [0.0], [-h])
    assert tr.duration == pytest.approx(trapezoid_time(h, v, a), abs=1e-9)


def test_ruckig_conversion_is_exact():
    from ruckig import InputParameter, Ruckig, Trajectory

    inp = InputParameter(3)
    inp.current_position = [0.0, 0.2, -0.4]
    inp.current_velocity = [0.5, -0.9, 0.1]
    inp.current_acceleration = [1.0, 0.3, -0.5]
    inp.target_position = [1.0, 0.5, 0.3]
    inp.target_velocity = [0.2, 0.0, -0.3]
    inp.target_acceleration = [0.0, 0.1, 0.0]
    inp.max_velocity = [1.0, 1.0, 1.5]
    inp.max_acceleration = [2.0, 2.0, 3.0]
    inp.max_jerk = [10.0, 10.0, 20.0]
    traj = Trajectory(3)
    Ruckig(3).calculate(inp, traj)
    pp = ruckig_to_piecewise(traj)
    assert pp.duration == pytest.approx(traj.duration, abs=1e-12)
    for t in np.linspace(0.0, traj.duration, 173):
        p, v, a = traj.at_time(t)
        np.testing.assert_allclose(pp.evaluate(t), p, atol=1e-12)
        np.testing.assert_allclose(pp.evaluate(t, 1), v, atol=1e-12)
        np.testing.assert_allclose(pp.evaluate(t, 2), a, atol=1e-12)
    # The analytic extrema agree with dense sampling of Ruckig's own at_time ...
    lo, hi, _, _ = pp.extrema(0)
    ts = np.linspace(0.0, traj.duration, 20001)
    P = np.array([traj.at_time(t)[0] for t in ts])
    np.testing.assert_allclose(lo, P.min(axis=0), atol=1e-6)
    np.testing.assert_allclose(hi, P.max(axis=0), atol=1e-6)
    # ... and always contain Ruckig's reported position_extrema, which (ruckig 0.19.4) can
    # miss an extremum here: joint 1 dips to -0.0646 while it reports a minimum of 0.0525.
    for i, ext in enumerate(traj.position_extrema):
        assert lo[i] <= ext.min + 1e-12 and hi[i] >= ext.max - 1e-12


def _joint_limits(n, v, a, j):
    inf = np.full(n, np.inf)
    return JointLimits.make(-inf, inf, np.full(n, v), np.full(n, a), np.full(n, j))


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("jerk", [10.0, np.inf])
def test_blend_never_longer_than_stop_chain_and_passes_every_via(seed, jerk):
    W = np.random.default_rng(seed).uniform(-1.5, 1.5, (5, 6))
    L = RateLimits.make(6, 1.0, 2.0, jerk)
    stop, stop_times = stop_at_vias(L, W)
    blend, via_times, stats = blend_through_vias(L, W, time_budget_s=0.2)
    assert blend.duration <= stop.duration + 1e-12
    assert stats.stop_duration == pytest.approx(stop.duration, abs=1e-9)
    for tr, vt in ((stop, stop_times), (blend, via_times)):
        rep = verify_trajectory(
            tr, _joint_limits(6, 1.0, 2.0, jerk), vias=W, via_times=vt, via_tolerance=1e-9
        )
        assert rep.within_limits, rep.violations
    # Not stopping at the vias: some joint moves at a via.
    assert np.max(np.abs(blend.evaluate(via_times[1:-1], 1))) > 0.1


def test_blend_with_repeated_point_and_two_points():
    L = RateLimits.make(2, 1.0, 2.0, 10.0)
    W = np.array([[0.0, 0.0], [0.5, 0.5], [0.5, 0.5], [1.0, 0.0]])
    tr, vt, _ = blend_through_vias(L, W)
    np.testing.assert_allclose(tr.evaluate(vt), W, atol=1e-12)
    tr2, _, _ = blend_through_vias(L, W[[0, 3]])
    assert tr2.duration == pytest.approx(state_to_state(L, W[0], W[3]).duration, abs=1e-12)


def test_blend_is_deterministic_and_tolerance_only_helps():
    W = np.random.default_rng(2).uniform(-1.5, 1.5, (5, 6))
    L = RateLimits.make(6, 1.0, 2.0, 10.0)
    a, ta, _ = blend_through_vias(L, W, max_calls=400, time_budget_s=10.0, seed=3)
    b, tb, _ = blend_through_vias(L, W, max_calls=400, time_budget_s=10.0, seed=3)
    np.testing.assert_array_equal(a.coeffs, b.coeffs)
    np.testing.assert_array_equal(ta, tb)
    c, tc, _ = blend_through_vias(L, W, tolerance=0.01, max_calls=400, time_budget_s=10.0, seed=3)
    dev = np.linalg.norm(c.evaluate(tc) - W, axis=1)
    assert np.all(dev <= 0.01 + 1e-12) and dev[0] < 1e-12 and dev[-1] < 1e-12
    assert c.duration <= stop_at_vias(L, W)[0].duration


def test_blend_planner_respects_problem_tolerance():
    from motionkit.planners import get_planner
    from motionkit.planners.trajectory import TrajectoryProblem

    W = np.random.default_rng(1).uniform(-1.0, 1.0, (4, 3))
    prob = TrajectoryProblem(W, _joint_limits(3, 1.0, 2.0, 10.0), via_tolerance=0.02)
    r = get_planner("traj.ruckig_blend").solve(prob)
    assert r.solved and r.stats["max_via_deviation"] <= 0.02
    r = get_planner("traj.ruckig_blend").solve(prob, {"tolerance": 0.05})
    assert r.status.value == "failed" and "exceeds" in r.message


def test_blend_backs_off_when_it_would_overshoot_a_position_limit():
    # Joint 0 passes the via at speed and overshoots the last point, which sits on its upper limit.
    W = np.array([[0.0, 0.0], [0.9, 0.2], [1.0, 0.4]])
    L = RateLimits.make(2, 1.0, 2.0, 10.0)
    free, _, _ = blend_through_vias(L, W)
    assert free.extrema(0)[1][0] > 1.0 + 1e-4  # Ruckig itself ignores position limits
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    tr, vt, st = blend_through_vias(L, W, position_limits=(lo, hi))
    limits = JointLimits.make(lo, hi, [1.0, 1.0], [2.0, 2.0], [10.0, 10.0])
    rep = verify_trajectory(tr, limits, vias=W, via_times=vt)
    assert rep.within_limits, rep.violations
    assert st.via_state_scale < 1.0
    assert free.duration <= tr.duration <= stop_at_vias(L, W)[0].duration + 1e-12
