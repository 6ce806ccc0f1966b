"""UR5 and Panda (UrdfArm) against pinocchio's own frame placements and an STL read by hand."""

from __future__ import annotations

import struct

import numpy as np
import pinocchio as pin
import pytest
from helpers import numeric_jacobian
from motionkit.robots import Mesh, load_robot
from motionkit.robots.urdf import example_robot_data_path, example_robot_data_share


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request):
    return load_robot(request.param)


def _samples(arm, n, seed):
    return arm.limits.sample(np.random.default_rng(seed), n)


def test_dofs_and_frames():
    ur5, panda = load_robot("ur5"), load_robot("panda")
    assert ur5.dof == 6 and ur5.ee_frame == "tool0"
    assert panda.dof == 7 and panda.ee_frame == "panda_hand_tcp"
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert len(panda.link_names) == 8 and panda.link_names[-1] == "panda_link7"


def test_fk_and_link_poses_equal_pinocchio_placements(arm):
    model = arm.pin_model
    data = model.createData()
    frame_ids = [model.getFrameId(name) if model.existFrame(name) else None for name in arm.link_names]
    for q in _samples(arm, 20, 1):
        pin.framesForwardKinematics(model, data, q)
        assert np.abs(arm.fk(q) - data.oMf[arm.ee_frame_id].homogeneous).max() < 1e-12
        L = arm.link_poses(q)
        for j in range(model.njoints):
            assert np.abs(L[j] - data.oMi[j].homogeneous).max() < 1e-12
            if frame_ids[j] is not None:  # the URDF link frame of the same name
                assert np.abs(L[j] - data.oMf[frame_ids[j]].homogeneous).max() < 1e-12


def test_batch_walk_equals_pinocchio(arm):
    """The numpy tree walk (no pinocchio call) against pinocchio on 200 configurations."""
    Q = _samples(arm, 200, 2)
    F = arm.fk_batch(Q)
    L = arm.link_poses_batch(Q)
    model = arm.pin_model
    data = model.createData()
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, q)
        assert np.abs(F[k] - data.oMf[arm.ee_frame_id].homogeneous).max() < 1e-12
        for j in range(model.njoints):
            assert np.abs(L[k, j] - data.oMi[j].homogeneous).max() < 1e-12


def test_geometry_placements_equal_pinocchio(arm):
    geom = arm._pin_geometry  # pinocchio's own GeometryModel of the same URDF
    gdata = pin.GeometryData(geom)
    data = arm.pin_model.createData()
    q = _samples(arm, 1, 3)[0]
    pin.updateGeometryPlacements(arm.pin_model, data, geom, gdata, q)
    L = arm.link_poses_batch(q[None])[0]
    by_name = {g.name: g for g in arm.geometries}
    assert len(by_name) == len(geom.geometryObjects)
    for gid, go in enumerate(geom.geometryObjects):
        g = by_name[go.name]
        assert np.abs(L[g.link] @ g.offset - gdata.oMg[gid].homogeneous).max() < 1e-12


def test_jacobian_equals_central_differences(arm):
    for q in _samples(arm, 5, 4):
        assert np.abs(arm.jacobian(q) - numeric_jacobian(arm, q)).max() < 1e-6


def test_casadi_fk_equals_numpy(arm):
    f = arm.casadi_fk
    worst = max(np.abs(np.array(f(q)) - arm.fk(q)).max() for q in _samples(arm, 100, 5))
    assert worst < 1e-12


def test_panda_home_matches_full_pinocchio_model():
    """The reduced 7-joint model at home equals the full 9-joint URDF model with fingers at 0.04."""
    panda = load_robot("panda")
    assert np.allclose(panda.home, [0, -0.785, 0, -2.356, 0, 1.571, 0.785])
    assert panda.limits.within(panda.home)
    full = pin.buildModelFromUrdf(example_robot_data_path("panda_description/urdf/panda.urdf"))
    data = full.createData()
    q = np.r_[panda.home, 0.04, 0.04]
    pin.framesForwardKinematics(full, data, q)
    T = data.oMf[full.getFrameId("panda_hand_tcp")].homogeneous
    assert np.abs(panda.fk(panda.home) - T).max() < 1e-12
    # The TCP is 0.1034 m beyond the flange (panda_link8) along the flange z axis (URDF hand joints).
    T8 = data.oMf[full.getFrameId("panda_link8")].homogeneous
    assert np.allclose(T[:3, 3], T8[:3, 3] + 0.1034 * T8[:3, 2], atol=1e-12)


def test_limits_and_sources():
    panda = load_robot("panda")
    assert np.allclose(panda.limits.lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    assert np.allclose(panda.limits.upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    assert np.allclose(panda.limits.acceleration, [15, 7.5, 10, 12.5, 15, 20, 20])
    assert np.allclose(panda.limits.jerk, [7500, 3750, 5000, 6250, 7500, 10000, 10000])
    assert "Franka" in panda.limits.source
    ur5 = load_robot("ur5")
    assert np.allclose(ur5.limits.velocity, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2])
    assert np.all(np.isinf(ur5.limits.acceleration)) and "unknown" in ur5.limits.source


def _read_binary_stl(path: str) -> np.ndarray:
    """Triangles (F, 3, 3) of a binary STL, parsed independently of coal."""
    with open(path, "rb") as fh:
        raw = fh.read()
    (count,) = struct.unpack_from("<I", raw, 80)
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    return np.frombuffer(raw, dtype=rec, count=count, offset=84)["v"].astype(float)


def test_mesh_shape_equals_the_stl_file():
    panda = load_robot("panda")
    g = next(g for g in panda.geometries if g.name == "panda_link1_0")
    assert isinstance(g.shape, Mesh)
    tris = g.shape.vertices[g.shape.faces]
    stl = _read_binary_stl(example_robot_data_path("panda_description/meshes/collision/link1.stl"))
    assert tris.shape == stl.shape
    assert np.abs(np.sort(tris.reshape(-1, 9), axis=0) - np.sort(stl.reshape(-1, 9), axis=0)).max() < 1e-6


def test_allowed_collisions_from_srdf_and_adjacency():
    panda = load_robot("panda")
    assert panda.allowed("panda_link0_0", "panda_link1_0")  # SRDF Adjacent
    assert panda.allowed("panda_link5_0", "panda_link7_0")  # SRDF Default
    assert panda.allowed("panda_hand_0", "panda_leftfinger_0")  # one rigid link once fingers are locked
    assert not panda.allowed("panda_link1_0", "panda_link7_0")  # not listed in the SRDF
    ur5 = load_robot("ur5")
    assert ur5.allowed("upper_arm_link_0", "forearm_link_0")
    assert ur5.allowed("wrist_3_link_0", "ee_link_0")
    assert not ur5.allowed("base_link_0", "forearm_link_0")


def test_home_is_free_of_self_collision(arm):
    """pinocchio/coal self-collision with the arm's allowed-collision set applied."""
    geom = arm._pin_geometry.clone()
    geom.addAllCollisionPairs()
    names = [o.name for o in geom.geometryObjects]
    for k in reversed(range(len(geom.collisionPairs))):
        cp = geom.collisionPairs[k]
        if arm.allowed(names[cp.first], names[cp.second]):
            geom.removeCollisionPair(cp)
    assert len(geom.collisionPairs) > 10
    gdata = pin.GeometryData(geom)
    assert not pin.computeCollisions(arm.pin_model, arm.pin_model.createData(), geom, gdata, arm.home, False)


def test_data_dir_found_without_fixed_paths():
    assert example_robot_data_share().endswith("share")


TOY_URDF = """<?xml version="1.0"?>
<robot name="toy">
  <link name="base"/>
  <link name="l1"><collision><origin xyz="0 0 0.1" rpy="0.1 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry>
  </collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l3"><collision><geometry><cylinder radius="0.02" length="0.2"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0.3 -0.2 0.1"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.3 0" rpy="0 0.5 0"/><axis xyz="0 1 1"/>
    <limit lower="0" upper="0.5" velocity="1" effort="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" velocity="2" effort="1"/></joint>
  <joint name="jt" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.05 0 0.1"/></joint>
</robot>
"""


def test_unaligned_and_prismatic_joints_from_a_written_urdf(tmp_path):
    """Rodrigues and prismatic branches of the numpy walk (absent from UR5/Panda) against pinocchio."""
    from motionkit.robots.urdf import UrdfArm

    path = tmp_path / "toy.urdf"
    path.write_text(TOY_URDF)
    arm = UrdfArm("toy", str(path), ee_frame="tip", home=[0.0, 0.1, 0.0])
    assert [type(g.shape).__name__ for g in arm.geometries] == ["Box", "Sphere", "Cylinder"]
    assert arm.geometries[0].shape.size == pytest.approx((0.1, 0.2, 0.3))
    assert arm.geometries[2].shape.length == pytest.approx(0.2)
    assert arm.allowed("l1_0", "l2_0") and not arm.allowed("l1_0", "l3_0")  # adjacency without SRDF
    assert not arm.revolute[1]
    Q = arm.limits.sample(np.random.default_rng(6), 50)
    F, L = arm.fk_batch(Q), arm.link_poses_batch(Q)
    data = arm.pin_model.createData()
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(arm.pin_model, data, q)
        assert np.abs(F[k] - data.oMf[arm.ee_frame_id].homogeneous).max() < 1e-12
        for j in range(arm.pin_model.njoints):
            assert np.abs(L[k, j] - data.oMi[j].homogeneous).max() < 1e-12
        assert np.abs(np.array(arm.casadi_fk(q)) - F[k]).max() < 1e-12
    for q in Q[:5]:
        assert np.abs(arm.jacobian(q) - numeric_jacobian(arm, q)).max() < 1e-6


def test_bad_urdf_inputs_raise_typed_errors(tmp_path):
    from motionkit.robots.urdf import RobotDataNotFoundError, UnsupportedUrdfError, UrdfArm

    with pytest.raises(RobotDataNotFoundError, match="cannot load URDF"):
        UrdfArm("missing", str(tmp_path / "nope.urdf"), ee_frame="tip", home=[])
    path = tmp_path / "toy.urdf"
    path.write_text(TOY_URDF)
    with pytest.raises(UnsupportedUrdfError, match="end-effector frame 'hand'"):
        UrdfArm("toy", str(path), ee_frame="hand", home=[0, 0, 0])
    with pytest.raises(UnsupportedUrdfError, match="no joint 'j9'"):
        UrdfArm("toy", str(path), ee_frame="tip", home=[0, 0], locked_joints={"j9": 0.0})
    with pytest.raises(ValueError, match="outside the joint limits"):
        UrdfArm("toy", str(path), ee_frame="tip", home=[0.0, 0.9, 0.0])


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_joint_tree_walked_by_hand_gives_pinocchios_link_poses(name):
    from scipy.spatial.transform import Rotation

    robot = load_robot(name)
    parent, placement, axis, prismatic = robot.joint_tree()
    assert parent.shape == (robot.dof,) and placement.shape == (robot.dof, 3, 4)
    np.testing.assert_allclose(np.linalg.norm(axis, axis=1), 1.0, atol=1e-12)
    rng = np.random.default_rng(3)
    for q in robot.limits.sample(rng, 5):
        T = [np.eye(4)]
        for j in range(robot.dof):
            P = np.vstack([placement[j], [0, 0, 0, 1]])
            M = np.eye(4)
            if prismatic[j]:
                M[:3, 3] = q[j] * axis[j]
            else:
                M[:3, :3] = Rotation.from_rotvec(q[j] * axis[j]).as_matrix()
            T.append(T[parent[j]] @ P @ M)
        np.testing.assert_allclose(np.array(T), robot.link_poses(q), atol=1e-12)
