"""The FCL validator of SE2 motions for a footprint.

Truths: shapely polygon overlap of the placed footprint (per pose, independent of FCL), and motions
built by hand whose waypoints are free while the motion between them is not (a rotation in place next
to a post, a translation across a thin wall).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from motionkit.planners.mobile import FootprintChecker, PolygonWorld, box_obstacle, validate_se2_path
from shapely.geometry import Polygon

BAR = np.array([[-1.0, -0.05], [1.0, -0.05], [1.0, 0.05], [-1.0, 0.05]])


def _placed(footprint: np.ndarray, pose: np.ndarray) -> Polygon:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return Polygon(footprint @ np.array([[c, s], [-s, c]]) + pose[:2])


def test_fcl_pose_check_agrees_with_shapely_overlap():
    L = Polygon([(0, 0), (0.6, 0), (0.6, 0.2), (0.2, 0.2), (0.2, 0.5), (0, 0.5)])  # non-convex footprint
    foot = np.asarray(L.exterior.coords)[:-1] - [0.2, 0.2]
    world = PolygonWorld((0, 0, 6, 6), (box_obstacle((2, 2), (1, 0.6), 0.5), Polygon([(4, 4), (5, 4), (4.5, 5.2)]),
                                        box_obstacle((4, 1.5), (0.05, 2.0))))
    chk = FootprintChecker(world, foot)
    rng = np.random.default_rng(0)
    poses = rng.uniform([0, 0, -math.pi], [6, 6, math.pi], size=(400, 3))
    truth = []
    for p in poses:
        fp = _placed(foot, p)
        d = min(fp.distance(world.obstacle_union), fp.distance(shapely.box(*world.bounds).exterior))
        inside = shapely.box(*world.bounds).contains(fp)
        truth.append((not inside) or fp.intersects(world.obstacle_union) or d < 0)
        # skip poses that graze the boundary within 1e-6 m: either answer is right there
        if 0 < d < 1e-6:
            truth[-1] = None
    got = chk.in_collision(poses)
    mask = np.array([t is not None for t in truth])
    np.testing.assert_array_equal(got[mask], np.array([bool(t) for t in truth])[mask])
    assert 40 < got.sum() < 360


def test_rotation_in_place_next_to_a_post_is_caught():
    world = PolygonWorld((-3, -3, 3, 3), (box_obstacle((0.6, 0.6), (0.1, 0.1)),))
    path = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.5]])  # both ends free, the sweep hits the post at 45°
    chk = FootprintChecker(world, BAR)
    assert not chk.in_collision(path).any()
    v = validate_se2_path(world, BAR, path)
    assert not v.valid and v.details["contact"] == "obstacle[0]"
    assert 0.6 < v.details["pose"][2] < 0.95  # the bar reaches the post around 45°
    # the rotation the other way round misses the post
    assert validate_se2_path(world, BAR, np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.5]])).valid


def test_thin_wall_between_two_samples_is_caught_only_by_the_swept_check():
    world = PolygonWorld((0, 0, 6, 2), (box_obstacle((3.0, 1.0), (0.002, 1.99)),))
    small = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    path = np.array([[1.0, 1.0, 0.0], [5.3, 1.0, 0.0]])  # samples at x = 1, 1.61, 2.23, 2.84, 3.46, ...
    naive = validate_se2_path(world, small, path, eps_m=0.7, continuous=False)
    assert naive.valid  # sampled every 0.61 m, the 2 mm wall at x = 3 is never touched
    full = validate_se2_path(world, small, path, eps_m=0.7, continuous=True)
    assert not full.valid and full.details["segment"] == 0
    assert not validate_se2_path(world, small, path).valid  # default: 1 cm sampling


def test_map_edges_count_and_clearance_is_the_gap():
    world = PolygonWorld((0, 0, 4, 4), ())
    sq = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    v = validate_se2_path(world, sq, np.array([[1.0, 1.0, 0.0], [1.0, 3.0, 0.0]]))
    assert v.valid and abs(v.min_clearance_m - 0.9) < 1e-6
    v = validate_se2_path(world, sq, np.array([[1.0, 1.0, 0.0], [-0.5, 1.0, 0.0]]))
    assert not v.valid and v.details["contact"] == "edge[xmin]"
