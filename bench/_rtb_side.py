"""The roboticstoolbox-python side of bench/mobile.py, run in rtb's own interpreter (a separate venv).

Prints one JSON object: {name: [best ms, path length in cells]} for Bug2, the distance-transform
planner (Euclidean and Manhattan), D* and PRM (200 points) on the issue's 100x100 grid.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def best_of(fn, repeats):
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3, out


def length(p) -> float:
    if isinstance(p, tuple):  # some rtb planners return (path, status)
        p = p[0]
    p = np.asarray(p, float)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) if len(p) > 1 else 0.0


def main() -> None:
    import roboticstoolbox as rtb

    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    G = np.zeros((100, 100), bool)
    G[20:80, 30:35] = True
    G[0:60, 60:65] = True
    G[70:75, 40:90] = True
    start, goal = (10, 10), (90, 90)
    out = {}
    bug = rtb.Bug2(occgrid=G)
    t, p = best_of(lambda: bug.run(start=start, goal=goal, animate=False), repeats)
    out["bug2"] = [t, length(p)]
    for key, metric in (("wavefront8", "euclidean"), ("wavefront4", "manhattan")):
        def dt(metric=metric):
            d = rtb.DistanceTransformPlanner(G, goal=goal, metric=metric)
            d.plan()
            return d.query(start=start)
        t, p = best_of(dt, repeats)
        out[key] = [t, length(p)]
    cost = np.where(G, np.inf, 1.0)

    def dstar():
        d = rtb.DstarPlanner(cost, goal=goal)
        d.plan()
        return d.query(start=start)
    t, p = best_of(dstar, 1)
    out["dstar"] = [t, length(p)]

    def prm():
        pr = rtb.PRMPlanner(occgrid=G, npoints=200, seed=0)
        pr.plan()
        return pr.query(start=start, goal=goal)
    t, p = best_of(prm, 1)
    out["prm"] = [t, length(p)]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
