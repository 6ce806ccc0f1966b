"""Shortest paths on small geometric graphs (scipy's Dijkstra) shared by the roadmap planners."""

from __future__ import annotations

import numpy as np
import shapely


def free_segments(free, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) bool: is each segment a[k] → b[k] ((K, 2) each) inside the closed free region?"""
    if len(a) == 0:
        return np.zeros(0, bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    shapely.prepare(free)
    return shapely.covers(free, lines)


def shortest_path(nodes: np.ndarray, edges: np.ndarray, source: int, target: int,
                  weights: np.ndarray | None = None) -> tuple[list[int] | None, float]:
    """Node indices of the shortest path (undirected, Euclidean weights by default) and its length.

    ``nodes`` (N, 2), ``edges`` (E, 2) int. Returns (None, inf) when the target is unreachable.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    n = len(nodes)
    if len(edges) == 0:
        return (None, np.inf) if source != target else ([source], 0.0)
    e = np.asarray(edges, dtype=int)
    w = np.linalg.norm(nodes[e[:, 0]] - nodes[e[:, 1]], axis=1) if weights is None else np.asarray(weights, float)
    # Zero-length edges would vanish in a sparse matrix; a tiny weight keeps them.
    w = np.maximum(w, 1e-12)
    g = coo_matrix((np.concatenate([w, w]), (np.concatenate([e[:, 0], e[:, 1]]),
                                             np.concatenate([e[:, 1], e[:, 0]]))), shape=(n, n)).tocsr()
    dist, pred = dijkstra(g, directed=True, indices=source, return_predecessors=True)
    if not np.isfinite(dist[target]):
        return None, np.inf
    path = [target]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    return path[::-1], float(dist[target])
