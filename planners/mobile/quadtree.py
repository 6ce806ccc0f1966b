"""Adaptive (quadtree) cell decomposition: split mixed squares until they are free, full or tiny.

A leaf is free only if it does not touch the grown obstacles at all, so every free leaf is a convex,
entirely free cell; mixed leaves at the minimum size count as occupied (the method is conservative
and incomplete below that size). Free leaves sharing an edge segment are joined by it.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, box

from .cells import Portal, path_through_cells


def quadtree_leaves(free: Polygon | MultiPolygon, bounds: tuple[float, float, float, float], min_size: float
                    ) -> np.ndarray:
    """(L, 4) free leaves as (xmin, ymin, xmax, ymax)."""
    shapely.prepare(free)
    x0, y0, x1, y1 = bounds
    side = max(x1 - x0, y1 - y0)
    todo = np.array([[x0, y0, x0 + side, y0 + side]])
    leaves = []
    while len(todo):
        boxes = shapely.box(todo[:, 0], todo[:, 1], todo[:, 2], todo[:, 3])
        inside = shapely.covers(free, boxes)
        touch = shapely.intersects(free, boxes) & ~shapely.touches(free, boxes)
        leaves.append(todo[inside])
        split = todo[touch & ~inside & ((todo[:, 2] - todo[:, 0]) > 2 * min_size - 1e-12)]
        if len(split) == 0:
            break
        cx, cy = 0.5 * (split[:, 0] + split[:, 2]), 0.5 * (split[:, 1] + split[:, 3])
        todo = np.vstack([np.column_stack([split[:, 0], split[:, 1], cx, cy]),
                          np.column_stack([cx, split[:, 1], split[:, 2], cy]),
                          np.column_stack([split[:, 0], cy, cx, split[:, 3]]),
                          np.column_stack([cx, cy, split[:, 2], split[:, 3]])])
    return np.vstack(leaves) if leaves else np.zeros((0, 4))


def _portals(leaves: np.ndarray) -> list[Portal]:
    a = leaves
    i, j = np.triu_indices(len(a), 1)
    out = []
    # vertical shared sides: a.xmax == b.xmin or a.xmin == b.xmax with overlapping y ranges
    for xa, xb in ((2, 0), (0, 2)):
        m = np.abs(a[i, xa] - a[j, xb]) < 1e-9
        lo, hi = np.maximum(a[i, 1], a[j, 1]), np.minimum(a[i, 3], a[j, 3])
        for k in np.flatnonzero(m & (hi - lo > 1e-9)):
            x = a[i[k], xa]
            out.append(Portal(int(i[k]), int(j[k]), np.array([x, lo[k]]), np.array([x, hi[k]])))
    for ya, yb in ((3, 1), (1, 3)):
        m = np.abs(a[i, ya] - a[j, yb]) < 1e-9
        lo, hi = np.maximum(a[i, 0], a[j, 0]), np.minimum(a[i, 2], a[j, 2])
        for k in np.flatnonzero(m & (hi - lo > 1e-9)):
            y = a[i[k], ya]
            out.append(Portal(int(i[k]), int(j[k]), np.array([lo[k], y]), np.array([hi[k], y])))
    return out


def plan_quadtree(free: Polygon | MultiPolygon, bounds, start: np.ndarray, goal: np.ndarray, min_size: float
                  ) -> tuple[np.ndarray | None, dict]:
    leaves = quadtree_leaves(free, bounds, min_size)
    cells = [box(*b) for b in leaves]
    path, stats = path_through_cells(cells, _portals(leaves), start, goal)
    return path, {**stats, "min_cell_m": min_size}
