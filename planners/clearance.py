"""The smallest distance along a joint-space motion, found by Lipschitz branch and bound on FCL distances.

The motion is a path ``P`` (M, dof) of straight joint-space segments ``q_s(t) = P[s] + t ΔP_s``,
``t ∈ [0, 1]``. For every candidate pair c (a robot geometry against an obstacle, or two robot
geometries the allowed-collision matrix does not exempt), ``d_c(t)`` is FCL's signed distance at
``q_s(t)`` on the real geometry: the exact distance when the two are apart, minus the penetration
depth when they touch (``scene._signed_distance``).

**Which FCL geometry.** A mesh is evaluated as its convex hull (``fcl.Convex``, GJK: 2–4 µs a
query against 20–700 µs for the BVH model) only when it *is* convex (``is_convex``: every vertex
and every face centroid on the hull's boundary within 1 µm, and the hull's volume within 0.1 % of
the mesh's): then hull and mesh are the same solid. Every other mesh is evaluated as its BVH model,
with its hull as a cheap first test: the hull contains the mesh, so a hull distance is a lower
bound on the mesh distance, and a node is settled on hull distances whenever they suffice.

**Why the bound holds.** ``validate.motion_bound`` gives, per geometry g, weights such that a joint
step Δq moves no point of g more than ``gw[g] · |Δq|`` metres (the validator's own resolution
constant, restricted to g's points: ``gw[g, j]`` bounds their distance to axis j over every
configuration). A distance between two bodies changes no faster than their points move relative
to each other, and joints that move both bodies move them rigidly together (the distance does
not change), so on segment s

    |d_c(t) − d_c(t')| ≤ L_c |t − t'|,   L_c = gw[a] · |ΔP_s|                     (obstacle pair)
                                          L_c = Σ_j |ΔP_s,j| gw[a or b, j]         (self pair: over
                                          the joints j moving exactly one of them, that one's weight)

and on an interval [t0, t1] with end values d0, d1 the two cones give the Piyavskii–Shubert bound
``d_c(t) ≥ (d0 + d1 − L_c (t1 − t0)) / 2``. A second bound needs no FCL query: each segment is
cut into 2^m sub-intervals over which no point moves more than ``_SUB_M``, and one call of the
scene's compiled broad phase gives, per sub-interval and pair, the gap between the two bounding
volumes with each robot geometry's grown by its motion over the sub-interval, at either end
(every position of the moving body lies inside both grown volumes, so the gap bounds the
distance over the whole sub-interval). A min-pyramid of these gives the bound of any dyadic
interval.

**The search.** A priority queue holds (pair, segment, dyadic interval) nodes keyed by their
lower bound, starting from one node per pair and segment. The lowest is taken; if it could still
hold a distance below ``best − tol`` (``best`` the smallest distance evaluated so far), or, while
``best > 0``, a contact (bound ≤ 0), its ends are evaluated, its bound tightened, and it is split
at its middle into two nodes bounded by it and by their own broad-phase bounds. The search stops
when no node can do either. Then ``distance_m`` is an exact FCL distance at an instant of the motion and no
instant is closer than ``lower_bound_m ≥ distance_m − tol``, which is ``> 0`` whenever
``distance_m > 0``: the motion is certified free between the evaluated instants, and every
reported contact is an instant where FCL's exact check itself finds a collision. (Penetration
depths are FCL's: exact for primitive pairs, estimates for meshes, so below zero the minimum is
the deepest found within ``_DEPTH_EVALUATIONS`` further queries, not a certified bound.)
``stop_at_contact`` ends the search at the first contact found (a yes/no continuous check).
Intervals are not split below ``_MIN_SPLIT_M`` of motion: a pair that stays within that of
touching over it is a graze FCL cannot decide, and raises ``CollisionUndecidedError`` rather than calling it free.
"""

from __future__ import annotations

import hashlib
import heapq
import time
import weakref
from dataclasses import dataclass

import fcl
import numpy as np
from motionkit.robots.geometry import Mesh

from .budget import ValidationTimeout
from .scene import CollisionUndecidedError, Scene, _signed_distance

# Intervals over which the pair moves less than this (m) are not split further.
_MIN_SPLIT_M = 1e-9
# Sub-intervals of the first (broad-phase) bounds: no point moves more than this (m) over one.
_SUB_M = 0.05
# At most 2^this many sub-intervals per segment.
_MAX_SUB_LEVEL = 12
# First bounds below this (m) are sorted first (see _Seeds).
_SEED_SPLIT_M = 0.1
# Pairs with hulls get exact distances on intervals of at most this much pair motion (m), or where
# the hulls overlap; hull distances (lower bounds) elsewhere. At least twice the default tolerance,
# so that exact values can settle the minimum to it.
_EXACT_WIDTH_M = 4e-4
# An earlier contact than the one reported may exist only within this much pair motion (m) before it.
_CONTACT_RESOLUTION_M = 1e-4
# Default tolerance (m) on the minimum: the true minimum lies within it below the reported one.
CLEARANCE_TOLERANCE_M = 1e-4
# Queries spent looking for the deepest penetration once a contact is found (penetration depths
# of meshes are FCL estimates, not Lipschitz, so that search need not converge fast).
_DEPTH_EVALUATIONS = 2000
# The search's set-up reads the deadline once per this many sub-intervals or segments.
_INIT_CHUNK = 4096
# The deadline is read once per this many nodes (a node costs at most a few FCL queries).
_DEADLINE_EVERY = 16
# Evaluations allowed per search (each one FCL distance query); enough for a 10 m slide at the tolerance.
MAX_EVALUATIONS = 400_000


@dataclass(frozen=True)
class MotionClearance:
    """The smallest signed distance along a motion, where it occurs, and the first contact found.

    ``distance_m``: the smallest signed distance evaluated (m; negative = penetration depth;
    ``inf`` when no pair exists). ``lower_bound_m``: no instant of the motion is closer than this
    (m; see the module docstring; ``-inf`` once a contact is found and the search stopped there).
    ``segment``/``fraction``/``pair``/``configuration`` (dof,): where ``distance_m`` occurs.
    ``contact``: the earliest contact found (``segment``, ``fraction``, ``pair``, ``configuration``)
    or None. ``evaluations``: FCL distance queries made.
    """

    distance_m: float
    lower_bound_m: float
    segment: int | None
    fraction: float | None
    pair: tuple[str, str]
    configuration: np.ndarray | None
    contact: dict | None
    evaluations: int


def convex_hull(shape: Mesh) -> tuple[fcl.Convex, np.ndarray, float]:
    """A mesh's convex hull: an ``fcl.Convex``, its facet planes (K, 4) (outward normal, offset), volume (m³)."""
    HV, faces, planes, volume = _hull_geometry(shape)
    return _fcl_convex(HV, faces), planes, volume


def _hull_geometry(shape: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The hull's vertices (H, 3) (m), outward-oriented triangles (K, 3) (indices into them), facet
    planes (K, 4) and volume (m³), by Qhull."""
    from scipy.spatial import ConvexHull, QhullError

    V = np.asarray(shape.vertices, dtype=float)
    try:
        hull = ConvexHull(V)
    except QhullError:
        # A flat mesh has no 3-D hull: its (slightly thickened) bounding box encloses it.
        lo, hi = V.min(axis=0) - 1e-6, V.max(axis=0) + 1e-6
        V = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        hull = ConvexHull(V)
    remap = -np.ones(len(V), dtype=int)
    remap[hull.vertices] = np.arange(len(hull.vertices))
    faces = remap[hull.simplices]
    HV = V[hull.vertices]
    # Outward orientation (FCL's GJK needs only the vertices, but keep the faces consistent).
    normals = np.cross(HV[faces[:, 1]] - HV[faces[:, 0]], HV[faces[:, 2]] - HV[faces[:, 0]])
    flip = np.einsum("ij,ij->i", normals, HV[faces[:, 0]] - HV.mean(axis=0)) < 0
    faces[flip] = faces[flip][:, ::-1]
    return HV, faces, hull.equations, float(hull.volume)


def _fcl_convex(HV: np.ndarray, faces: np.ndarray) -> fcl.Convex:
    """The ``fcl.Convex`` of hull vertices (H, 3) and triangles (K, 3)."""
    flat = np.hstack([np.full((len(faces), 1), 3), faces]).reshape(-1)
    return fcl.Convex(HV, len(faces), flat)


# Plane tests are made on blocks of points so that a block's (points x facets) matrix stays
# below this many entries (8 MB of float64) whatever the mesh and hull sizes.
_PLANE_BLOCK_ENTRIES = 1 << 20


def mesh_volume(shape: Mesh) -> float:
    """The enclosed volume (m³) of a closed, consistently oriented triangle mesh (divergence theorem:
    the sum of the signed tetrahedra from the origin to each face); meaningless for an open mesh."""
    V, F = np.asarray(shape.vertices, dtype=float), np.asarray(shape.faces)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


def _on_boundary(P: np.ndarray, planes: np.ndarray, tol_m: float) -> bool:
    """Whether every point of ``P`` (N, 3) lies within ``tol_m`` (m) of the boundary of the hull
    with facet planes ``planes`` (K, 4), (outward unit normal, offset), tested block by block."""
    block = max(1, _PLANE_BLOCK_ENTRIES // max(len(planes), 1))
    normals, offsets = planes[:, :3].T, planes[:, 3]
    for i in range(0, len(P), block):
        # A point's distance inside the boundary is minus its largest signed facet distance.
        depth = -(P[i:i + block] @ normals + offsets).max(axis=1)
        if depth.max() > tol_m:
            return False
    return True


def is_convex(shape: Mesh, planes: np.ndarray, hull_volume: float, tol_m: float = 1e-6) -> bool:
    """Whether the mesh is its own convex hull (see the module docstring for the test).

    ``planes`` (K, 4) and ``hull_volume`` (m³) as ``convex_hull`` returns them. The volume
    comparison comes first: it costs one pass over the faces and rejects nearly every
    non-convex mesh at once; the plane test (bounded memory, see ``_on_boundary``) runs only on
    meshes that pass it. The answer is the conjunction of both, so the order changes no answer.
    """
    if not hull_volume > 0 or abs(mesh_volume(shape) - hull_volume) > 1e-3 * hull_volume:
        return False
    V, F = np.asarray(shape.vertices, dtype=float), np.asarray(shape.faces)
    return _on_boundary(V, planes, tol_m) and _on_boundary(V[F].mean(axis=1), planes, tol_m)


# Hull and convexity per mesh content (a hash of its vertices and faces), so every scene and
# every load of a robot shares one computation per process; the id map skips re-hashing a mesh
# object already seen (the mesh is kept, so its id stays its own).
_HULLS: dict[bytes, tuple[fcl.Convex, bool]] = {}
_BY_ID: dict[int, tuple[Mesh, bytes]] = {}


def mesh_key(shape: Mesh) -> bytes:
    """A digest of the mesh's content (vertex coordinates and faces): equal meshes, equal keys."""
    h = hashlib.blake2b(digest_size=20)
    h.update(np.ascontiguousarray(shape.vertices, dtype=float).tobytes())
    h.update(np.ascontiguousarray(shape.faces, dtype=np.int64).tobytes())
    return h.digest()


def _hull_of(shape: Mesh) -> tuple[fcl.Convex, bool]:
    """The mesh's hull as an ``fcl.Convex`` and whether the mesh is convex (computed once per content,
    and kept on disk across processes: ``_stored_hull``)."""
    seen = _BY_ID.get(id(shape))
    if seen is None or seen[0] is not shape:
        if len(_BY_ID) > 4096:
            _BY_ID.clear()
        seen = _BY_ID[id(shape)] = (shape, mesh_key(shape))
    hit = _HULLS.get(seen[1])
    if hit is None:
        HV, faces, convex = _stored_hull(shape, seen[1])
        if len(_HULLS) > 4096:
            _HULLS.clear()
        hit = _HULLS[seen[1]] = (_fcl_convex(HV, faces), convex)
    return hit


def _hull_code_key() -> bytes:
    """What a stored hull depends on besides the mesh: the source of the functions that compute it
    and decide convexity, and the numpy and scipy (Qhull) versions. Read once per process."""
    if not _HULL_CODE:
        import inspect

        import scipy

        h = hashlib.sha256()
        for fn in (_hull_geometry, mesh_volume, _on_boundary, is_convex):
            h.update(inspect.getsource(fn).encode())
        h.update(f"numpy {np.__version__} scipy {scipy.__version__}".encode())
        _HULL_CODE.append(h.digest())
    return _HULL_CODE[0]


_HULL_CODE: list[bytes] = []


def _stored_hull(shape: Mesh, key: bytes) -> tuple[np.ndarray, np.ndarray, bool]:
    """Hull vertices (H, 3), triangles (K, 3) and convexity of the mesh whose ``mesh_key`` is ``key``,
    from the on-disk cache (``_cover_cache.cached_arrays``, kind ``mesh_hulls``) or computed and
    stored: a robot's ~10 meshes take ~0.1 s of Qhull and plane tests per process, ~3 ms to read.
    The entry is keyed by the mesh content and ``_hull_code_key``, so a changed mesh, hull code or
    Qhull is a new entry, never a stale one."""
    from ._cover_cache import cached_arrays

    def compute() -> dict[str, np.ndarray]:
        HV, faces, planes, volume = _hull_geometry(shape)
        return {"vertices": HV, "faces": faces, "convex": np.array(is_convex(shape, planes, volume))}

    digest = hashlib.sha256(_hull_code_key() + key).hexdigest()
    got = cached_arrays("mesh_hulls", digest, ("vertices", "faces", "convex"), compute)
    return got["vertices"], got["faces"], bool(got["convex"])


class _Objects:
    """FCL objects of one scene for distance queries: per geometry the exact one and, for a
    non-convex mesh, its hull (a lower bound). Robot geometries first, then obstacles."""

    def __init__(self, scene: Scene) -> None:
        rg = scene._robot
        exact, proxy = [], []
        shapes = [g.shape for g in scene.robot.geometries] + [o.shape for o in scene.obstacles]
        scene_objects = list(rg.objects) + list(scene._world.objects)
        poses = [None] * rg.count + [o.pose for o in scene.obstacles]
        for shape, own, pose in zip(shapes, scene_objects, poses, strict=True):
            e, h = own, None
            if isinstance(shape, Mesh):
                hull, convex = _hull_of(shape)
                obj = fcl.CollisionObject(hull)
                if pose is not None:
                    obj.setRotation(pose[:3, :3])
                    obj.setTranslation(pose[:3, 3])
                if convex:
                    e = obj
                else:
                    h = obj
            exact.append(e)
            proxy.append(h)
        bp, G = scene._broad, rg.count
        self.count = G
        second = [G + (c % len(scene.obstacles)) if b < 0 else b for c, b in enumerate(bp.second)]
        self.first_exact = exact[:G]
        self.first_proxy = [p if p is not None else e for p, e in zip(proxy[:G], exact[:G], strict=True)]
        self.other_exact = [exact[k] for k in second]
        self.other_proxy = [proxy[k] if proxy[k] is not None else exact[k] for k in second]
        self.second = [b for b in bp.second]
        # Pairs with a hull on either side have a cheaper lower-bound test.
        self.has_proxy = [proxy[a] is not None or proxy[k] is not None for a, k in zip(bp.first, second, strict=True)]


_OBJECTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def prepare_objects(scene: Scene) -> None:
    """Build (and cache for the scene's lifetime) the scene's FCL objects for distance queries."""
    _objects(scene)


def _objects(scene: Scene) -> _Objects:
    hit = _OBJECTS.get(scene)
    if hit is None:
        hit = _OBJECTS[scene] = _Objects(scene)
    return hit


def motion_clearance(
    scene: Scene,
    path,
    bound,
    *,
    tol_m: float = CLEARANCE_TOLERANCE_M,
    stop_at_contact: bool = False,
    max_evaluations: int = MAX_EVALUATIONS,
    deadline: float | None = None,
) -> MotionClearance:
    """The smallest signed distance over the motion along ``path`` (M >= 2, dof) in ``scene``.

    ``bound``: the robot's ``validate.MotionBound`` (its ``geometry_weights`` and
    ``geometry_moves``). ``tol_m`` (m): the minimum is found to within it. See the module
    docstring for the search and why it finds the minimum. ``deadline``: a ``time.perf_counter``
    value past which the search raises ``budget.ValidationTimeout`` (read every
    ``_DEADLINE_EVERY`` nodes) rather than return an unfinished answer.
    """
    search = _Search(scene, np.asarray(path, dtype=float), bound.geometry_weights, bound.geometry_moves, deadline)
    return search.run(tol_m, stop_at_contact, max_evaluations)


# Row blocks of ``_one_thread_product`` hold at most this many multiply-adds.
_PRODUCT_BLOCK = 1 << 16


def _one_thread_product(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` (S, K) x (K, N) in row blocks of at most ``_PRODUCT_BLOCK`` multiply-adds.

    OpenBLAS runs a larger product on several threads; on a loaded machine waking them stalls the
    call for 5-30 ms (seen on (263, 7) x (7, 299), a 0.05 ms product on one thread), which was up
    to half of a trajectory's continuous check. Below the block size it stays on the calling
    thread. Every entry is still a sum over the K products of its row and column, so the values
    are the same bounds (a blocked product may round the last bit differently, as BLAS may on
    another machine; the search treats them as the bounds they are either way).
    """
    rows = max(1, _PRODUCT_BLOCK // max(1, A.shape[1] * B.shape[1]))
    if len(A) <= rows:
        return A @ B
    return np.concatenate([A[i:i + rows] @ B for i in range(0, len(A), rows)])


class _Seeds:
    """The root nodes, (segment, pair) with their broad-phase bound, handed out in increasing bound.

    Only the bounds below ``_SEED_SPLIT_M`` are sorted at first (the near pairs); the rest are
    sorted when the search reaches them (for a clearance larger than that).
    """

    def __init__(self, roots: np.ndarray) -> None:
        self.C = roots.shape[1]
        self.gap = roots.reshape(-1)
        near = np.flatnonzero(self.gap < _SEED_SPLIT_M)
        self._sort(near)
        self.rest = np.flatnonzero(self.gap >= _SEED_SPLIT_M)

    def _sort(self, rows: np.ndarray) -> None:
        # Python lists: the search reads one entry at a time, faster from a list than an array.
        order = rows[np.argsort(self.gap[rows], kind="stable")]
        self.order, self.gaps, self.i, self.n = order.tolist(), self.gap[order].tolist(), 0, len(order)

    def left(self) -> bool:
        if self.i < self.n:
            return True
        if len(self.rest):
            self._sort(self.rest)
            self.rest = self.rest[:0]
            return True
        return False

    def peek(self) -> float:
        return self.gaps[self.i]

    def pop(self) -> tuple:
        j, gap = self.order[self.i], self.gaps[self.i]
        self.i += 1
        s, c = divmod(j, self.C)
        return gap, s, c, 0, 0, None, None, False


class _Search:
    """The branch-and-bound state of one motion (see the module docstring)."""

    def __init__(self, scene: Scene, P: np.ndarray, gw: np.ndarray, moves: np.ndarray,
                 deadline: float | None = None) -> None:
        bp = scene._broad
        self.deadline = deadline
        self.scene, self.P, self.bp = scene, P, bp
        self.dq = np.diff(P, axis=0)
        self.segments = len(self.dq)
        adq = np.abs(self.dq)
        first = np.asarray(bp.first, dtype=int)
        second = np.asarray(bp.second, dtype=int)
        is_self = (second >= 0)[:, None]
        wb = np.where(is_self, gw[np.maximum(second, 0)], 0.0)
        ma, mb = moves[first], np.where(is_self, moves[np.maximum(second, 0)], False)
        # (S, C): the Lipschitz constant of each pair's distance on each segment (m per unit t):
        # the joints moving exactly one of the two, each at that geometry's reach about its axis.
        W = (gw[first] * (ma & ~mb) + wb * (mb & ~ma)).T
        self.lipschitz = self._by_segments(lambda rows: _one_thread_product(adq[rows], W), len(adq),
                                           "Lipschitz constants")
        # (S, G): how far any point of each geometry moves on each segment
        grow = self._by_segments(lambda rows: _one_thread_product(adq[rows], gw.T), len(adq), "motion bounds")
        # Bounds from the compiled broad phase on 2^m sub-intervals per segment over which no
        # point moves more than _SUB_M, kept as a min-pyramid per segment: the bound of a node
        # (a dyadic interval) is the smallest over the sub-intervals it covers.
        levels = np.ceil(np.log2(np.maximum(grow.max(axis=1, initial=0.0) / _SUB_M, 1.0))).astype(int)
        self.levels = np.minimum(levels, _MAX_SUB_LEVEL)
        self._levels = self.levels.tolist()
        n_sub = 2 ** self.levels
        seg = np.repeat(np.arange(len(self.dq)), n_sub)
        k = np.arange(len(seg)) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub)
        t0 = k / n_sub[seg]
        Q = np.vstack([P[seg] + t0[:, None] * self.dq[seg], P[-1]])
        # One kernel call on the K + 1 sub-interval ends, each grown by the larger motion of the
        # (one or two) sub-intervals it ends: its volumes enclose both sweeps.
        g = grow[seg] / n_sub[seg][:, None]
        g_end = np.vstack([g, g[-1:]])
        g_end[1:-1] = np.maximum(g[:-1], g[1:])
        GR, Gp, gap_end = self._place_gaps(Q, g_end)
        gap = np.maximum(gap_end[:-1], gap_end[1:])  # (K, C)
        # Only a positive gap bounds the distance (overlapping volumes say nothing).
        gap = np.where(gap > 0, gap, -np.inf)
        self.pyramids = []
        start = 0
        for s, n in enumerate(n_sub.tolist()):
            if s % _INIT_CHUNK == 0:
                self._init_deadline(f"continuous: set-up, {s} of {len(n_sub)} segments")
            level = [gap[start:start + n]]
            while len(level[-1]) > 1:
                level.append(np.minimum(level[-1][0::2], level[-1][1::2]))
            self.pyramids.append(level[::-1])  # pyramids[s][l]: (2^l, C)
            start += n
        roots = np.array([p[0][0] for p in self.pyramids]).reshape(len(self.dq), -1)  # (S, C)
        self.roots = roots
        # Poses at the sub-interval ends are rows of (GR, Gp): row first[s] + k is fraction k / n_sub[s]
        # of segment s (the last row the path's end); others are computed when first needed.
        self.grid = (GR, Gp, (np.cumsum(n_sub) - n_sub).tolist(), n_sub.tolist())
        self.poses: dict[tuple[int, float], tuple[np.ndarray, np.ndarray]] = {}
        self.values: dict[tuple[int, float, int], float] = {}
        self.proxy_values: dict[tuple[int, float, int], float] = {}
        self.objects = _objects(scene)
        self.best = np.inf
        self.best_at: tuple[int, float, int] | None = None
        self.contact_at: tuple[int, float, int] | None = None
        self.contact_spent: int | None = None  # queries made when the first contact was found
        self.nodes = 0

    def _init_deadline(self, where: str) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise ValidationTimeout(where)

    def _by_segments(self, rows_of, n: int, what: str) -> np.ndarray:
        """``rows_of(slice)`` over the rows 0 … n-1 in blocks of ``_INIT_CHUNK``, concatenated; the
        deadline read between blocks (a timed trajectory has tens of thousands of segments)."""
        parts = []
        for i in range(0, n, _INIT_CHUNK):
            self._init_deadline(f"continuous: set-up, {what} of {i} of {n} segments")
            parts.append(rows_of(slice(i, i + _INIT_CHUNK)))
        return np.concatenate(parts)

    def _place_gaps(self, Q: np.ndarray, grow: np.ndarray):
        """``bp.place_gaps`` in chunks of ``_INIT_CHUNK`` rows, the deadline read between them (a
        long timed trajectory has tens of thousands of rows; each row's answer is its own)."""
        parts = []
        for i in range(0, len(Q), _INIT_CHUNK):
            self._init_deadline(f"continuous: set-up, {i} of {len(Q)} sub-intervals placed")
            parts.append(self.bp.place_gaps(Q[i:i + _INIT_CHUNK], grow[i:i + _INIT_CHUNK]))
        return tuple(np.concatenate(x) for x in zip(*parts, strict=True))

    def _check_deadline(self) -> None:
        """``ValidationTimeout`` once the deadline has passed (checked every ``_DEADLINE_EVERY`` nodes)."""
        self.nodes += 1
        if self.deadline is not None and self.nodes % _DEADLINE_EVERY == 0 and time.perf_counter() > self.deadline:
            spent = len(self.values) + len(self.proxy_values)
            raise ValidationTimeout(f"continuous: unfinished after {spent} FCL distance queries")

    def _key(self, s: int, t: float) -> tuple[int, float]:
        # The end of segment s is the start of segment s + 1: one pose, one distance.
        return (s + 1, 0.0) if t == 1.0 and s + 1 < self.segments else (s, t)

    def _pose(self, key: tuple[int, float]) -> tuple[np.ndarray, np.ndarray]:
        """Geometry rotations (G, 3, 3) and positions (G, 3) at fraction t of segment s (cached)."""
        hit = self.poses.get(key)
        if hit is None:
            s, t = key
            GR, Gp, first, n_sub = self.grid
            k = t * n_sub[s]  # exact: t is dyadic, n_sub a power of two
            if k == int(k):
                row = first[s] + int(k)
                hit = (GR[row], Gp[row])
            else:
                GR1, Gp1 = self.bp.poses_one(self.P[s] + t * self.dq[s])  # reused buffers: copy
                hit = (GR1[0].copy(), Gp1[0].copy())
            self.poses[key] = hit
        return hit

    def _place(self, key: tuple[int, float], c: int, proxy: bool):
        """The two FCL objects of pair c placed at ``key`` = (segment, fraction) (see ``_key``)."""
        GR, Gp = self._pose(key)
        ob, c2 = self.objects, self.objects.second[c]
        a = self.bp.first[c]
        first = ob.first_proxy[a] if proxy else ob.first_exact[a]
        first.setRotation(GR[a])
        first.setTranslation(Gp[a])
        other = ob.other_proxy[c] if proxy else ob.other_exact[c]
        if c2 >= 0:
            other.setRotation(GR[c2])
            other.setTranslation(Gp[c2])
        return first, other

    def bound_distance(self, s: int, t: float, c: int) -> float:
        """A lower bound (m) on pair c's distance at fraction t of segment s: the hull distance
        (``-inf`` when the hulls overlap), or the exact distance for pairs without hulls."""
        if not self.objects.has_proxy[c]:
            return self.distance(s, t, c)
        key = self._key(s, t)
        vkey = (key[0], key[1], c)
        d = self.values.get(vkey)
        if d is None:
            d = self.proxy_values.get(vkey)
        if d is not None:
            return d
        first, other = self._place(key, c, proxy=True)
        h = float(fcl.distance(first, other, fcl.DistanceRequest(), fcl.DistanceResult()))
        h = h if h > 0 else -np.inf
        self.proxy_values[vkey] = h
        return h

    def distance(self, s: int, t: float, c: int) -> float:
        """Signed distance (m) of pair c at fraction t of segment s (cached)."""
        key = self._key(s, t)
        vkey = (key[0], key[1], c)
        d = self.values.get(vkey)
        if d is not None:
            return d
        first, other = self._place(key, c, proxy=False)
        d = _signed_distance(first, other, self.bp.pair_names[c])
        self.values[vkey] = d
        if d < self.best:
            self.best, self.best_at = d, vkey
        if d <= 0 and (self.contact_at is None or vkey < self.contact_at):
            self.contact_at = vkey
        return d

    def _broad_bound(self, s: int, c: int, level: int, index: int) -> float:
        """The broad-phase bound of pair c on the dyadic interval [index, index + 1] / 2^level of segment s."""
        m = self._levels[s]
        if level > m:
            index >>= level - m
            level = m
        return self.pyramids[s][level].item(index, c)

    def _needed(self, bound: float, s: int, t0: float, width: float, tol: float) -> bool:
        """Whether a node with this lower bound (m) starting at fraction t0 of segment s must be refined."""
        if bound < self.best - tol:
            return True  # it may hold a smaller distance than the best so far (never, with tol = inf)
        if bound > 0:
            return False
        if self.contact_at is None:
            return True  # a contact is possible and none is known: the sign is undecided
        # An earlier contact than the earliest known may hide in it (down to _CONTACT_RESOLUTION_M).
        return (s, t0) < self.contact_at[:2] and width > _CONTACT_RESOLUTION_M

    def run(self, tol: float, stop_at_contact: bool, max_evaluations: int) -> MotionClearance:
        if stop_at_contact:
            tol = np.inf
        seeds = _Seeds(self.roots)
        # Nodes: (lower bound, segment, pair, level l, index i: the interval [i, i + 1] / 2^l,
        # value at its start, value at its end, values exact?).
        heap: list = []
        lower = np.inf  # the smallest bound of every node settled without splitting
        while heap or seeds.left():
            if self._spent_enough(max_evaluations):
                break
            node = seeds.pop() if seeds.left() and (not heap or seeds.peek() < heap[0][0]) else heapq.heappop(heap)
            bound = node[0]
            if bound > 0 and not bound < self.best - tol:
                lower = min(lower, bound)
                break  # every node left has a bound at least this large: none is needed
            refined = self._refine(node, tol)
            if isinstance(refined, list):
                for child in refined:
                    heapq.heappush(heap, child)
            else:
                lower = min(lower, refined)  # settled without splitting
        if heap:
            lower = min(lower, min(node[0] for node in heap))
        if seeds.left():
            lower = min(lower, seeds.peek())
        if self.contact_at is None and lower <= 0:
            raise CollisionUndecidedError(
                f"no contact found and none excluded after {len(self.values)} FCL distance queries "
                f"(budget {max_evaluations}): the motion's clearance is undecided")
        return self._result(lower if self.contact_at is None else -np.inf)

    def _spent_enough(self, max_evaluations: int) -> bool:
        """Whether the search must stop for its budget: the evaluation budget, or the depth
        search's queries after the first contact (the deadline raises instead)."""
        self._check_deadline()
        spent = len(self.values) + len(self.proxy_values)
        if spent > max_evaluations:
            return True
        if self.contact_at is not None and self.contact_spent is None:
            self.contact_spent = spent
        # colliding: the deepest penetration found so far is reported as found
        return self.contact_spent is not None and spent > self.contact_spent + _DEPTH_EVALUATIONS

    def _refine(self, node: tuple, tol: float):
        """Evaluate ``node``'s ends and tighten its bound: its two children (a list of nodes), or
        its final bound (a float) when it needs no split."""
        bound, s, c, lv, i, d0, d1, exact = node
        t0, t1 = i / 2**lv, (i + 1) / 2**lv
        width = self.lipschitz.item(s, c) * (t1 - t0)  # a Python float: faster in the loop
        if not self._needed(bound, s, t0, width, tol):
            return bound
        if d0 is None or d1 is None:
            # A new node: the missing end (exact if the other one is, else a hull bound first).
            get = self.distance if exact or not self.objects.has_proxy[c] else self.bound_distance
            d0 = get(s, t0, c) if d0 is None else d0
            d1 = get(s, t1, c) if d1 is None else d1
            exact = exact or not self.objects.has_proxy[c]
        # Hull distances (lower bounds on the mesh's) until the interval is short or the hulls
        # overlap; then the exact ones.
        if not exact and (width <= _EXACT_WIDTH_M or min(d0, d1) == -np.inf):
            d0, d1, exact = self.distance(s, t0, c), self.distance(s, t1, c), True
        bound = max(bound, 0.5 * (d0 + d1 - width))
        if not self._needed(bound, s, t0, width, tol):
            return bound
        if width <= _MIN_SPLIT_M:
            if self.contact_at is None and bound <= 0:
                raise CollisionUndecidedError(
                    f"{self.bp.pair_names[c]} stay within {_MIN_SPLIT_M:g} m of touching on segment {s} "
                    f"near fraction {t0:.9f}: FCL cannot decide contact", self.bp.pair_names[c])
            return bound
        # The children, bounded by the parent and their own broad-phase bound; the middle
        # value is computed only when one of them is refined.
        j = 2 * i
        return [(max(bound, self._broad_bound(s, c, lv + 1, j)), s, c, lv + 1, j, d0, None, exact),
                (max(bound, self._broad_bound(s, c, lv + 1, j + 1)), s, c, lv + 1, j + 1, None, d1, exact)]

    def _result(self, lower: float) -> MotionClearance:
        def where(vkey):
            if vkey is None:
                return None, None, ("", ""), None
            s, t, c = vkey
            return int(s), float(t), self.bp.pair_names[c], self.P[s] + t * self.dq[s]

        s, t, pair, q = where(self.best_at)
        contact = None
        if self.contact_at is not None:
            cs, ct, cpair, cq = where(self.contact_at)
            contact = {"segment": cs, "fraction": ct, "pair": cpair, "configuration": cq}
        return MotionClearance(
            distance_m=float(self.best), lower_bound_m=float(min(lower, self.best)), segment=s, fraction=t,
            pair=pair, configuration=q, contact=contact, evaluations=len(self.values) + len(self.proxy_values),
        )
