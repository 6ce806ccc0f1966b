"""Compiled (numba) RRT-Connect on the sphere model: the search loop with its edge checks inlined.

Private to ``rrt_connect.py``, imported when the first compiled search runs. One call runs
classic RRT-Connect iterations (Kuffner & LaValle 2000: extend the active tree one step towards
a sample, then greedily connect the other tree to the new node, then swap the trees) over a
block of pre-drawn samples, with the sphere kernel's own edge tests (``_sphere_kernel``):

- an extension q_near → q_new is kept when ``edges_free`` clears it, swept by default (every
  sphere grown by half the largest point motion between samples, so the continuous motion is
  free too); with ``Growth.extend_prefix`` an extension it rejects keeps its valid prefix, as a
  connect does; a sample outside its nearest node's dynamic domain (``Domain``) is skipped;
- a connect q_from → q_new keeps its valid prefix: the samples before ``edges_first_hit``'s
  first flagged one, tested in order from q_from (the rule of
  ``MotionChecker.edges_valid_fraction`` with the sphere checker), nodes added every ``step``
  rad along that prefix.

Edges get n = max(1, ceil(Σ_j w_j |Δq_j| / resolution)) steps, the validator's motion bound
(``MotionChecker.sample_counts``). Trees are arrays owned by the caller (``kernel_tables.Tree``)
and a count; a call returns when the trees connect, when
the samples run out, or when a tree might overflow (the caller grows it and calls again from
the returned sample index). The answers equal the numpy ``plan_rrt_connect`` with ``batch=1``
on the same samples and the sphere checker (up to the rounding of a dot product).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._sphere_kernel import edges_first_hit, edges_free

CONNECTED, EXHAUSTED, FULL = 1, 0, 2


@njit(cache=True)
def _square_distance(nodes, i, q):
    d = 0.0
    for j in range(q.shape[0]):
        e = nodes[i, j] - q[j]
        d += e * e
    return d


@njit(cache=True)
def _nearest(tree, n, q, d):
    """The node of ``tree`` (``n`` nodes) nearest to ``q`` (squared L2; the lowest index among
    equals); ``d`` (≥ n,) scratch. A linear scan over the joint-major copy ``tree.columns``, one
    joint at a time, so the loop over nodes vectorises (1.5-2x the row-by-row scan; each distance
    is summed in joint order as before, so the same node wins). A k-d index was slower on these
    trees (8 joints, a few thousand nodes) and only 10 % faster at 40,000."""
    X = tree.columns
    q0 = q[0]
    for i in range(n):
        e = X[0, i] - q0
        d[i] = e * e
    for j in range(1, q.shape[0]):
        qj = q[j]
        for i in range(n):
            e = X[j, i] - qj
            d[i] += e * e
    best, best_d = 0, np.inf
    for i in range(n):
        if d[i] < best_d:
            best, best_d = i, d[i]
    return best


@njit(cache=True)
def _put(tree, i, x):
    """Node ``i`` of ``tree`` := x (J,), in both layouts."""
    for j in range(x.shape[0]):
        tree.nodes[i, j] = x[j]
        tree.columns[j, i] = x[j]


@njit(cache=True)
def edge_steps(a, b, weights, resolution):
    """Steps of the edge a → b (J,): max(1, ceil(Σ_j w_j |b_j − a_j| / resolution))."""
    d = 0.0
    for j in range(a.shape[0]):
        d += abs(b[j] - a[j]) * weights[j]
    return max(1, int(math.ceil(d / resolution)))


@njit(cache=True)
def _edge_free(A, B, counts, rule, t):
    """The whole-edge screen of the single edge A[0] → B[0] (``_sphere_kernel.edges_free``)."""
    return edges_free(A, B, 1.0, counts, rule.swept, t.body_weights, t.edge_bodies, t.n_bodies, t.stack_size, t.j_f,
                      t.j_i, t.n_f, t.n_i, t.c_f, t.o_f, t.o_cyl, t.o_ball, t.bp_i, t.gp)[0]


@njit(cache=True)
def _first_hit(A, B, counts, t):
    """Index of the first flagged sample of A[0] → B[0] in order (``_sphere_kernel.edges_first_hit``)."""
    return edges_first_hit(A, B, counts, t.reach_bodies, t.n_bodies, t.stack_size, t.j_f, t.j_i, t.n_f, t.n_i,
                           t.c_f, t.o_f, t.o_cyl, t.o_ball, t.bp_i, t.gp)[0]


@njit(cache=True)
def _extend(ta, na, q, step, q_new, d):
    """Nearest node of ``ta`` to the sample ``q`` and its distance; in ``q_new``, the point at most
    ``step`` from it towards q."""
    J = q.shape[0]
    i_near = _nearest(ta, na, q, d)
    x = ta.nodes
    d2 = 0.0
    for j in range(J):
        e = q[j] - x[i_near, j]
        d2 += e * e
    dist = math.sqrt(d2)
    for j in range(J):
        q_new[j] = q[j] if dist <= step else x[i_near, j] + (q[j] - x[i_near, j]) * (step / dist)
    return i_near, dist


@njit(cache=True)
def widen_domain(radius, i, ok, domain):
    """The dynamic domain's update of node ``i``'s radius after an extension from it (``Domain``);
    the batched numpy loop calls it too."""
    if ok:
        if radius[i] < np.inf:
            radius[i] *= 1.0 + domain.alpha
    elif radius[i] == np.inf:
        radius[i] = domain.radius
    else:
        radius[i] = max(radius[i] * (1.0 - domain.alpha), domain.min_radius)


@njit(cache=True)
def _free_prefix(A, B, counts, t):
    """Cut the edge A[0] → B[0] back to its free prefix (B[0] moved to its last free sample);
    False when its first sample is flagged."""
    hit = _first_hit(A, B, counts, t)
    if hit == 0:
        return False
    f = hit / counts[0]
    for j in range(A.shape[1]):
        B[0, j] = A[0, j] + (B[0, j] - A[0, j]) * f
    return True


@njit(cache=True)
def _connect(tb, nb, A, B, counts, growth, rule, t, d, x):
    """Greedy connect of tree ``tb`` (``nb`` nodes) to B[0]: its valid prefix from the nearest node,
    nodes every ``growth.step`` rad along it. Returns (nodes now, last node added, reached B[0])."""
    J = A.shape[1]
    j_near = _nearest(tb, nb, B[0], d)
    for j in range(J):
        A[0, j] = tb.nodes[j_near, j]
    n = edge_steps(A[0], B[0], t.weights, rule.resolution)
    counts[0] = n
    hit = _first_hit(A, B, counts, t)
    frac = hit / n
    last = j_near
    if frac > 0.0:
        length = 0.0
        for j in range(J):
            e = B[0, j] - A[0, j]
            length += e * e
        length = math.sqrt(length) * frac
        m = min(max(1, int(math.ceil(length / growth.step))), growth.max_connect_nodes)
        for s in range(1, m + 1):
            f = frac * s / m
            for j in range(J):
                x[j] = A[0, j] + (B[0, j] - A[0, j]) * f
            _put(tb, nb, x)
            tb.parent[nb] = last
            tb.radius[nb] = np.inf
            last = nb
            nb += 1
    return nb, last, frac > 0.0 and hit == n


@njit(cache=True)
def rrt_connect_block(trees, n_s, n_g, start_active, samples, k0, growth, domain, rule, tables):
    """Run iterations k0, k0 + 1, … on ``samples`` (K, J) for the start tree (``trees.start``, ``n_s``
    nodes) and the goal tree (``trees.goal``, ``n_g``); ``start_active``: which tree
    extends first. ``growth``: a ``Growth``, ``domain``: a ``Domain``, ``rule``: an ``EdgeRule``,
    ``tables``: ``SphereTables`` (``kernel_tables``). A sample outside its nearest node's domain is
    skipped (the trees still swap).

    Returns (status, k, n_s, n_g, start_active, i_s, i_g): status ``CONNECTED`` (node ``i_s`` of
    the start tree and node ``i_g`` of the goal tree are joined by a valid edge), ``EXHAUSTED``
    (every sample used) or ``FULL`` (a tree may not hold the next iteration's nodes: grow it and
    call again from sample ``k``). With ``rule.swept`` the whole-edge screen grows the spheres
    (then ``tables.edge_bodies`` must be every moving body).
    """
    J = samples.shape[1]
    A = np.empty((1, J))
    B = np.empty((1, J))
    counts = np.empty(1, dtype=np.int64)
    d = np.empty(max(trees.start.nodes.shape[0], trees.goal.nodes.shape[0]))
    x = np.empty(J)
    for k in range(k0, samples.shape[0]):
        if start_active:
            ta, na, tb, nb = trees.start, n_s, trees.goal, n_g
        else:
            ta, na, tb, nb = trees.goal, n_g, trees.start, n_s
        if na + 1 > ta.nodes.shape[0] or nb + growth.max_connect_nodes > tb.nodes.shape[0]:
            return FULL, k, n_s, n_g, start_active, -1, -1
        ra = ta.radius
        i_near, dist = _extend(ta, na, samples[k], growth.step, B[0], d)
        for j in range(J):
            A[0, j] = ta.nodes[i_near, j]
        counts[0] = edge_steps(A[0], B[0], tables.weights, rule.resolution)
        ok = dist <= ra[i_near] and _edge_free(A, B, counts, rule, tables)
        if dist <= ra[i_near]:
            widen_domain(ra, i_near, ok, domain)
            if not ok and growth.extend_prefix:
                ok = _free_prefix(A, B, counts, tables)
        if ok:
            i_new = na
            _put(ta, i_new, B[0])
            ta.parent[i_new] = i_near
            ra[i_new] = np.inf
            na += 1
            nb, last, reached = _connect(tb, nb, A, B, counts, growth, rule, tables, d, x)
            if reached:
                if start_active:
                    return CONNECTED, k + 1, na, nb, start_active, i_new, last
                return CONNECTED, k + 1, nb, na, start_active, last, i_new
        if start_active:
            n_s, n_g = na, nb
        else:
            n_g, n_s = na, nb
        start_active = not start_active
    return EXHAUSTED, samples.shape[0], n_s, n_g, start_active, -1, -1
