"""Classical mobile planners on polygon worlds and grids.

Truths: brute force over vertex sequences (visibility graph), plain-Python BFS (wavefront), exact
areas (trapezoidal cells), the goal itself, and a shapely footprint-overlap check of every returned
motion, independent of the FCL validator the planners use.
"""

from __future__ import annotations

import itertools
import math
from collections import deque

import numpy as np
import pytest
import shapely
from motionkit.planners.mobile import MobilePlanProblem, PolygonWorld, box_obstacle, disc_obstacle
from motionkit.planners.mobile.bug import plan_bug
from motionkit.planners.mobile.paths import interpolate_se2, path_length
from motionkit.planners.mobile.registered import mobile_planner as get_planner
from motionkit.planners.mobile.trapezoidal import trapezoidal_cells
from motionkit.planners.mobile.visibility import plan_visibility
from motionkit.planners.mobile.wavefront import UNREACHED, descend, wavefront_distances
from motionkit.planners.result import Status
from shapely.geometry import LineString, Polygon

FOOT = np.array([[-0.2, -0.15], [0.25, -0.15], [0.25, 0.15], [-0.2, 0.15]])


def _world() -> PolygonWorld:
    return PolygonWorld((0, 0, 10, 8), (box_obstacle((3, 3), (1.5, 3)), box_obstacle((6.5, 5), (2, 1.2), 0.4),
                                        Polygon([(6, 0.8), (9, 0.8), (9, 3.5), (8.2, 3.5), (8.2, 1.6), (6, 1.6)]),
                                        disc_obstacle((4.5, 6.5), 0.6)))


def _problem(world=None, start=(1, 1, 0), goal=(9, 7, 0.5)) -> MobilePlanProblem:
    return MobilePlanProblem(world or _world(), start, goal, FOOT)


def _shapely_collision_free(world: PolygonWorld, footprint: np.ndarray, path: np.ndarray) -> bool:
    dense, _ = interpolate_se2(path, 0.01, float(np.max(np.linalg.norm(footprint, axis=1))))
    c, s = np.cos(dense[:, 2]), np.sin(dense[:, 2])
    pts = np.einsum("kij,nj->kni", np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], 1), footprint)
    pts += dense[:, None, :2]
    polys = shapely.polygons(pts)
    inside = shapely.covered_by(polys, shapely.box(*world.bounds))
    hits = shapely.intersects(polys, world.obstacle_union)
    return bool(np.all(inside) and not np.any(hits))


# -- visibility graph ----------------------------------------------------------------------------
def _brute_force_shortest(free, start, goal, max_inner: int = 3) -> float:
    polys = getattr(free, "geoms", [free])
    verts = [np.asarray(r.coords)[:-1] for p in polys for r in [p.exterior, *p.interiors]]
    V = np.vstack(verts)
    pts = [np.asarray(start), np.asarray(goal)] + list(V)
    n = len(pts)
    vis = {}
    for i in range(n):
        for j in range(i + 1, n):
            vis[i, j] = vis[j, i] = free.covers(LineString([pts[i], pts[j]]))
    best = math.inf
    inner = list(range(2, n))
    for k in range(max_inner + 1):
        for seq in itertools.permutations(inner, k):
            route = (0, *seq, 1)
            if all(vis[a, b] for a, b in zip(route[:-1], route[1:], strict=True)):
                best = min(best, sum(np.linalg.norm(pts[b] - pts[a]) for a, b in
                                     zip(route[:-1], route[1:], strict=True)))
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_visibility_path_is_the_brute_force_shortest(seed):
    rng = np.random.default_rng(seed)
    obs = tuple(box_obstacle(tuple(rng.uniform(2.5, 7.5, 2)), tuple(rng.uniform(0.8, 2.0, 2)), rng.uniform(0, 1))
                for _ in range(2))
    world = PolygonWorld((0, 0, 10, 10), obs)
    free = world.free_space(0.2)
    s, g = np.array([1.0, 1.0]), np.array([9.0, 9.0])
    truth = _brute_force_shortest(free, s, g)
    for reduced in (True, False):
        path, stats = plan_visibility(free, s, g, reduced)
        assert path_length(path) == pytest.approx(truth, rel=1e-9)
    assert truth < math.inf


def test_reduced_graph_has_fewer_edges_and_same_length():
    free = _world().free_space(0.3)
    s, g = np.array([1.0, 1.0]), np.array([9.0, 7.0])
    p_full, st_full = plan_visibility(free, s, g, reduced=False)
    p_red, st_red = plan_visibility(free, s, g, reduced=True)
    assert st_red["edges"] < st_full["edges"]
    assert path_length(p_red) == pytest.approx(path_length(p_full), rel=1e-9)


def _path_clearance(world: PolygonWorld, xy: np.ndarray, skip_m: float = 0.5) -> float:
    line = LineString(xy)
    d = np.arange(skip_m, line.length - skip_m, 0.01)
    pts = shapely.get_coordinates(shapely.line_interpolate_point(line, d))
    return float(world.clearance(pts).min())


def test_voronoi_clearance_is_no_smaller_than_visibility():
    prob = _problem(start=(1, 4, 0), goal=(9, 6.5, 0))
    vis = get_planner("mobile.visibility").solve(prob)
    vor = get_planner("mobile.voronoi").solve(prob)
    assert vis.solved and vor.solved
    c_vis = _path_clearance(prob.world, vis.solution["path"][:, :2])
    c_vor = _path_clearance(prob.world, vor.solution["path"][:, :2])
    assert c_vor >= c_vis
    # the visibility path grazes the grown (mitred) corners: clearance between r and r·√2
    assert prob.inflation - 1e-6 <= c_vis <= prob.inflation * math.sqrt(2)
    assert vor.stats["path_length_m"] >= vis.stats["path_length_m"]


# -- wavefront -----------------------------------------------------------------------------------
def _bfs(occ: np.ndarray, goal: tuple[int, int], conn: int) -> np.ndarray:
    h, w = occ.shape
    moves = [(0, 1), (0, -1), (1, 0), (-1, 0)] + ([(1, 1), (1, -1), (-1, 1), (-1, -1)] if conn == 8 else [])
    dist = np.full((h, w), -1)
    dist[goal] = 0
    q = deque([goal])
    while q:
        r, c = q.popleft()
        for dr, dc in moves:
            rr, cc = r + dr, c + dc
            if 0 <= rr < h and 0 <= cc < w and not occ[rr, cc] and dist[rr, cc] < 0:
                dist[rr, cc] = dist[r, c] + 1
                q.append((rr, cc))
    return dist


@pytest.mark.parametrize("conn", [4, 8])
def test_wavefront_distances_equal_bfs(conn):
    rng = np.random.default_rng(conn)
    for _ in range(5):
        occ = rng.random((40, 55)) < 0.3
        goal = (int(rng.integers(40)), int(rng.integers(55)))
        occ[goal] = False
        d = wavefront_distances(occ, goal, conn)
        np.testing.assert_array_equal(d, _bfs(occ, goal, conn))
        free = np.argwhere(d > 0)
        start = tuple(free[len(free) // 2])
        cells = descend(d, start, conn)
        assert len(cells) == d[start] + 1 and tuple(cells[-1]) == goal
        steps = np.abs(np.diff(cells, axis=0))
        assert np.all(steps.max(axis=1) == 1) and (conn == 8 or np.all(steps.sum(axis=1) == 1))
    assert descend(np.full((3, 3), UNREACHED), (0, 0)) is None
    with pytest.raises(ValueError, match="occupied"):
        wavefront_distances(np.ones((3, 3), bool), (1, 1))


@pytest.mark.parametrize("conn", [4, 8])
def test_wavefront_thin_grids_walled_regions_and_views_equal_bfs(conn):
    # Degenerate shapes (the goal on the grid edge), a walled-off room, and a transposed (non-contiguous) view.
    for shape, goal in (((1, 1), (0, 0)), ((1, 9), (0, 8)), ((9, 1), (4, 0))):
        occ = np.zeros(shape, bool)
        np.testing.assert_array_equal(wavefront_distances(occ, goal, conn), _bfs(occ, goal, conn))
    occ = np.zeros((12, 15), bool)
    occ[3:9, 4] = occ[3:9, 10] = occ[3, 4:11] = occ[8, 4:11] = True  # closed box around rows 4..7, cols 5..9
    d = wavefront_distances(occ, (0, 0), conn)
    np.testing.assert_array_equal(d, _bfs(occ, (0, 0), conn))
    assert np.all(d[4:8, 5:10] == UNREACHED) and descend(d, (5, 6), conn) is None
    occ_t = np.random.default_rng(7).random((30, 20)) < 0.25
    occ_t[0, 0] = False
    np.testing.assert_array_equal(wavefront_distances(occ_t.T, (0, 0), conn), _bfs(occ_t.T.copy(), (0, 0), conn))


def test_wavefront_rejects_bad_input():
    occ = np.zeros((5, 5), bool)
    d8 = wavefront_distances(occ, (0, 0), 8)
    with pytest.raises(ValueError, match="not a 4-connected wavefront field"):
        descend(d8, (4, 4), 4)  # the diagonal field has no 4-connected descent from the far corner
    with pytest.raises(ValueError, match="connectivity"):
        wavefront_distances(occ, (0, 0), 6)
    with pytest.raises(ValueError, match="outside"):
        wavefront_distances(occ, (5, 0))
    with pytest.raises(ValueError, match="outside"):
        descend(d8, (0, -1), 8)
    with pytest.raises(ValueError, match="2-D"):
        wavefront_distances(np.zeros(5, bool), (0, 0))


# -- potential field -----------------------------------------------------------------------------
def test_potential_field_reaches_the_goal_among_convex_obstacles():
    # Off the start-goal line: a disc centred on it makes a saddle where the forces cancel exactly.
    world = PolygonWorld((0, 0, 10, 10), (disc_obstacle((4, 4.6), 0.8), disc_obstacle((7, 6.2), 0.7)))
    # The goal is kept farther than rho0 from the grown map edges: within rho0 the repulsion would move the
    # minimum off the goal (the "goal near obstacle" failure of potential fields).
    r = get_planner("mobile.potential").solve(MobilePlanProblem(world, (1, 1, 0), (8.4, 8.4, 0), FOOT),
                                              {"resolution": 0.05})
    assert r.solved, r.message
    assert r.stats["local_minima"] == []
    np.testing.assert_allclose(r.solution["path"][-1, :2], [8.4, 8.4])


def _u_trap() -> PolygonWorld:
    u = Polygon([(4, 3), (6.5, 3), (6.5, 7), (4, 7), (4, 6.5), (6, 6.5), (6, 3.5), (4, 3.5)])
    return PolygonWorld((0, 0, 10, 10), (u,))


def test_potential_field_reports_the_u_trap_and_escapes():
    prob = MobilePlanProblem(_u_trap(), (2, 5, 0), (9, 5, 0), FOOT)
    r = get_planner("mobile.potential").solve(prob, {"resolution": 0.05, "escape": "wavefront"})
    assert r.solved, r.message
    (mx, my), = r.stats["local_minima"]
    assert 4.5 < mx < 6.0 and 4.0 < my < 6.0  # inside the U
    assert r.stats["escaped_by"] == "wavefront"
    stuck = get_planner("mobile.potential").solve(prob, {"resolution": 0.05, "escape": "random_walk",
                                                         "max_escapes": 2})
    assert stuck.stats["local_minima"]


# -- Bug1 / Bug2 ---------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", ["bug1", "bug2"])
def test_bug_planners_reach_the_goal_and_stay_free(variant):
    for world, s, g in ((_world(), (1, 1), (9, 7)), (_u_trap(), (5, 5), (9, 5)), (_u_trap(), (2, 5), (9, 5))):
        free = world.free_space(0.3)
        path, stats = plan_bug(free, np.array(s, float), np.array(g, float), variant)
        assert stats["reached"], stats
        assert free.buffer(1e-7).covers(LineString(path))
        np.testing.assert_allclose(path[-1], g)


@pytest.mark.parametrize("variant", ["bug1", "bug2"])
def test_bug_planners_report_unreachable_goals(variant):
    ring = box_obstacle((5, 5), (4, 4)).difference(box_obstacle((5, 5), (2, 2)))
    world = PolygonWorld((0, 0, 10, 10), (ring,))
    for s, g in (((1, 1, 0), (5, 5, 0)), ((5, 5, 0), (1, 1, 0))):
        r = get_planner(f"mobile.{variant}").solve(MobilePlanProblem(world, s, g, FOOT))
        assert r.status == Status.INFEASIBLE
        assert "unreachable" in r.message


# -- cell decompositions, VFH --------------------------------------------------------------------
def test_trapezoidal_cells_tile_the_free_region():
    free = _world().free_space(0.3)
    cells, portals = trapezoidal_cells(free)
    assert sum(c.area for c in cells) == pytest.approx(free.area, rel=1e-9)
    assert all(c.convex_hull.area - c.area < 1e-9 for c in cells)
    assert all(free.buffer(1e-9).covers(c) for c in cells)
    assert all(np.allclose(p.p0[0], p.p1[0]) for p in portals)  # portals are vertical


PLANNERS = ["mobile.visibility", "mobile.voronoi", "mobile.trapezoidal", "mobile.grid_cells", "mobile.quadtree",
            "mobile.wavefront", "mobile.potential", "mobile.bug1", "mobile.bug2", "mobile.vfh"]


@pytest.mark.parametrize("pid", PLANNERS)
def test_every_planner_returns_a_motion_free_for_the_footprint(pid):
    prob = _problem()
    r = get_planner(pid).solve(prob, None, 0, 5.0)
    assert r.solved, r.message
    path = r.solution["path"]
    np.testing.assert_allclose(path[0], prob.start, atol=1e-9)
    np.testing.assert_allclose(path[-1, :2], prob.goal[:2], atol=1e-9)
    assert r.validation.valid and "swept" in r.validation.checked_at
    assert r.validation.min_clearance_m > 0
    assert _shapely_collision_free(prob.world, FOOT, path)


def test_start_inside_an_obstacle_is_infeasible_with_a_clear_message():
    r = get_planner("mobile.visibility").solve(_problem(start=(3, 3, 0)))
    assert r.status == Status.INFEASIBLE and "start" in r.message
    r = get_planner("mobile.wavefront").solve(_problem(goal=(3, 3, 0)))
    assert r.status == Status.INFEASIBLE and "goal" in r.message


def test_potential_and_vfh_are_deterministic_for_a_seed():
    prob = MobilePlanProblem(_u_trap(), (2, 5, 0), (9, 5, 0), FOOT)
    opts = {"resolution": 0.1, "escape": "random_walk", "max_escapes": 1}
    a = get_planner("mobile.potential").solve(prob, opts, seed=4)
    b = get_planner("mobile.potential").solve(prob, opts, seed=4)
    untimed = [{k: v for k, v in r.stats.items() if not k.endswith("_time_s")} for r in (a, b)]
    assert untimed[0] == untimed[1] and "search_time_s" in a.stats
    assert a.status == b.status and a.solution.keys() == b.solution.keys()
    for key in a.solution:
        np.testing.assert_array_equal(a.solution[key], b.solution[key])
