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

Every radius also gets ``margin_m`` (1e-6 m) against rounding in FCL and here. With the
sphere–primitive tests exact, a pair that FCL reports in contact shares a point that lies in
one of our spheres, so the checker never calls free what FCL calls colliding (tested on MBM
scenes). Scene meshes are replaced by their bounding box in the mesh frame (conservative).

**Checking.** Two levels, both vectorized over the whole batch: one bounding sphere per
geometry against every obstacle and every non-allowed geometry pair, then the fine spheres
of only the candidate (configuration, geometry, obstacle) and (configuration, pair) triples.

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


# ---- sphere–primitive distance tests (exact) ---------------------------------------------------


def _box_gap2(p_local: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Squared distance (...,) from local points (..., 3) to a solid box of half extents (..., 3)."""
    e = np.maximum(np.abs(p_local) - half, 0.0)
    return e[..., 0] ** 2 + e[..., 1] ** 2 + e[..., 2] ** 2


def _sphere_gap2(p_local: np.ndarray, radius: np.ndarray) -> np.ndarray:
    d = np.sqrt(np.einsum("...k,...k->...", p_local, p_local))
    return np.maximum(d - radius, 0.0) ** 2


def _cylinder_gap2(p_local: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    rho = np.sqrt(p_local[..., 0] ** 2 + p_local[..., 1] ** 2)
    return np.maximum(rho - radius, 0.0) ** 2 + np.maximum(np.abs(p_local[..., 2]) - half, 0.0) ** 2


def _capsule_gap2(p_local: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    z = np.clip(p_local[..., 2], -half, half)
    d = np.sqrt(p_local[..., 0] ** 2 + p_local[..., 1] ** 2 + (p_local[..., 2] - z) ** 2)
    return np.maximum(d - radius, 0.0) ** 2


class _Obstacles:
    """Scene obstacles as arrays, one group per primitive type (meshes as their local box)."""

    def __init__(self, scene: Scene) -> None:
        R, p, kind, a, b = [], [], [], [], []
        for o in scene.obstacles:
            s = o.shape
            if isinstance(s, Mesh):
                V = np.asarray(s.vertices, dtype=float)
                lo, hi = V.min(axis=0), V.max(axis=0)
                T = o.pose.copy()
                T[:3, 3] = o.pose[:3, :3] @ (0.5 * (lo + hi)) + o.pose[:3, 3]
                s, pose = Box(tuple(hi - lo)), T
            else:
                pose = o.pose
            R.append(pose[:3, :3])
            p.append(pose[:3, 3])
            if isinstance(s, Box):
                kind.append(0)
                a.append(0.5 * np.asarray(s.size, dtype=float))
                b.append(0.0)
            elif isinstance(s, Sphere):
                kind.append(1)
                a.append(np.array([s.radius, 0.0, 0.0]))
                b.append(0.0)
            elif isinstance(s, Cylinder):
                kind.append(2)
                a.append(np.array([s.radius, 0.0, 0.0]))
                b.append(0.5 * s.length)
            else:
                kind.append(3)
                a.append(np.array([s.radius, 0.0, 0.0]))
                b.append(0.5 * s.length)
        self.count = len(kind)
        self.R = np.array(R).reshape(-1, 3, 3)
        self.p = np.array(p).reshape(-1, 3)
        self.kind = np.array(kind, dtype=int)
        self.a = np.array(a).reshape(-1, 3)
        self.b = np.array(b)

        # local = (x - p_o) R_o for every obstacle at once: one (M, 3) @ (3, 3·O) product.
        self._Rcat = np.concatenate(list(self.R), axis=1) if self.count else np.zeros((3, 0))
        self._bcat = -np.einsum("oi,oij->oj", self.p, self.R).reshape(-1)
        self._groups = [(k, np.flatnonzero(self.kind == k)) for k in range(4) if (self.kind == k).any()]

    def _kind_gap2(self, k: int, local: np.ndarray, oi) -> np.ndarray:
        if k == 0:
            return _box_gap2(local, self.a[oi])
        if k == 1:
            return _sphere_gap2(local, self.a[oi, 0])
        if k == 2:
            return _cylinder_gap2(local, self.a[oi, 0], self.b[oi])
        return _capsule_gap2(local, self.a[oi, 0], self.b[oi])

    def gap2_all(self, X: np.ndarray) -> np.ndarray:
        """Squared distance (M, O) from points ``X`` (M, 3) to every obstacle (0 inside)."""
        # Written out: a BLAS call on a (M, 3) @ (3, 3·O) product is slower here (thread start-up).
        R = self._Rcat
        local = (X[:, 0:1] * R[0] + X[:, 1:2] * R[1] + X[:, 2:3] * R[2] + self._bcat).reshape(len(X), self.count, 3)
        out = np.empty((len(X), self.count))
        for k, idx in self._groups:
            out[:, idx] = self._kind_gap2(k, local[:, idx], idx)
        return out

    def gap2_one(self, X: np.ndarray, obstacle: np.ndarray) -> np.ndarray:
        """Squared distance (C, K) from points ``X`` (C, K, 3) to obstacle ``obstacle[c]`` (C,) each."""
        out = np.empty(X.shape[:2])
        kind = self.kind[obstacle]
        for k, _ in self._groups:
            m = np.flatnonzero(kind == k)
            if not len(m):
                continue
            oi = obstacle[m]
            # local = (x - p) R, i.e. R^T (x - p), for each candidate's own obstacle.
            Rt = np.swapaxes(self.R[oi], 1, 2)[:, None]
            local = _rotate(Rt, X[m] - self.p[oi][:, None])
            out[m] = self._kind_gap2(k, local, oi[:, None])
        return out


# ---- the checker ------------------------------------------------------------------------------


class SphereChecker:
    """Conservative batch collision checks of a robot's sphere model against a scene.

    ``scene`` must have a robot. Obstacles: boxes, spheres, cylinders, capsules exactly;
    meshes as their bounding box. Self-collision: spheres of non-allowed geometry pairs.
    ``inflate_m`` grows every robot sphere (m; 0 by default).
    """

    def __init__(self, scene: Scene, *, inflate_m: float = 0.0) -> None:
        if scene.robot is None:
            raise SceneError("SphereChecker needs a scene with a robot")
        if inflate_m < 0:
            raise SceneError(f"inflate_m must be >= 0, got {inflate_m}")
        self.scene = scene
        self.robot = scene.robot
        self.model = SphereModel.for_robot(self.robot)
        self.inflate_m = float(inflate_m)
        self.obstacles = _Obstacles(scene)
        m = self.model
        G = len(m.geometry_names)
        from .validate import motion_bound

        # Geometries no joint moves (the base) are tested against the world once, here.
        moving = motion_bound(self.robot).geometry_weights.sum(axis=1) > 0
        self._world_sets = _SphereSets(m, [[g] for g in range(G)])  # one set per geometry
        self._moving = np.flatnonzero(moving)
        static = _SphereSets(m, [[g] for g in range(G) if not moving[g]])
        self._static_hit = False
        if static.count and self.obstacles.count:
            L0 = np.asarray(self.robot.link_poses(self.robot.home))[static.link]
            C = _rotate(L0[:, None, :3, :3], static.fine_c) + L0[:, None, :3, 3]
            gap2 = self.obstacles.gap2_all(C.reshape(-1, 3)).reshape(static.count, -1, self.obstacles.count)
            self._static_hit = bool((gap2 <= ((static.fine_r + self.inflate_m) ** 2)[:, :, None]).any())
        # Self-collision bodies: non-allowed pairs grouped as (A on link la) x (B on link lb) products,
        # so e.g. link 5 against the eight finger boxes is one coarse test, not eight.
        names = m.geometry_names
        links = [g.link for g in self.robot.geometries]
        partners: dict[tuple[int, int], list[int]] = {}
        for i in range(G):
            for j in range(i + 1, G):
                if not self.robot.allowed(names[i], names[j]):
                    partners.setdefault((i, links[j]), []).append(j)
        bodies: dict[tuple[int, tuple[int, ...]], list[int]] = {}
        for (i, _), js in partners.items():
            bodies.setdefault((links[i], tuple(js)), []).append(i)
        set_a = [A for A in bodies.values()]
        set_b = [list(B) for (_, B) in bodies]
        self._self_sets = _SphereSets(m, set_a + set_b)
        self._pa = np.arange(len(set_a))
        self._pb = np.arange(len(set_a), len(set_a) + len(set_b))
        # The geometry pairs inside each body pair, the one with more spheres first (it is the
        # one filtered against the other's bounding sphere before the full sphere-sphere test).
        counts = np.bincount(m.geometry, minlength=G)
        gp_a, gp_b, start, size = [], [], [], []
        for A, Bs in zip(set_a, set_b, strict=True):
            start.append(len(gp_a))
            for i in A:
                for j in Bs:
                    first, second = (i, j) if counts[i] >= counts[j] else (j, i)
                    gp_a.append(first)
                    gp_b.append(second)
            size.append(len(A) * len(Bs))
        self._gp_a = np.array(gp_a, dtype=int)
        self._gp_b = np.array(gp_b, dtype=int)
        self._bp_start = np.array(start, dtype=int)
        self._bp_size = np.array(size, dtype=int)
        self.self_pairs = len(gp_a)

    # ---- queries ------------------------------------------------------------------------
    def in_collision(self, q) -> bool:
        """Conservative collision test of one configuration (dof,)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.robot.dof,):
            raise SceneError(f"{self.robot.name}: expected a configuration of {self.robot.dof} joints, got {q.shape}")
        return bool(self._check(q[None], self.inflate_m)[0])

    def in_collision_batch(self, Q) -> np.ndarray:
        """(N,) bool for configurations ``Q`` (N, dof): True = possibly colliding, False = surely free."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.robot.dof:
            raise SceneError(
                f"{self.robot.name}: expected configurations of shape (N, {self.robot.dof}), got {Q.shape}"
            )
        if not np.all(np.isfinite(Q)):
            raise SceneError(f"{self.robot.name}: configurations contain non-finite values")
        return self._check(Q, self.inflate_m)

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
        n = max(1, int(np.ceil(np.abs(q1 - q0).max() / step)))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        Q = q0 + t * (q1 - q0)
        grow = self.inflate_m
        if swept:
            from .validate import motion_bound

            grow += 0.5 * motion_bound(self.robot).displacement((q1 - q0) / n)
        return not bool(self._check(Q, grow).any())

    # ---- the two-level test -------------------------------------------------------------
    def _check(self, Q: np.ndarray, grow: float) -> np.ndarray:
        N = len(Q)
        L = self.robot.link_poses_batch(Q) if N > 4 else np.array([self.robot.link_poses(q) for q in Q])
        hit = np.full(N, self._static_hit)
        O = self.obstacles
        W = self._world_sets  # one set per geometry
        Lw = L[:, W.link]
        Rg, pg = Lw[..., :3, :3], Lw[..., :3, 3]  # (N, G, 3, 3), (N, G, 3)
        Cc = _rotate(Rg, W.coarse_c) + pg  # (N, G, 3) geometry bounding-sphere centres
        rc = W.coarse_r + grow
        mv = self._moving
        if O.count and len(mv):
            gap2 = O.gap2_all(Cc[:, mv].reshape(-1, 3)).reshape(N, len(mv), O.count)
            n_i, g_i, o_i = np.nonzero(gap2 <= (rc[mv] ** 2)[None, :, None])
            if len(n_i):
                g_i = mv[g_i]
                # Fine level: every sphere of geometry g at configuration n against obstacle o.
                Cf = _rotate(Rg[n_i, g_i][:, None], W.fine_c[g_i]) + pg[n_i, g_i][:, None]
                gf2 = O.gap2_one(Cf, o_i)
                hit[n_i[(gf2 <= (W.fine_r[g_i] + grow) ** 2).any(axis=1)]] = True
        if len(self._pa):
            B = self._self_sets
            a, b = self._pa, self._pb
            Lb = L[:, B.link]
            Cb = _rotate(Lb[..., :3, :3], B.coarse_c) + Lb[..., :3, 3]  # (N, sets, 3)
            rb = B.coarse_r + grow
            d = Cb[:, a] - Cb[:, b]
            close = np.einsum("npk,npk->np", d, d) <= (rb[a] + rb[b]) ** 2
            n_i, p_i = np.nonzero(close & ~hit[:, None])
            if len(n_i):
                # Body pair -> its geometry pairs, tested on the geometries' bounding spheres.
                reps = self._bp_size[p_i]
                n_g = np.repeat(n_i, reps)
                offs = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps)
                gp = np.repeat(self._bp_start[p_i], reps) + offs
                ga, gb = self._gp_a[gp], self._gp_b[gp]
                d = Cc[n_g, ga] - Cc[n_g, gb]
                keep = np.einsum("ck,ck->c", d, d) <= (rc[ga] + rc[gb]) ** 2
                n_g, ga, gb = n_g[keep], ga[keep], gb[keep]
                if len(n_g):
                    # Spheres of the first geometry against the bounding sphere of the second …
                    Ca = _rotate(Rg[n_g, ga][:, None], W.fine_c[ga]) + pg[n_g, ga][:, None]
                    da = Ca - Cc[n_g, gb][:, None]
                    reach = W.fine_r[ga] + grow + rc[gb][:, None]
                    c_i, k_i = np.nonzero(np.einsum("cki,cki->ck", da, da) <= reach**2)
                    if len(c_i):
                        # … and each survivor against every sphere of the second.
                        nb, gbb = n_g[c_i], gb[c_i]
                        Cs = _rotate(Rg[nb, gbb][:, None], W.fine_c[gbb]) + pg[nb, gbb][:, None]
                        dd = Ca[c_i, k_i][:, None] - Cs
                        lim = W.fine_r[ga[c_i], k_i][:, None] + W.fine_r[gbb] + 2.0 * grow
                        hit[nb[(np.einsum("mki,mki->mk", dd, dd) <= lim**2).any(axis=1)]] = True
        return hit


def _rotate(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """R @ x for stacks: R (..., 3, 3), x (..., 3) broadcast; written out to avoid BLAS on tiny matrices."""
    return x[..., 0:1] * R[..., :, 0] + x[..., 1:2] * R[..., :, 1] + x[..., 2:3] * R[..., :, 2]


class _SphereSets:
    """Padded sphere tables of sets of geometries that share a link.

    ``link`` (S,), ``fine_c`` (S, K, 3) link frame, ``fine_r`` (S, K) (padding: a far-away
    centre with radius 0, so it never touches anything), ``coarse_c`` (S, 3) and ``coarse_r``
    (S,) one sphere enclosing each set.
    """

    FAR = 1e6

    def __init__(self, model: SphereModel, sets: list[list[int]]) -> None:
        self.count = len(sets)
        members = [np.flatnonzero(np.isin(model.geometry, s)) for s in sets]
        K = max((len(m) for m in members), default=0)
        self.link = np.array([model.link[m[0]] for m in members], dtype=int)
        self.fine_c = np.full((self.count, K, 3), self.FAR)
        self.fine_r = np.zeros((self.count, K))
        self.coarse_c = np.zeros((self.count, 3))
        self.coarse_r = np.zeros(self.count)
        for i, m in enumerate(members):
            if len(set(model.link[m].tolist())) != 1:
                raise SceneError("a sphere set must lie on one link")
            C, r = model.centre[m], model.radius[m]
            self.fine_c[i, : len(m)] = C
            self.fine_r[i, : len(m)] = r
            c = 0.5 * (C.min(axis=0) + C.max(axis=0))
            self.coarse_c[i] = c
            self.coarse_r[i] = float((np.linalg.norm(C - c, axis=1) + r).max())
