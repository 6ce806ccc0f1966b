"""motionkit regress: baselines catch planted changes; --update blesses them; timing only warns."""

from __future__ import annotations

import json
import re

import pytest
import test_compare_probe as probe
from motionkit.problems.regress import cli_main, solution_hash


@pytest.fixture(scope="module", autouse=True)
def probe_planners():
    probe.register()
    yield
    probe.unregister()


def _problem(folder, weight=1.0, seed=0, jitter=0.01):
    return probe.write_problem(folder, "reach", [
        {"id": "probe.ok", "options": {"weight": weight, "jitter": jitter}}, {"id": "probe.raise"}], seed=seed)


def _regress(path, baseline, *extra):
    return cli_main([path, "--baseline", str(baseline), "--quiet", *extra])


def test_update_writes_a_readable_baseline_and_an_unchanged_run_passes(tmp_path, capsys):
    path = _problem(tmp_path)
    baseline = tmp_path / "baseline.json"
    assert _regress(path, baseline, "--update") == 0
    doc = json.loads(baseline.read_text())
    entry = doc["runs"]["reach | probe.ok | seed 0"]
    assert entry["status"] == "solved" and entry["deterministic"] is True
    assert entry["figures"]["cost"]["rel_tol"] == 1e-6
    # the stored figure is the planner's own: straight line (1, 2) plus seeded jitter
    assert entry["figures"]["path_length"]["value"] == pytest.approx(5 ** 0.5, rel=1e-3)
    assert doc["runs"]["reach | probe.raise | seed 0"]["status"] == "error"
    capsys.readouterr()
    assert _regress(path, baseline) == 0
    assert "2 runs match" in capsys.readouterr().out


def test_a_perturbed_cost_weight_is_caught_and_update_blesses_it(tmp_path, capsys):
    path = _problem(tmp_path)
    baseline = tmp_path / "baseline.json"
    assert _regress(path, baseline, "--update") == 0
    _problem(tmp_path, weight=1.001)  # planted change: 0.1 % on a cost weight
    capsys.readouterr()
    assert _regress(path, baseline) == 1
    out = capsys.readouterr().out
    line = next(line for line in out.splitlines() if line.startswith("CHANGED"))
    assert "reach | probe.ok | seed 0" in line and " cost " in line
    assert "path_length" not in out  # the path did not change, only its cost
    assert _regress(path, baseline, "--update") == 0
    assert "changes blessed" in capsys.readouterr().out
    assert _regress(path, baseline) == 0


def test_a_changed_seed_is_caught(tmp_path, capsys):
    path = _problem(tmp_path)
    baseline = tmp_path / "baseline.json"
    assert _regress(path, baseline, "--update") == 0
    capsys.readouterr()
    # same problem, the planner now draws other random numbers: the baseline's key no longer matches
    assert _regress(path, baseline, "--seed", "7") == 1
    out = capsys.readouterr().out
    assert "MISSING  reach | probe.ok | seed 0" in out  # a change: fails
    assert re.search(r"NEW +reach \| probe.ok \| seed 7", out.split("change(s) beyond tolerance")[0])  # a warning


def test_a_solution_change_within_figure_tolerance_is_caught_by_the_hash(tmp_path, capsys):
    path = _problem(tmp_path, jitter=0.01)
    baseline = tmp_path / "baseline.json"
    assert _regress(path, baseline, "--update") == 0
    doc = json.loads(baseline.read_text())
    # loosen the figures so that only the hash can see the change
    for fig in doc["runs"]["reach | probe.ok | seed 0"]["figures"].values():
        fig["rel_tol"] = 0.5
    baseline.write_text(json.dumps(doc))
    _problem(tmp_path, jitter=0.02)
    capsys.readouterr()
    assert _regress(path, baseline) == 1
    out = capsys.readouterr().out
    assert "solution_hash" in out and " cost " not in out


def test_timing_against_the_reference_operation_only_warns(tmp_path, capsys):
    path = probe.write_problem(tmp_path, "slow", [{"id": "probe.ok", "options": {"sleep_s": 0.2}}])
    baseline = tmp_path / "baseline.json"
    assert _regress(path, baseline, "--update") == 0
    doc = json.loads(baseline.read_text())
    doc["runs"]["slow | probe.ok | seed 0"]["time_ratio"] /= 10.0  # pretend it used to be 10x faster
    baseline.write_text(json.dumps(doc))
    capsys.readouterr()
    assert _regress(path, baseline) == 0
    out = capsys.readouterr().out
    assert "warnings (not failures)" in out and "SLOWER" in out


def test_missing_baseline_is_bad_input(tmp_path, capsys):
    path = _problem(tmp_path)
    assert _regress(path, tmp_path / "none.json") == 2
    assert "--update" in capsys.readouterr().err


def test_solution_hash_rounds_numbers():
    a = {"path": [[0.0, 1.0], [0.5, 2.0000000001]]}
    b = {"path": [[-0.0, 1.0], [0.5, 2.0]]}
    c = {"path": [[0.0, 1.0], [0.5, 2.00001]]}
    assert solution_hash(a) == solution_hash(b) != solution_hash(c)


def test_statuses_seen_while_blessing_are_accepted_and_others_are_not():
    from motionkit.problems.compare import Suite
    from motionkit.problems.regress import Observation, compare_to_baseline, make_baseline

    def obs(status, length, h):
        return {"k": Observation(key="k", problem="p", planner="rrt", planner_id="rrt", seed=0, status=status,
                                 figures={"path_length": length, "cost": None, "duration_s": None,
                                          "n_solutions": None}, solution_hash=h, solve_time_s=0.01)}

    # three blessing passes: a flaky planner solved twice (different paths) and timed out once
    passes = [obs("solved", 11.0, "b"), obs("timeout", None, "c")]
    doc = make_baseline(Suite(name="s"), obs("solved", 10.0, "a"), passes, reference_s=0.005)
    entry = doc["runs"]["k"]
    assert entry["deterministic"] is False and entry["solution_hash"] is None
    assert entry["also_seen"] == ["timeout"]
    assert entry["figures"]["path_length"]["rel_tol"] == pytest.approx(0.3)  # 3 x the 10 % spread seen
    assert compare_to_baseline(doc, obs("timeout", None, "d"), 0.005).ok
    assert compare_to_baseline(doc, obs("solved", 12.5, "e"), 0.005).ok
    worse = compare_to_baseline(doc, obs("solved", 13.5, "e"), 0.005)
    assert [(c.kind, c.figure) for c in worse.changes] == [("CHANGED", "path_length")]
    failed = compare_to_baseline(doc, obs("failed", None, "f"), 0.005)
    assert ("CHANGED", "status") in [(c.kind, c.figure) for c in failed.changes]


def test_a_volatile_planner_is_held_loosely(tmp_path, capsys):
    path = probe.write_problem(tmp_path, "reach", [{"id": "probe.ok"}])
    suite = tmp_path / "suite.yaml"
    suite.write_text(f"name: vol\nproblems: [{path}]\nvolatile: [probe.ok]\n")
    baseline = tmp_path / "baseline.json"
    assert cli_main([str(suite), "--baseline", str(baseline), "--update", "--quiet"]) == 0
    entry = json.loads(baseline.read_text())["runs"]["reach | probe.ok | seed 0"]
    assert entry["volatile"] is True and entry["solution_hash"] is None
    assert entry["figures"]["cost"]["rel_tol"] == 0.25
    probe.write_problem(tmp_path, "reach", [{"id": "probe.ok", "options": {"weight": 1.1}}])  # +10 %: within 25 %
    capsys.readouterr()
    assert cli_main([str(suite), "--baseline", str(baseline), "--quiet"]) == 0
    probe.write_problem(tmp_path, "reach", [{"id": "probe.ok", "options": {"weight": 1.5}}])  # +50 %: caught
    assert cli_main([str(suite), "--baseline", str(baseline), "--quiet"]) == 1
    assert "CHANGED  reach | probe.ok | seed 0  cost" in capsys.readouterr().out


def test_rounding_noise_is_not_a_change_but_a_real_difference_is():
    from motionkit.problems.regress import signature_difference, solution_signature

    base = {"path": [[0.0, 0.1234565], [1.0, 2.0]], "selected": 1}
    noise = {"path": [[0.0, 0.1234565 + 2e-12], [1.0, 2.0]], "selected": 1}  # crosses the 1e-6 rounding edge
    moved = {"path": [[0.0, 0.1235], [1.0, 2.0]], "selected": 1}
    other = {"path": [[0.0, 0.1234565], [1.0, 2.0]], "selected": 0}
    assert solution_hash(base) != solution_hash(noise)
    assert signature_difference(solution_signature(base), solution_signature(noise)) is None
    assert signature_difference(solution_signature(base), solution_signature(moved)).startswith("path ")
    assert signature_difference(solution_signature(base), solution_signature(other)).startswith("selected ")
    sig = solution_signature(base)["path"]
    assert sig == pytest.approx([4, (0.1234565 + 3.0) / 4, ((0.1234565**2 + 1 + 4) / 4) ** 0.5, 0.0, 2.0])


def test_a_run_that_now_hits_its_time_limit_only_warns(tmp_path, capsys):
    path = probe.write_problem(tmp_path, "slowish", [{"id": "probe.ok"}], time_limit=0.3,
                               expected={"status": "solved"})
    baseline = tmp_path / "baseline.json"
    assert _regress(path, baseline, "--update", "--grace", "0.1") == 0
    probe.write_problem(tmp_path, "slowish", [{"id": "probe.ok", "options": {"sleep_s": 5.0}}], time_limit=0.3,
                        expected={"status": "solved"})
    capsys.readouterr()
    assert _regress(path, baseline, "--grace", "0.1") == 0
    out = capsys.readouterr().out
    assert re.search(r"TIMEOUT +slowish \| probe.ok \| seed 0 +status +solved +timeout", out)


def test_regress_catches_a_perturbed_cost_weight_in_a_library_problem(tmp_path, capsys):
    from motionkit.problems.executor import library_root

    source = (library_root() / "ik" / "planar3r_heading_weighted.yaml").read_text()
    assert "weights: [3.0, 2.0, 1.0]" in source
    path = tmp_path / "weighted.yaml"
    path.write_text(source)
    baseline = tmp_path / "baseline.json"
    assert cli_main([str(path), "--baseline", str(baseline), "--update", "--planners", "ik.analytic",
                     "--quiet"]) == 0
    path.write_text(source.replace("weights: [3.0, 2.0, 1.0]", "weights: [3.0, 2.0, 1.1]"))
    capsys.readouterr()
    assert cli_main([str(path), "--baseline", str(baseline), "--planners", "ik.analytic", "--quiet"]) == 1
    out = capsys.readouterr().out
    assert re.search(r"CHANGED +ik_planar3r_heading_weighted \| ik.analytic \| seed 0 +cost", out)
