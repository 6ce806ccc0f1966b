"""The verifier: planted violations between samples, jumps, via distances, collision hook."""

import numpy as np
import pytest
from motionkit.planners.trajectory import PiecewisePolynomial, TrajectoryError, cubic, verify_trajectory
from motionkit.robots.limits import JointLimits


def _limits(n, v=np.inf, a=np.inf, j=np.inf, lo=-np.inf, hi=np.inf):
    f = lambda x: np.full(n, float(x))  # noqa: E731
    return JointLimits.make(f(lo), f(hi), f(v), f(a), f(j))


def _spike_trajectory(peak: float) -> PiecewisePolynomial:
    """Velocity 0.5 rad/s with a narrow bump of +peak centred at t = 10.5 ms (between 1 kHz samples)."""
    b = np.array([0.0, 0.0102, 0.0108, 0.05])
    h = b[2] - b[1]
    v0 = 0.5
    # middle piece: v(τ) = v0 + 4 peak τ (h - τ) / h² -> q = q1 + v0 τ + 2 peak τ²/h - 4 peak τ³/(3h²)
    q1 = v0 * b[1]
    q2 = q1 + v0 * h + 2 * peak * h - 4 * peak * h / 3
    c = np.zeros((3, 4, 1))
    c[0, :2, 0] = [0.0, v0]
    c[1, :, 0] = [q1, v0, 2 * peak / h, -4 * peak / (3 * h * h)]
    c[2, :2, 0] = [q2, v0]
    return PiecewisePolynomial(b, c)


def test_verifier_catches_velocity_violation_between_samples():
    tr = _spike_trajectory(peak=1.0)
    rep = verify_trajectory(tr, _limits(1, v=1.0), sample_hz=1000.0)
    # The 1 kHz samples (t = 10 ms, 11 ms) miss the bump entirely ...
    assert rep.sampled_max_abs["velocity"][0] == pytest.approx(0.5, abs=1e-12)
    # ... the analytic extrema do not.
    assert rep.max_abs["velocity"][0] == pytest.approx(1.5, rel=1e-12)
    assert not rep.within_limits
    assert any("velocity" in v and "t=0.0105" in v for v in rep.violations)
    assert not rep.to_validation().valid


def test_verifier_accepts_within_limits_and_flags_unbounded_jerk():
    tr = _spike_trajectory(peak=0.2)
    rep = verify_trajectory(tr, _limits(1, v=1.0))
    assert rep.within_limits
    # The bump starts with an acceleration jump: jerk is a Dirac, so a finite jerk limit fails.
    rep = verify_trajectory(tr, _limits(1, v=1.0, j=1e6))
    assert rep.max_abs["jerk"][0] == np.inf
    assert any("jerk unbounded" in v for v in rep.violations)


def test_verifier_position_overshoot_between_samples():
    # Cubic rest-to-rest with end velocity overshoots qf just before the end.
    tr = cubic([0.0], [1.0], 1.0, v0=[0.0], vf=[-0.01])
    t_peak = float(tr.extrema(0)[3][0])
    assert 0.9 < t_peak < 1.0
    upper = float(tr.evaluate(t_peak)[0]) - 1e-7
    rep = verify_trajectory(tr, _limits(1, hi=upper), sample_hz=10.0)
    assert rep.position_margin[0] < 0
    assert any("upper limit" in v for v in rep.violations)


def test_via_deviation_known_and_unknown_times():
    tr = cubic([0.0, 0.0], [1.0, 2.0], 2.0)
    via = tr.evaluate(0.77)
    rep = verify_trajectory(tr, _limits(2), vias=[via], via_times=[0.77])
    assert rep.via_deviation[0] < 1e-15
    rep = verify_trajectory(tr, _limits(2), vias=[via])
    assert rep.via_deviation[0] < 1e-9
    rep = verify_trajectory(tr, _limits(2), vias=[via + [0.0, 0.01]], via_tolerance=1e-3)
    assert not rep.within_limits and "via 0" in rep.violations[0]


def test_verifier_rejects_bad_input():
    tr = cubic([0.0], [1.0], 1.0)
    with pytest.raises(TrajectoryError):
        verify_trajectory(tr, _limits(2))
    with pytest.raises(TrajectoryError):
        PiecewisePolynomial(np.array([0.0, 0.0]), np.zeros((1, 2, 1)))


def test_collision_check_runs_through_validate_path():
    from motionkit.planners.scene import Obstacle, Scene
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Sphere

    robot = load_robot("planar2r", l1=1.0, l2=1.0)
    n = robot.dof
    tr = cubic([0.0, 0.0], [1.2, 0.0], 1.0)
    free = Scene((), robot=robot)
    rep = verify_trajectory(tr, _limits(n), scene=free)
    assert rep.collision is not None and rep.collision.collision_free
    # A sphere on the arc swept by the arm's tip at joint-1 angle 0.6 rad.
    p = np.array([2.0 * np.cos(0.6), 2.0 * np.sin(0.6), 0.0])
    T = np.eye(4)
    T[:3, 3] = p
    blocked = Scene((Obstacle("ball", Sphere(0.1), T),), robot=robot)
    rep = verify_trajectory(tr, _limits(n), scene=blocked)
    assert rep.within_limits and rep.collision.collision_free is False
    assert not rep.valid and not rep.to_validation().valid
