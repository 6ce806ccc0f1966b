"""Compiled (numba) path shortcutting on the sphere model: ``shortcut.shortcut_path`` in one call.

Private to ``shortcut.py``, used for checkers on the sphere model alone. The same three passes
as the numpy code (``reduce_vertices``, ``random_shortcuts``, ``reduce_vertices``) with the
same random numbers, edge tests (``_sphere_kernel.edges_free``, swept or not, n = max(1,
ceil(Σ_j w_j |Δq_j| / resolution)) steps per edge) and choices, so both return the same path;
``reduce_vertices`` here tests the candidate edges from the farthest waypoint down and stops at
the first valid one, which picks the waypoint the all-pairs table picks at a fraction of the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._sphere_kernel import edges_free
from ._rrt_kernel import edge_steps


@njit(cache=True)
def _edge_ok(a, b, rule, t):
    """The edge a → b (J,) is free by the whole-edge screen (``rule``: ``EdgeRule``, ``t``: ``SphereTables``)."""
    J = a.shape[0]
    A = np.empty((1, J))
    B = np.empty((1, J))
    for j in range(J):
        A[0, j] = a[j]
        B[0, j] = b[j]
    counts = np.empty(1, dtype=np.int64)
    counts[0] = edge_steps(a, b, t.weights, rule.resolution)
    return edges_free(A, B, 1.0, counts, rule.swept, t.body_weights, t.edge_bodies, t.n_bodies, t.stack_size, t.j_f,
                      t.j_i, t.n_f, t.n_i, t.c_f, t.o_f, t.o_cyl, t.o_ball, t.bp_i, t.gp)[0]


@njit(cache=True)
def _reduce_vertices(path, rule, t):
    M = path.shape[0]
    if M <= 2:
        return path
    keep = [0]
    i = 0
    while i < M - 1:
        nxt = i + 1  # the existing edge i -> i + 1 is valid
        for j in range(M - 1, i + 1, -1):
            if _edge_ok(path[i], path[j], rule, t):
                nxt = j
                break
        keep.append(nxt)
        i = nxt
    out = np.empty((len(keep), path.shape[1]))
    for r in range(len(keep)):
        out[r] = path[keep[r]]
    return out


@njit(cache=True)
def _point_at(path, cum, s):
    """(point, segment) at arc length s, as ``shortcut._points_at``."""
    M = path.shape[0]
    seg = np.searchsorted(cum, s, side="right") - 1
    seg = min(max(seg, 0), M - 2)
    span = cum[seg + 1] - cum[seg]
    t = (s - cum[seg]) / span if span > 0 else 0.0
    return path[seg] + t * (path[seg + 1] - path[seg]), seg


@njit(cache=True)
def _drop_duplicates(path, tol):
    M = path.shape[0]
    if M <= 2:
        return path
    keep = np.ones(M, dtype=np.bool_)
    for r in range(1, M):
        keep[r] = math.sqrt(np.sum((path[r] - path[r - 1]) ** 2)) > tol
    keep[M - 1] = True
    out = path[keep]
    if out.shape[0] >= 2 and math.sqrt(np.sum((out[-1] - out[-2]) ** 2)) <= tol:
        sel = np.ones(out.shape[0], dtype=np.bool_)
        sel[out.shape[0] - 2] = False
        out = out[sel]
    return out


@njit(cache=True)
def _candidates(path, u, min_gain):
    """The round's shortcuts for arc-length fractions u (C, 2): ends s0 ≤ s1 (C,), points pa, pb
    (C, J), their segments ia, ib (C,), length gains (C,) and which are worth testing (C,)."""
    M, J, C = path.shape[0], path.shape[1], u.shape[0]
    cum = np.zeros(M)
    for i in range(1, M):
        cum[i] = cum[i - 1] + math.sqrt(np.sum((path[i] - path[i - 1]) ** 2))
    total = cum[M - 1]
    s0, s1, gain = np.empty(C), np.empty(C), np.empty(C)
    pa, pb = np.empty((C, J)), np.empty((C, J))
    ia, ib = np.empty(C, dtype=np.int64), np.empty(C, dtype=np.int64)
    useful = np.zeros(C, dtype=np.bool_)
    for c in range(C):
        a, b = total * u[c, 0], total * u[c, 1]
        s0[c], s1[c] = min(a, b), max(a, b)
        pa[c], ia[c] = _point_at(path, cum, s0[c])
        pb[c], ib[c] = _point_at(path, cum, s1[c])
        gain[c] = (s1[c] - s0[c]) - math.sqrt(np.sum((pb[c] - pa[c]) ** 2))
        useful[c] = ib[c] > ia[c] and gain[c] > min_gain
    return total, s0, s1, pa, pb, ia, ib, gain, useful


@njit(cache=True)
def _apply(path, ok, s0, s1, pa, pb, ia, ib, gain):
    """The path with the valid shortcuts ``ok`` applied greedily by gain, never two overlapping in
    arc length, from the end so that indices hold."""
    J = path.shape[1]
    idx = np.flatnonzero(ok)
    order = idx[np.argsort(-gain[idx])]
    chosen = []
    for k in order:
        free = True
        for c in chosen:
            if not (s1[k] <= s0[c] or s0[k] >= s1[c]):
                free = False
                break
        if free:
            chosen.append(k)
    starts = np.array([-s0[c] for c in chosen])
    for c in np.array(chosen)[np.argsort(starts)]:
        head, tail = path[: ia[c] + 1], path[ib[c] + 1:]
        out = np.empty((head.shape[0] + 2 + tail.shape[0], J))
        out[: head.shape[0]] = head
        out[head.shape[0]] = pa[c]
        out[head.shape[0] + 1] = pb[c]
        out[head.shape[0] + 2:] = tail
        path = out
    return path


@njit(cache=True)
def shortcut_path(path, U, patience, min_gain, rule, tables):
    """``reduce_vertices``, ``random_shortcuts`` (round r draws the arc lengths total · U[r] (C, 2)),
    ``reduce_vertices``, for ``path`` (M, J); ``rule``: ``EdgeRule``, ``tables``: ``SphereTables``."""
    path = _reduce_vertices(path, rule, tables)
    idle = 0
    for r in range(U.shape[0]):
        if path.shape[0] < 2 or idle >= patience:
            break
        total, s0, s1, pa, pb, ia, ib, gain, useful = _candidates(path, U[r], min_gain)
        if total <= min_gain:
            break
        if not useful.any():
            idle += 1
            continue
        ok = np.zeros(U.shape[1], dtype=np.bool_)
        for c in range(U.shape[1]):
            if useful[c]:
                ok[c] = _edge_ok(pa[c], pb[c], rule, tables)
        if not ok.any():
            idle += 1
            continue
        idle = 0
        path = _apply(path, ok, s0, s1, pa, pb, ia, ib, gain)
    path = _drop_duplicates(path, 1e-9)
    return _reduce_vertices(path, rule, tables)
