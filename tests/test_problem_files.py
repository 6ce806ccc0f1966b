"""Problem files: the shared schema, the loader, typed errors for the malformed corpus, solve_problem.

Independent truths: rotations from scipy's ``Rotation`` (not our spatial module), joint
limits of planar2r written in its docstring (±π), hand-placed obstacles on the arm's links.
The corpus table below is the specification: file -> (error class, field path it must name).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.result import Status
from motionkit.problems import errors as E
from motionkit.problems import load_problem, load_problem_text, solve_problem
from motionkit.problems.kinds import check_in_limits, check_vector, get_kind
from motionkit.problems.types import PoseSpec
from scipy.spatial.transform import Rotation

TESTS = Path(__file__).resolve().parent
MALFORMED = TESTS / "malformed"
VALID = TESTS / "data" / "problems" / "reach_valid.yaml"


def _register_test_kind():
    name = "motionkit_tests_testkind"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, MALFORMED / "testkind.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    sys.modules[name].register()


_register_test_kind()

# file stem -> (exception class, substring of the field path the error must name)
CORPUS = {
    "yaml_unclosed_bracket": (E.ProblemSyntaxError, "line 29"),
    "yaml_bad_indent": (E.ProblemSyntaxError, "line"),
    "yaml_duplicate_key": (E.ProblemSyntaxError, "line 26"),
    "yaml_tab_indent": (E.ProblemSyntaxError, "line 28"),
    "not_a_mapping": (E.FieldTypeError, "(top level)"),
    "empty_file": (E.FieldTypeError, "(top level)"),
    "format_version_missing": (E.FormatVersionError, "format_version"),
    "format_version_2": (E.FormatVersionError, "format_version"),
    "format_version_string": (E.FormatVersionError, "format_version"),
    "kind_unknown": (E.UnknownKindError, "kind"),
    "kind_missing": (E.MissingFieldError, "kind"),
    "kind_section_missing": (E.MissingFieldError, "mk_test_reach"),
    "kind_section_not_mapping": (E.FieldTypeError, "mk_test_reach"),
    "unknown_top_level_key": (E.UnknownKeyError, "solver"),
    "unknown_key_obstacle": (E.UnknownKeyError, "scene.obstacles[1].colour"),
    "unknown_key_pose": (E.UnknownKeyError, "scene.obstacles[0].pose.orientation"),
    "unknown_key_section": (E.UnknownKeyError, "mk_test_reach.goal"),
    "name_missing": (E.MissingFieldError, "name"),
    "robot_unknown": (E.UnknownRobotError, "robot"),
    "robot_bad_param": (E.ProblemValidationError, "robot.params"),
    "robot_wrong_type": (E.FieldTypeError, "robot"),
    "planner_unknown": (E.UnknownPlannerIdError, "planners[0].id"),
    "planner_wrong_kind": (E.UnknownPlannerIdError, "planners[1].id"),
    "planner_unknown_option": (E.UnknownOptionError, "planners[0].options.gian"),
    "planner_option_out_of_range": (E.PlannerOptionsError, "planners[0].options.gain"),
    "planner_option_not_a_number": (E.PlannerOptionsError, "planners[0].options.gain"),
    "planners_empty": (E.ArrayLengthError, "planners"),
    "position_two_numbers": (E.ArrayLengthError, "scene.obstacles[0].pose.position"),
    "box_size_four_numbers": (E.ArrayLengthError, "scene.obstacles[0].size"),
    "start_wrong_length": (E.ArrayLengthError, "mk_test_reach.start"),
    "quaternion_three_numbers": (E.ArrayLengthError, "scene.obstacles[1].pose.quaternion"),
    "radius_not_a_number": (E.FieldTypeError, "scene.obstacles[1].radius"),
    "start_value_not_a_number": (E.FieldTypeError, "mk_test_reach.start[1]"),
    "time_limit_quoted": (E.FieldTypeError, "time_limit"),
    "position_nan": (E.FieldTypeError, "scene.obstacles[1].pose.position[1]"),
    "seed_fractional": (E.FieldTypeError, "seed"),
    "quaternion_zero_norm": (E.QuaternionNormError, "scene.obstacles[1].pose.quaternion"),
    "quaternion_zero_norm_section": (E.QuaternionNormError, "mk_test_reach.target.quaternion"),
    "pose_both_orientations": (E.ProblemValidationError, "scene.obstacles[0].pose"),
    "pose_no_orientation": (E.ProblemValidationError, "scene.obstacles[1].pose"),
    "start_outside_limits": (E.JointLimitError, "mk_test_reach.start[1]"),
    "sphere_missing_radius": (E.MissingFieldError, "scene.obstacles[1].radius"),
    "box_with_radius": (E.UnknownKeyError, "scene.obstacles[0].radius"),
    "obstacle_type_unknown": (E.ProblemValidationError, "scene.obstacles[0].type"),
    "obstacle_name_duplicate": (E.ProblemValidationError, "scene.obstacles[1].name"),
    "time_limit_negative": (E.ProblemValidationError, "time_limit"),
    "expected_bad_status": (E.ProblemValidationError, "expected.status"),
    "mesh_file_missing": (E.ProblemFileNotFoundError, "scene.obstacles[3].file"),
    "moveit_file_missing": (E.ProblemFileNotFoundError, "scene.moveit"),
    "moveit_bad_dimensions": (E.ArrayLengthError, "world.collision_objects[0].primitives[0].dimensions"),
    "moveit_zero_quaternion": (
        E.QuaternionNormError,
        "world.collision_objects[1].primitive_poses[0].orientation",
    ),
    "moveit_syntax_error": (E.ProblemSyntaxError, "line 10"),
    "moveit_cone": (E.ProblemValidationError, "world.collision_objects[0].primitives[0].type"),
    "moveit_dimension_text": (E.FieldTypeError, "world.collision_objects[0].primitives[0].dimensions[0]"),
    # real kinds (their modules own the section schema)
    "cspace_start_wrong_length": (E.ArrayLengthError, "cspace.start"),
    "arm_plan_request_missing": (E.ProblemFileNotFoundError, "arm_plan.moveit_request"),
    "arm_plan_moveit_request_bad_goal": (
        E.FieldTypeError,
        "goal_constraints[0].joint_constraints[2].position",
    ),
}
# files not derived from reach_valid.yaml
_NOT_DERIVED = {
    "not_a_mapping",
    "empty_file",
    "kind_section_missing",
    "kind_section_not_mapping",
    "cspace_start_wrong_length",
    "arm_plan_request_missing",
    "arm_plan_moveit_request_bad_goal",
}
# the MoveIt cases name the MoveIt file (where the defect is), not the problem file
_MOVEIT_FILE = {
    "moveit_bad_dimensions": "scene_bad_dimensions.yaml",
    "moveit_zero_quaternion": "scene_zero_quaternion.yaml",
    "moveit_syntax_error": "scene_syntax_error.yaml",
    "moveit_cone": "scene_cone.yaml",
    "moveit_dimension_text": "scene_dimension_text.yaml",
    "arm_plan_moveit_request_bad_goal": "request_bad_goal.yaml",
}


def test_corpus_and_table_agree():
    files = {p.stem for p in MALFORMED.glob("*.yaml")}
    assert files == set(CORPUS), (sorted(files - set(CORPUS)), sorted(set(CORPUS) - files))
    assert len(files) >= 30
    for p in MALFORMED.glob("*.yaml"):
        assert p.read_text().startswith("# defect: "), f"{p.name} must say its defect on line 1"


@pytest.mark.parametrize("stem", sorted(CORPUS))
def test_malformed_file_gives_its_typed_error(stem):
    cls, field = CORPUS[stem]
    path = MALFORMED / f"{stem}.yaml"
    with pytest.raises(E.ProblemError) as info:
        load_problem(path)
    err = info.value
    assert type(err) is cls, f"{stem}: got {type(err).__name__}: {err}"
    assert field in (err.field or ""), f"{stem}: field {err.field!r} does not contain {field!r}"
    text = str(err)
    assert "\n" not in text
    assert (_MOVEIT_FILE.get(stem) or path.name) in text
    assert path.name in text  # a defect in a referenced file also names the problem file
    assert err.file is not None


def test_each_malformed_file_is_the_valid_file_with_one_defect():
    import difflib

    base = [line for line in VALID.read_text().splitlines() if not line.startswith("#")]
    assert load_problem(VALID).name == "reach_valid"
    for stem in sorted(set(CORPUS) - _NOT_DERIVED):
        lines = (MALFORMED / f"{stem}.yaml").read_text().splitlines()[1:]
        changed = [d for d in difflib.ndiff(base, lines) if d[:1] in "+-"]
        assert 1 <= len(changed) <= 4, (stem, changed)


def test_missing_problem_file(tmp_path):
    with pytest.raises(E.ProblemFileNotFoundError) as info:
        load_problem(tmp_path / "absent.yaml")
    assert "absent.yaml" in str(info.value)


def test_unknown_robot_lists_known_robots():
    from motionkit.robots.catalog import list_robots

    with pytest.raises(E.UnknownRobotError) as info:
        load_problem(MALFORMED / "robot_unknown.yaml")
    for name in list_robots():
        assert name in str(info.value)


def test_unknown_key_lists_allowed_keys():
    with pytest.raises(E.UnknownKeyError) as info:
        load_problem(MALFORMED / "unknown_key_pose.yaml")
    assert "position, quaternion, rpy" in str(info.value)


def test_valid_file_loads_with_poses_from_scipy():
    lp = load_problem(VALID)
    assert (lp.kind, lp.seed, lp.time_limit) == ("mk_test_reach", 7, 1.0)
    assert lp.robot.name == "planar2r" and lp.robot.dof == 2
    assert lp.planners == [("mk_test.check_start", {"gain": 2.0})]
    assert lp.expected.status == "solved"
    assert [o.name for o in lp.obstacles] == ["post", "ball", "pipe", "rod"]
    post, ball, pipe, rod = lp.obstacles
    assert post.shape.size == (0.2, 0.2, 0.5)
    np.testing.assert_allclose(
        post.pose[:3, :3], Rotation.from_euler("xyz", [0, 0, 0.3]).as_matrix(), atol=1e-12
    )
    np.testing.assert_allclose(post.pose[:3, 3], [0.0, 1.2, 0.0])
    assert ball.shape.radius == 0.15
    assert (pipe.shape.radius, pipe.shape.length) == (0.05, 1.0)
    np.testing.assert_allclose(rod.pose[:3, :3], Rotation.from_euler("x", np.pi / 2).as_matrix(), atol=1e-12)
    assert lp.scene is not None and len(lp.scene.obstacles) == 4
    np.testing.assert_allclose(lp.problem.start, [0.0, 0.5])
    assert lp.path == VALID


def test_pose_spec_quaternion_normalised_and_rpy_convention():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4) * 3.0
        pose = PoseSpec(position=[1, 2, 3], quaternion=q.tolist())
        np.testing.assert_allclose(np.linalg.norm(pose.quaternion), 1.0)
        np.testing.assert_allclose(pose.to_matrix()[:3, :3], Rotation.from_quat(q).as_matrix(), atol=1e-12)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        T = PoseSpec(position=[0, 0, 0], rpy=rpy.tolist()).to_matrix()
        # rpy = rotations about the fixed x, y, z axes
        np.testing.assert_allclose(T[:3, :3], Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-12)


def test_check_vector_and_limits_are_inclusive():
    from motionkit.robots.catalog import load_robot

    robot = load_robot("planar2r")
    np.testing.assert_allclose(check_in_limits(robot, [np.pi, -np.pi], "x.start"), [np.pi, -np.pi])
    with pytest.raises(E.JointLimitError) as info:
        check_in_limits(robot, [0.0, np.pi + 1e-6], "x.start")
    assert info.value.field == "x.start[1]"
    with pytest.raises(E.ArrayLengthError):
        check_vector([1.0, 2.0, 3.0], 2, "x.goal")
    with pytest.raises(E.FieldTypeError):
        check_vector(["a", 1.0], 2, "x.goal")


def test_unknown_and_unavailable_kinds(monkeypatch):
    from motionkit.problems import kinds

    with pytest.raises(E.UnknownKindError):
        get_kind("no_such_kind")
    monkeypatch.setitem(kinds.KIND_MODULES, "ghost", "ghost_module_that_does_not_exist")
    with pytest.raises(E.ProblemValidationError, match="not available"):
        get_kind("ghost")


def test_load_problem_text_resolves_mesh_relative_to_base_dir(tmp_path):
    # a unit tetrahedron as ASCII STL; scaled by 2 in the file
    facets = [
        ((0, 0, 0), (0, 1, 0), (1, 0, 0)),
        ((0, 0, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 0), (0, 0, 1), (0, 1, 0)),
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    ]
    lines = ["solid t"]
    for tri in facets:
        lines += ["facet normal 0 0 0", "outer loop"] + [f"vertex {x} {y} {z}" for x, y, z in tri]
        lines += ["endloop", "endfacet"]
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "tetra.stl").write_text("\n".join(lines + ["endsolid t"]) + "\n")
    text = VALID.read_text().replace(
        "    - name: rod\n",
        "    - {name: part, type: mesh, file: m/tetra.stl, scale: [2, 2, 2],"
        " pose: {position: [3, 3, 0], rpy: [0, 0, 0]}}\n    - name: rod\n",
    )
    lp = load_problem_text(text, base_dir=tmp_path, file="inline.yaml")
    part = next(o for o in lp.obstacles if o.name == "part")
    assert part.shape.faces.shape == (4, 3)
    np.testing.assert_allclose(part.shape.vertices.max(axis=0), [2.0, 2.0, 2.0])
    with pytest.raises(E.ProblemFileNotFoundError) as info:
        load_problem_text(text, base_dir=tmp_path / "elsewhere", file="inline.yaml")
    assert str(info.value).startswith("inline.yaml: scene.obstacles[3].file")


# ---- solve_problem -------------------------------------------------------------------------------------


def test_solve_valid_problem():
    lp = load_problem(VALID)
    (r,) = solve_problem(lp)
    assert r.status == Status.SOLVED and r.problem == "reach_valid"
    assert r.planner == "mk_test.check_start" and r.params["gain"] == 2.0
    assert r.seed == 7 and r.stats == {"seed_used": 7, "time_limit": 1.0}
    (r,) = solve_problem(lp, seed=3, time_limit=0.5)
    assert r.seed == 3 and r.stats == {"seed_used": 3, "time_limit": 0.5}


def test_solve_detects_an_obstacle_placed_on_the_arm():
    # q = [0, 0.5]: link 1 runs along x from (0, 0) to (1, 0); a sphere at (0.5, 0, 0) sits on it
    text = VALID.read_text().replace(
        "pose: {position: [-1.0, -1.0, 0.0], quaternion: [0, 0, 0, 1]}",
        "pose: {position: [0.5, 0.0, 0.0], quaternion: [0, 0, 0, 1]}",
    )
    lp = load_problem_text(text, base_dir=VALID.parent)
    (r,) = solve_problem(lp)
    assert r.status == Status.FAILED and "collision" in r.message
    assert r.validation.collision_free is False


def test_crashing_planner_becomes_an_error_result():
    text = VALID.read_text().replace("options: {gain: 2.0}", "options: {gain: 2.0, mode: crash}")
    lp = load_problem_text(text, base_dir=VALID.parent)
    (r,) = solve_problem(lp)
    assert r.status == Status.ERROR
    assert r.message == "RuntimeError: planner crashed on purpose"
    assert r.problem == "reach_valid" and r.planner == "mk_test.check_start" and r.seed == 7


def test_solve_with_a_planner_override():
    lp = load_problem(VALID)
    (r,) = solve_problem(lp, planner_id="mk_test.check_start")
    assert r.params["gain"] == 2.0  # the file's options for that planner
    with pytest.raises(E.UnknownPlannerIdError):
        solve_problem(lp, planner_id="no.such.planner")
    with pytest.raises(E.UnknownPlannerIdError, match="does not accept"):
        solve_problem(lp, planner_id="mk_test.other_kind_only")


def test_robot_params_reach_the_catalog():
    # planar2r takes joint limits as parameters: a start inside ±π but outside ±1 rad is refused
    text = VALID.read_text().replace("l1: 1.0, l2: 0.8", "l1: 1.0, l2: 0.8, lower: [-1, -1], upper: [1, 1]")
    lp = load_problem_text(text, base_dir=VALID.parent)
    np.testing.assert_allclose(lp.robot.limits.upper, [1.0, 1.0])
    with pytest.raises(E.JointLimitError) as info:
        load_problem_text(text.replace("start: [0.0, 0.5]", "start: [0.0, 1.5]"), base_dir=VALID.parent)
    assert info.value.field == "mk_test_reach.start[1]" and "[-1, 1]" in str(info.value)
    with pytest.raises(E.ProblemValidationError, match="l1") as info:
        load_problem_text(VALID.read_text().replace("l1: 1.0", "l1: abc"), base_dir=VALID.parent)
    assert info.value.field == "robot.params.l1"
