"""C-space map timing: planar 2R at 360x360 and planar 3R at 90^3 (issue 5 targets).

Run: python bench/cspace.py            (prints one table)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from motionkit.planners.cspace import compute_cspace_map
from motionkit.planners.scene import Obstacle
from motionkit.robots import Box, Sphere, load_robot


def _at(x, y):
    T = np.eye(4)
    T[:3, 3] = [x, y, 0.0]
    return T


def _best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    obstacles = [Obstacle("disc", Sphere(0.25), _at(1.4, 0.7)),
                 Obstacle("crate", Box((0.4, 0.3, 0.2)), _at(-1.0, -0.8))]
    r2 = load_robot("planar2r", l1=1.0, l2=0.8)
    r3 = load_robot("planar3r", l1=1.0, l2=0.8, l3=0.5)
    rows = []
    for label, robot, joints, res, target in (
        ("2R disc only", r2, (0, 1), 360, 0.5),
        ("2R disc + box", r2, (0, 1), 360, 0.5),
        ("3R disc + box", r3, (0, 1, 2), 90, None),
    ):
        obs = obstacles[:1] if "only" in label else obstacles
        t = _best_of(lambda robot=robot, joints=joints, res=res, obs=obs:
                     compute_cspace_map(robot, obs, joints, res), args.repeats)
        cells = res ** len(joints)
        rows.append((label, f"{res}^{len(joints)}", cells, t, 1e6 * t / cells, target))
    # FCL per cell, for scale: the same 2R map through Scene.in_collision_batch on a 60x60 grid.
    t_fcl = _best_of(lambda: compute_cspace_map(r2, obstacles, (0, 1), 60, method="fcl"), 1)
    rows.append(("2R disc + box, FCL", "60^2", 3600, t_fcl, 1e6 * t_fcl / 3600, None))
    print(f"{'map':<22} {'grid':>7} {'cells':>9} {'total s':>9} {'µs/cell':>9} {'target s':>9}")
    for label, grid, cells, t, per, target in rows:
        tgt = f"{target:.2f}" if target else "-"
        print(f"{label:<22} {grid:>7} {cells:>9} {t:>9.3f} {per:>9.2f} {tgt:>9}")


if __name__ == "__main__":
    main()
