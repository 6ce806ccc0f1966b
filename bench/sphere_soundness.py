"""Soundness of the sphere checker against FCL on MotionBenchMaker scenes, one row per robot.

    python bench/sphere_soundness.py                      # every robot, >= 10,000 configurations each
    python bench/sphere_soundness.py --robots ur5,fetch --configs 2000 --cover standard

For each robot, the first ``--per-family`` problems of every family of its MBM development split
(../shared/mbm, unpacked to a temporary folder) are built by the problem-file loader, as
``motionkit solve`` builds them (``bench/arm_planning.load_problems``; ``cpanda`` is the catalog
Panda given the MBM Panda requests), and configurations are drawn in each scene: half uniform within the
joint limits, half near the request's start and goal (Gaussian, sigma 0.3 rad, clipped to the
limits), since planners spend most of their checks there. Each configuration is tested by the
sphere checker the planner uses (``SphereChecker``, cover ``fine`` by default) and by FCL
(``Scene.in_collision_batch``: world and self, the SRDF's disabled pairs honoured by both).

Columns: configurations, sphere-free, FCL-free, false-free (sphere-free but FCL colliding: must
be 0), false-colliding % (share of the FCL-free configurations the spheres flag), and the same
two for self-collision alone (the robot in an empty scene), then the time per configuration of
each check in the scene (µs; the batch call alone, the checker built and called once before):
sphere checker and FCL. The run fails (exit 1) on any false-free configuration.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROBOTS = ("panda", "cpanda", "ur5", "fetch", "baxter")


def mbm_scenes(robot: str, per_family: int, extract_to: Path) -> list:
    """The first ``per_family`` problems of every MBM family of ``robot``, as loaded problems."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from arm_planning import load_problems

    name = "catalog-panda" if robot == "cpanda" else robot
    return [problem for _, problem in load_problems(name, per_family, extract_to, time_limit=5.0)]


def sample_configs(problem, n: int, rng: np.random.Generator, sigma: float = 0.3) -> np.ndarray:
    """(n, dof) configurations: half uniform within the limits, half near the start and the joint goals."""
    lim = problem.robot.limits
    lo = np.where(np.isfinite(lim.lower), lim.lower, -np.pi)
    hi = np.where(np.isfinite(lim.upper), lim.upper, np.pi)
    uniform = rng.uniform(lo, hi, size=(n - n // 2, problem.dof))
    anchors = [problem.start]
    goal = getattr(problem.goal, "configurations", None)
    if goal is not None:
        anchors.extend(np.atleast_2d(goal))
    A = np.asarray(anchors)[rng.integers(0, len(anchors), size=n // 2)]
    near = np.clip(A + sigma * rng.normal(size=A.shape), lo, hi)
    return np.vstack([uniform, near])


def compare(problem, Q: np.ndarray, cover: str) -> dict:
    """Sphere vs FCL answers for ``Q`` in the problem's scene and, self-collision alone, in an empty one."""
    from motionkit.planners.scene import Scene
    from motionkit.planners.spheres import SphereChecker

    out = {}
    for tag, scene in (("all", problem.scene), ("self", Scene((), robot=problem.robot))):
        checker = SphereChecker(scene, cover=cover)
        checker.in_collision_batch(Q[:1])
        t0 = time.perf_counter()
        spheres = checker.in_collision_batch(Q)
        t1 = time.perf_counter()
        fcl = scene.in_collision_batch(Q)
        out[tag] = (spheres, fcl)
        out[f"{tag}_s"] = (t1 - t0, time.perf_counter() - t1)
    return out


def robot_row(robot: str, configs: int, per_family: int, cover: str, seed: int) -> dict:
    """The counts of one robot over its sampled scenes."""
    with tempfile.TemporaryDirectory() as tmp:
        problems = mbm_scenes(robot, per_family, Path(tmp))
    per_scene = int(np.ceil(configs / len(problems)))
    rng = np.random.default_rng(seed)
    tot = {k: 0 for k in ("n", "sfree", "ffree", "false_free", "false_coll", "self_ffree", "self_false_free",
                          "self_false_coll", "sphere_s", "fcl_s")}
    for problem in problems:
        Q = sample_configs(problem, per_scene, rng)
        res = compare(problem, Q, cover)
        s, c = res["all"]
        ss, sc = res["self"]
        tot["n"] += len(Q)
        tot["sfree"] += int((~s).sum())
        tot["ffree"] += int((~c).sum())
        tot["false_free"] += int((~s & c).sum())
        tot["false_coll"] += int((s & ~c).sum())
        tot["self_ffree"] += int((~sc).sum())
        tot["self_false_free"] += int((~ss & sc).sum())
        tot["self_false_coll"] += int((ss & ~sc).sum())
        tot["sphere_s"] += res["all_s"][0]
        tot["fcl_s"] += res["all_s"][1]
    tot["scenes"] = len(problems)
    return tot


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default=",".join(ROBOTS))
    ap.add_argument("--configs", type=int, default=10_000, help="configurations per robot (at least)")
    ap.add_argument("--per-family", type=int, default=3, help="scenes per MBM family")
    ap.add_argument("--cover", default="fine", choices=("standard", "fine", "tight"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    head = (f"{'robot':8} {'scenes':>6} {'configs':>8} {'sph-free':>8} {'FCL-free':>8} {'false-free':>10} "
            f"{'false-coll %':>12} {'self false-free':>15} {'self false-coll %':>17} {'sph us/cfg':>10} "
            f"{'FCL us/cfg':>10}")
    print(f"sphere cover {args.cover!r}, configurations half uniform, half near start/goal")
    print(head)
    bad = 0
    for robot in args.robots.split(","):
        t = robot_row(robot, args.configs, args.per_family, args.cover, args.seed)
        fc = 100.0 * t["false_coll"] / max(t["ffree"], 1)
        sfc = 100.0 * t["self_false_coll"] / max(t["self_ffree"], 1)
        print(f"{robot:8} {t['scenes']:>6} {t['n']:>8} {t['sfree']:>8} {t['ffree']:>8} {t['false_free']:>10} "
              f"{fc:>12.1f} {t['self_false_free']:>15} {sfc:>17.1f} {1e6 * t['sphere_s'] / t['n']:>10.2f} "
              f"{1e6 * t['fcl_s'] / t['n']:>10.2f}", flush=True)
        bad += t["false_free"] + t["self_false_free"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
