"""What a command imports and how its process ends, so start-up cuts cannot regress silently.

Truth: ``sys.modules`` of a fresh interpreter after the command ran (the heavy libraries are
imported only by the planners and figures that use them), and, for the console script's fast
exit, files and exit codes the process leaves behind.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

# Libraries that cost tens to hundreds of milliseconds to import, and who needs them.
HEAVY = ("numpy", "pydantic", "numba", "scipy", "toppra", "matplotlib", "casadi", "ompl", "pinocchio", "fcl",
         "shapely", "ruckig", "dask")

_RUN = """
import contextlib, io, json, sys
from motionkit.problems.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        code = main(sys.argv[1:])
    except SystemExit as exc:  # --version
        code = exc.code
heavy = json.loads({heavy!r})
print(json.dumps({{"code": code, "imported": [m for m in heavy if m in sys.modules]}}))
"""


def _imported(*argv: str) -> tuple[int, set[str]]:
    """Exit status and the ``HEAVY`` libraries imported by ``motionkit *argv`` in a fresh interpreter."""
    code = _RUN.format(heavy=json.dumps(HEAVY))
    out = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    return got["code"], set(got["imported"])


def test_version_and_help_import_none_of_the_heavy_libraries():
    assert _imported("--version") == (0, set())
    assert _imported("--help") == (0, set())


@pytest.mark.parametrize("what", ["planners", "problems", "robots", "suites"])
def test_listing_imports_no_solver_or_figure_library(what):
    code, imported = _imported("list", what)
    assert code == 0
    assert not imported & {"numba", "scipy", "toppra", "matplotlib", "casadi", "ompl", "dask"}, imported


def test_a_mobile_solve_imports_no_arm_library():
    code, imported = _imported("solve", "mobile/visibility_two_boxes.yaml")
    assert code == 0
    assert not imported & {"toppra", "matplotlib", "casadi", "ompl", "pinocchio", "numba", "dask"}, imported


def test_an_analytic_ik_solve_imports_no_timing_figure_or_optimizer_library():
    code, imported = _imported("solve", "ik/puma560_eight_solutions.yaml")
    assert code == 0
    assert not imported & {"toppra", "matplotlib", "casadi", "ompl", "dask"}, imported


def test_an_rrt_connect_solve_imports_neither_matplotlib_casadi_nor_ompl():
    code, imported = _imported("solve", "arm/panda_table_moveit.yaml", "--planner", "arm.rrt_connect")
    assert code == 0
    assert "toppra" in imported and "numba" in imported  # it times its path; the kernels are numba's
    assert not imported & {"matplotlib", "casadi", "ompl", "dask"}, imported


# The console script's way in (``sys.exit(main())``, no argv), with os._exit wrapped to leave a mark
# and an atexit handler registered first: the fast exit must run the handlers and flush the output.
_CONSOLE = """
import atexit, os, sys
marks = sys.argv.pop(1)
atexit.register(lambda: open(marks + ".atexit", "w").close())
real_exit = os._exit
def recorded_exit(code):
    with open(marks + ".fast", "w") as f:
        f.write(str(code))
    real_exit(code)
os._exit = recorded_exit
from motionkit.problems.cli import main
sys.argv[0] = "motionkit"
sys.exit(main())
"""


def _console(tmp_path, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _CONSOLE, str(tmp_path / "mark"), *argv], capture_output=True,
                          text=True, timeout=600, cwd=tmp_path)


def test_the_console_script_exits_fast_after_flushing_its_output_and_running_atexit(tmp_path):
    from motionkit.problems.problem_library import library_problems

    proc = _console(tmp_path, "list", "problems")
    assert proc.returncode == 0, proc.stderr
    # Every line was flushed before os._exit: one per library problem, the last one too.
    assert len(proc.stdout.splitlines()) == len(library_problems())
    assert (tmp_path / "mark.fast").read_text() == "0" and (tmp_path / "mark.atexit").is_file()


def test_the_fast_exit_keeps_exit_codes_and_written_files(tmp_path):
    proc = _console(tmp_path, "solve", "ik/puma560_unreachable.yaml", "--out", "r.json")
    assert proc.returncode == 1, proc.stderr  # unreachable: not solved
    assert (tmp_path / "mark.fast").read_text() == "1"
    results = json.loads((tmp_path / "r.json").read_text())
    assert results and all(r["status"] != "solved" for r in results)
    (tmp_path / "mark.fast").unlink()
    proc = _console(tmp_path, "solve", "no/such/problem.yaml")
    assert proc.returncode == 2 and proc.stderr.startswith("motionkit: error:")
    assert (tmp_path / "mark.fast").read_text() == "2"


def test_commands_with_worker_pools_exit_the_usual_way(tmp_path):
    proc = _console(tmp_path, "regress", "--help")
    assert proc.returncode == 0, proc.stderr
    assert not (tmp_path / "mark.fast").exists() and (tmp_path / "mark.atexit").is_file()
