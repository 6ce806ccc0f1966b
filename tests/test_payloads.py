"""Typed payloads, one solution key set across kinds, standard figures and the format-1 upgrade."""

from __future__ import annotations

import json

import numpy as np
import pytest
from motionkit.planners import get_planner
from motionkit.planners.payloads import (
    RESULT_FORMAT,
    Figures,
    JointPath,
    MobilePath,
    PolynomialTrajectory,
    SampledTrajectory,
    figures_of,
    upgrade_signature_v1,
    upgrade_solution_v1,
    upgrade_v1,
)
from motionkit.planners.result import Result, Status
from motionkit.planners.trajectory import TrajectoryProblem
from motionkit.robots.limits import JointLimits

TIMED = {"times", "positions", "velocities", "accelerations"}


def _samples(n: int = 4, dof: int = 2) -> SampledTrajectory:
    t = np.linspace(0.0, 1.5, n)
    q = np.outer(t, np.arange(1, dof + 1))
    return SampledTrajectory(t, q, np.gradient(q, t, axis=0), np.zeros_like(q))


def test_timed_outputs_share_one_key_set():
    s = _samples()
    arm = JointPath(np.zeros((2, 2)), ["a", "b"], np.zeros(2), trajectory=s, waypoint_times=np.array([0.0, 1.5]))
    poly = PolynomialTrajectory(s, 0.5, 1.5, np.zeros((2, 2)), None, np.array([0.0, 1.5]), np.zeros((1, 4, 2)))
    assert TIMED <= arm.to_dict().keys() and TIMED <= poly.to_dict().keys()
    for d in (arm.to_dict(), poly.to_dict()):
        assert d["times"] is s.times and d["positions"] is s.positions and d["accelerations"] is s.accelerations
    untimed = JointPath(np.zeros((2, 2)), ["a", "b"], np.zeros(2)).to_dict()
    assert untimed["time_parameterized"] is False and not TIMED & untimed.keys()
    mobile = MobilePath(np.zeros((3, 3)), np.array([0.0, 0.5]), np.zeros((2, 3)), np.ones((1, 2))).to_dict()
    assert mobile.keys() == {"path", "times", "positions", "controls"}
    assert MobilePath(np.zeros((3, 3))).to_dict().keys() == {"path"}
    assert "jerks" not in s.to_dict() and "jerks" in SampledTrajectory(s.times, s.positions, s.velocities,
                                                                      s.accelerations, s.positions).to_dict()


def test_figures_from_the_v2_keys_against_hand_values():
    arm = {"path": np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]]), "waypoint_times": [0.0, 1.0, 2.5]}
    f = figures_of(arm, {}, "rad")
    assert (f.path_length, f.path_length_unit, f.duration_s, f.cost) == (6.0, "rad", 2.5, None)
    base = {"path": [[0.0, 0.0, 0.0], [3.0, 4.0, 3.0]], "times": [1.0, 5.0]}
    f = figures_of(base, {"cost": 2}, "m")
    assert (f.path_length, f.path_length_unit, f.duration_s, f.cost) == (5.0, "m", 4.0, 2.0)  # heading not counted
    f = figures_of({"configurations": np.zeros((3, 6)), "selected": 2,
                    "ranking": [{"index": 2, "cost": 0.5}, {"index": 0, "cost": 0.9}]}, {}, "")
    assert (f.n_solutions, f.cost, f.path_length, f.path_length_unit) == (3.0, 0.5, None, "")
    assert figures_of({}, {}, "rad") == Figures()


def test_result_json_is_format_2_with_its_figures_and_round_trips():
    limits = JointLimits.make([-5.0], [5.0], [1.0], [2.0], [10.0])
    r = get_planner("traj.ruckig").solve(TrajectoryProblem(np.array([[0.0], [1.0]]), limits))
    assert r.status == Status.SOLVED
    d = json.loads(r.to_json())
    assert d["format"] == RESULT_FORMAT == 2
    assert TIMED <= d["solution"].keys() and not {"q", "qd", "qdd", "duration", "period"} & d["solution"].keys()
    t = np.asarray(d["solution"]["times"])
    # the registry's figures: the samples' time span, which ends at the trajectory's duration
    assert d["figures"]["duration_s"] == pytest.approx(t[-1] - t[0]) == pytest.approx(d["solution"]["duration_s"])
    assert d["figures"]["path_length"] is None
    back = Result.from_dict(d)
    assert back.figures == r.figures and back.figures.duration_s == d["figures"]["duration_s"]


def test_mobile_figures_are_metres_over_x_y():
    from motionkit.planners.mobile import MobilePlanProblem, PolygonWorld, box_obstacle
    from motionkit.planners.mobile.registered import mobile_planner
    from motionkit.robots.mobile import differential_drive

    world = PolygonWorld((0, 0, 10, 6), (box_obstacle((5, 3), (1, 2)),))
    prob = MobilePlanProblem(world, (1, 1, 0), (9, 5, 0), differential_drive().footprint)
    r = mobile_planner("mobile.visibility").solve(prob, None, 0, 10.0)
    assert r.solved
    xy = np.asarray(r.solution["path"])[:, :2]
    assert r.figures.path_length_unit == "m"
    assert r.figures.path_length == pytest.approx(np.hypot(*np.diff(xy, axis=0).T).sum())


def test_v1_solution_keys_are_renamed_values_untouched():
    q = [[0.0], [1.0]]
    traj = {"period": 0.1, "times": [0.0, 0.1], "q": q, "qd": q, "qdd": q, "duration": 0.1, "breaks": [0, 0.1]}
    assert upgrade_solution_v1(traj) == {"period_s": 0.1, "times": [0.0, 0.1], "positions": q, "velocities": q,
                                         "accelerations": q, "duration_s": 0.1, "breaks": [0, 0.1]}
    drive = {"path": q, "t": [0.0, 1.0], "states": q, "controls": [[1.0, 0.0]]}
    assert upgrade_solution_v1(drive) == {"path": q, "times": [0.0, 1.0], "positions": q, "controls": [[1.0, 0.0]]}
    trajopt = {"path": q, "times": [0.0, 2.0], "joint_names": ["j"], "goal": [1.0]}
    assert upgrade_solution_v1(trajopt)["waypoint_times"] == [0.0, 2.0] and "times" not in upgrade_solution_v1(trajopt)
    arm = {"path": q, "times": [0.0], "positions": [[0.0]], "velocities": [[0.0]]}
    assert upgrade_solution_v1(arm) == arm  # already the v2 keys
    sig = {"q": [2.0, 0.5, 0.7, 0.0, 1.0], "qd": [1.0] * 5, "ranking.cost": [1.0] * 5}
    assert upgrade_signature_v1(sig) == {"positions": sig["q"], "velocities": sig["qd"],
                                         "ranking.cost": sig["ranking.cost"]}


def test_v1_records_are_read_and_unknown_formats_refused():
    v1 = {"status": "solved", "planner": "mobile.dwa", "solution": {"path": [[0, 0, 0], [0, 2, 1]], "t": [0.0, 3.0],
          "states": [[0, 0, 0], [0, 2, 1]], "controls": [[0.6, 0.3]]}, "stats": {"path_length_m": 2.0}}
    r = Result.from_dict(v1)  # no kind given: format 1's path_length_m says metres
    assert r.solution["times"] == [0.0, 3.0] and "t" not in r.solution
    assert r.figures == Figures(path_length=2.0, path_length_unit="m", duration_s=3.0)
    assert upgrade_v1(v1, "mobile_plan")["format"] == 2 and "format" not in v1  # input left as it was
    with pytest.raises(ValueError, match="format 7"):
        Result.from_dict({**v1, "format": 7})


def test_compare_reads_a_v1_record_file_as_v2(tmp_path):
    from motionkit.problems.compare import read_record

    p = tmp_path / "r.json"
    p.write_text(json.dumps({"status": "solved", "solution": {"times": [0.0, 1.0], "q": [[0.0]] * 2,
                                                              "qd": [[0.0]] * 2}}))
    rec = read_record(p)
    assert rec["format"] == 2 and rec["solution"]["positions"] == [[0.0]] * 2 and rec["figures"]["duration_s"] == 1.0
    p.write_text(json.dumps({"status": "solved", "format": 9}))
    assert read_record(p) is None  # unknown format: recomputed, never misread


def test_regress_reads_a_v1_baseline_with_renamed_signatures(tmp_path):
    from motionkit.problems.regress import BASELINE_FORMAT, read_baseline

    entry = {"status": "solved", "solution_signature": {"q": [2.0, 1.0, 1.0, 1.0, 1.0], "qd": [1.0, 0, 0, 0, 0]}}
    p = tmp_path / "b.json"
    p.write_text(json.dumps({"format": "motionkit-baseline/1", "runs": {"k": entry}}))
    doc = read_baseline(p)
    assert doc["format"] == BASELINE_FORMAT == "motionkit-baseline/2"
    assert doc["runs"]["k"]["solution_signature"] == {"positions": [2.0, 1.0, 1.0, 1.0, 1.0],
                                                      "velocities": [1.0, 0, 0, 0, 0]}


def test_validation_failure_is_where_validate_path_finds_the_first_contact():
    from motionkit.planners.payloads import ValidationFailure
    from motionkit.planners.scene import Obstacle, Scene
    from motionkit.planners.validate import validate_path
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Sphere
    from motionkit.robots.spatial import transform

    robot = load_robot("planar2r", l1=1.0, l2=0.8)
    scene = Scene([Obstacle("ball", Sphere(0.2), transform(p=(0.0, 1.5, 0.0)))], robot=robot)
    path = np.array([[0.0, 0.0], [np.pi, 0.0]])  # the arm sweeps through +y, where the ball is
    v = validate_path(scene, path, continuous=False)
    c = v.details["collision"]
    assert not v.valid and c["stage"] == "discrete" and c["segment"] == 0
    # independent truth: the straight arm along angle a reaches (0, 1.5) at a = π/2, radius 0.2
    assert 0.3 < c["fraction"] * np.pi < np.pi / 2
    assert scene.in_collision(np.asarray(c["configuration"]))
    assert c == ValidationFailure("discrete", 0, c["fraction"], c["configuration"], c["pairs"]).to_dict()
    assert "pair" not in c and all("ball" in p for p in c["pairs"])
