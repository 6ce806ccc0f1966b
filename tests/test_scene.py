"""Scene (python-fcl) against closed-form distances, a second library (coal) and the MBM data."""

from __future__ import annotations

import struct
import tarfile
from pathlib import Path

import fcl
import numpy as np
import pytest
import yaml
from motionkit.planners.scene import Obstacle, Scene, SceneError, fcl_geometry, load_stl
from motionkit.robots.catalog import load_robot
from motionkit.robots.dh import DHJoint, SerialChain
from motionkit.robots.geometry import Box, Capsule, CollisionGeometry, Cylinder, Mesh, Sphere
from motionkit.robots.limits import JointLimits
from motionkit.robots.spatial import quat_to_matrix, rotx, rotz, transform

SHARED_MBM = Path(__file__).parents[1].parent / "shared" / "mbm"
MBM_TARBALL = SHARED_MBM / "mbm_panda_dev.tar.bz2"


# ---- helpers ---------------------------------------------------------------------------------


def one_joint_robot(shape, offset) -> SerialChain:
    """A 1-joint arm (revolute about base z, no link length) carrying ``shape`` at ``offset``.

    At q = 0 the link frame is the base frame, so the shape sits exactly at ``offset``.
    """
    return SerialChain(
        name="probe",
        joints=(DHJoint(),),
        limits=JointLimits.make([-np.pi], [np.pi]),
        home=[0.0],
        geometries=(CollisionGeometry("probe", 1, shape, np.asarray(offset, dtype=float)),),
    )


def box_distance(p, centre, R, half) -> float:
    """Closed form: distance from point p to a solid box (0 inside)."""
    local = R.T @ (np.asarray(p) - centre)
    return float(np.linalg.norm(np.maximum(np.abs(local) - half, 0.0)))


def mbm_obstacles(path: Path) -> list[Obstacle]:
    """MoveIt PlanningScene YAML -> obstacles (world.collision_objects primitives + primitive_poses)."""
    doc = yaml.safe_load(path.read_text())
    out = []
    for co in doc["world"]["collision_objects"]:
        many = len(co["primitives"]) > 1
        for k, (prim, pose) in enumerate(zip(co["primitives"], co["primitive_poses"], strict=True)):
            dims = prim["dimensions"]
            if prim["type"] == "box":
                shape = Box(tuple(dims))
            elif prim["type"] == "cylinder":  # MoveIt: [height, radius]
                shape = Cylinder(radius=dims[1], length=dims[0])
            elif prim["type"] == "sphere":
                shape = Sphere(dims[0])
            else:
                raise AssertionError(f"unexpected primitive {prim['type']} in {path}")
            T = transform(quat_to_matrix(pose["orientation"]), pose["position"])
            out.append(Obstacle(f"{co['id']}_{k}" if many else co["id"], shape, T))
    return out


def mbm_request(path: Path) -> tuple[dict[str, float], dict[str, float]]:
    doc = yaml.safe_load(path.read_text())
    js = doc["start_state"]["joint_state"]
    start = dict(zip(js["name"], js["position"], strict=True))
    goal = {c["joint_name"]: c["position"] for c in doc["goal_constraints"][0]["joint_constraints"]}
    return start, goal


@pytest.fixture(scope="session")
def mbm_dir(tmp_path_factory) -> Path:
    if not MBM_TARBALL.exists():
        pytest.skip(f"MBM data absent: {MBM_TARBALL} (../shared is not mounted)")
    out = tmp_path_factory.mktemp("mbm")
    with tarfile.open(MBM_TARBALL, "r:bz2") as tar:
        tar.extractall(out, filter="data")
    return out / "problems"


# ---- closed-form distances -----------------------------------------------------------------------


@pytest.mark.parametrize("gap", [0.3, 0.01, -0.02, -0.15])
def test_sphere_sphere_distance_is_centre_distance_minus_radii(gap):
    r1, r2 = 0.1, 0.2
    robot = one_joint_robot(Sphere(r1), transform(p=[0.5, 0.0, 0.0]))
    c = np.array([0.5, 0.0, 0.0]) + (r1 + r2 + gap) * np.array([0.6, 0.0, 0.8])
    scene = Scene([Obstacle("ball", Sphere(r2), transform(p=c))], robot)
    d, pair = scene.min_distance([0.0])
    assert d == pytest.approx(gap, abs=1e-6)
    assert pair == ("probe", "ball")
    assert scene.in_collision([0.0]) == (gap < 0)
    # The same obstacle seen from a free-floating shape.
    d2, name = scene.shape_distance(Sphere(r1), transform(p=[0.5, 0.0, 0.0]))
    assert d2 == pytest.approx(gap, abs=1e-6) and name == "ball"


@pytest.mark.parametrize(
    "p",
    [[1.0, 0.4, 0.3], [0.75, 0.0, 0.0], [0.62, 0.05, -0.02], [0.7, 0.21, 0.0], [0.5, 0.5, 0.5]],
)
def test_sphere_box_distance_matches_closed_form(p):
    r = 0.05
    centre = np.array([0.6, 0.1, 0.0])
    R = rotz(0.4) @ rotx(0.3)
    half = np.array([0.1, 0.15, 0.05])
    robot = one_joint_robot(Sphere(r), transform(p=p))
    scene = Scene([Obstacle("box", Box(tuple(2 * half)), transform(R, centre))], robot)
    d, _ = scene.min_distance([0.0])
    local = R.T @ (np.asarray(p) - centre)
    if np.all(np.abs(local) <= half):
        expected = -(r + float(np.min(half - np.abs(local))))  # centre inside: depth to the nearest face
    else:
        expected = box_distance(p, centre, R, half) - r
    assert d == pytest.approx(expected, abs=1e-6)
    assert scene.in_collision([0.0]) == (expected < 0)


@pytest.mark.parametrize(
    ("offset", "expected"),
    [
        ([0.5, 0.0, 0.0], 0.5 - 0.1 - 0.2),  # face to face along x
        ([0.45, 0.4, 0.0], float(np.hypot(0.45 - 0.3, 0.4 - 0.2 - 0.1))),  # edge to edge: 2-D gap
        ([0.35, 0.4, 0.5], float(np.linalg.norm([0.05, 0.1, 0.5 - 0.1 - 0.2]))),  # corner to corner
        ([0.25, 0.0, 0.0], -(0.1 + 0.2 - 0.25)),  # overlap 0.05 along x, deeper along y and z
    ],
)
def test_box_box_distance_matches_closed_form(offset, expected):
    robot = one_joint_robot(Box((0.2, 0.2, 0.2)), transform(p=offset))
    scene = Scene([Obstacle("block", Box((0.4, 0.4, 0.4)))], robot)
    d, pair = scene.min_distance([0.0])
    assert d == pytest.approx(expected, abs=1e-6)
    assert pair == ("probe", "block")


def test_rotating_the_joint_moves_the_geometry():
    robot = one_joint_robot(Sphere(0.05), transform(p=[0.5, 0.0, 0.0]))
    scene = Scene([Obstacle("ball", Sphere(0.05), transform(p=[0.0, 0.5, 0.0]))], robot)
    # q = π/2 carries the probe from (0.5, 0, 0) onto the ball at (0, 0.5, 0).
    assert scene.min_distance([0.0])[0] == pytest.approx(np.sqrt(0.5) - 0.1, abs=1e-6)
    assert scene.in_collision([np.pi / 2]) and not scene.in_collision([0.0])
    assert scene.contacts([np.pi / 2]) == [("probe", "ball")]


# ---- robots, pairs, batches ---------------------------------------------------------------------


def test_self_collision_pair_named_and_adjacent_pairs_allowed():
    robot = load_robot("planar3r")
    scene = Scene((), robot)
    # Folded: link 2 runs back over link 1 and link 3 points down through it.
    q = np.array([0.0, 2.5, np.pi / 2 - 2.5 - np.pi])
    assert ("link1_a", "link3_a") in scene.contacts(q)
    # Adjacent links touch at every joint but are allowed: never reported.
    assert scene.contacts(robot.home) == []
    assert all(frozenset(p) not in robot.allowed_collisions for p in scene.contacts(q))
    d, pair = scene.min_distance(q)
    assert d < 0 and set(pair) == {"link1_a", "link3_a"}


def test_batch_single_contacts_and_distance_agree_on_every_shape_type():
    robot = load_robot("puma560")
    cube = Mesh(
        vertices=np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)]),
        faces=np.array(
            [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
        ),
        source="cube",
    )
    obstacles = [
        Obstacle("box", Box((0.2, 0.6, 0.1)), transform(rotz(0.3), [0.5, 0.0, 0.2])),
        Obstacle("ball", Sphere(0.12), transform(p=[0.0, 0.5, 0.3])),
        Obstacle("post", Cylinder(0.05, 0.8), transform(p=[-0.4, -0.3, 0.0])),
        Obstacle("bar", Capsule(0.04, 0.5), transform(rotx(np.pi / 2), [0.3, -0.4, 0.5])),
        Obstacle("cube", cube, transform(p=[-0.3, 0.3, 0.6])),
    ]
    scene = Scene(obstacles, robot)
    Q = robot.limits.sample(np.random.default_rng(3), 300)
    batch = scene.in_collision_batch(Q)
    assert 0.05 < batch.mean() < 0.95  # the sample exercises both outcomes
    single = np.array([scene.in_collision(q) for q in Q])
    contacts = [scene.contacts(q) for q in Q]
    np.testing.assert_array_equal(batch, single)
    np.testing.assert_array_equal(batch, [len(c) > 0 for c in contacts])
    hit_names = {n for c in contacts for pair in c for n in pair}
    assert {"box", "ball", "post", "bar", "cube"} <= hit_names
    dist = np.array([scene.min_distance(q)[0] for q in Q[:80]])
    np.testing.assert_array_equal(dist < 0, batch[:80])


def test_free_floating_shape_queries_without_robot():
    scene = Scene([Obstacle("box", Box((1.0, 1.0, 0.2)), transform(p=[0, 0, -0.1]))])
    assert scene.shape_in_collision(Sphere(0.05), transform(p=[0.3, 0.3, 0.04]))
    assert not scene.shape_in_collision(Sphere(0.05), transform(p=[0.3, 0.3, 0.06]))
    # Capsule–box goes through FCL's GJK (libccd), accurate to ~1e-4 m, not to rounding.
    assert scene.shape_distance(Capsule(0.05, 0.2), transform(p=[0, 0, 0.5]))[0] == pytest.approx(0.35, abs=2e-4)
    with pytest.raises(SceneError, match="no robot"):
        scene.in_collision([0.0])


def test_bad_input_raises_typed_errors():
    with pytest.raises(SceneError, match="4x4"):
        Obstacle("x", Box((1, 1, 1)), np.eye(3))
    with pytest.raises(SceneError, match="rotation"):
        Obstacle("x", Box((1, 1, 1)), np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(SceneError, match="duplicate"):
        Scene([Obstacle("a", Sphere(0.1)), Obstacle("a", Sphere(0.2))])
    scene = Scene((), load_robot("planar2r"))
    with pytest.raises(SceneError, match="2 joints"):
        scene.in_collision([0.0, 0.0, 0.0])
    with pytest.raises(SceneError, match="non-finite"):
        scene.in_collision_batch([[0.0, np.nan]])


# ---- STL meshes -----------------------------------------------------------------------------------


def _tetra():
    V = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.2]])
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return V, F


def test_stl_binary_and_ascii_round_trip(tmp_path):
    V, F = _tetra()
    binary = tmp_path / "t.stl"
    with binary.open("wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(F)))
        for tri in F:
            f.write(struct.pack("<3f", 0, 0, 0) + V[tri].astype("<f4").tobytes() + b"\0\0")
    ascii_path = tmp_path / "a.stl"
    lines = ["solid t"]
    for tri in F:
        lines += ["facet normal 0 0 0", "outer loop"] + [f"vertex {x} {y} {z}" for x, y, z in V[tri]]
        lines += ["endloop", "endfacet"]
    ascii_path.write_text("\n".join(lines + ["endsolid t"]))
    for path in (binary, ascii_path):
        mesh = load_stl(path)
        assert mesh.vertices.shape == (4, 3) and mesh.faces.shape == (4, 3)
        got = {tuple(sorted(map(tuple, np.round(mesh.vertices[f], 6)))) for f in mesh.faces}
        want = {tuple(sorted(map(tuple, np.round(V[f], 6)))) for f in F}
        assert got == want
        scene = Scene([Obstacle("tet", mesh)])
        assert scene.shape_in_collision(Sphere(0.02), transform(p=[0.05, 0.05, 0.0]))
        assert not scene.shape_in_collision(Sphere(0.02), transform(p=[0.3, 0.3, 0.3]))
    with pytest.raises(SceneError, match="STL"):
        load_stl(tmp_path / "missing.stl")


# ---- the Panda -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_panda_in_a_box_reports_the_link_inside(panda):
    scene0 = Scene((), panda)
    q = panda.home
    names = scene0.geometry_names
    poses = scene0.geometry_poses(q)
    g = names.index("panda_link4_0")
    mesh = panda.geometries[g].shape
    # A 3 cm cube around one vertex of link 4's mesh: it cuts that link's surface only.
    v = poses[g][:3, :3] @ mesh.vertices[np.argmax(mesh.vertices[:, 0])] + poses[g][:3, 3]
    scene = Scene([Obstacle("probe", Box((0.03, 0.03, 0.03)), transform(p=v))], panda)
    contacts = scene.contacts(q)
    assert ("panda_link4_0", "probe") in contacts
    assert {scene.geometry_link_name(a) for a, _ in contacts} == {"panda_link4"}
    assert scene.in_collision(q)
    # Independent truth: coal (pinocchio's collision library) on the same mesh and box.
    import coal

    def coal_hit(geom_index: int) -> bool:
        gm = panda.geometries[geom_index].shape
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(gm.faces), len(gm.vertices))
        bvh.addVertices(np.asarray(gm.vertices, dtype=float))
        bvh.addTriangles(np.asarray(gm.faces, dtype=np.int64))
        bvh.endModel()
        T = poses[geom_index]
        res = coal.CollisionResult()
        coal.collide(bvh, coal.Transform3s(T[:3, :3], T[:3, 3]), coal.Box(0.03, 0.03, 0.03),
                     coal.Transform3s(np.eye(3), v), coal.CollisionRequest(), res)
        return res.isCollision()

    meshes = [i for i, geo in enumerate(panda.geometries) if isinstance(geo.shape, Mesh)]
    assert {names[i] for i in meshes if coal_hit(i)} == {a for a, _ in contacts}


def _mbm_cases(mbm_dir: Path):
    for scene_path in sorted(mbm_dir.glob("*/scene*.yaml")):
        request = scene_path.with_name(scene_path.name.replace("scene", "request"))
        yield f"{scene_path.parent.name}/{scene_path.stem[5:]}", scene_path, request


# What the Panda model (fingers locked at 0.04 m, the URDF maximum) reports on the MBM set.
# The MBM requests hold the fingers at 0.065 m each (beyond the URDF's 0.04): in the 27 cage
# goals the grasped 7 cm Cube1 then fits between the fingers; at 0.04 m (8 cm apart) the
# off-centre grasps touch it. Two goals put panda_joint4 above its upper limit −0.0698.
CAGE_GOALS_TOUCHING_CUBE = {
    1, 2, 4, 5, 6, 7, 11, 12, 13, 15, 16, 17, 18, 20, 22, 23, 24, 25, 26, 27, 29, 30, 32, 33, 35, 36, 38
}
GOALS_BEYOND_JOINT4_LIMIT = {"table_pick_panda/0031": -0.06796389, "table_under_pick_panda/0003": -0.04277618}


def test_mbm_starts_and_goals_free_and_within_limits_or_named(mbm_dir, panda):
    cases = list(_mbm_cases(mbm_dir))
    assert len(cases) == 280
    names = panda.joint_names
    colliding, beyond = {}, {}
    for label, scene_path, request_path in cases:
        scene = Scene(mbm_obstacles(scene_path), panda)
        start, goal = mbm_request(request_path)
        assert start["panda_finger_joint1"] == pytest.approx(0.065)
        Q = np.array([[d[n] for n in names] for d in (start, goal)])
        hits = scene.in_collision_batch(Q)
        for which, q, hit in zip(("start", "goal"), Q, hits, strict=True):
            if hit:
                colliding[(label, which)] = scene.contacts(q)
            if not panda.limits.within(q):
                beyond[(label, which)] = panda.limits.violations(q)
    expected = {(f"cage_panda/{i:04d}", "goal") for i in CAGE_GOALS_TOUCHING_CUBE}
    assert set(colliding) == expected, sorted(set(colliding) ^ expected)
    for pairs in colliding.values():
        assert pairs and all(a.startswith("panda_") and "finger" in a and b == "Cube1" for a, b in pairs)
    assert {k[0] for k in beyond} == set(GOALS_BEYOND_JOINT4_LIMIT) and all(k[1] == "goal" for k in beyond)
    for (label, _), viol in beyond.items():
        (j, value, _, upper), = viol
        assert j == 3 and upper == pytest.approx(-0.0698) and value == pytest.approx(GOALS_BEYOND_JOINT4_LIMIT[label])


def test_mbm_cage_goals_are_free_with_the_mbm_finger_opening(mbm_dir):
    # The same Panda URDF/SRDF with the fingers where the MBM requests put them (0.065 m).
    from motionkit.robots import urdf

    wide = urdf.UrdfArm(
        "panda", urdf.example_robot_data_path("panda_description/urdf/panda.urdf"),
        ee_frame="panda_hand_tcp", home=urdf.PANDA_HOME, package_dirs=[urdf.example_robot_data_share()],
        locked_joints={"panda_finger_joint1": 0.065, "panda_finger_joint2": 0.065},
        srdf_path=urdf.example_robot_data_path("panda_description/srdf/panda.srdf"),
    )
    for i in sorted(CAGE_GOALS_TOUCHING_CUBE):
        scene_path = mbm_dir / "cage_panda" / f"scene{i:04d}.yaml"
        _, goal = mbm_request(scene_path.with_name(f"request{i:04d}.yaml"))
        q = np.array([goal[n] for n in wide.joint_names])
        assert not Scene(mbm_obstacles(scene_path), wide).in_collision(q), i


# ---- the compiled broad phase against brute force ------------------------------------------------


class BruteForce:
    """Every (geometry, obstacle) pair and every non-allowed self pair through FCL, no broad phase.

    Robot geometries are placed from the robot's own ``link_poses`` (pinocchio for URDF arms);
    the FCL objects are built once, their transforms set for every pair at every query.
    """

    def __init__(self, robot, obstacles) -> None:
        self.robot = robot
        self.names = [g.name for g in robot.geometries]
        self.objects = [fcl.CollisionObject(fcl_geometry(g.shape)) for g in robot.geometries]
        self.world = []
        for o in obstacles:
            obj = fcl.CollisionObject(fcl_geometry(o.shape))
            obj.setTransform(fcl.Transform(o.pose[:3, :3], o.pose[:3, 3]))
            self.world.append((o.name, obj))

    def contacts(self, q) -> set[tuple[str, str]]:
        L = self.robot.link_poses(q)
        for g, obj in zip(self.robot.geometries, self.objects, strict=True):
            T = L[g.link] @ g.offset
            obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        out = set()
        for a, oa in zip(self.names, self.objects, strict=True):
            for name, ob in self.world:
                if fcl.collide(oa, ob, fcl.CollisionRequest(), fcl.CollisionResult()):
                    out.add((a, name))
        for i, (a, oa) in enumerate(zip(self.names, self.objects, strict=True)):
            for b, ob in zip(self.names[i + 1 :], self.objects[i + 1 :], strict=True):
                if not self.robot.allowed(a, b) and fcl.collide(oa, ob, fcl.CollisionRequest(), fcl.CollisionResult()):
                    out.add((a, b))
        return out


def assert_scene_matches_brute_force(scene: Scene, obstacles, Q) -> tuple[int, int]:
    """Single, batch, contacts and brute force agree on every row of Q; returns (#world hits, #self hits)."""
    brute = BruteForce(scene.robot, obstacles)
    truth = [brute.contacts(q) for q in Q]
    expected = np.array([len(t) > 0 for t in truth])
    np.testing.assert_array_equal(scene.in_collision_batch(Q), expected)
    np.testing.assert_array_equal([scene.in_collision(q) for q in Q], expected)
    obstacle_names = {o.name for o in obstacles}
    for q, t in zip(Q, truth, strict=True):
        assert set(scene.contacts(q)) == t
    world = sum(any(b in obstacle_names for _, b in t) for t in truth)
    self_hits = sum(any(b not in obstacle_names for _, b in t) for t in truth)
    return world, self_hits


def test_panda_queries_equal_brute_force_all_pairs_in_a_small_scene(panda):
    obstacles = [
        Obstacle("table", Box((0.6, 1.0, 0.05)), transform(p=[0.75, 0.0, 0.25])),
        Obstacle("post", Cylinder(0.06, 0.8), transform(rotx(0.4), [0.35, 0.35, 0.6])),
        Obstacle("ball", Sphere(0.1), transform(p=[0.2, -0.4, 0.8])),
        Obstacle("bar", Capsule(0.03, 0.6), transform(rotz(0.7) @ rotx(np.pi / 2), [0.5, -0.1, 0.9])),
    ]
    scene = Scene(obstacles, panda)
    Q = panda.limits.sample(np.random.default_rng(11), 250)
    world, self_hits = assert_scene_matches_brute_force(scene, obstacles, Q)
    free = len(Q) - scene.in_collision_batch(Q).sum()
    assert world >= 20 and self_hits >= 3 and free >= 20, (world, self_hits, free)  # every outcome exercised


def test_panda_queries_equal_brute_force_all_pairs_in_mbm_scenes(mbm_dir, panda):
    totals = np.zeros(2, dtype=int)
    rng = np.random.default_rng(12)
    for scene_path in (mbm_dir / "bookshelf_small_panda/scene0001.yaml", mbm_dir / "cage_panda/scene0002.yaml"):
        obstacles = mbm_obstacles(scene_path)
        scene = Scene(obstacles, panda)
        # Random configurations, and configurations near the request's start (closer to the shelves).
        start, _ = mbm_request(scene_path.with_name(scene_path.name.replace("scene", "request")))
        q0 = np.array([start[n] for n in panda.joint_names])
        near = np.clip(q0 + rng.normal(scale=0.4, size=(100, 7)), panda.limits.lower, panda.limits.upper)
        Q = np.vstack([panda.limits.sample(rng, 150), near])
        totals += assert_scene_matches_brute_force(scene, obstacles, Q)
    assert totals[0] >= 20 and totals[1] >= 3, totals


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_compiled_link_frames_equal_the_robots_link_poses(name):
    robot = load_robot(name)
    scene = Scene((), robot)
    Q = robot.limits.sample(np.random.default_rng(4), 20)
    LR, Lp = scene._robot.link_frames(Q)
    for q, R, p in zip(Q, LR, Lp, strict=True):
        L = robot.link_poses(q)  # pinocchio
        np.testing.assert_allclose(R, L[:, :3, :3], atol=1e-12)
        np.testing.assert_allclose(p, L[:, :3, 3], atol=1e-12)
    G = scene.geometry_poses_batch(Q)
    GR, Gp, _ = scene._broad.place(Q)
    np.testing.assert_allclose(GR, G[..., :3, :3], atol=1e-12)
    np.testing.assert_allclose(Gp, G[..., :3, 3], atol=1e-12)


def test_box_broad_phase_never_drops_a_colliding_pair_and_its_gaps_are_lower_bounds():
    # A box probe swept around random obstacles of every primitive type, at random poses.
    rng = np.random.default_rng(8)
    probe = one_joint_robot(Box((0.3, 0.05, 0.12)), transform(rotx(0.3), [0.5, 0.0, 0.1]))
    shapes = [Box((0.4, 0.02, 0.3)), Cylinder(0.05, 0.4), Sphere(0.08), Capsule(0.04, 0.3), Box((0.1, 0.1, 0.1))]
    obstacles = []
    for k in range(40):
        R = rotz(rng.uniform(-np.pi, np.pi)) @ rotx(rng.uniform(-np.pi, np.pi)) @ rotz(rng.uniform(-np.pi, np.pi))
        p = rng.uniform([-0.8, -0.8, -0.2], [0.8, 0.8, 0.4])
        obstacles.append(Obstacle(f"o{k}", shapes[k % len(shapes)], transform(R, p)))
    scene = Scene(obstacles, probe)
    brute = BruteForce(probe, obstacles)
    probe_radius = 0.5 * np.linalg.norm([0.3, 0.05, 0.12])
    kept = dropped_with_overlapping_spheres = tighter_than_spheres = 0
    for q in np.linspace(-np.pi, np.pi, 181):
        _, _, hit, gap = scene._broad.place_one(np.array([q]), gaps=True)
        hit, gap = hit[0].copy(), gap.copy()
        truth = brute.contacts([q])
        T = scene.geometry_poses([q])[0]
        for o, obstacle in enumerate(obstacles):
            if ("probe", obstacle.name) in truth:
                assert hit[o], (q, obstacle.name)  # a colliding pair is never dropped
            kept += bool(hit[o])
            sphere_gap = np.linalg.norm(T[:3, 3] - obstacle.pose[:3, 3]) - probe_radius - scene._world.box_radius[o]
            dropped_with_overlapping_spheres += bool(not hit[o] and sphere_gap < 0)
            tighter_than_spheres += bool(gap[o] > sphere_gap + 1e-3)
            if isinstance(obstacle.shape, Box | Sphere):
                # FCL's box–box and box–sphere distances are exact: the gap never exceeds them.
                exact = _pair_distance(probe.geometries[0].shape, T, obstacle)
                assert gap[o] <= max(exact, 0.0) + 1e-9, (q, obstacle.name, gap[o], exact)
    # Collisions happen, and the box test prunes pairs whose bounding spheres overlap.
    assert kept > 50 and dropped_with_overlapping_spheres > 50 and tighter_than_spheres > 500


def _pair_distance(shape, pose, obstacle: Obstacle) -> float:
    """FCL distance (m) between ``shape`` at ``pose`` and one obstacle (0 when they touch)."""
    a = fcl.CollisionObject(fcl_geometry(shape), fcl.Transform(pose[:3, :3], pose[:3, 3]))
    b = fcl.CollisionObject(fcl_geometry(obstacle.shape), fcl.Transform(obstacle.pose[:3, :3], obstacle.pose[:3, 3]))
    if fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()):
        return 0.0
    return float(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()))


def test_panda_min_distance_equals_the_minimum_over_every_pair(panda):
    obstacles = [
        Obstacle("table", Box((0.6, 1.0, 0.05)), transform(p=[0.75, 0.0, 0.25])),
        Obstacle("post", Cylinder(0.06, 0.8), transform(rotx(0.4), [0.35, 0.35, 0.6])),
        Obstacle("ball", Sphere(0.1), transform(p=[0.2, -0.4, 0.8])),
    ]
    scene = Scene(obstacles, panda)
    brute = BruteForce(panda, obstacles)
    contacts = fcl.CollisionRequest(num_max_contacts=16, enable_contact=True)

    def signed(oa, ob) -> float:
        res = fcl.CollisionResult()
        if fcl.collide(oa, ob, contacts, res):
            return -max(max(c.penetration_depth for c in res.contacts), 1e-9)
        return float(fcl.distance(oa, ob, fcl.DistanceRequest(), fcl.DistanceResult()))

    signs = set()
    for q in panda.limits.sample(np.random.default_rng(13), 30):
        brute.contacts(q)  # places brute's objects at q
        values = {}
        for a, oa in zip(brute.names, brute.objects, strict=True):
            for name, ob in brute.world:
                values[(a, name)] = signed(oa, ob)
        for i, (a, oa) in enumerate(zip(brute.names, brute.objects, strict=True)):
            for b, ob in zip(brute.names[i + 1 :], brute.objects[i + 1 :], strict=True):
                if not panda.allowed(a, b):
                    values[(a, b)] = signed(oa, ob)
        d, pair = scene.min_distance(q)
        best = min(values.values())
        assert d == pytest.approx(best, abs=1e-9)
        assert values[pair] == pytest.approx(best, abs=1e-9)
        signs.add(d < 0)
    assert signs == {True, False}


def test_the_clearance_search_poses_equal_the_broad_phase_poses_bit_for_bit():
    """``poses_one`` (the clearance search's placements) against ``place_one`` (the broad phase),
    on a tree-free DH arm and on a URDF tree (the catalog Panda), at random configurations."""
    rng = np.random.default_rng(5)
    for robot in (load_robot("puma560"), load_robot("panda")):
        scene = Scene([Obstacle("box", Box((0.2, 0.2, 0.2)), transform(np.eye(3), [0.5, 0.0, 0.4]))], robot)
        bp = scene._broad
        for q in rng.uniform(robot.limits.lower, robot.limits.upper, (20, robot.dof)):
            GR, Gp, _ = bp.place_one(q)
            GR, Gp = GR.copy(), Gp.copy()
            R1, p1 = bp.poses_one(q)
            assert np.array_equal(GR, R1) and np.array_equal(Gp, p1)
            # and both are the geometries' FK poses (an independent product in numpy)
            L = robot.link_poses(q)
            for g, geom in enumerate(robot.geometries):
                T = L[geom.link] @ geom.offset
                np.testing.assert_allclose(R1[0, g], T[:3, :3], atol=1e-12)
                np.testing.assert_allclose(p1[0, g], T[:3, 3], atol=1e-12)


def test_scenes_of_one_robot_share_its_mesh_bvhs_and_answer_as_fresh_ones():
    from motionkit.planners import scene as scene_module

    a, b = load_robot("panda"), load_robot("panda")  # two copies of one cached model
    meshes = [g.shape for g in a.geometries if isinstance(g.shape, Mesh)]
    assert meshes and all(g1.shape is g2.shape for g1, g2 in zip(a.geometries, b.geometries, strict=True))
    first = Scene([Obstacle("ball", Sphere(0.15), transform(p=[0.4, 0.0, 0.5]))], a)
    shared = len(scene_module._SHARED_BVH)
    obstacles = [Obstacle("table", Box((0.6, 1.0, 0.05)), transform(p=[0.6, 0.0, 0.3])),
                 Obstacle("post", Cylinder(0.05, 0.8), transform(p=[0.3, 0.3, 0.4]))]
    second = Scene(obstacles, b)
    assert len(scene_module._SHARED_BVH) == shared >= len(meshes)  # no new BVH for the second scene
    Q = a.limits.sample(np.random.default_rng(3), 120)
    first.in_collision_batch(Q)  # poses set through the shared geometry in between
    assert_scene_matches_brute_force(second, obstacles, Q)
