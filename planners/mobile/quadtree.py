"""Adaptive (quadtree) cell decomposition: split mixed squares until they are free, full or tiny.

A leaf is free only if it does not touch the grown obstacles at all, so every free leaf is a convex,
entirely free cell; mixed leaves at the minimum size count as occupied (the method is conservative
and incomplete below that size). Free leaves sharing an edge segment are joined by it.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..budget import Deadline
from .cells import Portal, path_through_cells


def quadtree_leaves(free: Polygon | MultiPolygon, bounds: tuple[float, float, float, float], min_size: float,
                    deadline: Deadline | None = None) -> np.ndarray:
    """(L, 4) free leaves as (xmin, ymin, xmax, ymax); ``deadline`` is checked once per level."""
    shapely.prepare(free)
    x0, y0, x1, y1 = bounds
    side = max(x1 - x0, y1 - y0)
    todo = np.array([[x0, y0, x0 + side, y0 + side]])
    leaves = []
    while len(todo):
        if deadline is not None:
            deadline.check("the quadtree subdivision")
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


def _portals(leaves: np.ndarray, unit: float, origin: tuple[float, float]) -> list[Portal]:
    """Shared edges of leaves, found by matching unit edge pieces (all leaf sides are multiples of ``unit``)."""
    if len(leaves) == 0:
        return []
    q = np.rint((leaves - np.array([origin[0], origin[1], origin[0], origin[1]])) / unit).astype(np.int64)
    out = []
    big = int(q.max()) + 2
    # (axis of the shared side, index of the side on the first leaf, on the second, span columns)
    for lo_side, hi_side, span in ((2, 0, (1, 3)), (3, 1, (0, 2))):
        n = q[:, span[1]] - q[:, span[0]]
        ids = np.repeat(np.arange(len(q)), n)
        along = np.concatenate([np.arange(a, b) for a, b in zip(q[:, span[0]], q[:, span[1]], strict=True)])
        key_hi = q[ids, lo_side] * big + along   # the leaf's right (top) side pieces
        key_lo = q[ids, hi_side] * big + along   # the leaf's left (bottom) side pieces
        order = np.argsort(key_lo)
        pos = np.searchsorted(key_lo[order], key_hi)
        pos = np.minimum(pos, len(order) - 1)
        match = key_lo[order][pos] == key_hi
        a, b, u = ids[match], ids[order][pos[match]], along[match]
        pair = a * len(q) + b
        order2 = np.argsort(pair, kind="stable")
        pair, u = pair[order2], u[order2]
        uniq, first = np.unique(pair, return_index=True)
        umin = np.minimum.reduceat(u, first) * unit
        umax = (np.maximum.reduceat(u, first) + 1) * unit
        for pr, u0, u1 in zip(uniq, umin, umax, strict=True):
            i, j = int(pr // len(q)), int(pr % len(q))
            c = leaves[i, lo_side]
            if lo_side == 2:
                out.append(Portal(i, j, np.array([c, origin[1] + u0]), np.array([c, origin[1] + u1])))
            else:
                out.append(Portal(i, j, np.array([origin[0] + u0, c]), np.array([origin[0] + u1, c])))
    return out


def plan_quadtree(free: Polygon | MultiPolygon, bounds, start: np.ndarray, goal: np.ndarray, min_size: float,
                  deadline: Deadline | None = None) -> tuple[np.ndarray | None, dict]:
    leaves = quadtree_leaves(free, bounds, min_size, deadline)
    if deadline is not None:
        deadline.check("the quadtree decomposition")
    cells = list(shapely.box(leaves[:, 0], leaves[:, 1], leaves[:, 2], leaves[:, 3]))
    # every leaf side is a whole number of smallest cells: side / 2^k ≥ min_size
    side = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    unit = side / 2 ** max(0, int(np.floor(np.log2(side / min_size + 1e-9))))
    path, stats = path_through_cells(cells, _portals(leaves, unit, (bounds[0], bounds[1])), start, goal)
    return path, {**stats, "min_cell_m": min_size}
