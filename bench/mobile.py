"""Mobile-base planners side by side, each timed twice: the algorithm and end to end.

Cases: the issue's 100x100 grid, a 20-obstacle polygon map, the 1000x1000 scaling of the grid planners,
and every problem of the mobile library (problems/library/mobile).

Run: python bench/mobile.py            (short: best of 3, about a minute)
     python bench/mobile.py --full     (best of 10)

Columns (ms, best of N):
  algo     the planning algorithm alone (graph/field construction + search) on the case's map, for a
           point robot, like the rtb numbers it is compared with: for the wavefront, the distance
           transform + the descent from the start on the given grid, as rtb's
           DistanceTransformPlanner(G, goal).plan() + query(start) (rtb's 8-connected metric weighs
           diagonals by sqrt 2, ours counts moves; both are one sweep over the grid);
  search   the registered planner's own stage (``search_time_s``) in the end-to-end run;
  e2e      what ``motionkit solve`` does, in process: the problem file (YAML text) -> loader (grid ->
           polygons) -> planner (set-up: grown obstacles / raster; search; headings) -> FCL-validated
           Result (swept-hull check + clearance to 0.1 mm). The grid-to-polygon cache is emptied before
           every run, so each pays the conversion as one CLI solve does;
  e2e/search  the issue-14 target is ≤ 10.
The end-to-end runs use a 0.4 m x 0.3 m base (margin 0.02 m), so their grown obstacles differ from the
point robot's. The wavefront's first call in a process pays the numba import and kernel load once (its
own row); the timed rows are warm. The rtb column is roboticstoolbox-python measured on this machine
(bench/_rtb_side.py, run in rtb's interpreter: this one if it has rtb, or ``--rtb-python
/path/to/venv/bin/python``), otherwise the figures quoted in the issue (marked "quoted"). rtb is kept
out of motionkit's own venv (pip install roboticstoolbox-python in a separate venv, ~30 s, ~0.5 GB).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
import yaml
from motionkit.planners.mobile import world as mobile_world
from motionkit.planners.mobile.bug import plan_bug
from motionkit.planners.mobile.gridcells import plan_grid_cells
from motionkit.planners.mobile.paths import path_length
from motionkit.planners.mobile.potential import FieldParams, plan_potential
from motionkit.planners.mobile.quadtree import plan_quadtree
from motionkit.planners.mobile.trapezoidal import plan_trapezoidal
from motionkit.planners.mobile.visibility import plan_visibility
from motionkit.planners.mobile.voronoi import plan_voronoi
from motionkit.planners.mobile.wavefront import descend, wavefront_distances
from motionkit.planners.mobile.world import OccupancyGrid, PolygonWorld, box_obstacle, world_from_grid
from motionkit.problems.loader import load_problem
from motionkit.problems.run import solve_problem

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


def numpy_wavefront_plan(occ: np.ndarray, goal_rc, start_rc, conn: int) -> np.ndarray:
    """wavefront_distances + descend with the numpy engine (the one a fresh process runs)."""
    from motionkit.planners.mobile import wavefront as wf

    d = wf.wavefront_distances(occ, goal_rc, conn, bfs=wf._bfs_levels)
    return wf.descend(d, start_rc, conn, walk=wf._descend_kernel)


def wavefront_cold_start_ms() -> float:
    """The first wavefront plan on the issue's grid in a fresh interpreter (ms), as ``motionkit solve`` makes
    it: numba is not set up there, so the numpy engine runs (planners/mobile/wavefront.py)."""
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


FOOT = [[-0.2, -0.15], [0.2, -0.15], [0.2, 0.15], [-0.2, 0.15]]
LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library" / "mobile"


def grid_world(G: np.ndarray, resolution: float = 1.0) -> dict:
    """The ``world:`` section of a problem file for the grid G[y, x] (rows: top row first)."""
    return {"grid": {"resolution": resolution, "rows": ["".join("#" if c else "." for c in row) for row in G[::-1]]}}


def polygon_world(pw: PolygonWorld) -> dict:
    return {"bounds": list(pw.bounds),
            "obstacles": [{"polygon": np.asarray(o.exterior.coords)[:-1].tolist()} for o in pw.obstacles]}


def problem_text(world: dict, start, goal, planner_id: str, options: dict) -> str:
    """A one-planner ``mobile_plan`` problem file (YAML) for the bench's base."""
    return yaml.safe_dump({
        "format_version": 1, "name": "bench_mobile", "kind": "mobile_plan",
        "planners": [{"id": planner_id, "options": options}], "time_limit": 60, "seed": 0,
        "mobile_plan": {"base": {"preset": "differential_drive"}, "footprint": FOOT, "world": world,
                        "start": list(start), "goal": list(goal)}}, sort_keys=False)


def end_to_end(path: Path, repeats: int) -> tuple[float, dict, object]:
    """Best-of-``repeats`` wall time (ms) of load_problem + solve_problem on the file (the grid-to-polygon
    cache emptied before each), the stats of that run and its Result."""
    best, out = math.inf, None
    for _ in range(repeats):
        mobile_world._GRID_WORLDS.clear()
        t0 = time.perf_counter()
        r = solve_problem(load_problem(path))[0]
        t = time.perf_counter() - t0
        if t < best:
            best, out = t, r
    return best * 1e3, out.stats, out


def e2e_row(case: str, label: str, text: str, algo_ms: float, rtb: str, target: str, repeats: int,
            tmp: Path) -> tuple:
    """One table row: the algorithm's time beside the registered planner's search and end-to-end times."""
    f = tmp / "bench_mobile.yaml"
    f.write_text(text, encoding="utf-8")
    e2e, stats, r = end_to_end(f, repeats)
    search = stats.get("search_time_s")
    length = r.figures.path_length if r.solved else None
    return (case, label, algo_ms, None if search is None else search * 1e3, e2e, length, rtb, target,
            r.status.value)


def grid_rows(G: np.ndarray, rtb: dict, rep: int, tmp: Path) -> list[tuple]:
    """The issue's 100x100 grid (1 m cells), start (10.5, 10.5), goal (90.5, 90.5)."""
    case, s, g = "grid 100x100", (10, 10), (90, 90)

    def ref(key):
        if key in rtb:
            return f"{rtb[key][0]:.1f} (len {rtb[key][1]:.1f})"
        return f"{RTB_QUOTED_MS[key]} quoted" if key in RTB_QUOTED_MS else "-"

    world = world_from_grid(OccupancyGrid(G, 1.0))
    free = world.free_space(0.0)
    sp, gp = np.array([10.5, 10.5]), np.array([90.5, 90.5])
    runs = [  # label, algorithm, repeats factor, planner id, options, rtb key, target
        ("wavefront 8-conn", lambda: wavefront_plan(G, s, g, 8), 30, "mobile.wavefront",
         {"resolution": 1.0, "connectivity": 8}, "wavefront8", "≥10x rtb"),
        ("wavefront 4-conn", lambda: wavefront_plan(G, s, g, 4), 30, "mobile.wavefront",
         {"resolution": 1.0, "connectivity": 4}, "wavefront4", "≥10x rtb"),
        ("bug2", lambda: plan_bug(free, sp, gp, "bug2")[0], 1, "mobile.bug2", {}, "bug2", "≥10x rtb"),
        ("bug1", lambda: plan_bug(free, sp, gp, "bug1")[0], 1, "mobile.bug1", {}, None, "-"),
        ("visibility (reduced)", lambda: plan_visibility(free, sp, gp, True)[0], 1, "mobile.visibility", {},
         None, "-"),
        ("voronoi (0.5 m)", lambda: plan_voronoi(free, sp, gp, 0.5)[0], 1, "mobile.voronoi", {"spacing": 0.5},
         None, "≤ 100"),
        ("trapezoidal", lambda: plan_trapezoidal(free, sp, gp)[0], 1, "mobile.trapezoidal", {}, None, "≤ 100"),
        ("grid cells (1 m)", lambda: plan_grid_cells(free, world.bounds, sp, gp, 1.0)[0], 1, "mobile.grid_cells",
         {"cell": 1.0}, None, "≤ 100"),
        ("quadtree (1 m)", lambda: plan_quadtree(free, world.bounds, sp, gp, 1.0)[0], 1, "mobile.quadtree",
         {"min_cell": 1.0}, None, "≤ 100"),
        ("potential field", lambda: plan_potential(OccupancyGrid(G, 1.0), sp, gp,
                                                   FieldParams(rho0=3.0, step=0.5, k_rep=5.0), 0)[0], 1,
         "mobile.potential", {"resolution": 1.0, "rho0": 3.0, "step": 0.5, "k_rep": 5.0}, None, "≤ 100"),
    ]
    rows = []
    for label, algo, factor, pid, opts, key, target in runs:
        t, _ = best_of(algo, factor * rep)
        r = ref(key) if key else "-"
        if key in rtb:
            r = f"{rtb[key][0]:.1f} = {rtb[key][0] / t:.0f}x (len {rtb[key][1]:.1f})"
        text = problem_text(grid_world(G), (10.5, 10.5, 0.0), (90.5, 90.5, 0.0), pid, opts)
        rows.append(e2e_row(case, label, text, t, r, target, rep, tmp))
    t_conv, _ = best_of(lambda: mobile_world._world_from_grid(OccupancyGrid(G, 1.0)), rep)
    rows.append((case, "  grid -> polygons (in e2e)", t_conv, None, None, None, "-", "-", ""))
    rows.append((case, "wavefront 1st call, fresh process", wavefront_cold_start_ms(), None, None, None, "-", "-", ""))
    for conn in (8, 4):  # the engine a fresh process (a CLI solve) uses, on the same grid
        gd = (g[1], g[0])
        t, _ = best_of(lambda conn=conn, gd=gd: numpy_wavefront_plan(G, gd, (s[1], s[0]), conn), 10 * rep)
        rows.append((case, f"  wavefront {conn}-conn, numpy engine", t, None, None, None, "-", "-", ""))
    rows.append((case, "D* (rtb only)", math.nan, None, None, None, ref("dstar"), "-", ""))
    rows.append((case, "PRM 200 points (rtb only)", math.nan, None, None, None, ref("prm"), "-", ""))
    return rows


def polygon_rows(rep: int, tmp: Path) -> list[tuple]:
    """A 20-obstacle polygon map (≈ 100 vertices): the algorithms for a 0.3 m disc robot."""
    pw = polygon_map()
    fr = pw.free_space(0.3)
    nverts = sum(len(o.exterior.coords) - 1 for o in pw.obstacles)
    s2, g2 = np.array([1.0, 1.0]), np.array([19.0, 19.0])
    runs = [
        ("visibility (reduced)", lambda: plan_visibility(fr, s2, g2, True)[0], "mobile.visibility", {}, "≤ 50"),
        ("visibility (full)", lambda: plan_visibility(fr, s2, g2, False)[0], "mobile.visibility",
         {"reduced": False}, "-"),
        ("voronoi (0.2 m)", lambda: plan_voronoi(fr, s2, g2, 0.2)[0], "mobile.voronoi", {"spacing": 0.2}, "≤ 100"),
        ("trapezoidal", lambda: plan_trapezoidal(fr, s2, g2)[0], "mobile.trapezoidal", {}, "≤ 100"),
        ("quadtree (0.1 m)", lambda: plan_quadtree(fr, pw.bounds, s2, g2, 0.1)[0], "mobile.quadtree",
         {"min_cell": 0.1}, "≤ 100"),
        ("grid cells (0.2 m)", lambda: plan_grid_cells(fr, pw.bounds, s2, g2, 0.2)[0], "mobile.grid_cells",
         {"cell": 0.2}, "≤ 100"),
        ("bug2", lambda: plan_bug(fr, s2, g2, "bug2")[0], "mobile.bug2", {}, "-"),
    ]
    case = f"20 polygons ({nverts} v)"
    rows = [(case, "grow obstacles", best_of(lambda: pw.free_space(0.3), rep)[0], None, None, None, "-", "-", "")]
    for label, algo, pid, opts, target in runs:
        t, _ = best_of(algo, rep)
        text = problem_text(polygon_world(pw), (1.0, 1.0, 0.0), (19.0, 19.0, 0.0), pid, opts)
        rows.append(e2e_row(case, label, text, t, "-", target, rep, tmp))
    return rows


def scaling_rows(G: np.ndarray, rep: int, tmp: Path) -> list[tuple]:
    """The issue's grid at 10x resolution (1000x1000, 0.1 m cells)."""
    case = "grid 1000x1000"
    G10 = np.kron(G, np.ones((10, 10), bool))
    rows = []
    for conn in (4, 8):
        t, p = best_of(lambda conn=conn: wavefront_plan(G10, (100, 100), (900, 900), conn), 3 * rep)
        rows.append((case, f"wavefront {conn}-conn", t, None, None, path_length(p) / 10, "-", "≤ 100", ""))
    w10 = world_from_grid(OccupancyGrid(G10, 0.1))
    f10 = w10.free_space(0.0)
    s10m, g10m = np.array([10.05, 10.05]), np.array([90.05, 90.05])
    t, _ = best_of(lambda: plan_bug(f10, s10m, g10m, "bug2")[0], rep)
    text = problem_text(grid_world(G10, 0.1), (10.05, 10.05, 0.0), (90.05, 90.05, 0.0), "mobile.bug2", {})
    rows.append(e2e_row(case, "bug2 (polygons from grid)", text, t, "-", "-", 1, tmp))
    t, p = best_of(lambda: plan_potential(OccupancyGrid(G10, 0.1), s10m, g10m,
                                          FieldParams(rho0=3.0, step=0.05, k_rep=5.0), 0)[0], rep)
    rows.append((case, "potential field", t, None, None, None if p is None else path_length(p), "-", "-", ""))
    return rows


def library_rows(rep: int) -> list[tuple]:
    """Every planner of every mobile library problem, end to end (algo = the planner's search stage)."""
    rows = []
    for f in sorted(LIBRARY.glob("*.yaml")):
        loaded = load_problem(f)
        for k, (pid, _) in enumerate(loaded.planners):
            best, out = math.inf, None
            for _ in range(rep):
                mobile_world._GRID_WORLDS.clear()
                t0 = time.perf_counter()
                r = _nth(load_problem(f), k)
                t = time.perf_counter() - t0
                best, out = (t, r) if t < best else (best, out)
            search = out.stats.get("search_time_s")
            rows.append((f"library {f.stem}", f"{pid} #{k}", math.nan, None if search is None else search * 1e3,
                         best * 1e3, out.figures.path_length if out.solved else None, "-", "-",
                         out.status.value))
    return rows


def _nth(loaded, k: int):
    from motionkit.problems.run import _run_one

    pid, opts = loaded.planners[k]
    return _run_one(loaded, pid, opts, loaded.seed, loaded.time_limit)


def print_rows(rows: list[tuple]) -> None:
    hdr = (f"{'case':<30} {'planner':<34} {'algo ms':>9} {'search ms':>9} {'e2e ms':>9} {'e2e/srch':>8} "
           f"{'length':>8}  {'status':<10} {'rtb ms':<26} {'target':<8}")
    print(hdr)
    print("-" * len(hdr))

    def ms(t):
        return "        -" if t is None or math.isnan(t) else f"{t:9.3f}" if t < 1 else f"{t:9.2f}"

    for case, name, algo, search, e2e, length, r, tgt, status in rows:
        ratio = f"{e2e / search:8.1f}" if e2e is not None and search else "       -"
        ls = f"{length:8.2f}" if length is not None else "       -"
        print(f"{case:<30} {name:<34} {ms(algo)} {ms(search)} {ms(e2e)} {ratio} {ls}  {status:<10} {r:<26} {tgt:<8}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="best of 10 instead of 3")
    ap.add_argument("--no-library", action="store_true", help="skip the mobile library problems")
    ap.add_argument("--rtb-python", default=os.environ.get("MOTIONKIT_RTB_PYTHON"),
                    help="interpreter of a venv with roboticstoolbox-python (default: $MOTIONKIT_RTB_PYTHON, "
                         "else this interpreter if it has rtb)")
    args = ap.parse_args()
    rep = 10 if args.full else 3
    G = issue_grid()
    rtb = rtb_rows(args.rtb_python, rep)
    solve_problem(load_problem(LIBRARY / "wavefront_grid.yaml"))  # imports, once
    from motionkit.planners.mobile.wavefront import _kernels

    _kernels()  # the compiled wavefront for the algorithm rows (a fresh CLI process uses the numpy engine)
    with tempfile.TemporaryDirectory() as d:
        rows = grid_rows(G, rtb, rep, Path(d)) + polygon_rows(rep, Path(d)) + scaling_rows(G, rep, Path(d))
    if not args.no_library:
        rows += library_rows(rep)
    print_rows(rows)
    print(f"\nlengths in m (grid cases: 1 m cells; rtb lengths in cells). rtb installed: {bool(rtb)}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
