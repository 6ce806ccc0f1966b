"""compare's resume fingerprints cover every file a problem reads; every run has a memory cap."""

from __future__ import annotations

import json

import pytest
import test_compare_probe as probe
import yaml
from motionkit.problems.compare import Suite, SuiteProblem, cli_main, run_comparison
from motionkit.problems.executor import DEFAULT_MEMORY_LIMIT_MB, load_cached, problem_ref_for, run_fingerprint


def _ik_problem(folder, name, scene_file=None):
    doc = {
        "format_version": 1, "name": name, "kind": "ik",
        "robot": {"name": "planar2r", "params": {"l1": 1.0, "l2": 0.8}},
        "planners": [{"id": "ik.analytic"}, {"id": "ik.analytic", "options": {}}],
        "time_limit": 2, "seed": 0,
        "ik": {"target": {"position": [1.2, 0.6, 0.0], "rpy": [0, 0, 0]}, "position_only": True,
               "current": [1.2, -1.0], "weights": [2.0, 1.0]},
    }
    if scene_file is not None:
        doc["scene"] = {"moveit": scene_file}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _scene(path, x):
    """A MoveIt PlanningScene with one disc-like sphere at (x, 0.89) m."""
    obj = {"id": "disc", "header": {"frame_id": "world"},
           "primitives": [{"type": "sphere", "dimensions": [0.15]}],
           "primitive_poses": [{"position": [x, 0.89, 0.0], "orientation": [0, 0, 0, 1]}]}
    path.write_text(yaml.safe_dump({"world": {"collision_objects": [obj]}}))


def _clearances(comparison, name):
    return sorted(rec["validation"]["min_clearance_m"] for key, rec in comparison.records.items()
                  if key.startswith(name))


def test_editing_a_referenced_scene_recomputes_exactly_the_runs_that_read_it(tmp_path):
    scene = tmp_path / "scene.yaml"
    _scene(scene, 0.45)
    with_scene = _ik_problem(tmp_path, "with_scene", "scene.yaml")
    plain = _ik_problem(tmp_path, "plain")
    suite = Suite(name="fp", problems=[SuiteProblem(path=with_scene), SuiteProblem(path=plain)])
    out = tmp_path / "out"
    first = run_comparison(suite, out, workers=1, progress=False, report=False)
    assert first.computed == 4 and first.reused == 0
    # the loader recorded the scene it read, so the fingerprint covers it
    assert scene.resolve() in [p.resolve() for p in load_cached(problem_ref_for(with_scene)).source_files]
    again = run_comparison(suite, out, workers=1, progress=False, report=False)
    assert again.computed == 0 and again.reused == 4
    before = _clearances(again, "with_scene")
    _scene(scene, -0.9)  # move the obstacle away from the arm; the problem files are untouched
    third = run_comparison(suite, out, workers=1, progress=False, report=False)
    assert third.computed == 2 and third.reused == 2 and third.stale == 2
    recomputed = {key for key, rec in third.records.items() if rec["run"]["fingerprint"]
                  != first.records[key]["run"]["fingerprint"]}
    assert recomputed == {k for k in third.records if k.startswith("with_scene")}
    # and the new records were solved against the edited scene, not a cached copy of the old one
    after = _clearances(third, "with_scene")
    assert all(a > b + 0.1 for a, b in zip(after, before, strict=True))
    assert _clearances(third, "plain") == _clearances(first, "plain")


def test_the_fingerprint_covers_the_motionkit_version_and_every_input():
    base = run_fingerprint("digest", "ik.analytic", None, 0, 2.0, version="1.0")
    assert base == run_fingerprint("digest", "ik.analytic", None, 0, 2.0, version="1.0")
    assert base != run_fingerprint("digest", "ik.analytic", None, 0, 2.0, version="1.1")
    assert base != run_fingerprint("digest2", "ik.analytic", None, 0, 2.0, version="1.0")
    assert base != run_fingerprint("digest", "ik.analytic", {"x": 1}, 0, 2.0, version="1.0")
    assert base != run_fingerprint("digest", "ik.analytic", None, 1, 2.0, version="1.0")


def test_a_urdf_robot_problem_lists_its_urdf_and_srdf_as_inputs():
    from motionkit.problems.executor import library_root, problem_source_files

    loaded = load_cached(problem_ref_for(library_root() / "arm" / "panda_table_moveit.yaml"))
    names = [p.name for p in problem_source_files(loaded)]
    assert names[0] == "panda_table_moveit.yaml"
    assert {"panda_table_scene.yaml", "panda_table_request.yaml", "panda.urdf", "panda.srdf"} <= set(names)


@pytest.fixture()
def probes():
    probe.register()
    yield
    probe.unregister()


def test_compare_caps_every_run_by_default_and_the_batch_goes_on(tmp_path, probes, capsys):
    # 1.5 x the default cap: numpy asks for it in one piece, RLIMIT_AS refuses it at once
    hog_mb = 1.5 * DEFAULT_MEMORY_LIMIT_MB
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.hog", "options": {"mb": hog_mb}},
                                               {"id": "probe.ok"}])
    out = tmp_path / "out"
    rc = cli_main([str(path), "--out", str(out), "--workers", "1", "--quiet",
                   "--import", "test_compare_probe:register"])
    assert rc == 1  # one run ended in error
    records = {r["planner"]: r for r in (json.loads(f.read_text()) for f in (out / "runs").glob("*.json"))}
    hog = records["probe.hog"]
    assert hog["status"] == "error" and "memory limit" in hog["message"], hog["message"]
    assert hog["run"]["memory_limit_mb"] == DEFAULT_MEMORY_LIMIT_MB
    assert records["probe.ok"]["status"] == "solved"
    # --memory-limit 0 lifts the cap (a small hog then runs), and a negative one is bad input
    small = probe.write_problem(tmp_path, "q", [{"id": "probe.hog", "options": {"mb": 50.0}}])
    assert cli_main([str(small), "--out", str(tmp_path / "o2"), "--workers", "1", "--quiet",
                     "--memory-limit", "0", "--import", "test_compare_probe:register"]) == 0
    rec = json.loads(next((tmp_path / "o2" / "runs").glob("*.json")).read_text())
    assert rec["status"] == "solved" and rec["run"]["memory_limit_mb"] is None
    capsys.readouterr()
    assert cli_main([str(small), "--out", str(tmp_path / "o3"), "--memory-limit", "-1"]) == 2
    assert "--memory-limit" in capsys.readouterr().err


def test_runs_per_worker_one_gives_each_run_its_own_process_and_zero_is_bad_input(tmp_path, capsys, probes):
    path = probe.write_problem(tmp_path, "p", [{"id": "probe.ok"}])
    pids = {}
    for n in ("1", None):
        out = tmp_path / f"o{n}"
        extra = ["--runs-per-worker", n] if n else []
        assert cli_main([str(path), "--out", str(out), "--workers", "1", "--repeat", "3", "--quiet",
                         "--import", "test_compare_probe:register", *extra]) == 0
        recs = [json.loads(f.read_text()) for f in (out / "runs").glob("*.json")]
        pids[n] = {r["run"]["process_pid"] for r in recs}
    assert len(pids["1"]) == 3 and len(pids[None]) == 1
    capsys.readouterr()
    assert cli_main([str(path), "--out", str(tmp_path / "bad"), "--runs-per-worker", "0"]) == 2
    assert "--runs-per-worker" in capsys.readouterr().err
