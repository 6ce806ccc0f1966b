"""Planar worlds for mobile bases: polygon maps (shapely) and occupancy grids, convertible both ways.

World frame: x right, y up, metres. A grid stores ``occ[row, col]`` with row = y index and
col = x index; cell (0, 0) has its lower-left corner at ``origin``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.ops import unary_union

from ..cspace.minkowski import as_polygon


class WorldError(ValueError):
    """A world, grid, or query point is malformed (bad bounds, a start outside the map, ...)."""


@dataclass(frozen=True)
class PolygonWorld:
    """A rectangular map ``bounds = (xmin, ymin, xmax, ymax)`` (m) with polygonal obstacles."""

    bounds: tuple[float, float, float, float]
    obstacles: tuple[Polygon, ...] = ()

    def __post_init__(self) -> None:
        b = tuple(float(v) for v in self.bounds)
        if len(b) != 4 or not (b[2] > b[0] and b[3] > b[1]):
            raise WorldError(f"bounds must be (xmin, ymin, xmax, ymax) with max > min, got {self.bounds}")
        object.__setattr__(self, "bounds", b)
        object.__setattr__(self, "obstacles", tuple(as_polygon(o) for o in self.obstacles))

    def __getstate__(self) -> dict:
        # Derived caches kept on the world (FCL checkers, free regions, rasters: "_" keys) stay behind.
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_")}

    @cached_property
    def obstacle_union(self) -> Polygon | MultiPolygon:
        return unary_union(self.obstacles) if self.obstacles else Polygon()

    @property
    def size(self) -> float:
        """Diagonal of the map (m): a natural length scale."""
        return math.hypot(self.bounds[2] - self.bounds[0], self.bounds[3] - self.bounds[1])

    def inflated(self, radius: float) -> Polygon | MultiPolygon:
        """Obstacles grown by ``radius`` (m) with mitred corners (contains the round offset), united."""
        if radius <= 0:
            return self.obstacle_union
        return self.obstacle_union.buffer(radius, join_style="mitre", mitre_limit=2.0)

    def free_space(self, radius: float = 0.0) -> Polygon | MultiPolygon:
        """Free space of a disc of ``radius`` (m): shrunken bounds minus inflated obstacles."""
        inner = box(*self.bounds).buffer(-radius, join_style="mitre") if radius > 0 else box(*self.bounds)
        if inner.is_empty:
            raise WorldError(f"a robot of radius {radius} m does not fit in the map bounds {self.bounds}")
        return inner.difference(self.inflated(radius))

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """(N,) distance (m) from each (N, 2) point to the nearest obstacle or map edge (0 inside)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        geoms = shapely.points(pts)
        d_obs = shapely.distance(geoms, self.obstacle_union) if self.obstacles else np.full(len(pts), np.inf)
        x0, y0, x1, y1 = self.bounds
        d_edge = np.minimum.reduce([pts[:, 0] - x0, x1 - pts[:, 0], pts[:, 1] - y0, y1 - pts[:, 1]])
        return np.minimum(d_obs, np.maximum(d_edge, 0.0))


@dataclass(frozen=True)
class OccupancyGrid:
    """Boolean occupancy ``occ`` (H, W), True = occupied; square cells of ``resolution`` m."""

    occ: np.ndarray = field(repr=False)
    resolution: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        occ = np.asarray(self.occ)
        if occ.ndim != 2 or occ.size == 0:
            raise WorldError(f"an occupancy grid must be a non-empty 2-D array, got shape {occ.shape}")
        if self.resolution <= 0:
            raise WorldError(f"grid resolution must be > 0 m, got {self.resolution}")
        object.__setattr__(self, "occ", occ.astype(bool))

    @property
    def shape(self) -> tuple[int, int]:
        return self.occ.shape

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        h, w = self.occ.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + w * self.resolution, y0 + h * self.resolution)

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """(…, 2) integer (row, col) of world points (…, 2); raises ``WorldError`` outside the grid."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(int)
        h, w = self.occ.shape
        if np.any((row < 0) | (row >= h) | (col < 0) | (col >= w)):
            raise WorldError(f"point(s) {np.round(xy, 3).tolist()} lie outside the grid bounds {self.bounds}")
        return np.stack([row, col], axis=-1)

    def center_of(self, rc: np.ndarray) -> np.ndarray:
        """(…, 2) world (x, y) of cell centres given (…, 2) (row, col)."""
        rc = np.asarray(rc, dtype=float)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)


# Segments a quarter circle of the raster's grown obstacles (shapely's ``quad_segs``).
_QUAD_SEGS = 4


def grid_from_world(world: PolygonWorld, resolution: float, radius: float = 0.0) -> OccupancyGrid:
    """Rasterize conservatively: a cell is occupied if any point of it may be within ``radius`` of an
    obstacle or of the map edge. Its centre is tested against the obstacles grown by g = radius + half a
    diagonal, polygonally with ``_QUAD_SEGS`` segments a quarter circle and by g / cos(π / (4 ·
    ``_QUAD_SEGS``)), so that the polygon contains the round offset (each chord of its arcs lies at
    least g from the corner it rounds): a free cell's centre is farther than g from every obstacle.

    Only the centres inside the bounding box of a part of the grown obstacles are tested (the others
    cannot touch it), row and column coordinates are computed once per row and column."""
    x0, y0, x1, y1 = world.bounds
    w = int(math.ceil((x1 - x0) / resolution - 1e-9))
    h = int(math.ceil((y1 - y0) / resolution - 1e-9))
    xs = x0 + (np.arange(w) + 0.5) * resolution  # cell centres, as OccupancyGrid.center_of gives them
    ys = y0 + (np.arange(h) + 0.5) * resolution
    grow = (radius + resolution * math.sqrt(0.5)) / math.cos(math.pi / (4 * _QUAD_SEGS))
    occ = np.zeros((h, w), bool)
    if world.obstacles:
        g = world.obstacle_union.buffer(grow, quad_segs=_QUAD_SEGS)
        shapely.prepare(g)
        for part in getattr(g, "geoms", [g]):
            bx0, by0, bx1, by1 = part.bounds
            c0, c1 = np.searchsorted(xs, bx0, "left"), np.searchsorted(xs, bx1, "right")
            r0, r1 = np.searchsorted(ys, by0, "left"), np.searchsorted(ys, by1, "right")
            if c0 < c1 and r0 < r1:  # inside or on the boundary, by the prepared point locator
                occ[r0:r1, c0:c1] |= shapely.intersects_xy(g, xs[None, c0:c1], ys[r0:r1, None])
    if radius > 0:
        edge = np.minimum(np.minimum(ys - y0, y1 - ys)[:, None], np.minimum(xs - x0, x1 - xs)[None, :])
        occ |= edge < radius + 0.5 * resolution
    return OccupancyGrid(occ, resolution, (x0, y0))


# Polygon worlds of the grids seen, by their cells, cell size and origin (a map is converted once per
# process: ``compare --repeat`` and the planners of a problem file share it, and so the FCL checker and
# free regions kept on the world). The world is immutable, so sharing it is safe.
_GRID_WORLDS: dict[tuple, PolygonWorld] = {}


def world_from_grid(grid: OccupancyGrid) -> PolygonWorld:
    """Polygon world whose obstacles are the occupied cells (row runs merged, then united); cached per map."""
    key = (grid.occ.shape, grid.occ.tobytes(), float(grid.resolution), tuple(map(float, grid.origin)))
    hit = _GRID_WORLDS.get(key)
    if hit is None:
        if len(_GRID_WORLDS) >= 32:
            _GRID_WORLDS.clear()
        hit = _GRID_WORLDS[key] = _world_from_grid(grid)
    return hit


def _world_from_grid(grid: OccupancyGrid) -> PolygonWorld:
    occ = grid.occ
    h, w = occ.shape
    padded = np.zeros((h, w + 2), np.int8)
    padded[:, 1:-1] = occ
    d = np.diff(padded, axis=1)
    r_start, c_start = np.nonzero(d == 1)
    _, c_end = np.nonzero(d == -1)
    res, (x0, y0) = grid.resolution, grid.origin
    boxes = shapely.box(x0 + c_start * res, y0 + r_start * res, x0 + c_end * res, y0 + (r_start + 1) * res)
    if len(boxes) == 0:
        return PolygonWorld(grid.bounds, ())
    merged = unary_union(boxes)
    polys = list(merged.geoms) if isinstance(merged, MultiPolygon) else [merged]
    return PolygonWorld(grid.bounds, tuple(shapely.normalize(p.simplify(0.0)) for p in polys))


def box_obstacle(center: tuple[float, float], size: tuple[float, float], yaw: float = 0.0) -> Polygon:
    """A rectangle of full side lengths ``size`` (m) centred at ``center``, rotated by ``yaw`` (rad)."""
    hx, hy = size[0] / 2, size[1] / 2
    p = box(-hx, -hy, hx, hy)
    p = shapely.affinity.rotate(p, yaw, origin=(0, 0), use_radians=True)
    return shapely.affinity.translate(p, center[0], center[1])


def disc_obstacle(center: tuple[float, float], radius: float, segments: int = 16) -> Polygon:
    """A regular polygon with ``segments`` vertices inscribed in a circle of ``radius`` m."""
    ang = 2 * math.pi * np.arange(segments) / segments
    return Polygon(np.column_stack([center[0] + radius * np.cos(ang), center[1] + radius * np.sin(ang)]))
