"""MoveIt import: PlanningScene -> obstacles, MotionPlanRequest -> start and joint goals.

Truths: hand-computed poses of the small scenes written for these tests (tests/data/moveit),
scipy's Rotation for quaternions, raw YAML read independently (yaml.safe_load) for the MBM
data, and PROVENANCE.md's facts about it (280 problems, 7 families x 40, start/goal within
the Panda's limits, which are inclusive).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from motionkit.problems import errors as E
from motionkit.problems.moveit import (
    load_moveit_problem,
    load_moveit_request,
    load_moveit_scene,
    mbm_problems,
)
from motionkit.robots.geometry import Box, Cylinder, Mesh, Sphere
from scipy.spatial.transform import Rotation

DATA = Path(__file__).resolve().parent / "data" / "moveit"
MBM_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "mbm"
PANDA_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))


def _by_name(obstacles):
    return {o.name: o for o in obstacles}


def test_small_scene_obstacles():
    obs = _by_name(load_moveit_scene(DATA / "small_scene.yaml"))
    assert sorted(obs) == ["ball", "can", "shelf/0", "shelf/1", "table", "wedge"]
    table = obs["table"]
    assert isinstance(table.shape, Box) and table.shape.size == (1.0, 0.8, 0.04)
    np.testing.assert_allclose(table.pose[:3, 3], [0.6, 0.0, 0.2])
    np.testing.assert_allclose(table.pose[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    can = obs["can"]
    # SolidPrimitive cylinder dimensions are [height, radius]
    assert isinstance(can.shape, Cylinder) and (can.shape.length, can.shape.radius) == (0.12, 0.03)
    np.testing.assert_allclose(can.pose[:3, 3], [0.5, 0.2, 0.28])
    ball = obs["ball"]
    assert isinstance(ball.shape, Sphere) and ball.shape.radius == 0.05
    np.testing.assert_allclose(ball.pose, [[1, 0, 0, 0.3], [0, 1, 0, -0.3], [0, 0, 1, 0.6], [0, 0, 0, 1]])
    np.testing.assert_allclose(obs["shelf/0"].pose[:3, 3], [0.0, 0.7, 0.3])
    np.testing.assert_allclose(obs["shelf/1"].pose[:3, 3], [0.0, 0.7, 0.6])
    wedge = obs["wedge"]
    assert isinstance(wedge.shape, Mesh) and wedge.shape.faces.shape == (4, 3)
    np.testing.assert_allclose(wedge.pose[:3, 3], [0.2, 0.0, 1.0])


def test_object_pose_and_frames_compose(tmp_path):
    # frame 'shelf_frame' is 1 m above the base; the object's pose turns 90 deg about z and moves
    # 1 m along x; its primitive sits 0.5 m along the object's x -> base (1, 0.5, 1), yaw 90 deg
    scene = {
        "fixed_frame_transforms": [
            {
                "header": {"frame_id": "world"},
                "child_frame_id": "shelf_frame",
                "transform": {"translation": [0, 0, 1], "rotation": [0, 0, 0, 1]},
            },
        ],
        "world": {
            "collision_objects": [
                {
                    "id": "box",
                    "header": {"frame_id": "shelf_frame"},
                    "pose": {
                        "position": [1, 0, 0],
                        "orientation": Rotation.from_euler("z", 90, degrees=True).as_quat().tolist(),
                    },
                    "primitives": [{"type": 1, "dimensions": [0.1, 0.2, 0.3]}],
                    "primitive_poses": [{"position": [0.5, 0, 0], "orientation": [0, 0, 0, 1]}],
                }
            ]
        },
    }
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    (box,) = load_moveit_scene(path)
    np.testing.assert_allclose(box.pose[:3, 3], [1.0, 0.5, 1.0], atol=1e-12)
    np.testing.assert_allclose(
        box.pose[:3, :3], Rotation.from_euler("z", 90, degrees=True).as_matrix(), atol=1e-12
    )


@pytest.mark.parametrize(
    ("edit", "cls", "field"),
    [
        (lambda o: o.update(header={"frame_id": "elsewhere"}), E.ProblemValidationError, "header.frame_id"),
        (lambda o: o.update(planes=[{"coef": [0, 0, 1, 0]}]), E.ProblemValidationError, "planes"),
        (
            lambda o: o["primitive_poses"].append(o["primitive_poses"][0]),
            E.ArrayLengthError,
            "primitive_poses",
        ),
        (lambda o: o.update(operation=1), E.ProblemValidationError, "operation"),
        (
            lambda o: o["primitives"][0].update(dimensions=[0.1, -0.2, 0.3]),
            E.ProblemValidationError,
            "dimensions",
        ),
        (lambda o: o["primitive_poses"][0].update(orientation=[0, 0, 0]), E.ArrayLengthError, "orientation"),
        (lambda o: o.pop("id"), E.MissingFieldError, "collision_objects[0].id"),
    ],
)
def test_scene_defects(tmp_path, edit, cls, field):
    obj = {
        "id": "b",
        "primitives": [{"type": "box", "dimensions": [0.1, 0.2, 0.3]}],
        "primitive_poses": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}],
    }
    edit(obj)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump({"world": {"collision_objects": [obj]}}))
    with pytest.raises(E.ProblemError) as info:
        load_moveit_scene(path)
    assert type(info.value) is cls and field in info.value.field
    assert str(path) in str(info.value)


def test_unrepresentable_world_parts_are_refused(tmp_path):
    path = tmp_path / "scene.yaml"
    attached = {"robot_state": {"attached_collision_objects": [{"link_name": "panda_hand"}]}, "world": {}}
    path.write_text(yaml.safe_dump(attached))
    with pytest.raises(E.ProblemValidationError, match="attached"):
        load_moveit_scene(path)
    path.write_text(yaml.safe_dump({"world": {"octomap": {"octomap": {"id": "OcTree"}}}}))
    with pytest.raises(E.ProblemValidationError, match="octomap"):
        load_moveit_scene(path)


def test_small_request():
    req = load_moveit_request(DATA / "small_request.yaml")
    assert len(req.start) == 9 and req.start["panda_finger_joint1"] == 0.035
    np.testing.assert_allclose(req.start_vector(PANDA_JOINTS), [0, -0.785, 0, -2.356, 0, 1.571, 0.785])
    np.testing.assert_allclose(req.goal_vectors(PANDA_JOINTS), [[0.5, -0.3, 0.1, -2.0, 2.8973, 1.8, 0.3]])
    assert req.goal_tolerances[0]["panda_joint4"] == (0.02, 0.01)
    assert (req.planning_time, req.group, req.planner_id) == (5.0, "panda_arm", "RRTConnectkConfigDefault")


def test_goal_values_beyond_a_bound_are_read_as_the_bound():
    # MoveIt's JointConstraint::configure: a position outside a bounded joint's range becomes the
    # bound; inside the range nothing changes; infinite bounds (continuous joints) change nothing.
    req = load_moveit_request(DATA / "small_request.yaml")  # goal [0.5, -0.3, 0.1, -2.0, 2.8973, 1.8, 0.3]
    lower = np.array([-2.0, -1.0, -2.0, -1.9, -3.0, -np.inf, -2.0])
    upper = np.array([0.4, 1.0, 2.0, 0.0, 3.0, np.inf, 0.25])
    goals, notes = req.joint_goals(PANDA_JOINTS, lower, upper)
    np.testing.assert_array_equal(goals, [[0.4, -0.3, 0.1, -1.9, 2.8973, 1.8, 0.25]])
    assert len(notes) == 3
    assert "panda_joint1 = 0.5 is beyond its maximum bound 0.4" in notes[0]
    assert "panda_joint4 = -2 is beyond its minimum bound -1.9" in notes[1]
    assert "panda_joint7" in notes[2]
    wide = np.full(7, 10.0)
    goals, notes = req.joint_goals(PANDA_JOINTS, -wide, wide)
    np.testing.assert_array_equal(goals, req.goal_vectors(PANDA_JOINTS))
    assert notes == []


def _request(**changes):
    req = yaml.safe_load((DATA / "small_request.yaml").read_text())
    for key, value in changes.items():
        if value is None:
            req.pop(key)
        else:
            req[key] = value
    return req


@pytest.mark.parametrize(
    ("req", "cls", "field"),
    [
        (_request(goal_constraints=None), E.MissingFieldError, "goal_constraints"),
        (_request(goal_constraints=[]), E.ProblemValidationError, "goal_constraints"),
        (
            _request(
                goal_constraints=[{"joint_constraints": [], "position_constraints": [{"link_name": "hand"}]}]
            ),
            E.ProblemValidationError,
            "goal_constraints[0].orientation_constraints",  # a position constraint alone is no pose goal
        ),
        (
            _request(start_state={"joint_state": {"name": ["a", "b"], "position": [0.0]}}),
            E.ArrayLengthError,
            "start_state.joint_state.position",
        ),
        (
            _request(
                goal_constraints=[{"joint_constraints": [{"joint_name": "panda_joint1", "position": "up"}]}]
            ),
            E.FieldTypeError,
            "goal_constraints[0].joint_constraints[0].position",
        ),
    ],
)
def test_request_defects(tmp_path, req, cls, field):
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(req))
    with pytest.raises(E.ProblemError) as info:
        load_moveit_request(path)
    assert type(info.value) is cls and field in info.value.field


def test_request_goal_must_name_the_arm_joints(tmp_path):
    req = load_moveit_request(DATA / "small_request.yaml")
    with pytest.raises(E.MissingFieldError, match="panda_joint8"):
        req.goal_vectors(PANDA_JOINTS + ("panda_joint8",))
    with pytest.raises(E.ProblemValidationError, match="panda_joint7"):
        req.goal_vectors(PANDA_JOINTS[:6])
    with pytest.raises(E.ProblemFileNotFoundError):
        load_moveit_request(tmp_path / "absent.yaml")


def test_problem_file_with_moveit_scene_merges_obstacles():
    import test_problem_files  # noqa: F401 - registers the test-only kind
    from motionkit.problems import load_problem

    lp = load_problem(DATA.parent / "problems" / "reach_moveit.yaml")
    assert [o.name for o in lp.obstacles] == ["wall", "table", "can", "ball", "shelf/0", "shelf/1", "wedge"]
    assert lp.scene.robot is lp.robot and lp.robot.name == "panda"


# ---- the MotionBenchMaker data in ../shared -------------------------------------------------------


@pytest.fixture(scope="module")
def mbm(tmp_path_factory):
    if not (MBM_DIR / "mbm_panda_dev.tar.bz2").is_file():
        pytest.skip(f"MBM data not found at {MBM_DIR} (../shared is absent)")
    return mbm_problems(MBM_DIR, extract_to=tmp_path_factory.mktemp("mbm"))


def test_mbm_index(mbm):
    assert len(mbm) == 280
    families = {f for f, *_ in mbm}
    assert families == {
        "table_pick",
        "table_under_pick",
        "box",
        "bookshelf_small",
        "bookshelf_tall",
        "bookshelf_thin",
        "cage",
    }
    for fam in families:
        assert sorted(i for f, i, *_ in mbm if f == fam) == list(range(1, 41))


# Goals outside the Panda URDF limits (joint 4 upper bound -0.0698 rad, example-robot-data and
# Franka's datasheet): table_pick/31 by 1.8 mrad, table_under_pick/3 by 27 mrad. Every other
# start and goal is within the (inclusive) limits.
MBM_OUTSIDE_LIMITS = {
    ("table_pick", 31, "goal", "panda_joint4"),
    ("table_under_pick", 3, "goal", "panda_joint4"),
}


def test_all_mbm_scenes_and_requests_load(mbm):
    from motionkit.robots.catalog import load_robot

    robot = load_robot("panda")
    outside = set()
    for family, index, scene_path, request_path in mbm:
        where = f"{family}/{index}"
        raw = yaml.load(scene_path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        obstacles = load_moveit_scene(scene_path)
        n_raw = sum(len(o["primitives"]) for o in raw["world"]["collision_objects"])
        assert len(obstacles) == n_raw, where
        assert all(isinstance(o.shape, Box | Cylinder) for o in obstacles), where
        first = raw["world"]["collision_objects"][0]
        pose = first["primitive_poses"][0]
        np.testing.assert_allclose(obstacles[0].pose[:3, 3], pose["position"], err_msg=where)
        np.testing.assert_allclose(
            obstacles[0].pose[:3, :3],
            Rotation.from_quat(pose["orientation"]).as_matrix(),
            atol=1e-9,
            err_msg=where,
        )
        req = load_moveit_request(request_path)
        assert len(req.start) == 9 and req.group == "panda_arm", where
        start = req.start_vector(PANDA_JOINTS)
        goals = req.goal_vectors(PANDA_JOINTS)
        assert goals.shape == (1, 7), where
        for label, q in (("start", start), ("goal", goals[0])):
            outside |= {(family, index, label, robot.joint_names[j]) for j, *_ in robot.limits.violations(q)}
    assert outside == MBM_OUTSIDE_LIMITS


def test_all_mbm_problems_load_as_arm_plan_problems(mbm):
    """All 280 load as arm_plan problems; starts and goals checked for collision in their scenes.

    With example-robot-data's Panda collision meshes (fingers fully open, 0.04 m each), the
    only configurations in contact are cage goals: grasp poses whose finger pads touch the
    target ``Cube1`` (by up to ~1.2 cm). VAMP's sphere model calls them free. Every other
    start and goal is collision-free.
    """
    pytest.importorskip("motionkit.problems.kinds.arm_plan")
    in_contact = []
    for family, index, scene_path, request_path in mbm:
        lp = load_moveit_problem(scene_path, request_path, time_limit=1.0)
        assert lp.kind == "arm_plan" and lp.name == f"{family}/{index:04d}"
        assert len(lp.scene.obstacles) == len(lp.obstacles) > 0
        assert lp.time_limit == 1.0 and lp.robot.name == "panda"
        if index == 1:
            req = load_moveit_request(request_path)
            np.testing.assert_allclose(lp.problem.start, req.start_vector(PANDA_JOINTS))
        for label, q in (("start", lp.problem.start), ("goal", lp.problem.goal.configurations[0])):
            if lp.scene.in_collision(q):
                in_contact.append((family, index, label, lp.scene.contacts(q)))
    for family, index, label, contacts in in_contact:
        assert (family, label) == ("cage", "goal"), (family, index, label, contacts)
        for a, b in contacts:
            assert "finger" in a and b == "Cube1", (index, a, b)
    assert len(in_contact) <= 40
