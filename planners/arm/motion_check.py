"""Batched state and straight-edge checks in joint space for the planners.

A ``MotionChecker`` wraps a vectorized configuration test ``in_collision_batch(Q (N, dof)) ->
(N,) bool`` (the sphere checker in practice) together with the joint bounds, and optionally an
exact test ``confirm`` (FCL) that decides the states the first one flags: the first test is then
a screen that must never call free what ``confirm`` calls colliding. An edge ``q0 -> q1`` is
checked by sampling it at a fixed spacing and testing the samples in batched calls; several
edges go in one call. The spacing is measured either as the L2 joint distance (rad) or, given
per-joint ``weights`` (m/rad, e.g. the validator's ``motion_bound(robot).weights``), as the bound
``Σ_j w_j |Δq_j|`` (m) on how far any point of the robot moves. It counts calls and states so
planners can report where time went.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from .kernel_tables import EdgeRule, SphereTables, sphere_tables

# Most samples ``confirm`` decides per edge in one round (the window doubles from 1 while the
# exact test keeps calling flagged samples free).
_MAX_WINDOW = 32


class SphereSearch(NamedTuple):
    """A checker's tests as the compiled kernels run them: the scene's ``SphereChecker`` and
    whether edges are screened swept (spheres grown by half the motion between samples)."""

    spheres: Any
    swept: bool

    def tables(self) -> SphereTables | None:
        """The kernels' tables (None when every configuration collides)."""
        return sphere_tables(self.spheres, self.swept)

    def rule(self, step: float) -> EdgeRule:
        """The kernels' edge rule at sample spacing ``step`` (m)."""
        return EdgeRule(float(step), bool(self.swept))


class MotionChecker:
    """Vectorized validity of states and straight joint-space edges.

    ``in_collision_batch``: (N, dof) -> (N,) bool; ``lower``/``upper``: (dof,) joint bounds;
    ``step``: largest distance between consecutive checked samples of an edge: L2 joint distance
    (rad) when ``weights`` is None, else the point-displacement bound ``|Δq| · weights`` (m).
    A state is valid when within bounds and not in collision. Edges are checked coarse to fine:
    every ``stride``-th sample first, so a colliding edge usually costs a fraction of its samples.

    ``confirm``: optional exact test (N, dof) -> (N,) bool for the states ``in_collision_batch``
    flags. Along an edge only the first flagged sample is confirmed, then the next one if it
    was free, and so on (a few samples per edge and round, all edges in one call), so an edge
    that truly collides costs one exact check, not one per flagged sample.

    ``edges_free``: optional whole-edge screen ``(A (E, dof), B (E, dof), counts (E,)) -> (E,)
    bool`` that is True only for edges whose ``counts[e]`` steps are all free by
    ``in_collision_batch`` (the sphere kernel's ``edges_free``; swept or not). Edges it clears
    are valid at once; only the others are sampled here. ``first_hit``: optional ``(A, B, counts)
    -> (E,) int``, the index of each edge's first sample ``in_collision_batch`` flags (n when none),
    tested in order from the start (the sphere kernel's ``edges_first_hit``); with it, edges are
    never sampled in numpy, and with ``confirm`` each round confirms every edge's next flagged
    sample and resumes the edges whose flag FCL clears just after it.

    ``sphere_search``: for the sphere model alone, the same tests as the compiled kernels' tables
    (``SphereSearch``), so that RRT-Connect and the shortcutting run whole loops compiled. A
    checker's tests never change; ``with_step`` gives one with another edge step.
    """

    def __init__(self, in_collision_batch: Callable[[np.ndarray], np.ndarray], lower: np.ndarray,
                 upper: np.ndarray, step: float, weights: np.ndarray | None = None, stride: int = 8,
                 confirm: Callable[[np.ndarray], np.ndarray] | None = None,
                 edges_free: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None,
                 first_hit: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None,
                 sphere_search: SphereSearch | None = None) -> None:
        if not step > 0:
            raise ValueError(f"edge check step must be positive, got {step}")
        self._collide = in_collision_batch
        self._confirm = confirm
        self._edges_free = edges_free
        self._first_hit = first_hit
        self.weights = None if weights is None else np.asarray(weights, dtype=float)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.step = float(step)
        if stride < 1:
            raise ValueError(f"coarse stride must be >= 1, got {stride}")
        self.stride = int(stride)
        # For the sphere model alone: the same tests as compiled tables, so that a search or the
        # shortcutting can run its compiled loop (see rrt_connect, shortcut).
        self.sphere_search = sphere_search
        self.calls = 0
        self.states = 0
        self.time_s = 0.0
        self.confirmed_states = 0

    def with_step(self, step: float) -> MotionChecker:
        """A checker with the same tests and bounds whose edges are sampled every ``step`` (its own counters)."""
        return MotionChecker(self._collide, self.lower, self.upper, step, weights=self.weights, stride=self.stride,
                             confirm=self._confirm, edges_free=self._edges_free, first_hit=self._first_hit,
                             sphere_search=self.sphere_search)

    def valid_batch(self, Q: np.ndarray) -> np.ndarray:
        """(N,) bool: within bounds and collision-free, for configurations Q (N, dof)."""
        Q = np.asarray(Q, dtype=float)
        t0 = time.perf_counter()
        ok = np.all((Q >= self.lower - 1e-12) & (Q <= self.upper + 1e-12), axis=1)
        if ok.any():
            idx = np.flatnonzero(ok)
            hit = np.asarray(self._collide(Q[idx]), dtype=bool)
            if self._confirm is not None and hit.any():
                flagged = np.flatnonzero(hit)
                hit[flagged] = np.asarray(self._confirm(Q[idx[flagged]]), dtype=bool)
                self.confirmed_states += len(flagged)
            ok[idx] = ~hit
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

    def edge_valid(self, q0: np.ndarray, q1: np.ndarray) -> bool:
        """True when every sample of q0 -> q1 (q0 excluded) is valid."""
        return bool(self.edges_valid(np.asarray(q0, dtype=float)[None], np.asarray(q1, dtype=float)[None])[0])

    def edge_valid_fraction(self, q0: np.ndarray, q1: np.ndarray) -> float:
        """Largest t in [0, 1] such that the samples of q0 -> q0 + t (q1 - q0) are valid (q0 assumed valid)."""
        return float(self.edges_valid_fraction(np.asarray(q0, dtype=float)[None], np.asarray(q1, dtype=float)[None])[0])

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
        valid (A[k] assumed valid); the samples are 1/n, 2/n, ..., 1 of each edge."""
        n, first_bad = self._first_invalid(A, B, need_index=True)
        return first_bad / n

    def edges_valid(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """(K,) bool for K edges A[k] -> B[k] (A, B: (K, dof)); A[k] itself is not checked."""
        n, first_bad = self._first_invalid(A, B, need_index=False)
        return first_bad == n

    def _first_invalid(self, A, B, need_index: bool) -> tuple[np.ndarray, np.ndarray]:
        """Samples per edge n (K,) and the index of each edge's first invalid sample (n when none).

        Without ``need_index`` an invalid edge may get any index below n: the whole-edge screen
        settles the edges it clears, the rest are walked (in order, or ``_sampled_first_invalid``).
        With ``need_index`` and the in-order walk ``first_hit``, every edge is walked directly.
        """
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        n = self.sample_counts(B - A)
        if self._edges_free is None:
            return n, self._sampled_first_invalid(A, B)[1]
        t0 = time.perf_counter()
        # The bounds are a box, so an edge is inside when both of its ends are.
        inside = (np.all((A >= self.lower - 1e-12) & (A <= self.upper + 1e-12), axis=1)
                  & np.all((B >= self.lower - 1e-12) & (B <= self.upper + 1e-12), axis=1))
        if need_index and self._first_hit is not None:
            # The in-order walk finds the index anyway, and an edge the whole-edge screen clears
            # has no flagged sample for it either (the screen's spheres contain the walk's): the
            # screen would only add work.
            first_bad = np.zeros(len(A), dtype=int)
            rest = np.flatnonzero(inside)
            if rest.size:
                first_bad[rest] = self._first_confirmed_hit(A[rest], B[rest], n[rest])
            self.time_s += time.perf_counter() - t0
            return n, first_bad
        free = np.zeros(len(A), dtype=bool)
        if inside.any():
            free[inside] = self._edges_free(A[inside], B[inside], n[inside])
        self.calls += 1
        self.states += int(n[inside].sum())
        self.time_s += time.perf_counter() - t0
        first_bad = np.where(free, n, 0)
        rest = np.flatnonzero(~free & inside)
        if rest.size and (need_index or self._confirm is not None):
            if self._first_hit is None:
                first_bad[rest] = self._sampled_first_invalid(A[rest], B[rest])[1]
            else:
                first_bad[rest] = self._first_confirmed_hit(A[rest], B[rest], n[rest])
        return n, first_bad

    def _first_confirmed_hit(self, A: np.ndarray, B: np.ndarray, n: np.ndarray) -> np.ndarray:
        """First invalid sample per edge (n when none) with the in-order screen ``first_hit``
        and, when given, ``confirm`` deciding each flagged sample (edges in bounds)."""
        t0 = time.perf_counter()
        if self._confirm is None:
            out = np.asarray(self._first_hit(A, B, n), dtype=int)
            self.calls += 1
            self.states += int(np.minimum(out + 1, n).sum())
            self.time_s += time.perf_counter() - t0
            return out
        out = n.copy()
        base = np.zeros(len(A), dtype=int)  # samples before ``base`` are decided free
        window = np.ones(len(A), dtype=int)  # samples ``confirm`` decides per edge and round
        live = np.arange(len(A))
        D = B - A
        while live.size:
            # The rest of edge e, from sample base[e] on, as an edge of its own with the same samples.
            b, m = base[live], n[live]
            start = A[live] + (b / m)[:, None] * D[live] if b.any() else A[live]
            k = b + np.asarray(self._first_hit(start, B[live], m - b), dtype=int)
            self.calls += 1
            self.states += int(np.minimum(k + 1, m).sum() - b.sum())
            flagged = k < m
            live, k = live[flagged], k[flagged]
            if not live.size:
                break
            first, span = self._confirm_windows(A, D, n, live, k, window[live])
            got = first < n[live]
            out[live[got]] = first[got]
            base[live[~got]] = k[~got] + span[~got]
            live = live[~got]
            window[live] = np.minimum(2 * window[live], _MAX_WINDOW)
            live = live[base[live] < n[live]]
        self.time_s += time.perf_counter() - t0
        return out

    def _confirm_windows(self, A: np.ndarray, D: np.ndarray, n: np.ndarray, live: np.ndarray, k: np.ndarray,
                         width: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``confirm`` on samples k[i] .. k[i] + span[i] - 1 of each edge live[i] (span = ``width``
        clipped to the edge), all in one call; returns (first colliding sample, or n when none;
        span) per edge.

        Why windows: where the spheres flag a free stretch (a false contact), deciding one flagged
        sample per round costs one sphere call and one FCL call per sample of the stretch; the
        window doubles while FCL keeps answering free, so such a stretch costs a few rounds. The
        answer is the same: a sample the screen calls free is free for ``confirm`` too (the
        screen's contract), so the first sample ``confirm`` rejects is the first flagged one it
        rejects.
        """
        e_n = n[live]
        span = np.minimum(width, e_n - k)
        owner = np.repeat(np.arange(len(live)), span)
        j = np.repeat(k, span) + np.arange(int(span.sum())) - np.repeat(np.cumsum(span) - span, span)
        e = live[owner]
        hit = np.asarray(self._confirm(A[e] + ((j + 1) / n[e])[:, None] * D[e]), dtype=bool)
        self.confirmed_states += len(j)
        first = e_n.copy()
        rows = np.flatnonzero(hit)
        edges, at = np.unique(owner[rows], return_index=True)  # rows ascend: at is each edge's first hit
        first[edges] = j[rows[at]]
        return first, span

    def _sampled_first_invalid(self, A, B):
        """Per edge the index of its first invalid sample (n when none): (n, first_bad).

        Coarse samples of every edge in one screening call, then the fine samples before each
        edge's first coarse failure in a second one (most colliding edges are settled by the
        first). With ``confirm``, flagged samples are decided in order along their edge.
        """
        A, B, n, owner, local, t, coarse = self._edge_samples(A, B)
        first_bad = n.copy()
        for idx in (np.flatnonzero(coarse), None):
            if idx is None:
                idx = np.flatnonzero(~coarse & (local < first_bad[owner]))
                if not idx.size:
                    break
            Q = A[owner[idx]] + t[idx, None] * (B[owner[idx]] - A[owner[idx]])
            t0 = time.perf_counter()
            inside = np.all((Q >= self.lower - 1e-12) & (Q <= self.upper + 1e-12), axis=1)
            flagged = ~inside
            if inside.any():
                k = np.flatnonzero(inside)
                flagged[k] = np.asarray(self._collide(Q[k]), dtype=bool)
            self.calls += 1
            self.states += len(Q)
            if self._confirm is None:
                np.minimum.at(first_bad, owner[idx[flagged]], local[idx[flagged]])
            else:
                # Out of bounds is invalid for sure; the screen's flags still need the exact test.
                sure = ~inside
                np.minimum.at(first_bad, owner[idx[sure]], local[idx[sure]])
                self._confirm_in_order(Q, idx[flagged & inside], np.flatnonzero(flagged & inside), owner, local,
                                       first_bad)
            self.time_s += time.perf_counter() - t0
        return n, first_bad

    def _confirm_in_order(self, Q, cand, rows, owner, local, first_bad) -> None:
        """Lower ``first_bad`` (in place) with the flagged samples ``cand`` (global sample ids, sorted
        by edge then position; ``rows`` their rows in Q) that the exact test confirms, trying per
        edge the earliest undecided ones first (1, 2, 4, … per edge and round)."""
        per_round = 1
        while cand.size:
            live = local[cand] < first_bad[owner[cand]]
            cand, rows = cand[live], rows[live]
            if not cand.size:
                return
            e = owner[cand]
            # Rank of each candidate among its edge's remaining candidates (cand is sorted by edge).
            start = np.flatnonzero(np.r_[True, e[1:] != e[:-1]])
            rank = np.arange(len(cand)) - np.repeat(start, np.diff(np.r_[start, len(cand)]))
            now = rank < per_round
            hit = np.asarray(self._confirm(Q[rows[now]]), dtype=bool)
            self.confirmed_states += int(now.sum())
            np.minimum.at(first_bad, e[now][hit], local[cand[now][hit]])
            cand, rows = cand[~now], rows[~now]
            per_round *= 2

    def path_valid(self, path: np.ndarray) -> bool:
        """True when every waypoint and every segment of ``path`` (M, dof) is valid (one call)."""
        path = np.asarray(path, dtype=float)
        if len(path) == 1:
            return self.valid(path[0])
        return bool(self.valid(path[0]) and self.edges_valid(path[:-1], path[1:]).all())
