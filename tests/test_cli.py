"""The motionkit CLI: exit codes (0 solved, 1 not solved, 2 bad input), one-line errors, outputs.

Most cases call ``main(argv)`` in-process (so the test-only kind registered by
test_problem_files is available); two run the installed console script to check that it
exists and never prints a traceback.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import types
from pathlib import Path

import pytest
from motionkit.planners.result import Result, Status
from motionkit.problems import cli, problem_library
from motionkit.problems.cli import main
from test_problem_files import CORPUS, MALFORMED, VALID

DATA = Path(__file__).resolve().parent / "data"


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _assert_one_line_error(err: str, *needles: str):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("motionkit: error: ")
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.mark.parametrize("stem", sorted(CORPUS))
def test_malformed_files_exit_2_with_one_line(capsys, stem):
    path = MALFORMED / f"{stem}.yaml"
    for command in ("solve", "show"):
        code, out, err = _run(capsys, command, str(path))
        assert code == 2, (command, out, err)
        _assert_one_line_error(err, CORPUS[stem][1])


def test_missing_file_exits_2(capsys, tmp_path):
    code, _, err = _run(capsys, "solve", str(tmp_path / "nope.yaml"))
    assert code == 2
    _assert_one_line_error(err, "nope.yaml", "not found")


def test_solve_valid_writes_results_json(capsys, tmp_path):
    out_file = tmp_path / "result.json"
    code, out, err = _run(capsys, "solve", str(VALID), "--out", str(out_file), "--seed", "11")
    assert code == 0, err
    assert "reach_valid" in out and "solved" in out and "mk_test.check_start" in out
    data = json.loads(out_file.read_text())
    assert isinstance(data, list) and len(data) == 1
    r = Result.from_dict(data[0])
    assert r.status == Status.SOLVED and r.problem == "reach_valid" and r.seed == 11
    assert r.validation.valid and r.solution["q"] == [0.0, 0.5]


def test_solve_not_solved_exits_1(capsys, tmp_path):
    # a sphere on link 1 (which runs from (0, 0) to (1, 0) at the start q = [0, 0.5])
    text = VALID.read_text().replace("position: [-1.0, -1.0, 0.0]", "position: [0.5, 0.0, 0.0]")
    path = tmp_path / "blocked.yaml"
    path.write_text(text)
    code, out, _ = _run(capsys, "solve", str(path))
    assert code == 1 and "failed" in out and "collision" in out


def test_solve_crashing_planner_exits_1_with_error_status(capsys, tmp_path):
    path = tmp_path / "crash.yaml"
    path.write_text(VALID.read_text().replace("options: {gain: 2.0}", "options: {gain: 2.0, mode: crash}"))
    code, out, err = _run(capsys, "solve", str(path))
    assert code == 1 and "error" in out and "RuntimeError" in out and err == ""


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--planner", "no.such.planner"], "no.such.planner"),
        (["--planner", "mk_test.other_kind_only"], "does not accept"),
        (["--time-limit", "-1"], "--time-limit"),
        (["--seed", "x"], "--seed"),
        (["--out", "/nonexistent_dir_motionkit/r.json"], "cannot write"),
    ],
)
def test_solve_bad_arguments_exit_2(capsys, args, needle):
    code, _, err = _run(capsys, "solve", str(VALID), *args)
    assert code == 2
    _assert_one_line_error(err, needle)


def test_bad_command_exits_2(capsys):
    code, _, err = _run(capsys, "fly", "x")
    assert code == 2
    _assert_one_line_error(err, "fly")
    code, _, err = _run(capsys, "list", "things")
    assert code == 2
    _assert_one_line_error(err, "things")


def test_list(capsys):
    from motionkit.planners.registry import list_planners
    from motionkit.robots.catalog import list_robots

    code, out, _ = _run(capsys, "list", "robots")
    assert code == 0
    names = [line.split()[0] for line in out.strip().splitlines()]
    assert names == list_robots()
    assert "panda        7 joints" in out
    code, out, _ = _run(capsys, "list", "planners")
    assert code == 0
    assert [line.split()[0] for line in out.strip().splitlines()] == [p.id for p in list_planners()]


def test_list_problems_reads_the_library(capsys, tmp_path, monkeypatch):
    lib = tmp_path / "library"
    (lib / "demo" / "moveit").mkdir(parents=True)
    shutil.copy(VALID, lib / "demo" / "reach.yaml")
    (lib / "broken.yaml").write_text("kind: [\n")
    (lib / "demo" / "moveit" / "stray_scene.yaml").write_text("world: {collision_objects: []}\n")
    referring = VALID.read_text().replace("scene:\n", "scene:\n  moveit: moveit/used_scene.yaml\n", 1)
    assert referring != VALID.read_text()
    (lib / "demo" / "refers.yaml").write_text(referring)
    (lib / "demo" / "moveit" / "used_scene.yaml").write_text("kind: not_a_problem\n")
    monkeypatch.setattr(problem_library, "LIBRARY", lib)
    rows = problem_library.library_problems(lib)
    # the referenced scene is not a problem even though it has a `kind` key; the stray scene has none
    assert [r.name for r in rows] == ["broken.yaml", "demo/reach.yaml", "demo/refers.yaml"]
    assert rows[0].kind == "?" and "unreadable" in rows[0].note
    assert (rows[1].kind, rows[1].planners) == ("mk_test_reach", ("mk_test.check_start",))
    assert rows[2].references == ("demo/moveit/used_scene.yaml",)
    code, out, _ = _run(capsys, "list", "problems")
    assert code == 0 and "demo/reach.yaml" in out and "mk_test_reach" in out and "moveit/" not in out


def test_library_folder_is_inside_the_package():
    import motionkit.problems

    assert problem_library.LIBRARY == Path(motionkit.problems.__file__).resolve().parent / "library"


def test_every_listed_problem_resolves_and_loads_from_elsewhere(capsys, tmp_path, monkeypatch):
    import yaml
    from motionkit.problems import load_problem
    from motionkit.problems.kinds import KIND_MODULES

    monkeypatch.chdir(tmp_path)
    code, out, _ = _run(capsys, "list", "problems")
    assert code == 0
    names = [line.split()[0] for line in out.strip().splitlines()]
    # truth: the library's YAML files that have a `kind` key (MoveIt scenes and requests have none)
    lib = problem_library.LIBRARY
    with_kind = sorted(
        p.relative_to(lib).as_posix() for p in lib.glob("**/*.yaml") if "kind" in yaml.safe_load(p.read_text())
    )
    assert names == with_kind and len(names) >= 30
    assert not any("moveit/" in n for n in names)
    for name in names:
        assert not Path(name).exists()
        loaded = load_problem(problem_library.resolve_problem_file(name))
        assert loaded.kind in KIND_MODULES, name
    assert problem_library.resolve_problem_file("cspace/planar2r_disc_box") == lib / "cspace" / "planar2r_disc_box.yaml"


def test_list_suites_counts_match_the_library(capsys):
    from motionkit.problems.compare import list_suites

    code, out, _ = _run(capsys, "list", "suites")
    assert code == 0
    rows = {line.split()[0]: int(line.split()[1]) for line in out.strip().splitlines()}
    assert list(rows) == list_suites()
    areas = {}
    for e in problem_library.library_problems():
        areas[e.name.split("/")[0]] = areas.get(e.name.split("/")[0], 0) + 1
    # builtin is the whole library; the area suites are one library folder each
    assert rows["builtin"] == sum(areas.values())
    assert {k: rows[k] for k in areas} == areas


def _motionkit(cwd: Path, *argv: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([_console_script(), *argv], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def test_library_names_work_from_another_directory(tmp_path):
    import motionkit.problems

    proc = _motionkit(tmp_path, "show", "cspace/planar2r_disc_box.yaml")
    assert proc.returncode == 0, proc.stderr
    installed = Path(motionkit.problems.__file__).resolve().parent / "library" / "cspace" / "planar2r_disc_box.yaml"
    assert f"file:       {installed}" in proc.stdout
    proc = _motionkit(tmp_path, "solve", "ik/puma560_eight_solutions.yaml", "--out", "r.json")
    assert proc.returncode == 0, proc.stderr
    runs = json.loads((tmp_path / "r.json").read_text())
    assert runs[0]["problem"] == "ik_puma560_eight_solutions"
    import numpy as np

    q = np.array(runs[0]["solution"]["configurations"])
    wrapped = np.round(np.angle(np.exp(1j * q)), 6)  # 2π copies of a branch coincide
    assert len(np.unique(wrapped, axis=0)) == 8  # the PUMA 560's eight closed-form branches
    proc = _motionkit(tmp_path, "show", "cspace/planar2r_disc")
    assert proc.returncode == 2
    _assert_one_line_error(proc.stderr, "cspace/planar2r_disc", "not found", "cspace/planar2r_disc_box.yaml")


def test_version_is_the_installed_distribution(tmp_path):
    from importlib.metadata import version

    proc = _motionkit(tmp_path, "--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"motionkit {version('motionkit')}"


def test_library_copy_gives_editable_problems(tmp_path):
    lib = problem_library.LIBRARY
    dest = tmp_path / "mylib"
    proc = _motionkit(tmp_path, "library", "copy", "mylib")
    assert proc.returncode == 0, proc.stderr
    copied = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    assert copied == sorted(p.relative_to(lib).as_posix() for p in lib.rglob("*.yaml"))  # problems + MoveIt files
    assert all((dest / c).read_bytes() == (lib / c).read_bytes() for c in copied)
    # the copy is what gets solved: rename the problem and move the target out of reach (|p| > l1 + l2 = 1.8 m)
    ik = dest / "ik" / "planar2r_elbow_choice.yaml"
    text = ik.read_text()
    edited = text.replace("name: ik_planar2r_elbow_choice", "name: my_edited_copy").replace(
        "position: [1.2, 0.6, 0.0]", "position: [2.2, 0.6, 0.0]"
    )
    assert edited.count("my_edited_copy") == 1 and "2.2, 0.6" in edited
    ik.write_text(edited)
    proc = _motionkit(tmp_path, "solve", "mylib/ik/planar2r_elbow_choice.yaml")
    assert proc.returncode == 1 and "my_edited_copy" in proc.stdout and "infeasible" in proc.stdout
    scene = dest / "arm" / "moveit" / "panda_table_scene.yaml"  # the copy reads the copied MoveIt files
    assert scene.read_text().count("id: post") == 1
    scene.write_text(scene.read_text().replace("id: post", "id: my_post"))
    proc = _motionkit(tmp_path, "show", "mylib/arm/panda_table_moveit.yaml")
    assert proc.returncode == 0 and "my_post" in proc.stdout and "file:       mylib/arm/" in proc.stdout
    proc = _motionkit(tmp_path, "library", "copy", "mylib")
    assert proc.returncode == 2
    _assert_one_line_error(proc.stderr, "exists", "--force")


def test_library_copy_patterns(capsys, tmp_path):
    code, out, _ = _run(capsys, "library", "copy", str(tmp_path / "a"), "arm/panda_table_moveit.yaml", "cspace/*")
    assert code == 0 and "3 problems and 2 files" in out
    got = sorted(p.relative_to(tmp_path / "a").as_posix() for p in (tmp_path / "a").rglob("*.yaml"))
    assert got == ["arm/moveit/panda_table_request.yaml", "arm/moveit/panda_table_scene.yaml",
                   "arm/panda_table_moveit.yaml", "cspace/planar2r_disc_box.yaml", "cspace/planar3r_slice.yaml"]
    code, _, err = _run(capsys, "library", "copy", str(tmp_path / "b"), "nothing/*")
    assert code == 2 and not (tmp_path / "b").exists()
    _assert_one_line_error(err, "nothing/*")


def test_show_counts_the_map_and_reads_the_moveit_request(capsys):
    import yaml

    lib = problem_library.LIBRARY
    code, out, _ = _run(capsys, "show", "mobile/come_here.yaml")
    n = len(yaml.safe_load((lib / "mobile" / "come_here.yaml").read_text())["mobile_plan"]["world"]["obstacles"])
    assert code == 0 and n == 9 and f"map:        {n} obstacles in [0, 12] x [0, 8] m" in out
    assert "0 obstacles" not in out
    code, out, _ = _run(capsys, "show", "arm/panda_table_moveit.yaml")
    request = yaml.safe_load((lib / "arm" / "moveit" / "panda_table_request.yaml").read_text())
    start = dict(zip(request["start_state"]["joint_state"]["name"], request["start_state"]["joint_state"]["position"],
                     strict=True))
    line = next(x for x in out.splitlines() if "start (from the request)" in x)
    shown = [float(v) for v in line.split(":", 1)[1].strip(" []").split(",")]
    assert shown == [start[f"panda_joint{i}"] for i in range(1, 8)]
    assert "goals (from the request): 2" in out and "null" not in out


def test_solve_writes_joint_trajectories(tmp_path):
    import numpy as np
    import yaml
    from motionkit.robots.catalog import load_robot

    proc = _motionkit(tmp_path, "solve", "trajectory/toppra_ur5_path.yaml", "--planner", "traj.toppra",
                      "--out", "r.json", "--joint-trajectory", "traj.yaml", "--plot", "traj.png")
    assert proc.returncode == 0, proc.stderr
    msg = yaml.safe_load((tmp_path / "traj.yaml").read_text())
    assert msg["joint_names"] == list(load_robot("ur5").joint_names)
    sol = json.loads((tmp_path / "r.json").read_text())[0]["solution"]
    breaks, coeffs = np.array(sol["breaks"]), np.array(sol["coefficients"])
    stamps = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] for p in msg["points"]]
    assert stamps[0] == 0 and all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    assert abs(stamps[-1] * 1e-9 - (breaks[-1] - breaks[0])) <= 1e-9
    for point, ns in zip(msg["points"][::25], stamps[::25], strict=True):
        t = breaks[0] + ns * 1e-9
        k = min(int(np.searchsorted(breaks, t, side="right")) - 1, len(coeffs) - 1)
        powers = (t - breaks[k]) ** np.arange(coeffs.shape[1])
        np.testing.assert_allclose(point["positions"], powers @ coeffs[k], atol=1e-9)
    from matplotlib.image import imread

    image = imread(tmp_path / "traj.png")
    assert image.shape[0] > 200 and image[..., :3].std() > 0.05  # drawn, not blank


def test_joint_trajectory_per_planner_names_and_wrong_kind(capsys, tmp_path):
    code, out, _ = _run(capsys, "solve", "trajectory/craig_cubic_example.yaml",
                        "--joint-trajectory", str(tmp_path / "t.yaml"))
    assert code == 0
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == ["t.traj.cubic.yaml", "t.traj.quintic.yaml", "t.traj.ruckig.yaml"]
    code, _, err = _run(capsys, "solve", "ik/planar2r_elbow_choice.yaml", "--joint-trajectory", str(tmp_path / "x"))
    assert code == 2 and not (tmp_path / "x").exists()
    _assert_one_line_error(err, "--joint-trajectory", "ik")


def test_show_summary_and_plots(capsys, tmp_path):
    png = tmp_path / "planar.png"
    code, out, _ = _run(capsys, "show", str(VALID), "--plot", str(png))
    assert code == 0
    for needle in (
        "reach_valid",
        "planar2r, 2 joints",
        "4 obstacles",
        "post",
        "mk_test.check_start",
        "start",
    ):
        assert needle in out
    assert len(out.splitlines()) <= 40
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    png3 = tmp_path / "panda.png"
    code, out, _ = _run(capsys, "show", str(DATA / "problems" / "reach_moveit.yaml"), "--plot", str(png3))
    assert code == 0 and "MoveIt" in out and png3.stat().st_size > 10_000


def test_compare_and_regress_dispatch(capsys, monkeypatch):
    calls = []
    mod = types.ModuleType("motionkit_tests_dispatch_target")
    mod.cli_main = lambda argv: calls.append(argv) or 5
    monkeypatch.setitem(sys.modules, mod.__name__, mod)
    monkeypatch.setitem(cli._DISPATCH, "compare", mod.__name__)
    assert main(["compare", "suite.yaml", "--out", "x"]) == 5
    assert calls == [["suite.yaml", "--out", "x"]]
    monkeypatch.setitem(cli._DISPATCH, "regress", "motionkit.problems.no_such_module_here")
    code, _, err = _run(capsys, "regress", "x")
    assert code == 2
    _assert_one_line_error(err, "regress", "not available")


def _console_script() -> str:
    exe = Path(sys.executable).parent / "motionkit"
    if not exe.exists():
        pytest.skip("the motionkit console script is not installed next to this python")
    return str(exe)


def test_console_script_bad_input_has_no_traceback():
    proc = subprocess.run(
        [_console_script(), "solve", str(MALFORMED / "yaml_duplicate_key.yaml")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    _assert_one_line_error(proc.stderr, "yaml_duplicate_key.yaml", "line 26", "duplicate key 'seed'")


def test_console_script_list_robots():
    proc = subprocess.run([_console_script(), "list", "robots"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "puma560" in proc.stdout


def test_show_plots_a_mobile_problem_in_the_plane(capsys, tmp_path):
    pytest.importorskip("motionkit.problems.kinds.mobile_plan")
    from motionkit.problems import load_problem
    from motionkit.problems.plot import problem_configuration

    path = DATA / "problems" / "mobile_demo.yaml"
    loaded = load_problem(path)
    assert loaded.robot is None
    assert problem_configuration(loaded).tolist() == [0.5, 0.5, 0.0]
    png = tmp_path / "mobile.png"
    code, out, _ = _run(capsys, "show", str(path), "--plot", str(png))
    assert code == 0 and "mobile_demo" in out and png.read_bytes()[:4] == b"\x89PNG"


def test_warmup_compiles_the_named_groups_and_refuses_unknown_ones(capsys, monkeypatch):
    from motionkit.planners import warmup

    calls = []
    real = warmup.warm_up
    monkeypatch.setattr(warmup, "warm_up", lambda groups=None: calls.append(list(groups)) or real(groups))
    code, out, _ = _run(capsys, "warmup", "--groups", "mobile", "scene")
    assert code == 0 and calls == [["mobile", "scene"]]
    assert "kernels ready: mobile, scene" in out
    assert warmup.kernel_cache_present(["mobile", "scene"])
    code, _, err = _run(capsys, "warmup", "--groups", "nope")
    assert code == 2
    _assert_one_line_error(err, "nope", "scene, arm, ik, mobile")


def test_solve_prepares_only_the_kernel_groups_of_its_problem(capsys, monkeypatch):
    """The groups ``solve`` compiles (when missing) and loads before the planners' clocks: the
    kind's, without numeric IK for joint goals (truth: ``warmup.KIND_GROUPS`` and the goal type)."""
    from motionkit.planners import warmup

    asked, warmed = [], []
    monkeypatch.setattr(warmup, "kernel_cache_present", lambda groups=None: asked.append(tuple(groups)) or True)
    monkeypatch.setattr(warmup, "warm_up", lambda groups=None: warmed.append(tuple(groups)) or 0.0)
    assert _run(capsys, "solve", "mobile/come_here.yaml")[0] == 0
    assert asked == [("mobile",)] and warmed == [("mobile",)]
    asked.clear(), warmed.clear()
    assert _run(capsys, "solve", "arm/panda_table_joint_goal.yaml", "--planner", "arm.rrt_connect")[0] == 0
    assert warmed == [("scene", "arm")] and asked == [("scene",), ("arm",)]
    asked.clear(), warmed.clear()
    assert _run(capsys, "solve", "ik/panda_four_boxes.yaml", "--planner", "ik.numeric")[0] == 0
    assert warmed == [warmup.KIND_GROUPS["ik"]]
