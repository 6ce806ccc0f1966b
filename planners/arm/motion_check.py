"""Batched state and straight-edge checks in joint space for the planners.

A ``MotionChecker`` wraps any vectorized configuration checker
``in_collision_batch(Q (N, dof)) -> (N,) bool`` (the sphere checker in practice) together with
the joint bounds. An edge ``q0 -> q1`` is checked by sampling it at a joint-space step (L2 norm,
rad) and testing every sample in ONE batched call; several edges can go in one call too. It
counts calls and states so planners can report where time went.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


class MotionChecker:
    """Vectorized validity of states and straight joint-space edges.

    ``in_collision_batch``: (N, dof) -> (N,) bool; ``lower``/``upper``: (dof,) joint bounds;
    ``step``: largest L2 joint distance (rad) between consecutive checked samples of an edge.
    A state is valid when within bounds and not in collision.
    """

    def __init__(self, in_collision_batch: Callable[[np.ndarray], np.ndarray], lower: np.ndarray,
                 upper: np.ndarray, step: float) -> None:
        if not step > 0:
            raise ValueError(f"edge check step must be positive, got {step}")
        self._collide = in_collision_batch
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.step = float(step)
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

    def valid(self, q: np.ndarray) -> bool:
        return bool(self.valid_batch(np.asarray(q, dtype=float)[None])[0])

    def samples_of(self, q0: np.ndarray, q1: np.ndarray, include_start: bool = False) -> np.ndarray:
        """Samples along q0 -> q1 at ``step`` spacing, q1 included, (k, dof); q0 only if asked."""
        n = max(1, int(np.ceil(np.linalg.norm(q1 - q0) / self.step)))
        t = np.arange(0 if include_start else 1, n + 1) / n
        return q0 + t[:, None] * (q1 - q0)

    def edge_valid(self, q0: np.ndarray, q1: np.ndarray) -> bool:
        """True when every sample of q0 -> q1 (q0 excluded) is valid."""
        return bool(self.valid_batch(self.samples_of(q0, q1)).all())

    def edge_valid_fraction(self, q0: np.ndarray, q1: np.ndarray) -> float:
        """Largest t in [0, 1] such that the samples of q0 -> q0 + t (q1 - q0) are valid (q0 assumed valid)."""
        n = max(1, int(np.ceil(np.linalg.norm(q1 - q0) / self.step)))
        t = np.arange(1, n + 1) / n
        ok = self.valid_batch(q0 + t[:, None] * (q1 - q0))
        if ok.all():
            return 1.0
        first_bad = int(np.argmin(ok))
        return 0.0 if first_bad == 0 else float(t[first_bad - 1])

    def edges_valid(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """(K,) bool for K edges A[k] -> B[k] (A, B: (K, dof)), all samples in one batched call."""
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        n = np.maximum(1, np.ceil(np.linalg.norm(B - A, axis=1) / self.step).astype(int))
        owner = np.repeat(np.arange(len(A)), n)
        # Per-sample fraction along its own edge: 1/n, 2/n, ..., 1.
        start = np.cumsum(n) - n
        t = (np.arange(owner.size) - start[owner] + 1) / n[owner]
        Q = A[owner] + t[:, None] * (B[owner] - A[owner])
        ok = self.valid_batch(Q)
        bad = np.zeros(len(A), dtype=bool)
        np.logical_or.at(bad, owner, ~ok)
        return ~bad

    def path_valid(self, path: np.ndarray) -> bool:
        """True when every waypoint and every segment of ``path`` (M, dof) is valid (one call)."""
        path = np.asarray(path, dtype=float)
        if len(path) == 1:
            return self.valid(path[0])
        return bool(self.valid(path[0]) and self.edges_valid(path[:-1], path[1:]).all())
