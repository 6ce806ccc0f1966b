"""The continuous check agrees with the exact one, and the catalog UR5 honours its SRDF.

Truths: the exact discrete check itself (``Scene.in_collision_batch``, FCL on the real meshes)
at dense samples of every segment (no point moves more than 0.5 mm between two); the SRDF file
read here with ElementTree. Scenes: MotionBenchMaker table_pick 0001 for the UR5 and the Panda
(read from ../shared/mbm; skipped with the reason when absent).
"""

from __future__ import annotations

import tarfile
import xml.etree.ElementTree as ET
from pathlib import Path

import fcl
import numpy as np
import pytest
from motionkit.planners.clearance import convex_hull
from motionkit.planners.scene import Scene
from motionkit.planners.validate import densify_path, motion_bound, validate_path
from motionkit.robots.catalog import load_robot
from motionkit.robots.geometry import Mesh
from motionkit.robots.urdf import UR5_HOME, UrdfArm, example_robot_data_path, example_robot_data_share

MBM_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "mbm"
SEGMENTS = 100  # per robot


def _mbm_files(tmp_path_factory, robot: str) -> tuple[Path, Path]:
    archive = MBM_DIR / f"mbm_{robot}_dev.tar.bz2"
    if not archive.is_file():
        pytest.skip(f"MBM archive not found at {archive}")
    root = tmp_path_factory.mktemp(f"mbm_{robot}")
    names = [f"problems/table_pick_{robot}/{kind}0001.yaml" for kind in ("scene", "request")]
    with tarfile.open(archive, "r:bz2") as tar:
        for name in names:
            tar.extract(name, root, filter="data")
    return root / names[0], root / names[1]


def _ur5_adjacent_only() -> UrdfArm:
    """The example-robot-data UR5 without its SRDF: only adjacent links allowed, so the forearm is
    checked against wrists 2 and 3 (their hulls overlap often; their meshes rarely touch)."""
    return UrdfArm("ur5_no_srdf", example_robot_data_path("ur_description/urdf/ur5_robot.urdf"),
                   ee_frame="tool0", home=UR5_HOME, package_dirs=[example_robot_data_share()])


def _scene(tmp_path_factory, robot_name: str):
    from motionkit.problems.moveit import load_moveit_request, load_moveit_scene

    scene_file, request_file = _mbm_files(tmp_path_factory, robot_name)
    req = load_moveit_request(request_file)
    if robot_name == "panda":
        robot = load_robot("panda", finger_opening=req.start["panda_finger_joint1"])
    else:
        robot = _ur5_adjacent_only()
    return Scene(load_moveit_scene(scene_file), robot), req.start_vector(robot.joint_names)


def _segments(robot, start, rng, n):
    """Segments of about 0.25 rad per joint from anywhere in the limits (even) or near the start (odd)."""
    lo, hi = robot.limits.lower, robot.limits.upper
    for k in range(n):
        near = np.clip(start + rng.normal(scale=0.6, size=robot.dof), lo, hi)
        q0 = robot.limits.sample(rng, 1)[0] if k % 2 == 0 else near
        yield q0, np.clip(q0 + rng.normal(scale=0.25, size=robot.dof), lo, hi)


@pytest.mark.parametrize("robot_name", ["ur5", "panda"])
def test_continuous_and_exact_checks_agree_on_random_segments(tmp_path_factory, robot_name):
    scene, start = _scene(tmp_path_factory, robot_name)
    robot = scene.robot
    rng = np.random.default_rng(13)
    seen = {"free": 0, "contact": 0}
    for q0, q1 in _segments(robot, start, rng, SEGMENTS):
        v = validate_path(scene, [q0, q1], discrete=False, clearance=False)
        samples, _, frac = densify_path(robot, [q0, q1], 0.0005)
        hits = scene.in_collision_batch(samples)
        contact = v.details.get("collision")
        if hits.any():
            # Never "free" where the exact check finds a contact.
            assert contact is not None, (q0, q1)
        if contact is None:
            seen["free"] += 1
            continue
        seen["contact"] += 1
        f = contact["fraction"]
        q = q0 + f * (q1 - q0)
        # Every contact it reports is one the exact check at that instant confirms...
        assert scene.in_collision(q) or scene.min_distance(q)[0] <= 1e-6, (q0, q1, f, contact["pair"])
        # ...and it is the first: the exact check is free at every dense sample more than 1 mm of
        # motion before it.
        before = frac < f - 0.001 / motion_bound(robot).displacement(q1 - q0)
        assert not hits[before].any(), (q0, q1, f)
    assert seen["free"] >= 10 and seen["contact"] >= 10, seen


def _hulls_overlap(scene, q, a: str, b: str) -> bool:
    poses = scene.geometry_poses(q)
    objs = []
    for name in (a, b):
        i = scene.geometry_names.index(name)
        shape = scene.robot.geometries[i].shape
        assert isinstance(shape, Mesh)
        obj = fcl.CollisionObject(convex_hull(shape)[0])
        obj.setRotation(poses[i][:3, :3])
        obj.setTranslation(poses[i][:3, 3])
        objs.append(obj)
    return bool(fcl.collide(objs[0], objs[1], fcl.CollisionRequest(), fcl.CollisionResult()))


def test_forearm_and_wrist_free_where_only_their_hulls_overlap(tmp_path_factory):
    # The failure of the former hull-based continuous stage: forearm–wrist_2 hulls overlapping at
    # an instant the exact check finds free, reported as a contact at fraction 0.
    scene, start = _scene(tmp_path_factory, "ur5")
    rng = np.random.default_rng(5)
    found = 0
    for q0, q1 in _segments(scene.robot, start, rng, 60):
        if scene.in_collision(q0) or not _hulls_overlap(scene, q0, "forearm_link_0", "wrist_2_link_0"):
            continue
        found += 1
        v = validate_path(scene, [q0, q1], discrete=False, clearance=False)
        c = v.details.get("collision")
        assert c is None or c["fraction"] > 0.0 and scene.in_collision(q0 + c["fraction"] * (q1 - q0))
    assert found >= 3


def test_catalog_ur5_allows_the_pairs_its_srdf_disables():
    srdf = example_robot_data_path("ur_description/srdf/ur5.srdf")
    root = ET.parse(srdf).getroot()
    disabled = {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}
    assert frozenset(("forearm_link", "wrist_2_link")) in disabled
    ur5 = load_robot("ur5")
    for a in ur5.geometries:
        for b in ur5.geometries:
            la, lb = ur5.geometry_links[a.name], ur5.geometry_links[b.name]
            if a.name < b.name and frozenset((la, lb)) in disabled:
                assert ur5.allowed(a.name, b.name), (a.name, b.name)
    assert ur5.allowed("forearm_link_0", "wrist_2_link_0") and ur5.allowed("forearm_link_0", "wrist_3_link_0")
    assert not ur5.allowed("upper_arm_link_0", "wrist_1_link_0")  # not in the SRDF: checked
