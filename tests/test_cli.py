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
from motionkit.problems import cli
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
    (lib / "demo").mkdir(parents=True)
    shutil.copy(VALID, lib / "demo" / "reach.yaml")
    (lib / "broken.yaml").write_text("kind: [\n")
    monkeypatch.setattr(cli, "LIBRARY", lib)
    rows = cli.library_problems(lib)
    assert rows[0][0] == "broken.yaml" and "unreadable" in rows[0][3]
    assert rows[1][:3] == ("demo/reach.yaml", "mk_test_reach", ["mk_test.check_start"])
    code, out, _ = _run(capsys, "list", "problems")
    assert code == 0 and "demo/reach.yaml" in out and "mk_test_reach" in out


def test_library_folder_is_inside_the_package():
    import motionkit.problems

    assert cli.LIBRARY == Path(motionkit.problems.__file__).resolve().parent / "library"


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
