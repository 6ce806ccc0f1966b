"""The kernel cache check that lets ``motionkit solve`` compile once on a fresh install, outside any
planner's time limit. Truth: the numba cache index files on disk after the session's warm-up."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from motionkit.planners import warmup


def test_the_cache_is_present_after_the_warm_up_and_missing_for_an_uncompiled_module(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root = Path(warmup.__file__).resolve().parent
    for rel in warmup.KERNEL_MODULES:  # every listed module exists and holds cached kernels
        module = root / rel
        assert module.is_file() and "cache=True" in module.read_text()
    assert warmup.kernel_cache_present()  # conftest warmed every kernel up
    monkeypatch.setitem(warmup.KERNEL_GROUPS, "none", ("registry.py",))
    assert not warmup.kernel_cache_present()  # registry.py has no kernels, so no cache index
    assert not warmup.kernel_cache_present(["none"]) and warmup.kernel_cache_present(["scene", "arm"])
    assert warmup.kernel_cache_present(modules=("sphere_fit.py",))  # one module, as _warm_arm asks
    assert not warmup.kernel_cache_present(modules=("sphere_fit.py", "registry.py"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/nonexistent")
    assert warmup.kernel_cache_present()  # a cache elsewhere is taken on trust


def test_every_module_with_cached_kernels_is_listed():
    root = Path(warmup.__file__).resolve().parent
    cached = {str(p.relative_to(root)) for p in root.rglob("*.py") if re.search(r"njit\(cache=True", p.read_text())}
    assert cached == set(warmup.KERNEL_MODULES)


def _signatures() -> dict[str, set[str]]:
    """Every compiled numba dispatcher of motionkit and its compiled signatures."""
    import gc

    from numba.core.registry import CPUDispatcher

    out: dict[str, set[str]] = {}
    for obj in gc.get_objects():
        if type(obj) is CPUDispatcher and obj.py_func.__module__.startswith("motionkit"):
            out[f"{obj.py_func.__module__}.{obj.py_func.__qualname__}"] = set(map(str, obj.signatures))
    return out


def test_a_run_after_prepare_problem_compiles_nothing_and_refits_nothing():
    """What ``compare``'s parent does per robot leaves a run no compilation and no sphere fit:
    truth, the numba dispatchers' signature lists and the sphere-model cache before and after.
    The robot (fingers 0.021 m open) is one no other test and not ``warm_up`` builds."""
    import numpy as np
    from motionkit.planners import spheres
    from motionkit.planners.arm.problem import ArmPlanProblem, JointGoal
    from motionkit.planners.registry import get_planner
    from motionkit.planners.scene import Obstacle, Scene
    from motionkit.robots.catalog import load_robot
    from motionkit.robots.geometry import Box

    def problem():
        robot = load_robot("panda", finger_opening=0.021)
        pose = np.eye(4)
        pose[:3, 3] = (0.5, 0.0, 0.5)
        q0 = np.array(robot.home, dtype=float)
        goal = q0.copy()
        goal[0] += 1.5
        return ArmPlanProblem(robot, Scene([Obstacle("box", Box((0.2, 0.2, 0.2)), pose)], robot), q0,
                              JointGoal(goal[None]))

    first = problem()
    assert warmup.prepare_problem(first) is True
    assert warmup.prepare_problem(first) is False  # once per robot model
    second = problem()
    assert second.robot is not first.robot and warmup.prepare_problem(second) is False  # copies share it
    models, before = dict(spheres._MODELS), _signatures()
    planner = get_planner("arm.rrt_connect")
    result = planner.solve(second, seed=0, time_limit=10.0)
    assert result.status.value == "solved"
    after = _signatures()
    assert {k: v - before.get(k, set()) for k, v in after.items() if v - before.get(k, set())} == {}
    assert spheres._MODELS.keys() == models.keys()
    # The same answer as on a model nothing prepared ahead (a fresh robot object of its own).
    np.testing.assert_array_equal(result.solution["path"], planner.solve(problem(), seed=0, time_limit=10.0)
                                  .solution["path"])


def test_prepare_problem_prepares_the_sphere_cover_its_planner_options_name():
    """A planner whose options name another sphere cover gets that cover prepared too, so the run
    fits nothing inside its time limit (it used to: ``compare`` prepared the default cover only)."""
    import numpy as np
    from motionkit.planners import spheres
    from motionkit.planners.arm.problem import ArmPlanProblem, JointGoal
    from motionkit.planners.registry import get_planner
    from motionkit.planners.scene import Scene
    from motionkit.robots.catalog import load_robot

    robot = load_robot("panda", finger_opening=0.023)
    q0 = np.array(robot.home, dtype=float)
    goal = q0.copy()
    goal[0] += 1.0
    problem = ArmPlanProblem(robot, Scene([], robot), q0, JointGoal(goal[None]))
    planner = get_planner("arm.rrt_connect")
    options = planner.options(checker={"sphere_cover": "standard"})
    assert warmup.prepare_problem(problem) is True
    assert not any(key[0] == robot.name and key[2] == "standard" and hit[0] is robot.geometries
                   for key, hit in spheres._MODELS.items())
    assert warmup.prepare_problem(problem, options) is True  # another cover: prepared again
    assert warmup.prepare_problem(problem, options) is False
    models = dict(spheres._MODELS)
    assert planner.solve(problem, options, seed=0, time_limit=10.0).status.value == "solved"
    assert spheres._MODELS.keys() == models.keys()


def test_prepare_problem_skips_problems_without_an_arm():
    class NoRobot:
        robot = None
        scene = None

    assert warmup.prepare_problem(NoRobot()) is False
    assert warmup.prepare_robot(object()) is False


_KIND_RUN = """
import json, sys
from motionkit.planners import warmup
from motionkit.problems.loader import load_problem
from motionkit.problems.run import solve_problem
sys.path.insert(0, sys.argv[2])
from test_warmup import _signatures
loaded = load_problem(sys.argv[1])
warmup.warm_up(warmup.groups_for_problem(loaded.kind, loaded.problem))
before = _signatures()
results = solve_problem(loaded)
after = _signatures()
new = sorted(k for k, v in after.items() if v - before.get(k, set()))
print(json.dumps({"kind": loaded.kind, "new": new, "status": [r.status.value for r in results]}))
"""


@pytest.mark.parametrize("name", ["arm/panda_table_moveit.yaml", "arm/planar3r_pose_goal.yaml",
                                  "ik/panda_four_boxes.yaml", "mobile/come_here.yaml",
                                  "trajectory/ur5_cartesian_line.yaml", "cspace/planar2r_disc_box.yaml"])
def test_a_kinds_kernel_groups_hold_every_kernel_its_planners_call(name):
    """After ``warm_up(groups_for_problem(kind, problem))`` in a fresh process, solving a library
    problem of that kind compiles or loads no further kernel (truth: the dispatchers' signature lists)."""
    import json
    import subprocess
    import sys

    from motionkit.problems.executor import library_root

    out = subprocess.run([sys.executable, "-c", _KIND_RUN, str(library_root() / name), str(Path(__file__).parent)],
                         capture_output=True, text=True, check=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["new"] == [], got


def test_kind_groups_name_known_groups_and_an_unknown_kind_gets_all():
    for groups in warmup.KIND_GROUPS.values():
        assert set(groups) <= set(warmup.KERNEL_GROUPS)
    assert warmup.groups_for_kind("no_such_kind") == tuple(warmup.KERNEL_GROUPS)
    assert warmup.groups_for_kind("mobile_plan") == ("mobile",)
