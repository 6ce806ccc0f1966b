"""The swept-hull validator of SE2 motions against a dense brute-force check.

Truth: shapely polygon distance / overlap of the placed footprint at thousands of poses along the same
motion (x, y and yaw the short way, linear), independent of FCL and of the hull bound. Motions are drawn
so that both ends are free while the footprint may clip an obstacle's corner in between.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from motionkit.planners.mobile import PolygonWorld, box_obstacle, validate_se2_path
from motionkit.planners.mobile.validate import MOBILE_CLEARANCE_TOL_M, checker_for

FOOT = np.array([[-0.3, -0.15], [0.3, -0.15], [0.35, 0.0], [0.3, 0.15], [-0.3, 0.15]])
L_FOOT = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.0], [0.0, 0.0], [0.0, 0.2], [-0.3, 0.2]])  # non-convex
WORLD = PolygonWorld((0, 0, 4, 4), (box_obstacle((2.0, 2.0), (0.3, 0.3), 0.4),
                                    shapely.Polygon([(0.6, 3.0), (1.0, 3.1), (0.7, 3.4)])))
N_DENSE = 4001


def _dense(path: np.ndarray, n: int = N_DENSE) -> np.ndarray:
    """n poses per segment of the motion (yaw the short way)."""
    out = []
    for a, b in zip(path[:-1], path[1:], strict=True):
        d = b - a
        d[2] = (d[2] + math.pi) % (2 * math.pi) - math.pi
        out.append(a + np.linspace(0, 1, n)[:, None] * d)
    return np.vstack(out)


def _truth(world: PolygonWorld, foot: np.ndarray, path: np.ndarray) -> float:
    """Smallest shapely distance of the placed footprint to the obstacles and edges over the dense poses
    (negative: some pose overlaps or leaves the map)."""
    c, s = np.cos(path[:, 2]), np.sin(path[:, 2])
    x = c[:, None] * foot[:, 0] - s[:, None] * foot[:, 1] + path[:, :1]
    y = s[:, None] * foot[:, 0] + c[:, None] * foot[:, 1] + path[:, 1:2]
    polys = shapely.polygons(np.stack([x, y], axis=-1))
    inside = shapely.contains(shapely.box(*world.bounds), polys)
    hit = shapely.intersects(polys, world.obstacle_union) | ~inside
    d = np.minimum(shapely.distance(polys, world.obstacle_union),
                   shapely.distance(polys, shapely.box(*world.bounds).exterior))
    return float(-1.0 if hit.any() else d.min())


def _motions(rng: np.random.Generator, foot: np.ndarray, n: int) -> list[np.ndarray]:
    """Short random motions (translation + turn) whose two ends are free, passing near the box."""
    chk = checker_for(WORLD, foot)
    out = []
    while len(out) < n:
        a = np.append(rng.uniform(1.2, 2.8, 2), rng.uniform(-math.pi, math.pi))
        b = a + np.append(rng.uniform(-0.9, 0.9, 2), rng.uniform(-2.0, 2.0))
        if chk.clearance(a) > 1e-3 and chk.clearance(b) > 1e-3 and 0 < b[0] < 4 and 0 < b[1] < 4:
            out.append(np.array([a, b]))
    return out


@pytest.mark.parametrize("foot", [FOOT, L_FOOT], ids=["convex", "L-shaped"])
def test_collision_verdict_agrees_with_dense_brute_force(foot):
    rng = np.random.default_rng(7)
    clipped = agree = 0
    for path in _motions(rng, foot, 150):
        truth = _truth(WORLD, foot, _dense(path))
        if -1e-9 < truth < 1e-4:
            continue  # a graze closer than the dense sampling can tell
        v = validate_se2_path(WORLD, foot, path)
        assert v.valid == (truth > 0), (path.tolist(), truth, v.details)
        agree += 1
        # Ends free, middle colliding: caught between the two waypoints.
        clipped += truth < 0
    assert agree > 120 and clipped > 10


def test_a_corner_clipped_between_two_samples_is_caught():
    # A square slides past the box so that its top edge crosses the box's lower-right corner for ~12 cm
    # of a 2 m run (x from 2.18 m): samples 0.5 m apart miss it, the dense truth and the swept check do not.
    world = PolygonWorld((0, 0, 4, 2), (box_obstacle((2.0, 1.5), (0.4, 0.4)),))
    sq = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    path = np.array([[1.0, 1.0, 0.0], [3.0, 1.338, 0.0]])
    assert _truth(world, sq, _dense(path)) < 0
    assert validate_se2_path(world, sq, path, eps_m=0.6, continuous=False).valid  # the naive check misses it
    v = validate_se2_path(world, sq, path)
    assert not v.valid and v.details["segment"] == 0 and v.details["contact"] == "obstacle[0]"
    # the reported pose is the first contact: the square's top (y + 0.1) reaches the box's bottom (1.3 m)
    x = v.details["pose"][0]
    assert abs(x - (1.0 + 0.2 / 0.338 * 2.0)) < 1e-3 and v.min_clearance_m <= 0


@pytest.mark.parametrize("foot", [FOOT, L_FOOT], ids=["convex", "L-shaped"])
def test_clearance_agrees_with_a_dense_sample_to_its_tolerance(foot):
    rng = np.random.default_rng(11)
    checked = 0
    for path in _motions(rng, foot, 60):
        dense = _dense(path)
        truth = _truth(WORLD, foot, dense)
        if truth <= 1e-4:
            continue
        v = validate_se2_path(WORLD, foot, path)
        assert v.valid
        # The dense minimum overestimates the true one by at most half a sample's motion.
        L = np.hypot(*(path[1, :2] - path[0, :2])) + np.max(np.hypot(*foot.T)) * abs(
            (path[1, 2] - path[0, 2] + math.pi) % (2 * math.pi) - math.pi)
        slack = L / (N_DENSE - 1) / 2
        # The true minimum lies in [truth - slack, truth]; the validator's is a distance at an instant of the
        # motion (so not below the true one) within its tolerance of it; its bound is not above it.
        assert truth - slack - 1e-7 <= v.min_clearance_m <= truth + MOBILE_CLEARANCE_TOL_M + 1e-7
        assert v.min_clearance_bound_m <= truth + 1e-7
        assert v.min_clearance_m - v.min_clearance_bound_m <= MOBILE_CLEARANCE_TOL_M + 1e-9
        checked += 1
    assert checked > 30


def test_a_long_staircase_is_settled_by_few_queries_and_its_clearance_is_exact():
    # 4-connected staircase with turns in place at every vertex (like a wavefront path) along a wall.
    world = PolygonWorld((0, 0, 12, 3), (box_obstacle((6.0, 2.6), (12.0, 0.8)),))
    sq = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    pts = [(0.5 + 0.5 * k, 0.5 + 0.5 * ((k // 2) % 2)) for k in range(22)]
    path = []
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        h = math.atan2(b[1] - a[1], b[0] - a[0])
        path += [(a[0], a[1], h), (b[0], b[1], h)]
    path = np.array(path)
    v = validate_se2_path(world, sq, path)
    truth = _truth(world, sq, _dense(path, 401))
    assert v.valid and abs(v.min_clearance_m - truth) <= MOBILE_CLEARANCE_TOL_M + 2e-3
    assert v.min_clearance_bound_m <= truth + 1e-7
    # Sampling 1 cm apart would take > 1000 poses; the hull bounds settle the runs far from the edge unsplit.
    assert v.details["evaluations"] < 500
