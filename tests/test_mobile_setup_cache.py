"""Set-up shared between planners and runs of one map: the grid-to-polygon conversion, the free region,
the raster and the FCL checker are computed once, give the same answers as fresh ones, and stay out of
pickles (process workers)."""

from __future__ import annotations

import pickle
import threading

import numpy as np
import shapely
from motionkit.planners.mobile import MobilePlanProblem, OccupancyGrid, validate_se2_path, world_from_grid
from motionkit.planners.mobile import world as mobile_world
from motionkit.planners.mobile.common import free_region
from motionkit.planners.mobile.registered import mobile_planner
from motionkit.planners.mobile.validate import checker_for

FOOT = np.array([[-0.2, -0.15], [0.2, -0.15], [0.2, 0.15], [-0.2, 0.15]])


def _grid(k: int = 0) -> OccupancyGrid:
    occ = np.zeros((12, 16), bool)
    occ[3:9, 5] = True
    occ[2, 8:14] = True
    occ[10, k] = True
    return OccupancyGrid(occ, 0.5)


def test_a_map_is_converted_once_and_like_a_fresh_conversion():
    a, b = world_from_grid(_grid()), world_from_grid(_grid())
    assert a is b
    fresh = mobile_world._world_from_grid(_grid())
    assert shapely.equals(a.obstacle_union, fresh.obstacle_union) and a.bounds == fresh.bounds
    # a different map (one more cell) is another world
    other = world_from_grid(_grid(3))
    assert other is not a and not shapely.equals(other.obstacle_union, a.obstacle_union)


def test_shared_set_up_gives_the_answers_of_a_fresh_one_and_stays_out_of_pickles():
    world = world_from_grid(_grid())
    prob = MobilePlanProblem(world, (0.5, 0.5, 0.0), (7.5, 5.5, 0.0), FOOT, grid=_grid())
    r1 = mobile_planner("mobile.wavefront").solve(prob, {"connectivity": 8})
    assert free_region(prob) is free_region(prob)
    r2 = mobile_planner("mobile.wavefront").solve(prob, {"connectivity": 8})
    np.testing.assert_array_equal(r1.solution["path"], r2.solution["path"])
    assert r1.validation.min_clearance_m == r2.validation.min_clearance_m
    copy = pickle.loads(pickle.dumps(prob))
    assert not [k for k in vars(copy.world) if k.startswith("_")]
    v = validate_se2_path(copy.world, FOOT, r1.solution["path"])
    assert v.valid and v.min_clearance_m == r1.validation.min_clearance_m
    # the truth: shapely's distance at the waypoints is never below the certified bound
    assert r1.validation.min_clearance_bound_m <= min(
        shapely.Polygon(FOOT @ np.array([[np.cos(p[2]), np.sin(p[2])], [-np.sin(p[2]), np.cos(p[2])]]) + p[:2])
        .distance(world.obstacle_union) for p in r1.solution["path"]) + 1e-9


def test_each_thread_gets_its_own_checker():
    world = world_from_grid(_grid())
    here = checker_for(world, FOOT)
    assert checker_for(world, FOOT) is here
    seen = []
    t = threading.Thread(target=lambda: seen.append(checker_for(world, FOOT)))
    t.start()
    t.join()
    assert seen[0] is not here
