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
        # Cells about as thick as the box's thinnest side, but no more than 10 per side.
        cell = max(float(size.min()), 0.1 * float(size.max()), 1e-6)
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


def _box_gap(p_local: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Distance (...,) from local points (..., 3) to a solid box of half extents (..., 3)."""
    return np.linalg.norm(np.maximum(np.abs(p_local) - half, 0.0), axis=-1)


def _cylinder_gap(p_local: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    rho = np.hypot(p_local[..., 0], p_local[..., 1])
    return np.hypot(np.maximum(rho - radius, 0.0), np.maximum(np.abs(p_local[..., 2]) - half, 0.0))


def _capsule_gap(p_local: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    z = np.clip(p_local[..., 2], -half, half)
    d = np.sqrt(p_local[..., 0] ** 2 + p_local[..., 1] ** 2 + (p_local[..., 2] - z) ** 2)
    return np.maximum(d - radius, 0.0)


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

    def _kind_gap(self, k: int, local: np.ndarray, oi) -> np.ndarray:
        if k == 0:
            return _box_gap(local, self.a[oi])
        if k == 1:
            return np.maximum(np.linalg.norm(local, axis=-1) - self.a[oi, 0], 0.0)
        if k == 2:
            return _cylinder_gap(local, self.a[oi, 0], self.b[oi])
        return _capsule_gap(local, self.a[oi, 0], self.b[oi])

    def gap_all(self, X: np.ndarray) -> np.ndarray:
        """Distance (M, O) from points ``X`` (M, 3) to every obstacle (0 inside)."""
        local = (X @ self._Rcat + self._bcat).reshape(len(X), self.count, 3)
        out = np.empty((len(X), self.count))
        for k, idx in self._groups:
            out[:, idx] = self._kind_gap(k, local[:, idx], idx)
        return out

    def gap_one(self, X: np.ndarray, obstacle: np.ndarray) -> np.ndarray:
        """Distance (C, K) from points ``X`` (C, K, 3) to obstacle ``obstacle[c]`` (C,) each."""
        out = np.empty(X.shape[:2])
        kind = self.kind[obstacle]
        for k, _ in self._groups:
            m = np.flatnonzero(kind == k)
            if not len(m):
                continue
            oi = obstacle[m]
            local = (X[m] - self.p[oi][:, None]) @ self.R[oi]
            out[m] = self._kind_gap(k, local, oi[:, None])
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
        # Padded per-geometry sphere tables for the fine level: (G, K) indices, -1 = padding.
        counts = np.bincount(m.geometry, minlength=G)
        K = int(counts.max()) if G else 0
        self._fine = -np.ones((G, K), dtype=int)
        for g in range(G):
            idx = np.flatnonzero(m.geometry == g)
            self._fine[g, : len(idx)] = idx
        self._fine_valid = self._fine >= 0
        safe = np.where(self._fine_valid, self._fine, 0)
        self._fine_c = m.centre[safe]  # (G, K, 3) link frame
        self._fine_r = np.where(self._fine_valid, m.radius[safe], -np.inf)  # padding never hits
        self._geom_link = np.array([g.link for g in self.robot.geometries], dtype=int)
        # Coarse level: one sphere per geometry enclosing its fine spheres.
        self._coarse_c = np.zeros((G, 3))
        self._coarse_r = np.zeros(G)
        for g in range(G):
            idx = np.flatnonzero(m.geometry == g)
            c = 0.5 * (m.centre[idx].min(axis=0) + m.centre[idx].max(axis=0))
            self._coarse_c[g] = c
            self._coarse_r[g] = float((np.linalg.norm(m.centre[idx] - c, axis=1) + m.radius[idx]).max())
        names = m.geometry_names
        pairs = [(a, b) for a in range(G) for b in range(a + 1, G) if not self.robot.allowed(names[a], names[b])]
        self._pa = np.array([p[0] for p in pairs], dtype=int)
        self._pb = np.array([p[1] for p in pairs], dtype=int)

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
        T = L[:, self._geom_link]  # (N, G, 4, 4) link pose of each geometry
        Rg, pg = T[..., :3, :3], T[..., :3, 3]
        Cc = (Rg @ self._coarse_c[..., None])[..., 0] + pg  # (N, G, 3)
        rc = self._coarse_r + grow
        hit = np.zeros(N, dtype=bool)
        O = self.obstacles
        G = Cc.shape[1]
        if O.count:
            gap = O.gap_all(Cc.reshape(-1, 3)).reshape(N, G, O.count)
            n_i, g_i, o_i = np.nonzero(gap <= rc[None, :, None])
            if len(n_i):
                # Fine level: every sphere of geometry g at configuration n against obstacle o.
                Cf = self._fine_c[g_i] @ np.swapaxes(Rg[n_i, g_i], 1, 2) + pg[n_i, g_i][:, None]
                gf = O.gap_one(Cf, o_i)
                hit[n_i[(gf <= self._fine_r[g_i] + grow).any(axis=1)]] = True
        if len(self._pa):
            a, b = self._pa, self._pb
            d = Cc[:, a] - Cc[:, b]
            lim = (rc[a] + rc[b]) ** 2
            n_i, p_i = np.nonzero((np.einsum("npk,npk->np", d, d) <= lim) & ~hit[:, None])
            if len(n_i):
                ga, gb = a[p_i], b[p_i]
                # Middle level: fine spheres of A against the coarse sphere of B.
                Ca = self._fine_c[ga] @ np.swapaxes(Rg[n_i, ga], 1, 2) + pg[n_i, ga][:, None]
                da = np.linalg.norm(Ca - Cc[n_i, gb][:, None], axis=-1)
                c_i, k_i = np.nonzero(da <= self._fine_r[ga] + grow + rc[gb][:, None])
                if len(c_i):
                    # Fine level: each surviving sphere of A against every sphere of B.
                    nb, gbb = n_i[c_i], gb[c_i]
                    Cb = self._fine_c[gbb] @ np.swapaxes(Rg[nb, gbb], 1, 2) + pg[nb, gbb][:, None]
                    dd = np.linalg.norm(Ca[c_i, k_i][:, None] - Cb, axis=-1)
                    lim = self._fine_r[ga[c_i], k_i][:, None] + self._fine_r[gbb] + 2.0 * grow
                    hit[nb[(dd <= lim).any(axis=1)]] = True
        return hit
