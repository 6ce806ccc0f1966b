"""Path shortcutting with batched edge checks.

Two passes, both of which keep the path's endpoints and only ever replace a piece of the path
by a straight joint-space segment that the checker accepts (so a valid path stays valid at the
checker's resolution):

1. ``reduce_vertices``: from each kept waypoint jump to the farthest later waypoint that is
   directly reachable (all candidate edges from one waypoint in one batched call).
2. ``random_shortcuts``: rounds of K random pairs of points anywhere along the path (by arc
   length, not only at vertices), all K candidate edges checked in one call (and each new
   point itself, which may lie between the samples its edge was checked at); the valid ones
   are applied greedily by length gain, never two overlapping ones in a round.
"""

from __future__ import annotations

import time

import numpy as np

from .motion_check import MotionChecker

PATIENCE = 5  # random shortcut rounds without an accepted shortcut before stopping
MIN_GAIN = 1e-3  # rad: shorter gains are not worth a shortcut


def path_length(path: np.ndarray) -> float:
    """Sum of L2 joint-space segment lengths (rad) of ``path`` (M, dof)."""
    path = np.asarray(path, dtype=float)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def reduce_vertices(path: np.ndarray, checker: MotionChecker, all_pairs_max: int = 24,
                    deadline: float | None = None) -> np.ndarray:
    """Drop waypoints that can be skipped with a valid straight edge, (M', dof) with M' <= M.

    From each kept waypoint, jump to the farthest later waypoint it reaches directly. Without a
    ``deadline``, paths of at most ``all_pairs_max`` waypoints have every pair (i, j > i + 1)
    checked in ONE batched call (a checker's fixed cost per call dominates small checks); longer
    ones, and every path with a deadline (``time.perf_counter()`` s), one call per kept waypoint,
    the deadline read between calls: once it has passed, the rest of the path is kept as it is
    (its edges are valid already). Both ways keep the same waypoints when the deadline is not hit.
    """
    path = np.asarray(path, dtype=float)
    M = len(path)
    if M <= 2:
        return path
    if M <= all_pairs_max and deadline is None:
        i_idx, j_idx = np.triu_indices(M, k=2)
        reach = np.zeros((M, M), dtype=bool)
        reach[i_idx, j_idx] = checker.edges_valid(path[i_idx], path[j_idx])
        # i -> i+1 is an existing valid edge.
        reach[np.arange(M - 1), np.arange(1, M)] = True
        keep = [0]
        while keep[-1] < M - 1:
            keep.append(int(np.flatnonzero(reach[keep[-1]])[-1]))
        return path[keep]
    keep = [0]
    i = 0
    while i < M - 1:
        if deadline is not None and time.perf_counter() > deadline:
            return np.concatenate([path[keep], path[i + 1:]])
        cand = np.arange(i + 1, M)
        ok = checker.edges_valid(np.broadcast_to(path[i], (len(cand), path.shape[1])), path[cand])
        # i -> i+1 is an existing valid edge, so at least that one is accepted.
        ok[0] = True
        j = int(cand[np.flatnonzero(ok)[-1]])
        keep.append(j)
        i = j
    return path[keep]


def _points_at(path: np.ndarray, cum: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points at arc lengths ``s`` (K,) and the index of the segment each lies on."""
    seg = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(path) - 2)
    span = cum[seg + 1] - cum[seg]
    t = np.where(span > 0, (s - cum[seg]) / np.where(span > 0, span, 1.0), 0.0)
    return path[seg] + t[:, None] * (path[seg + 1] - path[seg]), seg


def random_shortcuts(path: np.ndarray, checker: MotionChecker, rng: np.random.Generator, *, rounds: int = 30,
                     candidates: int = 24, patience: int = PATIENCE, min_gain: float = MIN_GAIN,
                     deadline: float | None = None) -> np.ndarray:
    """Shorten ``path`` (M, dof) by random arc-length shortcuts; returns the new path."""
    path = np.asarray(path, dtype=float)
    idle = 0
    for _ in range(rounds):
        if len(path) < 2 or idle >= patience or (deadline is not None and time.perf_counter() > deadline):
            break
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        total = cum[-1]
        if total <= min_gain:
            break
        s = np.sort(rng.uniform(0.0, total, size=(candidates, 2)), axis=1)
        pa, ia = _points_at(path, cum, s[:, 0])
        pb, ib = _points_at(path, cum, s[:, 1])
        gain = (s[:, 1] - s[:, 0]) - np.linalg.norm(pb - pa, axis=1)
        useful = (ib > ia) & (gain > min_gain)
        if not useful.any():
            idle += 1
            continue
        idx = np.flatnonzero(useful)
        # pa lies on an edge checked only at its samples, so it needs a test of its own (an edge
        # check leaves its start out); pb is the edge's last sample.
        idx = idx[checker.valid_batch(pa[idx])]
        ok = checker.edges_valid(pa[idx], pb[idx]) if idx.size else np.zeros(0, dtype=bool)
        idx = idx[ok]
        if idx.size == 0:
            idle += 1
            continue
        idle = 0
        # Greedy by gain, non-overlapping in arc length; apply from the end so indices stay valid.
        chosen: list[int] = []
        for k in idx[np.argsort(-gain[idx])]:
            if all(s[k, 1] <= s[c, 0] or s[k, 0] >= s[c, 1] for c in chosen):
                chosen.append(int(k))
        for k in sorted(chosen, key=lambda c: -s[c, 0]):
            path = np.vstack([path[: ia[k] + 1], pa[k], pb[k], path[ib[k] + 1:]])
    return _drop_duplicates(path)


def _drop_duplicates(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Remove consecutive waypoints closer than ``tol`` (rad), keeping both endpoints."""
    if len(path) <= 2:
        return path
    d = np.linalg.norm(np.diff(path, axis=0), axis=1)
    keep = np.concatenate([[True], d > tol])
    keep[-1] = True
    out = path[keep]
    if len(out) >= 2 and np.linalg.norm(out[-1] - out[-2]) <= tol:
        out = np.delete(out, -2, axis=0)
    return out


def shortcut_path(path: np.ndarray, checker: MotionChecker, rng: np.random.Generator, *, rounds: int = 30,
                  candidates: int = 24, deadline: float | None = None) -> np.ndarray:
    """``reduce_vertices`` then ``random_shortcuts`` then ``reduce_vertices`` again.

    With a checker on the sphere model alone (``checker.sphere_search``) the three passes run as
    one compiled call (``_shortcut_kernel``: the same random numbers, tests and choices, so the
    same path; the deadline is not read, the whole call takes about a millisecond).
    """
    tables = checker.sphere_search.tables() if checker.sphere_search is not None else None
    if tables is not None:
        from . import _shortcut_kernel

        U = rng.random((rounds, candidates, 2))
        checker.calls += 1
        return _shortcut_kernel.shortcut_path(np.ascontiguousarray(path, dtype=float), U, PATIENCE, MIN_GAIN,
                                              checker.sphere_search.rule(checker.step), tables)
    path = reduce_vertices(path, checker, deadline=deadline)
    path = random_shortcuts(path, checker, rng, rounds=rounds, candidates=candidates, deadline=deadline)
    return reduce_vertices(path, checker, deadline=deadline)
