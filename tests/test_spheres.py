"""Sphere model and checker: covering is complete, tests are exact, never free where FCL collides."""

from __future__ import annotations

import tarfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from motionkit.planners.scene import Obstacle, Scene, SceneError
from motionkit.planners.spheres import SphereChecker, SphereModel, cover_box, cover_mesh, cover_segment
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Box, Capsule, Cylinder, Sphere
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


def test_mesh_cover_contains_every_triangle_not_only_the_vertices():
    panda = load_robot("panda")
    mesh = next(g.shape for g in panda.geometries if g.name == "panda_link4_0")
    C, R = cover_mesh(mesh.vertices, mesh.faces)
    rng = np.random.default_rng(1)
    tri = mesh.vertices[mesh.faces]  # (F, 3, 3)
    w = rng.dirichlet([1.0, 1.0, 1.0], size=(len(tri), 30))  # 30 random points per triangle
    P = np.einsum("fsk,fkd->fsd", w, tri).reshape(-1, 3)
    assert covered(P, C, R).all()
    # Conservative, not absurd: no sphere reaches more than ~3 cm beyond the mesh's bounding box.
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert np.all(C - R[:, None] > lo - 0.03) and np.all(C + R[:, None] < hi + 0.03)


def test_robot_sphere_models_cover_every_geometry_point():
    for name in ("puma560", "panda"):
        robot = load_robot(name)
        model = SphereModel.for_robot(robot)
        assert SphereModel.for_robot(load_robot(name)) is model  # fitted once, shared by copies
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


def test_never_free_where_fcl_collides_on_mbm_scenes(tmp_path):
    if not MBM_TARBALL.exists():
        pytest.skip(f"MBM data absent: {MBM_TARBALL} (../shared is not mounted)")
    families = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick"]
    wanted = [f"problems/{f}_panda/scene{i:04d}.yaml" for f in families for i in (1, 2)]
    with tarfile.open(MBM_TARBALL, "r:bz2") as tar:
        tar.extractall(tmp_path, members=[tar.getmember(w) for w in wanted], filter="data")
    panda = load_robot("panda", finger_opening=0.065)  # the MBM requests' finger state
    rng = np.random.default_rng(11)
    false_free = false_coll = n_coll = total = 0
    for w in wanted:
        scene = Scene(_scene_obstacles(tmp_path / w), panda)
        checker = SphereChecker(scene)
        # Uniform samples plus samples near the scene (small moves from colliding ones) so
        # that borderline contacts are exercised, 2,000 configurations in all.
        Q = panda.limits.sample(rng, 100)
        near = Q[scene.in_collision_batch(Q)]
        if len(near):
            extra = near[rng.integers(0, len(near), 43)] + rng.normal(scale=0.05, size=(43, panda.dof))
            Q = np.vstack([Q, np.clip(extra, panda.limits.lower, panda.limits.upper)])
        truth = scene.in_collision_batch(Q)
        mine = checker.in_collision_batch(Q)
        false_free += int(np.sum(truth & ~mine))
        false_coll += int(np.sum(mine & ~truth))
        n_coll += int(truth.sum())
        total += len(Q)
    assert total == 14 * 143  # 2,002 configurations
    assert n_coll > 200  # the sample really contains collisions
    assert false_free == 0
    assert false_coll / total < 0.15  # conservative, but still useful to a planner
