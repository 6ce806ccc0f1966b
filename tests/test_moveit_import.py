"""``motionkit import-moveit``: MoveIt scene/request pairs (a folder or an archive) → problem files + a suite.

Truth: the written problem files load to the same start, goals and obstacles as the pair loaded
directly (``load_moveit_problem``), and the suite lists exactly the pairs found.
"""

from __future__ import annotations

import subprocess
import sys
import tarfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from motionkit.problems.compare import load_suite
from motionkit.problems.loader import load_problem
from motionkit.problems.moveit import load_moveit_problem
from motionkit.problems.moveit_import import find_pairs, import_moveit

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library" / "arm" / "moveit"


def _pairs(root: Path) -> Path:
    """Two families of MBM-style pairs (the library's Panda table scene and request)."""
    for family, indices in (("table_panda", (1, 2)), ("shelf_panda", (7,))):
        folder = root / "problems" / family
        folder.mkdir(parents=True)
        for i in indices:
            (folder / f"scene{i:04d}.yaml").write_text((LIBRARY / "panda_table_scene.yaml").read_text())
            (folder / f"request{i:04d}.yaml").write_text((LIBRARY / "panda_table_request.yaml").read_text())
    (root / "problems" / "table_panda" / "scene0009.yaml").write_text("no request beside it")
    return root


def test_a_folder_becomes_problem_files_that_load_as_the_pairs(tmp_path):
    src = _pairs(tmp_path / "src")
    assert [(p.family, p.index) for p in find_pairs(src)] == [("shelf_panda", 7), ("table_panda", 1),
                                                              ("table_panda", 2)]
    suite_path = import_moveit(src, tmp_path / "out", "panda", ["arm.rrt_connect"], time_limit=2.0)
    suite = load_suite(suite_path)
    assert len(suite.problems) == 3
    for entry in suite.problems:
        loaded = load_problem(entry.path)
        spec = yaml.safe_load(entry.path.read_text())
        scene = (entry.path.parent / spec["scene"]["moveit"]).resolve()
        direct = load_moveit_problem(scene, (entry.path.parent / spec["arm_plan"]["moveit_request"]).resolve())
        assert np.array_equal(loaded.problem.start, direct.problem.start)
        assert np.array_equal(loaded.problem.goal.configurations, direct.problem.goal.configurations)
        assert [o.name for o in loaded.scene.obstacles] == [o.name for o in direct.scene.obstacles]
        assert loaded.time_limit == 2.0


def test_an_archive_is_unpacked_and_a_urdf_robot_named_absolutely(tmp_path):
    src = _pairs(tmp_path / "src")
    archive = tmp_path / "pairs.tar.bz2"
    with tarfile.open(archive, "w:bz2") as tar:
        tar.add(src / "problems", arcname="problems")
    urdf = tmp_path / "robot" / "arm.urdf"
    suite_path = import_moveit(archive, tmp_path / "out", {"urdf": urdf}, ["arm.rrt_connect"])
    files = yaml.safe_load(suite_path.read_text())["problems"]
    assert len(files) == 3 and (tmp_path / "out" / "data" / "problems" / "table_panda").is_dir()
    spec = yaml.safe_load((tmp_path / "out" / files[0]).read_text())
    assert spec["robot"] == {"urdf": str(urdf.resolve())}  # outside the output folder: absolute
    assert not Path(spec["scene"]["moveit"]).is_absolute()  # inside it: relative, the folder moves whole


def test_the_cli_says_what_it_wrote_and_refuses_bad_input(tmp_path):
    exe = Path(sys.executable).parent / "motionkit"
    if not exe.is_file():
        pytest.skip("the motionkit console script is not installed beside this interpreter")
    src = _pairs(tmp_path / "src")
    run = subprocess.run([str(exe), "import-moveit", str(src), "--out", str(tmp_path / "o"), "--robot", "panda"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "3 problems written" in run.stdout, run.stderr
    for args in (["--robot", "panda", "--urdf", "x.urdf"], ["--robot", "panda", "--time-limit", "0"]):
        bad = subprocess.run([str(exe), "import-moveit", str(src), "--out", str(tmp_path / "p"), *args],
                             capture_output=True, text=True, timeout=120)
        assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    none = subprocess.run([str(exe), "import-moveit", str(empty), "--out", str(tmp_path / "q"), "--robot", "panda"],
                          capture_output=True, text=True, timeout=120)
    assert none.returncode == 2 and "no sceneNNNN.yaml" in none.stderr
