"""Visibility graph (full or reduced to supporting/separating tangents) and its shortest path.

Nodes are the vertices of the free region of the reference point (obstacles grown by the footprint
radius, mitred corners) plus start and goal. The reduced graph keeps only edges whose endpoints are
convex obstacle corners and whose line is tangent to the boundary at both ends (Latombe §4.1); every
Euclidean shortest path lies in it, so both graphs give the same length.
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from .graphs import free_segments, shortest_path


def _rings(free: Polygon | MultiPolygon) -> list[np.ndarray]:
    polys = free.geoms if isinstance(free, MultiPolygon) else [free]
    out = []
    for p in polys:
        p = orient(p, 1.0)  # free space on the left of every ring
        for ring in [p.exterior, *p.interiors]:
            c = np.asarray(ring.coords)[:-1]
            if len(c) >= 3:
                out.append(c)
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def visibility_graph(free: Polygon | MultiPolygon, start: np.ndarray, goal: np.ndarray, reduced: bool = True
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (N, 2) — index 0 start, 1 goal — and free edges (E, 2) of the (reduced) visibility graph."""
    rings = _rings(free)
    verts = [np.asarray(start, float)[None, :2], np.asarray(goal, float)[None, :2]]
    prev, nxt, corner = [np.full((2, 2), np.nan)], [np.full((2, 2), np.nan)], [np.array([True, True])]
    for c in rings:
        p, q = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
        verts.append(c)
        prev.append(p)
        nxt.append(q)
        # Right turn with free space on the left = a convex obstacle corner poking into free space.
        corner.append(_cross(c - p, q - c) < -1e-12)
    nodes, prev, nxt, corner = (np.vstack(verts), np.vstack(prev), np.vstack(nxt), np.concatenate(corner))
    n = len(nodes)
    i, j = np.triu_indices(n, 1)
    keep = np.ones(len(i), bool)
    if reduced:
        keep = corner[i] & corner[j]
        for a, b in ((i, j), (j, i)):
            d = nodes[b] - nodes[a]
            s1 = _cross(d, prev[a] - nodes[a])
            s2 = _cross(d, nxt[a] - nodes[a])
            tangent = (s1 * s2 >= -1e-12) | (a < 2)
            keep &= tangent
    i, j = i[keep], j[keep]
    ok = free_segments(free, nodes[i], nodes[j])
    return nodes, np.column_stack([i[ok], j[ok]])


def plan_visibility(free: Polygon | MultiPolygon, start: np.ndarray, goal: np.ndarray, reduced: bool = True
                    ) -> tuple[np.ndarray | None, dict]:
    """Shortest point path (K, 2) through the visibility graph, or None; stats with graph sizes."""
    nodes, edges = visibility_graph(free, start, goal, reduced)
    idx, length = shortest_path(nodes, edges, 0, 1)
    stats = {"nodes": len(nodes), "edges": len(edges), "graph_length_m": length}
    return (None if idx is None else nodes[idx]), stats
