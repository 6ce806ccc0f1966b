"""Exact cell decomposition into trapezoids by vertical lines through every vertex (slab form).

Vertical lines through all vertices of the free region cut it into slabs; inside a slab no vertex lies
in the open interior, so every connected piece is a trapezoid (convex). Pieces of neighbouring slabs
that share a vertical segment of positive length are joined by that segment (a portal).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..budget import Deadline
from .cells import Portal, path_through_cells


def _segments(free: Polygon | MultiPolygon) -> np.ndarray:
    polys = free.geoms if isinstance(free, MultiPolygon) else [free]
    segs = []
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            c = np.asarray(ring.coords)
            segs.append(np.hstack([c[:-1], c[1:]]))
    s = np.vstack(segs)
    # left-to-right orientation; vertical segments never span a slab and are dropped
    flip = s[:, 0] > s[:, 2]
    s[flip] = s[flip][:, [2, 3, 0, 1]]
    return s[s[:, 2] - s[:, 0] > 1e-12]


def trapezoidal_cells(free: Polygon | MultiPolygon, deadline: Deadline | None = None
                      ) -> tuple[list[Polygon], list[Portal]]:
    """Convex cells (trapezoids, possibly triangles) and portals of the vertical decomposition of ``free``;
    ``deadline`` is checked once per slab (a map of 10⁴ vertices has 10⁴ slabs)."""
    xs = np.unique(np.round(shapely.get_coordinates(free)[:, 0], 12))
    segs = _segments(free)
    shapely.prepare(free)
    cells: list[Polygon] = []
    slab_of: list[int] = []
    spans = []
    for k in range(len(xs) - 1):
        if deadline is not None and k % 64 == 0:
            deadline.check("the trapezoidal decomposition")
        xa, xb = xs[k], xs[k + 1]
        xm = 0.5 * (xa + xb)
        sk = segs[(segs[:, 0] <= xa + 1e-9) & (segs[:, 2] >= xb - 1e-9)]
        if len(sk) < 2:
            continue
        slope = (sk[:, 3] - sk[:, 1]) / (sk[:, 2] - sk[:, 0])
        ya, yb, ym = (sk[:, 1] + slope * (x - sk[:, 0]) for x in (xa, xb, xm))
        order = np.argsort(ym)
        ya, yb, ym = ya[order], yb[order], ym[order]
        mids = 0.5 * (ym[:-1] + ym[1:])
        inside = shapely.contains_xy(free, np.full(len(mids), xm), mids)
        for i in np.flatnonzero(inside):
            pts = [(xa, ya[i]), (xb, yb[i]), (xb, yb[i + 1]), (xa, ya[i + 1])]
            cells.append(Polygon(pts))
            slab_of.append(k)
            spans.append(((ya[i], ya[i + 1]), (yb[i], yb[i + 1])))
    slab_of_a = np.array(slab_of)
    portals: list[Portal] = []
    for k in range(len(xs) - 2):
        if deadline is not None and k % 64 == 0:
            deadline.check("the trapezoidal portals")
        lefts = np.flatnonzero(slab_of_a == k)
        rights = np.flatnonzero(slab_of_a == k + 1)
        for i in lefts:
            ri = spans[i][1]
            for j in rights:
                lj = spans[j][0]
                lo, hi = max(ri[0], lj[0]), min(ri[1], lj[1])
                if hi - lo > 1e-9:
                    x = xs[k + 1]
                    portals.append(Portal(int(i), int(j), np.array([x, lo]), np.array([x, hi])))
    return cells, portals


def plan_trapezoidal(free: Polygon | MultiPolygon, start: np.ndarray, goal: np.ndarray,
                     deadline: Deadline | None = None) -> tuple[np.ndarray | None, dict]:
    cells, portals = trapezoidal_cells(free, deadline)
    return path_through_cells(cells, portals, start, goal)
