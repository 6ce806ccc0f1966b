"""A sphere model of a robot and a fast, conservative, compiled collision checker for planners.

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
used for meshes (``MESH_COVERS``): h = 8 mm (margin h/√3 = 4.6 mm) and, for the "standard"
cover, slack 15 mm and a 15 mm grid of interior centres (the Panda: 270 spheres, about 5 %
false collisions on random MBM configurations), for the "fine" cover slack 6 mm and a 10 mm
grid (874 spheres, about 3.7 %, each test about a third slower: the planners' choice, since
a tighter model leaves narrow passages open), for the "tight" cover h = 5 mm, slack 3 mm and a
6 mm grid (``REFINED_COVER``; about 2.3 times the fine cover's spheres). Fitting: ``sphere_fit``.
In every cover, the meshes of near-permanent neighbours (non-allowed pairs whose covers overlap on
30 % of random configurations or more: the UR5's base and upper arm, 17 mm apart in every pose,
and its forearm and second wrist link) are refitted tight; with the fine cover alone the UR5's
self test flagged about 90 % of the FCL-free configurations in MBM scenes, refitted 11 %
(``bench/sphere_soundness.py``). Primitives: slack 5 mm on capsules/cylinders, box cells of at
least 1 cm.

**Checking.** A compiled kernel (numba, ``_sphere_kernel``, imported when the first checker is
built) walks a sphere tree per configuration: bodies (the spheres one rigid frame carries) →
groups (the geometries of one link part) → clusters of at most 8 spheres → spheres, each node
a sphere enclosing its children (bodies and groups also a capsule). Bodies no joint moves (the
base) are tested against the world once, exactly by FCL, when the checker is built. Mesh
covers are fitted once and cached on disk (``_cover_cache``). Per configuration: the
body poses (the robot's kinematics as a product of exponentials, read off its own
``link_poses`` and checked against them; the joints' sines and cosines for a whole batch in
one vector loop), then the non-allowed body pairs → group pairs → cluster and sphere pairs
(the pairs most often in contact first), then every moving body's tree against every obstacle
(bounding-ball broad phase, then one exact point–core distance formula for boxes, spheres,
capsules and cylinders; meshes as their box), stopping at the first contact. Bodies that
provably cannot reach any obstacle (a distance bound along the chain) skip the world test,
except on swept edges, whose spheres grow: each body's by its own motion bound against the world,
and each self pair's by the bound on the two bodies' relative motion (the joints that move one of
them and not the other; ``_growth_weights``), so the base never grows and a forearm and wrist move
together under the shoulder joints. A subtree is entered
only when its enclosing volume touches, tested exactly, so the answer is that of testing every
sphere against every obstacle and every non-allowed sphere pair: as conservative as the
covering. ``edges_free`` samples each edge in bisection order and stops it at its first hit.

Units: m, rad; frames: the robot base frame. This is a planner's fast check, never a
substitute for the final FCL validation in ``planners/validate.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Shape, Sphere
from motionkit.robots.model import ArmModel

from .scene import Scene, SceneError


def __getattr__(name: str):
    # ``cover_mesh`` (re-exported) lives in ``sphere_fit``, whose compiled kernels load numba:
    # imported on first use, so importing the planners (a mobile CLI solve) does not start numba.
    if name == "cover_mesh":
        from .sphere_fit import cover_mesh

        return cover_mesh
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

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


REFINED_COVER = {"surface_step_m": 0.005, "slack_m": 0.003, "grid_m": 0.006}
"""``cover_mesh`` parameters of the "tight" cover, also used for the meshes of near-permanent
neighbours in every cover (``_neighbour_geometries``): margin h/√3 = 2.9 mm and slack 3 mm, so a
cover reaches at most about 6 mm beyond its mesh (the fine cover about 11 mm)."""

MESH_COVERS = {"standard": {"slack_m": 0.015, "grid_m": 0.015}, "fine": {"slack_m": 0.006, "grid_m": 0.010},
               "tight": REFINED_COVER}
"""``cover_mesh`` parameters of the named robot covers (see the module docstring)."""

NEIGHBOUR_RATE = 0.3
"""A non-allowed pair of geometries whose covers overlap on at least this share of random
configurations is a near-permanent neighbour (the UR5's base and upper arm, 17 mm apart in every
pose, overlap on 70 %): its meshes get ``REFINED_COVER``."""


def _check_cover(cover: str) -> None:
    if cover not in MESH_COVERS:
        raise SceneError(f"unknown sphere cover {cover!r}: expected one of {', '.join(MESH_COVERS)}")


def cover_shape(
    shape: Shape, *, slack_m: float = 0.005, surface_step_m: float = 0.004, cover: str = "standard"
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (K, 3) in the shape frame, radii (K,)) whose union contains ``shape``.

    ``slack_m`` applies to capsules and cylinders; meshes use the ``MESH_COVERS[cover]`` parameters.
    """
    if isinstance(shape, Sphere):
        return np.zeros((1, 3)), np.array([float(shape.radius)])
    if isinstance(shape, Capsule | Cylinder):
        return cover_segment(float(shape.radius), float(shape.length), slack_m)
    if isinstance(shape, Box):
        return cover_box(shape.size)
    if isinstance(shape, Mesh):
        from ._cover_cache import cached_cover

        _check_cover(cover)
        from .sphere_fit import cover_mesh

        return cached_cover(cover_mesh, shape.vertices, shape.faces, **MESH_COVERS[cover])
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
    def for_robot(robot: ArmModel, cover: str = "standard") -> SphereModel:
        """The sphere model of ``robot`` with the named mesh cover (``MESH_COVERS``), fitted once
        per robot object and cover, then cached."""
        _check_cover(cover)
        # Catalog robots are shallow copies sharing one geometry tuple: key the cache on it.
        key = (robot.name, id(robot.geometries), cover)
        hit = _MODELS.get(key)
        if hit is not None and hit[0] is robot.geometries:
            return hit[1]
        model = _fit_robot(robot, cover)
        _MODELS[key] = (robot.geometries, model)
        return model

    def centres_world(self, link_poses: np.ndarray) -> np.ndarray:
        """Sphere centres (N, S, 3) in the world for link poses (N, L, 4, 4)."""
        T = link_poses[:, self.link]
        return np.einsum("nsij,sj->nsi", T[..., :3, :3], self.centre) + T[..., :3, 3]


_MODELS: dict[tuple[str, int, str], tuple[tuple, SphereModel]] = {}


def _fit_robot(robot: ArmModel, cover: str) -> SphereModel:
    """The robot's sphere model with the ``cover`` meshes, the meshes of near-permanent neighbour
    pairs (``_neighbour_geometries``) refitted with ``REFINED_COVER`` (each cover still contains
    its geometry, so the model stays conservative; only its false contacts drop)."""
    model = _fit_geometries(robot, cover, refined=frozenset())
    refined = _neighbour_geometries(robot, model)
    return _fit_geometries(robot, cover, refined) if refined else model


def _fit_geometries(robot: ArmModel, cover: str, refined: frozenset[int]) -> SphereModel:
    links, centres, radii, owner = [], [], [], []
    for i, g in enumerate(robot.geometries):
        if i in refined and isinstance(g.shape, Mesh):
            from ._cover_cache import cached_cover
            from .sphere_fit import cover_mesh

            C, r = cached_cover(cover_mesh, g.shape.vertices, g.shape.faces, **REFINED_COVER)
        else:
            C, r = cover_shape(g.shape, cover=cover)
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


def _neighbour_geometries(robot: ArmModel, model: SphereModel, samples: int = 64) -> frozenset[int]:
    """Mesh geometries (indices) of the non-allowed pairs on different links whose covers overlap
    on at least ``NEIGHBOUR_RATE`` of ``samples`` configurations drawn with a fixed seed within the
    limits (±π where a joint is unbounded): the same set on every build."""
    lim = robot.limits
    lo = np.where(np.isfinite(lim.lower), lim.lower, -np.pi)
    hi = np.where(np.isfinite(lim.upper), lim.upper, np.pi)
    Q = lo + np.random.default_rng(0).random((samples, robot.dof)) * (hi - lo)
    C = model.centres_world(np.asarray(robot.link_poses_batch(Q)))  # (N, S, 3)
    geoms, names = robot.geometries, model.geometry_names
    idx = [np.flatnonzero(model.geometry == g) for g in range(len(geoms))]
    # A bounding ball per geometry and configuration prunes the pairs that are far apart.
    ball_c = np.stack([C[:, i].mean(axis=1) for i in idx], axis=1)
    ball_r = np.stack([(np.linalg.norm(C[:, i] - ball_c[:, g, None], axis=2) + model.radius[i]).max(axis=1)
                       for g, i in enumerate(idx)], axis=1)
    need = int(np.ceil(NEIGHBOUR_RATE * samples))
    out: set[int] = set()
    for a in range(len(geoms)):
        for b in range(a + 1, len(geoms)):
            if geoms[a].link == geoms[b].link or robot.allowed(names[a], names[b]):
                continue
            if not (isinstance(geoms[a].shape, Mesh) or isinstance(geoms[b].shape, Mesh)):
                continue
            near = np.flatnonzero(np.linalg.norm(ball_c[:, a] - ball_c[:, b], axis=1) <= ball_r[:, a] + ball_r[:, b])
            if len(near) < need:
                continue
            if _overlaps(C[near], ball_c[near], ball_r[near], model.radius, idx, a, b) >= need:
                out.update(g for g in (a, b) if isinstance(geoms[g].shape, Mesh))
    return frozenset(out)


def _overlaps(C: np.ndarray, ball_c: np.ndarray, ball_r: np.ndarray, radius: np.ndarray, idx: list[np.ndarray],
              a: int, b: int) -> int:
    """In how many of the configurations (centres ``C`` (K, S, 3)) the covers of geometries a and b
    overlap; each side first pruned to its spheres that reach the other's bounding ball."""
    hits = 0
    ra, rb = radius[idx[a]], radius[idx[b]]
    for k in range(len(C)):
        A, B = C[k, idx[a]], C[k, idx[b]]
        ka = np.linalg.norm(A - ball_c[k, b], axis=1) <= ra + ball_r[k, b]
        kb = np.linalg.norm(B - ball_c[k, a], axis=1) <= rb + ball_r[k, a]
        if ka.any() and kb.any():
            gap = np.linalg.norm(A[ka][:, None] - B[kb][None], axis=2) - ra[ka][:, None] - rb[kb]
            hits += bool((gap <= 0).any())
    return hits


# ---- obstacles as flat arrays: one distance formula for every primitive ------------------------


class _Obstacles:
    """Scene obstacles as one flat table read by the compiled test (layout in ``_sphere_kernel``).

    Every obstacle is a core, a point set grown by a rounding radius ``rr``: a box is its own
    core (half extents ``half``, ``rr`` = 0); a sphere is a point grown by its radius; a capsule a
    segment (half extents (0, 0, h)) grown by its radius; a cylinder is a disc of radius ``rc``
    swept along z over ±h (``cyl`` True). The squared distance from a local point to the core is
    ``ex² + ey² + ez²`` with ``e = max(|p| - half, 0)``, the x-y part replaced for cylinders by
    ``max(ρ - rc, 0)²``. A ball of radius r touches the obstacle iff that is ≤ (r + rr)².
    Meshes are replaced by their bounding box in the mesh frame (conservative).

    ``table`` (O, 18): R row-major (9), centre (3), half (3), rc, rr, bounding radius;
    ``cyl`` (O,) int 1 for cylinders.
    """

    def __init__(self, scene: Scene) -> None:
        rows, cyl = [], []
        for o in scene.obstacles:
            s, pose = o.shape, np.asarray(o.pose, dtype=float)
            if isinstance(s, Mesh):
                V = np.asarray(s.vertices, dtype=float)
                lo, hi = V.min(axis=0), V.max(axis=0)
                pose = pose.copy()
                pose[:3, 3] = pose[:3, :3] @ (0.5 * (lo + hi)) + pose[:3, 3]
                s = Box(tuple(hi - lo))
            if isinstance(s, Box):
                half, rc, rr = 0.5 * np.asarray(s.size, dtype=float), 0.0, 0.0
            elif isinstance(s, Sphere):
                half, rc, rr = np.zeros(3), 0.0, float(s.radius)
            elif isinstance(s, Cylinder):
                half, rc, rr = np.array([0.0, 0.0, 0.5 * s.length]), float(s.radius), 0.0
            elif isinstance(s, Capsule):
                half, rc, rr = np.array([0.0, 0.0, 0.5 * s.length]), 0.0, float(s.radius)
            else:
                raise SceneError(f"obstacle {o.name!r}: the sphere checker cannot test a {type(s).__name__}")
            # The core lies within sqrt(|half|² + rc²) of the centre (box corner, cylinder rim).
            bound = float(np.sqrt(half @ half + rc * rc)) + rr
            rows.append(np.concatenate([pose[:3, :3].reshape(-1), pose[:3, 3], half, [rc, rr, bound]]))
            cyl.append(isinstance(s, Cylinder))
        self.count = len(rows)
        self.table = np.array(rows, dtype=float).reshape(-1, 18)
        self.cyl = np.array(cyl, dtype=np.int64)


# ---- the robot's kinematics as screws --------------------------------------------------------


@dataclass(frozen=True)
class _Screws:
    """A robot's forward kinematics as joint frames, read off its own ``link_poses``.

    ``j_f`` (dof, 13), ``j_i`` (dof, 5): the kernel's joint table (``_sphere_kernel``);
    ``link_body`` (L,) the frame of each link (0 = base, j + 1 = moved last by joint j);
    ``to_frame`` (dof + 1, 4, 4) maps base coordinates at q = 0 to frame coordinates (a point
    fixed to frame f at x0 when q = 0 is at ``to_frame[f] @ x0`` in that frame); ``home``
    (L, 4, 4) the link poses at q = 0.
    """

    j_f: np.ndarray
    j_i: np.ndarray
    link_body: np.ndarray
    to_frame: np.ndarray
    home: np.ndarray

    def link_poses(self, q) -> np.ndarray:
        """Link poses (L, 4, 4) at ``q`` (dof,) from the kernel's frames (to check them)."""
        from ._sphere_kernel import body_poses, fill_sincos

        n = len(self.j_i) + 1
        FR, Fp = np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3))
        Q = np.asarray(q, dtype=float).reshape(1, -1).copy()
        S, C = np.empty_like(Q), np.empty_like(Q)
        fill_sincos(Q, S, C)
        body_poses(Q, 0, S, C, self.j_f, self.j_i, FR, Fp)
        F = np.tile(np.eye(4), (n, 1, 1))
        F[:, :3, :3], F[:, :3, 3] = FR, Fp
        b = self.link_body
        return F[b] @ self.to_frame[b] @ self.home


_POSE_TOL = 1e-9
_SNAP_TOL = 1e-12  # how close to 0 / ±1 a joint frame's rotation entry must be to be snapped


def _axis_frame(origin: np.ndarray, z: np.ndarray) -> np.ndarray:
    """A right-handed frame (4, 4) at ``origin`` with its z axis along the unit vector ``z``."""
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    G = np.eye(4)
    G[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    G[:3, 3] = origin
    return G


def _read_screws(robot: ArmModel) -> _Screws:
    """Identify each joint's motion from the link poses at q = 0 and at q = e_j (1 rad or 1 m).

    At q = t e_j every joint but j is at zero, so a link moved by j is at exp(S_j t) · home: the
    displacement is exactly that joint's motion (a rotation about an axis through a point, or a
    translation). Joint j gets a frame G_j with z along its axis; the frame of joint j at q is then
    frame(parent) · G_parent⁻¹ G_j · Rz(q_j) (or · Tz), the form the kernel evaluates. The result
    is checked against ``link_poses`` at random configurations.
    """
    dof = robot.dof
    home = np.asarray(robot.link_poses(np.zeros(dof)), dtype=float)
    inv_home = np.linalg.inv(home)
    moved = np.zeros((len(home), dof), dtype=bool)
    G = np.tile(np.eye(4), (dof + 1, 1, 1))  # G[j + 1]: joint j's axis frame at q = 0
    rate = np.ones(dof)
    j_i = np.zeros((dof, 2), dtype=np.int64)
    for j in range(dof):
        q = np.zeros(dof)
        q[j] = 1.0
        T = np.asarray(robot.link_poses(q), dtype=float)
        moved[:, j] = np.abs(T - home).max(axis=(1, 2)) > _POSE_TOL
        links = np.flatnonzero(moved[:, j])
        if not len(links):
            raise SceneError(f"{robot.name}: joint {j} moves no link; the sphere checker needs a kinematic chain")
        E = T[links[0]] @ inv_home[links[0]]
        R, t = E[:3, :3], E[:3, 3]
        if np.abs(R - np.eye(3)).max() < _POSE_TOL:
            rate[j], j_i[j, 0] = np.linalg.norm(t), 1
            G[j + 1] = _axis_frame(np.zeros(3), t / rate[j])
            continue
        w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * np.sin(1.0))
        a = np.linalg.lstsq(np.eye(3) - R, t, rcond=None)[0]
        if abs(np.linalg.norm(w) - 1.0) > 1e-7 or np.abs((np.eye(3) - R) @ a - t).max() > 1e-9:
            raise SceneError(f"{robot.name}: joint {j} is neither a unit-rate revolute nor a prismatic joint")
        G[j + 1] = _axis_frame(a, w / np.linalg.norm(w))
    for j in range(dof):
        # The ancestors of joint j are the joints moving the link right after it (fewest movers).
        links = np.flatnonzero(moved[:, j])
        anc = np.flatnonzero(moved[links[np.argmin(moved[links].sum(axis=1))]])
        before = anc[anc != j]
        if len(before) and before.max() > j:
            raise SceneError(f"{robot.name}: joints are not numbered from the base outwards")
        j_i[j, 1] = before.max() if len(before) else -1
    C = np.linalg.inv(G[j_i[:, 1] + 1]) @ G[1:]  # (dof, 4, 4): parent joint frame → joint frame
    # Joint frames at right angles (most arms' conventions) come out as signed permutations up to
    # rounding: snapped to exact 0 / ±1 (a change of ~1e-16), the kernel composes them by picking
    # and negating entries, which gives bit for bit what the full product would.
    Rc = C[:, :3, :3]
    snap = np.round(Rc)
    perm = (np.abs(Rc - snap).max(axis=(1, 2)) < _SNAP_TOL) & (np.abs(snap).sum(axis=1) == 1).all(axis=1)
    perm &= (np.abs(snap).sum(axis=2) == 1).all(axis=1)
    C[perm, :3, :3] = snap[perm]
    j_perm = np.where(perm[:, None], np.argmax(np.abs(snap), axis=1), -1)  # (dof, 3): row of column c's ±1
    j_i = np.column_stack([j_i, j_perm])
    j_f = np.column_stack([C[:, :3, :3].reshape(dof, 9), C[:, :3, 3], rate])
    link_body = np.array([int(np.flatnonzero(m).max()) + 1 if m.any() else 0 for m in moved], dtype=np.int64)
    screws = _Screws(j_f=j_f, j_i=j_i, link_body=link_body, to_frame=np.linalg.inv(G), home=home)
    _verify_screws(robot, screws)
    return screws


def _verify_screws(robot: ArmModel, screws: _Screws) -> None:
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(robot.limits.lower), robot.limits.lower, -np.pi)
    hi = np.where(np.isfinite(robot.limits.upper), robot.limits.upper, np.pi)
    for q in lo + rng.random((8, robot.dof)) * (hi - lo):
        err = np.abs(screws.link_poses(q) - np.asarray(robot.link_poses(q), dtype=float))[:, :3].max()
        if err > _POSE_TOL:
            raise SceneError(f"{robot.name}: its link poses are not a product of joint screws (error {err:.1e})")


# ---- the checker ------------------------------------------------------------------------------


def _group_key(name: str, link: int) -> tuple[int, str]:
    """Geometries of one body split into numbered pieces (``panda_leftfinger_0`` … ``_3``) form one group."""
    stem, _, tail = name.rpartition("_")
    return (link, stem if stem and tail.isdigit() else name)


def _bisect(C: np.ndarray, idx: np.ndarray, size: int) -> list[np.ndarray]:
    """Split sphere indices ``idx`` by recursive halving along the longest extent into chunks ≤ ``size``."""
    if len(idx) <= size:
        return [idx]
    X = C[idx]
    axis = int(np.argmax(X.max(axis=0) - X.min(axis=0)))
    order = idx[np.argsort(X[:, axis], kind="stable")]
    half = len(order) // 2
    return _bisect(C, order[:half], size) + _bisect(C, order[half:], size)


def _enclosing(C: np.ndarray, r: np.ndarray) -> np.ndarray:
    """A sphere (x, y, z, radius) containing the spheres (C (K, 3), r (K,))."""
    c = 0.5 * (C.min(axis=0) + C.max(axis=0))
    return np.append(c, (np.linalg.norm(C - c, axis=1) + r).max())


def _enclosing_capsule(C: np.ndarray, r: np.ndarray) -> np.ndarray:
    """A capsule (end a (3), end b (3), radius) containing the spheres (C (K, 3), r (K,)).

    The axis is the principal direction of the centres; of a few trimmed lengths the one with
    the smallest volume is kept. The radius reaches every sphere (distance from its centre to the
    segment plus its radius) plus 1e-9 m, which covers the kernel's rounding of that distance.
    """
    m = C.mean(axis=0)
    # full_matrices=False: only the (3, 3) V is needed, not the (K, K) U (K is in the thousands).
    u = np.linalg.svd(C - m, full_matrices=False)[2][0] if len(C) > 1 else np.array([0.0, 0.0, 1.0])
    s = (C - m) @ u
    best = None
    for trim in np.linspace(0.0, 0.45, 10):
        lo, hi = s.min() + trim * (s.max() - s.min()), s.max() - trim * (s.max() - s.min())
        a, b = m + lo * u, m + hi * u
        t = np.clip((C - a) @ (b - a) / max(float((b - a) @ (b - a)), 1e-300), 0.0, 1.0)
        R = float((np.linalg.norm(C - (a + t[:, None] * (b - a)), axis=1) + r).max()) + 1e-9
        volume = R * R * (np.linalg.norm(b - a) + 4.0 / 3.0 * R)
        if best is None or volume < best[0]:
            best = (volume, np.concatenate([a, b, [R]]))
    return best[1]


# Most children a group or an inner node of the sphere tree gets: a group with more clusters has
# inner nodes between them (``_inner_nodes``), so opening a node tests at most this many children
# (a 2,635-sphere pedestal had 330 clusters under one group, every one tested at each open).
TREE_FANOUT = 4


def _sphere_tree(centre: np.ndarray, radius: np.ndarray, sphere_group: np.ndarray, g_frame: np.ndarray,
                 cluster_size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """The node tables of ``_sphere_kernel``: bodies | groups | inner nodes | clusters | spheres.

    Spheres: centres (S, 3) in their frame's coordinates, radii (S,), group (S,); groups: frame (G,) (sorted, so
    the groups of one body are contiguous). A group's clusters (``_bisect``: at most ``cluster_size``
    spheres, in a spatially coherent order) hang from it directly when there are at most
    ``TREE_FANOUT``, else under inner nodes of at most ``TREE_FANOUT`` consecutive ones, level by
    level. Every node's sphere encloses its leaf spheres, so the kernel's answers (exact at the
    leaves) do not depend on the tree's shape. Returns ``n_f`` (Nn, 4), ``n_i`` (Nn, 3), the
    capsules ``c_f`` (NB + G, 7) of bodies and groups, the frame of each body (NB,) and the most
    inner levels under a group.
    """
    G = len(g_frame)
    chunks, k_group = [], []
    for g in range(G):
        for chunk in _bisect(centre, np.flatnonzero(sphere_group == g), cluster_size):
            chunks.append(chunk)
            k_group.append(g)
    order = np.concatenate(chunks)
    k_group = np.array(k_group, dtype=np.int64)
    k_count = np.array([len(c) for c in chunks], dtype=np.int64)
    frames, b_gstart, b_gcount = np.unique(g_frame, return_index=True, return_counts=True)
    body_of_sphere = np.searchsorted(frames, g_frame[sphere_group])
    members = ([body_of_sphere == b for b in range(len(frames))] + [sphere_group == g for g in range(G)])
    NB, K = len(frames), len(chunks)
    inner, g_children, depth = _inner_nodes(k_group, G)
    NS = len(inner)

    def first(refs: list) -> int:
        """The node number of the first of ``refs``: inner nodes follow the groups, then the clusters."""
        is_inner, i = refs[0]
        return NB + G + i if is_inner else NB + G + NS + i

    spheres_of = [np.concatenate([chunks[k] for k in _clusters_under(inner, (True, i))]) for i in range(NS)]
    n_f = np.vstack([
        np.array([_enclosing(centre[w], radius[w]) for w in members]).reshape(-1, 4),  # bodies, groups
        np.array([_enclosing(centre[w], radius[w]) for w in spheres_of]).reshape(-1, 4),
        np.array([_enclosing(centre[c], radius[c]) for c in chunks]).reshape(-1, 4),
        np.column_stack([centre[order], radius[order]]),
    ])
    n_i = np.vstack([
        np.column_stack([frames, NB + b_gstart, b_gcount]),
        np.array([[g_frame[g], first(g_children[g]), len(g_children[g])] for g in range(G)], dtype=np.int64
                 ).reshape(-1, 3),
        np.array([[g_frame[grp], first(refs), len(refs)] for grp, refs in inner], dtype=np.int64).reshape(-1, 3),
        np.column_stack([g_frame[k_group], NB + G + NS + K + np.cumsum(k_count) - k_count, k_count]),
        np.column_stack([g_frame[k_group].repeat(k_count), np.zeros((len(order), 2), dtype=int)]),
    ])
    c_f = np.array([_enclosing_capsule(centre[w], radius[w]) for w in members]).reshape(-1, 7)
    return n_f, n_i, c_f, frames, depth


def _inner_nodes(k_group: np.ndarray, G: int) -> tuple[list, list, int]:
    """The inner nodes between groups and their clusters (``k_group`` (K,): each cluster's group,
    a group's clusters consecutive): a list of (group, children refs), each group's children refs,
    and the most inner levels under a group. A ref is (True, inner node) or (False, cluster); the
    children of every node are consecutive refs of one kind, numbered in creation order, so each
    node's children are contiguous in the node tables."""
    inner: list[tuple[int, list]] = []
    g_children: list[list] = []
    depth = 0
    for g in range(G):
        refs = [(False, int(k)) for k in np.flatnonzero(k_group == g)]
        levels = 0
        while len(refs) > TREE_FANOUT:
            above = []
            for i in range(0, len(refs), TREE_FANOUT):
                above.append((True, len(inner)))
                inner.append((g, refs[i:i + TREE_FANOUT]))
            refs, levels = above, levels + 1
        g_children.append(refs)
        depth = max(depth, levels)
    return inner, g_children, depth


def _clusters_under(inner: list, ref: tuple[bool, int]) -> list[int]:
    """The clusters under ``ref`` (an inner node or a cluster), in order."""
    is_inner, i = ref
    if not is_inner:
        return [i]
    return [k for child in inner[i][1] for k in _clusters_under(inner, child)]


def _frame_anchors(screws: _Screws, robot: ArmModel) -> tuple[np.ndarray, np.ndarray]:
    """Per kernel frame f (dof + 1): a fixed point ``P[f]`` (3,) and a distance ``L[f]`` that the
    frame's origin never leaves, in any configuration within the limits (m, base frame).

    A proof by the chain, not a sample: the base frame is fixed (P = 0, L = 0); a revolute joint
    on the base turns its frame about its fixed origin (P = that origin, L = 0); any other joint
    adds its constant offset |t_j| (and a prismatic joint its largest travel, infinite without
    limits) to its parent's L, as the kernel's origin moves by R_parent t_j + travel · axis.
    """
    dof = len(screws.j_i)
    P, L = np.zeros((dof + 1, 3)), np.zeros(dof + 1)
    bound = np.maximum(np.abs(robot.limits.lower), np.abs(robot.limits.upper))
    for j in range(dof):
        par, f = int(screws.j_i[j, 1]) + 1, j + 1
        t = screws.j_f[j, 9:12]
        prismatic = bool(screws.j_i[j, 0])
        if par == 0 and not prismatic:
            P[f], L[f] = t, 0.0
        else:
            travel = screws.j_f[j, 12] * bound[j] if prismatic else 0.0
            P[f], L[f] = P[par], L[par] + float(np.linalg.norm(t)) + travel
    return P, L


def _can_reach(screws: _Screws, robot: ArmModel, body: np.ndarray, frame: np.ndarray, O: _Obstacles) -> np.ndarray:
    """(B,) bool: some configuration may bring the body sphere ``body`` (B, 4) (centre in the
    coordinates of its ``frame`` (B,), radius) into contact with an obstacle of ``O``.

    The sphere's centre stays within L_f + |c| of P_f (``_frame_anchors``), so it cannot touch an
    obstacle whose core is farther than L_f + |c| + radius + the obstacle's rounding radius from
    P_f (1e-6 m kept for rounding). Without growth only; swept edges grow the spheres.
    """
    if not O.count:
        return np.zeros(len(body), dtype=bool)
    P, L = _frame_anchors(screws, robot)
    T = O.table
    Pb = P[frame]  # (B, 3)
    local = np.einsum("oji,boj->boi", T[:, :9].reshape(-1, 3, 3), Pb[:, None, :] - T[None, :, 9:12])
    e = np.maximum(np.abs(local) - T[None, :, 12:15], 0.0)
    rho = np.maximum(np.hypot(local[..., 0], local[..., 1]) - T[None, :, 15], 0.0)
    e_xy2 = np.where(O.cyl[None, :] != 0, rho**2, e[..., 0] ** 2 + e[..., 1] ** 2)
    gap = np.sqrt(e_xy2 + e[..., 2] ** 2)  # (B, O): anchor to core
    reach = L[frame] + np.linalg.norm(body[:, :3], axis=1) + body[:, 3]
    return (gap <= reach[:, None] + T[None, :, 16] + 1e-6).any(axis=1)


def _growth_weights(bound, geometry_body: np.ndarray, n_bodies: int, bp_i: np.ndarray) -> np.ndarray:
    """(NB + BP, J) m/rad, the swept edges' growth rates (``_sphere_kernel.edges_free``).

    Row b < NB: per joint, the largest motion bound of body b's geometries
    (``validate.MotionBound.geometry_weights`` (G, J); ``geometry_body`` (G,) their bodies), so a
    joint step Δq moves no point of body b more than ``W[b] · |Δq|``. Row NB + p, body pair
    ``bp_i[p]`` = (a, b): the relative pose of b in a's frame depends only on the joints that move
    one of them and not the other (a joint moving both carries them rigidly), so a point of one
    moves relative to the other by at most the sum over those joints of its own body's rate.
    """
    J = bound.geometry_weights.shape[1]
    W = np.zeros((n_bodies, J))
    moves = np.zeros((n_bodies, J), dtype=bool)
    np.maximum.at(W, geometry_body, bound.geometry_weights)
    np.logical_or.at(moves, geometry_body, bound.geometry_moves)
    a, b = bp_i[:, 0], bp_i[:, 1]
    pair = W[a] * (moves[a] & ~moves[b]) + W[b] * (moves[b] & ~moves[a])
    return np.vstack([W, pair])


_as_f = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
_as_i = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731


@dataclass(frozen=True)
class _RobotTree:
    """The robot-only part of a ``SphereChecker``, the same for every scene of one robot.

    ``tables``: the kernel's tables without the obstacles' (j_f, j_i, n_f, n_i, c_f, bp_i, gp; one
    dtype and C layout each, so that numba compiles one signature); ``n_f`` / ``n_i`` the node
    tables again; ``moving`` the bodies some joint moves; ``body_w`` (NB + BP, J) the swept
    growth rates (``_growth_weights``); ``weights`` (J,) the robot-wide motion bound;
    ``static`` names of the geometries on the fixed base; ``fingerprint`` what the cache entry is
    checked against on a hit (``_fingerprint``).
    """

    model: SphereModel
    screws: _Screws
    tables: tuple
    n_f: np.ndarray
    n_i: np.ndarray
    n_bodies: int
    stack_size: int
    self_pairs: int
    moving: np.ndarray
    body_w: np.ndarray
    weights: np.ndarray
    static: frozenset[str]
    fingerprint: tuple


_TREES: dict[tuple, tuple[tuple, _RobotTree]] = {}


def _fingerprint(robot: ArmModel) -> tuple:
    """What the robot tree depends on beyond its geometry tuple: dof, limits, the allowed pairs
    and the link poses at two fixed configurations (a copy with another base or held joints has
    other poses), compared with ``_same_fingerprint``."""
    lim = robot.limits
    lo = np.where(np.isfinite(lim.lower), lim.lower, -np.pi)
    hi = np.where(np.isfinite(lim.upper), lim.upper, np.pi)
    q = lo + np.random.default_rng(1).random(robot.dof) * (hi - lo)
    poses = np.stack([np.asarray(robot.link_poses(np.zeros(robot.dof)), dtype=float),
                      np.asarray(robot.link_poses(q), dtype=float)])
    return (robot.dof, np.asarray(lim.lower, dtype=float).tobytes(), np.asarray(lim.upper, dtype=float).tobytes(),
            robot.allowed_collisions, poses)


def _same_fingerprint(a: tuple, b: tuple) -> bool:
    return a[:4] == b[:4] and a[4].shape == b[4].shape and bool(np.abs(a[4] - b[4]).max() <= _POSE_TOL)


def _robot_tree(robot: ArmModel, inflate_m: float, cluster_size: int, cover: str) -> _RobotTree:
    """The robot tree of ``robot`` with these checker parameters, built once and then cached.

    Keyed as ``SphereModel.for_robot`` (catalog robots are shallow copies sharing one geometry
    tuple, held by the entry so its id is never reused) plus the parameters, and a hit is used
    only when the robot's ``_fingerprint`` matches the entry's: another robot, other held
    joints, limits, allowed pairs or cover never share an entry.
    """
    _check_cover(cover)
    key = (robot.name, id(robot.geometries), cover, float(inflate_m), int(cluster_size))
    fp = _fingerprint(robot)
    hit = _TREES.get(key)
    if hit is not None and hit[0] is robot.geometries and _same_fingerprint(hit[1].fingerprint, fp):
        return hit[1]
    tree = _build_robot_tree(robot, inflate_m, cluster_size, cover, fp)
    _TREES[key] = (robot.geometries, tree)
    return tree


def _build_robot_tree(robot: ArmModel, inflate_m: float, cluster_size: int, cover: str, fp: tuple) -> _RobotTree:
    from .validate import motion_bound

    m = SphereModel.for_robot(robot, cover)
    screws = _read_screws(robot)
    geoms = robot.geometries
    keys: dict[tuple[int, str], int] = {}
    key_of = np.array([keys.setdefault(_group_key(g.name, g.link), len(keys)) for g in geoms], dtype=int)
    key_frame = np.array([screws.link_body[geoms[int(np.flatnonzero(key_of == k)[0])].link]
                          for k in range(len(keys))], dtype=np.int64)
    # Groups numbered by frame, so that the groups of one body are contiguous.
    rank = np.empty(len(keys), dtype=int)
    rank[np.argsort(key_frame, kind="stable")] = np.arange(len(keys))
    geo_group = rank[key_of]
    g_frame = np.sort(key_frame, kind="stable")
    # Sphere centres in their frame's coordinates (the tree is fitted there: each node is rigid).
    H = screws.to_frame[screws.link_body[m.link]] @ screws.home[m.link]
    centre = np.einsum("sij,sj->si", H[:, :3, :3], m.centre) + H[:, :3, 3]
    n_f, n_i, c_f, frames, depth = _sphere_tree(centre, m.radius + inflate_m, geo_group[m.geometry], g_frame,
                                                cluster_size)
    NB = len(frames)
    bp_i, gp, self_pairs = _self_tables(robot, m.geometry_names, geo_group, g_frame, np.searchsorted(frames, g_frame))
    gp = gp + NB  # group nodes follow the body nodes
    # A depth-first stack holds the pairs still to open: a body pair's group pairs, then per
    # open (at most group, each inner level and cluster on each side of a pair, plus slack) at
    # most max-children nodes.
    stack_size = int(max(1, bp_i[:, 3].max(initial=0)) + 2 * (3 + depth) * n_i[:, 2].max())
    tables = (_as_f(screws.j_f), _as_i(screws.j_i), _as_f(n_f), _as_i(n_i), _as_f(c_f))
    bp_i = _order_body_pairs(robot, tables, _as_i(bp_i), _as_i(gp), NB, stack_size)
    bound = motion_bound(robot)
    # Swept edges grow each body's spheres by its own motion bound, each self pair's by their
    # relative motion's (see ``_growth_weights``).
    body_w = _as_f(_growth_weights(bound, np.searchsorted(frames, g_frame[geo_group]), NB, bp_i))
    return _RobotTree(
        model=m, screws=screws, tables=(*tables, _as_i(bp_i), _as_i(gp)), n_f=n_f, n_i=n_i, n_bodies=NB,
        stack_size=stack_size, self_pairs=self_pairs, moving=_as_i(np.flatnonzero(frames > 0)), body_w=body_w,
        weights=_as_f(bound.weights), static=frozenset(g.name for g in geoms if screws.link_body[g.link] == 0),
        fingerprint=fp)


def _order_body_pairs(robot: ArmModel, tables: tuple, bp_i: np.ndarray, gp: np.ndarray, n_bodies: int,
                      stack_size: int, samples: int = 256) -> np.ndarray:
    """``bp_i`` reordered so that the body pairs most often in contact come first.

    The self test stops at its first contact, so testing likely contacts first shortens the
    colliding configurations' tests; the answer (an OR over the pairs) does not depend on the
    order. The rates come from ``samples`` configurations drawn with a fixed seed within the
    limits (±π where a joint is unbounded), so the order is the same on every build. The self
    test alone (no world bodies), so no obstacle enters: empty obstacle tables.
    """
    if len(bp_i) < 2:
        return bp_i
    from ._sphere_kernel import configs_hit

    lim = robot.limits
    lo = np.where(np.isfinite(lim.lower), lim.lower, -np.pi)
    hi = np.where(np.isfinite(lim.upper), lim.upper, np.pi)
    Q = lo + np.random.default_rng(0).random((samples, robot.dof)) * (hi - lo)
    none = np.zeros(0, dtype=np.int64)
    no_obstacles = (np.zeros((0, 18)), np.zeros(0, dtype=np.int64), np.zeros((4, 0)))
    rate = [configs_hit(Q, none, True, n_bodies, stack_size, *tables, *no_obstacles,
                        np.ascontiguousarray(bp_i[p : p + 1]), gp).mean()
            for p in range(len(bp_i))]
    return bp_i[np.argsort(-np.array(rate), kind="stable")]


def _self_tables(robot: ArmModel, names: tuple[str, ...], geo_group: np.ndarray, g_frame: np.ndarray,
                 g_body: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Non-allowed pairs as two flat tables: body pairs (BP, 4) → group pairs (P, 2), and the
    number of non-allowed geometry pairs."""
    n_geo = len(names)
    bad = np.zeros((n_geo, n_geo), dtype=bool)
    for i in range(n_geo):
        for j in range(i + 1, n_geo):
            gi, gj = int(geo_group[i]), int(geo_group[j])
            if robot.allowed(names[i], names[j]) or not (g_frame[gi] or g_frame[gj]):
                continue  # allowed, or both on the fixed base (the same in every configuration)
            if gi == gj:
                raise SceneError(f"{robot.name}: {names[i]} and {names[j]} share a rigid body but may collide")
            bad[i, j] = bad[j, i] = True
    G = len(g_frame)
    # All spheres of a group pair are tested against each other, so the allowed matrix must
    # be uniform over a pair of groups (true when a group is a body).
    first_geo = [int(np.flatnonzero(geo_group == g)[0]) for g in range(G)]
    by_body: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for a in range(G):
        for b in range(a + 1, G):
            block = bad[np.ix_(geo_group == a, geo_group == b)]
            if block.any() != block.all():
                raise SceneError(f"{robot.name}: the allowed-collision matrix splits the bodies of "
                                 f"{names[first_geo[a]]} and {names[first_geo[b]]}")
            if block.any():
                by_body.setdefault((int(g_body[a]), int(g_body[b])), []).append((a, b))
    bp_i, gp = [], []
    for (ba, bb), pairs in by_body.items():
        bp_i.append((ba, bb, len(gp), len(pairs)))
        gp.extend(pairs)
    return (np.array(bp_i, dtype=np.int64).reshape(-1, 4), np.array(gp, dtype=np.int64).reshape(-1, 2),
            int(bad.sum() // 2))


class SphereChecker:
    """Conservative collision checks of a robot's sphere model against a scene (compiled, numba).

    ``scene`` must have a robot. Obstacles: boxes, spheres, cylinders, capsules exactly;
    meshes as their bounding box. Self-collision: spheres of non-allowed geometry pairs.
    ``inflate_m`` grows every robot sphere (m; 0 by default); ``cover``: the robot's mesh
    cover, "standard" or "fine" (``MESH_COVERS``).

    A sphere tree: the spheres of one rigid *body* (one bounding sphere) come in *groups*, the
    geometries of one link part (``panda_leftfinger_0`` … ``_3`` are one group; one bounding
    sphere and capsule each), each group is split into *clusters* of at most ``cluster_size``
    spheres (one bounding sphere each), clusters hold the spheres. Bodies no joint moves (the
    base) are tested against the world once, here, exactly (FCL). Per configuration the compiled kernel
    (``_sphere_kernel``) computes the body poses (product of exponentials, identified from the
    robot's ``link_poses`` and checked against them), walks the non-allowed body pairs → group
    pairs → cluster and sphere pairs (in the order of ``_order_body_pairs``), then each moving
    body's tree against every obstacle (bounding-ball broad phase, then the exact point–core
    distance; bodies ``_can_reach`` rules out skip it), and stops at the first contact. Every
    test is of an enclosing volume, exactly, so no level can drop a contact of the level below:
    the answer is the one of testing every sphere against every obstacle and every non-allowed
    sphere pair (the tests check this against brute force).
    """

    def __init__(self, scene: Scene, *, inflate_m: float = 0.0, cluster_size: int = 8, cover: str = "standard") -> None:
        if scene.robot is None:
            raise SceneError("SphereChecker needs a scene with a robot")
        if not inflate_m >= 0:
            raise SceneError(f"inflate_m must be >= 0, got {inflate_m}")
        if cluster_size < 1:
            raise SceneError(f"cluster_size must be >= 1, got {cluster_size}")
        from . import _sphere_kernel

        self._configs_hit, self._edges_free = _sphere_kernel.configs_hit, _sphere_kernel.edges_free
        self._edges_first_hit = _sphere_kernel.edges_first_hit
        self.scene = scene
        self.robot = robot = scene.robot
        self.inflate_m = float(inflate_m)
        # Everything of the robot alone (kinematics, sphere tree, self tables, growth rates) is
        # built once per robot and parameters (``_robot_tree``); only the obstacles are per scene.
        tree = _robot_tree(robot, self.inflate_m, cluster_size, cover)
        self.model, self.self_pairs, self._stack_size = tree.model, tree.self_pairs, tree.stack_size
        self.obstacles = O = _Obstacles(scene)
        o_ball = np.vstack([O.table[:, 9:12].T, O.table[:, 17]])  # (4, O): centres and bounding radii
        self._tables = (*tree.tables[:5], _as_f(O.table), _as_i(O.cyl), _as_f(o_ball), *tree.tables[5:])
        moving = tree.moving if O.count else _as_i([])
        # Without growth (every query but swept edges) only bodies that can reach an obstacle at all.
        reaching = _as_i(moving[_can_reach(tree.screws, robot, tree.n_f[moving], tree.n_i[moving, 0], O)])
        # The kernels' trailing arguments, bound once (a call re-validates nothing of them).
        self._dof = robot.dof
        NB = tree.n_bodies
        self._config_args = (reaching, True, NB, self._stack_size, *self._tables)
        self._weights = tree.weights
        self._edge_args = (tree.body_w, reaching, NB, self._stack_size, *self._tables)
        self._swept_edge_args = (tree.body_w, moving, NB, self._stack_size, *self._tables)
        # Fixed bodies against the world, once and exactly (FCL): their pose is the same in every
        # configuration, and their spheres would flag every configuration of a robot standing on
        # a floor flush with its base. FCL free: the kernel leaves them out of the world test.
        static, obstacle_names = tree.static, {o.name for o in scene.obstacles}
        self._static_hit = bool(static and O.count and any(
            a in static and b in obstacle_names for a, b in scene.contacts(robot.home)))

    # ---- queries ------------------------------------------------------------------------
    def in_collision(self, q) -> bool:
        """Conservative collision test of one configuration (dof,)."""
        return bool(self._hits(self._check_batch(np.asarray(q, dtype=float).reshape(1, -1), "a configuration"))[0])

    def in_collision_batch(self, Q) -> np.ndarray:
        """(N,) bool for configurations ``Q`` (N, dof): True = possibly colliding, False = surely free."""
        return self._hits(self._check_batch(Q, "configurations"))

    def edge_free(self, q0, q1, step: float, *, swept: bool = False) -> bool:
        """True when the straight edge q0 → q1 (each (dof,)) is free at samples ``step`` apart.

        The one-edge case of ``edges_free`` (see there for the samples and ``swept``).
        """
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        if q0.shape != (self._dof,) or q1.shape != (self._dof,):
            raise SceneError(f"{self.robot.name}: edge ends must have shape ({self._dof},)")
        return bool(self.edges_free(q0.reshape(1, -1), q1.reshape(1, -1), step, swept=swept)[0])

    def edges_free(self, A, B, step: float | None = None, *, swept: bool = False,
                   counts: np.ndarray | None = None) -> np.ndarray:
        """(E,) bool: True when the straight edge A[e] → B[e] (each (E, dof)) is free.

        An edge is sampled at n + 1 configurations ``A + (k / n)(B − A)``, k = 0 … n, both ends
        included, with n = max(1, ceil(‖B − A‖_∞ / step)) so samples are at most ``step`` (rad or
        m, max-norm) apart. Samples are tested far end first, then the start, then midpoints in
        bisection order, and an edge stops at its first colliding sample. With ``swept=True``
        spheres grow by half the largest motion between two samples: against the world each
        body's by its own bound, between two bodies by the bound on their relative motion
        (``_growth_weights``, from ``validate.motion_bound(robot).geometry_weights``), which
        makes the answer conservative for the continuous motion too: any point between two
        samples is within that distance of where it is at the nearer one. ``counts`` (E,) int >= 1
        instead of ``step``: the number of steps n of each edge, for callers that space samples by
        another measure.
        """
        A = self._check_batch(A, "edge starts")
        B = self._check_batch(B, "edge ends")
        if A.shape != B.shape:
            raise SceneError(f"edge starts {A.shape} and ends {B.shape} differ in shape")
        if counts is None:
            if step is None or not (step > 0 and math.isfinite(step)):
                raise SceneError(f"edge step must be positive and finite, got {step}")
            counts = np.zeros(0, dtype=np.int64)
        else:
            counts = np.ascontiguousarray(counts, dtype=np.int64)
            if counts.shape != (len(A),) or (counts < 1).any():
                raise SceneError(f"counts must be {len(A)} integers >= 1, got shape {counts.shape}")
            step = 1.0
        if self._static_hit:
            return np.zeros(len(A), dtype=bool)
        args = self._swept_edge_args if swept else self._edge_args
        return self._edges_free(A, B, float(step), counts, bool(swept), *args)

    def edges_first_hit(self, A, B, counts) -> np.ndarray:
        """(E,) int: per edge A[e] → B[e] (each (E, dof)) cut into ``counts[e]`` steps, the first k
        whose sample ``A + ((k + 1) / n)(B − A)`` may collide, or n when none may (A not tested).

        Samples in order from the start, stopping at the first contact: the valid prefix of a
        greedy connect, exactly as sampling the edge and testing ``in_collision_batch`` would.
        """
        A = self._check_batch(A, "edge starts")
        B = self._check_batch(B, "edge ends")
        counts = np.ascontiguousarray(counts, dtype=np.int64)
        if A.shape != B.shape or counts.shape != (len(A),) or (counts < 1).any():
            raise SceneError(f"edges {A.shape} -> {B.shape} need as many step counts >= 1, got {counts.shape}")
        if self._static_hit:
            return np.zeros(len(A), dtype=np.int64)
        moving, _, NB, stack = self._config_args[:4]
        return self._edges_first_hit(A, B, counts, moving, NB, stack, *self._tables)

    def search_tables(self, swept: bool) -> tuple | None:
        """The compiled kernels' tables for a search that runs them itself (``arm._rrt_kernel``):
        (weights, body weights, edge bodies, reaching bodies, body count, stack size, *tree and
        obstacle tables), edges screened ``swept`` or not as ``edges_free`` does; None when a fixed
        body touches the world (every configuration collides)."""
        if self._static_hit:
            return None
        args = self._swept_edge_args if swept else self._edge_args
        return (self._weights, args[0], args[1], self._config_args[0], *args[2:])

    def _check_batch(self, Q, what: str) -> np.ndarray:
        Q = np.ascontiguousarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self._dof:
            raise SceneError(f"{self.robot.name}: expected {what} of shape (N, {self._dof}), got {Q.shape}")
        if not np.isfinite(Q).all():
            raise SceneError(f"{self.robot.name}: {what} contain non-finite values")
        return Q

    def _hits(self, Q: np.ndarray) -> np.ndarray:
        if self._static_hit:
            return np.ones(len(Q), dtype=bool)
        return self._configs_hit(Q, *self._config_args)
