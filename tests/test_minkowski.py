"""Minkowski sums and C-obstacles of planar robots.

Truths: the convex hull of all pairwise vertex sums (convex case); the union of the hulls over convex
pieces obtained independently (non-convex case, pieces cut by hand); python-fcl collision of the robot
translated inside / outside the grown obstacle (sampled); shapely's round offset (disc robot).
"""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest
import shapely
from motionkit.planners.cspace import minkowski as mk
from shapely.geometry import MultiPoint, Point, Polygon, box
from shapely.ops import unary_union


def _hull_of_sums(a: Polygon, b: Polygon) -> Polygon:
    va = np.asarray(a.exterior.coords)[:-1]
    vb = np.asarray(b.exterior.coords)[:-1]
    return MultiPoint((va[:, None] + vb[None]).reshape(-1, 2)).convex_hull


def test_convex_sum_equals_hull_of_pairwise_vertex_sums():
    rng = np.random.default_rng(0)
    for _ in range(100):
        a = MultiPoint(rng.normal(size=(rng.integers(3, 9), 2))).convex_hull
        b = MultiPoint(rng.normal(size=(rng.integers(3, 9), 2)) * 0.5 + 2).convex_hull
        s = mk.minkowski_sum_convex(a, b)
        h = _hull_of_sums(a, b)
        assert s.symmetric_difference(h).area < 1e-9 * h.area
        assert len(s.exterior.coords) - 1 <= len(a.exterior.coords) + len(b.exterior.coords) - 2


def test_convex_sum_refuses_non_convex_input():
    L = Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)])
    with pytest.raises(mk.PolygonError, match="not convex"):
        mk.minkowski_sum_convex(L, box(0, 0, 1, 1))
    with pytest.raises(mk.PolygonError, match="zero area"):
        mk.as_polygon([[0, 0], [1, 1], [2, 2]])


def test_non_convex_sum_equals_union_over_hand_cut_pieces():
    U = Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])
    pieces = [box(0, 0, 3, 1), box(0, 1, 1, 3), box(2, 1, 3, 3)]  # cut by hand, not by the code
    robot = Polygon([(-0.3, -0.2), (0.4, -0.1), (0.1, 0.35)])
    expected = unary_union([_hull_of_sums(p, robot) for p in pieces])
    got = mk.minkowski_sum(U, robot)
    assert got.symmetric_difference(expected).area < 1e-9
    # a non-convex robot too (an L), against the convex hull pieces cut by hand
    Lr = Polygon([(0, 0), (0.6, 0), (0.6, 0.2), (0.2, 0.2), (0.2, 0.6), (0, 0.6)])
    lr_pieces = [box(0, 0, 0.6, 0.2), box(0, 0.2, 0.2, 0.6)]
    expected = unary_union([_hull_of_sums(p, q) for p in pieces for q in lr_pieces])
    assert mk.minkowski_sum(U, Lr).symmetric_difference(expected).area < 1e-9


def test_convex_decomposition_covers_the_polygon_with_convex_pieces():
    star = Polygon([(math.cos(a) * (1 + 0.6 * (k % 2)), math.sin(a) * (1 + 0.6 * (k % 2)))
                    for k, a in enumerate(np.linspace(0, 2 * math.pi, 14, endpoint=False))])
    holed = box(0, 0, 4, 4).difference(box(1, 1, 2, 3))
    for poly in (star, holed):
        pieces = mk.convex_decomposition(poly)
        assert all(mk.is_convex(p) for p in pieces)
        assert abs(sum(p.area for p in pieces) - poly.area) < 1e-9
        assert unary_union(pieces).symmetric_difference(poly).area < 1e-9


def _prism(poly: Polygon, z0: float, z1: float) -> fcl.Convex:
    xy = np.asarray(shapely.geometry.polygon.orient(poly, 1.0).exterior.coords)[:-1]
    n = len(xy)
    v = np.vstack([np.column_stack([xy, np.full(n, z0)]), np.column_stack([xy, np.full(n, z1)])])
    faces = [list(range(n))[::-1], list(range(n, 2 * n))] + [[i, (i + 1) % n, (i + 1) % n + n, i + n]
                                                            for i in range(n)]
    return fcl.Convex(v, len(faces), np.concatenate([[len(f)] + f for f in faces]).astype(np.int32))


def test_translated_robot_collides_exactly_inside_the_grown_obstacle():
    U = Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])
    robot = Polygon([(-0.3, -0.2), (0.4, -0.1), (0.1, 0.35)])
    theta = 0.7
    co = mk.c_obstacle(U, robot, theta)
    obs = [fcl.CollisionObject(_prism(p, -1, 1), fcl.Transform()) for p in (box(0, 0, 3, 1), box(0, 1, 1, 3),
                                                                            box(2, 1, 3, 3))]
    rob = fcl.CollisionObject(_prism(mk.rotate(robot, theta), -0.5, 0.5), fcl.Transform())
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.0, 4.0, size=(600, 2))
    d = shapely.distance(co.boundary, shapely.points(pts))
    pts = pts[d > 1e-3]  # strictly inside or strictly outside
    inside = shapely.contains_xy(co, pts[:, 0], pts[:, 1])
    assert 50 < inside.sum() < len(pts) - 50
    for p, want in zip(pts, inside, strict=True):
        rob.setTranslation(np.array([p[0], p[1], 0.0]))
        hit = any(fcl.collide(rob, o, fcl.CollisionRequest(), fcl.CollisionResult()) for o in obs)
        assert hit == want, p


def test_theta_slices_change_with_heading_and_contain_the_robot_sweep():
    bar = box(-0.5, -0.05, 0.5, 0.05)
    obstacle = box(2, 2, 3, 3)
    thetas, slices = mk.theta_slices([obstacle], bar, 8)
    assert len(slices) == 8 and thetas[0] == pytest.approx(-math.pi)
    areas = [s.area for s in slices]
    # a bar along x grows the obstacle by its length in x at theta = 0, in y at theta = pi/2
    s0 = slices[int(np.argmin(np.abs(thetas)))]
    s90 = slices[int(np.argmin(np.abs(thetas - math.pi / 2)))]
    assert s0.bounds == pytest.approx((1.5, 1.95, 3.5, 3.05))
    assert s90.bounds == pytest.approx((1.95, 1.5, 3.05, 3.5))
    assert max(areas) > min(areas)


def test_stacked_theta_slices_agree_with_fcl_at_cell_centres():
    L = Polygon([(0, 0), (0.8, 0), (0.8, 0.2), (0.2, 0.2), (0.2, 0.6), (0, 0.6)])  # non-convex robot
    L_pieces = [box(0, 0, 0.8, 0.2), box(0, 0.2, 0.2, 0.6)]
    obstacle = Polygon([(2, 2), (3, 2), (3, 3)])
    thetas, slices = mk.theta_slices([obstacle], L, 6)
    cs = mk.stack_slices(slices, (0, 0, 5, 5), 0.1)
    assert cs.shape == (6, 50, 50)
    obs = fcl.CollisionObject(_prism(obstacle, -1, 1), fcl.Transform())
    rng = np.random.default_rng(2)
    checked = 0
    occupied, free = np.argwhere(cs), np.argwhere(~cs)
    picks = np.vstack([occupied[rng.choice(len(occupied), 150)], free[rng.choice(len(free), 150)]])
    for k, i, j in picks:
        c = np.array([0.05 + 0.1 * j, 0.05 + 0.1 * i])
        if slices[k].boundary.distance(Point(c)) < 1e-3:
            continue
        ca, sa = math.cos(thetas[k]), math.sin(thetas[k])
        R = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
        hit = False
        for piece in L_pieces:
            rob = fcl.CollisionObject(_prism(piece, -0.5, 0.5), fcl.Transform(R, np.array([c[0], c[1], 0.0])))
            hit |= bool(fcl.collide(rob, obs, fcl.CollisionRequest(), fcl.CollisionResult()))
        assert hit == cs[k, i, j]
        checked += 1
    assert checked > 250 and 0 < cs.sum() < cs.size


def test_disc_robot_equals_offset_by_radius():
    obstacle = Polygon([(0, 0), (2, 0), (2, 1), (1, 2)])
    r = 0.3
    disc = Point(0, 0).buffer(r, quad_segs=64)
    via_sum = mk.minkowski_sum(obstacle, disc)
    offset = mk.inflate(obstacle, r, quad_segs=64)
    assert via_sum.symmetric_difference(offset).area < 1e-3 * offset.area
    with pytest.raises(ValueError, match="radius"):
        mk.inflate(obstacle, -0.1)
