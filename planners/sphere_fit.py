"""Fitting a sphere cover to a triangle mesh: compiled kernels behind ``spheres.cover_mesh``.

The construction (see ``spheres``' module docstring for why it is conservative): the triangles
are subdivided until no edge exceeds ``h``; candidate centres are the points of a regular grid
inside the mesh (generalized winding number > 1/2); a greedy set cover picks, among the
candidates, the sphere (radius = distance to the nearest surface sample + slack) that covers the
most samples still uncovered, with lazy gains; samples no candidate covers get spheres of radius
``slack`` centred on themselves; every final radius is the reach of the samples its sphere was
chosen for, grown by h/√3 so that whole triangles are covered, not only their samples.

Fitting a robot's meshes with numpy took 30–65 s per robot (MotionBenchMaker UR5, Fetch, Baxter):
the winding number was a (points × triangles) array expression, and the greedy loop an
``argmax`` over every candidate per step (quadratic) on member lists built by
``cKDTree.query_ball_point`` (tens of millions of Python ints for Fetch's base). Here the winding
number is one compiled loop, and the greedy cover a binary heap of gains over a uniform grid of
the samples, members counted on the fly, never stored. The heap orders by (gain, lower index
first), as ``argmax`` did, so the chosen spheres are those of the numpy version.

Units: m; frame: the mesh's own. Kernels are compiled with ``cache=True`` (``warmup``).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

_MAX_CELLS = 64**3  # a cap on the sample grid's cells (memory), whatever the mesh's extent


def subdivide(V: np.ndarray, F: np.ndarray, h: float) -> np.ndarray:
    """Vertices (P, 3) of a subdivision of every triangle ``V[F]`` into pieces with edges ≤ ``h`` (m),
    duplicates (to 1e-9 m) removed."""
    tri = V[F]  # (T, 3, 3)
    edges = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    n = np.maximum(1, np.ceil(edges / h)).astype(int)
    out = [V]
    for k in np.unique(n):
        if k == 1:
            continue
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = (i + j) <= k
        a, b = i[keep] / k, j[keep] / k
        bary = np.column_stack([1.0 - a - b, a, b])  # (B, 3)
        out.append(np.einsum("bk,tkd->tbd", bary, tri[n == k]).reshape(-1, 3))
    return np.unique(np.round(np.vstack(out), 9), axis=0)


@njit(cache=True)
def winding_inside(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(P,) bool: |generalized winding number| > 1/2 of ``points`` (P, 3) for triangles ``tri``
    (T, 3, 3): the sum of their solid angles (Van Oosterom–Strackee) over 4π."""
    out = np.zeros(len(points), dtype=np.bool_)
    for p in range(len(points)):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        w = 0.0
        for t in range(len(tri)):
            ax, ay, az = tri[t, 0, 0] - px, tri[t, 0, 1] - py, tri[t, 0, 2] - pz
            bx, by, bz = tri[t, 1, 0] - px, tri[t, 1, 1] - py, tri[t, 1, 2] - pz
            cx, cy, cz = tri[t, 2, 0] - px, tri[t, 2, 1] - py, tri[t, 2, 2] - pz
            a = math.sqrt(ax * ax + ay * ay + az * az)
            b = math.sqrt(bx * bx + by * by + bz * bz)
            c = math.sqrt(cx * cx + cy * cy + cz * cz)
            det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
            den = a * b * c + (ax * bx + ay * by + az * bz) * c + (ax * cx + ay * cy + az * cz) * b
            den += (bx * cx + by * cy + bz * cz) * a
            w += math.atan2(det, den)
        out[p] = abs(w / (2.0 * math.pi)) > 0.5
    return out


def sample_grid(samples: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A uniform grid over ``samples`` (S, 3): (lo (3,) m, cell size (1,) m, dims (3,) int, start
    (cells + 1,) int, order (S,) int) flattened into the arrays the kernels read: ``order`` lists
    the sample indices cell by cell, cell c's in ``order[start[c]:start[c + 1]]``. ``cell`` (m) is
    grown when needed so that there are at most ``_MAX_CELLS`` cells."""
    lo = samples.min(axis=0)
    ext = samples.max(axis=0) - lo
    cell = max(cell, float(np.prod(ext + cell) / _MAX_CELLS) ** (1.0 / 3.0))
    dims = (np.floor(ext / cell).astype(np.int64) + 1)
    while np.prod(dims) > _MAX_CELLS:  # the root above is only a first guess
        cell *= 1.25
        dims = np.floor(ext / cell).astype(np.int64) + 1
    ijk = np.minimum(np.floor((samples - lo) / cell).astype(np.int64), dims - 1)
    key = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    order = np.argsort(key, kind="stable").astype(np.int64)
    start = np.searchsorted(key[order], np.arange(int(np.prod(dims)) + 1)).astype(np.int64)
    head = np.concatenate([lo, [cell]]).astype(np.float64)
    return head, dims, start, order


@njit(cache=True)
def _ball(samples, head, dims, start, order, covered, free, c, r, mark, reach):
    """Uncovered samples within ``r`` (m) of ``c`` (3,): their count. A cell wholly inside the ball
    adds its uncovered count ``free[cell]`` without a test per sample, a cell without any is
    skipped; with ``mark`` every such sample is set covered (``free`` kept) and ``reach[0]``
    raised to their largest distance from ``c``."""
    cell = head[3]
    lo_i = np.empty(3, dtype=np.int64)
    hi_i = np.empty(3, dtype=np.int64)
    for d in range(3):
        lo_i[d] = max(0, int(math.floor((c[d] - r - head[d]) / cell)))
        hi_i[d] = min(dims[d] - 1, int(math.floor((c[d] + r - head[d]) / cell)))
    r2 = r * r
    # Inside for sure: the cell's farthest corner within r less a margin far above rounding, so that
    # every sample of it passes the per-sample test too (the answer is that test's).
    inner = max(r - 1e-9, 0.0) ** 2
    n = 0
    for i in range(lo_i[0], hi_i[0] + 1):
        fx = max(abs(c[0] - head[0] - i * cell), abs(c[0] - head[0] - (i + 1) * cell)) ** 2
        for j in range(lo_i[1], hi_i[1] + 1):
            fy = max(abs(c[1] - head[1] - j * cell), abs(c[1] - head[1] - (j + 1) * cell)) ** 2
            base = (i * dims[1] + j) * dims[2]
            for kz in range(lo_i[2], hi_i[2] + 1):
                q = base + kz
                if free[q] == 0:
                    continue
                if not mark:
                    fz = max(abs(c[2] - head[2] - kz * cell), abs(c[2] - head[2] - (kz + 1) * cell)) ** 2
                    if fx + fy + fz <= inner:
                        n += free[q]
                        continue
                for s in range(start[q], start[q + 1]):
                    k = order[s]
                    if covered[k]:
                        continue
                    dx, dy, dz = samples[k, 0] - c[0], samples[k, 1] - c[1], samples[k, 2] - c[2]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 <= r2:
                        n += 1
                        if mark:
                            covered[k] = True
                            free[q] -= 1
                            reach[0] = max(reach[0], math.sqrt(d2))
    return n


@njit(cache=True)
def greedy_cover(samples, cand, reach_r, slack, head, dims, start, order):
    """Greedy set cover of ``samples`` (S, 3) by balls (``cand`` (C, 3), ``reach_r`` (C,) m), then
    a ball of radius ``slack`` on each sample left over. Returns (centres (K, 3), radii (K,)): each
    radius the largest distance from its centre to the samples it was chosen for."""
    S, C = len(samples), len(cand)
    covered = np.zeros(S, dtype=np.bool_)
    centres = np.empty((C + S, 3))
    radii = np.empty(C + S)
    free = np.diff(start)  # uncovered samples per cell
    reach = np.zeros(1)
    K = 0
    M = C + 1
    # Keys (S − gain)·M + index: the smallest is the largest gain, ties to the lower index (argmax's).
    heap = [np.int64(0)]
    heap.pop()
    for k in range(C):
        g = _ball(samples, head, dims, start, order, covered, free, cand[k], reach_r[k], False, reach)
        if g > 0:
            heap.append(np.int64((S - g) * M + k))
    heapq.heapify(heap)
    while len(heap) > 0:
        key = heapq.heappop(heap)
        k, g = key % M, S - key // M
        new = _ball(samples, head, dims, start, order, covered, free, cand[k], reach_r[k], False, reach)
        if new < g:  # its gain shrank since it was pushed: back in the heap with the true one
            if new > 0:
                heapq.heappush(heap, np.int64((S - new) * M + k))
            continue
        reach[0] = 0.0
        _ball(samples, head, dims, start, order, covered, free, cand[k], reach_r[k], True, reach)
        centres[K] = cand[k]
        radii[K] = reach[0]
        K += 1
    for i in range(S):
        if not covered[i]:
            reach[0] = 0.0
            _ball(samples, head, dims, start, order, covered, free, samples[i], slack, True, reach)
            centres[K] = samples[i]
            radii[K] = reach[0]
            K += 1
    return centres[:K].copy(), radii[:K].copy()


def cover_mesh(
    vertices, faces, *, surface_step_m: float = 0.008, slack_m: float = 0.015, grid_m: float = 0.015
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (K, 3), radii (K,), m, mesh frame) whose union contains every triangle of
    the mesh (``vertices`` (N, 3), ``faces`` (T, 3)): the construction of the module docstring.

    Interior centres come from a ``grid_m`` grid (inside = winding number > 1/2); samples left
    uncovered by them (sharp corners, open or thin meshes) get spheres centred on themselves.
    """
    from scipy.spatial import cKDTree

    V = np.ascontiguousarray(vertices, dtype=np.float64)
    F = np.ascontiguousarray(faces, dtype=np.int64)
    samples = subdivide(V, F, surface_step_m)
    lo, hi = V.min(axis=0), V.max(axis=0)
    axes = [
        np.arange(lo[i] + 0.5 * grid_m, hi[i], grid_m) if hi[i] - lo[i] > grid_m else np.array([0.5 * (lo[i] + hi[i])])
        for i in range(3)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    # Unbalanced, uncompacted nodes: 5 times faster here for centres deep inside (the same answers).
    tree = cKDTree(samples, leafsize=32, balanced_tree=False, compact_nodes=False)
    d_grid = tree.query(grid.reshape(-1, 3))[0].reshape(grid.shape[:3])
    inside = grid_inside(grid, d_grid, V, F, float(grid_m), surface_step_m / np.sqrt(3.0)).reshape(-1)
    cand = np.ascontiguousarray(grid.reshape(-1, 3)[inside])
    head, dims, start, order = sample_grid(samples, max(2.0 * surface_step_m, slack_m))
    centres, radii = greedy_cover(samples, cand, d_grid.reshape(-1)[inside] + slack_m, float(slack_m), head, dims,
                                  start, order)
    return centres, radii + surface_step_m / np.sqrt(3.0)


def is_closed(F: np.ndarray) -> bool:
    """True when the triangles ``F`` (T, 3) have no boundary: every edge a→b is matched by as many
    b→a (closed and consistently oriented, so the winding number is an integer off the surface)."""
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]).astype(np.int64)
    sign = np.sign(E[:, 1] - E[:, 0])
    key = np.sort(E, axis=1)
    _, inv = np.unique(key, axis=0, return_inverse=True)
    return bool(np.all(np.bincount(inv.reshape(-1), weights=sign) == 0))


def grid_inside(grid: np.ndarray, d_grid: np.ndarray, V: np.ndarray, F: np.ndarray, step: float,
                margin: float) -> np.ndarray:
    """(X, Y, Z) bool: winding number > 1/2 at the points ``grid`` (X, Y, Z, 3), ``step`` (m) apart,
    whose distances to the nearest surface sample are ``d_grid`` (X, Y, Z); every triangle point is
    within ``margin`` of a sample.

    A closed mesh's winding number is constant off the surface, and the segment between two grid
    neighbours can only meet a triangle if one end is within step/2 of it, so neighbours both
    farther than step/2 + margin from every sample share it: such points are labelled by
    connected component and the winding number is computed once per component (a closed UR5 arm
    link's 42,000 points: about 6 times fewer). Open meshes: at every point.
    """
    from scipy import ndimage

    tri = np.ascontiguousarray(V[F])
    if not is_closed(F):
        return winding_inside(grid.reshape(-1, 3), tri).reshape(d_grid.shape)
    deep = d_grid > 0.5 * step + margin + 1e-9
    labels, n = ndimage.label(deep)  # 6-connected: grid neighbours along an axis
    flat = labels.reshape(-1)
    idx = np.flatnonzero(flat)
    first = idx[np.unique(flat[idx], return_index=True)[1]]  # the lowest index of each component 1 … n
    shallow = np.flatnonzero(flat == 0)
    probe = np.concatenate([shallow, first])
    ans = winding_inside(np.ascontiguousarray(grid.reshape(-1, 3)[probe]), tri)
    out = np.empty(len(flat), dtype=bool)
    out[shallow] = ans[: len(shallow)]
    out[idx] = ans[len(shallow):][flat[idx] - 1]
    return out.reshape(d_grid.shape)
