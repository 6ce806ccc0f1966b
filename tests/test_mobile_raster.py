"""The grid planners' raster of a polygon world (``grid_from_world``) against its definition.

Truth: shapely distances, cell by cell. The raster tests each cell's centre against the obstacles
grown by g = radius + half a cell diagonal, polygonally (4 segments a quarter circle, by g / cos(pi/16)
so that the polygon contains the round offset): so a free cell's centre is farther than g from every
obstacle (no point of the cell within the radius), and an occupied cell's centre within g / cos(pi/16).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from motionkit.planners.mobile import OccupancyGrid, PolygonWorld, box_obstacle, disc_obstacle, world_from_grid
from motionkit.planners.mobile.world import grid_from_world


def _world(rng: np.random.Generator, kind: str) -> PolygonWorld:
    if kind == "grid":
        return world_from_grid(OccupancyGrid(rng.random((16, 20)) < 0.15, 0.5))
    obs = [box_obstacle(tuple(rng.uniform(0, 10, 2)), tuple(rng.uniform(0.1, 2, 2)), rng.uniform(0, 3))
           for _ in range(5)]
    return PolygonWorld((0, 0, 10, 8), (*obs, disc_obstacle(tuple(rng.uniform(0, 10, 2)), 0.6)))


@pytest.mark.parametrize("kind", ["grid", "polygons"])
@pytest.mark.parametrize("radius", [0.0, 0.27])
def test_the_raster_is_conservative_and_no_coarser_than_its_growth(kind, radius):
    rng = np.random.default_rng(4)
    for _ in range(4):
        world = _world(rng, kind)
        res = 0.25
        grid = grid_from_world(world, res, radius)
        h, w = grid.shape
        rows, cols = np.mgrid[0:h, 0:w]
        x0, y0 = grid.origin
        cells = shapely.box(x0 + cols * res, y0 + rows * res, x0 + (cols + 1) * res, y0 + (rows + 1) * res)
        centres = shapely.points(grid.center_of(np.stack([rows, cols], axis=-1)))
        d_cell = shapely.distance(cells, world.obstacle_union)
        d_centre = shapely.distance(centres, world.obstacle_union)
        free = ~grid.occ
        g = radius + res * math.sqrt(0.5)
        assert np.all(d_centre[free] > g)
        assert np.all(d_cell[free] > radius)
        x, y = shapely.get_coordinates(centres.ravel()).T
        edge = np.minimum.reduce([x - world.bounds[0], world.bounds[2] - x, y - world.bounds[1],
                                  world.bounds[3] - y]).reshape(h, w)
        if radius > 0:
            assert np.all(edge[free] >= radius + 0.5 * res)
        by_obstacle = grid.occ & ~(edge < radius + 0.5 * res)
        assert np.all(d_centre[by_obstacle] <= g / math.cos(math.pi / 16) + 1e-12)
        assert 0.02 < grid.occ.mean() < 0.9


@pytest.mark.parametrize("kind", ["grid", "polygons"])
def test_testing_only_the_centres_near_each_grown_part_misses_none(kind):
    # every centre against the whole grown obstacle set, as the raster once did, for maps whose
    # grown parts and bounding boxes overlap, touch the map edge or leave it
    rng = np.random.default_rng(9)
    for _ in range(6):
        world = _world(rng, kind)
        for res, radius in ((0.3, 0.27), (0.1, 0.0), (0.17, 0.6)):
            grid = grid_from_world(world, res, radius)
            h, w = grid.shape
            rows, cols = np.mgrid[0:h, 0:w]
            c = grid.center_of(np.stack([rows, cols], axis=-1))
            g = world.obstacle_union.buffer((radius + res * math.sqrt(0.5)) / math.cos(math.pi / 16), quad_segs=4)
            every = shapely.intersects_xy(g, c[..., 0], c[..., 1])
            x0, y0, x1, y1 = world.bounds
            edge = np.minimum.reduce([c[..., 0] - x0, x1 - c[..., 0], c[..., 1] - y0, y1 - c[..., 1]])
            if radius > 0:
                every |= edge < radius + 0.5 * res
            np.testing.assert_array_equal(grid.occ, every)
