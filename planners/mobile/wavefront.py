"""Wavefront planner: breadth-first grid distances from the goal (4- or 8-connected) and descent.

The BFS advances one wave per step over the whole frontier with numpy index arithmetic on a padded,
flattened grid, so the Python loop runs once per wave (≈ path length in cells), not once per cell.
"""

from __future__ import annotations

import numpy as np

UNREACHED = -1


def _offsets(width: int, connectivity: int) -> np.ndarray:
    four = [1, -1, width, -width]
    if connectivity == 4:
        return np.array(four, np.int32)
    if connectivity == 8:
        return np.array(four + [width + 1, width - 1, -width + 1, -width - 1], np.int32)
    raise ValueError(f"connectivity must be 4 or 8, got {connectivity}")


def wavefront_distances(occ: np.ndarray, goal_rc: tuple[int, int], connectivity: int = 4) -> np.ndarray:
    """(H, W) int32 number of moves from every free cell to ``goal_rc``; ``UNREACHED`` (−1) elsewhere."""
    occ = np.asarray(occ, dtype=bool)
    h, w = occ.shape
    r, c = int(goal_rc[0]), int(goal_rc[1])
    if not (0 <= r < h and 0 <= c < w):
        raise ValueError(f"goal cell {goal_rc} is outside the {h}x{w} grid")
    if occ[r, c]:
        raise ValueError(f"goal cell {goal_rc} is occupied")
    W = w + 2
    open_ = np.zeros((h + 2, W), bool)
    open_[1:-1, 1:-1] = ~occ
    open_ = open_.ravel()
    dist = np.full(open_.shape, UNREACHED, np.int32)
    mark = np.empty(open_.shape, np.int32)
    off = _offsets(W, connectivity)
    g = (r + 1) * W + (c + 1)
    frontier = np.array([g], np.int32)
    dist[g] = 0
    open_[g] = False
    d = 0
    while frontier.size:
        d += 1
        nb = (frontier[:, None] + off).ravel()
        nb = nb[open_[nb]]
        if nb.size == 0:
            break
        # Keep one copy of each cell without sorting: the last writer of ``mark`` wins.
        k = np.arange(nb.size, dtype=np.int32)
        mark[nb] = k
        nb = nb[mark[nb] == k]
        open_[nb] = False
        dist[nb] = d
        frontier = nb
    return dist.reshape(h + 2, W)[1:-1, 1:-1].copy()


def descend(dist: np.ndarray, start_rc: tuple[int, int], connectivity: int = 4) -> np.ndarray | None:
    """Cells (K, 2) (row, col) from ``start_rc`` down the distance field to the goal; None if unreachable."""
    h, w = dist.shape
    r, c = int(start_rc[0]), int(start_rc[1])
    if dist[r, c] == UNREACHED:
        return None
    W = w + 2
    pad = np.full((h + 2, W), UNREACHED, np.int32)
    pad[1:-1, 1:-1] = dist
    flat = pad.ravel()
    off = _offsets(W, connectivity)
    cur = (r + 1) * W + (c + 1)
    out = [cur]
    while flat[cur] > 0:
        nb = cur + off
        cur = int(nb[np.argmax(flat[nb] == flat[cur] - 1)])
        out.append(cur)
    out = np.array(out)
    return np.column_stack([out // W - 1, out % W - 1])
