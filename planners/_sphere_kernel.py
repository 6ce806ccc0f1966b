"""Compiled (numba) hot loops of the sphere checker: forward kinematics and the hierarchical test.

Private to ``planners/spheres.py``, which builds the flat tables these functions read and
imports this module only when a checker is built, so that ``import motionkit.planners`` does
not pay for numba. Layout (float64 / int64, C order):

- kinematics ``j_f`` (J, 13): the constant transform C_j from the parent joint's frame to joint
  j's frame (z along the joint axis): rotation row-major (9), translation (3), prismatic rate
  (m per unit q); ``j_i`` (J, 5): prismatic flag, parent joint (-1 = base), and when C_j's
  rotation is a signed permutation (entries exactly 0 / ±1) the row of each column's ±1 (3),
  else -1. Rigid *frames*: frame 0 is the fixed base, frame j + 1 the frame of joint j, moved
  last by it (see ``body_poses``; the joints' sines and cosines come from ``fill_sincos``). A
  point stored in frame f's coordinates is at ``R_f x + p_f`` in the world.
- obstacles ``o_f`` (O, 18): rotation R row-major (9), centre p (3), core half extents (3),
  cylinder core radius rc, rounding radius rr, bounding radius of the whole obstacle about p;
  ``o_cyl`` (O,) 1 for cylinders; ``o_ball`` (4, O) the bounding balls again, by column (centre,
  radius), for a vectorized broad phase. The squared distance from a point to the core is
  ``ex² + ey² + ez²`` with ``e = max(|R^T (x - p)| - half, 0)``, the x-y part replaced by
  ``max(ρ - rc, 0)²`` for cylinders; a ball of radius r touches the obstacle iff it is ≤ (r + rr)².
- the sphere tree: nodes ``n_f`` (Nn, 4) centre in its frame (3) and radius, ``n_i`` (Nn, 3) frame,
  first child, child count (0 = a leaf: one of the model's spheres). Every node's sphere
  encloses its children's; the levels are bodies, groups, clusters, spheres. The first
  ``c_f.shape[0]`` nodes (bodies, groups) also have an enclosing capsule ``c_f`` (NC, 7): ends
  (3 + 3) in the node's frame and radius, used by the self-collision test.
- self-collision: body pairs ``bp_i`` (BP, 4) body node a, body node b, first group pair, count;
  group-node pairs ``gp`` (P, 2). Every sphere of one group of a pair may touch every sphere of
  the other.

A subtree is entered only when its enclosing sphere touches (the exact distance), so no
contact of a leaf is ever dropped; the answer is that of every sphere against every obstacle
core and every sphere pair of every listed group pair. Each query stops at its first contact.
Array-taking helpers are avoided in the loops on purpose: with them inlined the loops ran
several times slower here (measured; numba's reference counting of the passed arrays, most
likely), so node centres are placed by code written out in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Fused multiply-add only (no reassociation, no finite-math assumptions): one rounding instead of
# two, ~10 % faster. Not used where the edge samples are formed, so they equal numpy's bit for bit.
_FMA = {"contract"}
# |angle| (rad) up to which ``_sincos`` is accurate to ~1 ulp (its reduction is exact to 2^20 · π/2).
_SINCOS_RANGE = 1.0e5


@njit(cache=True, inline="always", fastmath=_FMA)
def _sincos(x):
    """(sin x, cos x) to within about 1 ulp for |x| ≤ ``_SINCOS_RANGE``, branch free, so that a
    loop of them vectorizes.

    Reduced by the nearest multiple k of π/2 (π/2 in two parts, Cody–Waite: k · (first 33 bits)
    is exact while k < 2^20), then the fdlibm minimax polynomials on |r| ≤ π/4, then the quadrant
    k mod 4. Measured here: under 2 ns a pair in a vector loop against 16 ns for libm's sin and
    cos, and within 2.3e-16 of them.
    """
    k = math.floor(x * 0.63661977236758134308 + 0.5)
    r = (x - k * 1.57079632673412561417e+00) - k * 6.07710050650619224932e-11
    z = r * r
    sn = r + r * z * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03 + z * (
        -1.98412698298579493134e-04 + z * (2.75573137070700676789e-06 + z * (
            -2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))))
    cs = 1.0 - 0.5 * z + z * z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * (
        2.48015872894767294178e-05 + z * (-2.75573143513906633035e-07 + z * (
            2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))))
    quad = k - 4.0 * math.floor(k * 0.25)
    odd = quad == 1.0 or quad == 3.0
    s, c = (cs, sn) if odd else (sn, cs)
    if quad >= 2.0:
        s = -s
    if quad == 1.0 or quad == 2.0:
        c = -c
    return s, c


@njit(cache=True, fastmath=_FMA)
def fill_sincos(Q, S, C):
    """S, C = sin, cos of every entry of Q (all C-contiguous, one shape): one vector loop, then
    libm for the (rare) entries beyond ``_SINCOS_RANGE``, where the reduction would lose bits."""
    X, Xs, Xc = Q.reshape(Q.size), S.reshape(S.size), C.reshape(C.size)
    for i in range(X.shape[0]):
        Xs[i], Xc[i] = _sincos(X[i])
    for i in range(X.shape[0]):
        if abs(X[i]) > _SINCOS_RANGE:
            Xs[i], Xc[i] = math.sin(X[i]), math.cos(X[i])


@njit(cache=True, fastmath=_FMA)
def body_poses(Q, n, S, C, j_f, j_i, FR, Fp):
    """Fill ``FR`` (J+1, 3, 3), ``Fp`` (J+1, 3) with the frame poses at ``Q[n]`` (Q (N, J)).

    ``S``, ``C`` (N, J): sin and cos of ``Q`` (``fill_sincos``). Frame j + 1 = frame(parent) ·
    C_j · Rz(q_j) (revolute) or · Tz(rate_j q_j) (prismatic), with C_j (``j_f[j]``: rotation
    row-major (9), translation (3), rate) constant. Frame 0 (the base, identity) is set by the
    caller and left untouched.
    """
    for j in range(j_i.shape[0]):
        par = j_i[j, 1] + 1
        f = j + 1
        x = Q[n, j]
        prismatic = j_i[j, 0] != 0
        s, c, lift = 0.0, 1.0, 0.0
        if prismatic:
            lift = j_f[j, 12] * x
        else:
            s, c = S[n, j], C[n, j]
        k0, k1, k2 = j_i[j, 2], j_i[j, 3], j_i[j, 4]
        if k0 >= 0:  # C_j's rotation is a signed permutation: column c is ±1 in row k_c
            s0, s1, s2 = j_f[j, 3 * k0], j_f[j, 3 * k1 + 1], j_f[j, 3 * k2 + 2]
        for a in range(3):
            A0, A1, A2 = FR[par, a, 0], FR[par, a, 1], FR[par, a, 2]
            if k0 >= 0:
                m0, m1, m2 = FR[par, a, k0] * s0, FR[par, a, k1] * s1, FR[par, a, k2] * s2
            else:
                m0 = A0 * j_f[j, 0] + A1 * j_f[j, 3] + A2 * j_f[j, 6]
                m1 = A0 * j_f[j, 1] + A1 * j_f[j, 4] + A2 * j_f[j, 7]
                m2 = A0 * j_f[j, 2] + A1 * j_f[j, 5] + A2 * j_f[j, 8]
            FR[f, a, 0] = c * m0 + s * m1
            FR[f, a, 1] = c * m1 - s * m0
            FR[f, a, 2] = m2
            Fp[f, a] = A0 * j_f[j, 9] + A1 * j_f[j, 10] + A2 * j_f[j, 11] + Fp[par, a] + lift * m2


@njit(cache=True, inline="always", fastmath=_FMA)
def _core_gap2(lx, ly, lz, hx, hy, hz, rc, cyl):
    """Squared distance from the local point (lx, ly, lz) to a core with half extents h (cylinder: radius rc)."""
    ez = max(abs(lz) - hz, 0.0)
    if cyl:
        e = max(math.sqrt(lx * lx + ly * ly) - rc, 0.0)
        return e * e + ez * ez
    ex = max(abs(lx) - hx, 0.0)
    ey = max(abs(ly) - hy, 0.0)
    return ex * ex + ey * ey + ez * ez


@njit(cache=True, fastmath=_FMA)
def _body_centres(FR, Fp, n_f, n_i, Wb):
    """Wb[b] = world centre of body node b (the first Wb.shape[0] nodes)."""
    for b in range(Wb.shape[0]):
        f = n_i[b, 0]
        cx, cy, cz = n_f[b, 0], n_f[b, 1], n_f[b, 2]
        for a in range(3):
            Wb[b, a] = FR[f, a, 0] * cx + FR[f, a, 1] * cy + FR[f, a, 2] * cz + Fp[f, a]


@njit(cache=True, fastmath=_FMA)
def _world_hit(bodies, grow, FR, Fp, Wb, n_f, n_i, o_f, o_cyl, o_ball, near, stack):
    """True when a leaf sphere under ``bodies`` (radii + ``grow[body]``) touches an obstacle; stops at the first.

    ``Wb`` (NB, 3) holds the bodies' world centres (``_body_centres``); ``o_ball`` (4, O) the
    obstacles' bounding balls by column (centre, radius) for a vectorized broad phase; ``near``
    (O,) is scratch.
    """
    n_o = o_f.shape[0]
    for bi in range(bodies.shape[0]):
        root = bodies[bi]
        f = n_i[root, 0]
        g = grow[root]
        x, y, z, rb = Wb[root, 0], Wb[root, 1], Wb[root, 2], n_f[root, 3] + g
        for o in range(n_o):  # every obstacle at once (SIMD): the body's ball against its bounding ball
            dx, dy, dz, reach = x - o_ball[0, o], y - o_ball[1, o], z - o_ball[2, o], rb + o_ball[3, o]
            near[o] = dx * dx + dy * dy + dz * dz <= reach * reach
        for o in range(n_o):
            if not near[o]:
                continue
            # The body's sphere, then its subtree depth first, each exactly against the core.
            dx, dy, dz = x - o_f[o, 9], y - o_f[o, 10], z - o_f[o, 11]
            v = root
            top = 0
            while True:
                r = n_f[v, 3] + g
                reach = r + o_f[o, 17]  # the obstacle's bounding ball first (cheap)
                if v == root or dx * dx + dy * dy + dz * dz <= reach * reach:
                    lx = o_f[o, 0] * dx + o_f[o, 3] * dy + o_f[o, 6] * dz
                    ly = o_f[o, 1] * dx + o_f[o, 4] * dy + o_f[o, 7] * dz
                    lz = o_f[o, 2] * dx + o_f[o, 5] * dy + o_f[o, 8] * dz
                    reach = r + o_f[o, 16]
                    gap2 = _core_gap2(lx, ly, lz, o_f[o, 12], o_f[o, 13], o_f[o, 14], o_f[o, 15], o_cyl[o])
                    if gap2 <= reach * reach:
                        if n_i[v, 2] == 0:
                            return True
                        for c in range(n_i[v, 1], n_i[v, 1] + n_i[v, 2]):
                            stack[top] = c
                            top += 1
                if top == 0:
                    break
                top -= 1
                v = stack[top]
                cx, cy, cz = n_f[v, 0], n_f[v, 1], n_f[v, 2]
                dx = FR[f, 0, 0] * cx + FR[f, 0, 1] * cy + FR[f, 0, 2] * cz + Fp[f, 0] - o_f[o, 9]
                dy = FR[f, 1, 0] * cx + FR[f, 1, 1] * cy + FR[f, 1, 2] * cz + Fp[f, 1] - o_f[o, 10]
                dz = FR[f, 2, 0] * cx + FR[f, 2, 1] * cy + FR[f, 2, 2] * cz + Fp[f, 2] - o_f[o, 11]
    return False


@njit(cache=True, inline="always", fastmath=_FMA)
def _segment_gap2(px, py, pz, ax, ay, az, bx, by, bz):
    """Squared distance from point p to the segment a–b (the clamped projection; exact up to rounding)."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = px - ax, py - ay, pz - az
    uu = ux * ux + uy * uy + uz * uz
    t = 0.0
    if uu > 0.0:
        t = min(max((wx * ux + wy * uy + wz * uz) / uu, 0.0), 1.0)
    dx, dy, dz = wx - t * ux, wy - t * uy, wz - t * uz
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, fastmath=_FMA)
def _self_hit(grow, FR, Fp, Wb, n_f, n_i, c_f, bp_i, gp, stack_a, stack_b):
    """True when two leaf spheres of a listed group pair overlap, radii grown by ``grow[NB + p]``
    in all for body pair p (NB = ``Wb.shape[0]``); stops at the first.

    ``Wb`` (NB, 3) holds the bodies' world centres (``_body_centres``). Nodes below
    ``c_f.shape[0]`` (bodies and groups) also have an enclosing capsule ``c_f`` (end a (3), end b
    (3), radius): a pair whose spheres meet is still dropped when one node's capsule misses the
    other node's sphere (both are enclosing, so either test alone is a valid necessary condition).
    """
    n_caps = c_f.shape[0]
    n_bodies = Wb.shape[0]
    for p in range(bp_i.shape[0]):
        A, B = bp_i[p, 0], bp_i[p, 1]
        g2 = grow[n_bodies + p]
        dx, dy, dz = Wb[A, 0] - Wb[B, 0], Wb[A, 1] - Wb[B, 1], Wb[A, 2] - Wb[B, 2]
        reach = n_f[A, 3] + n_f[B, 3] + g2
        if dx * dx + dy * dy + dz * dz > reach * reach:
            continue
        fa, fb = n_i[A, 0], n_i[B, 0]
        top = 0
        for m in range(bp_i[p, 2], bp_i[p, 2] + bp_i[p, 3]):  # the group pairs of the body pair
            stack_a[top], stack_b[top] = gp[m, 0], gp[m, 1]
            top += 1
        while top > 0:
            top -= 1
            a, b = stack_a[top], stack_b[top]
            cx, cy, cz = n_f[a, 0], n_f[a, 1], n_f[a, 2]
            ax = FR[fa, 0, 0] * cx + FR[fa, 0, 1] * cy + FR[fa, 0, 2] * cz + Fp[fa, 0]
            ay = FR[fa, 1, 0] * cx + FR[fa, 1, 1] * cy + FR[fa, 1, 2] * cz + Fp[fa, 1]
            az = FR[fa, 2, 0] * cx + FR[fa, 2, 1] * cy + FR[fa, 2, 2] * cz + Fp[fa, 2]
            cx, cy, cz = n_f[b, 0], n_f[b, 1], n_f[b, 2]
            bx = FR[fb, 0, 0] * cx + FR[fb, 0, 1] * cy + FR[fb, 0, 2] * cz + Fp[fb, 0]
            by = FR[fb, 1, 0] * cx + FR[fb, 1, 1] * cy + FR[fb, 1, 2] * cz + Fp[fb, 1]
            bz = FR[fb, 2, 0] * cx + FR[fb, 2, 1] * cy + FR[fb, 2, 2] * cz + Fp[fb, 2]
            reach = n_f[a, 3] + n_f[b, 3] + g2
            if (ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2 > reach * reach:
                continue
            if b < n_caps and (a >= n_caps or n_f[b, 3] >= n_f[a, 3]):  # the larger node's capsule
                f = fb
                u0, u1, u2, v0, v1, v2 = c_f[b, 0], c_f[b, 1], c_f[b, 2], c_f[b, 3], c_f[b, 4], c_f[b, 5]
                reach = c_f[b, 6] + n_f[a, 3] + g2
                px, py, pz = ax, ay, az
            elif a < n_caps:
                f = fa
                u0, u1, u2, v0, v1, v2 = c_f[a, 0], c_f[a, 1], c_f[a, 2], c_f[a, 3], c_f[a, 4], c_f[a, 5]
                reach = c_f[a, 6] + n_f[b, 3] + g2
                px, py, pz = bx, by, bz
            else:
                f = -1
            if f >= 0:
                e0 = FR[f, 0, 0] * u0 + FR[f, 0, 1] * u1 + FR[f, 0, 2] * u2 + Fp[f, 0]
                e1 = FR[f, 1, 0] * u0 + FR[f, 1, 1] * u1 + FR[f, 1, 2] * u2 + Fp[f, 1]
                e2 = FR[f, 2, 0] * u0 + FR[f, 2, 1] * u1 + FR[f, 2, 2] * u2 + Fp[f, 2]
                h0 = FR[f, 0, 0] * v0 + FR[f, 0, 1] * v1 + FR[f, 0, 2] * v2 + Fp[f, 0]
                h1 = FR[f, 1, 0] * v0 + FR[f, 1, 1] * v1 + FR[f, 1, 2] * v2 + Fp[f, 1]
                h2 = FR[f, 2, 0] * v0 + FR[f, 2, 1] * v1 + FR[f, 2, 2] * v2 + Fp[f, 2]
                if _segment_gap2(px, py, pz, e0, e1, e2, h0, h1, h2) > reach * reach:
                    continue
            na, nb = n_i[a, 2], n_i[b, 2]
            if na == 0 and nb == 0:
                return True
            # Open the larger sphere (a leaf cannot be opened).
            if na > 0 and (nb == 0 or n_f[a, 3] >= n_f[b, 3]):
                for c in range(n_i[a, 1], n_i[a, 1] + na):
                    stack_a[top], stack_b[top] = c, b
                    top += 1
            else:
                for c in range(n_i[b, 1], n_i[b, 1] + nb):
                    stack_a[top], stack_b[top] = a, c
                    top += 1
    return False


@njit(cache=True)
def _scratch(n_frames, n_bodies, n_obstacles, stack_size, n_pairs):
    Wb = np.empty((n_bodies, 3))
    near = np.empty(n_obstacles, dtype=np.bool_)
    FR = np.zeros((n_frames, 3, 3))
    Fp = np.zeros((n_frames, 3))
    for a in range(3):
        FR[0, a, a] = 1.0
    stack = np.empty(stack_size, dtype=np.int64)
    stack_a = np.empty(stack_size, dtype=np.int64)
    stack_b = np.empty(stack_size, dtype=np.int64)
    # Sphere growth per body (world test) then per body pair (self test): none unless swept.
    return FR, Fp, Wb, near, stack, stack_a, stack_b, np.zeros(n_bodies + n_pairs)


@njit(cache=True)
def configs_hit(Q, world_bodies, check_self, n_bodies, stack_size, j_f, j_i, n_f, n_i, c_f, o_f, o_cyl, o_ball,
                bp_i, gp):
    """(N,) bool: configuration Q[n] (N, J) has a sphere under ``world_bodies`` touching an obstacle
    or, with ``check_self``, two spheres of a listed group pair overlapping. Nodes 0 … ``n_bodies`` − 1
    are the bodies; ``stack_size`` bounds the traversal stacks (see ``spheres.SphereChecker``)."""
    FR, Fp, Wb, near, stack, stack_a, stack_b, none = _scratch(j_i.shape[0] + 1, n_bodies, o_f.shape[0], stack_size,
                                                               bp_i.shape[0])
    out = np.zeros(Q.shape[0], dtype=np.bool_)
    S, C = np.empty_like(Q), np.empty_like(Q)
    fill_sincos(Q, S, C)  # all at once: a vector loop
    for n in range(Q.shape[0]):
        body_poses(Q, n, S, C, j_f, j_i, FR, Fp)
        _body_centres(FR, Fp, n_f, n_i, Wb)
        # Self first: on random configurations it flags more of them per unit time than the world test.
        hit = check_self and _self_hit(none, FR, Fp, Wb, n_f, n_i, c_f, bp_i, gp, stack_a, stack_b)
        if not hit:
            hit = _world_hit(world_bodies, none, FR, Fp, Wb, n_f, n_i, o_f, o_cyl, o_ball, near, stack)
        out[n] = hit
    return out


@njit(cache=True)
def edges_free(A, B, step, counts, swept, growth_weights, world_bodies, n_bodies, stack_size, j_f, j_i, n_f, n_i,
               c_f, o_f, o_cyl, o_ball, bp_i, gp):
    """(E,) bool: every sample of the edge A[e] → B[e] (E, J) is free.

    An edge of max-norm length d gets n = max(1, ceil(d / step − 1e-9)) steps (or ``counts[e]``
    when ``counts`` holds one count per edge), samples
    t_k = k / n for k = 0 … n, tested end first, then start, then midpoints breadth-first
    (bisection order), stopping at the first hit. With ``swept``, ``growth_weights`` (NB + BP, J)
    m/rad: against the world the spheres of body b grow by half ``growth_weights[b] · |B[e] − A[e]|
    / n``, the bound on the motion of any point of that body's geometry between two samples; the
    spheres of body pair p by half ``growth_weights[NB + p] · |B[e] − A[e]| / n`` in all, the bound
    on the two bodies' relative motion (the joints that move both move them rigidly together).
    """
    J = A.shape[1]
    FR, Fp, Wb, near, stack, stack_a, stack_b, grow = _scratch(J + 1, n_bodies, o_f.shape[0], stack_size,
                                                               bp_i.shape[0])
    out = np.ones(A.shape[0], dtype=np.bool_)
    q, S, C = np.empty((1, J)), np.empty((1, J)), np.empty((1, J))
    dq = np.empty(J)
    steps = np.empty(A.shape[0], dtype=np.int64)
    n_max = 1
    for e in range(A.shape[0]):
        d = 0.0
        for j in range(J):
            d = max(d, abs(B[e, j] - A[e, j]))
        if counts.shape[0] == A.shape[0]:
            steps[e] = max(1, counts[e])
        else:
            steps[e] = max(1, int(math.ceil(d / step - 1e-9)))  # 1e-9: 0.4 - 0.3 is not 0.1
        n_max = max(n_max, steps[e])
    lo = np.empty(2 * n_max + 1, dtype=np.int64)  # every interval is queued once: at most 2n − 1
    hi = np.empty(2 * n_max + 1, dtype=np.int64)
    for e in range(A.shape[0]):
        n = steps[e]
        for j in range(J):
            dq[j] = B[e, j] - A[e, j]
        if swept:
            for b in range(grow.shape[0]):
                g = 0.0
                for j in range(J):
                    g += growth_weights[b, j] * abs(dq[j] / n)
                grow[b] = 0.5 * g
        inv = 1.0 / n
        # Bisection order: a queue of intervals (lo, hi) whose interior is still untested.
        head, tail = 0, 1
        lo[0], hi[0] = 0, n
        ends = 2  # the two ends come before any midpoint
        while True:
            if ends:
                k = n if ends == 2 else 0
                ends -= 1
            else:
                if head == tail:
                    break
                a, b = lo[head], hi[head]
                head += 1
                if b - a < 2:
                    continue
                k = (a + b) // 2
                lo[tail], hi[tail] = a, k
                lo[tail + 1], hi[tail + 1] = k, b
                tail += 2
            t = 1.0 if k == n else k * inv  # the samples of np.linspace(0, 1, n + 1)
            for j in range(J):
                q[0, j] = A[e, j] + t * dq[j]
            fill_sincos(q, S, C)
            body_poses(q, 0, S, C, j_f, j_i, FR, Fp)
            _body_centres(FR, Fp, n_f, n_i, Wb)
            if _world_hit(world_bodies, grow, FR, Fp, Wb, n_f, n_i, o_f, o_cyl, o_ball, near, stack) or _self_hit(
                grow, FR, Fp, Wb, n_f, n_i, c_f, bp_i, gp, stack_a, stack_b
            ):
                out[e] = False
                break
    return out


@njit(cache=True)
def edges_first_hit(A, B, counts, world_bodies, n_bodies, stack_size, j_f, j_i, n_f, n_i, c_f, o_f, o_cyl, o_ball,
                    bp_i, gp):
    """(E,) int64: for the edge A[e] → B[e] (E, J) cut into n = ``counts[e]`` steps, the first k in
    0 … n − 1 whose sample A + ((k + 1) / n)(B − A) has a contact, or n when none has (the start
    itself is not tested). Samples in order from the start, so the valid prefix is exact."""
    J = A.shape[1]
    FR, Fp, Wb, near, stack, stack_a, stack_b, none = _scratch(J + 1, n_bodies, o_f.shape[0], stack_size,
                                                               bp_i.shape[0])
    out = np.empty(A.shape[0], dtype=np.int64)
    q, S, C = np.empty((1, J)), np.empty((1, J)), np.empty((1, J))
    for e in range(A.shape[0]):
        n = counts[e]
        out[e] = n
        for k in range(n):
            t = 1.0 if k == n - 1 else (k + 1) / n
            for j in range(J):
                q[0, j] = A[e, j] + t * (B[e, j] - A[e, j])
            fill_sincos(q, S, C)
            body_poses(q, 0, S, C, j_f, j_i, FR, Fp)
            _body_centres(FR, Fp, n_f, n_i, Wb)
            if _world_hit(world_bodies, none, FR, Fp, Wb, n_f, n_i, o_f, o_cyl, o_ball, near, stack) or _self_hit(
                none, FR, Fp, Wb, n_f, n_i, c_f, bp_i, gp, stack_a, stack_b
            ):
                out[e] = k
                break
    return out
