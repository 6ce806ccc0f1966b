"""Paths through a decomposition of the free region into convex cells joined by portals.

Any segment between two points of one convex cell is free, so the graph's nodes are the portal
midpoints (plus start and goal) and its edges join every pair of nodes on the boundary of the same
cell. Used by the trapezoidal and quadtree decompositions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from .graphs import shortest_path


@dataclass(frozen=True)
class Portal:
    """The shared boundary of cells ``a`` and ``b``: a segment from ``p0`` to ``p1`` (m)."""

    a: int
    b: int
    p0: np.ndarray
    p1: np.ndarray

    @property
    def midpoint(self) -> np.ndarray:
        return 0.5 * (self.p0 + self.p1)


def locate(cells: list[Polygon], p: np.ndarray) -> int | None:
    """Index of a cell containing point p (closed), or None."""
    hit = shapely.intersects_xy(np.asarray(cells, dtype=object), p[0], p[1])
    idx = np.flatnonzero(hit)
    return int(idx[0]) if idx.size else None


def path_through_cells(cells: list[Polygon], portals: list[Portal], start: np.ndarray, goal: np.ndarray
                       ) -> tuple[np.ndarray | None, dict]:
    """Shortest portal-midpoint path (K, 2) from start to goal through the convex cells, or None."""
    start, goal = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    cs, cg = locate(cells, start), locate(cells, goal)
    stats = {"cells": len(cells), "portals": len(portals)}
    if cs is None or cg is None:
        return None, {**stats, "reason": "start or goal is not inside a free cell"}
    nodes = [start, goal] + [pt.midpoint for pt in portals]
    members: dict[int, list[int]] = {}
    for k, pt in enumerate(portals):
        members.setdefault(pt.a, []).append(k + 2)
        members.setdefault(pt.b, []).append(k + 2)
    members.setdefault(cs, []).append(0)
    members.setdefault(cg, []).append(1)
    edges = []
    pairs: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for ids in members.values():
        ids = np.unique(ids)
        if len(ids) not in pairs:
            pairs[len(ids)] = np.triu_indices(len(ids), 1)
        i, j = pairs[len(ids)]
        edges.append(np.column_stack([ids[i], ids[j]]))
    e = np.vstack(edges) if edges else np.zeros((0, 2), int)
    idx, length = shortest_path(np.array(nodes), e, 0, 1)
    if idx is None:
        return None, {**stats, "reason": "goal cell not connected to start cell"}
    return np.array(nodes)[idx], {**stats, "graph_length_m": length}
