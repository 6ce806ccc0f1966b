"""Batched state and straight-edge checks in joint space for the planners.

A ``MotionChecker`` wraps any vectorized configuration checker
``in_collision_batch(Q (N, dof)) -> (N,) bool`` (the sphere checker in practice) together with
the joint bounds. An edge ``q0 -> q1`` is checked by sampling it at a fixed spacing and testing
every sample in ONE batched call; several edges can go in one call too. The spacing is measured
either as the L2 joint distance (rad) or, given per-joint ``weights`` (m/rad, e.g. the
validator's ``motion_bound(robot).weights``), as the bound ``Σ_j w_j |Δq_j|`` (m) on how far any
point of the robot moves. It counts calls and states so planners can report where time went.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


class MotionChecker:
    """Vectorized validity of states and straight joint-space edges.

    ``in_collision_batch``: (N, dof) -> (N,) bool; ``lower``/``upper``: (dof,) joint bounds;
    ``step``: largest distance between consecutive checked samples of an edge: L2 joint distance
    (rad) when ``weights`` is None, else the point-displacement bound ``|Δq| · weights`` (m).
    A state is valid when within bounds and not in collision. Edges are checked coarse to fine:
    every ``stride``-th sample first, so a colliding edge usually costs a fraction of its samples.
    """

    def __init__(self, in_collision_batch: Callable[[np.ndarray], np.ndarray], lower: np.ndarray,
                 upper: np.ndarray, step: float, weights: np.ndarray | None = None, stride: int = 8) -> None:
        if not step > 0:
            raise ValueError(f"edge check step must be positive, got {step}")
        self._collide = in_collision_batch
        self.weights = None if weights is None else np.asarray(weights, dtype=float)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.step = float(step)
        if stride < 1:
            raise ValueError(f"coarse stride must be >= 1, got {stride}")
        self.stride = int(stride)
        self.calls = 0
        self.states = 0
        self.time_s = 0.0

    def valid_batch(self, Q: np.ndarray) -> np.ndarray:
        """(N,) bool: within bounds and collision-free, for configurations Q (N, dof)."""
        Q = np.asarray(Q, dtype=float)
        t0 = time.perf_counter()
        ok = np.all((Q >= self.lower - 1e-12) & (Q <= self.upper + 1e-12), axis=1)
        if ok.any():
            idx = np.flatnonzero(ok)
            ok[idx] = ~np.asarray(self._collide(Q[idx]), dtype=bool)
        self.calls += 1
        self.states += Q.shape[0]
        self.time_s += time.perf_counter() - t0
        return ok

    def sample_counts(self, dQ: np.ndarray) -> np.ndarray:
        """Samples needed (K,) int >= 1 for edge differences dQ (K, dof)."""
        if self.weights is None:
            d = np.sqrt(np.einsum("ij,ij->i", dQ, dQ))
        else:
            d = np.abs(dQ) @ self.weights
        return np.maximum(1, np.ceil(d / self.step).astype(int))

    def valid(self, q: np.ndarray) -> bool:
        return bool(self.valid_batch(np.asarray(q, dtype=float)[None])[0])

    def samples_of(self, q0: np.ndarray, q1: np.ndarray, include_start: bool = False) -> np.ndarray:
        """Samples along q0 -> q1 at ``step`` spacing, q1 included, (k, dof); q0 only if asked."""
        n = int(self.sample_counts((q1 - q0)[None])[0])
        t = np.arange(0 if include_start else 1, n + 1) / n
        return q0 + t[:, None] * (q1 - q0)

    def _coarse_mask(self, n: int) -> np.ndarray:
        """(n,) bool: which of an edge's n samples go into the coarse pass (every ``stride``-th and the last)."""
        m = np.zeros(n, dtype=bool)
        m[self.stride - 1:: self.stride] = True
        m[-1] = True
        return m

    def edge_valid(self, q0: np.ndarray, q1: np.ndarray) -> bool:
        """True when every sample of q0 -> q1 (q0 excluded) is valid."""
        return bool(self.edges_valid(np.asarray(q0, dtype=float)[None], np.asarray(q1, dtype=float)[None])[0])

    def edge_valid_fraction(self, q0: np.ndarray, q1: np.ndarray) -> float:
        """Largest t in [0, 1] such that the samples of q0 -> q0 + t (q1 - q0) are valid (q0 assumed valid).

        Coarse pass first; on a coarse failure only the fine samples before it are checked.
        """
        n = int(self.sample_counts((q1 - q0)[None])[0])
        t = np.arange(1, n + 1) / n
        Q = q0 + t[:, None] * (q1 - q0)
        coarse = np.flatnonzero(self._coarse_mask(n))
        okc = self.valid_batch(Q[coarse])
        if okc.all():
            rest = np.setdiff1d(np.arange(n), coarse, assume_unique=True)
            okr = self.valid_batch(Q[rest]) if rest.size else np.ones(0, dtype=bool)
            if okr.all():
                return 1.0
            first_bad = int(rest[np.argmin(okr)])
        else:
            first_bad = int(coarse[np.argmin(okc)])
            before = np.setdiff1d(np.arange(first_bad), coarse, assume_unique=True)
            if before.size:
                okb = self.valid_batch(Q[before])
                if not okb.all():
                    first_bad = int(before[np.argmin(okb)])
        return 0.0 if first_bad == 0 else float(t[first_bad - 1])

    def _edge_samples(self, A, B):
        """The sample layout of K edges A[k] -> B[k]: per sample its edge (``owner``), its index
        on that edge (``local``), its fraction ``t`` along the edge (1/n, 2/n, ..., 1) and whether
        it belongs to the coarse pass; ``n`` (K,) samples per edge."""
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        n = self.sample_counts(B - A)
        owner = np.repeat(np.arange(len(A)), n)
        local = np.arange(owner.size) - (np.cumsum(n) - n)[owner]
        t = (local + 1) / n[owner]
        coarse = ((local + 1) % self.stride == 0) | (local == n[owner] - 1)
        return A, B, n, owner, local, t, coarse

    def edges_valid_fraction(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """(K,) largest t in [0, 1] per edge such that the samples of A[k] -> A[k] + t (B[k] - A[k]) are
        valid (A[k] assumed valid); ``edge_valid_fraction`` for K edges in two batched calls.

        Coarse samples of every edge first; then, per edge, the fine samples before its first
        coarse failure (all of them when the coarse pass found none).
        """
        A, B, n, owner, local, t, coarse = self._edge_samples(A, B)
        first_bad = n.copy()  # per edge: index of its first invalid sample (n = none)
        idx = np.flatnonzero(coarse)
        ok = self.valid_batch(A[owner[idx]] + t[idx, None] * (B[owner[idx]] - A[owner[idx]]))
        np.minimum.at(first_bad, owner[idx[~ok]], local[idx[~ok]])
        idx = np.flatnonzero(~coarse & (local < first_bad[owner]))
        if idx.size:
            ok = self.valid_batch(A[owner[idx]] + t[idx, None] * (B[owner[idx]] - A[owner[idx]]))
            np.minimum.at(first_bad, owner[idx[~ok]], local[idx[~ok]])
        return first_bad / n

    def edges_valid(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """(K,) bool for K edges A[k] -> B[k] (A, B: (K, dof)).

        Two batched calls at most: the coarse samples of every edge, then the remaining samples
        of the edges that passed (most colliding edges are rejected by the first call).
        """
        A, B, n, owner, local, t, coarse = self._edge_samples(A, B)
        bad = np.zeros(len(A), dtype=bool)
        idx = np.flatnonzero(coarse)
        ok = self.valid_batch(A[owner[idx]] + t[idx, None] * (B[owner[idx]] - A[owner[idx]]))
        np.logical_or.at(bad, owner[idx], ~ok)
        idx = np.flatnonzero(~coarse & ~bad[owner])
        if idx.size:
            ok = self.valid_batch(A[owner[idx]] + t[idx, None] * (B[owner[idx]] - A[owner[idx]]))
            np.logical_or.at(bad, owner[idx], ~ok)
        return ~bad

    def path_valid(self, path: np.ndarray) -> bool:
        """True when every waypoint and every segment of ``path`` (M, dof) is valid (one call)."""
        path = np.asarray(path, dtype=float)
        if len(path) == 1:
            return self.valid(path[0])
        return bool(self.valid(path[0]) and self.edges_valid(path[:-1], path[1:]).all())
