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


_PREPARED_ARM = """format_version: 1
name: prepared_arm
kind: arm_plan
robot: {name: panda, params: {finger_opening: 0.0217}}
scene:
  obstacles:
    - {name: post, type: box, size: [0.1, 0.1, 0.8], pose: {position: [0.45, 0.25, 0.4], rpy: [0, 0, 0]}}
planners:
  - {id: arm.rrt_connect, options: {checker: {sphere_cover: standard}}}
time_limit: 10.0
seed: 3
arm_plan:
  start: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  goal: [0.9, -0.3, 0.0, -2.0, 0.0, 1.8, 0.785]
"""


def test_solve_does_the_per_robot_set_up_before_the_planner_runs(tmp_path, monkeypatch, capsys):
    """``solve`` prepares each run's robot for its planner's options (as ``compare``'s parent does):
    inside the run no robot tree is built and no sphere cover fitted. Truth: the events of the
    tree builder and the cover store, recorded around the registry's ``solve``. The robot (fingers
    0.0217 m open) and its standard cover are ones no other test prepares."""
    from motionkit.planners import _cover_cache, spheres
    from motionkit.planners.registry import PlannerSpec
    from motionkit.problems.cli import main

    events: list[str] = []
    for owner, name in ((spheres, "_build_robot_tree"), (_cover_cache, "cached_cover")):
        real = getattr(owner, name)
        monkeypatch.setattr(owner, name, lambda *a, _real=real, _name=name, **k: events.append(_name) or _real(*a, **k))
    real_solve = PlannerSpec.solve

    def solve(self, *args, **kwargs):
        events.append("run starts")
        try:
            return real_solve(self, *args, **kwargs)
        finally:
            events.append("run ends")

    monkeypatch.setattr(PlannerSpec, "solve", solve)
    path = tmp_path / "prepared_arm.yaml"
    path.write_text(_PREPARED_ARM)
    assert main(["solve", str(path)]) == 0, capsys.readouterr()
    assert "solved" in capsys.readouterr().out
    inside = events[events.index("run starts"):events.index("run ends")]
    assert "_build_robot_tree" in events[:events.index("run starts")]  # prepared: the standard cover's tree
    assert "_build_robot_tree" not in inside and "cached_cover" not in inside, events
