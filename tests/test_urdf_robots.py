"""Any URDF + SRDF robot: ``robots.load_urdf_robot`` and ``robot: {urdf: ...}`` problem files.

Truths: the MBM requests' own goal joint order (the planning group as MoveIt reads it); pinocchio's
forward kinematics of the full, unreduced model at the held joint values; hand-written URDFs whose
mimic/prismatic/tree structure is known; the FCL validator re-run on every planned path.
"""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import random_steps, shape_points
from motionkit.problems.errors import ProblemError
from motionkit.problems.loader import load_problem, load_problem_text
from motionkit.robots import load_urdf_robot
from motionkit.robots.srdf import SrdfError
from motionkit.robots.urdf_loader import NoSrdfWarning

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
ROBOTS = SHARED / "robots"
GROUPS = {"panda": "panda_arm", "ur5": "manipulator", "fetch": "arm_with_torso", "baxter": "both_arms"}
needs_shared = pytest.mark.skipif(not (ROBOTS / "fetch" / "fetch.urdf").is_file() or not (SHARED / "mbm").is_dir(),
                                  reason="../shared/robots and ../shared/mbm (the MotionBenchMaker data) are absent")


@pytest.fixture(scope="module")
def mbm(tmp_path_factory):
    """robot -> [(family, index, scene, request)] of the unpacked MBM dev splits."""
    from motionkit.problems.moveit import mbm_problems

    out = {}
    for robot in GROUPS:
        root = tmp_path_factory.mktemp(f"mbm_{robot}")
        out[robot] = mbm_problems(SHARED / "mbm" / f"mbm_{robot}_dev.tar.bz2", extract_to=root, robot=robot)
    return out


def _urdf_of(robot: str) -> tuple[Path, Path]:
    return ROBOTS / robot / f"{robot}.urdf", ROBOTS / robot / f"{robot}.srdf"


@needs_shared
@pytest.mark.parametrize("robot", sorted(GROUPS))
def test_the_srdf_group_is_the_requests_joints_in_order(robot, mbm):
    from motionkit.problems.moveit import load_moveit_request

    urdf, srdf = _urdf_of(robot)
    arm = load_urdf_robot(urdf, srdf, GROUPS[robot])
    req = load_moveit_request(mbm[robot][0][3])
    assert req.group == GROUPS[robot]
    assert list(arm.joint_names) == list(req.goals[0])  # the request lists the group's joints in its order
    assert arm.dof == {"panda": 7, "ur5": 6, "fetch": 8, "baxter": 14}[robot]


@needs_shared
@pytest.mark.parametrize("robot", ["fetch", "baxter"])
def test_held_joints_and_fk_match_pinocchios_full_model(robot):
    """The reduced arm's link and end-effector poses equal the full model's at the held values."""
    import pinocchio as pin

    urdf, srdf = _urdf_of(robot)
    full = pin.buildModelFromUrdf(str(urdf))
    held = {full.names[j]: 0.1 * j for j in range(1, full.njoints)}  # values for every joint; group ones unused
    arm = load_urdf_robot(urdf, srdf, GROUPS[robot], joint_values=held)
    rng = np.random.default_rng(3)
    data = full.createData()
    for _ in range(5):
        q = rng.uniform(arm.limits.lower, arm.limits.upper)
        qf = pin.neutral(full)
        for j in range(1, full.njoints):
            name = full.names[j]
            v = q[arm.joint_names.index(name)] if name in arm.joint_names else held[name]
            qf[full.joints[j].idx_q] = v
        pin.framesForwardKinematics(full, data, qf)
        fid = full.getFrameId(arm.ee_frame)
        assert np.allclose(arm.fk(q), data.oMf[fid].homogeneous, atol=1e-12)
        assert np.allclose(arm.fk_batch(q[None])[0], data.oMf[fid].homogeneous, atol=1e-12)
    assert set(arm.locked_joints) == {full.names[j] for j in range(1, full.njoints)} - set(arm.joint_names)


@needs_shared
def test_baxter_is_a_tree_of_two_arms():
    arm = load_urdf_robot(*_urdf_of("baxter"), "both_arms")
    parent, _, _, _ = arm.joint_tree()
    # left_s0 and right_s0 both hang from the fixed torso (link 0); every other joint from the one before.
    roots = [arm.joint_names[j] for j in range(arm.dof) if parent[j] == 0]
    assert roots == ["left_s0", "right_s0"]
    # Moving a left joint leaves every right-arm link where it was.
    q = arm.home.copy()
    P0 = arm.link_poses(q)
    q[arm.joint_names.index("left_e1")] += 0.7
    P1 = arm.link_poses(q)
    right = [j + 1 for j, n in enumerate(arm.joint_names) if n.startswith("right")]
    assert np.allclose(P0[right], P1[right]) and not np.allclose(P0, P1)


MIMIC_URDF = """<robot name="slider">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0.25 0 0"/>
    <geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.1"/>
    <geometry><cylinder radius="0.02" length="0.2"/></geometry></collision></link>
  <link name="f1"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="f2"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="lift" type="prismatic"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="1" velocity="0.5"/></joint>
  <joint name="finger" type="prismatic"><parent link="l2"/><child link="f1"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.05" effort="1" velocity="1"/></joint>
  <joint name="finger_mimic" type="prismatic"><parent link="l2"/><child link="f2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.1" effort="1" velocity="1"/>
    <mimic joint="finger" multiplier="2" offset="0.01"/></joint>
  <joint name="tool" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0 0 0.25"/></joint>
</robot>
"""

SLIDER_SRDF = """<robot name="slider">
  <group name="arm"><chain base_link="base" tip_link="tip"/></group>
  <group name="hand"><joint name="finger"/></group>
  <group name="loop"><group name="loop"/></group>
  <disable_collisions link1="l2" link2="f1" reason="Adjacent"/>
  <disable_collisions link1="l1" link2="l2" reason="Adjacent"/>
</robot>
"""


def test_a_users_urdf_prismatic_mimic_and_fixed_joints(tmp_path):
    urdf = tmp_path / "slider.urdf"
    urdf.write_text(MIMIC_URDF)
    (tmp_path / "slider.srdf").write_text(SLIDER_SRDF)
    arm = load_urdf_robot(urdf, tmp_path / "slider.srdf", "arm", joint_values={"finger": 0.02})
    assert arm.joint_names == ("j1", "lift") and arm.ee_frame == "tip"
    # The mimic finger follows its driver: 2 * 0.02 + 0.01.
    assert arm.locked_joints == {"finger": 0.02, "finger_mimic": pytest.approx(0.05)}
    # Tip: base z 0.1, l1 rotated by j1 about z, 0.5 out, lifted by `lift`, 0.25 up.
    T = arm.fk(np.array([np.pi / 2, 0.3]))
    assert np.allclose(T[:3, 3], [0.0, 0.5, 0.1 + 0.3 + 0.25], atol=1e-12)
    assert not arm.revolute[1]
    # Finger 2 sits where the mimic rule puts it: -(2 * 0.02 + 0.01) along y of l2.
    g = next(g for g in arm.geometries if arm.geometry_links[g.name] == "f2")
    assert np.allclose((arm.link_poses(np.zeros(2))[g.link] @ g.offset)[:3, 3], [0.5, -0.05, 0.3], atol=1e-12)
    with pytest.raises(SrdfError, match="no planning group 'nope'"):
        load_urdf_robot(urdf, tmp_path / "slider.srdf", "nope")
    with pytest.raises(SrdfError, match="includes itself"):
        load_urdf_robot(urdf, tmp_path / "slider.srdf", "loop")


def test_start_states_differing_in_the_group_share_one_robot_but_held_joints_do_not(tmp_path):
    # MoveIt start states name the group's joints too; only the held ones shape the robot.
    from motionkit.planners.scene import Scene

    urdf = tmp_path / "slider.urdf"
    urdf.write_text(MIMIC_URDF)
    (tmp_path / "slider.srdf").write_text(SLIDER_SRDF)
    srdf = tmp_path / "slider.srdf"
    a = load_urdf_robot(urdf, srdf, "arm", joint_values={"j1": 0.3, "lift": 0.1, "finger": 0.01})
    b = load_urdf_robot(urdf, srdf, "arm", joint_values={"j1": -1.0, "lift": 0.2, "finger": 0.01})
    c = load_urdf_robot(urdf, srdf, "arm", joint_values={"j1": 0.3, "lift": 0.1, "finger": 0.03})
    assert a.geometries is b.geometries  # one model, its meshes loaded once
    assert a.geometries is not c.geometries
    k = [g.name for g in a.geometries].index("f1_0")
    pa, pb, pc = (Scene([], r).geometry_poses(a.home)[k] for r in (a, b, c))
    # Truth: the finger slides along its joint axis by the held value difference (0.02 m).
    assert np.isclose(np.linalg.norm(pc[:3, 3] - pa[:3, 3]), 0.02, atol=1e-12)
    assert np.allclose(pa, pb)


def test_no_srdf_warns_and_allows_only_adjacent_links(tmp_path):
    urdf = tmp_path / "slider.urdf"
    urdf.write_text(MIMIC_URDF.replace('<mimic joint="finger" multiplier="2" offset="0.01"/>', ""))
    with pytest.warns(NoSrdfWarning, match="no SRDF"):
        arm = load_urdf_robot(urdf)
    assert arm.joint_names == ("j1", "lift", "finger", "finger_mimic")  # no group: every movable joint
    links = {frozenset((arm.geometry_links[a], arm.geometry_links[b])) for a, b in map(tuple, arm.allowed_collisions)}
    assert frozenset(("base", "l1")) in links and frozenset(("l1", "l2")) in links
    assert frozenset(("base", "l2")) not in links


def _problem_text(robot: dict, scene: str, request: str, planners=("arm.rrt_connect",)) -> str:
    return yaml.safe_dump({
        "format_version": 1, "name": "p", "kind": "arm_plan", "robot": robot, "scene": {"moveit": scene},
        "planners": [{"id": p} for p in planners], "time_limit": 20.0, "seed": 0,
        "arm_plan": {"moveit_request": request},
    }, sort_keys=False)


def _copy_pair(mbm, robot: str, family: str, i: int, dest: Path) -> tuple[str, str]:
    scene, request = next((s, r) for f, k, s, r in mbm[robot] if f == family and k == i)
    (dest / "scene.yaml").write_text(scene.read_text())
    (dest / "request.yaml").write_text(request.read_text())
    return "scene.yaml", "request.yaml"


@needs_shared
@pytest.mark.parametrize("robot,family,i", [("fetch", "table_pick", 1), ("ur5", "table_pick", 1),
                                            ("panda", "table_pick", 1)])
def test_mbm_robot_problem_files_plan_and_validate(robot, family, i, mbm, tmp_path):
    from motionkit.planners.validate import validate_path
    from motionkit.problems.run import solve_problem

    urdf, srdf = _urdf_of(robot)
    scene, request = _copy_pair(mbm, robot, family, i, tmp_path)
    lp = load_problem_text(_problem_text({"urdf": str(urdf), "srdf": str(srdf)}, scene, request),
                           base_dir=tmp_path, file="p.yaml")
    assert lp.robot.planning_group == GROUPS[robot]
    (result,) = solve_problem(lp)
    assert result.status.value == "solved", result.message
    path = np.asarray(result.solution["path"])
    assert np.allclose(path[0], lp.problem.start)
    assert np.min(np.linalg.norm(lp.problem.goal.configurations - path[-1], axis=1)) < 1e-9
    assert validate_path(lp.problem.scene, path).valid  # FCL, discrete + continuous, held joints baked in


@needs_shared
def test_baxter_both_arms_plan_a_short_motion_in_its_bookshelf(mbm, tmp_path):
    """A 14-joint motion on the tree: start from the request, goal 0.15 rad away on every joint (free)."""
    from motionkit.planners.validate import validate_path
    from motionkit.problems.run import solve_problem

    urdf, srdf = _urdf_of("baxter")
    scene, request = _copy_pair(mbm, "baxter", "bookshelf_tall_both_arms_easy", 1, tmp_path)
    lp = load_problem_text(_problem_text({"urdf": str(urdf), "srdf": str(srdf)}, scene, request),
                           base_dir=tmp_path, file="p.yaml")
    start = lp.problem.start
    rng = np.random.default_rng(0)
    goal = next(g for g in (start + rng.choice([-0.15, 0.15], size=14) for _ in range(50))
                if lp.robot.limits.within(g) and not lp.problem.scene.in_collision(g))
    text = yaml.safe_dump({
        "format_version": 1, "name": "b", "kind": "arm_plan",
        "robot": {"urdf": str(urdf), "srdf": str(srdf), "group": "both_arms"}, "scene": {"moveit": scene},
        "planners": [{"id": "arm.rrt_connect"}], "time_limit": 20.0,
        "arm_plan": {"start": start.tolist(), "goal": goal.tolist()},
    })
    lp2 = load_problem_text(text, base_dir=tmp_path, file="b.yaml")
    (result,) = solve_problem(lp2)
    assert result.status.value == "solved", result.message
    assert validate_path(lp2.problem.scene, np.asarray(result.solution["path"])).valid


@needs_shared
def test_the_catalog_panda_takes_its_fingers_from_an_mbm_request(mbm, tmp_path):
    scene, request = _copy_pair(mbm, "panda", "cage", 1, tmp_path)
    lp = load_problem_text(_problem_text("panda", scene, request), base_dir=tmp_path, file="p.yaml")
    assert lp.robot.locked_joints["panda_finger_joint1"] == pytest.approx(0.065)
    # The cage grasp is free with the request's 0.065 m fingers (it touches the cube at the default 0.04).
    goal = lp.problem.goal.configurations[0]
    assert not lp.problem.scene.in_collision(goal)


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "motionkit"
    if not exe.is_file():
        pytest.skip("the motionkit console script is not installed beside this interpreter")
    return subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def _write_problem(dest: Path, robot: dict, start_names=("j1", "lift")) -> Path:
    (dest / "scene.yaml").write_text(yaml.safe_dump({"name": "s", "world": {"collision_objects": []}}))
    (dest / "request.yaml").write_text(yaml.safe_dump({
        "group_name": "arm", "allowed_planning_time": 1.0,
        "start_state": {"joint_state": {"name": list(start_names), "position": [0.0] * len(start_names)}},
        "goal_constraints": [{"joint_constraints": [{"joint_name": "j1", "position": 1.0},
                                                    {"joint_name": "lift", "position": 0.1}]}],
    }))
    path = dest / "p.yaml"
    path.write_text(_problem_text(robot, "scene.yaml", "request.yaml"))
    return path


@pytest.mark.parametrize("case,field", [
    ("missing_mesh", "robot.urdf"), ("bad_xml", "robot.urdf"), ("no_group", "robot.group"),
    ("missing_joint", "arm_plan.moveit_request.start_state"), ("no_file", "robot.urdf"),
    ("srdf_missing", "robot.srdf"),
])
def test_bad_robots_are_clear_errors_naming_the_field(case, field, tmp_path):
    urdf_text = MIMIC_URDF
    if case == "missing_mesh":
        urdf_text = urdf_text.replace('<sphere radius="0.01"/>', '<mesh filename="package://meshes/nope.stl"/>', 1)
    if case == "bad_xml":
        urdf_text = urdf_text.replace("</robot>", "")
    (tmp_path / "slider.urdf").write_text(urdf_text)
    (tmp_path / "slider.srdf").write_text(SLIDER_SRDF.replace('name="arm"', 'name="other"') if case == "no_group"
                                          else SLIDER_SRDF)
    robot = {"urdf": "nothere.urdf" if case == "no_file" else "slider.urdf",
             "srdf": "gone.srdf" if case == "srdf_missing" else "slider.srdf"}
    path = _write_problem(tmp_path, robot, start_names=("j1",) if case == "missing_joint" else ("j1", "lift"))
    with pytest.raises(ProblemError) as err:
        load_problem(path)
    assert err.value.field == field, str(err.value)
    run = _cli("solve", str(path), cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "p.yaml" in lines[0] and field in lines[0], run.stderr
    assert "Traceback" not in run.stderr


def test_the_robot_part_takes_a_name_or_a_urdf_not_both(tmp_path):
    path = _write_problem(tmp_path, {"name": "panda", "urdf": "slider.urdf"})
    with pytest.raises(ProblemError, match="exactly one of 'name'"):
        load_problem(path)
    path = _write_problem(tmp_path, {"name": "panda", "group": "arm"})
    with pytest.raises(ProblemError, match="only go with 'urdf'"):
        load_problem(path)


def test_a_users_urdf_problem_file_plans(tmp_path):
    from motionkit.problems.run import solve_problem

    (tmp_path / "slider.urdf").write_text(MIMIC_URDF)
    (tmp_path / "slider.srdf").write_text(SLIDER_SRDF)
    path = _write_problem(tmp_path, {"urdf": "slider.urdf", "srdf": "slider.srdf"},
                          start_names=("j1", "lift", "finger"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", NoSrdfWarning)
        lp = load_problem(path)
    assert lp.robot.joint_names == ("j1", "lift")
    assert lp.problem.metadata["held_joints"] == {"finger": 0.0}
    (result,) = solve_problem(lp)
    assert result.status.value == "solved", result.message


def test_a_moveit_pose_constraint_goal_is_planned_through_ik(tmp_path):
    """Position + orientation constraints on the end-effector link become a pose goal; the planned
    path ends where the catalog Panda's FK puts the hand within the constraint's tolerances."""
    from motionkit.problems.run import solve_problem
    from motionkit.robots import load_robot
    from motionkit.robots.spatial import matrix_to_quat

    library = Path(__file__).resolve().parents[1] / "problems" / "library" / "arm" / "moveit"
    req = yaml.safe_load((library / "panda_table_request.yaml").read_text())
    panda = load_robot("panda")
    target = panda.fk(np.array([-0.771, 0.669, -0.064, -1.002, -0.231, 1.515, -0.296]))
    x, y, z = target[:3, 3].tolist()
    req["goal_constraints"] = [{
        "position_constraints": [{
            "header": {"frame_id": "panda_link0"}, "link_name": "panda_hand_tcp",
            "constraint_region": {"primitives": [{"type": 2, "dimensions": [0.004]}],
                                  "primitive_poses": [{"position": [x, y, z], "orientation": [0, 0, 0, 1]}]},
            "weight": 1.0}],
        "orientation_constraints": [{
            "header": {"frame_id": "panda_link0"}, "link_name": "panda_hand_tcp",
            "orientation": matrix_to_quat(target[:3, :3]).tolist(),
            "absolute_x_axis_tolerance": 0.02, "absolute_y_axis_tolerance": 0.01, "absolute_z_axis_tolerance": 0.03,
            "weight": 1.0}],
    }]
    (tmp_path / "request.yaml").write_text(yaml.safe_dump(req))
    (tmp_path / "scene.yaml").write_text((library / "panda_table_scene.yaml").read_text())
    lp = load_problem_text(_problem_text("panda", "scene.yaml", "request.yaml"), base_dir=tmp_path, file="p.yaml")
    goal = lp.problem.goal
    assert goal.position_tolerance_m == pytest.approx(0.004) and goal.orientation_tolerance_rad == pytest.approx(0.01)
    (result,) = solve_problem(lp)
    assert result.status.value == "solved", result.message
    end = panda.fk(np.asarray(result.solution["path"])[-1])
    assert np.linalg.norm(end[:3, 3] - target[:3, 3]) <= 0.004
    cos = (np.trace(end[:3, :3].T @ target[:3, :3]) - 1.0) / 2.0
    assert np.arccos(np.clip(cos, -1.0, 1.0)) <= 0.01 + 1e-9
    # Another link than the end-effector frame is a clear error naming the field.
    req["goal_constraints"][0]["position_constraints"][0]["link_name"] = "panda_link7"
    req["goal_constraints"][0]["orientation_constraints"][0]["link_name"] = "panda_link7"
    (tmp_path / "request.yaml").write_text(yaml.safe_dump(req))
    with pytest.raises(ProblemError) as err:
        load_problem_text(_problem_text("panda", "scene.yaml", "request.yaml"), base_dir=tmp_path, file="p.yaml")
    assert err.value.field.endswith("position_constraints[0].link_name")


@needs_shared
@pytest.mark.parametrize("robot", ["baxter", "fetch"])
def test_the_motion_bound_holds_on_a_tree_and_a_prismatic_torso(robot):
    """No point of any geometry moves more than the validator's bound (whole robot, and each geometry
    against the world), measured by FK on random steps; Baxter's two arms are separate branches."""
    from motionkit.planners.validate import motion_bound

    arm = load_urdf_robot(*_urdf_of(robot), GROUPS[robot])
    bound = motion_bound(arm)
    rng = np.random.default_rng(5)

    def points(q):
        L = arm.link_poses(q)
        out = []
        for g in arm.geometries:
            T = L[g.link] @ g.offset
            out.append(shape_points(g.shape) @ T[:3, :3].T + T[:3, 3])
        return out

    worst = 0.0
    for q, dq in random_steps(rng, rng.uniform(arm.limits.lower, arm.limits.upper, size=(20, arm.dof))):
        A, B = points(q), points(q + dq)
        for i, (a, b) in enumerate(zip(A, B, strict=True)):
            moved = float(np.linalg.norm(b - a, axis=1).max())
            assert moved <= bound.geometry_weights[i] @ np.abs(dq) + 1e-9
            worst = max(worst, moved / bound.displacement(dq))
    assert worst <= 1.0 + 1e-9
    if robot == "baxter":
        left = [j for j, n in enumerate(arm.joint_names) if n.startswith("left")]
        right_geoms = [i for i, g in enumerate(arm.geometries) if arm.geometry_links[g.name].startswith("right")]
        assert not bound.geometry_moves[np.ix_(right_geoms, left)].any()  # a left joint moves no right link


# ---- the sphere checker on the MBM robots (issue 13) ------------------------------------------


def _mbm_problem(mbm, robot: str, family: str, i: int, dest: Path):
    """The MBM pair as a problem file through the loader (as ``motionkit solve`` builds it)."""
    urdf, srdf = _urdf_of(robot)
    scene, request = _copy_pair(mbm, robot, family, i, dest)
    return load_problem_text(_problem_text({"urdf": str(urdf), "srdf": str(srdf)}, scene, request),
                             base_dir=dest, file="p.yaml").problem


def _near_and_uniform(problem, n: int, rng: np.random.Generator) -> np.ndarray:
    lim = problem.robot.limits
    anchors = np.vstack([problem.start, problem.goal.configurations])
    near = anchors[rng.integers(0, len(anchors), n // 2)] + 0.3 * rng.normal(size=(n // 2, problem.dof))
    return np.clip(np.vstack([rng.uniform(lim.lower, lim.upper, (n - n // 2, problem.dof)), near]),
                   lim.lower, lim.upper)


@needs_shared
@pytest.mark.parametrize("robot,family", [("ur5", "cage"), ("ur5", "bookshelf_small"), ("fetch", "bookshelf_small"),
                                          ("fetch", "table_under_pick"), ("baxter", "bookshelf_tall_both_arms_hard")])
def test_the_sphere_checker_never_calls_free_what_fcl_calls_colliding(robot, family, mbm, tmp_path):
    """0 false-free against FCL (world and self, SRDF pairs honoured by both) on 600 configurations
    per scene, half uniform, half near the request's start and goal (bench/sphere_soundness.py runs
    the same on >= 10,000 per robot)."""
    from motionkit.planners.scene import Scene
    from motionkit.planners.spheres import SphereChecker

    problem = _mbm_problem(mbm, robot, family, 1, tmp_path)
    Q = _near_and_uniform(problem, 600, np.random.default_rng(0))
    for scene in (problem.scene, Scene((), robot=problem.robot)):
        fcl = scene.in_collision_batch(Q)
        spheres = SphereChecker(scene, cover="fine").in_collision_batch(Q)
        assert fcl.any() and (~fcl).any()  # both kinds occur: the comparison means something
        assert not (fcl & ~spheres).any(), f"{robot}: {(fcl & ~spheres).sum()} configurations falsely free"


@needs_shared
def test_the_ur5s_near_permanent_neighbours_get_the_tight_cover(tmp_path):
    """The UR5's base and upper arm are about 17 mm apart in every pose, less than the fine cover's
    reach beyond the two meshes: refitted tight, the self test no longer flags nearly every
    configuration (FCL the truth), and the refitted covers still contain their meshes (points
    sampled on every triangle, an independent check of the construction)."""
    from motionkit.planners.scene import Scene
    from motionkit.planners.spheres import SphereChecker, SphereModel, _fit_geometries

    urdf, srdf = _urdf_of("ur5")
    robot = load_urdf_robot(urdf, srdf, GROUPS["ur5"])
    model = SphereModel.for_robot(robot, "fine")
    plain = _fit_geometries(robot, "fine", frozenset())
    names = [g.name for g in robot.geometries]
    refined = {names[i] for i in range(len(names)) if (model.geometry == i).sum() != (plain.geometry == i).sum()}
    assert {"base_link_0", "upper_arm_link_0"} <= refined
    rng = np.random.default_rng(1)
    for i, g in enumerate(robot.geometries):
        if g.name not in refined:
            continue
        V, F = np.asarray(g.shape.vertices), np.asarray(g.shape.faces)
        w = rng.dirichlet(np.ones(3), size=len(F) * 4)
        P = np.einsum("pk,pkd->pd", w, V[np.repeat(F, 4, axis=0)])
        P = P @ np.asarray(g.offset)[:3, :3].T + np.asarray(g.offset)[:3, 3]
        k = model.geometry == i
        d = np.linalg.norm(P[:, None] - model.centre[k][None], axis=2) - model.radius[k]
        assert (d.min(axis=1) <= 0).all(), g.name
    scene = Scene((), robot=robot)
    lim = robot.limits
    Q = rng.uniform(lim.lower, lim.upper, (400, robot.dof))
    fcl = scene.in_collision_batch(Q)
    spheres = SphereChecker(scene, cover="fine").in_collision_batch(Q)
    assert not (fcl & ~spheres).any()
    false_colliding = (spheres & ~fcl).sum() / (~fcl).sum()
    assert false_colliding < 0.3, false_colliding  # 0.9 with the fine cover alone


@needs_shared
@pytest.mark.parametrize("robot,family", [("ur5", "cage"), ("fetch", "bookshelf_small")])
def test_swept_sphere_edges_are_free_for_fcl_all_along(robot, family, mbm, tmp_path):
    """An edge the swept sphere screen clears (each body's spheres grown by its own motion bound, each
    self pair's by their relative motion's) is FCL-free at samples ten times denser (the truth of
    the continuous motion up to 5 mm of displacement)."""
    from motionkit.planners.spheres import SphereChecker
    from motionkit.planners.validate import motion_bound

    problem = _mbm_problem(mbm, robot, family, 1, tmp_path)
    rng = np.random.default_rng(2)
    A = _near_and_uniform(problem, 200, rng)
    lim = problem.robot.limits
    B = np.clip(A + rng.uniform(-0.4, 0.4, A.shape), lim.lower, lim.upper)
    w = motion_bound(problem.robot).weights
    counts = np.maximum(1, np.ceil(np.abs(B - A) @ w / 0.05)).astype(int)
    free = SphereChecker(problem.scene, cover="fine").edges_free(A, B, counts=counts, swept=True)
    assert free.sum() >= 20  # enough cleared edges for the check to mean something
    for a, b, n in zip(A[free], B[free], counts[free], strict=True):
        S = a + np.linspace(0.0, 1.0, 10 * n + 1)[:, None] * (b - a)
        assert not problem.scene.in_collision_batch(S).any()
