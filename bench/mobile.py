"""Mobile-base planners side by side: the issue's 100x100 grid case, a 20-obstacle polygon map, and the
1000x1000 scaling of the grid planners. One table: path length (m) and best-of-N planning time (ms).

Run: python bench/mobile.py            (short: best of 3, about a minute)
     python bench/mobile.py --full     (best of 10)

Timings are the planning algorithms alone (graph/field construction + search), like the rtb numbers
they are compared with: for the wavefront, the distance transform + the descent from the start, on the
given grid, as rtb's DistanceTransformPlanner(G, goal).plan() + query(start) (rtb's 8-connected metric
weighs diagonals by sqrt 2, ours counts moves; both are one sweep over the grid). The FCL validation of
the returned path is a separate row, and so is the registered ``mobile.wavefront`` end to end
(rasterizing the grown obstacles + plan + headings + FCL). The wavefront's first call in a process pays
the numba import and kernel load once (its own row); the timed rows are warm. The rtb column is
roboticstoolbox-python measured on this machine (bench/_rtb_side.py, run in rtb's interpreter: this one
if it has rtb, or ``--rtb-python /path/to/venv/bin/python``), otherwise the figures quoted in the issue
(marked "quoted"). rtb is kept out of motionkit's own venv (pip install roboticstoolbox-python in a
separate venv, ~30 s, ~0.5 GB).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import shapely
from motionkit.planners.mobile import MobilePlanProblem
from motionkit.planners.mobile.bug import plan_bug
from motionkit.planners.mobile.gridcells import plan_grid_cells
from motionkit.planners.mobile.paths import path_length, with_headings
from motionkit.planners.mobile.potential import FieldParams, plan_potential
from motionkit.planners.mobile.quadtree import plan_quadtree
from motionkit.planners.mobile.registered import mobile_planner as get_planner
from motionkit.planners.mobile.trapezoidal import plan_trapezoidal
from motionkit.planners.mobile.validate import validate_se2_path
from motionkit.planners.mobile.visibility import plan_visibility
from motionkit.planners.mobile.voronoi import plan_voronoi
from motionkit.planners.mobile.wavefront import descend, wavefront_distances
from motionkit.planners.mobile.world import OccupancyGrid, PolygonWorld, box_obstacle, world_from_grid

RTB_QUOTED_MS = {"bug2": "27-31", "wavefront8": "40", "wavefront4": "54", "dstar": "200", "prm": "600-800"}


def issue_grid() -> np.ndarray:
    """The issue's grid, G[y, x]."""
    G = np.zeros((100, 100), bool)
    G[20:80, 30:35] = True
    G[0:60, 60:65] = True
    G[70:75, 40:90] = True
    return G


def best_of(fn, repeats: int):
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3, out


def wavefront_plan(occ: np.ndarray, start_xy, goal_xy, conn: int) -> np.ndarray:
    d = wavefront_distances(occ, (goal_xy[1], goal_xy[0]), conn)
    cells = descend(d, (start_xy[1], start_xy[0]), conn)
    return cells[:, ::-1].astype(float)  # (x, y) cell indices, as rtb reports them


def wavefront_cold_start_ms() -> float:
    """The first wavefront plan on the issue's grid in a fresh interpreter (ms): numba import + loading the
    compiled kernels from the on-disk cache (compiling them if the cache is missing), paid once per process."""
    import subprocess
    import sys
    from pathlib import Path

    code = (f"import sys, time; sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
            "from mobile import issue_grid, wavefront_plan\n"
            "G = issue_grid(); t0 = time.perf_counter(); wavefront_plan(G, (10, 10), (90, 90), 8)\n"
            "print((time.perf_counter() - t0) * 1e3)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    return float(done.stdout.strip().splitlines()[-1])


def rtb_rows(python: str | None, repeats: int) -> dict[str, tuple[float, float]]:
    """rtb timings (ms) and path lengths (cells) measured by bench/_rtb_side.py in ``python`` (an interpreter
    with roboticstoolbox-python), or in this one when it has rtb; {} when neither is available."""
    import importlib.util
    import json
    import subprocess
    import sys
    from pathlib import Path

    if python is None:
        if importlib.util.find_spec("roboticstoolbox") is None:
            return {}
        python = sys.executable
    side = Path(__file__).with_name("_rtb_side.py")
    done = subprocess.run([python, str(side), str(repeats)], capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"rtb side failed: {done.stderr.strip().splitlines()[-1:]}")
    return {k: tuple(v) for k, v in json.loads(done.stdout.strip().splitlines()[-1]).items()}


def polygon_map(n: int = 20, seed: int = 3) -> PolygonWorld:
    """n non-overlapping rotated boxes and pentagons (≈ 5 vertices each) in a 20 m x 20 m square."""
    rng = np.random.default_rng(seed)
    obs: list = []
    while len(obs) < n:
        c = rng.uniform(2, 18, 2)
        if rng.random() < 0.5:
            p = box_obstacle(tuple(c), tuple(rng.uniform(0.6, 2.0, 2)), rng.uniform(0, math.pi))
        else:
            a = np.sort(rng.uniform(0, 2 * math.pi, 5))
            r = rng.uniform(0.5, 1.1)
            p = shapely.Polygon(np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)])).convex_hull
        if all(p.distance(q) > 0.8 for q in obs) and p.distance(shapely.Point(1, 1)) > 1 and \
                p.distance(shapely.Point(19, 19)) > 1:
            obs.append(p)
    return PolygonWorld((0, 0, 20, 20), tuple(obs))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--full", action="store_true", help="best of 10 instead of 3")
    ap.add_argument("--rtb-python", default=os.environ.get("MOTIONKIT_RTB_PYTHON"),
                    help="interpreter of a venv with roboticstoolbox-python (default: $MOTIONKIT_RTB_PYTHON, "
                         "else this interpreter if it has rtb)")
    args = ap.parse_args()
    rep = 10 if args.full else 3
    rows: list[tuple[str, str, float, float | None, str, str]] = []

    # -- 1. the issue's grid case (1 m cells, point robot, start (10, 10), goal (90, 90)) ----------
    G = issue_grid()
    s, g = (10, 10), (90, 90)
    rtb = rtb_rows(args.rtb_python, rep)

    def ref(key):
        if key in rtb:
            return f"{rtb[key][0]:.1f} (len {rtb[key][1]:.1f})"
        return f"{RTB_QUOTED_MS[key]} quoted" if key in RTB_QUOTED_MS else "-"

    # Like rtb's DistanceTransformPlanner(G, goal).plan() + query(start): distance transform + descent.
    # Sub-millisecond, so many more repeats than the other rows: the best of 3 would be timer noise.
    for conn, key in ((8, "wavefront8"), (4, "wavefront4")):
        t, p = best_of(lambda conn=conn: wavefront_plan(G, s, g, conn), 30 * rep)
        r = ref(key)
        if key in rtb:
            r = f"{rtb[key][0]:.1f} = {rtb[key][0] / t:.0f}x (len {rtb[key][1]:.1f})"
        rows.append(("grid 100x100", f"wavefront {conn}-conn", t, path_length(p), r, "≥10x rtb"))
    d8 = wavefront_distances(G, g[::-1], 8)
    t, _ = best_of(lambda: wavefront_distances(G, g[::-1], 8), 30 * rep)
    rows.append(("grid 100x100", "  of which distance transform", t, None, "-", "-"))
    t, _ = best_of(lambda: descend(d8, s[::-1], 8), 30 * rep)
    rows.append(("grid 100x100", "  of which descent", t, None, "-", "-"))
    t_cold = wavefront_cold_start_ms()
    rows.append(("grid 100x100", "wavefront 1st call (numba load)", t_cold, None, "-", "-"))
    t_conv, world = best_of(lambda: world_from_grid(OccupancyGrid(G, 1.0)), rep)
    rows.append(("grid 100x100", "grid -> polygons", t_conv, None, "-", "-"))
    # The registered planner end to end: rasterize the grown obstacles, plan, headings, FCL validation.
    foot = np.array([[-0.2, -0.15], [0.2, -0.15], [0.2, 0.15], [-0.2, 0.15]])
    prob = MobilePlanProblem(world, (10.5, 10.5, 0.0), (90.5, 90.5, 0.0), foot, grid=OccupancyGrid(G, 1.0))
    wf = get_planner("mobile.wavefront")
    t, res = best_of(lambda: wf.solve(prob, {"resolution": 1.0, "connectivity": 8}), 1)
    rows.append(("grid 100x100", "mobile.wavefront (all, 1 m cells)", t, res.stats.get("path_length_m"), "-", "-"))
    se2 = res.solution["path"]
    t, v = best_of(lambda: validate_se2_path(prob.world, foot, se2), 1)
    rows.append(("grid 100x100", f"  of which FCL ({v.details['samples']} poses)", t, None, "-", "-"))
    free = world.free_space(0.0)
    sp, gp = np.array([10.5, 10.5]), np.array([90.5, 90.5])
    planners = {
        "bug2": lambda: plan_bug(free, sp, gp, "bug2")[0],
        "bug1": lambda: plan_bug(free, sp, gp, "bug1")[0],
        "visibility (reduced)": lambda: plan_visibility(free, sp, gp, True)[0],
        "voronoi (0.5 m)": lambda: plan_voronoi(free, sp, gp, 0.5)[0],
        "trapezoidal": lambda: plan_trapezoidal(free, sp, gp)[0],
        "grid cells (1 m)": lambda: plan_grid_cells(free, world.bounds, sp, gp, 1.0)[0],
        "quadtree (1 m)": lambda: plan_quadtree(free, world.bounds, sp, gp, 1.0)[0],
        "potential field": lambda: plan_potential(OccupancyGrid(G, 1.0), sp, gp,
                                                  FieldParams(rho0=3.0, step=0.5, k_rep=5.0), 0)[0],
    }
    targets = {"bug2": "≥10x rtb", "potential field": "≤ 100", "trapezoidal": "≤ 100", "voronoi (0.5 m)": "≤ 100",
               "grid cells (1 m)": "≤ 100", "quadtree (1 m)": "≤ 100"}
    for name, fn in planners.items():
        t, p = best_of(fn, rep)
        rows.append(("grid 100x100", name, t, None if p is None else path_length(p),
                     ref("bug2") if name == "bug2" else "-", targets.get(name, "-")))
    rows.append(("grid 100x100", "D* (rtb only)", math.nan, None, ref("dstar"), "-"))
    rows.append(("grid 100x100", "PRM 200 points (rtb only)", math.nan, None, ref("prm"), "-"))

    # -- 2. a 20-obstacle polygon map (≈ 100 vertices), a 0.3 m disc robot ---------------------------
    pw = polygon_map()
    fr = pw.free_space(0.3)
    nverts = sum(len(o.exterior.coords) - 1 for o in pw.obstacles)
    s2, g2 = np.array([1.0, 1.0]), np.array([19.0, 19.0])
    poly = {
        "visibility (reduced)": (lambda: plan_visibility(fr, s2, g2, True)[0], "≤ 50"),
        "visibility (full)": (lambda: plan_visibility(fr, s2, g2, False)[0], "-"),
        "voronoi (0.2 m)": (lambda: plan_voronoi(fr, s2, g2, 0.2)[0], "≤ 100"),
        "trapezoidal": (lambda: plan_trapezoidal(fr, s2, g2)[0], "≤ 100"),
        "quadtree (0.1 m)": (lambda: plan_quadtree(fr, pw.bounds, s2, g2, 0.1)[0], "≤ 100"),
        "grid cells (0.2 m)": (lambda: plan_grid_cells(fr, pw.bounds, s2, g2, 0.2)[0], "≤ 100"),
        "bug2": (lambda: plan_bug(fr, s2, g2, "bug2")[0], "-"),
    }
    label = f"20 polygons ({nverts} v)"
    t_free, _ = best_of(lambda: pw.free_space(0.3), rep)
    rows.append((label, "grow obstacles", t_free, None, "-", "-"))
    vis_path = None
    for name, (fn, tgt) in poly.items():
        t, p = best_of(fn, rep)
        if name == "visibility (reduced)":
            vis_path = p
        rows.append((label, name, t, None if p is None else path_length(p), "-", tgt))
    foot = np.array([[-0.2, -0.15], [0.2, -0.15], [0.2, 0.15], [-0.2, 0.15]])
    se2 = with_headings(vis_path, 0.0, 0.0)
    t, v = best_of(lambda: validate_se2_path(pw, foot, se2), 1)
    rows.append((label, f"FCL validation ({v.details['samples']} poses)", t, None, "-", "-"))

    # -- 3. 1000x1000 scaling: the issue's grid at 10x resolution -----------------------------------
    G10 = np.kron(G, np.ones((10, 10), bool))
    s10, g10 = (100, 100), (900, 900)
    for conn in (4, 8):
        t, p = best_of(lambda conn=conn: wavefront_plan(G10, s10, g10, conn), 3 * rep)
        rows.append(("grid 1000x1000", f"wavefront {conn}-conn", t, path_length(p) / 10, "-", "≤ 100"))
    w10 = world_from_grid(OccupancyGrid(G10, 0.1))
    f10 = w10.free_space(0.0)
    s10m, g10m = np.array([10.05, 10.05]), np.array([90.05, 90.05])
    bug10 = lambda: plan_bug(f10, s10m, g10m, "bug2")[0]  # noqa: E731
    for name, fn in (("bug2 (polygons from grid)", bug10),
                     ("potential field", lambda: plan_potential(OccupancyGrid(G10, 0.1), s10m, g10m,
                                                                FieldParams(rho0=3.0, step=0.05, k_rep=5.0), 0)[0])):
        t, p = best_of(fn, rep)
        rows.append(("grid 1000x1000", name, t, None if p is None else path_length(p), "-", "-"))

    hdr = f"{'case':<24} {'planner':<34} {'ms':>9} {'length':>8}  {'rtb ms':<24} {'target ms':<10}"
    print(hdr)
    print("-" * len(hdr))
    for case, name, t, length, r, tgt in rows:
        ls = f"{length:8.2f}" if length is not None else "       -"
        ts = "        -" if math.isnan(t) else f"{t:9.3f}" if t < 1 else f"{t:9.2f}"
        print(f"{case:<24} {name:<34} {ts} {ls}  {r:<24} {tgt:<10}")
    print(f"\nlengths in m (grid cases: 1 m cells; rtb lengths in cells). rtb installed: {bool(rtb)}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
