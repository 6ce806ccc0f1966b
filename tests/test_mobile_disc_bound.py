"""The disc (capsule) bound of the mobile validator and whole multi-waypoint paths on random maps.

Truths, independent of FCL: shapely's distance from the stadium (the segment buffered by the radius) to
the obstacles and map edges, and the dense brute force of ``test_mobile_swept`` (the placed footprint at
thousands of poses per segment). The paths are what the validator meets in a solve: point-planner paths
with headings (Bug2 along the boundary of the region grown by the footprint radius, with and without a
margin, so the disc bound settles them or leaves them to the hull bound) and random polylines that cross
obstacles between free waypoints.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from motionkit.planners.mobile import OccupancyGrid, PolygonWorld, box_obstacle, validate_se2_path, world_from_grid
from motionkit.planners.mobile.bug import plan_bug
from motionkit.planners.mobile.paths import with_headings
from motionkit.planners.mobile.validate import MOBILE_CLEARANCE_TOL_M, PathSearch, checker_for

FOOT = np.array([[-0.3, -0.15], [0.3, -0.15], [0.35, 0.0], [0.3, 0.15], [-0.3, 0.15]])
L_FOOT = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.0], [0.0, 0.0], [0.0, 0.2], [-0.3, 0.2]])  # non-convex
DENSE_STEP_M = 1e-3


def _polygon_world(rng: np.random.Generator) -> PolygonWorld:
    obs = []
    for _ in range(rng.integers(3, 7)):
        c = rng.uniform(1.0, 5.0, 2)
        if rng.random() < 0.5:
            obs.append(box_obstacle(tuple(c), tuple(rng.uniform(0.2, 1.2, 2)), rng.uniform(0, math.pi)))
        else:
            a = np.sort(rng.uniform(0, 2 * math.pi, 5))
            obs.append(shapely.Polygon(np.column_stack([c[0] + 0.5 * np.cos(a), c[1] + 0.5 * np.sin(a)])).convex_hull)
    return PolygonWorld((0, 0, 6, 6), tuple(obs))


def _grid_world(rng: np.random.Generator) -> PolygonWorld:
    occ = rng.random((12, 12)) < 0.15
    occ[:2, :2] = occ[-2:, -2:] = False
    return world_from_grid(OccupancyGrid(occ, 0.5))


def _stadium_truth(world: PolygonWorld, a: np.ndarray, b: np.ndarray, r: float) -> float:
    """Shapely's distance (m) from the stadium of radius r around ab to the obstacles and the map edges,
    -1 when it overlaps one or leaves the map. The buffer's polygon is inscribed in the exact stadium
    (256 segments a quarter circle), so the exact distance lies within 5e-6 r below this one."""
    st = shapely.LineString([a[:2], b[:2]]).buffer(r, quad_segs=256)
    inside = shapely.box(*world.bounds)
    if st.intersects(world.obstacle_union) or not inside.contains(st):
        return -1.0
    return min(st.distance(world.obstacle_union), st.distance(inside.exterior))


def _dense(path: np.ndarray) -> tuple[np.ndarray, float]:
    """Poses along every segment (yaw the short way), no footprint point moving more than DENSE_STEP_M
    between two of them, and the largest such motion (m)."""
    out, step = [], 0.0
    r = max(np.hypot(*FOOT.T).max(), np.hypot(*L_FOOT.T).max())
    for a, b in zip(path[:-1], path[1:], strict=True):
        d = b - a
        d[2] = (d[2] + math.pi) % (2 * math.pi) - math.pi
        motion = math.hypot(d[0], d[1]) + r * abs(d[2])
        n = max(50, math.ceil(motion / DENSE_STEP_M)) + 1
        out.append(a + np.linspace(0, 1, n)[:, None] * d)
        step = max(step, motion / (n - 1))
    return np.vstack(out), step


def _truth(world: PolygonWorld, foot: np.ndarray, poses: np.ndarray) -> float:
    """Smallest shapely distance of the placed footprint over the poses (-1: some pose overlaps an
    obstacle or leaves the map)."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = c[:, None] * foot[:, 0] - s[:, None] * foot[:, 1] + poses[:, :1]
    y = s[:, None] * foot[:, 0] + c[:, None] * foot[:, 1] + poses[:, 1:2]
    polys = shapely.polygons(np.stack([x, y], axis=-1))
    box = shapely.box(*world.bounds)
    if (shapely.intersects(polys, world.obstacle_union) | ~shapely.contains(box, polys)).any():
        return -1.0
    return float(np.minimum(shapely.distance(polys, world.obstacle_union), shapely.distance(polys, box.exterior)).min())


def test_the_disc_bound_is_the_stadiums_distance_and_never_above_it():
    rng = np.random.default_rng(5)
    checked = overlapping = 0
    for _ in range(12):
        world = _polygon_world(rng) if rng.random() < 0.5 else _grid_world(rng)
        chk = checker_for(world, FOOT)
        for _ in range(25):
            a = np.append(rng.uniform(0.3, 5.7, 2), rng.uniform(-math.pi, math.pi))
            b = a + np.append(rng.uniform(-1.5, 1.5, 2), rng.uniform(-3, 3)) * (rng.random() < 0.8)
            spread = float(rng.choice([0.0, rng.uniform(0, 0.3)]))
            r = chk.radius + spread
            truth = _stadium_truth(world, a, b, r)
            got = chk.disc_bound(a, b, spread)
            if truth < 0:
                overlapping += 1
                assert got <= 0, (a, b, spread, got)
                continue
            # a lower bound, and a tight one (the capsule lies along ab with the right radius); the
            # certificate may fall below FCL's distance by GJK's error on nearly parallel edges (~1e-5 m)
            assert truth - 5e-6 * r - 1e-4 <= got <= truth + 1e-9, (a, b, spread, got, truth)
            checked += 1
    assert checked > 60 and overlapping > 60


def _bug_paths(rng: np.random.Generator, n: int) -> list[tuple[PolygonWorld, np.ndarray]]:
    """Bug2 paths with headings in the region grown by the footprint radius (+ 0 or 2 cm)."""
    out = []
    while len(out) < n:
        world = _polygon_world(rng) if len(out) % 2 else _grid_world(rng)
        r = checker_for(world, FOOT).radius + float(rng.choice([0.0, 0.02]))
        free = world.free_space(r)
        s, g = np.array([0.6, 0.6]), np.array([5.4, 5.4])
        if not (shapely.intersects_xy(free, *s) and shapely.intersects_xy(free, *g)):
            continue
        xy, _ = plan_bug(free, s, g, "bug2")
        if xy is not None and len(xy) > 3:
            out.append((world, with_headings(xy, 0.0, 0.0)))
    return out


def _random_paths(rng: np.random.Generator, n: int, foot: np.ndarray) -> list[tuple[PolygonWorld, np.ndarray]]:
    """Polylines of 3-6 free waypoints (0.4-2 m hops) with headings: many cross an obstacle between them."""
    out = []
    while len(out) < n:
        world = _polygon_world(rng) if rng.random() < 0.5 else _grid_world(rng)
        chk = checker_for(world, foot)
        pts = [rng.uniform(0.5, 5.5, 2)]
        for _ in range(rng.integers(2, 6)):
            pts.append(pts[-1] + rng.uniform(0.4, 2.0) * np.array([math.cos(t := rng.uniform(0, 2 * math.pi)),
                                                                   math.sin(t)]))
        path = with_headings(np.array(pts), rng.uniform(-3, 3), rng.uniform(-3, 3))
        if all(chk.clearance(p) > 1e-3 for p in path):
            out.append((world, path))
    return out


@pytest.mark.parametrize("kind", ["bug2", "random", "random L-shaped"])
def test_whole_paths_agree_with_the_dense_brute_force(kind):
    rng = np.random.default_rng({"bug2": 1, "random": 2, "random L-shaped": 3}[kind])
    foot = L_FOOT if "L-shaped" in kind else FOOT
    cases = _bug_paths(rng, 14) if kind == "bug2" else _random_paths(rng, 40, foot)
    agree = colliding = 0
    for world, path in cases:
        poses, step = _dense(path)
        truth = _truth(world, foot, poses)
        slack = step / 2  # the dense minimum overestimates the true one by at most half a step's motion
        if -1e-9 < truth < slack + 1e-6:
            continue  # a graze closer than the dense sampling can tell
        v = validate_se2_path(world, foot, path)
        assert v.valid == (truth > 0), (kind, path.tolist(), truth, v.details)
        agree += 1
        colliding += truth < 0
        if v.valid:  # a distance at an instant of the motion, within the tolerance of the true minimum
            assert truth - slack - 1e-7 <= v.min_clearance_m <= truth + MOBILE_CLEARANCE_TOL_M + 1e-7
            assert v.min_clearance_bound_m <= truth + 1e-7
            assert v.min_clearance_m - v.min_clearance_bound_m <= MOBILE_CLEARANCE_TOL_M + 1e-9
    assert agree >= 0.8 * len(cases)
    assert colliding > (5 if kind != "bug2" else -1)


def test_only_a_straight_run_is_bounded_by_its_two_end_placements():
    # An omnidirectional base translating without turning: (1, 1) -> (2, 1.8) -> (3, 1) detours into a
    # post above the chord, which the hull of the two end placements alone would miss.
    world = PolygonWorld((0, 0, 4, 3), (box_obstacle((2.0, 1.95), (0.2, 0.2)),))
    sq = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    bent = np.array([[1.0, 1.0, 0.3], [2.0, 1.8, 0.3], [3.0, 1.0, 0.3]])
    poses, _ = _dense(bent)
    assert _truth(world, sq, poses) < 0
    search = PathSearch(checker_for(world, sq), bent)
    assert not search.straight(0.0, 2.0) and search.straight(0.0, 1.0) and search.straight(1.25, 2.0)
    assert not validate_se2_path(world, sq, bent).valid
    # collinear waypoints with one heading are one straight run, a turn on the way is not
    run = np.array([[0.5, 0.5, 0.0], [1.5, 0.5, 0.0], [2.5, 0.5, 0.0], [3.5, 0.5, 0.0]])
    assert PathSearch(checker_for(world, sq), run).straight(0.0, 3.0)
    run[2, 2] = 0.2
    assert not PathSearch(checker_for(world, sq), run).straight(0.0, 3.0)
    reverse = np.array([[0.5, 0.5, 0.0], [2.5, 0.5, 0.0], [1.5, 0.5, 0.0]])  # back along the same line
    assert not PathSearch(checker_for(world, sq), reverse).straight(0.0, 2.0)


def test_a_translation_past_a_corner_is_probed_where_it_comes_closest():
    # A square drives 9 m along y = 1 past a post whose lowest corner (a diamond's) is 0.3 m above its
    # top edge at x = 3.7 m: the clearance is that gap there, and the hull's nearest point says where.
    post = shapely.Polygon([(3.7, 1.4), (3.9, 1.6), (3.7, 1.8), (3.5, 1.6)])
    world = PolygonWorld((0, 0, 10, 4), (post,))
    sq = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    path = np.array([[0.5, 1.0, 0.0], [9.5, 1.0, 0.0]])
    v = validate_se2_path(world, sq, path)
    assert v.valid and abs(v.min_clearance_m - 0.3) <= MOBILE_CLEARANCE_TOL_M
    assert v.min_clearance_bound_m <= 0.3 + 1e-12
    # the corner is nearest while the square's top edge spans x = 3.7: centre within 0.1 m of it
    x = 0.5 + 9.0 * v.min_clearance_fraction
    assert v.min_clearance_segment == 0 and abs(x - 3.7) <= 0.1 + 1e-9
    assert v.details["evaluations"] <= 8  # no halving towards it: 9 m / 2^k would take a dozen rounds
