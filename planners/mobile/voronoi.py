"""Generalized Voronoi roadmap (maximum clearance) from a point-sampled boundary.

The boundary of the free region is sampled every ``spacing`` m and each sample is labelled with its
ring and its index along the ring. Ridges of the point Voronoi diagram (scipy.spatial.Voronoi) whose
two samples lie on different rings, or far apart on the same ring (so the branches into room corners
and U-shapes of one wall survive), and whose ends lie in the free region approximate the generalized
Voronoi diagram (the medial axis of the free region) and form the roadmap; ridges of neighbouring
samples on one edge are dropped. Start and goal join it at the nearest
roadmap vertex they can see.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from .graphs import free_segments, shortest_path


def _ring_samples(free: Polygon | MultiPolygon, spacing: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    polys = free.geoms if isinstance(free, MultiPolygon) else [free]
    pts, lab, pos, count = [], [], [], []
    k = 0
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            n = max(8, int(np.ceil(ring.length / spacing)))
            d = np.linspace(0, ring.length, n, endpoint=False)
            xy = shapely.get_coordinates(shapely.line_interpolate_point(ring, d))
            pts.append(xy)
            lab.append(np.full(len(xy), k))
            pos.append(np.arange(len(xy)))
            count.append(np.full(len(xy), len(xy)))
            k += 1
    return np.vstack(pts), np.concatenate(lab), np.concatenate(pos), np.concatenate(count)


def voronoi_roadmap(free: Polygon | MultiPolygon, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Roadmap vertices (V, 2) and edges (E, 2) of the approximate generalized Voronoi diagram."""
    from scipy.spatial import Voronoi

    pts, lab, pos, count = _ring_samples(free, spacing)
    vor = Voronoi(pts)
    rp = vor.ridge_points
    rv = np.array([r if len(r) == 2 else [-1, -1] for r in vor.ridge_vertices])
    gap = np.abs(pos[rp[:, 0]] - pos[rp[:, 1]])
    gap = np.minimum(gap, count[rp[:, 0]] - gap)
    keep = ((lab[rp[:, 0]] != lab[rp[:, 1]]) | (gap > 2)) & np.all(rv >= 0, axis=1)
    rv = rv[keep]
    verts = vor.vertices
    inside = shapely.intersects_xy(free, verts[:, 0], verts[:, 1])
    rv = rv[inside[rv[:, 0]] & inside[rv[:, 1]]]
    rv = rv[free_segments(free, verts[rv[:, 0]], verts[rv[:, 1]])]
    used, inv = np.unique(rv.ravel(), return_inverse=True)
    return verts[used], inv.reshape(-1, 2)


def _attach(free, nodes: np.ndarray, p: np.ndarray) -> int | None:
    """The nearest roadmap vertex with a free straight segment to p (tried nearest first, in batches)."""
    if len(nodes) == 0:
        return None
    order = np.argsort(np.linalg.norm(nodes - p, axis=1))
    for lo in range(0, len(order), 64):
        idx = order[lo:lo + 64]
        ok = free_segments(free, np.repeat(p[None], len(idx), axis=0), nodes[idx])
        if ok.any():
            return int(idx[np.argmax(ok)])
    return None


def plan_voronoi(free: Polygon | MultiPolygon, start: np.ndarray, goal: np.ndarray, spacing: float
                 ) -> tuple[np.ndarray | None, dict]:
    """Point path (K, 2) start → roadmap → goal, or None; stats with roadmap size."""
    nodes, edges = voronoi_roadmap(free, spacing)
    s, g = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    a, b = _attach(free, nodes, s), _attach(free, nodes, g)
    stats = {"roadmap_vertices": len(nodes), "roadmap_edges": len(edges)}
    if a is None or b is None:
        return None, {**stats, "reason": "start or goal cannot see the roadmap"}
    idx, _ = shortest_path(nodes, edges, a, b)
    if idx is None:
        return None, {**stats, "reason": "start and goal attach to disconnected roadmap parts"}
    return np.vstack([s, nodes[idx], g]), stats
