"""Approximate cell decomposition on a uniform grid: a cell is free only if it is entirely free.

Cells are tested exactly against the free region (shapely, vectorized), joined 8-connected (a diagonal
step crosses only the two cells' shared corner), and searched with Dijkstra; the path runs through
cell centres.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..budget import Deadline


def free_cells(free: Polygon | MultiPolygon, bounds, cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H, W) bool free mask and the cell-centre coordinate axes xs (W,), ys (H,)."""
    x0, y0, x1, y1 = bounds
    xs = np.arange(x0, x1 - 1e-12, cell) + cell / 2
    ys = np.arange(y0, y1 - 1e-12, cell) + cell / 2
    X, Y = np.meshgrid(xs, ys)
    boxes = shapely.box(X - cell / 2, Y - cell / 2, X + cell / 2, Y + cell / 2)
    shapely.prepare(free)
    return shapely.covers(free, boxes), xs, ys


def plan_grid_cells(free: Polygon | MultiPolygon, bounds, start: np.ndarray, goal: np.ndarray, cell: float,
                    deadline: Deadline | None = None) -> tuple[np.ndarray | None, dict]:
    """Dijkstra through the entirely free cells; ``deadline`` is checked between the stages."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    mask, xs, ys = free_cells(free, bounds, cell)
    if deadline is not None:
        deadline.check("the grid-cell classification")
    h, w = mask.shape
    x0, y0 = bounds[0], bounds[1]
    rc = lambda p: (int((p[1] - y0) // cell), int((p[0] - x0) // cell))  # noqa: E731
    (rs, cs), (rg, cg) = rc(start), rc(goal)
    stats = {"cells": int(mask.size), "free_cells": int(mask.sum()), "cell_m": cell}
    if not (0 <= rs < h and 0 <= cs < w and mask[rs, cs] and 0 <= rg < h and 0 <= cg < w and mask[rg, cg]):
        return None, {**stats, "reason": "start or goal cell is not entirely free at this cell size"}
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, wts = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = idx[0:h - dr, max(0, -dc):w - max(0, dc)]
        b = idx[dr:h, max(0, dc):w - max(0, -dc)]
        ok = mask.ravel()[a.ravel()] & mask.ravel()[b.ravel()]
        rows.append(a.ravel()[ok])
        cols.append(b.ravel()[ok])
        wts.append(np.full(ok.sum(), cell * np.hypot(dr, dc)))
    r, c, wt = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
    g = coo_matrix((np.concatenate([wt, wt]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                   shape=(h * w, h * w)).tocsr()
    s, t = idx[rs, cs], idx[rg, cg]
    if deadline is not None:
        deadline.check("the grid-cell graph")
    dist, pred = dijkstra(g, indices=s, return_predecessors=True)
    if not np.isfinite(dist[t]):
        return None, {**stats, "reason": "goal cell not connected to start cell"}
    seq = [t]
    while seq[-1] != s:
        seq.append(int(pred[seq[-1]]))
    seq = np.array(seq[::-1])
    centres = np.column_stack([xs[seq % w], ys[seq // w]])
    return np.vstack([np.asarray(start, float)[:2], centres, np.asarray(goal, float)[:2]]), \
        {**stats, "graph_length_m": float(dist[t])}
