"""``motionkit import-moveit``: a folder or archive of MoveIt scene/request pairs → problem files + a suite.

    motionkit import-moveit ../shared/mbm/mbm_fetch_dev.tar.bz2 --out mbm_fetch \\
        --urdf ../shared/robots/fetch/fetch.urdf --srdf ../shared/robots/fetch/fetch.srdf
    motionkit compare mbm_fetch/suite.yaml --out report

Pairs are found as MotionBenchMaker lays them out: every ``sceneNNNN.yaml`` with a
``requestNNNN.yaml`` beside it, in any folder below the source (the folder's name is the
problem's family). An archive (``.tar``, ``.tar.bz2``, ``.tar.gz``) is unpacked into
``OUT/data`` first. Each problem file (``OUT/<family>/<family>_NNNN.yaml``) names its scene,
request and robot by paths relative to itself, so the folder can be moved as a whole; the
suite (``OUT/suite.yaml``) lists them all. The problem loader then reads each pair as MoveIt
does (see docs/FORMATS.md, "Robots from a URDF + SRDF").
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tarfile
from dataclasses import dataclass
from pathlib import Path

import yaml

from .errors import ProblemError, ProblemFileNotFoundError
from .moveit import arm_plan_mapping

_SCENE = re.compile(r"^scene(\d+)\.yaml$")
_ARCHIVES = (".tar", ".tar.bz2", ".tbz2", ".tar.gz", ".tgz", ".tar.xz")


@dataclass(frozen=True)
class MoveItPair:
    """One scene + request pair: ``family`` (its folder's name), ``index`` (NNNN)."""

    family: str
    index: int
    scene: Path
    request: Path


def find_pairs(root: Path) -> list[MoveItPair]:
    """Every ``sceneNNNN.yaml`` with its ``requestNNNN.yaml`` under ``root``, sorted by family, index."""
    out = []
    for scene in sorted(Path(root).rglob("scene*.yaml")):
        m = _SCENE.match(scene.name)
        request = scene.with_name(f"request{m.group(1)}.yaml") if m else None
        if request is not None and request.is_file():
            out.append(MoveItPair(scene.parent.name, int(m.group(1)), scene, request))
    return sorted(out, key=lambda p: (p.family, p.index))


def unpack(source: Path, dest: Path) -> Path:
    """``source`` itself when it is a folder, else the archive unpacked into ``dest`` (reused if done)."""
    if source.is_dir():
        return source
    if not source.is_file():
        raise ProblemFileNotFoundError(f"MoveIt source not found: {source}")
    if not source.name.endswith(_ARCHIVES):
        raise ProblemError(f"{source}: expected a folder or an archive ({', '.join(_ARCHIVES)})")
    if not find_pairs(dest):
        dest.mkdir(parents=True, exist_ok=True)
        try:
            with tarfile.open(source) as tar:
                tar.extractall(dest, filter="data")
        except (tarfile.TarError, OSError) as exc:
            raise ProblemError(f"{source}: cannot unpack: {exc}") from None
    return dest


def _rel(path: Path, start: Path, root: Path | None = None) -> str:
    """``path`` relative to ``start`` when it lies inside ``root`` (the output folder), else absolute."""
    path = Path(path).resolve()
    if root is not None and not path.is_relative_to(Path(root).resolve()):
        return str(path)
    return os.path.relpath(path, Path(start).resolve())


def write_problems(pairs: list[MoveItPair], out: Path, robot: str | dict, planners: list[str],
                   time_limit: float, seed: int = 0) -> list[Path]:
    """One ``arm_plan`` problem file per pair under ``out/<family>/``; returns their paths."""
    files = []
    for pair in pairs:
        folder = out / pair.family
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{pair.family}_{pair.index:04d}.yaml"
        spec = robot if isinstance(robot, str) else {k: _rel(v, folder, out) if k in ("urdf", "srdf") else v
                                                     for k, v in robot.items()}
        data = arm_plan_mapping(f"{pair.family}/{pair.index:04d}", _rel(pair.scene, folder),
                                _rel(pair.request, folder), robot=spec, planners=planners,
                                time_limit=time_limit, seed=seed)
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        files.append(path)
    return files


def import_moveit(source: str | Path, out: str | Path, robot: str | dict, planners: list[str],
                  time_limit: float = 5.0, seed: int = 0) -> Path:
    """Problem files for every pair of ``source`` and a suite listing them; returns the suite's path."""
    out = Path(out)
    root = unpack(Path(source), out / "data")
    pairs = find_pairs(root)
    if not pairs:
        raise ProblemError(f"{source}: no sceneNNNN.yaml / requestNNNN.yaml pairs found")
    files = write_problems(pairs, out, robot, planners, time_limit, seed)
    suite = out / "suite.yaml"
    suite.write_text(yaml.safe_dump({
        "name": out.name or "moveit",
        "description": f"{len(files)} MoveIt scene/request pairs imported from {Path(source).name}",
        "problems": [_rel(f, out) for f in files],
    }, sort_keys=False))
    return suite


def cli_main(argv: list[str]) -> int:
    """``motionkit import-moveit SOURCE --out DIR (--robot NAME | --urdf U [--srdf S])``."""
    ap = argparse.ArgumentParser(prog="motionkit import-moveit", description=__doc__.splitlines()[0])
    ap.add_argument("source", type=Path, help="a folder of MoveIt scene/request pairs, or an archive of one")
    ap.add_argument("--out", type=Path, required=True, help="folder for the problem files and suite.yaml")
    ap.add_argument("--robot", help="a catalog robot name (e.g. panda)")
    ap.add_argument("--urdf", type=Path, help="the robot's URDF (instead of --robot)")
    ap.add_argument("--srdf", type=Path, help="the robot's SRDF (with --urdf)")
    ap.add_argument("--planners", default="arm.rrt_connect", help="comma-separated planner ids")
    ap.add_argument("--time-limit", type=float, default=5.0, help="s per planner run (default 5)")
    ap.add_argument("--seed", type=int, default=0)
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    if (args.robot is None) == (args.urdf is None):
        print("motionkit: error: give exactly one of --robot or --urdf", file=sys.stderr)
        return 2
    if not args.time_limit > 0:
        print(f"motionkit: error: --time-limit must be positive, got {args.time_limit}", file=sys.stderr)
        return 2
    robot: str | dict = args.robot if args.robot else {"urdf": args.urdf.resolve()}
    if args.srdf is not None and isinstance(robot, dict):
        robot["srdf"] = args.srdf.resolve()
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    try:
        suite = import_moveit(args.source, args.out, robot, planners, args.time_limit, args.seed)
    except ProblemError as exc:
        print(f"motionkit: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    n = len(yaml.safe_load(suite.read_text())["problems"])
    print(f"{n} problems written under {args.out}; run them with: motionkit compare {suite} --out report")
    return 0
