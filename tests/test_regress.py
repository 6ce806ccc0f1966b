"""motionkit regress: baselines catch planted changes; --update blesses them; timing only warns."""

from __future__ import annotations

import json
import re
from pathlib import Path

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


def _obs(planner_id, duration, *, signature=None, reference_s=None, spread=None, solve_time_s=0.01, h="h"):
    from motionkit.problems.regress import Observation

    return Observation(key="k", problem="p", planner=planner_id, planner_id=planner_id, seed=0, status="solved",
                       figures={"duration_s": duration, "cost": None, "path_length": None, "n_solutions": None},
                       solution_hash=h, solve_time_s=solve_time_s, signature=signature or {},
                       reference_s=reference_s, reference_spread=spread)


def _bless(planner_id, duration, signature=None, h="h"):
    from motionkit.problems.compare import Suite
    from motionkit.problems.regress import make_baseline

    first = {"k": _obs(planner_id, duration, signature=signature, h=h)}
    return make_baseline(Suite(name="s"), first, [dict(first), dict(first)], reference_s=0.002)


def test_a_figure_is_held_to_its_family_tolerance_inside_passes_outside_fails():
    from motionkit.problems.regress import compare_to_baseline, family_tolerance

    fam = family_tolerance("traj.min_jerk")
    assert fam.rel_tol == 1e-4 and not fam.bit_exact  # the time search's stated tolerance
    doc = _bless("traj.min_jerk", 4.0)
    entry = doc["runs"]["k"]
    assert entry["figures"]["duration_s"]["rel_tol"] == 1e-4 and entry["solution_hash"] is None
    inside = compare_to_baseline(doc, {"k": _obs("traj.min_jerk", 4.0 * (1 + 0.5e-4), h="other")}, 0.002)
    assert inside.ok, inside.changes  # and another hash is no change for a non-bit-exact family
    outside = compare_to_baseline(doc, {"k": _obs("traj.min_jerk", 4.0 * (1 + 3e-4))}, 0.002)
    assert [(c.kind, c.figure) for c in outside.changes] == [("CHANGED", "duration_s")]
    # a closed-form family is held far tighter: the same 0.5e-4 is a change there
    assert family_tolerance("traj.quintic").rel_tol == 1e-9
    doc = _bless("traj.quintic", 4.0)
    assert not compare_to_baseline(doc, {"k": _obs("traj.quintic", 4.0 * (1 + 0.5e-4))}, 0.002).ok


def test_a_non_bit_exact_solution_is_judged_by_its_signature_and_a_grid_one_by_its_hash():
    from motionkit.problems.regress import compare_to_baseline, solution_signature

    sol = {"times": [0.0, 0.5, 1.0], "q": [[0.0, 1.0], [0.5, 1.5], [1.0, 2.0]]}
    doc = _bless("traj.min_jerk", 1.0, solution_signature(sol))
    noisy = {"times": [0.0, 0.5, 1.0 + 1e-9], "q": [[0.0, 1.0], [0.5, 1.5 + 1e-9], [1.0, 2.0]]}
    assert compare_to_baseline(doc, {"k": _obs("traj.min_jerk", 1.0, signature=solution_signature(noisy),
                                              h="x")}, 0.002).ok
    moved = {"times": [0.0, 0.5, 1.0], "q": [[0.0, 1.0], [0.5, 1.5], [1.0, 2.01]]}
    report = compare_to_baseline(doc, {"k": _obs("traj.min_jerk", 1.0, signature=solution_signature(moved))}, 0.002)
    assert [(c.kind, c.figure) for c in report.changes] == [("CHANGED", "solution")]
    assert "q mean" in report.changes[0].note
    # cspace.grid is bit-exact by design: its hash is kept, and another hash with another
    # signature is a change even when every figure agrees
    grid = _bless("cspace.grid", 1.0, solution_signature(sol), h="a")
    assert grid["runs"]["k"]["solution_hash"] == "a" and grid["runs"]["k"]["bit_exact"] is True
    report = compare_to_baseline(grid, {"k": _obs("cspace.grid", 1.0, signature=solution_signature(moved),
                                                 h="b")}, 0.002)
    assert [(c.kind, c.figure) for c in report.changes] == [("CHANGED", "solution_hash")]


def test_update_writes_the_baseline_it_was_given_and_never_into_site_packages(tmp_path, capsys):
    import sysconfig

    from motionkit.problems.regress import baselines_root, is_installed_location

    packaged = baselines_root() / "builtin.json"
    before = packaged.read_bytes()
    path = _problem(tmp_path)
    baseline = tmp_path / "elsewhere" / "mine.json"
    baseline.parent.mkdir()
    assert _regress(path, baseline, "--update") == 0
    assert json.loads(baseline.read_text())["runs"]["reach | probe.ok | seed 0"]["status"] == "solved"
    assert _regress(path, baseline) == 0  # round trip: the file written is the file read
    assert packaged.read_bytes() == before
    # a baseline inside site-packages is refused before anything runs or is written
    target = Path(sysconfig.get_paths()["purelib"]) / "motionkit-test-baseline-never-written.json"
    assert is_installed_location(target) and not is_installed_location(baseline)
    capsys.readouterr()
    assert _regress(path, target, "--update") == 2
    err = capsys.readouterr().err
    assert "installed package" in err and "--baseline" in err and len(err.strip().splitlines()) == 1
    assert not target.exists()


def test_slower_is_judged_against_the_timing_noise_of_the_same_pass():
    from motionkit.problems.regress import compare_to_baseline, timing_noise

    doc = _bless("traj.min_jerk", 1.0)
    doc["runs"]["k"]["time_ratio"] = 10.0  # the run used to take 10 reference operations

    def pass_with(ratio, refs, spread):
        # the run under test plus the pass's other runs, whose own reference timings show the noise
        now = {"k": _obs("traj.min_jerk", 1.0, reference_s=0.002, spread=spread, solve_time_s=ratio * 0.002)}
        for i, r in enumerate(refs):
            now[f"other{i}"] = _obs("probe.ok", None, reference_s=r, spread=spread)
        return now

    quiet = pass_with(3.0 * 10.0, [0.002] * 9, 1.02)
    assert timing_noise(list(quiet.values())) == pytest.approx(1.02)
    warned = compare_to_baseline(doc, quiet, 0.002, check_missing=False).warnings
    assert [c.kind for c in warned if c.key == "k"] == ["SLOWER"]  # x3 on a quiet machine: > 2 x 1.02
    # a loaded machine: the reference operation itself varies 2.5x across the pass
    loaded = pass_with(3.0 * 10.0, [0.002, 0.0025, 0.003, 0.0035, 0.004, 0.0045, 0.005, 0.002, 0.005], 1.3)
    noise = timing_noise(list(loaded.values()))
    assert noise == pytest.approx(2.5)
    assert not [c for c in compare_to_baseline(doc, loaded, 0.002, check_missing=False).warnings if c.key == "k"]
    # but a run 8x slower is beyond even that noise (8 > 2 x 2.5)
    slow = pass_with(8.0 * 10.0, [0.002, 0.0025, 0.003, 0.0035, 0.004, 0.0045, 0.005, 0.002, 0.005], 1.3)
    assert [c.kind for c in compare_to_baseline(doc, slow, 0.002, check_missing=False).warnings
            if c.key == "k"] == ["SLOWER"]


def test_a_volatile_run_that_misses_the_files_expected_status_only_warns():
    from types import SimpleNamespace

    from motionkit.problems.compare import Suite
    from motionkit.problems.regress import compare_to_baseline, make_baseline

    def obs(status):
        o = _obs("arm.rrt_connect", 3.7 if status == "solved" else None)
        o.status, o.expected = status, SimpleNamespace(status="solved", figures={})
        return {"k": o}

    fixed = make_baseline(Suite(name="s"), obs("solved"), [obs("solved"), obs("solved")], reference_s=0.002)
    volatile = make_baseline(Suite(name="s", volatile=["p | arm.rrt_connect"]), obs("solved"),
                             [obs("solved"), obs("solved")], reference_s=0.002)
    assert volatile["runs"]["k"]["volatile"] and not fixed["runs"]["k"]["volatile"]
    strict = compare_to_baseline(fixed, obs("infeasible"), 0.002)
    assert ("EXPECTED", "status") in [(c.kind, c.figure) for c in strict.changes]
    loose = compare_to_baseline(volatile, obs("infeasible"), 0.002)
    assert loose.ok and {c.kind for c in loose.warnings} == {"VOLATILE"}
