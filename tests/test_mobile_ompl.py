"""Car-like planning through OMPL and the casadi trajectory smoother.

Truths: the closed-form Dubins length (our own six-word formula, checked against OMPL's distance), the
arc length of the returned motion against OMPL's state-space distance in free space, the unicycle
model's lateral-velocity constraint, and the speed/curvature limits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from motionkit.planners.mobile import MobilePlanProblem, PolygonWorld, box_obstacle
from motionkit.planners.mobile.dubins import dubins_length
from motionkit.planners.mobile.registered import mobile_planner
from motionkit.robots.mobile import car, differential_drive

pytest.importorskip("ompl")


def _footprint_free(world, footprint: np.ndarray, path: np.ndarray) -> bool:
    """Independent of FCL: shapely overlap of the placed footprint every ≤ 5 mm of the motion."""
    import shapely
    from motionkit.planners.mobile.paths import interpolate_se2

    dense, _ = interpolate_se2(path, 0.005, float(np.max(np.linalg.norm(footprint, axis=1))))
    c, s = np.cos(dense[:, 2]), np.sin(dense[:, 2])
    pts = np.stack([c[:, None] * footprint[:, 0] - s[:, None] * footprint[:, 1] + dense[:, :1],
                    s[:, None] * footprint[:, 0] + c[:, None] * footprint[:, 1] + dense[:, 1:2]], axis=-1)
    polys = shapely.polygons(pts)
    inside = shapely.covered_by(polys, shapely.box(*world.bounds))
    return bool(np.all(inside) and not (world.obstacles and np.any(shapely.intersects(polys, world.obstacle_union))))


def _set(s, q):
    s.setX(float(q[0]))
    s.setY(float(q[1]))
    s.setYaw(float(q[2]))


def test_closed_form_dubins_equals_ompl_distance():
    from ompl import base as ob

    rng = np.random.default_rng(0)
    for rho in (0.4, 1.0, 2.5):
        sp = ob.DubinsStateSpace(rho)
        b = ob.RealVectorBounds(2)
        b.setLow(-10)
        b.setHigh(10)
        sp.setBounds(b)
        a, g = sp.allocState(), sp.allocState()
        for _ in range(100):
            q0 = rng.uniform([-5, -5, -math.pi], [5, 5, math.pi])
            q1 = rng.uniform([-5, -5, -math.pi], [5, 5, math.pi])
            _set(a, q0)
            _set(g, q1)
            assert dubins_length(q0, q1, rho) == pytest.approx(sp.distance(a, g), abs=1e-9)


def _arc_length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1)))


@pytest.mark.parametrize("space", ["dubins", "reeds_shepp"])
def test_free_space_path_length_equals_state_space_distance(space):
    from ompl import base as ob

    world = PolygonWorld((0, 0, 10, 10), ())
    start, goal = np.array([2.0, 2.0, 0.0]), np.array([7.0, 6.0, 2.5])
    prob = MobilePlanProblem(world, start, goal, car().footprint, turning_radius=1.0)
    r = mobile_planner(f"mobile.ompl.{space}").solve(prob, {"step_m": 0.005}, seed=1, time_limit=2.0)
    assert r.solved, r.message
    sp = ob.DubinsStateSpace(1.0) if space == "dubins" else ob.ReedsSheppStateSpace(1.0)
    a, g = sp.allocState(), sp.allocState()
    _set(a, start)
    _set(g, goal)
    d = sp.distance(a, g)
    # with no obstacle the simplified solution is the single optimal curve
    assert r.stats["state_space_length_m"] == pytest.approx(d, rel=1e-6)
    assert _arc_length(r.solution["path"]) == pytest.approx(d, rel=2e-3)
    if space == "dubins":
        assert d == pytest.approx(dubins_length(start, goal, 1.0), rel=1e-9)


@pytest.mark.parametrize("space", ["dubins", "reeds_shepp"])
def test_car_plans_around_a_wall_respect_the_turning_radius(space):
    world = PolygonWorld((0, 0, 10, 8), (box_obstacle((5, 3), (0.4, 6)),))
    prob = MobilePlanProblem(world, (2, 2, math.pi / 2), (8, 2, -math.pi / 2), car().footprint, turning_radius=0.8)
    r = mobile_planner(f"mobile.ompl.{space}").solve(prob, None, seed=2, time_limit=3.0)
    assert r.solved, r.message
    p = r.solution["path"]
    # curvature |Δθ| / |Δs| between the dense states never exceeds 1/ρ (up to interpolation error)
    ds = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)
    dth = np.abs((np.diff(p[:, 2]) + math.pi) % (2 * math.pi) - math.pi)
    moving = ds > 1e-4
    # steps straddling a Reeds-Shepp cusp cover less ground than the others (forward then back): skip them
    regular = ds > 0.9 * np.median(ds)
    assert np.all(dth[regular] / ds[regular] <= 1 / 0.8 * 1.02)
    # and the motion is nonholonomic: heading along the velocity (forward or reverse)
    heading = np.column_stack([np.cos(p[:-1, 2]), np.sin(p[:-1, 2])])
    vel = np.diff(p[:, :2], axis=0)[moving] / ds[moving, None]
    assert np.all(np.abs(np.einsum("ij,ij->i", heading[moving], vel)) > 0.99)
    assert _footprint_free(world, prob.footprint, p)
    again = mobile_planner(f"mobile.ompl.{space}").solve(prob, None, seed=2, time_limit=3.0)
    np.testing.assert_array_equal(again.solution["path"], p)


def test_control_based_unicycle_planner_reaches_the_goal_region():
    world = PolygonWorld((0, 0, 6, 6), (box_obstacle((3, 3), (1, 1)),))
    prob = MobilePlanProblem(world, (1, 1, 0), (5, 5, 1.0), differential_drive().footprint)
    r = mobile_planner("mobile.ompl.control").solve(prob, None, seed=0, time_limit=5.0)
    assert r.solved, r.message
    assert r.validation.valid
    assert r.stats["goal_error_m"] <= 0.3 + 1e-9
    assert _footprint_free(world, prob.footprint, r.solution["path"])


def test_casadi_smoothing_obeys_the_unicycle_and_its_limits():
    pytest.importorskip("casadi")
    world = PolygonWorld((0, 0, 10, 6), (box_obstacle((4, 2), (1, 4)), box_obstacle((7, 4.5), (1, 3))))
    base = differential_drive()
    prob = MobilePlanProblem(world, (1, 1, 0), (9, 1.5, 0), base.footprint, base=base)
    opts = {"v_max": 0.6, "kappa_max": 2.5, "n_intervals": 50}
    r = mobile_planner("mobile.casadi_smooth").solve(prob, opts, seed=0, time_limit=10.0)
    assert r.solved, r.message
    X, U, t = r.solution["positions"], r.solution["controls"], r.solution["times"]
    assert U[:, 0].max() <= 0.6 + 1e-6 and U[:, 0].min() >= -1e-6
    assert np.all(np.abs(U[:, 1]) <= 2.5 * U[:, 0] + 1e-6)
    np.testing.assert_allclose(X[0], prob.start, atol=1e-6)
    np.testing.assert_allclose(X[-1, :2], prob.goal[:2], atol=1e-6)
    # lateral velocity ẋ sinθ − ẏ cosθ of the dense motion vanishes (central differences)
    d = r.solution["path"]
    h = t[1] / 10
    v = (d[2:, :2] - d[:-2, :2]) / (2 * h)
    lateral = v[:, 0] * np.sin(d[1:-1, 2]) - v[:, 1] * np.cos(d[1:-1, 2])
    assert np.max(np.abs(lateral)) < 1e-2 * 0.6
    assert _footprint_free(world, base.footprint, d)
