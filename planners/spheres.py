"""A sphere model of a robot and a fast, conservative, vectorized collision checker for planners.

**Covering (conservative by construction).** Every collision geometry of the robot is
replaced by spheres whose union contains it:

- sphere: itself; capsule/cylinder of radius r: spheres of radius r + m centred on the axis,
  spaced at most 2·sqrt((r + m)² − r²) apart, the end centres included (any point of the
  solid is within r of an axis point and that axis point within half a spacing of a centre);
- box: a grid of cells, one sphere per cell through its corners (half the cell diagonal);
- mesh: FCL treats a mesh as its triangles, so the triangles are covered. Each triangle is
  subdivided until no edge exceeds ``h`` (``surface_step_m``); every vertex of the
  subdivision is covered by a greedy set cover of spheres centred inside the mesh (radius =
  distance to the nearest surface sample + ``slack_m``). Any point of a triangle with edges
  ≤ h is within h/√3 of one of its vertices (the circumradius bound), so growing every
  sphere by h/√3 makes the union contain every triangle, not only the samples.

Every radius also gets 1e-6 m against rounding in FCL and here. With the sphere–primitive
tests exact, a pair that FCL reports in contact shares a point that lies in one of our
spheres, so the checker never calls free what FCL calls colliding (tested on MBM scenes).
Scene meshes are replaced by their bounding box in the mesh frame (conservative). Parameters
used for meshes: h = 8 mm (margin h/√3 = 4.6 mm), slack 15 mm, 15 mm grid of interior
centres; primitives: slack 5 mm on capsules/cylinders, box cells of at least 1 cm. On the
Panda this gives 270 spheres and about 5 % false collisions on random MBM configurations.

**Checking.** A three-level hierarchy, vectorized over the whole batch with no Python loop over
links, obstacles or pairs: the geometries of one body form a group (one bounding sphere), each
group is cut into clusters of at most 8 spheres (one bounding sphere each). Groups no joint
moves (the base) are tested against the world once, when the checker is built. World: every
moving group's bounding sphere against every obstacle with one exact point–solid distance
formula (boxes, spheres, capsules, cylinders; meshes as their box); the clusters of the
candidate (configuration, group, obstacle) triples; the spheres of the surviving clusters, all
flattened into single arrays. Self-collision: group pairs with a non-allowed geometry pair,
then their cluster pairs, then each side's spheres against the other cluster's bounding sphere,
then the surviving sphere pairs. Every level tests an enclosing sphere exactly, so no level can
drop a contact of the level below: the answer is as conservative as the covering.

Units: m, rad; frames: the robot base frame. This is a planner's fast check, never a
substitute for the final FCL validation in ``planners/validate.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Shape, Sphere
from motionkit.robots.model import ArmModel

from .scene import Scene, SceneError

_ROUNDING_MARGIN = 1e-6


# ---- covering shapes with spheres ------------------------------------------------------------


def cover_segment(radius: float, length: float, slack: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (K, 3) on the local z axis, radii (K,)) covering a capsule of ``radius``
    and straight ``length`` (a cylinder is inside the capsule of the same size)."""
    R = radius + slack
    spacing = 2.0 * np.sqrt(R * R - radius * radius)
    k = max(2, int(np.ceil(length / spacing)) + 1) if length > 0 else 1
    z = np.linspace(-0.5 * length, 0.5 * length, k)
    return np.column_stack([np.zeros(k), np.zeros(k), z]), np.full(k, R)


def cover_box(size, cell: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Spheres through the corners of a grid of cells covering a box of full ``size`` (3,)."""
    size = np.asarray(size, dtype=float)
    if cell is None:
        # Cells about as thick as the box's thinnest side, at least 1 cm, at most 10 per side.
        cell = max(float(size.min()), 0.1 * float(size.max()), 0.01)
    n = np.maximum(1, np.ceil(size / cell - 1e-9)).astype(int)
    step = size / n
    axes = [(np.arange(n[i]) + 0.5) * step[i] - 0.5 * size[i] for i in range(3)]
    C = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return C, np.full(len(C), 0.5 * float(np.linalg.norm(step)))


def _subdivide(V: np.ndarray, F: np.ndarray, h: float) -> np.ndarray:
    """Vertices of a subdivision of every triangle into pieces with edges ≤ ``h`` (P, 3)."""
    tri = V[F]  # (T, 3, 3)
    edges = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    n = np.maximum(1, np.ceil(edges / h)).astype(int)
    out = [V]
    for k in np.unique(n):
        if k == 1:
            continue
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = (i + j) <= k
        a, b = i[keep] / k, j[keep] / k
        bary = np.column_stack([1.0 - a - b, a, b])  # (B, 3)
        out.append(np.einsum("bk,tkd->tbd", bary, tri[n == k]).reshape(-1, 3))
    return np.unique(np.round(np.vstack(out), 9), axis=0)


def _winding_inside(points: np.ndarray, V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(P,) bool: generalized winding number > 1/2 (Van Oosterom–Strackee solid angles)."""
    inside = np.zeros(len(points), dtype=bool)
    tri = V[F]
    for s in range(0, len(points), 512):
        p = points[s : s + 512]
        A = tri[None, :, 0] - p[:, None]
        B = tri[None, :, 1] - p[:, None]
        C = tri[None, :, 2] - p[:, None]
        a, b, c = (np.linalg.norm(X, axis=2) for X in (A, B, C))
        det = np.einsum("ptk,ptk->pt", A, np.cross(B, C))
        den = a * b * c + np.einsum("ptk,ptk->pt", A, B) * c
        den += np.einsum("ptk,ptk->pt", A, C) * b + np.einsum("ptk,ptk->pt", B, C) * a
        w = np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)
        inside[s : s + 512] = np.abs(w) > 0.5
    return inside


def cover_mesh(
    vertices, faces, *, surface_step_m: float = 0.008, slack_m: float = 0.015, grid_m: float = 0.015
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (K, 3), radii (K,)) whose union contains every triangle of the mesh.

    See the module docstring for the construction and why it is conservative. Interior
    centres come from a ``grid_m`` grid (inside = winding number > 1/2); samples left
    uncovered by them (sharp corners, open or thin meshes) get spheres centred on themselves.
    """
    from scipy.spatial import cKDTree

    V = np.asarray(vertices, dtype=float)
    F = np.asarray(faces, dtype=int)
    samples = _subdivide(V, F, surface_step_m)
    tree = cKDTree(samples)
    lo, hi = V.min(axis=0), V.max(axis=0)
    axes = [
        np.arange(lo[i] + 0.5 * grid_m, hi[i], grid_m) if hi[i] - lo[i] > grid_m else np.array([0.5 * (lo[i] + hi[i])])
        for i in range(3)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    cand = grid[_winding_inside(grid, V, F)]
    covered = np.zeros(len(samples), dtype=bool)
    chosen: list[tuple[np.ndarray, np.ndarray]] = []
    if len(cand):
        d_surf, _ = tree.query(cand)
        members = tree.query_ball_point(cand, d_surf + slack_m)
        gain = np.array([len(m) for m in members], dtype=float)
        # Greedy set cover with lazy gains (a candidate's gain only shrinks).
        while gain.max() > 0:
            k = int(np.argmax(gain))
            m = np.asarray(members[k], dtype=int)
            new = m[~covered[m]]
            if len(new) < gain[k]:
                gain[k] = len(new)
                continue
            covered[new] = True
            chosen.append((cand[k], new))
            gain[k] = 0.0
    while not covered.all():
        i = int(np.flatnonzero(~covered)[0])
        m = np.asarray(tree.query_ball_point(samples[i], slack_m), dtype=int)
        new = m[~covered[m]]
        covered[new] = True
        chosen.append((samples[i], new))
    centres = np.array([c for c, _ in chosen])
    # Final radius: reach of the samples this sphere was chosen for, grown to cover whole triangles.
    radii = np.array([np.linalg.norm(samples[new] - c, axis=1).max() for c, new in chosen])
    return centres, radii + surface_step_m / np.sqrt(3.0)


def cover_shape(
    shape: Shape, *, slack_m: float = 0.005, surface_step_m: float = 0.004
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (K, 3) in the shape frame, radii (K,)) whose union contains ``shape``."""
    if isinstance(shape, Sphere):
        return np.zeros((1, 3)), np.array([float(shape.radius)])
    if isinstance(shape, Capsule | Cylinder):
        return cover_segment(float(shape.radius), float(shape.length), slack_m)
    if isinstance(shape, Box):
        return cover_box(shape.size)
    if isinstance(shape, Mesh):
        return cover_mesh(shape.vertices, shape.faces)
    raise SceneError(f"cannot cover a {type(shape).__name__} with spheres")


# ---- the robot's sphere model ---------------------------------------------------------------


@dataclass(frozen=True)
class SphereModel:
    """Spheres fixed to a robot's links, covering its collision geometry.

    ``link`` (S,) link index (into ``robot.link_poses``), ``centre`` (S, 3) in the link frame,
    ``radius`` (S,) m, ``geometry`` (S,) index into ``geometry_names``.
    """

    robot_name: str
    geometry_names: tuple[str, ...]
    link: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    geometry: np.ndarray

    @property
    def count(self) -> int:
        return len(self.radius)

    @staticmethod
    def for_robot(robot: ArmModel) -> SphereModel:
        """The sphere model of ``robot`` (fitted once per robot object, then cached)."""
        # Catalog robots are shallow copies sharing one geometry tuple: key the cache on it.
        key = (robot.name, id(robot.geometries))
        hit = _MODELS.get(key)
        if hit is not None and hit[0] is robot.geometries:
            return hit[1]
        model = _fit_robot(robot)
        _MODELS[key] = (robot.geometries, model)
        return model

    def centres_world(self, link_poses: np.ndarray) -> np.ndarray:
        """Sphere centres (N, S, 3) in the world for link poses (N, L, 4, 4)."""
        T = link_poses[:, self.link]
        return np.einsum("nsij,sj->nsi", T[..., :3, :3], self.centre) + T[..., :3, 3]


_MODELS: dict[tuple[str, int], tuple[tuple, SphereModel]] = {}


def _fit_robot(robot: ArmModel) -> SphereModel:
    links, centres, radii, owner = [], [], [], []
    for i, g in enumerate(robot.geometries):
        C, r = cover_shape(g.shape)
        off = np.asarray(g.offset, dtype=float)
        centres.append(C @ off[:3, :3].T + off[:3, 3])
        radii.append(r + _ROUNDING_MARGIN)
        links.append(np.full(len(r), g.link))
        owner.append(np.full(len(r), i))
    return SphereModel(
        robot_name=robot.name,
        geometry_names=tuple(g.name for g in robot.geometries),
        link=np.concatenate(links).astype(int),
        centre=np.vstack(centres),
        radius=np.concatenate(radii),
        geometry=np.concatenate(owner).astype(int),
    )


# ---- obstacles as flat arrays: one distance formula for every primitive ------------------------


class _Obstacles:
    """Scene obstacles as flat arrays with one exact point–solid distance formula for all types.

    Every obstacle is a core, a point set grown by a rounding radius ``rr``: a box is its own
    core (half extents ``half``, ``rr`` = 0); a sphere is a point grown by its radius; a capsule a
    segment (half extents (0, 0, h)) grown by its radius; a cylinder is a disc of radius ``rc``
    swept along z over ±h (``cyl`` True). The squared distance from a local point to the core is
    ``ex² + ey² + ez²`` with ``e = max(|p| - half, 0)``, the x-y part replaced for cylinders by
    ``max(ρ - rc, 0)²``. A ball of radius r touches the obstacle iff that is ≤ (r + rr)².
    Meshes are replaced by their bounding box in the mesh frame (conservative).
    """

    def __init__(self, scene: Scene) -> None:
        R, p, half, rc, rr, cyl = [], [], [], [], [], []
        for o in scene.obstacles:
            s, pose = o.shape, np.asarray(o.pose, dtype=float)
            if isinstance(s, Mesh):
                V = np.asarray(s.vertices, dtype=float)
                lo, hi = V.min(axis=0), V.max(axis=0)
                pose = pose.copy()
                pose[:3, 3] = pose[:3, :3] @ (0.5 * (lo + hi)) + pose[:3, 3]
                s = Box(tuple(hi - lo))
            R.append(pose[:3, :3])
            p.append(pose[:3, 3])
            if isinstance(s, Box):
                half.append(0.5 * np.asarray(s.size, dtype=float))
                rc.append(0.0), rr.append(0.0), cyl.append(False)
            elif isinstance(s, Sphere):
                half.append(np.zeros(3))
                rc.append(0.0), rr.append(float(s.radius)), cyl.append(False)
            elif isinstance(s, Cylinder):
                half.append(np.array([0.0, 0.0, 0.5 * s.length]))
                rc.append(float(s.radius)), rr.append(0.0), cyl.append(True)
            elif isinstance(s, Capsule):
                half.append(np.array([0.0, 0.0, 0.5 * s.length]))
                rc.append(0.0), rr.append(float(s.radius)), cyl.append(False)
            else:
                raise SceneError(f"obstacle {o.name!r}: the sphere checker cannot test a {type(s).__name__}")
        self.count = len(R)
        # Cylinders last, so that the whole-scene distance splits into two contiguous slices.
        order = np.argsort(np.array(cyl, dtype=bool), kind="stable")
        self.R = np.array(R, dtype=float).reshape(-1, 3, 3)[order]
        self.p = np.array(p, dtype=float).reshape(-1, 3)[order]
        self.half = np.array(half, dtype=float).reshape(-1, 3)[order]
        self.rc = np.array(rc, dtype=float)[order]
        self.rr = np.array(rr, dtype=float)[order]
        self.cyl = np.array(cyl, dtype=bool)[order]
        self.any_cyl = bool(self.cyl.any())
        self._n_plain = int((~self.cyl).sum())
        # local = x R_o - p_o R_o for every obstacle at once: x (M, 3) against (3, 3·O) and (3·O,).
        self._Rcat = np.concatenate(list(self.R), axis=1) if self.count else np.zeros((3, 0))
        self._bcat = -np.einsum("oi,oij->oj", self.p, self.R).reshape(-1)
        self._half_flat = self.half.reshape(-1)

    def core_gap2(self, local: np.ndarray, o) -> np.ndarray:
        """Squared distance (...,) from points ``local`` (..., 3), each in the frame of obstacle ``o``
        (index array broadcasting against ``local[..., 0]``, or a slice), to that obstacle's core."""
        e = np.maximum(np.abs(local) - self.half[o], 0.0)
        g = e[..., 2] * e[..., 2]
        exy = e[..., 0] * e[..., 0] + e[..., 1] * e[..., 1]
        if self.any_cyl:
            rho = np.sqrt(local[..., 0] ** 2 + local[..., 1] ** 2)
            ec = np.maximum(rho - self.rc[o], 0.0)
            exy = np.where(self.cyl[o], ec * ec, exy)
        return g + exy

    def gap2_all(self, X: np.ndarray) -> np.ndarray:
        """Squared distance (..., O) from points ``X`` (..., 3) to every obstacle's core."""
        shape = X.shape[:-1]
        X = X.reshape(-1, 3)
        R = self._Rcat
        # Written out: contiguous (M, 3·O) rows, no BLAS start-up on tiny products.
        local = X[:, 0:1] * R[0] + X[:, 1:2] * R[1] + X[:, 2:3] * R[2] + self._bcat
        e = np.abs(local)
        e -= self._half_flat
        np.maximum(e, 0.0, out=e)
        e *= e
        e = e.reshape(len(X), self.count, 3)
        out = e[..., 2].copy()
        k = self._n_plain
        out[:, :k] += e[:, :k, 0] + e[:, :k, 1]
        if k < self.count:
            L = local.reshape(len(X), self.count, 3)[:, k:]
            rho = np.sqrt(L[..., 0] ** 2 + L[..., 1] ** 2)
            ec = np.maximum(rho - self.rc[k:], 0.0)
            out[:, k:] += ec * ec
        return out.reshape(*shape, self.count)


# ---- the checker ------------------------------------------------------------------------------


def _group_key(name: str, link: int) -> tuple[int, str]:
    """Geometries of one body split into numbered pieces (``panda_leftfinger_0`` … ``_3``) form one group."""
    stem, _, tail = name.rpartition("_")
    return (link, stem if stem and tail.isdigit() else name)


def _expand(counts: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For items with ``counts`` (C,) and ``starts`` (C,) into a flat table: (owner (P,), index (P,))."""
    owner = np.repeat(np.arange(len(counts)), counts)
    first = np.cumsum(counts) - counts
    return owner, np.arange(owner.size) - first[owner] + starts[owner]


def _bisect(C: np.ndarray, r: np.ndarray, idx: np.ndarray, size: int) -> list[np.ndarray]:
    """Split sphere indices ``idx`` by recursive halving along the longest extent into chunks ≤ ``size``."""
    if len(idx) <= size:
        return [idx]
    X = C[idx]
    axis = int(np.argmax(X.max(axis=0) - X.min(axis=0)))
    order = idx[np.argsort(X[:, axis], kind="stable")]
    half = len(order) // 2
    return _bisect(C, r, order[:half], size) + _bisect(C, r, order[half:], size)


def _enclosing(C: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, float]:
    """A sphere (centre (3,), radius) containing the spheres (C (K, 3), r (K,))."""
    c = 0.5 * (C.min(axis=0) + C.max(axis=0))
    return c, float((np.linalg.norm(C - c, axis=1) + r).max())


class SphereChecker:
    """Conservative batch collision checks of a robot's sphere model against a scene.

    ``scene`` must have a robot. Obstacles: boxes, spheres, cylinders, capsules exactly;
    meshes as their bounding box. Self-collision: spheres of non-allowed geometry pairs.
    ``inflate_m`` grows every robot sphere (m; 0 by default).

    A three-level sphere hierarchy with no Python loop over links, obstacles or pairs in the
    hot path: the geometries of a body form a *group* (one bounding sphere), each group is split
    into *clusters* of at most ``cluster_size`` spheres (one bounding sphere each), clusters hold
    the spheres. Groups no joint moves (the base) are tested against the world once, here. Per
    batch: the moving groups' bounding spheres against every obstacle (exact distance, all
    configurations at once); the (configuration, cluster, obstacle) triples of the candidates;
    the spheres of the surviving triples, all flattened into single arrays. Self-collision the
    same way over the non-allowed group pairs, cluster pairs and sphere pairs. Every level tests
    an enclosing sphere exactly, so no level can drop a contact of the level below.
    """

    def __init__(self, scene: Scene, *, inflate_m: float = 0.0, cluster_size: int = 8) -> None:
        if scene.robot is None:
            raise SceneError("SphereChecker needs a scene with a robot")
        if inflate_m < 0:
            raise SceneError(f"inflate_m must be >= 0, got {inflate_m}")
        if cluster_size < 1:
            raise SceneError(f"cluster_size must be >= 1, got {cluster_size}")
        self.scene = scene
        self.robot = robot = scene.robot
        self.model = m = SphereModel.for_robot(robot)
        self.inflate_m = float(inflate_m)
        self.obstacles = O = _Obstacles(scene)
        from .validate import motion_bound

        geoms = robot.geometries
        moving_geo = motion_bound(robot).geometry_weights.sum(axis=1) > 0
        keys: dict[tuple[int, str], int] = {}
        geo_group = np.array([keys.setdefault(_group_key(g.name, g.link), len(keys)) for g in geoms], dtype=int)
        G = len(keys)
        g_link = np.array([geoms[int(np.flatnonzero(geo_group == k)[0])].link for k in range(G)], dtype=int)
        g_moving = np.array([bool(moving_geo[geo_group == k].any()) for k in range(G)])
        # Spheres ordered by group, then cluster: cluster j owns s_*[k_start[j] : k_start[j] + k_count[j]].
        radius = m.radius + self.inflate_m
        sphere_group = geo_group[m.geometry]
        order, k_group = [], []
        for g in range(G):
            for chunk in _bisect(m.centre, radius, np.flatnonzero(sphere_group == g), cluster_size):
                order.append(chunk)
                k_group.append(g)
        self._s_c = m.centre[np.concatenate(order)]
        self._s_r = radius[np.concatenate(order)]
        self._s_geo = m.geometry[np.concatenate(order)]
        K = len(order)
        self._k_group = np.array(k_group, dtype=int)
        self._k_count = np.array([len(c) for c in order], dtype=int)
        self._k_start = np.cumsum(self._k_count) - self._k_count
        self._k_link = g_link[self._k_group]
        self._k_c, self._k_r = np.zeros((K, 3)), np.zeros(K)
        for j in range(K):
            sl = slice(self._k_start[j], self._k_start[j] + self._k_count[j])
            self._k_c[j], self._k_r[j] = _enclosing(self._s_c[sl], self._s_r[sl])
        self._s_link = np.repeat(self._k_link, self._k_count)
        # Groups: bounding sphere over their spheres, cluster range.
        self._g_link = g_link
        self._g_kcount = np.bincount(self._k_group, minlength=G)
        self._g_kstart = np.cumsum(self._g_kcount) - self._g_kcount
        self._g_c, self._g_r = np.zeros((G, 3)), np.zeros(G)
        for g in range(G):
            sl = slice(self._k_start[self._g_kstart[g]], self._k_start[self._g_kstart[g]] + self._k_count[
                self._g_kstart[g]: self._g_kstart[g] + self._g_kcount[g]].sum())
            self._g_c[g], self._g_r[g] = _enclosing(self._s_c[sl], self._s_r[sl])
        self._mg = np.flatnonzero(g_moving)
        self._mg_link = g_link[self._mg]
        self._mg_c, self._mg_r = self._g_c[self._mg], self._g_r[self._mg]
        # Static groups against the world, once (their pose is the same in every configuration).
        L0 = np.asarray(robot.link_poses(robot.home), dtype=float)
        self._static_hit = False
        static = np.flatnonzero(~g_moving[self._k_group[np.repeat(np.arange(K), self._k_count)]])
        if len(static) and O.count:
            T = L0[self._s_link[static]]
            X = np.einsum("sij,sj->si", T[:, :3, :3], self._s_c[static]) + T[:, :3, 3]
            self._static_hit = bool((O.gap2_all(X) <= (self._s_r[static][:, None] + O.rr) ** 2).any())
        self._build_self_tables(geo_group, g_moving)

    def _build_self_tables(self, geo_group: np.ndarray, g_moving: np.ndarray) -> None:
        """Non-allowed pairs as three flat tables: group pairs → cluster pairs → sphere pairs."""
        robot, names = self.robot, self.model.geometry_names
        n_geo = len(names)
        bad = np.zeros((n_geo, n_geo), dtype=bool)
        for i in range(n_geo):
            for j in range(i + 1, n_geo):
                gi, gj = int(geo_group[i]), int(geo_group[j])
                if robot.allowed(names[i], names[j]) or not (g_moving[gi] or g_moving[gj]):
                    continue
                if gi == gj:
                    raise SceneError(f"{robot.name}: {names[i]} and {names[j]} share a rigid body but may collide")
                bad[i, j] = bad[j, i] = True
        self.self_pairs = int(bad.sum() // 2)
        G = len(self._g_link)
        # Group pairs → cluster pairs; a cluster pair's spheres are all tested against each other,
        # so the allowed matrix must be uniform over a pair of groups (true when a group is a body).
        first_geo = [int(np.flatnonzero(geo_group == g)[0]) for g in range(G)]
        pa, pb, p_kstart, p_kcount, ka, kb = [], [], [], [], [], []
        for a in range(G):
            for b in range(a + 1, G):
                block = bad[np.ix_(geo_group == a, geo_group == b)]
                if block.any() != block.all():
                    raise SceneError(f"{robot.name}: the allowed-collision matrix splits the bodies of "
                                     f"{names[first_geo[a]]} and {names[first_geo[b]]}")
                if not block.any():
                    continue
                ks_a = np.arange(self._g_kstart[a], self._g_kstart[a] + self._g_kcount[a])
                ks_b = np.arange(self._g_kstart[b], self._g_kstart[b] + self._g_kcount[b])
                pa.append(a), pb.append(b), p_kstart.append(len(ka)), p_kcount.append(len(ks_a) * len(ks_b))
                ka.extend(np.repeat(ks_a, len(ks_b))), kb.extend(np.tile(ks_b, len(ks_a)))
        as_int = lambda v: np.array(v, dtype=int)  # noqa: E731
        self._pa, self._pb, self._p_kstart, self._p_kcount = map(as_int, (pa, pb, p_kstart, p_kcount))
        self._ka, self._kb = as_int(ka), as_int(kb)

    # ---- queries ------------------------------------------------------------------------
    def in_collision(self, q) -> bool:
        """Conservative collision test of one configuration (dof,)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.robot.dof,):
            raise SceneError(f"{self.robot.name}: expected a configuration of {self.robot.dof} joints, got {q.shape}")
        return bool(self._check(q[None], 0.0)[0])

    def in_collision_batch(self, Q) -> np.ndarray:
        """(N,) bool for configurations ``Q`` (N, dof): True = possibly colliding, False = surely free."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.robot.dof:
            raise SceneError(
                f"{self.robot.name}: expected configurations of shape (N, {self.robot.dof}), got {Q.shape}"
            )
        if not np.all(np.isfinite(Q)):
            raise SceneError(f"{self.robot.name}: configurations contain non-finite values")
        return self._check(Q, 0.0)

    def edge_free(self, q0, q1, step: float, *, swept: bool = False) -> bool:
        """True when the straight edge q0 → q1 is free at samples ``step`` apart (max-norm, rad or m).

        One vectorized call for the whole edge (both ends included). With ``swept=True`` every
        sphere is grown by half the largest point motion between two samples (bound from
        ``validate.motion_bound``), which makes the answer conservative for the continuous
        motion too: any point between two samples is within that distance of one of them.
        """
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        if q0.shape != (self.robot.dof,) or q1.shape != (self.robot.dof,):
            raise SceneError(f"{self.robot.name}: edge ends must have shape ({self.robot.dof},)")
        if not step > 0:
            raise SceneError(f"edge step must be positive, got {step}")
        n = max(1, int(np.ceil(np.abs(q1 - q0).max() / step - 1e-9)))  # 1e-9: 0.4 - 0.3 is not 0.1
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        Q = q0 + t * (q1 - q0)
        grow = 0.0
        if swept:
            from .validate import motion_bound

            grow = 0.5 * motion_bound(self.robot).displacement((q1 - q0) / n)
        return not bool(self._check(Q, grow).any())

    # ---- the hierarchical test ----------------------------------------------------------
    def _check(self, Q: np.ndarray, grow: float) -> np.ndarray:
        N = len(Q)
        hit = np.full(N, self._static_hit)
        if self._static_hit:
            return hit
        L = self.robot.link_poses_batch(Q)
        Rl, pl = L[..., :3, :3], L[..., :3, 3]  # (N, links, 3, 3), (N, links, 3)
        O = self.obstacles
        if O.count and len(self._mg):
            self._world_check(Rl, pl, grow, hit)
        if len(self._pa):
            self._self_check(Rl, pl, grow, hit)
        return hit

    def _world_check(self, Rl: np.ndarray, pl: np.ndarray, grow: float, hit: np.ndarray) -> None:
        O = self.obstacles
        # Level 1: bounding sphere of every moving group against every obstacle, exactly.
        c = _rotate(Rl[:, self._mg_link], self._mg_c) + pl[:, self._mg_link]  # (N, Gm, 3)
        n_i, g_i, o_i = np.nonzero(O.gap2_all(c) <= (self._mg_r[:, None] + grow + O.rr) ** 2)
        if not n_i.size:
            return
        # Level 2: the clusters of the candidate groups; the transform into the obstacle frame
        # is per (configuration, link, obstacle): local = M x + t, M = R_oᵀ R_l, t = R_oᵀ (p_l - p_o).
        g = self._mg[g_i]
        lk = self._g_link[g]
        Ro_t = np.swapaxes(O.R[o_i], 1, 2)
        M = Ro_t @ Rl[n_i, lk]
        t = np.einsum("cij,cj->ci", Ro_t, pl[n_i, lk] - O.p[o_i])
        own, k = _expand(self._g_kcount[g], self._g_kstart[g])
        oo = o_i[own]
        keep = O.core_gap2(_rotate(M[own], self._k_c[k]) + t[own], oo) <= (self._k_r[k] + grow + O.rr[oo]) ** 2
        own, k = own[keep], k[keep]
        if not own.size:
            return
        # Level 3: the spheres of the surviving clusters.
        own2, s = _expand(self._k_count[k], self._k_start[k])
        c_of = own[own2]
        oo = o_i[c_of]
        close = O.core_gap2(_rotate(M[c_of], self._s_c[s]) + t[c_of], oo) <= (self._s_r[s] + grow + O.rr[oo]) ** 2
        hit[n_i[c_of[close]]] = True

    def _self_check(self, Rl: np.ndarray, pl: np.ndarray, grow: float, hit: np.ndarray) -> None:
        """Mark configurations whose non-allowed sphere pairs overlap (in place on ``hit``)."""
        ga, gb = self._pa, self._pb
        d = (_rotate(Rl[:, self._g_link[ga]], self._g_c[ga]) + pl[:, self._g_link[ga]]
             - _rotate(Rl[:, self._g_link[gb]], self._g_c[gb]) - pl[:, self._g_link[gb]])  # (N, P, 3)
        reach = self._g_r[ga] + self._g_r[gb] + 2.0 * grow
        n_i, p_i = np.nonzero((np.einsum("npk,npk->np", d, d) <= reach**2) & ~hit[:, None])
        if not n_i.size:
            return
        # Cluster pairs of the candidate group pairs (cluster centres only of those configurations).
        states, n_u = np.unique(n_i, return_inverse=True)
        R, p = Rl[states], pl[states]
        Kc = _rotate(R[:, self._k_link], self._k_c) + p[:, self._k_link]  # (U, K, 3)
        own, kp = _expand(self._p_kcount[p_i], self._p_kstart[p_i])
        u = n_u[own]
        ka, kb = self._ka[kp], self._kb[kp]
        d = Kc[u, ka] - Kc[u, kb]
        reach = self._k_r[ka] + self._k_r[kb] + 2.0 * grow
        keep = np.einsum("ik,ik->i", d, d) <= reach**2
        u, ka, kb = u[keep], ka[keep], kb[keep]
        if not u.size:
            return
        # Each side's spheres against the other cluster's bounding sphere …
        Xa, ra, own_a = self._survivors(R, p, u, ka, Kc[u, kb], self._k_r[kb] + 2.0 * grow)
        Xb, rb, own_b = self._survivors(R, p, u, kb, Kc[u, ka], self._k_r[ka] + 2.0 * grow)
        C = len(u)
        na = np.bincount(own_a, minlength=C)
        nb = np.bincount(own_b, minlength=C)
        # … then every pair of survivors of a cluster pair (the pair's blocks are all non-allowed).
        own, j = _expand(na * nb, np.zeros(C, dtype=int))
        first_a = np.cumsum(na) - na
        first_b = np.cumsum(nb) - nb
        ia = first_a[own] + j // nb[own]
        ib = first_b[own] + j % nb[own]
        d = Xa[ia] - Xb[ib]
        reach = ra[ia] + rb[ib] + 2.0 * grow
        hit[states[u[own[np.einsum("ik,ik->i", d, d) <= reach**2]]]] = True

    def _survivors(self, R, p, u, k, centre, radius):
        """World centres (M, 3), radii (M,) and owner (M,) of the spheres of clusters ``k`` (C,) at
        configurations ``u`` (C,) that touch a sphere (``centre`` (C, 3), ``radius`` (C,)), by owner."""
        own, s = _expand(self._k_count[k], self._k_start[k])
        lk = self._s_link[s]
        X = _rotate(R[u[own], lk], self._s_c[s]) + p[u[own], lk]
        d = X - centre[own]
        keep = np.einsum("ik,ik->i", d, d) <= (self._s_r[s] + radius[own]) ** 2
        return X[keep], self._s_r[s][keep], own[keep]


def _rotate(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """R @ x for stacks: R (..., 3, 3), x (..., 3) broadcast; written out to avoid BLAS on tiny matrices."""
    return x[..., 0:1] * R[..., :, 0] + x[..., 1:2] * R[..., :, 1] + x[..., 2:3] * R[..., :, 2]
