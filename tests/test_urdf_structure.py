"""Continuous joints and a fixed base pose of a user's URDF robot.

Truths: pinocchio's own model of the unmodified URDF (a continuous joint there is JointModelRUB*,
configured by (cos θ, sin θ)); the composition B · FK for a robot whose root sits at B; an
obstacle placed by hand where a link is (or is not) once the base has moved.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yaml
from motionkit.problems.errors import ProblemError
from motionkit.problems.loader import load_problem
from motionkit.robots import load_urdf_robot
from motionkit.robots.spatial import rpy_to_matrix
from motionkit.robots.urdf import wrap_continuous
from motionkit.robots.urdf_loader import NoSrdfWarning

# A base box, a 0.5 m arm on a continuous joint (no <limit>), a 0.4 m arm on a continuous joint
# with a velocity bound, and a revolute wrist.
SPINNER_URDF = """<robot name="spinner">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.04 0.04"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0.05 0 0"/><geometry><sphere radius="0.03"/></geometry></collision></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>
  <joint name="roll" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit effort="3" velocity="2.5"/></joint>
  <joint name="wrist" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>
"""
SPINNER_SRDF = """<robot name="spinner">
  <group name="arm"><chain base_link="base" tip_link="l3"/></group>
  <disable_collisions link1="base" link2="l1" reason="Adjacent"/>
  <disable_collisions link1="l1" link2="l2" reason="Adjacent"/>
  <disable_collisions link1="l2" link2="l3" reason="Adjacent"/>
</robot>
"""


@pytest.fixture
def spinner(tmp_path):
    (tmp_path / "spinner.urdf").write_text(SPINNER_URDF)
    (tmp_path / "spinner.srdf").write_text(SPINNER_SRDF)
    return tmp_path


def _pinocchio_fk(urdf, theta) -> np.ndarray:
    """The tip frame of the unmodified URDF's pinocchio model (continuous joints as cos/sin)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    q = []
    for j, value in zip(range(1, model.njoints), theta, strict=True):
        q += [np.cos(value), np.sin(value)] if model.joints[j].nq == 2 else [value]
    pin.forwardKinematics(model, data, np.array(q))
    fid = model.getFrameId("l3")
    return np.array(pin.updateFramePlacement(model, data, fid).homogeneous)


def test_a_continuous_joint_is_planned_as_revolute_within_pi(spinner):
    arm = load_urdf_robot(spinner / "spinner.urdf", spinner / "spinner.srdf", "arm")
    assert arm.joint_names == ("spin", "roll", "wrist")
    assert arm.continuous_joints == ("spin", "roll")
    np.testing.assert_allclose(arm.limits.lower, [-np.pi, -np.pi, -2.0])
    np.testing.assert_allclose(arm.limits.upper, [np.pi, np.pi, 2.0])
    # No <limit>: unbounded velocity, as pinocchio reads a continuous joint; a given bound is kept.
    assert np.isinf(arm.limits.velocity[0]) and arm.limits.velocity[1] == 2.5
    rng = np.random.default_rng(3)
    for _ in range(20):
        theta = rng.uniform(arm.limits.lower, arm.limits.upper)
        np.testing.assert_allclose(arm.fk(theta), _pinocchio_fk(spinner / "spinner.urdf", theta), atol=1e-12)
        np.testing.assert_allclose(arm.fk_batch(np.tile(theta, (8, 1)))[3], arm.fk(theta), atol=1e-12)


def test_wrapping_keeps_the_angle():
    for value in (4.0, -4.0, 7.5, -10.0, np.pi, -np.pi, 0.3, 3 * np.pi):
        w = wrap_continuous(value)
        assert -np.pi <= w <= np.pi
        assert np.isclose(np.cos(w), np.cos(value)) and np.isclose(np.sin(w), np.sin(value))
    assert wrap_continuous(0.3) == 0.3 and wrap_continuous(np.pi) == np.pi


def _problem(dest, robot: dict, start: dict, goal: dict, obstacles=()) -> str:
    (dest / "scene.yaml").write_text(yaml.safe_dump({"name": "s", "world": {"collision_objects": list(obstacles)}}))
    (dest / "request.yaml").write_text(yaml.safe_dump({
        "group_name": "arm", "allowed_planning_time": 1.0,
        "start_state": {"joint_state": {"name": list(start), "position": list(start.values())}},
        "goal_constraints": [{"joint_constraints": [{"joint_name": k, "position": v} for k, v in goal.items()]}],
    }))
    path = dest / "p.yaml"
    path.write_text(yaml.safe_dump({
        "format_version": 1, "name": "spinner", "kind": "arm_plan", "robot": robot,
        "scene": {"moveit": "scene.yaml"}, "planners": [{"id": "arm.rrt_connect"}], "time_limit": 5.0,
        "arm_plan": {"moveit_request": "request.yaml"}}, sort_keys=False))
    return str(path)


def test_a_moveit_request_beyond_pi_on_a_continuous_joint_is_wrapped(spinner):
    from motionkit.planners.validate import validate_path
    from motionkit.problems.run import solve_problem

    path = _problem(spinner, {"urdf": "spinner.urdf", "srdf": "spinner.srdf"},
                    start={"spin": 4.0, "roll": 0.0, "wrist": 0.0}, goal={"spin": -7.0, "roll": 1.0, "wrist": 0.5})
    lp = load_problem(path)
    np.testing.assert_allclose(lp.problem.start, [4.0 - 2 * np.pi, 0.0, 0.0])
    np.testing.assert_allclose(lp.problem.goal.configurations[0], [-7.0 + 2 * np.pi, 1.0, 0.5])
    notes = " ".join(lp.problem.metadata["moveit_start_adjustments"])
    assert "spin = 4 is a continuous joint" in notes
    (result,) = solve_problem(lp)
    assert result.status.value == "solved", result.message
    assert validate_path(lp.problem.scene, result.solution["path"]).valid


def test_a_base_pose_moves_every_frame_and_shape(spinner):
    B = np.eye(4)
    B[:3, :3] = rpy_to_matrix([0.2, -0.3, 1.1])
    B[:3, 3] = [1.0, -2.0, 0.5]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NoSrdfWarning)
        plain = load_urdf_robot(spinner / "spinner.urdf")
        moved = load_urdf_robot(spinner / "spinner.urdf", base_pose=B)
    rng = np.random.default_rng(5)
    Q = rng.uniform(plain.limits.lower, plain.limits.upper, size=(12, 3))
    for q in Q:
        np.testing.assert_allclose(moved.fk(q), B @ plain.fk(q), atol=1e-12)
        J, Jm = plain.jacobian(q), moved.jacobian(q)
        np.testing.assert_allclose(Jm[:3], B[:3, :3] @ J[:3], atol=1e-12)
        np.testing.assert_allclose(Jm[3:], B[:3, :3] @ J[3:], atol=1e-12)
    # The compiled/batch walk and casadi read the same moved tables.
    np.testing.assert_allclose(moved.link_poses_batch(Q)[:, 1:], B @ plain.link_poses_batch(Q)[:, 1:], atol=1e-12)
    np.testing.assert_allclose(np.array(moved.casadi_fk(Q[0])), B @ plain.fk(Q[0]), atol=1e-12)
    base = [g for g in moved.geometries if g.link == 0]
    assert base and all(np.allclose(g.offset, B @ h.offset) for g, h in
                        zip(base, [g for g in plain.geometries if g.link == 0], strict=True))


def test_a_problem_files_base_pose_places_the_robot_in_the_scene(spinner):
    """A post at the world origin hits the base at identity; with the base 2 m away it is clear."""
    post = {"id": "post", "header": {"frame_id": "world"},
            "primitives": [{"type": "box", "dimensions": [0.1, 0.1, 0.1]}],
            "primitive_poses": [{"position": [0.0, 0.0, 0.0], "orientation": [0, 0, 0, 1]}]}
    start, goal = {"spin": 0.0, "roll": 0.0, "wrist": 0.0}, {"spin": 1.0, "roll": 0.5, "wrist": 0.0}
    robot = {"urdf": "spinner.urdf", "srdf": "spinner.srdf"}
    at_origin = load_problem(_problem(spinner, robot, start, goal, [post])).problem
    assert at_origin.scene.in_collision(at_origin.start)
    moved = {**robot, "base_pose": {"position": [2.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]}}
    away = load_problem(_problem(spinner, moved, start, goal, [post])).problem
    assert not away.scene.in_collision(away.start)
    np.testing.assert_allclose(away.scene.robot.fk(away.start)[:3, 3], at_origin.scene.robot.fk(at_origin.start)[:3, 3]
                               + [2.0, 0.0, 0.0], atol=1e-12)


def test_a_base_pose_goes_with_a_urdf_only(spinner):
    path = spinner / "bad.yaml"
    path.write_text(yaml.safe_dump({
        "format_version": 1, "name": "x", "kind": "arm_plan",
        "robot": {"name": "ur5", "base_pose": {"position": [0, 0, 0], "rpy": [0, 0, 0]}},
        "planners": [{"id": "arm.rrt_connect"}], "arm_plan": {"start": [0] * 6, "goal": [0.1] * 6}}))
    with pytest.raises(ProblemError, match="base_pose only go with 'urdf'"):
        load_problem(str(path))
