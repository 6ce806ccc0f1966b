"""The 3-D replay's scene (problems/view*.py): poses against closed-form kinematics, sampling,
mesh and pose payloads, the page's self-containment, and `solve/show --view` on the CLI."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest
from motionkit.planners.result import Result, Status
from motionkit.problems import load_problem, solve_problem
from motionkit.problems.cli import main
from motionkit.problems.view import MeshTable, ViewMotion, ViewRobot, ViewScene, scene_payload
from motionkit.problems.view_page import view_page
from motionkit.problems.view_problem import (
    MAX_FRAMES,
    ViewError,
    mobile_path_frames,
    problem_view,
    resample_by_arc_length,
    se2_poses,
    thin_indices,
)
from motionkit.problems.view_report import representative_runs

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library"


def f32(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype=np.float32)


def poses_of(motion: dict) -> np.ndarray:
    """(F, B, 4, 4) from a motion payload's float32 3x4 rows."""
    rows = f32(motion["poses"]).reshape(motion["frames"], -1, 3, 4)
    last = np.broadcast_to([0.0, 0.0, 0.0, 1.0], (*rows.shape[:2], 1, 4))
    return np.concatenate([rows, last], axis=2)


def page_payloads(html: str) -> list[dict]:
    return [json.loads(m.replace("<\\/", "</")) for m in
            re.findall(r'<script type="application/json" id="[^"]+-data">(.*?)</script>', html, flags=re.S)]


def test_planar_arm_link_poses_match_the_closed_form_kinematics():
    loaded = load_problem(LIBRARY / "arm" / "planar2r_around_disc.yaml")
    l1, l2 = 1.0, 1.0  # planar2r's default links (the file gives no params)
    qa, qb = np.array([0.3, -0.9]), np.array([1.9, 0.4])
    result = Result(Status.SOLVED, "made.up", solution={"path": [qa.tolist(), qb.tolist()]})
    payload = scene_payload(problem_view(loaded, [result]))
    motion = payload["motions"][0]
    assert motion["time_unit"] == "path" and 2 < motion["frames"] <= MAX_FRAMES + 2
    assert [b["name"] for b in payload["robots"][0]["bodies"]] == ["link1", "link2"]
    T = poses_of(motion)
    # the joint angles each frame shows: link 1 is turned by q1, link 2 by q1 + q2, about z
    q1 = np.arctan2(T[:, 0, 1, 0], T[:, 0, 0, 0])
    q2 = np.arctan2(T[:, 1, 1, 0], T[:, 1, 0, 0]) - q1
    q2 = (q2 + np.pi) % (2 * np.pi) - np.pi
    # every frame lies on the straight joint-space segment qa -> qb (what the validator checked)
    s = (q1 - qa[0]) / (qb[0] - qa[0])
    assert s[0] == pytest.approx(0, abs=1e-6) and s[-1] == pytest.approx(1, abs=1e-6)
    np.testing.assert_allclose(q2, qa[1] + s * (qb[1] - qa[1]), atol=1e-5)
    # and the links sit where the textbook planar kinematics puts them
    elbow = l1 * np.column_stack([np.cos(q1), np.sin(q1)])
    tip = elbow + l2 * np.column_stack([np.cos(q1 + q2), np.sin(q1 + q2)])
    np.testing.assert_allclose(T[:, 0, :2, 3], elbow, atol=1e-5)
    np.testing.assert_allclose(T[:, 1, :2, 3], tip, atol=1e-5)
    np.testing.assert_allclose(f32(motion["trace"]).reshape(-1, 3)[:, :2], tip, atol=1e-5)  # the tip's trace


def test_arc_length_resampling_keeps_the_vertices_and_stays_on_the_segments():
    P = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 3.0], [1.0, 3.0], [-1.0, 3.0]])
    s, Q = resample_by_arc_length(P, max_frames=40)
    for p in P:
        assert np.min(np.linalg.norm(Q - p, axis=1)) < 1e-12
    assert np.all(np.diff(s) >= 0) and s[0] == 0 and s[-1] == 1
    # brute force: every sample on one of the polyline's segments, at its arc-length fraction
    total = 6.0
    for si, q in zip(s, Q, strict=True):
        d = si * total
        expect = (np.array([d, 0]) if d <= 1 else np.array([1, d - 1]) if d <= 4 else np.array([1 - (d - 4), 3]))
        np.testing.assert_allclose(q, expect, atol=1e-12)
    assert np.max(np.diff(s)) * total <= total / (40 - len(P) - 1) + 1e-12


def test_thinning_keeps_both_ends():
    assert thin_indices(5).tolist() == [0, 1, 2, 3, 4]
    idx = thin_indices(1001, 160)
    assert idx[0] == 0 and idx[-1] == 1000 and len(idx) <= 160 and np.all(np.diff(idx) > 0)


def test_a_base_turns_the_short_way_round_and_its_footprint_is_placed_by_se2():
    times, P = mobile_path_frames([[0.0, 0.0, 3.0], [1.0, 0.0, -3.0]], footprint_radius=0.3)
    # from 3.0 to -3.0 rad the short turn is 2π - 6 = 0.283 rad through π, never near 0
    assert np.all(np.cos(P[:, 2]) <= np.cos(3.0) + 1e-12)
    assert P[-1, 2] == pytest.approx(2 * np.pi - 3.0) and times[-1] > times[0]
    T = se2_poses([[2.0, 1.0, np.pi / 2]])[0, 0]
    np.testing.assert_allclose(T @ [1.0, 0.0, 0.0, 1.0], [2.0, 2.0, 0.0, 1.0], atol=1e-12)


def test_ik_solutions_are_held_one_per_frame_and_reach_the_target():
    loaded = load_problem(LIBRARY / "ik" / "planar2r_elbow_choice.yaml")
    results = solve_problem(loaded)
    assert results[0].solved
    payload = scene_payload(problem_view(loaded, results))
    motion = payload["motions"][0]
    n = len(results[0].solution["configurations"])
    assert motion["time_unit"] == "solution" and motion["frames"] == n == 2
    np.testing.assert_allclose(f32(motion["times"]), np.arange(n))
    # the problem's target point (1.2, 0.6): every solution's tip is there
    np.testing.assert_allclose(f32(motion["trace"]).reshape(-1, 3)[:, :2], [[1.2, 0.6]] * n, atol=1e-5)
    assert payload["markers"] and np.allclose(np.reshape(payload["markers"][0]["pose"], (3, 4))[:2, 3], [1.2, 0.6])


def test_timed_trajectories_keep_their_times():
    loaded = load_problem(LIBRARY / "arm" / "planar2r_around_disc.yaml")
    t = np.linspace(0.0, 2.5, 1001)
    q = np.column_stack([np.sin(t), np.cos(t)])
    r = Result(Status.SOLVED, "timed", solution={"path": q[[0, -1]].tolist(), "times": t.tolist(),
                                                  "positions": q.tolist()})
    motion = scene_payload(problem_view(loaded, [r]))["motions"][0]
    times = f32(motion["times"])
    assert motion["time_unit"] == "s" and motion["frames"] <= MAX_FRAMES
    assert times[0] == 0 and times[-1] == pytest.approx(2.5)
    assert np.abs(times[:, None] - t[None]).min(axis=1).max() < 1e-6  # samples of the trajectory, not resampled


def test_meshes_are_stored_once_and_decode_to_the_robot_meshes():
    loaded = load_problem(LIBRARY / "arm" / "panda_table_joint_goal.yaml")
    table = MeshTable()
    scene = problem_view(loaded)
    payload = scene_payload(scene, table)
    n = len(table.entries)
    meshes = [g.shape for g in loaded.robot.geometries if hasattr(g.shape, "faces")]
    assert n == len({m.vertices.tobytes() for m in meshes}) >= 8
    m = meshes[0]
    first = next(p["shape"] for b in payload["robots"][0]["bodies"] for p in b["parts"] if p["shape"]["type"] == "mesh")
    entry = table.entries[first["mesh"]]
    np.testing.assert_array_equal(f32(entry["vertices"]).reshape(-1, 3), m.vertices.astype(np.float32))
    np.testing.assert_array_equal(np.frombuffer(base64.b64decode(entry["faces"]), np.uint32).reshape(-1, 3), m.faces)
    scene_payload(scene, table)  # a second scene of the same robot adds nothing
    assert len(table.entries) == n


def test_scene_shapes_are_checked():
    robot = ViewRobot("r", ())
    with pytest.raises(ValueError, match="poses must be"):
        ViewMotion("m", 0, np.zeros(3), np.zeros((2, 1, 4, 4)))
    with pytest.raises(ValueError, match="increasing"):
        ViewMotion("m", 0, np.array([0.0, 2.0, 1.0]), np.zeros((3, 1, 4, 4)))
    with pytest.raises(ValueError, match="bodies"):
        ViewScene("s", robots=(robot,), motions=(ViewMotion("m", 0, np.zeros(1), np.zeros((1, 1, 4, 4))),))


def test_the_page_is_self_contained():
    loaded = load_problem(LIBRARY / "mobile" / "come_here.yaml")
    html = view_page(problem_view(loaded))
    markup = re.sub(r"<script[^>]*>.*?</script>", "", html, flags=re.S)
    assert not re.search(r"""\b(src|href)\s*=""", markup) and "<link" not in markup  # no file is referenced
    scripts = "".join(re.findall(r"<script[^>]*>(.*?)</script>", html, flags=re.S))
    for loader in ("fetch(", "XMLHttpRequest", "import(", "importScripts", "new Image"):
        assert loader not in scripts  # and no script loads one
    assert '"187"' in html  # three.js r187's REVISION, inlined
    payload = page_payloads(html)[0]
    assert payload["camera"] == "top" and payload["region"] == [0.0, 0.0, 12.0, 8.0]
    assert len(payload["obstacles"]) == 9 and [m["label"] for m in payload["motions"]] == ["start", "goal"]
    assert len(html) < 800_000


def test_problems_without_a_robot_have_no_3d_view(tmp_path, capsys):
    path = LIBRARY / "trajectory" / "craig_cubic_example.yaml"
    with pytest.raises(ViewError, match="no robot"):
        problem_view(load_problem(path))
    out = tmp_path / "v.html"
    assert main(["solve", str(path), "--view", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("motionkit: error: --view:") and not out.exists()
    arm = LIBRARY / "arm" / "planar2r_around_disc.yaml"
    assert main(["show", str(arm), "--view", str(tmp_path / "no" / "v.html")]) == 2
    assert "no folder" in capsys.readouterr().err


def test_show_and_solve_write_a_view(tmp_path, capsys):
    path = LIBRARY / "ik" / "planar2r_elbow_choice.yaml"
    assert main(["show", str(path), "--view", str(tmp_path / "show.html")]) == 0
    assert main(["solve", str(path), "--view", str(tmp_path / "solve.html")]) == 0
    assert "view: " in capsys.readouterr().out
    shown = page_payloads((tmp_path / "show.html").read_text())[0]["motions"]
    solved = page_payloads((tmp_path / "solve.html").read_text())[0]["motions"]
    assert [m["label"] for m in shown] == ["start"] and [m["label"] for m in solved] == ["ik.analytic"]


def test_the_report_replays_one_run_per_planner_preferring_a_solved_one():
    def rec(status, planner, path):
        return Result(Status(status), planner, solution={} if path is None else {"path": path}).to_dict()
    records = [rec("failed", "a", [[0, 0], [1, 1]]), rec("solved", "a", [[0, 0], [2, 2]]), rec("error", "b", None),
               rec("solved", "a", [[0, 0], [3, 3]])]
    labels, runs = representative_runs(records, ["a", "a", "b", "a"])
    assert labels == ["a", "b"]
    assert runs[0].solution["path"] == [[0, 0], [2, 2]] and runs[1].status == Status.ERROR
