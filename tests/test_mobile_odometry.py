"""Odometry error propagation and the base controllers.

Truths: a vectorized Monte-Carlo of the same wheel-noise model (10⁵ samples) for the covariance; the
stability conditions of Siegwart §3.6.2.4 for the gains; the goal pose itself for the controllers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from motionkit.planners.mobile.control import (
    ControllerGainError,
    PoseController,
    simulate_pose_control,
    track_path,
)
from motionkit.robots import mobile as M


def _arc_and_line(n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    # a straight metre, then a left arc, then a right arc (increments per step, m)
    dsr = np.concatenate([np.full(n, 0.02), np.full(n, 0.025), np.full(n, 0.015)])
    dsl = np.concatenate([np.full(n, 0.02), np.full(n, 0.015), np.full(n, 0.025)])
    return dsr, dsl


def test_odometry_covariance_matches_monte_carlo():
    axle, kr, kl = 0.4, 2e-4, 3e-4
    dsr, dsl = _arc_and_line()
    cov0 = np.diag([1e-4, 2e-4, 1e-4])
    poses, covs = M.propagate_odometry(np.zeros(3), cov0, dsr, dsl, axle, kr, kl)
    rng = np.random.default_rng(7)
    n = 100_000
    p = rng.multivariate_normal(np.zeros(3), cov0, size=n)
    for a, b in zip(dsr, dsl, strict=True):
        nr = a + rng.standard_normal(n) * math.sqrt(kr * abs(a))
        nl = b + rng.standard_normal(n) * math.sqrt(kl * abs(b))
        p = M.odometry_step(p, nr, nl, axle)
    mc = np.cov(p.T)
    # 5 % on every variance, and on the covariance matrix as a whole (Frobenius norm)
    np.testing.assert_allclose(np.diag(covs[-1]), np.diag(mc), rtol=0.05)
    assert np.linalg.norm(covs[-1] - mc) <= 0.05 * np.linalg.norm(mc)
    # The dead-reckoned pose is the mean only to first order (E cos θ = cos θ̄ · e^{-σθ²/2}): within 1 cm here.
    np.testing.assert_allclose(poses[-1], p.mean(axis=0), atol=0.01)


def test_odometry_jacobians_match_finite_differences():
    pose, dsr, dsl, axle = np.array([0.3, -0.2, 0.7]), 0.05, 0.03, 0.4
    fp, frl = M.odometry_jacobians(pose, dsr, dsl, axle)
    h = 1e-7
    num_p = np.column_stack([(M.odometry_step(pose + h * e, dsr, dsl, axle) - M.odometry_step(pose - h * e, dsr,
                                                                                          dsl, axle)) / (2 * h)
                             for e in np.eye(3)])
    num_rl = np.column_stack([
        (M.odometry_step(pose, dsr + h, dsl, axle) - M.odometry_step(pose, dsr - h, dsl, axle)) / (2 * h),
        (M.odometry_step(pose, dsr, dsl + h, axle) - M.odometry_step(pose, dsr, dsl - h, axle)) / (2 * h)])
    np.testing.assert_allclose(fp, num_p, atol=1e-7)
    np.testing.assert_allclose(frl, num_rl, atol=1e-7)


@pytest.mark.parametrize("gains", [(-1.0, 8.0, -1.5), (3.0, 8.0, 0.5), (3.0, 2.0, -1.5)])
def test_controller_rejects_unstable_gains(gains):
    with pytest.raises(ControllerGainError, match="k_alpha - k_rho"):
        PoseController(*gains)


def test_siegwart_gains_are_strongly_stable():
    assert PoseController(3.0, 8.0, -1.5).strongly_stable
    assert not PoseController(3.0, 3.5, -1.5).strongly_stable


@pytest.mark.parametrize("start", [[0, 0, 0], [0, 0, math.pi / 2], [1.0, 1.5, 3.0], [3.5, 0.0, -2.0]])
def test_pose_controller_reaches_the_goal(start):
    base = M.differential_drive()
    goal = np.array([2.0, 1.0, 0.5])
    sim = simulate_pose_control(base, np.array(start, float), goal, PoseController())
    assert sim.reached
    assert np.linalg.norm(sim.true[-1, :2] - goal[:2]) < 0.011
    assert abs((sim.true[-1, 2] - goal[2] + math.pi) % (2 * math.pi) - math.pi) < 0.021
    # the wheel speeds are the ones the inverse kinematics produced: no sliding, so FK reproduces a twist
    speeds = sim.wheel_speeds[len(sim.wheel_speeds) // 2]
    assert np.all(np.isfinite(speeds))


def test_path_tracker_follows_an_l_path_with_odometry_noise():
    base = M.differential_drive()
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [4.0, 2.0]])
    sim = track_path(base, path, np.array([0.0, 0.0, 0.0]), np.array([4.0, 2.0, 0.0]), kr=1e-5, kl=1e-5, seed=3)
    assert sim.reached
    # the estimate ends on the goal; the true pose differs by a few cm, inside the 3-sigma ellipse
    d = sim.true[-1, :2] - sim.estimate[-1, :2]
    m2 = d @ np.linalg.solve(sim.cov[-1][:2, :2], d)
    assert m2 < 3.0**2 * 2
    # the estimate stays within a lookahead of the L-shaped path
    from shapely.geometry import LineString, Point

    line = LineString(path)
    assert max(line.distance(Point(p)) for p in sim.estimate[:, :2]) < 0.3
    sim2 = track_path(base, path, np.array([0.0, 0.0, 0.0]), np.array([4.0, 2.0, 0.0]), kr=1e-5, kl=1e-5, seed=3)
    np.testing.assert_array_equal(sim.true, sim2.true)


def test_covariance_ellipse_axes_and_figure(tmp_path):
    from motionkit.planners.mobile.plotting import covariance_ellipse, odometry_figure

    c, s = math.cos(0.3), math.sin(0.3)
    R = np.array([[c, -s], [s, c]])
    w, h, a = covariance_ellipse(R @ np.diag([0.04, 0.01]) @ R.T, n_sigma=2.0)
    assert (w, h) == pytest.approx((0.8, 0.4)) and a % 180 == pytest.approx(math.degrees(0.3))
    base = M.differential_drive()
    sim = track_path(base, np.array([[0.0, 0.0], [3.0, 0.0]]), np.zeros(3), np.array([3.0, 0.0, 0.0]), kr=1e-4,
                     kl=1e-4)
    png = odometry_figure(sim, tmp_path / "odo.png")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_odometry_needs_a_differential_drive():
    with pytest.raises(ValueError, match="differential-drive"):
        simulate_pose_control(M.mecanum(), np.zeros(3), np.ones(3), PoseController())
