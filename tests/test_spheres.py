"""Sphere model and checker: covering is complete, tests are exact, never free where FCL collides."""

from __future__ import annotations

import tarfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from motionkit.planners.scene import Obstacle, Scene, SceneError
from motionkit.planners.spheres import MESH_COVERS, SphereChecker, SphereModel, cover_box, cover_mesh, cover_segment
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Sphere
from motionkit.robots.spatial import quat_to_matrix, rotx, rotz, transform

MBM_TARBALL = Path(__file__).parents[1].parent / "shared" / "mbm" / "mbm_panda_dev.tar.bz2"


def covered(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None] - centres[None], axis=2)
    return (d <= radii[None] + 1e-12).any(axis=1)


# ---- covering --------------------------------------------------------------------------------------


def test_capsule_cylinder_and_box_covers_contain_random_solid_points():
    rng = np.random.default_rng(0)
    r, length = 0.05, 0.3
    C, R = cover_segment(r, length, 0.005)
    assert np.all(R <= r + 0.005 + 1e-12)
    # Points of the solid capsule: a random axis point plus a random offset within r.
    t = rng.uniform(-0.5 * length, 0.5 * length, 5000)
    off = rng.normal(size=(5000, 3))
    off *= (r * rng.uniform(0, 1, 5000) ** (1 / 3) / np.linalg.norm(off, axis=1))[:, None]
    P = np.column_stack([np.zeros(5000), np.zeros(5000), t]) + off
    assert covered(P, C, R).all()
    # The solid cylinder of the same size, rim included.
    phi = rng.uniform(0, 2 * np.pi, 5000)
    rho = r * np.sqrt(rng.uniform(0, 1, 5000))
    rho[:500] = r
    P = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), t])
    P[:500, 2] = np.sign(t[:500]) * 0.5 * length
    assert covered(P, C, R).all()
    size = np.array([0.3, 0.05, 0.12])
    Cb, Rb = cover_box(size)
    P = rng.uniform(-0.5, 0.5, (5000, 3)) * size
    P[:8] = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.5 * size
    assert covered(P, Cb, Rb).all()


@pytest.mark.parametrize("cover", sorted(MESH_COVERS))
def test_mesh_cover_contains_every_triangle_not_only_the_vertices(cover):
    panda = load_robot("panda")
    mesh = next(g.shape for g in panda.geometries if g.name == "panda_link4_0")
    C, R = cover_mesh(mesh.vertices, mesh.faces, **MESH_COVERS[cover])
    rng = np.random.default_rng(1)
    tri = mesh.vertices[mesh.faces]  # (F, 3, 3)
    w = rng.dirichlet([1.0, 1.0, 1.0], size=(len(tri), 30))  # 30 random points per triangle
    P = np.einsum("fsk,fkd->fsd", w, tri).reshape(-1, 3)
    assert covered(P, C, R).all()
    # Conservative, not absurd: no sphere reaches more than ~3 cm beyond the mesh's bounding box.
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert np.all(C - R[:, None] > lo - 0.03) and np.all(C + R[:, None] < hi + 0.03)


@pytest.mark.parametrize("cover", sorted(MESH_COVERS))
def test_robot_sphere_models_cover_every_geometry_point(cover):
    for name in ("puma560", "panda"):
        robot = load_robot(name)
        model = SphereModel.for_robot(robot, cover)
        assert SphereModel.for_robot(load_robot(name), cover) is model  # fitted once, shared by copies
        q = robot.limits.sample(np.random.default_rng(2), 1)[0]
        L = robot.link_poses(q)
        centres = model.centres_world(L[None])[0]
        for i, g in enumerate(robot.geometries):
            T = L[g.link] @ g.offset
            s = g.shape
            if isinstance(s, Box):
                P = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.5 * np.array(s.size)
            elif isinstance(s, Capsule):
                P = np.array([[s.radius, 0, 0.5 * s.length + 0.0], [0, 0, 0.5 * s.length + s.radius]])
            elif isinstance(s, Sphere):
                P = np.array([[s.radius, 0, 0]])
            else:
                P = s.vertices
            W = P @ T[:3, :3].T + T[:3, 3]
            mine = model.geometry == i
            assert covered(W, centres[mine], model.radius[mine]).all(), (name, g.name)


# ---- exact tests and the checker ----------------------------------------------------------------


@pytest.mark.parametrize(
    "shape",
    [Box((0.3, 0.2, 0.1)), Sphere(0.12), Cylinder(0.08, 0.3), Capsule(0.06, 0.25)],
    ids=["box", "sphere", "cylinder", "capsule"],
)
def test_sphere_primitive_tests_agree_with_fcl(shape):
    from test_scene import one_joint_robot

    pose = transform(rotz(0.5) @ rotx(0.7), [0.02, -0.03, 0.01])
    world = Scene([Obstacle("o", shape, pose)])
    rng = np.random.default_rng(4)
    disagreements = hits = 0
    for p in rng.uniform(-0.22, 0.22, (300, 3)):
        probe = Sphere(0.05)
        truth = world.shape_in_collision(probe, transform(p=p))
        robot = one_joint_robot(probe, transform(p=p))  # a 1-sphere robot: its model is the sphere itself
        got = SphereChecker(world.with_robot(robot)).in_collision([0.0])
        d, _ = world.shape_distance(probe, transform(p=p))
        hits += truth
        if got != truth and abs(d) > 2e-4:  # FCL's GJK is accurate to ~1e-4 m right at contact
            disagreements += 1
    assert 20 < hits < 280 and disagreements == 0


def test_checker_agrees_with_batch_single_and_edges():
    robot = load_robot("planar2r")
    scene = Scene([Obstacle("ball", Sphere(0.1), transform(p=[1.2, 0.9, 0.0]))], robot)
    checker = SphereChecker(scene)
    Q = robot.limits.sample(np.random.default_rng(5), 500)
    batch = checker.in_collision_batch(Q)
    np.testing.assert_array_equal(batch, [checker.in_collision(q) for q in Q])
    truth = scene.in_collision_batch(Q)
    assert not np.any(truth & ~batch)
    assert checker.edge_free([0.0, 0.0], [0.3, 0.0], 0.01)
    assert not checker.edge_free([0.0, 0.0], [np.pi / 2, 0.0], 0.01)
    # The 1 mm wall crossed between two samples 0.1 rad apart: sampled at 0.1 rad the edge
    # looks free; with swept spheres (grown by half the motion between samples) it is not.
    from test_validate import wall_across

    wall = SphereChecker(Scene([wall_across(0.35, 1.5, 2.2, 0.001)], robot))
    assert wall.edge_free([0.3, 0.0], [0.4, 0.0], 0.1)
    assert not wall.edge_free([0.3, 0.0], [0.4, 0.0], 0.1, swept=True)
    assert not wall.edge_free([0.3, 0.0], [0.4, 0.0], 0.01)
    with pytest.raises(SceneError, match="positive"):
        checker.edge_free([0.0, 0.0], [0.1, 0.0], 0.0)
    with pytest.raises(SceneError, match="shape"):
        checker.in_collision_batch([[0.0, 0.0, 0.0]])


# ---- the compiled kernel against a brute-force oracle ---------------------------------------------


def core_distance(shape, pose: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Closed-form distance (...,) from points X (..., 3) to a solid primitive (0 inside); a mesh
    counts as its bounding box in the mesh frame, as the checker documents."""
    if isinstance(shape, Mesh):
        lo, hi = shape.vertices.min(axis=0), shape.vertices.max(axis=0)
        pose = pose @ transform(p=0.5 * (lo + hi))
        shape = Box(tuple(hi - lo))
    L = (X - pose[:3, 3]) @ pose[:3, :3]
    if isinstance(shape, Box):
        return np.linalg.norm(np.maximum(np.abs(L) - 0.5 * np.asarray(shape.size), 0.0), axis=-1)
    if isinstance(shape, Sphere):
        return np.maximum(np.linalg.norm(L, axis=-1) - shape.radius, 0.0)
    h = 0.5 * shape.length
    axial = np.maximum(np.abs(L[..., 2]) - h, 0.0)
    rho = np.hypot(L[..., 0], L[..., 1])
    if isinstance(shape, Capsule):  # distance to the axis segment, minus the radius
        return np.maximum(np.hypot(rho, axial) - shape.radius, 0.0)
    return np.hypot(np.maximum(rho - shape.radius, 0.0), axial)  # cylinder


def brute_force_hits(scene: Scene, Q: np.ndarray, *, inflate: float = 0.0, grow: float = 0.0,
                     cover: str = "standard", geometry_grow: tuple | None = None) -> np.ndarray:
    """(N,) bool: some sphere of the robot's model (radius + inflate + grow) touches an obstacle, or
    the spheres of two geometries the robot does not allow to collide overlap. No hierarchy.

    ``geometry_grow`` = (world (G,), pair (G, G)) m replaces ``grow`` by a growth per geometry
    against the world and per geometry pair (in all) against each other."""
    robot = scene.robot
    model = SphereModel.for_robot(robot, cover)
    X = model.centres_world(robot.link_poses_batch(Q))  # (N, S, 3), the robot's own FK
    g_world = np.full(model.count, grow) if geometry_grow is None else geometry_grow[0][model.geometry]
    r = model.radius + inflate + g_world
    hit = np.zeros(len(Q), dtype=bool)
    for o in scene.obstacles:
        hit |= (core_distance(o.shape, np.asarray(o.pose), X) <= r).any(axis=1)
    names = model.geometry_names
    bad = np.array([[not robot.allowed(a, b) for b in names] for a in names])
    i, j = np.triu_indices(model.count, 1)
    keep = bad[model.geometry[i], model.geometry[j]]
    i, j = i[keep], j[keep]
    if geometry_grow is None:
        reach2 = (r[i] + r[j]) ** 2
    else:
        base = model.radius + inflate
        reach2 = (base[i] + base[j] + geometry_grow[1][model.geometry[i], model.geometry[j]]) ** 2
    for s in range(0, len(Q), 64):
        D = X[s : s + 64, i] - X[s : s + 64, j]  # (≤64, pairs, 3)
        hit[s : s + 64] |= (np.einsum("npk,npk->np", D, D) <= reach2).any(axis=1)
    return hit


def relative_growth(robot, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half the motion bound per geometry (G,) and, per geometry pair (G, G), half the bound on their
    relative motion (the joints that move exactly one of the two) for the joint step ``dq``, from
    ``validate.motion_bound`` per geometry: the growth a swept edge needs at least."""
    from motionkit.planners.validate import motion_bound

    mb = motion_bound(robot)
    w, moves = mb.geometry_weights, mb.geometry_moves
    step = np.abs(dq)
    world = 0.5 * w @ step
    only = moves[:, None, :] & ~moves[None, :, :]  # (G, G, J): joint moves g but not h
    pair = 0.5 * ((w[:, None, :] * only + w[None, :, :] * only.transpose(1, 0, 2)) @ step)
    return world, pair


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda", finger_opening=0.065)  # the MBM requests' finger state


def mixed_scene(robot, seed: int) -> Scene:
    """Every obstacle type (box, sphere, cylinder, capsule, mesh) at random poses around the arm."""
    rng = np.random.default_rng(seed)
    cube = load_robot("panda").geometries[3].shape  # any mesh will do: the checker uses its box
    shapes = [Box((0.4, 0.05, 0.5)), Box((0.2, 0.3, 0.02)), Sphere(0.08), Cylinder(0.05, 0.4), Capsule(0.04, 0.3),
              cube]
    obstacles = []
    for k, s in enumerate(shapes):
        quat = rng.normal(size=4)
        rho, phi = rng.uniform(0.35, 0.7), rng.uniform(-np.pi, np.pi)  # clear of the fixed base
        p = [rho * np.cos(phi), rho * np.sin(phi), rng.uniform(0.0, 0.9)]
        obstacles.append(Obstacle(f"o{k}", s, transform(quat_to_matrix(quat / np.linalg.norm(quat)), p)))
    return Scene(obstacles, robot)


def sample_near(scene: Scene, rng, n: int) -> np.ndarray:
    """n configurations: half uniform, half small moves from colliding ones (borderline contacts)."""
    lim = scene.robot.limits
    Q = lim.sample(rng, n // 2)
    hit = Q[brute_force_hits(scene, Q)]
    near = hit[rng.integers(0, len(hit), n - len(Q))] + rng.normal(scale=0.04, size=(n - len(Q), scene.robot.dof))
    return np.vstack([Q, np.clip(near, lim.lower, lim.upper)])


def test_kernel_kinematics_reproduce_every_robots_link_poses():
    from motionkit.planners.spheres import _read_screws

    rng = np.random.default_rng(3)
    for name in ("planar3r", "puma560", "ur5", "panda"):
        robot = load_robot(name)
        screws = _read_screws(robot)
        Q = robot.limits.sample(rng, 20)
        for q, T in zip(Q, robot.link_poses_batch(Q), strict=True):
            np.testing.assert_allclose(screws.link_poses(q), T, atol=1e-12)


def rpr_robot():
    """Revolute–prismatic–revolute DH arm with capsule links (exercises the prismatic screw)."""
    from motionkit.robots.dh import DHJoint, SerialChain
    from motionkit.robots.geometry import CollisionGeometry
    from motionkit.robots.limits import JointLimits

    joints = (DHJoint(a=0.3, alpha=np.pi / 2), DHJoint(theta=0.4, offset=0.2, prismatic=True), DHJoint(a=0.4))
    geoms = tuple(CollisionGeometry(f"l{i}", i, Capsule(0.05, 0.3), transform(rotx(np.pi / 2), [-0.15, 0.0, 0.0]))
                  for i in (1, 2, 3))
    return SerialChain(name="rpr", joints=joints, limits=JointLimits.make([-3.0, 0.0, -3.0], [3.0, 0.5, 3.0]),
                       home=[0.0, 0.2, 0.0], geometries=geoms)


def test_kernel_kinematics_reproduce_a_prismatic_chain_and_its_collisions():
    from motionkit.planners.spheres import _read_screws

    robot = rpr_robot()
    screws = _read_screws(robot)  # raises if the screws do not reproduce link_poses
    assert screws.j_i[:, 0].tolist() == [0, 1, 0]
    scene = Scene([Obstacle("post", Cylinder(0.1, 1.0), transform(p=[0.5, 0.3, 0.0])),
                   Obstacle("ball", Sphere(0.15), transform(p=[-0.2, 0.4, 0.5]))], robot)
    Q = robot.limits.sample(np.random.default_rng(27), 2000)
    truth = brute_force_hits(scene, Q)
    assert 0.1 < truth.mean() < 0.9
    np.testing.assert_array_equal(SphereChecker(scene).in_collision_batch(Q), truth)


def test_kernel_sines_and_cosines_match_libm_and_every_batch_shape():
    from motionkit.planners._sphere_kernel import fill_sincos

    rng = np.random.default_rng(31)
    quarter = np.arange(-40, 41) * (np.pi / 4)  # quadrant and octant boundaries, both sides
    X = np.concatenate([rng.uniform(-7.0, 7.0, 200_000), rng.uniform(-1e-8, 1e-8, 1000), [0.0, -0.0, 1e-300],
                        quarter, np.nextafter(quarter, np.inf), np.nextafter(quarter, -np.inf),
                        rng.uniform(-1e5, 1e5, 20_000), [1e6, -3e7, 1e15, 1e300]])  # the last past the range
    Q = np.ascontiguousarray(X[: len(X) // 7 * 7].reshape(-1, 7))
    S, C = np.empty_like(Q), np.empty_like(Q)
    fill_sincos(Q, S, C)
    # Within about 1 ulp of libm (|sin|, |cos| <= 1, so 1 ulp <= 2.2e-16).
    assert np.abs(S - np.sin(Q)).max() <= 2.3e-16 and np.abs(C - np.cos(Q)).max() <= 2.3e-16
    tail = X[-4:].reshape(1, -1)  # past the range: libm itself
    St, Ct = np.empty_like(tail), np.empty_like(tail)
    fill_sincos(tail, St, Ct)
    np.testing.assert_array_equal(St, np.sin(tail))
    np.testing.assert_array_equal(Ct, np.cos(tail))
    # The batch kernel fills all rows in one vector loop, an edge sample one row: same bits.
    for i in rng.integers(0, len(Q), 200):
        s1, c1 = np.empty((1, 7)), np.empty((1, 7))
        fill_sincos(np.ascontiguousarray(Q[i : i + 1]), s1, c1)
        assert np.array_equal(s1[0], S[i]) and np.array_equal(c1[0], C[i])


def test_joint_frames_at_right_angles_take_the_permutation_path_and_others_the_full_product():
    from motionkit.planners.spheres import _read_screws

    panda, ur5 = _read_screws(load_robot("panda")), _read_screws(load_robot("ur5"))
    assert (panda.j_i[:, 2] >= 0).all()  # every Panda joint frame is a signed permutation
    assert (ur5.j_i[:, 2] < 0).any() and (ur5.j_i[:, 2] >= 0).any()  # both paths (the link poses test checks both)
    for screws in (panda, ur5):
        Rc = screws.j_f[:, :9].reshape(-1, 3, 3)
        perm = screws.j_i[:, 2] >= 0
        assert np.isin(Rc[perm], [-1.0, 0.0, 1.0]).all()  # snapped exactly, so picking entries is exact
        for j in np.flatnonzero(perm):
            for c in range(3):
                assert abs(Rc[j, screws.j_i[j, 2 + c], c]) == 1.0


def test_frame_anchors_bound_every_frame_origin_in_every_configuration():
    from motionkit.planners._sphere_kernel import body_poses, fill_sincos
    from motionkit.planners.spheres import _frame_anchors, _read_screws

    rng = np.random.default_rng(32)
    for robot in (load_robot("panda"), load_robot("ur5"), rpr_robot()):
        screws = _read_screws(robot)
        P, L = _frame_anchors(screws, robot)
        lim = robot.limits
        corners = np.where(rng.random((200, robot.dof)) < 0.5, lim.lower, lim.upper)  # the extremes too
        Q = np.ascontiguousarray(np.vstack([lim.sample(rng, 800), corners]))
        S, C = np.empty_like(Q), np.empty_like(Q)
        fill_sincos(Q, S, C)
        FR, Fp = np.tile(np.eye(3), (robot.dof + 1, 1, 1)), np.zeros((robot.dof + 1, 3))
        worst = np.zeros(robot.dof + 1)
        for n in range(len(Q)):
            body_poses(Q, n, S, C, screws.j_f, screws.j_i, FR, Fp)
            worst = np.maximum(worst, np.linalg.norm(Fp - P, axis=1) - L)
        assert (worst <= 1e-12).all(), (robot.name, worst)
        assert np.isfinite(L).all() and L[1] == 0.0  # bounded limits; the base joint's frame is fixed


def test_bodies_that_cannot_reach_any_obstacle_are_skipped_and_answers_unchanged(panda):
    # Obstacles around the arm but out of reach of the links next to the base.
    scene = Scene([Obstacle("shelf", Box((0.3, 0.8, 0.03)), transform(p=[0.6, 0.0, 0.4])),
                   Obstacle("ball", Sphere(0.1), transform(p=[-0.2, 0.5, 0.7])),
                   Obstacle("post", Cylinder(0.05, 0.8), transform(p=[0.0, -0.6, 0.4]))], panda)
    checker = SphereChecker(scene)
    reaching, moving = checker._config_args[0], checker._swept_edge_args[1]
    assert set(reaching) < set(moving)  # the skip is real here (not a vacuous test)
    rng = np.random.default_rng(33)
    Q = sample_near(scene, rng, 2000)
    truth = brute_force_hits(scene, Q)
    assert 0.2 < truth.mean() < 0.95
    np.testing.assert_array_equal(checker.in_collision_batch(Q), truth)
    A, B = random_edges(panda, rng, 200, 0.4)
    counts = rng.integers(1, 8, len(A))
    expect = [next((k for k in range(n) if brute_force_hits(scene, (a + ((k + 1) / n) * (b - a))[None])[0]), n)
              for a, b, n in zip(A, B, counts, strict=True)]
    np.testing.assert_array_equal(checker.edges_first_hit(A, B, counts), expect)


@pytest.mark.parametrize("inflate", [0.0, 0.03])
def test_checker_equals_brute_force_on_every_obstacle_type(panda, inflate):
    rng = np.random.default_rng(21)
    for seed in (1, 2):
        scene = mixed_scene(panda, seed)
        Q = sample_near(scene, rng, 1500)
        truth = brute_force_hits(scene, Q, inflate=inflate)
        assert 0.2 < truth.mean() < 0.95
        for size in (1, 8, 40):  # the hierarchy's shape never changes an answer
            got = SphereChecker(scene, inflate_m=inflate, cluster_size=size).in_collision_batch(Q)
            np.testing.assert_array_equal(got, truth)


def test_self_collision_alone_equals_brute_force(panda):
    scene = Scene([], panda)  # no obstacles: only the non-allowed sphere pairs can collide
    Q = panda.limits.sample(np.random.default_rng(22), 3000)
    truth = brute_force_hits(scene, Q)
    assert 0.02 < truth.mean() < 0.5
    np.testing.assert_array_equal(SphereChecker(scene).in_collision_batch(Q), truth)


def test_obstacle_on_the_fixed_base_makes_every_configuration_collide(panda):
    scene = Scene([Obstacle("block", Box((0.1, 0.1, 0.1)), transform(p=[0.0, 0.0, 0.05]))], panda)
    checker = SphereChecker(scene)
    Q = panda.limits.sample(np.random.default_rng(23), 50)
    assert brute_force_hits(scene, Q).all() and checker.in_collision_batch(Q).all()
    assert not checker.edges_free(Q[:10], Q[10:20], 0.05).any()


def edge_samples(q0: np.ndarray, q1: np.ndarray, step: float) -> np.ndarray:
    """The samples the edge contract promises: n + 1 evenly spaced, n = max(1, ceil(max|Δq| / step))."""
    n = max(1, int(np.ceil(np.abs(q1 - q0).max() / step - 1e-9)))
    return q0 + np.linspace(0.0, 1.0, n + 1)[:, None] * (q1 - q0)


def random_edges(robot, rng, count: int, length: float) -> tuple[np.ndarray, np.ndarray]:
    A = robot.limits.sample(rng, count)
    d = rng.uniform(-1.0, 1.0, A.shape)
    d *= rng.uniform(0.2, 1.0, (count, 1)) * length / np.abs(d).max(axis=1, keepdims=True)
    return A, np.clip(A + d, robot.limits.lower, robot.limits.upper)


@pytest.mark.parametrize("swept", [False, True])
def test_edges_free_equals_single_edges_and_a_dense_sample_check(panda, swept):
    from motionkit.planners.validate import motion_bound

    scene = mixed_scene(panda, 1)
    checker = SphereChecker(scene, inflate_m=0.01)
    rng = np.random.default_rng(24)
    A, B = random_edges(panda, rng, 250, 0.4)
    step = 0.01 if swept else 0.05  # swept spheres grow with the step (~2 cm at 0.01 rad on the Panda)
    got = checker.edges_free(A, B, step, swept=swept)
    assert 0.1 < got.mean() < 0.9
    np.testing.assert_array_equal(got, [checker.edge_free(a, b, step, swept=swept) for a, b in zip(A, B, strict=True)])
    dense, loose = [], []
    for a, b in zip(A, B, strict=True):
        S = edge_samples(a, b, step)
        if swept:
            # Per body (the world) and per body pair (relative motion) the kernel's growth lies
            # between the per-geometry bounds and the whole robot's bound (one rate for every sphere).
            dq = (b - a) / (len(S) - 1)
            grow = 0.5 * motion_bound(panda).displacement(dq)
            loose.append(not brute_force_hits(scene, S, inflate=0.01, grow=grow).any())
            dense.append(not brute_force_hits(scene, S, inflate=0.01,
                                              geometry_grow=relative_growth(panda, dq)).any())
        else:
            dense.append(not brute_force_hits(scene, S, inflate=0.01).any())
            assert dense[-1] == (not checker.in_collision_batch(S).any())
    if swept:
        assert not (np.array(loose) & ~got).any()  # free with the robot-wide growth: free here
        assert not (got & ~np.array(dense)).any()  # free here: free with the per-geometry growth
        assert np.sum(got) > np.sum(loose)  # and tighter than one rate for every sphere
    else:
        np.testing.assert_array_equal(got, dense)
    # Deterministic and independent of the batch: same answers twice and for a reversed batch.
    np.testing.assert_array_equal(checker.edges_free(A, B, step, swept=swept), got)
    np.testing.assert_array_equal(checker.edges_free(A[::-1], B[::-1], step, swept=swept), got[::-1])
    assert checker.edges_free(A[:0], B[:0], step).shape == (0,)


def test_configuration_batches_are_deterministic_and_order_free(panda):
    scene = mixed_scene(panda, 2)
    Q = panda.limits.sample(np.random.default_rng(25), 500)
    from motionkit.planners.spheres import _Obstacles

    for world in (scene, Scene(scene.obstacles[:1], panda)):
        one = SphereChecker(world)
        tables = [t.copy() for t in one._tables]
        one.in_collision_batch(Q)
        one.edges_free(Q[:100], Q[100:200], 0.05, swept=True)
        for before, after in zip(tables, one._tables, strict=True):  # queries never write the model
            np.testing.assert_array_equal(before, after)
        np.testing.assert_array_equal(one.obstacles.table, _Obstacles(world).table)
    checker = SphereChecker(scene)
    first = checker.in_collision_batch(Q)
    perm = np.random.default_rng(26).permutation(len(Q))
    np.testing.assert_array_equal(checker.in_collision_batch(Q[perm]), first[perm])
    np.testing.assert_array_equal(SphereChecker(mixed_scene(panda, 2)).in_collision_batch(Q), first)
    np.testing.assert_array_equal([checker.in_collision(q) for q in Q[:50]], first[:50])


def test_swept_edges_catch_a_thin_wall_between_samples():
    from test_validate import wall_across

    robot = load_robot("planar2r")
    wall = SphereChecker(Scene([wall_across(0.35, 1.5, 2.2, 0.001)], robot))
    A = np.array([[0.3, 0.0], [0.4, 0.0], [-0.5, 0.0], [0.3, 0.0]])
    B = np.array([[0.4, 0.0], [0.3, 0.0], [-0.4, 0.0], [0.4, 0.0]])
    # Samples 0.1 rad apart straddle the 1 mm wall at 0.35 rad: every sample is free …
    assert not wall.in_collision_batch(np.vstack([A, B])).any()
    np.testing.assert_array_equal(wall.edges_free(A, B, 0.1), [True, True, True, True])
    # … but the swept spheres cover the motion in between, in both directions.
    np.testing.assert_array_equal(wall.edges_free(A, B, 0.1, swept=True), [False, False, True, False])
    np.testing.assert_array_equal(wall.edges_free(A, B, 0.005), [False, False, True, False])


def test_bad_queries_raise_typed_errors(panda):
    checker = SphereChecker(Scene([], load_robot("planar2r")))
    with pytest.raises(SceneError, match="positive"):
        checker.edges_free(np.zeros((1, 2)), np.ones((1, 2)), -0.1)
    with pytest.raises(SceneError, match="differ"):
        checker.edges_free(np.zeros((2, 2)), np.ones((1, 2)), 0.1)
    with pytest.raises(SceneError, match="non-finite"):
        checker.in_collision_batch([[np.nan, 0.0]])
    with pytest.raises(SceneError, match="shape"):
        checker.edges_free(np.zeros((2, 3)), np.ones((2, 3)), 0.1)
    with pytest.raises(SceneError, match="inflate_m"):
        SphereChecker(Scene([], panda), inflate_m=-0.01)
    with pytest.raises(SceneError, match="unknown sphere cover 'coarse'"):
        SphereChecker(Scene([], panda), cover="coarse")


# ---- conservative against FCL on the MBM scenes ------------------------------------------------------


def _scene_obstacles(path: Path) -> list[Obstacle]:
    doc = yaml.safe_load(path.read_text())
    out = []
    for co in doc["world"]["collision_objects"]:
        for k, (prim, pose) in enumerate(zip(co["primitives"], co["primitive_poses"], strict=True)):
            dims = prim["dimensions"]
            shape = {
                "box": lambda d=dims: Box(tuple(d)),
                "cylinder": lambda d=dims: Cylinder(radius=d[1], length=d[0]),
                "sphere": lambda d=dims: Sphere(d[0]),
            }[prim["type"]]()
            T = transform(quat_to_matrix(pose["orientation"]), pose["position"])
            out.append(Obstacle(f"{co['id']}_{k}", shape, T))
    return out


@pytest.mark.parametrize("cover", sorted(MESH_COVERS))
def test_never_free_where_fcl_collides_on_mbm_scenes(tmp_path, panda, cover):
    if not MBM_TARBALL.exists():
        pytest.skip(f"MBM data absent: {MBM_TARBALL} (../shared is not mounted)")
    families = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick"]
    wanted = [f"problems/{f}_panda/scene{i:04d}.yaml" for f in families for i in (1, 2)]
    with tarfile.open(MBM_TARBALL, "r:bz2") as tar:
        tar.extractall(tmp_path, members=[tar.getmember(w) for w in wanted], filter="data")
    rng = np.random.default_rng(11)
    false_free = false_coll = n_coll = total = 0
    for w in wanted:
        scene = Scene(_scene_obstacles(tmp_path / w), panda)
        checker = SphereChecker(scene, cover=cover)
        # Uniform samples plus samples near the scene (small moves from colliding ones) so
        # that borderline contacts are exercised, 2,000 configurations in all.
        Q = panda.limits.sample(rng, 100)
        near = Q[scene.in_collision_batch(Q)]
        if len(near):
            extra = near[rng.integers(0, len(near), 43)] + rng.normal(scale=0.05, size=(43, panda.dof))
            Q = np.vstack([Q, np.clip(extra, panda.limits.lower, panda.limits.upper)])
        truth = scene.in_collision_batch(Q)
        mine = checker.in_collision_batch(Q)
        np.testing.assert_array_equal(mine, brute_force_hits(scene, Q, cover=cover))  # the hierarchy drops nothing
        false_free += int(np.sum(truth & ~mine))
        false_coll += int(np.sum(mine & ~truth))
        n_coll += int(truth.sum())
        total += len(Q)
    assert total == 14 * 143  # 2,002 configurations
    assert n_coll > 200  # the sample really contains collisions
    assert false_free == 0
    assert false_coll / total < 0.15  # conservative, but still useful to a planner


def test_a_floor_flush_with_the_base_flags_only_what_fcl_flags_on_the_base(panda):
    # pyroboplan's scene: a ground box ending 1 mm below panda_link0. The base's spheres reach
    # below it, but FCL says the base is clear, so the fixed base must not flag every configuration.
    floor = Obstacle("ground", Box((2.0, 2.0, 0.3)), transform(p=[0.0, 0.0, -0.151]))
    scene = Scene([floor], panda)
    assert not any("link0" in a for a, _ in scene.contacts(panda.home))
    checker = SphereChecker(scene)
    Q = panda.limits.sample(np.random.default_rng(31), 400)
    hits = checker.in_collision_batch(Q)
    assert 0.0 < hits.mean() < 1.0
    assert not (scene.in_collision_batch(Q) & ~hits).any()  # still never free where FCL collides


def test_edges_first_hit_is_the_first_flagged_sample_in_order(panda):
    scene = mixed_scene(panda, 2)
    checker = SphereChecker(scene)
    rng = np.random.default_rng(32)
    A, B = random_edges(panda, rng, 200, 0.6)
    counts = rng.integers(1, 25, len(A))
    got = checker.edges_first_hit(A, B, counts)
    expect = []
    for a, b, n in zip(A, B, counts, strict=True):
        hit = brute_force_hits(scene, a + ((np.arange(n) + 1) / n)[:, None] * (b - a))
        expect.append(int(np.argmax(hit)) if hit.any() else int(n))
    np.testing.assert_array_equal(got, expect)
    assert 0.1 < (got < counts).mean() < 0.9
    # With per-edge counts, edges_free agrees (it also tests the start, free here or not).
    start_free = ~checker.in_collision_batch(A)
    np.testing.assert_array_equal(checker.edges_free(A, B, counts=counts)[start_free], (got == counts)[start_free])
    with pytest.raises(SceneError):
        checker.edges_first_hit(A, B, counts[:-1])


def test_mesh_covers_are_cached_on_disk_and_equal_to_a_fresh_fit(tmp_path, monkeypatch):
    from motionkit.planners._cover_cache import cached_cover

    monkeypatch.setenv("MOTIONKIT_CACHE_DIR", str(tmp_path / "cache"))
    mesh = load_robot("panda").geometries[3].shape
    fresh = cover_mesh(mesh.vertices, mesh.faces, slack_m=0.02)
    first = cached_cover(cover_mesh, mesh.vertices, mesh.faces, slack_m=0.02)
    files = list((tmp_path / "cache" / "sphere_covers").glob("*.npz"))
    assert len(files) == 1
    again = cached_cover(cover_mesh, mesh.vertices, mesh.faces, slack_m=0.02)
    for got in (first, again):
        np.testing.assert_array_equal(got[0], fresh[0])
        np.testing.assert_array_equal(got[1], fresh[1])
    # Other parameters are another entry, never the stale one; an unwritable cache still answers.
    other = cached_cover(cover_mesh, mesh.vertices, mesh.faces, slack_m=0.03)
    assert len(list((tmp_path / "cache" / "sphere_covers").glob("*.npz"))) == 2
    assert not np.array_equal(other[1], fresh[1])
    (tmp_path / "ro").write_text("a file where the cache directory should be")
    monkeypatch.setenv("MOTIONKIT_CACHE_DIR", str(tmp_path / "ro"))
    np.testing.assert_array_equal(cached_cover(cover_mesh, mesh.vertices, mesh.faces, slack_m=0.02)[1], fresh[1])


def test_sphere_tree_nodes_enclose_their_leaves_and_open_into_few_children(panda):
    """The tree's shape (inner nodes between a group and its clusters) is free only because every
    node encloses its leaf spheres: checked node by node, with every group and inner node opening
    into at most ``TREE_FANOUT`` children, on a robot whose meshes give groups of many clusters."""
    from motionkit.planners import spheres

    tree = spheres._robot_tree(panda, 0.0, 8, "fine")
    n_f, n_i, NB = tree.n_f, tree.n_i, tree.n_bodies
    leaves = np.flatnonzero(n_i[:, 2] == 0)
    G = len(tree.tables[4]) - NB  # capsules: bodies and groups
    below = [v for v in range(NB + G, len(n_f)) if n_i[v, 2] > 0]
    assert any(n_i[n_i[v, 1], 2] > 0 for v in below)  # some inner nodes (nodes over clusters) exist

    def leaves_under(v):
        if n_i[v, 2] == 0:
            return [v]
        return [x for c in range(n_i[v, 1], n_i[v, 1] + n_i[v, 2]) for x in leaves_under(c)]

    seen = set()
    for v in range(NB, len(n_f)):
        if n_i[v, 2] == 0:
            continue
        under = leaves_under(v)
        if v < NB + G:
            seen.update(under)
        gap = np.linalg.norm(n_f[under, :3] - n_f[v, :3], axis=1) + n_f[under, 3] - n_f[v, 3]
        assert gap.max() <= 1e-12, v
        is_cluster = all(n_i[c, 2] == 0 for c in range(n_i[v, 1], n_i[v, 1] + n_i[v, 2]))
        assert n_i[v, 2] <= (8 if is_cluster else spheres.TREE_FANOUT), v
    assert seen == set(leaves.tolist())  # every leaf hangs under exactly the groups' subtrees
