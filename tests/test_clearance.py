"""Clearance along the motion (``Validation.min_clearance_m`` and where it occurs).

Truths: dense FCL distance sampling of the same motion (``Scene.min_distance`` at thousands of
instants, then again around the smallest), and closed forms for the planar arm (the tip cap of
a straight 2R arm against a wall face; a link's capsule through a sphere's centre).
"""

from __future__ import annotations

import numpy as np
import pytest
from motionkit.planners.result import Result, Status
from motionkit.planners.scene import Obstacle, Scene
from motionkit.planners.validate import clearance_profile, validate_path, validate_trajectory
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box, Sphere
from motionkit.robots.spatial import rotz, transform

TOL = 1e-4  # the acceptance: the true minimum along the motion within 0.1 mm


def dense_minimum(scene: Scene, q0, q1, n: int = 1500, zoom: int = 1500) -> tuple[float, float]:
    """(smallest distance, fraction) of the straight motion q0 → q1 by dense FCL sampling."""
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    t = np.linspace(0.0, 1.0, n + 1)
    d = np.array([scene.min_distance(q0 + s * (q1 - q0))[0] for s in t])
    k = int(np.argmin(d))
    tz = np.linspace(t[max(k - 2, 0)], t[min(k + 2, n)], zoom + 1)
    dz = np.array([scene.min_distance(q0 + s * (q1 - q0))[0] for s in tz])
    j = int(np.argmin(dz))
    return float(dz[j]), float(tz[j])


@pytest.fixture(scope="module")
def arm2r():
    return load_robot("planar2r")  # links of 1 m, capsules of radius 0.05: the tip cap reaches 2.05 m


def test_planar_2r_passing_a_wall_at_3_mm(arm2r):
    # A wall whose face is at x = 2.053 m: the straight arm's tip cap passes it at 3 mm at q1 = 0,
    # between waypoints 0.25 m away from it (fraction 0.37 / 0.98 of the segment, not a dyadic one).
    wall = Obstacle("wall", Box((0.1, 1.0, 0.5)), transform(p=[2.053 + 0.05, 0.0, 0.0]))
    scene = Scene([wall], arm2r)
    q0, q1 = np.array([-0.37, 0.0]), np.array([0.61, 0.0])
    ends, _ = clearance_profile(scene, [q0, q1])
    assert ends.min() > 0.2
    v = validate_path(scene, [q0, q1])
    truth, at = dense_minimum(scene, q0, q1)
    assert truth == pytest.approx(0.003, abs=2e-4)  # closed form: 2.053 - 2 cos 0 - 0.05
    assert v.valid and abs(v.min_clearance_m - truth) <= TOL
    assert v.min_clearance_bound_m <= truth + 1e-9 and v.min_clearance_m - v.min_clearance_bound_m <= TOL
    assert v.min_clearance_pair == ["link2_a", "wall"] and v.min_clearance_segment == 0
    assert v.min_clearance_fraction == pytest.approx(0.37 / 0.98, abs=0.02)
    assert at == pytest.approx(0.37 / 0.98, abs=0.02)


def test_panda_link_passing_a_plate_at_a_few_mm_between_far_waypoints():
    panda = load_robot("panda")
    q0 = panda.home.copy()
    q1 = q0.copy()
    q1[0] += 1.6
    f = 0.4137  # where along the motion the plate is passed
    qf = q0 + f * (q1 - q0)
    probe = Scene((), panda)
    hand = probe.geometry_names.index("panda_hand_0")
    T = probe.geometry_poses(qf)[hand]
    V = panda.geometries[hand].shape.vertices
    c = T[:3, :3] @ (0.5 * (V.min(axis=0) + V.max(axis=0))) + T[:3, 3]
    # A thin vertical plate beside the hand, its normal horizontal and radial: bring it in until
    # the hand at qf is 5 mm from it (bisection on FCL's distance).
    n = np.array([c[0], c[1], 0.0]) / np.hypot(c[0], c[1])
    R = np.column_stack([n, np.cross([0, 0, 1.0], n), [0, 0, 1.0]])

    def plate_at(r: float) -> Scene:
        return Scene([Obstacle("plate", Box((0.004, 0.05, 0.05)), transform(R, c + r * n))], panda)

    lo, hi = 0.0, 0.3
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if plate_at(mid).min_distance(qf)[0] < 0.005 else (lo, mid)
    scene = plate_at(hi)
    for q in (q0, q1):  # both waypoints far from the plate (every link, as free shapes)
        poses = scene.geometry_poses(q)
        assert min(scene.shape_distance(g.shape, T)[0] for g, T in zip(panda.geometries, poses, strict=True)) > 0.05
    v = validate_path(scene, [q0, q1])
    truth, at = dense_minimum(scene, q0, q1, n=800, zoom=800)
    assert 0.0 < truth <= 0.005 + 1e-9
    assert v.valid and abs(v.min_clearance_m - truth) <= TOL, (v.min_clearance_m, truth)
    assert v.min_clearance_bound_m <= truth + 1e-9
    assert v.min_clearance_pair[1] == "plate" and abs(v.min_clearance_fraction - at) < 0.05


def test_colliding_path_reports_at_least_the_deepest_dense_sample(arm2r):
    # Link 2's capsule (radius 0.05) passes through the centre of a ball of radius 0.1 at q1 = 0.2317:
    # the deepest penetration is 0.15 m (closed form), passed between two waypoints.
    a = 0.2317
    ball = Obstacle("ball", Sphere(0.1), transform(p=[1.5 * np.cos(a), 1.5 * np.sin(a), 0.0]))
    scene = Scene([ball], arm2r)
    q0, q1 = np.array([-0.2, 0.0]), np.array([0.7, 0.0])
    v = validate_path(scene, [q0, q1])
    truth, _ = dense_minimum(scene, q0, q1)
    assert not v.valid and not v.collision_free
    assert truth == pytest.approx(-0.15, abs=1e-3)
    assert v.min_clearance_m <= truth + TOL and v.min_clearance_m == pytest.approx(-0.15, abs=1e-3)
    assert v.min_clearance_bound_m is None  # a collision: the deepest found, no certificate
    assert v.min_clearance_pair[1] == "ball"
    q = q0 + v.min_clearance_fraction * (q1 - q0)
    assert scene.min_distance(q)[0] == pytest.approx(v.min_clearance_m, abs=1e-9)


def test_self_collision_depth_along_a_folding_motion():
    robot = load_robot("planar3r", lower=-2 * np.pi, upper=2 * np.pi)
    scene = Scene((), robot)
    qa, qb = np.array([0.0, 2.0, -2.8]), np.array([0.0, 2.0, -4.3])
    v = validate_path(scene, [qa, qb])
    truth, _ = dense_minimum(scene, qa, qb)
    assert truth < 0 and not v.valid
    assert v.min_clearance_m <= truth + TOL and v.min_clearance_pair == ["link1_a", "link3_a"]


def test_trajectory_reports_the_time_of_closest_approach(arm2r):
    wall = Obstacle("wall", Box((0.1, 1.0, 0.5)), transform(rotz(0.0), [2.053 + 0.05, 0.0, 0.0]))
    scene = Scene([wall], arm2r)
    t = np.linspace(0.0, 2.0, 21)
    q = np.column_stack([-0.37 + 0.49 * t, np.zeros_like(t)])  # 0.49 rad/s: q1 = 0 at t = 0.7551 s
    v = validate_trajectory(scene, t, q)
    assert v.valid and v.min_clearance_m == pytest.approx(0.003, abs=2e-4)
    assert v.min_clearance_time_s == pytest.approx(0.37 / 0.49, abs=0.03)


def test_new_fields_round_trip_through_the_result_json(arm2r):
    wall = Obstacle("wall", Box((0.1, 1.0, 0.5)), transform(p=[2.103, 0.0, 0.0]))
    v = validate_path(Scene([wall], arm2r), [[-0.37, 0.0], [0.61, 0.0]])
    back = Result.from_json(Result(status=Status.SOLVED, planner="x", validation=v).to_json()).validation
    for name in ("min_clearance_m", "min_clearance_segment", "min_clearance_fraction", "min_clearance_pair",
                 "min_clearance_bound_m"):
        assert getattr(back, name) == pytest.approx(getattr(v, name)), name


def test_mobile_base_clearance_along_a_rotation_matches_shapely():
    # A 2 m bar rotating in place beside a post: its tip passes the post's corner between samples.
    # Truth: shapely's exact polygon distance at 20,000 poses of the same motion.
    import shapely
    from motionkit.planners.mobile import PolygonWorld, box_obstacle, validate_se2_path
    from shapely.affinity import rotate

    bar = np.array([[-1.0, -0.05], [1.0, -0.05], [1.0, 0.05], [-1.0, 0.05]])
    post = box_obstacle((0.76364, 0.76364), (0.1, 0.1))  # its corner 8 mm beyond the bar tips' circle
    world = PolygonWorld((-3, -3, 3, 3), (post,))
    path = np.array([[0.0, 0.0, -0.3], [0.0, 0.0, 1.5 - 0.3]])
    yaw = np.linspace(path[0, 2], path[1, 2], 20001)
    base = shapely.Polygon(bar)
    edge = shapely.box(*world.bounds).exterior
    truth = min(min(p.distance(post), p.distance(edge))
                for p in (rotate(base, a, origin=(0, 0), use_radians=True) for a in yaw))
    v = validate_se2_path(world, bar, path)
    assert v.valid and 0.0 < truth < 0.01
    assert abs(v.min_clearance_m - truth) <= TOL, (v.min_clearance_m, truth)
    assert v.min_clearance_bound_m <= truth + 1e-9 and v.min_clearance_segment == 0


def test_one_thread_product_is_the_matrix_product_in_blocks():
    import math

    from motionkit.planners.clearance import _one_thread_product

    rng = np.random.default_rng(7)
    for S, K, N in ((1, 7, 3), (263, 7, 299), (900, 9, 401), (5, 3, 40000)):
        A, B = np.abs(rng.normal(size=(S, K))), np.abs(rng.normal(size=(N, K))).T  # B a transposed view
        got = _one_thread_product(A, B)
        assert got.shape == (S, N)
        rows = rng.integers(0, S, 20)
        cols = rng.integers(0, N, 20)
        exact = [math.fsum(A[r, k] * B[k, c] for k in range(K)) for r, c in zip(rows, cols, strict=True)]
        np.testing.assert_allclose(got[rows, cols], exact, rtol=4 * K * np.finfo(float).eps)
