"""Reference RRT-Connect: the classic numpy loop the compiled kernel (``arm._rrt_kernel``) is tested against.

Kuffner & LaValle 2000, one sample per iteration, written plainly: extend the active tree one
step of at most ``step_range`` towards a uniform sample, then connect the other tree greedily to
the new node along its valid prefix (``MotionChecker.edge_valid_fraction``), nodes every
``step_range`` along it, then swap the trees. Samples are drawn in blocks of 256 from ``rng``, as
the compiled search draws them. Options, as in the product: an extension whose edge collides
keeps its free prefix (``extend_prefix``), and dynamic-domain sampling (``domain``: a sample
farther than its nearest node's radius is skipped; radii per Yershova et al. 2005).
Kept in tests only: the product runs the compiled loop (sphere
model) or the batched numpy loop (``plan_rrt_connect``).
"""

from __future__ import annotations

import numpy as np
from motionkit.planners.arm.kernel_tables import UNIFORM, Domain
from motionkit.planners.arm.rrt_connect import RRTConnectStats, _Tree


def _connect(tb, q_new: np.ndarray, checker, step_range: float) -> tuple[int, bool]:
    """Greedy connect of ``tb`` to ``q_new``: (last node added or the nearest, reached)."""
    j_near = tb.nearest(q_new)
    q_from = tb.nodes[j_near]
    frac = checker.edge_valid_fraction(q_from, q_new)
    j = j_near
    if frac > 0.0:
        seg = q_new - q_from
        m = max(1, int(np.ceil(float(np.sqrt(seg @ seg)) * frac / step_range)))
        for s in range(1, m + 1):
            j = tb.add(q_from + seg * (frac * s / m), j)
    return j, frac >= 1.0


def _new_radius(r: float, ok: bool, domain: Domain) -> float:
    """A node's sampling radius after an extension from it succeeded (``ok``) or failed."""
    if ok:
        return r * (1.0 + domain.alpha) if np.isfinite(r) else r
    return domain.radius if not np.isfinite(r) else max(r * (1.0 - domain.alpha), domain.min_radius)


def classic_rrt_connect(start: np.ndarray, goals: np.ndarray, checker, rng: np.random.Generator,
                        step_range: float = 1.0, max_iterations: int = 1_000_000, extend_prefix: bool = False,
                        domain: Domain = UNIFORM):
    """(path (M, dof) or None, ``RRTConnectStats``) of the classic loop, at most ``max_iterations``."""
    stats = RRTConnectStats()
    ta, tb = _Tree(np.asarray(start, dtype=float)[None]), _Tree(np.atleast_2d(goals))
    a_is_start = True
    lo, hi = checker.lower, checker.upper
    samples, k = rng.uniform(lo, hi, size=(256, len(lo))), 0
    while stats.iterations < max_iterations:
        stats.iterations += 1
        if k == 256:
            samples, k = rng.uniform(lo, hi, size=(256, len(lo))), 0
        q_rand = samples[k]
        k += 1
        i_near = ta.nearest(q_rand)
        q_near = ta.nodes[i_near]
        delta = q_rand - q_near
        dist = float(np.sqrt(delta @ delta))
        q_new = q_rand if dist <= step_range else q_near + delta * (step_range / dist)
        ok = False
        if dist <= ta.radius[i_near]:
            ok = checker.edge_valid(q_near, q_new)
            ta.radius[i_near] = _new_radius(float(ta.radius[i_near]), ok, domain)
            if not ok and extend_prefix:
                frac = checker.edge_valid_fraction(q_near, q_new)
                q_new, ok = q_near + (q_new - q_near) * frac, frac > 0.0
        if ok:
            i_new = ta.add(q_new, i_near)
            j, reached = _connect(tb, q_new, checker, step_range)
            if reached:
                path_a, path_b = ta.branch(i_new)[::-1], tb.branch(j)[1:]
                path = np.vstack([path_a, path_b]) if a_is_start else np.vstack([path_b[::-1], path_a[::-1]])
                stats.goal_index = int(tb.root_id[j]) if a_is_start else int(ta.root_id[i_new])
                stats.nodes_start_tree, stats.nodes_goal_tree = (ta.n, tb.n) if a_is_start else (tb.n, ta.n)
                return path, stats
        ta, tb = tb, ta
        a_is_start = not a_is_start
    stats.nodes_start_tree, stats.nodes_goal_tree = (ta.n, tb.n) if a_is_start else (tb.n, ta.n)
    return None, stats
