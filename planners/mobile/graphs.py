"""Shortest paths on small geometric graphs shared by the roadmap planners.

Dijkstra in plain Python (``heapq``) up to ``PYTHON_MAX_EDGES`` edges, scipy's above: importing
scipy.sparse costs 0.3–0.4 s of a CLI solve, more than the search on the library's graphs (a few
hundred edges). Both relax strictly and sum duplicate edges (as scipy's sparse matrix does), so
they agree wherever the shortest path is unique.
"""

from __future__ import annotations

import heapq

import numpy as np
import shapely

# Graphs up to this many edges are searched in plain Python (see the module docstring).
PYTHON_MAX_EDGES = 20_000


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
    n = len(nodes)
    if len(edges) == 0:
        return (None, np.inf) if source != target else ([source], 0.0)
    e = np.asarray(edges, dtype=int)
    w = np.linalg.norm(nodes[e[:, 0]] - nodes[e[:, 1]], axis=1) if weights is None else np.asarray(weights, float)
    # Zero-length edges would vanish in a sparse matrix; a tiny weight keeps them.
    w = np.maximum(w, 1e-12)
    if len(e) <= PYTHON_MAX_EDGES:
        return _dijkstra_python(n, e, w, source, target)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    g = coo_matrix((np.concatenate([w, w]), (np.concatenate([e[:, 0], e[:, 1]]),
                                             np.concatenate([e[:, 1], e[:, 0]]))), shape=(n, n)).tocsr()
    dist, pred = dijkstra(g, directed=True, indices=source, return_predecessors=True)
    if not np.isfinite(dist[target]):
        return None, np.inf
    path = [target]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    return path[::-1], float(dist[target])


def _dijkstra_python(n: int, e: np.ndarray, w: np.ndarray, source: int, target: int) -> tuple[list[int] | None, float]:
    """``shortest_path`` by heapq Dijkstra on the undirected edges ``e`` (E, 2) with weights ``w`` (E,) (m);
    parallel edges between two nodes count as one edge of their summed weight, as in a sparse matrix."""
    adj: list[dict[int, float]] = [{} for _ in range(n)]
    for (a, b), wt in zip(e.tolist(), w.tolist(), strict=True):
        for u, v in ((a, b), (b, a)):
            adj[u][v] = adj[u].get(v, 0.0) + wt
    dist = [np.inf] * n
    pred = [-1] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    done = [False] * n
    while heap:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        if u == target:
            break
        for v, wt in adj[u].items():
            if d + wt < dist[v]:
                dist[v], pred[v] = d + wt, u
                heapq.heappush(heap, (d + wt, v))
    if not np.isfinite(dist[target]):
        return None, np.inf
    path = [target]
    while path[-1] != source:
        path.append(pred[path[-1]])
    return path[::-1], float(dist[target])
