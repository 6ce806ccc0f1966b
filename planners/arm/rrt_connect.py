"""RRT-Connect in numpy with batched edge checks (Kuffner & LaValle, ICRA 2000).

Two trees grow towards each other: the active tree takes one ``extend`` step of length at most
``range`` towards a uniform sample; the other tree then tries to ``connect`` to the new node
greedily. The greedy connect checks the whole straight segment in ONE batched call and keeps its
valid prefix, adding nodes every ``range`` rad along it, so the Python work per iteration is two
nearest-neighbour queries and two checker calls. The goal tree is a forest rooted at every goal
configuration, so goal sets cost nothing extra. Trees live in preallocated arrays; the nearest
neighbour is a brute-force squared-distance argmin (fast enough for the few thousand nodes these
problems need).

Two growth rules beside the classic one (``RRTConnectSearchSettings``):

- ``extend_prefix``: an extension whose edge collides keeps its free prefix, as the connect
  does (the "connect" rule of Kuffner & LaValle applied to the extension, cut at ``range``).
  Starts and goals in tight spots (a grasp between a shelf's boards, an arm tucked against the
  body) leave almost no free edge of a full ``range`` step: on MBM Fetch bookshelf problems none
  of 800,000 samples grew either tree past its root, so the search never left the ends.
- ``domain_radius``: dynamic-domain sampling (Yershova, Jaillet, Siméon & LaValle, ICRA 2005;
  ``kernel_tables.Domain``): a sample farther than its nearest node's radius is skipped.

Batched mode (``batch`` > 1, the planner's default): each iteration extends the active tree
towards ``batch`` samples and greedily connects the other tree to every new node, the edges of
each step checked in one call. Python-side checkers have a large fixed cost per call (batched
FK, numpy set-up), so fewer, larger calls find paths in a fraction of the time.

Compiled mode (a checker on the sphere model alone, ``MotionChecker.sphere_search``): one sample
per iteration, the whole loop one numba call per block of 256 samples (``_rrt_kernel``), about
5 µs an iteration on the Panda instead of ~100 µs; it finds exactly the path of the classic
numpy loop on the same samples (``tests/arm_reference.py``, the reference it is tested against),
and ``max_iterations`` then counts ``batch`` samples per iteration, so budgets mean the same work
in both modes.

``RRTConnectSearch`` is the pipeline's ``Search`` (``search.py``) over ``plan_rrt_connect``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pydantic import Field

from .kernel_tables import UNIFORM, Domain, Growth, Tree, Trees
from .motion_check import MotionChecker
from .search import IterationBudgets, SearchOutcome, SearchRequest
from .settings import Settings


@dataclass
class RRTConnectStats:
    """One search's counts: iterations run, nodes of each tree, whether the direct edge was taken,
    and the index of the goal reached (-1 when none)."""

    iterations: int = 0
    nodes_start_tree: int = 0
    nodes_goal_tree: int = 0
    direct: bool = False
    goal_index: int = -1

    def then(self, later: RRTConnectStats) -> RRTConnectStats:
        """Over two attempts: iterations add up, the rest is the later search's."""
        return replace(later, iterations=self.iterations + later.iterations)

    def as_dict(self) -> dict:
        return {"iterations": self.iterations, "tree_nodes": self.nodes_start_tree + self.nodes_goal_tree,
                "direct": self.direct}


class RRTConnectSearchSettings(Settings):
    """RRT-Connect's search settings (Kuffner & LaValle 2000)."""

    range: float = Field(1.0, gt=0.0, description="extend step (rad, L2 in joint space)")
    try_direct: bool = Field(True, description="test the straight start-goal edges first")
    batch: int = Field(16, ge=1, le=1024,
                       description="extensions and greedy connects per iteration, checked in one call")
    # 8192 (131k compiled samples; with extend_prefix a few seconds on the Fetch): on the hard MBM
    # Fetch problems the sphere model alone is where the time pays (A/B, this stop's note: 2048
    # then FCL solved 11 of 52, 8192 then FCL 23); a search it finds early is the same (samples
    # come in blocks of 256 from one stream).
    sphere_first_iterations: int = Field(
        8192, ge=0, description="iterations of the first search on the sphere model alone (0: none)")
    restart_iterations: int = Field(
        200, ge=0, description="iterations before a restart, doubling at each (0: one search to the deadline)")
    continue_trees: bool = Field(
        True, description="the first search with FCL confirming grows the sphere-only search's trees further")
    # On: the MBM Fetch split went from 71-77 % to 88 %, Baxter from 48 % to 84 %, the UR5 from 96
    # to 99 % (same run), the catalog Panda's p95 from 417 to 165 ms (A/B in this stop's note).
    extend_prefix: bool = Field(
        True, description="an extension whose edge collides keeps its free prefix (as a connect does)")
    # Off: on 52 hard MBM Fetch problems radius 4 (VAMP's default) solved as many as without.
    domain_radius: float | None = Field(
        None, gt=0.0, description="dynamic-domain sampling: a failed extension bounds its node's sampling radius "
                                  "to this (rad, L2; None: uniform sampling)")
    domain_alpha: float = Field(1e-4, gt=0.0, lt=1.0, description="dynamic domain: relative change of a bounded "
                                                                  "radius per extension from its node")
    domain_min_radius: float = Field(1.0, gt=0.0, description="dynamic domain: smallest sampling radius (rad, L2)")


class _Tree:
    """Nodes (n, dof) with parent indices (-1 for a root) and dynamic-domain radii (inf: unbounded)."""

    def __init__(self, roots: np.ndarray, capacity: int = 4096) -> None:
        roots = np.atleast_2d(roots)
        dof = roots.shape[1]
        self.nodes = np.empty((max(capacity, 2 * len(roots)), dof))
        self.parent = np.empty(len(self.nodes), dtype=np.int64)
        self.root_id = np.empty(len(self.nodes), dtype=np.int64)
        self.radius = np.full(len(self.nodes), np.inf)
        self.columns = np.empty((dof, len(self.nodes)))  # the nodes joint-major (kernel_tables.Tree)
        self.n = len(roots)
        self.nodes[: self.n] = roots
        self.columns[:, : self.n] = roots.T
        self.parent[: self.n] = -1
        self.root_id[: self.n] = np.arange(self.n)

    def nearest(self, q: np.ndarray) -> int:
        d = self.nodes[: self.n] - q
        return int(np.einsum("ij,ij->i", d, d).argmin())

    def nearest_many(self, Q: np.ndarray) -> np.ndarray:
        """Index of the nearest node (K,) for each of the points Q (K, dof), in one product."""
        X = self.nodes[: self.n]
        d = np.einsum("ij,ij->i", X, X)[None, :] - 2.0 * (Q @ X.T)
        return d.argmin(axis=1)

    def reserve(self, extra: int) -> None:
        """Room for at least ``extra`` more nodes (capacity doubled as often as needed)."""
        while self.n + extra > len(self.nodes):
            self._grow()

    def _grow(self) -> None:
        grow = len(self.nodes)
        self.nodes = np.concatenate([self.nodes, np.empty_like(self.nodes[:grow])])
        self.parent = np.concatenate([self.parent, np.empty_like(self.parent[:grow])])
        self.root_id = np.concatenate([self.root_id, np.empty_like(self.root_id[:grow])])
        self.radius = np.concatenate([self.radius, np.full(grow, np.inf)])
        self.columns = np.concatenate([self.columns, np.empty_like(self.columns)], axis=1)

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.n == len(self.nodes):
            self._grow()
        i = self.n
        self.nodes[i] = q
        self.columns[:, i] = q
        self.parent[i] = parent
        self.root_id[i] = self.root_id[parent]
        self.radius[i] = np.inf
        self.n += 1
        return i

    def arrays(self) -> Tree:
        """The compiled loop's view of this tree."""
        return Tree(self.nodes, self.columns, self.parent, self.radius)

    def index_roots(self) -> None:
        """Recompute ``root_id`` from the parents (the compiled loop does not keep it); a parent
        always comes before its children."""
        for i in range(self.n):
            p = int(self.parent[i])
            self.root_id[i] = i if p < 0 else self.root_id[p]

    def branch(self, i: int) -> np.ndarray:
        """Nodes from node ``i`` back to its root, (k, dof)."""
        out = []
        while i >= 0:
            out.append(self.nodes[i])
            i = int(self.parent[i])
        return np.array(out)


@dataclass(frozen=True)
class RRTConnectTrees:
    """The two trees of a search: ``start`` rooted at the start, ``goals`` a forest rooted at the
    goals (in their order). A search given them grows them further (in place)."""

    start: _Tree
    goals: _Tree

    @classmethod
    def rooted(cls, start: np.ndarray, goals: np.ndarray) -> RRTConnectTrees:
        """Fresh trees: the start (dof,) alone, and one root per goal (G, dof)."""
        return cls(_Tree(np.asarray(start, dtype=float)[None], capacity=1024), _Tree(goals, capacity=1024))

    def fits(self, start: np.ndarray, goals: np.ndarray) -> bool:
        """Whether these trees are rooted at exactly ``start`` and ``goals``."""
        g = self.goals.nodes[: len(goals)]
        return (np.array_equal(self.start.nodes[0], start) and len(goals) <= self.goals.n
                and bool(np.all(self.goals.parent[: len(goals)] == -1)) and np.array_equal(g, goals)
                and bool(np.all(self.goals.parent[len(goals): self.goals.n] >= 0)))


def plan_rrt_connect(start: np.ndarray, goals: np.ndarray, checker: MotionChecker, rng: np.random.Generator,
                     deadline: float, step_range: float = 1.0, try_direct: bool = True,
                     max_iterations: int = 1_000_000, batch: int = 1,
                     trees: RRTConnectTrees | None = None,
                     domain: Domain = UNIFORM,
                     extend_prefix: bool = False) -> tuple[np.ndarray | None, RRTConnectStats]:
    """A path (M, dof) from ``start`` (dof,) to one of ``goals`` (G, dof), or None at ``deadline``.

    ``deadline`` is a ``time.perf_counter()`` value; ``step_range`` is the extend step (rad,
    L2). Start and goals must be valid (the caller checks). Samples are drawn from ``rng``
    uniformly inside the checker's bounds. Each iteration extends the active tree towards
    ``batch`` samples at once and connects the other tree to every new node, all edges of a step
    in one batched check (fewer, larger checker calls; ``max_iterations`` counts these batched
    iterations; ``batch`` = 1 is classic RRT-Connect). A checker on the sphere model alone runs
    the compiled classic loop instead, ``max_iterations · batch`` samples at most.

    ``trees``: trees rooted at ``start`` and ``goals`` to grow further (in place; every node must
    be valid for ``checker`` and every edge to its parent too), e.g. those of a search on the
    sphere model alone, which FCL accepts as they are; None: fresh trees.
    """
    if batch < 1:
        raise ValueError(f"batch must be >= 1, got {batch}")
    stats = RRTConnectStats()
    start = np.asarray(start, dtype=float)
    goals = np.atleast_2d(np.asarray(goals, dtype=float))
    if trees is None:
        trees = RRTConnectTrees.rooted(start, goals)
    elif not trees.fits(start, goals):
        raise ValueError("trees to resume must be rooted at the request's start and goals")
    if try_direct:
        ok = checker.edges_valid(np.broadcast_to(start, goals.shape), goals)
        if ok.any():
            g = int(np.flatnonzero(ok)[np.argmin(np.linalg.norm(goals[ok] - start, axis=1))])
            stats.direct = True
            stats.goal_index = g
            return np.vstack([start, goals[g]]), stats
    if checker.sphere_search is not None:
        return _plan_compiled(trees, checker, rng, deadline, step_range, max_iterations * batch, stats, domain,
                              extend_prefix)
    return _plan_batched(trees, checker, rng, deadline, step_range, max_iterations, batch, stats, domain,
                         extend_prefix)


# Samples per compiled call: the deadline is read between calls (a call takes a few ms at most).
_BLOCK = 256


def _plan_compiled(trees_in: RRTConnectTrees, checker: MotionChecker, rng: np.random.Generator, deadline: float,
                   step_range: float, max_samples: int, stats: RRTConnectStats, domain: Domain,
                   extend_prefix: bool) -> tuple[np.ndarray | None, RRTConnectStats]:
    """Classic RRT-Connect (one sample per iteration) in one compiled loop on the sphere model
    (``_rrt_kernel``), for a checker without FCL confirmation; ``max_samples`` iterations at most.

    Samples are drawn as the classic numpy loop of ``tests/arm_reference.py`` draws them (blocks
    of 256 from ``rng``), and the kernel applies the same tests, so both find the same path.
    """
    from . import _rrt_kernel as K

    tables = checker.sphere_search.tables()
    lo, hi = checker.lower, checker.upper
    dof = len(lo)
    if tables is None:
        return None, stats
    rule = checker.sphere_search.rule(checker.step)
    # A connect adds one node per ``step_range`` of its prefix: at most the box's diagonal's worth.
    growth = Growth(float(step_range), int(np.ceil(np.linalg.norm(hi - lo) / step_range)) + 2, extend_prefix)
    trees = [trees_in.start, trees_in.goals]
    start_active = True
    done = 0
    while done < max_samples and time.perf_counter() < deadline:
        samples = rng.uniform(lo, hi, size=(_BLOCK, dof))[: max_samples - done]
        k = 0
        while True:
            ts, tg = trees
            status, k, ts.n, tg.n, start_active, i_s, i_g = K.rrt_connect_block(
                Trees(ts.arrays(), tg.arrays()), ts.n, tg.n, start_active, samples, k, growth, domain, rule, tables)
            if status != K.FULL:
                break
            for t in trees:
                t.reserve(growth.max_connect_nodes + 1)
        checker.calls += 1
        stats.iterations += k
        done += k
        if status == K.CONNECTED:
            ts, tg = trees
            branch_s, branch_g = ts.branch(i_s), tg.branch(i_g)
            # The connect's last node repeats the extension's new node: keep the extension's.
            if start_active:
                path = np.vstack([branch_s[::-1], branch_g[1:]])
            else:
                path = np.vstack([branch_s[1:][::-1], branch_g])
            root = i_g
            while tg.parent[root] >= 0:
                root = int(tg.parent[root])
            stats.goal_index = root
            stats.nodes_start_tree, stats.nodes_goal_tree = ts.n, tg.n
            return path, stats
    stats.nodes_start_tree, stats.nodes_goal_tree = trees[0].n, trees[1].n
    return None, stats


def _plan_batched(trees: RRTConnectTrees, checker: MotionChecker, rng: np.random.Generator,
                  deadline: float, step_range: float, max_iterations: int, k: int, stats: RRTConnectStats,
                  domain: Domain, extend_prefix: bool) -> tuple[np.ndarray | None, RRTConnectStats]:
    """RRT-Connect with ``k`` extensions and ``k`` greedy connects per iteration (see ``plan_rrt_connect``)."""
    ta, tb = trees.start, trees.goals
    tb.index_roots()  # trees grown by the compiled loop have no root ids
    a_is_start = True
    lo, hi = checker.lower, checker.upper
    while stats.iterations < max_iterations and time.perf_counter() < deadline:
        stats.iterations += 1
        near, q_new = _extend_batch(ta, rng.uniform(lo, hi, size=(k, len(lo))), checker, step_range, domain,
                                    extend_prefix)
        if len(near):
            new_ids = [ta.add(q, int(i)) for q, i in zip(q_new, near, strict=True)]
            joined = _connect_batch(tb, ta.nodes[new_ids], checker, step_range)
            if joined is not None:
                e, j = joined
                i_new = new_ids[e]
                path_a = ta.branch(i_new)[::-1]
                path_b = tb.branch(j)[1:]
                if a_is_start:
                    path = np.vstack([path_a, path_b])
                    stats.goal_index = int(tb.root_id[j])
                else:
                    path = np.vstack([path_b[::-1], path_a[::-1]])
                    stats.goal_index = int(ta.root_id[i_new])
                stats.nodes_start_tree = ta.n if a_is_start else tb.n
                stats.nodes_goal_tree = tb.n if a_is_start else ta.n
                return path, stats
        ta, tb = tb, ta
        a_is_start = not a_is_start
    stats.nodes_start_tree = ta.n if a_is_start else tb.n
    stats.nodes_goal_tree = tb.n if a_is_start else ta.n
    return None, stats


def _extend_batch(ta: _Tree, targets: np.ndarray, checker: MotionChecker, step_range: float, domain: Domain,
                  extend_prefix: bool) -> tuple[np.ndarray, np.ndarray]:
    """Extensions of ``ta`` towards ``targets`` (k, dof): the nearest node of each kept one (m,) and
    its new node (m, dof). Targets outside their nearest node's domain are dropped; an edge that
    collides is dropped or, with ``extend_prefix``, cut to its free prefix; radii are updated in
    the targets' order (``_rrt_kernel.widen_domain``)."""
    near = ta.nearest_many(targets)
    delta = targets - ta.nodes[near]
    dist = np.sqrt(np.einsum("ij,ij->i", delta, delta))
    inside = dist <= ta.radius[near]
    near, delta, dist = near[inside], delta[inside], dist[inside]
    scale = np.minimum(1.0, step_range / np.maximum(dist, 1e-12))
    q_new = ta.nodes[near] + delta * scale[:, None]
    ok = checker.edges_valid(ta.nodes[near], q_new)
    if np.isfinite(domain.radius):
        from ._rrt_kernel import widen_domain

        for i, good in zip(near, ok, strict=True):
            widen_domain(ta.radius, int(i), bool(good), domain)
    if extend_prefix and not ok.all():
        bad = np.flatnonzero(~ok)
        frac = checker.edges_valid_fraction(ta.nodes[near[bad]], q_new[bad])
        q_new[bad] = ta.nodes[near[bad]] + (q_new[bad] - ta.nodes[near[bad]]) * frac[:, None]
        ok[bad] = frac > 0.0
    return near[ok], q_new[ok]


def _connect_batch(tb: _Tree, targets_b: np.ndarray, checker: MotionChecker,
                   step_range: float) -> tuple[int, int] | None:
    """Greedy connects of ``tb`` to each of ``targets_b`` (m, dof) along their valid prefixes,
    nodes every ``step_range``; (index of the first target reached, its last node) or None."""
    near_b = tb.nearest_many(targets_b)
    q_from = tb.nodes[near_b].copy()
    frac = checker.edges_valid_fraction(q_from, targets_b)
    for e in np.flatnonzero(frac > 0.0):
        seg = targets_b[e] - q_from[e]
        length = float(np.sqrt(seg @ seg)) * frac[e]
        m = max(1, int(np.ceil(length / step_range)))
        j = int(near_b[e])
        for s in range(1, m + 1):
            j = tb.add(q_from[e] + seg * (frac[e] * s / m), j)
        if frac[e] >= 1.0:
            return int(e), j
    return None


class RRTConnectSearch:
    """RRT-Connect as the pipeline's ``Search``: ``plan_rrt_connect`` with ``settings``, a fresh
    ``numpy`` generator from the request's seed, and iteration budgets."""

    def __init__(self, settings: RRTConnectSearchSettings) -> None:
        self.settings = settings
        self.budgets = IterationBudgets(settings.sphere_first_iterations, settings.restart_iterations)
        r = settings.domain_radius
        self.domain = UNIFORM if r is None else Domain(r, settings.domain_alpha,
                                                                        min(settings.domain_min_radius, r))

    def __call__(self, request: SearchRequest) -> SearchOutcome:
        """One search; without a path, its trees are the outcome's ``resume`` (a request passing
        them back continues them rather than starting over)."""
        s = self.settings
        resumed = s.continue_trees and isinstance(request.resume, RRTConnectTrees)
        trees = request.resume if resumed else RRTConnectTrees.rooted(request.start, request.goals)
        path, stats = plan_rrt_connect(request.start, request.goals, request.checker,
                                       np.random.default_rng(request.seed), request.deadline, step_range=s.range,
                                       try_direct=s.try_direct and not request.segment_repair and not resumed,
                                       batch=s.batch, max_iterations=request.max_iterations or 1_000_000, trees=trees,
                                       domain=self.domain, extend_prefix=s.extend_prefix)
        return SearchOutcome(path, stats, resume=trees if path is None and s.continue_trees else None)
