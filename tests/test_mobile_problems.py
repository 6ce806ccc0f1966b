"""The mobile_plan problem kind, the library problems, and the Come Here scenario.

Truths: each library file's own ``expected`` status; the Come Here file describes the same map as the
scenario code (shapely equality); the typed errors name the bad field.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.mobile import come_here as ch
from motionkit.planners.mobile.registered import mobile_planner
from motionkit.problems import errors as E
from motionkit.problems import load_problem, load_problem_text
from shapely.ops import unary_union

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library" / "mobile"
FILES = sorted(LIBRARY.glob("*.yaml"))


def test_library_has_one_problem_per_planner_family():
    ids = {pid for f in FILES for pid, _ in load_problem(f).planners}
    for pid in ("mobile.visibility", "mobile.voronoi", "mobile.potential", "mobile.trapezoidal", "mobile.grid_cells",
                "mobile.quadtree", "mobile.wavefront", "mobile.bug1", "mobile.bug2", "mobile.vfh",
                "mobile.ompl.dubins", "mobile.ompl.reeds_shepp", "mobile.ompl.control", "mobile.casadi_smooth",
                "mobile.dwa"):
        assert pid in ids, pid


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_library_problem_meets_its_expected_status(path):
    if any("ompl" in pid for pid, _ in load_problem(path).planners):
        pytest.importorskip("ompl")
    lp = load_problem(path)
    want = lp.expected.status if lp.expected is not None else "solved"
    for pid, options in lp.planners:
        r = mobile_planner(pid).solve(lp.problem, options, lp.seed, lp.time_limit)
        assert r.status.value == want, (pid, r.message)
        if r.solved:
            assert r.validation.valid and r.validation.min_clearance_m > 0


def test_come_here_file_matches_the_scenario_map():
    lp = load_problem(LIBRARY / "come_here.yaml")
    ref = ch.come_here_problem()
    assert lp.problem.world.bounds == ref.world.bounds
    a, b = unary_union(lp.problem.world.obstacles), unary_union(ref.world.obstacles)
    assert a.symmetric_difference(b).area < 1e-9
    np.testing.assert_allclose(lp.problem.goal, ref.goal)
    np.testing.assert_allclose(lp.problem.start, ref.start)


def test_come_here_runs_end_to_end_and_draws_its_figure(tmp_path):
    out = ch.run_come_here(seed=0)
    assert all(r.solved for r in out.results.values())
    assert out.executed_valid and out.extras["reached"]
    # the robot believes it arrived; the true pose is off by a few cm, consistent with the ellipse
    assert out.arrival_error_m < 4 * out.arrival_sigma_m[0] + 0.02
    assert out.arrival_sigma_m[0] > 0
    png = ch.come_here_figure(out, tmp_path / "come_here.png")
    assert png.exists() and png.stat().st_size > 20_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


BASE = """
format_version: 1
name: t
kind: mobile_plan
planners: [{id: mobile.visibility}]
mobile_plan:
  world: {bounds: [0, 0, 5, 5], obstacles: [OBST]}
  start: START
  goal: [4, 4, 0]
"""


@pytest.mark.parametrize("obst, start, field", [
    ("{box: {center: [2, 2], size: [1, 1]}}", "[1, 1]", "mobile_plan.start"),
    ("{box: {center: [2, 2], size: [1, -1]}}", "[1, 1, 0]", "mobile_plan.world.obstacles[0].box.size"),
    ("{polygon: [[0, 0], [1, 1]]}", "[1, 1, 0]", "mobile_plan.world"),
    ("{disc: {center: [1, 2, 3], radius: 1}}", "[1, 1, 0]", "mobile_plan.world.obstacles[0].disc.center"),
])
def test_bad_sections_raise_typed_errors_naming_the_field(obst, start, field):
    text = BASE.replace("OBST", obst).replace("START", start)
    with pytest.raises(E.ProblemError) as err:
        load_problem_text(text)
    assert err.value.field == field


def test_two_shapes_in_one_obstacle_is_refused():
    text = BASE.replace("OBST", "{box: {center: [2, 2], size: [1, 1]}, disc: {center: [1, 1], radius: 1}}")
    with pytest.raises(E.ProblemError, match="exactly one"):
        load_problem_text(text.replace("START", "[1, 1, 0]"))


def test_scene_boxes_and_cylinders_become_planar_obstacles():
    text = """
format_version: 1
name: t
kind: mobile_plan
scene:
  obstacles:
    - {name: crate, type: box, size: [1.0, 0.5, 0.8], pose: {position: [2, 2, 0.4], rpy: [0, 0, 0.5]}}
    - {name: pillar, type: cylinder, radius: 0.3, length: 2.0, pose: {position: [4, 1, 1.0], rpy: [0, 0, 0]}}
planners: [{id: mobile.visibility}]
mobile_plan:
  world: {bounds: [0, 0, 5, 5]}
  start: [0.5, 0.5, 0]
  goal: [4.5, 4.5, 0]
"""
    lp = load_problem_text(text)
    obs = lp.problem.world.obstacles
    assert len(obs) == 2
    assert obs[0].area == pytest.approx(0.5) and obs[0].centroid.x == pytest.approx(2.0)
    assert obs[1].area == pytest.approx(np.pi * 0.09, rel=0.01)
    r = mobile_planner("mobile.visibility").solve(lp.problem)
    assert r.solved
    tilted = text.replace("rpy: [0, 0, 0.5]", "rpy: [0.3, 0, 0.5]")
    with pytest.raises(E.ProblemError, match="upright"):
        load_problem_text(tilted)
