"""Per-run limits: strict options everywhere, late answers are time-outs, deadlines in long loops,
memory estimates that bound what the planners really allocate, and YAML that cannot explode.

Independent truths: the wall clock (``time.sleep``), ``tracemalloc``'s count of the bytes numpy
really allocates (each estimate must be an upper bound of the measured peak), a direct
recursive count of the nodes of an expanded YAML document, and the file system's size of a
sparse file.
"""

from __future__ import annotations

import math
import time
import tracemalloc
import typing

import numpy as np
import pytest
from motionkit.planners.budget import MEMORY_BUDGET_BYTES, Deadline, MemoryEstimateError, PlannerTimeout
from motionkit.planners.registry import (
    TIME_LIMIT_GRACE_FRACTION,
    TIME_LIMIT_GRACE_S,
    PlannerOptions,
    PlannerSpec,
    list_planners,
)
from motionkit.planners.result import Result, Status, Validation
from motionkit.problems import errors as E
from motionkit.problems.loader import MAX_YAML_BYTES, MAX_YAML_NODES, _expanded_nodes, load_problem, parse_yaml
from pydantic import BaseModel, ValidationError

# ---- strict options ----------------------------------------------------------------------------


def _numeric_fields(model: type[BaseModel]) -> list[tuple[str, type]]:
    """(field, int or float) of every field whose type is a plain or optional int/float."""
    out = []
    for name, f in model.model_fields.items():
        args = typing.get_args(f.annotation) or (f.annotation,)
        core = [a for a in args if a is not type(None)]
        if len(core) == 1 and core[0] in (int, float):
            out.append((name, core[0]))
    return out


@pytest.mark.parametrize("spec", list_planners(), ids=lambda s: s.id)
def test_every_planner_option_is_a_strict_finite_number(spec):
    fields = _numeric_fields(spec.options)
    for name, tp in fields:
        for bad in (True, "1", None if spec.options.model_fields[name].default is not None else "x"):
            if bad is None:
                continue
            with pytest.raises(ValidationError):
                spec.options(**{name: bad})
        if tp is float:
            for bad in (math.nan, math.inf):
                with pytest.raises(ValidationError):
                    spec.options(**{name: bad})
            # an int is a number: 1 for a float option is accepted or refused only by its bounds
            try:
                assert spec.options(**{name: 1}).model_dump()[name] == 1.0
            except ValidationError as exc:
                assert all(e["type"] in ("greater_than", "greater_than_equal", "less_than", "less_than_equal")
                           for e in exc.errors()), exc


def test_options_outside_the_arm_planners_state_bounds_and_descriptions():
    from motionkit.planners.cspace.planner import CSpaceGridOptions
    from motionkit.planners.ik import planners as ik
    from motionkit.planners.mobile import registered as mobile
    from motionkit.planners.trajectory import planners as traj

    classes = [CSpaceGridOptions, ik.NumericIKOptions, ik.NLPIKOptions, ik.PathIKOptions, ik.AnalyticIKOptions,
               traj.ToppraOptions, traj.LSPBOptions, traj.BlendOptions, traj.MinTimeOptions,
               mobile.VoronoiOptions, mobile.GridCellsOptions, mobile.QuadtreeOptions, mobile.BugOptions,
               mobile.WavefrontOptions, mobile.PotentialOptions, mobile.VFHOptions, mobile.OmplGeometricOptions,
               mobile.OmplControlOptions, mobile.SmoothOptions, mobile.VisibilityOptions]
    for cls in classes:
        for name, f in cls.model_fields.items():
            assert f.description, f"{cls.__name__}.{name} has no description"
        for name, _ in _numeric_fields(cls):
            bounded = any(hasattr(m, a) for m in cls.model_fields[name].metadata for a in ("gt", "ge", "lt", "le"))
            assert bounded, f"{cls.__name__}.{name} has no bound"


# ---- time limits ---------------------------------------------------------------------------------


class _NoOptions(PlannerOptions):
    pass


def _sleeper(seconds: float):
    def fn(problem, options, seed, time_limit):
        time.sleep(seconds)
        return Result(status=Status.SOLVED, planner="", validation=Validation(valid=True))

    return fn


def test_an_answer_past_the_time_limit_is_a_timeout():
    spec = PlannerSpec("test.sleeper", ("none",), _NoOptions, _sleeper(0.8))
    late = spec.solve(None, None, 0, time_limit=0.05)
    allowed = 0.05 * (1 + TIME_LIMIT_GRACE_FRACTION) + TIME_LIMIT_GRACE_S
    assert late.solve_time_s >= 0.8
    assert (late.status == Status.TIMEOUT) == (late.solve_time_s > allowed)
    assert late.status == Status.TIMEOUT and "past the time limit of 0.05 s" in late.message
    in_time = spec.solve(None, None, 0, time_limit=2.0)
    assert in_time.status == Status.SOLVED


def test_a_deadline_in_a_loop_ends_the_run_as_timeout():
    def fn(problem, options, seed, time_limit):
        deadline = Deadline(time_limit)
        while True:  # a loop with no other end
            deadline.check("the test loop")

    spec = PlannerSpec("test.loop", ("none",), _NoOptions, fn)
    t0 = time.perf_counter()
    r = spec.solve(None, None, 0, time_limit=0.2)
    assert r.status == Status.TIMEOUT and "the test loop" in r.message
    assert 0.2 <= time.perf_counter() - t0 < 0.2 + TIME_LIMIT_GRACE_S


def test_precheck_refuses_before_the_planner_runs():
    ran = []

    def fn(problem, options, seed, time_limit):
        ran.append(1)
        return Result(status=Status.SOLVED, planner="", validation=Validation(valid=True))

    def precheck(problem, options):
        raise MemoryEstimateError("cells", 3 * MEMORY_BUDGET_BYTES, "a test grid")

    spec = PlannerSpec("test.pre", ("none",), _NoOptions, fn, precheck=precheck)
    with pytest.raises(MemoryEstimateError, match="3 GiB, above the per-run memory budget of 1 GiB"):
        spec.solve(None)
    assert not ran


def test_vfh_and_potential_loops_read_the_deadline():
    from motionkit.planners.mobile.potential import FieldParams, plan_potential
    from motionkit.planners.mobile.vfh import VFHParams, plan_vfh
    from motionkit.planners.mobile.world import PolygonWorld, box_obstacle, grid_from_world

    world = PolygonWorld((0, 0, 10, 10), (box_obstacle((5, 5), (1, 1)),))
    free = world.free_space(0.2)
    expired = Deadline(0.0, start=time.perf_counter() - 1.0)
    with pytest.raises(PlannerTimeout, match="VFH"):
        plan_vfh(world, free, np.array([1.0, 1, 0]), np.array([9.0, 9, 0]), 0.2, VFHParams(), expired)
    grid = grid_from_world(world, 0.1, 0.2)
    with pytest.raises(PlannerTimeout, match="potential"):
        plan_potential(grid, np.array([1.0, 1.0]), np.array([9.0, 9.0]), FieldParams(), 0, expired)
    # without a deadline the same calls plan (the check is the only difference)
    path, _ = plan_potential(grid, np.array([1.0, 1.0]), np.array([9.0, 9.0]), FieldParams(), 0)
    assert path is not None and np.allclose(path[-1], [9.0, 9.0])


# ---- memory estimates are upper bounds of what is allocated --------------------------------------


def _peak_bytes(fn) -> int:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _mobile_problem(bounds=(0, 0, 20, 16)):
    from motionkit.planners.mobile.problem import MobilePlanProblem
    from motionkit.planners.mobile.world import PolygonWorld, box_obstacle, disc_obstacle
    from motionkit.robots.mobile import load_base

    world = PolygonWorld(bounds, (box_obstacle((5, 4), (1, 2), 0.3), disc_obstacle((12, 9), 1.0, 32)))
    base = load_base("differential_drive")
    return MobilePlanProblem(world=world, start=np.array([1.0, 1, 0]), goal=np.array([18.0, 14, 0]),
                             footprint=base.footprint, base=base)


@pytest.mark.parametrize("planner", ["wavefront", "potential"])
def test_raster_estimate_bounds_the_allocation(planner):
    from motionkit.planners.mobile import sizes
    from motionkit.planners.mobile.potential import _fields
    from motionkit.planners.mobile.wavefront import wavefront_distances
    from motionkit.planners.mobile.world import grid_from_world

    problem = _mobile_problem()
    res = 0.02  # 800,000 cells

    def run():
        grid = grid_from_world(problem.world, res, problem.inflation)
        g = grid.cell_of(problem.goal[:2])
        if planner == "wavefront":
            wavefront_distances(grid.occ, (int(g[0]), int(g[1])), 8)
        else:
            _fields(grid, 1.0)
            wavefront_distances(grid.occ, (int(g[0]), int(g[1])), 8)  # its escape

    peak = _peak_bytes(run)
    estimate = sizes.grid_cells(problem, res) * sizes.RASTER_BYTES_PER_CELL
    assert peak <= estimate, (peak, estimate)
    assert peak >= estimate / 20  # an estimate, not a blanket refusal


def test_vfh_estimate_bounds_the_allocation():
    from motionkit.planners.mobile import sizes
    from motionkit.planners.mobile.vfh import VFHParams, cast_rays, polar_histogram, world_segments

    problem = _mobile_problem()
    segs = world_segments(problem.world)
    prm = VFHParams(n_beams=20_000, n_sectors=2_000, sensor_range=30.0)
    angles = np.linspace(0, 2 * np.pi, prm.n_beams, endpoint=False)

    def run():
        r = cast_rays(np.array([8.0, 8.0]), angles, segs, prm.sensor_range)
        polar_histogram(r, angles, prm, 0.3)

    peak = _peak_bytes(run)
    estimate = prm.n_beams * (len(segs) + prm.n_sectors) * sizes.VFH_BYTES_PER_BEAM_ITEM
    assert peak <= estimate, (peak, estimate)


def test_cspace_estimate_bounds_the_allocation():
    from motionkit.planners.cspace.arm_map import compute_cspace_map
    from motionkit.planners.cspace.planner import MAP_BYTES_PER_CELL, PATH_BYTES_PER_CELL_MOVE
    from motionkit.planners.scene import Obstacle
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Sphere

    robot = load_robot("planar2r")
    pose = np.eye(4)
    pose[:3, 3] = (1.4, 0.7, 0.0)
    obstacles = [Obstacle("disc", Sphere(0.25), pose)]
    n = 400
    compute_cspace_map(robot, obstacles, (0, 1), 20)  # compile / import outside the measurement

    def run():
        cmap = compute_cspace_map(robot, obstacles, (0, 1), n)
        cmap.plan(np.array([0.0, 0.0]), np.array([2.5, -1.0]), 8)

    peak = _peak_bytes(run)
    estimate = n**2 * (MAP_BYTES_PER_CELL + 16 + 8 * PATH_BYTES_PER_CELL_MOVE)
    assert peak <= estimate, (peak, estimate)


def test_a_cspace_grid_past_the_budget_is_a_load_error():
    from motionkit.problems.loader import load_problem_text

    src = (
        "format_version: 1\nname: big\nkind: cspace\nrobot: planar3r\n"
        "planners: [{id: cspace.grid, options: {resolution: 1100}}]\ncspace: {joints: [0, 1, 2]}\n"
    )
    with pytest.raises(E.PlannerOptionsError) as info:
        load_problem_text(src, file="big.yaml")
    err = info.value
    assert err.field == "planners[0].options.resolution" and "1100^3" in str(err) and "GiB" in str(err)
    # 1.33e9 cells x (40 + 24) B = 79 GiB: refused; a tenth of the cells per axis is fine
    load_problem_text(src.replace("1100", "110"), file="small.yaml")


# ---- YAML that cannot explode --------------------------------------------------------------------


def _count(value) -> int:
    """Nodes of a constructed YAML value, counted directly (a mapping entry is its key and value)."""
    if isinstance(value, dict):
        return 1 + sum(1 + _count(v) for v in value.values())
    if isinstance(value, list):
        return 1 + sum(_count(v) for v in value)
    return 1


def test_expanded_node_count_matches_a_direct_count():
    import yaml

    text = "a: &a [1, 2, {k: v}]\nb: &b [*a, *a, x]\nc: [*b, *b, *a]\nd: {e: *b}\n"
    node = yaml.compose(text)
    assert _expanded_nodes(node, 10**6) == _count(yaml.safe_load(text))
    assert _expanded_nodes(node, 10) is None


def test_alias_bomb_and_recursive_alias_fail_fast():
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        levels.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    bomb = "\n".join(levels) + "\ndescription: [" + ", ".join(["*a8"] * 10) + "]\n"
    t0 = time.perf_counter()
    with pytest.raises(E.ProblemSyntaxError, match="aliases expand too far"):
        parse_yaml(bomb, "bomb.yaml")
    with pytest.raises(E.ProblemSyntaxError, match="refer to themselves"):
        parse_yaml("description: &d [1, *d]\n", "loop.yaml")
    assert time.perf_counter() - t0 < 1.0
    # a document just under the cap still loads
    ok = "\n".join(levels[:5]) + "\n"
    assert _count(parse_yaml(ok)) < MAX_YAML_NODES


def test_a_huge_file_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "huge.yaml"
    with open(path, "wb") as f:
        f.truncate(MAX_YAML_BYTES + 1)  # sparse: no data is written, or read
    t0 = time.perf_counter()
    with pytest.raises(E.ProblemSyntaxError, match="too large") as info:
        load_problem(path)
    assert time.perf_counter() - t0 < 0.5 and "huge.yaml" in str(info.value)


def test_error_messages_cut_huge_values_before_formatting():
    x: list = [0] * 10
    for _ in range(9):
        x = [x] * 10  # 10^10 leaves, shared: repr() would never finish
    t0 = time.perf_counter()
    text = str(E.FieldTypeError("wrong type", file="f.yaml", field="description", expected="a string", got=x))
    assert time.perf_counter() - t0 < 0.1
    assert len(text) < 200 and text.startswith("f.yaml: description: wrong type")


# ---- the start state of a MoveIt request --------------------------------------------------------


def test_request_joints_outside_the_group_are_kept_and_noted():
    from pathlib import Path

    from motionkit.problems.loader import load_problem_text
    from motionkit.problems.run import solve_problem

    data = Path(__file__).resolve().parent / "data" / "moveit"
    src = (
        "format_version: 1\nname: notes\nkind: arm_plan\nrobot: {name: panda, params: {finger_opening: 0.035}}\n"
        f"scene: {{moveit: {data / 'small_scene.yaml'}}}\nplanners: [{{id: arm.rrt_connect}}]\ntime_limit: 5\n"
        f"arm_plan: {{moveit_request: {data / 'small_request.yaml'}}}\n"
    )
    lp = load_problem_text(src, file="notes.yaml")
    notes = lp.problem.metadata["start_state_notes"]
    assert len(notes) == 2 and "panda_finger_joint1 = 0.035" in notes[0] and "outside the planning group" in notes[0]
    (r,) = solve_problem(lp)
    assert r.stats["start_state_notes"] == notes


def test_path_lists_are_capped_before_their_poses_are_solved():
    from motionkit.problems.loader import load_problem_text

    pose = "{position: [1.2, 0.6, 0.0], rpy: [0, 0, 0]}"
    src = ("format_version: 1\nname: many\nkind: ik\nrobot: planar2r\nplanners: [{id: ik.analytic}]\n"
           "ik: {position_only: true, targets: [" + ", ".join([pose] * 10001) + "]}\n")
    t0 = time.perf_counter()
    with pytest.raises(E.ArrayLengthError) as info:
        load_problem_text(src, file="many.yaml")
    assert info.value.field == "ik.targets" and "at most 10000" in str(info.value)
    assert time.perf_counter() - t0 < 10.0
    lp = load_problem_text(src.replace(", ".join([pose] * 10001), ", ".join([pose] * 3)), file="few.yaml")
    assert lp.problem.targets.shape == (3, 4, 4)


def test_a_long_path_of_poses_stops_at_the_time_limit():
    from motionkit.problems.loader import load_problem_text
    from motionkit.problems.run import solve_problem

    poses = ", ".join(f"{{position: [{1.2 + 0.1 * math.sin(i / 50):.4f}, {0.6 + 0.1 * math.cos(i / 50):.4f}, 0.0], "
                      "rpy: [0, 0, 0]}" for i in range(10000))
    src = ("format_version: 1\nname: long\nkind: ik\nrobot: planar2r\nplanners: [{id: ik.analytic}]\n"
           f"time_limit: 0.2\nik: {{position_only: true, targets: [{poses}]}}\n")
    lp = load_problem_text(src, file="long.yaml")
    t0 = time.perf_counter()
    (r,) = solve_problem(lp)
    assert r.status == Status.TIMEOUT and "path's poses" in r.message
    assert time.perf_counter() - t0 < 0.2 + TIME_LIMIT_GRACE_S


def test_visibility_estimate_bounds_the_allocation():
    from motionkit.planners.mobile import sizes
    from motionkit.planners.mobile.common import free_region
    from motionkit.planners.mobile.problem import MobilePlanProblem
    from motionkit.planners.mobile.visibility import visibility_graph
    from motionkit.planners.mobile.world import PolygonWorld, disc_obstacle

    discs = tuple(disc_obstacle((2.0 + 3 * (k % 5), 2.0 + 3 * (k // 5)), 0.5, 32) for k in range(20))
    problem = MobilePlanProblem(world=PolygonWorld((0, 0, 16, 13), discs), start=np.array([0.5, 0.5, 0]),
                                goal=np.array([15.5, 12.5, 0]), footprint=0.1 * np.array([[-1, -1], [1, -1], [1, 1],
                                                                                          [-1, 1.0]]))
    free = free_region(problem)
    n = sizes.free_vertices(problem)
    peak = _peak_bytes(lambda: visibility_graph(free, problem.start, problem.goal, True))
    exact = 2 + sum(len(r.coords) - 1 for p in getattr(free, "geoms", [free]) for r in [p.exterior, *p.interiors])
    assert exact <= n <= 2.1 * exact + 6  # the quick count is an upper bound, about 2x (closing points)
    assert peak <= exact * (exact - 1) / 2 * sizes.VISIBILITY_BYTES_PER_PAIR, peak
