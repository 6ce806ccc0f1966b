"""Wavefront planner: breadth-first grid distances from the goal (4- or 8-connected) and descent.

Both loops are compiled with numba (``@njit(cache=True)``): the BFS is a plain FIFO queue over the cells,
O(cells), and the descent walks one cell per step. numba is imported, and the kernels compiled (or loaded
from the on-disk cache), on the first call, so importing this module stays light.

Where the user waits: in a process where numba has not run yet (``motionkit solve`` of a mobile
problem), that first call costs 0.7–1.7 s (numba's import and target set-up) for a search of
0.1 ms on the library's grids. There, grids up to ``NUMPY_MAX_CELLS`` are searched by the same BFS
level by level in numpy (1.7 ms on 100x100, 0.15 s on 1000x1000) and descended by the kernel's
plain-Python code; once numba is set up (any kernel has run: ``warm_up``, compare workers, arm
planners), the compiled kernels serve. BFS distances are unique, so both give the same field and
path.

Distances count moves: every move, straight or diagonal, costs 1 (the 8-connected distance is the
chessboard metric around obstacles, not the Euclidean one).
"""

from __future__ import annotations

import sys
from functools import cache

import numpy as np

UNREACHED = -1
# Grids up to this many cells are searched in numpy while numba is not set up in the process.
NUMPY_MAX_CELLS = 4_000_000

# (drow, dcol) moves; the first four are the 4-connected ones. The order is the descent's tie-break.
_MOVES = np.array([(0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)], np.int64)


def _moves(connectivity: int) -> np.ndarray:
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity}")
    return _MOVES[:connectivity]


def _bfs_kernel(open_, goal, offsets, dist):
    """BFS over a flattened, padded grid: ``open_`` uint8 (1 = free and not yet reached, 0 on the border, so
    no bounds checks), ``dist`` int32 preset to UNREACHED, filled with move counts from index ``goal``;
    ``offsets`` are the index steps of the moves. ``open_`` is consumed."""
    queue = np.empty(open_.size, np.int32)
    n_moves = offsets.size
    open_[goal] = 0
    dist[goal] = 0
    queue[0] = goal
    head, tail = 0, 1
    while head < tail:
        cur = queue[head]
        head += 1
        d = dist[cur] + 1
        for k in range(n_moves):
            nb = cur + offsets[k]
            if open_[nb]:
                open_[nb] = 0
                dist[nb] = d
                queue[tail] = nb
                tail += 1


def _descend_kernel(dist, start_r, start_c, moves, out):
    """Write into ``out`` (dist[start] + 1, 2) the cells of the steepest descent from (start_r, start_c);
    return how many rows were written (fewer than ``out`` holds if some cell has no lower neighbour)."""
    h, w = dist.shape
    r, c = start_r, start_c
    out[0, 0], out[0, 1] = r, c
    for i in range(1, out.shape[0]):
        want = dist[r, c] - 1
        for k in range(moves.shape[0]):
            rr = r + moves[k, 0]
            cc = c + moves[k, 1]
            if 0 <= rr < h and 0 <= cc < w and dist[rr, cc] == want:
                break
        else:
            return i
        r, c = rr, cc
        out[i, 0], out[i, 1] = r, c
    return out.shape[0]


def _bfs_levels(open_, goal, offsets, dist):
    """``_bfs_kernel`` in numpy, one BFS level (all cells at the same distance) per step: the same field."""
    open_[goal] = 0
    dist[goal] = 0
    front = np.array([goal], np.int64)
    stamp = np.empty(open_.size, np.int64)  # dedupes a level without sorting (np.unique imports numpy.ma)
    level = 0
    while front.size:
        level += 1
        nb = (front[:, None] + offsets[None, :]).ravel()
        nb = nb[open_[nb] != 0]
        order = np.arange(nb.size)
        stamp[nb] = order  # a cell reached twice keeps one of its entries: the one written last
        nb = nb[stamp[nb] == order]
        open_[nb] = 0
        dist[nb] = level
        front = nb


def _compiled_ready() -> bool:
    """Whether the compiled kernels are cheap to call now: loaded already, or numba's CPU target set up
    by some other kernel (then loading these from the cache takes ~10 ms, not ~1 s)."""
    if _kernels.cache_info().currsize:
        return True
    registry = sys.modules.get("numba.core.registry")
    return registry is not None and "_toplevel_target_context" in vars(registry.cpu_target)


def _engines(cells: int):
    """(bfs, descend): the compiled kernels, or while numba is not set up and the grid is at most
    ``NUMPY_MAX_CELLS``, the numpy BFS and the descent's plain-Python code."""
    if cells > NUMPY_MAX_CELLS or _compiled_ready():
        return _kernels()
    return _bfs_levels, _descend_kernel


@cache
def _kernels():
    """The compiled (bfs, descend) pair; numba is imported here, on first use."""
    from numba import njit

    return njit(cache=True, nogil=True)(_bfs_kernel), njit(cache=True, nogil=True)(_descend_kernel)


def _check_cell(shape: tuple[int, int], rc, label: str) -> tuple[int, int]:
    h, w = shape
    r, c = int(rc[0]), int(rc[1])
    if not (0 <= r < h and 0 <= c < w):
        raise ValueError(f"{label} cell {tuple(rc)} is outside the {h}x{w} grid")
    return r, c


def wavefront_distances(occ: np.ndarray, goal_rc: tuple[int, int], connectivity: int = 4, *,
                        bfs=None) -> np.ndarray:
    """(H, W) int32 number of moves from every free cell to ``goal_rc`` (row, col); ``UNREACHED`` (−1) on
    occupied and unreachable cells. ``occ`` is an (H, W) occupancy grid (True = occupied). ``bfs``: the
    breadth-first engine (``_bfs_levels`` or the compiled one; default as ``_engines`` picks), given
    only by benchmarks and tests that compare the engines."""
    occ = np.ascontiguousarray(occ, dtype=bool)
    if occ.ndim != 2:
        raise ValueError(f"occupancy grid must be 2-D, got shape {occ.shape}")
    moves = _moves(connectivity)
    r, c = _check_cell(occ.shape, goal_rc, "goal")
    if occ[r, c]:
        raise ValueError(f"goal cell {goal_rc} is occupied")
    h, w = occ.shape
    pw = w + 2  # a blocked border cell on every side, so the BFS needs no bounds checks
    open_ = np.zeros((h + 2, pw), np.uint8)
    np.logical_not(occ, out=open_[1:-1, 1:-1].view(bool))
    dist = np.full((h + 2, pw), UNREACHED, np.int32)
    offsets = moves[:, 0] * pw + moves[:, 1]
    (bfs or _engines(open_.size)[0])(open_.ravel(), (r + 1) * pw + (c + 1), offsets, dist.ravel())
    return dist[1:-1, 1:-1].copy()


def descend(dist: np.ndarray, start_rc: tuple[int, int], connectivity: int = 4, *,
            walk=None) -> np.ndarray | None:
    """Cells (K, 2) int64 (row, col) from ``start_rc`` down the distance field ``dist`` (H, W) to the goal,
    K = dist[start] + 1, one move per step (the first lower neighbour in the order E, W, S, N, then the
    diagonals); None if the start is unreached. ``connectivity`` must be the one the field was built with.
    ``walk``: the descent engine (``_descend_kernel`` or the compiled one; default as ``_engines`` picks)."""
    dist = np.ascontiguousarray(dist, dtype=np.int32)
    if dist.ndim != 2:
        raise ValueError(f"distance field must be 2-D, got shape {dist.shape}")
    moves = _moves(connectivity)
    r, c = _check_cell(dist.shape, start_rc, "start")
    if dist[r, c] == UNREACHED:
        return None
    out = np.empty((int(dist[r, c]) + 1, 2), np.int64)
    n = (walk or _engines(dist.size)[1])(dist, r, c, moves, out)
    if n < len(out):
        stuck = (int(out[n - 1, 0]), int(out[n - 1, 1]))
        raise ValueError(f"not a {connectivity}-connected wavefront field: cell {stuck} at distance {dist[stuck]} "
                         f"has no neighbour at distance {dist[stuck] - 1}")
    return out
