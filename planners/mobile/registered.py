"""The ``mobile_plan`` planners in the registry, each with typed options.

Point-robot planners work in the free region of the reference point (obstacles grown by the footprint's
circumscribed radius + the problem's margin, so every heading is safe); their paths get headings along
the segments. OMPL planners check the exact footprint. Every path is validated by FCL (``finish``).
"""

from __future__ import annotations

import math
import time
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from ..budget import Deadline, MemoryEstimateError
from ..registry import PlannerOptions, PlannerSpec, PrecheckFn, UnknownPlannerError, get_planner, register_planner
from ..result import Result, Status
from . import sizes
from .bug import plan_bug
from .common import endpoint_problem, fail, finish, free_region
from .dwa import DWAParams, plan_dwa
from .gridcells import plan_grid_cells
from .potential import FieldParams, plan_potential
from .problem import MobilePlanProblem
from .quadtree import plan_quadtree
from .trapezoidal import plan_trapezoidal
from .vfh import VFHParams, plan_vfh, world_segments
from .visibility import plan_visibility
from .voronoi import plan_voronoi
from .wavefront import descend, wavefront_distances
from .world import grid_from_world

KIND = ("mobile_plan",)
MOBILE_PLANNERS: dict[str, PlannerSpec] = {}


def _register(planner_id: str, options: type[PlannerOptions], precheck: PrecheckFn | None = None):
    """``register_planner`` for kind mobile_plan, also kept in ``MOBILE_PLANNERS`` for direct lookup."""

    def deco(fn):
        register_planner(planner_id, KIND, options, precheck=precheck)(fn)
        summary = (fn.__doc__ or "").strip().splitlines()[0] if fn.__doc__ else ""
        MOBILE_PLANNERS[planner_id] = PlannerSpec(planner_id, KIND, options, fn, summary, precheck=precheck)
        return fn

    return deco


def mobile_planner(planner_id: str) -> PlannerSpec:
    """A mobile planner by id, without importing the other planner families (``get_planner`` does)."""
    try:
        return MOBILE_PLANNERS[planner_id]
    except KeyError:
        raise UnknownPlannerError(f"unknown mobile planner {planner_id!r}; known: "
                                  f"{', '.join(sorted(MOBILE_PLANNERS))}") from None


def _point_planner(problem: MobilePlanProblem, plan) -> Result:
    """Free region (set-up, timed as ``setup_time_s``), ``plan(free)`` (``search_time_s``), validation."""
    t0 = time.perf_counter()
    free = free_region(problem)
    msg = endpoint_problem(problem, free)
    setup = time.perf_counter() - t0
    if msg:
        return fail(Status.INFEASIBLE, msg, setup_time_s=setup)
    t0 = time.perf_counter()
    path, stats = plan(free)
    stats.update(setup_time_s=setup, search_time_s=time.perf_counter() - t0)
    if path is None:
        unreachable = stats.pop("unreachable", False)
        stats.pop("partial_path", None)
        return fail(Status.INFEASIBLE if unreachable else Status.FAILED, stats.get("reason", "no path"), **stats)
    return finish(problem, xy=path, **stats)


class VisibilityOptions(PlannerOptions):
    reduced: bool = Field(True, description="only bitangent edges (the reduced visibility graph)")


def _check_visibility(problem: MobilePlanProblem, options: VisibilityOptions) -> None:
    try:
        sizes.check_visibility(sizes.free_vertices(problem))
    except MemoryEstimateError:  # the quick estimate may be up to 2x high: count exactly before refusing
        free = free_region(problem)
        polys = list(getattr(free, "geoms", [free]))
        sizes.check_visibility(2 + sum(len(r.coords) - 1 for p in polys for r in [p.exterior, *p.interiors]))


@_register("mobile.visibility", VisibilityOptions, _check_visibility)
def solve_visibility(problem: MobilePlanProblem, options: VisibilityOptions, seed: int, time_limit: float) -> Result:
    """Shortest path on the (reduced) visibility graph of the grown obstacles."""
    return _point_planner(problem, lambda f: plan_visibility(f, problem.start, problem.goal, options.reduced))


class VoronoiOptions(PlannerOptions):
    spacing: float = Field(0.1, gt=0, description="boundary sample spacing (m); memory-checked against the map")


def _check_voronoi(problem: MobilePlanProblem, options: VoronoiOptions) -> None:
    sizes.check_voronoi(sizes.free_boundary_m(problem), options.spacing, "spacing")


@_register("mobile.voronoi", VoronoiOptions, _check_voronoi)
def solve_voronoi(problem: MobilePlanProblem, options: VoronoiOptions, seed: int, time_limit: float) -> Result:
    """Maximum-clearance path on the generalized Voronoi roadmap."""
    return _point_planner(problem, lambda f: plan_voronoi(f, problem.start, problem.goal, options.spacing))


class TrapezoidalOptions(PlannerOptions):
    pass


@_register("mobile.trapezoidal", TrapezoidalOptions)
def solve_trapezoidal(problem: MobilePlanProblem, options: TrapezoidalOptions, seed: int,
                      time_limit: float) -> Result:
    """Exact trapezoidal (vertical) cell decomposition and its connectivity graph."""
    return _point_planner(problem, lambda f: plan_trapezoidal(f, problem.start, problem.goal, Deadline(time_limit)))


class GridCellsOptions(PlannerOptions):
    cell: float = Field(0.1, gt=0, description="cell side (m); memory-checked against the map's bounds")


def _check_grid_cells(problem: MobilePlanProblem, options: GridCellsOptions) -> None:
    sizes.check_shapely_cells(problem, options.cell, "cell")


@_register("mobile.grid_cells", GridCellsOptions, _check_grid_cells)
def solve_grid_cells(problem: MobilePlanProblem, options: GridCellsOptions, seed: int, time_limit: float) -> Result:
    """Approximate cell decomposition on a uniform grid (8-connected Dijkstra)."""
    return _point_planner(problem, lambda f: plan_grid_cells(f, problem.world.bounds, problem.start,
                                                             problem.goal, options.cell, Deadline(time_limit)))


class QuadtreeOptions(PlannerOptions):
    min_cell: float = Field(0.05, gt=0, description="smallest quadtree cell (m); memory-checked against the map")


def _check_quadtree(problem: MobilePlanProblem, options: QuadtreeOptions) -> None:
    sizes.check_quadtree(problem, sizes.free_boundary_m(problem), options.min_cell, "min_cell")


@_register("mobile.quadtree", QuadtreeOptions, _check_quadtree)
def solve_quadtree(problem: MobilePlanProblem, options: QuadtreeOptions, seed: int, time_limit: float) -> Result:
    """Adaptive quadtree cell decomposition."""
    return _point_planner(problem, lambda f: plan_quadtree(f, problem.world.bounds, problem.start, problem.goal,
                                                           options.min_cell, Deadline(time_limit)))


class BugOptions(PlannerOptions):
    max_hits: int = Field(100, gt=0, le=100_000, description="obstacle encounters before giving up")


@_register("mobile.bug1", BugOptions)
def solve_bug1(problem: MobilePlanProblem, options: BugOptions, seed: int, time_limit: float) -> Result:
    """Bug1: circumnavigate, leave at the closest point; reports unreachable goals."""
    return _point_planner(problem, lambda f: plan_bug(f, problem.start, problem.goal, "bug1", options.max_hits))


@_register("mobile.bug2", BugOptions)
def solve_bug2(problem: MobilePlanProblem, options: BugOptions, seed: int, time_limit: float) -> Result:
    """Bug2: follow the boundary until the m-line is met closer to the goal; reports unreachable goals."""
    return _point_planner(problem, lambda f: plan_bug(f, problem.start, problem.goal, "bug2", options.max_hits))


def _grid_resolution(problem: MobilePlanProblem, resolution: float | None) -> float:
    """The cell (m) of the grid planners' raster.

    Without an explicit resolution: 0.05 m for polygon maps; for grid maps the given cells, subdivided
    until a cell is at most half the growth radius (conservative rasterization would otherwise close
    every cell next to an obstacle).
    """
    if resolution is not None:
        return resolution
    if problem.grid is None:
        return 0.05
    res = problem.grid.resolution
    return res / max(1, math.ceil(res / (0.5 * problem.inflation)))


def _grid(problem: MobilePlanProblem, resolution: float | None):
    """The occupancy grid of the grown obstacles that the grid planners search (``_grid_resolution``),
    rasterized once per world, cell and growth (the planners of one problem share it; nothing writes it)."""
    key = (_grid_resolution(problem, resolution), problem.inflation)
    cache = problem.world.__dict__.setdefault("_rasters", {})
    if key not in cache:
        if len(cache) > 8:
            cache.clear()
        cache[key] = grid_from_world(problem.world, *key)
    return cache[key]


def _check_raster(problem: MobilePlanProblem, options: WavefrontOptions | PotentialOptions) -> None:
    sizes.check_raster(problem, _grid_resolution(problem, options.resolution), "resolution")


def _grid_endpoints(grid, problem: MobilePlanProblem):
    try:
        s, g = grid.cell_of(problem.start[:2]), grid.cell_of(problem.goal[:2])
    except ValueError as e:
        return None, None, str(e)
    for label, c in (("start", s), ("goal", g)):
        if grid.occ[c[0], c[1]]:
            return None, None, f"{label} cell is occupied at resolution {grid.resolution} m (grown obstacles)"
    return s, g, None


class WavefrontOptions(PlannerOptions):
    resolution: float | None = Field(None, gt=0, description="grid cell (m); None: the problem's grid or 0.05; "
                                     "memory-checked against the map")
    connectivity: Literal[4, 8] = Field(8, description="4 (axis moves) or 8 (with diagonals)")


@_register("mobile.wavefront", WavefrontOptions, lambda p, o: _check_raster(p, o))
def solve_wavefront(problem: MobilePlanProblem, options: WavefrontOptions, seed: int, time_limit: float) -> Result:
    """Wavefront (BFS distance transform from the goal) and steepest descent."""
    t0 = time.perf_counter()
    grid = _grid(problem, options.resolution)
    s, g, msg = _grid_endpoints(grid, problem)
    setup = time.perf_counter() - t0
    if msg:
        return fail(Status.INFEASIBLE, msg, setup_time_s=setup)
    t0 = time.perf_counter()
    dist = wavefront_distances(grid.occ, tuple(g), options.connectivity)
    cells = descend(dist, tuple(s), options.connectivity)
    search = time.perf_counter() - t0
    if cells is None:
        return fail(Status.INFEASIBLE, "goal not reachable from the start on the grid", setup_time_s=setup,
                    search_time_s=search)
    xy = np.vstack([problem.start[:2], grid.center_of(cells), problem.goal[:2]])
    return finish(problem, xy=xy, grid_moves=int(dist[s[0], s[1]]), resolution_m=grid.resolution,
                  setup_time_s=setup, search_time_s=search)


class PotentialOptions(PlannerOptions):
    resolution: float | None = Field(None, gt=0, description="grid cell (m); None: the problem's grid or 0.05; "
                                     "memory-checked against the map")
    k_att: float = Field(1.0, gt=0, description="attractive gain (1/s)")
    k_rep: float = Field(1.0, ge=0, description="repulsive gain (m³/s)")
    rho0: float = Field(1.0, gt=0, description="repulsion range (m)")
    rotational: bool = Field(False, description="turn the repulsion 90° toward the goal side (vortex field)")
    step: float | None = Field(None, gt=0, description="step (m); None: half a cell")
    escape: Literal["wavefront", "random_walk"] = Field("wavefront", description="how a local minimum is left")
    max_steps: int = Field(5000, gt=0, description="field steps (the time limit also ends the descent)")
    max_escapes: int = Field(5, ge=0, le=10_000, description="local-minimum escapes before giving up")


@_register("mobile.potential", PotentialOptions, lambda p, o: _check_raster(p, o))
def solve_potential(problem: MobilePlanProblem, options: PotentialOptions, seed: int, time_limit: float) -> Result:
    """Potential field (attractive + repulsive or rotational) with local-minimum detection and escape."""
    t0 = time.perf_counter()
    grid = _grid(problem, options.resolution)
    _, _, msg = _grid_endpoints(grid, problem)
    setup = time.perf_counter() - t0
    if msg:
        return fail(Status.INFEASIBLE, msg, setup_time_s=setup)
    prm = FieldParams(k_att=options.k_att, k_rep=options.k_rep, rho0=options.rho0, rotational=options.rotational,
                      step=options.step or grid.resolution / 2, escape=options.escape, max_steps=options.max_steps,
                      max_escapes=options.max_escapes)
    t0 = time.perf_counter()
    path, stats = plan_potential(grid, problem.start, problem.goal, prm, seed, Deadline(time_limit))
    stats.update(setup_time_s=setup, search_time_s=time.perf_counter() - t0)
    if path is None:
        return fail(Status.FAILED, f"stuck in local minima {stats['local_minima']}", **stats)
    return finish(problem, xy=path, **stats)


class VFHOptions(PlannerOptions):
    n_beams: int = Field(180, gt=3, description="range-sensor rays per step; memory-checked")
    sensor_range: float = Field(2.0, gt=0, description="sensor range (m)")
    n_sectors: int = Field(72, gt=3, description="polar histogram sectors; memory-checked")
    threshold: float = Field(1.0, gt=0, description="sector density below which a sector is free")
    smoothing: int = Field(2, ge=0, description="half-width of the histogram smoothing window (sectors)")
    wide_valley: int = Field(8, gt=0, description="sectors from which a valley counts as wide")
    step: float = Field(0.1, gt=0, description="step (m)")
    max_steps: int = Field(2000, gt=0, description="steps before giving up (the time limit also ends the run)")

    @field_validator("smoothing")
    @classmethod
    def _smoothing_fits(cls, v: int, info) -> int:
        n = info.data.get("n_sectors")
        if n is not None and 2 * v + 1 > n:
            raise ValueError(f"smoothing window 2·{v}+1 is wider than the {n} sectors")
        return v


def _check_vfh(problem: MobilePlanProblem, options: VFHOptions) -> None:
    n_segments = len(world_segments(problem.world))
    # name the option that dominates the estimate (beams × segments or beams × sectors)
    option = "n_sectors" if options.n_sectors > max(n_segments, options.n_beams) else "n_beams"
    sizes.check_vfh(options.n_beams, n_segments, options.n_sectors, option)


@_register("mobile.vfh", VFHOptions, _check_vfh)
def solve_vfh(problem: MobilePlanProblem, options: VFHOptions, seed: int, time_limit: float) -> Result:
    """Vector Field Histogram driven by a simulated range sensor."""
    prm = VFHParams(**options.model_dump())
    return _point_planner(problem, lambda f: plan_vfh(problem.world, f, problem.start, problem.goal,
                                                      problem.inflation, prm, Deadline(time_limit)))


class DWAOptions(PlannerOptions):
    v_max: float = Field(0.5, gt=0, le=10, description="largest forward speed (m/s)")
    v_min: float = Field(0.0, ge=-10, le=0, description="largest reverse speed, as a negative number (m/s)")
    w_max: float = Field(1.5, gt=0, le=20, description="largest turn rate |ω| (rad/s)")
    acc_v: float = Field(0.5, gt=0, le=20, description="linear acceleration limit |dv/dt| (m/s²)")
    acc_w: float = Field(2.0, gt=0, le=50, description="angular acceleration limit |dω/dt| (rad/s²)")
    wheel_speed_max: float | None = Field(None, gt=0, le=1000, description=(
        "wheel speed limit (rad/s) of a differential-drive base; None: the (v, ω) box only (unicycle)"))
    dt: float = Field(0.1, gt=0, le=1, description="control period: each (v, ω) is held this long (s)")
    horizon: float = Field(2.0, gt=0, le=20, description="arc simulated per candidate (s), ≥ v_max / acc_v")
    n_v: int = Field(7, ge=2, le=101, description="speed samples across the dynamic window")
    n_w: int = Field(15, ge=2, le=201, description="turn-rate samples across the dynamic window")
    w_heading: float = Field(1.0, ge=0, le=100, description="weight of the heading term (1 − |Δ|/π)")
    w_dist: float = Field(0.4, ge=0, le=100, description="weight of the obstacle-distance term (Fox's dist)")
    w_velocity: float = Field(0.3, ge=0, le=100, description="weight of the velocity term (v / v_max)")
    dist_cap: float = Field(2.0, gt=0, le=100, description="free arc length (m) beyond which more does not count")
    goal_tolerance: float = Field(0.1, gt=0, le=10, description="stop within this distance of the goal (m)")
    max_steps: int = Field(3000, gt=0, le=1_000_000, description="control periods before giving up")

    @model_validator(mode="after")
    def _can_brake_within_horizon(self) -> DWAOptions:
        if self.horizon < self.v_max / self.acc_v:
            raise ValueError(f"horizon {self.horizon:g} s is shorter than the braking time v_max / acc_v = "
                             f"{self.v_max / self.acc_v:g} s: obstacles beyond it could not be braked for")
        if self.dt > self.horizon:
            raise ValueError(f"dt {self.dt:g} s must not exceed the horizon {self.horizon:g} s")
        return self


@_register("mobile.dwa", DWAOptions)
def solve_dwa(problem: MobilePlanProblem, options: DWAOptions, seed: int, time_limit: float) -> Result:
    """Dynamic Window Approach: (v, ω) from the acceleration window each period (deterministic; no seed)."""
    base = problem.base
    deg = base.degrees() if base is not None else None
    if deg is not None and (deg.mobility, deg.steerability) != (2, 0):
        return fail(Status.INFEASIBLE, f"mobile.dwa needs a differential-drive or unicycle base (δm = 2, "
                    f"δs = 0); {base.name} is not one")
    if options.wheel_speed_max is not None and base is None:
        raise ValueError("wheel_speed_max needs the problem's wheeled base")
    free = free_region(problem)
    msg = endpoint_problem(problem, free)
    if msg:
        return fail(Status.INFEASIBLE, msg)
    t0 = time.perf_counter()
    traj = plan_dwa(problem.world, problem.inflation, problem.start, problem.goal,
                    DWAParams(**options.model_dump()), base=base, time_limit=time_limit)
    stats = {"search_time_s": time.perf_counter() - t0, "control_periods": len(traj.controls),
             "goal_error_m": float(np.hypot(*(traj.states[-1, :2] - problem.goal[:2]))),
             "duration_s": float(traj.t[-1])}
    if not traj.reached:
        status = Status.TIMEOUT if traj.reason.startswith("time limit") else Status.FAILED
        return fail(status, traj.reason, **stats)
    return finish(problem, se2=traj.path, drive=(traj.t, traj.states, traj.controls), **stats)


class OmplGeometricOptions(PlannerOptions):
    planner: Literal["RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BKPIECE1", "LBKPIECE1"] = Field(
        "RRTConnect", description="the OMPL geometric planner")
    resolution: float = Field(0.002, ge=1e-6, lt=1, description="state check resolution (fraction of extent)")
    simplify: bool = Field(True, description="OMPL's path simplification after solving")
    step_m: float = Field(0.02, ge=1e-4, description="spacing of the returned states (m)")


def _ompl_geometric(space: str):
    def solve(problem: MobilePlanProblem, options: OmplGeometricOptions, seed: int, time_limit: float) -> Result:
        from .ompl_se2 import plan_geometric

        t0 = time.perf_counter()
        path, stats = plan_geometric(problem, space, options.planner, time_limit, seed, options.resolution,
                                     options.simplify, options.step_m)
        stats["search_time_s"] = time.perf_counter() - t0
        if path is None:
            return fail(Status.TIMEOUT, stats["reason"], **stats)
        return finish(problem, se2=path, **stats)

    solve.__doc__ = f"OMPL SE2 geometric planning in the {space.replace('_', '-')} state space (car-like base)."
    return solve


_register("mobile.ompl.dubins", OmplGeometricOptions)(_ompl_geometric("dubins"))
_register("mobile.ompl.reeds_shepp", OmplGeometricOptions)(_ompl_geometric("reeds_shepp"))
_register("mobile.ompl.se2", OmplGeometricOptions)(_ompl_geometric("se2"))


class OmplControlOptions(PlannerOptions):
    v_max: float = Field(0.5, gt=0, description="largest forward speed (m/s)")
    v_min: float = Field(-0.2, le=0, description="largest reverse speed, ≤ 0 (m/s)")
    w_max: float = Field(1.5, gt=0, description="largest turn rate (rad/s)")
    step_s: float = Field(0.1, ge=1e-3, description="control propagation step (s)")
    goal_tolerance: float = Field(0.3, gt=0, description="goal region (OMPL SE2 distance)")


@_register("mobile.ompl.control", OmplControlOptions)
def solve_ompl_control(problem: MobilePlanProblem, options: OmplControlOptions, seed: int,
                       time_limit: float) -> Result:
    """OMPL control-based RRT with the unicycle (differential-drive) model."""
    from .ompl_se2 import plan_control

    t0 = time.perf_counter()
    path, stats = plan_control(problem, time_limit, seed, options.v_max, options.v_min, options.w_max,
                               options.step_s, options.goal_tolerance)
    stats["search_time_s"] = time.perf_counter() - t0
    if path is None:
        return fail(Status.TIMEOUT, stats["reason"], **stats)
    return finish(problem, se2=path, **stats)


class SmoothOptions(PlannerOptions):
    base_planner: str = Field("mobile.voronoi", description="the mobile planner whose path is smoothed "
                              "(any registered mobile planner but mobile.casadi_smooth)")
    v_max: float = Field(0.5, gt=0, description="largest speed (m/s)")
    kappa_max: float = Field(2.0, gt=0, description="max curvature (1/m)")
    n_intervals: int = Field(60, gt=1, le=2000, description="collocation intervals of the casadi problem")

    @field_validator("base_planner")
    @classmethod
    def _a_mobile_planner(cls, v: str) -> str:
        if v == "mobile.casadi_smooth":
            raise ValueError("base_planner cannot be mobile.casadi_smooth itself")
        if v not in MOBILE_PLANNERS:
            known = ", ".join(sorted(k for k in MOBILE_PLANNERS if k != "mobile.casadi_smooth"))
            raise ValueError(f"unknown mobile planner {v!r}; expected one of {known}")
        return v


@_register("mobile.casadi_smooth", SmoothOptions)
def solve_smooth(problem: MobilePlanProblem, options: SmoothOptions, seed: int, time_limit: float) -> Result:
    """A geometric plan smoothed by casadi into a unicycle trajectory with speed/curvature limits."""
    from .smoothing import smooth_path

    spec = MOBILE_PLANNERS.get(options.base_planner) or get_planner(options.base_planner)
    t0 = time.perf_counter()
    ref = spec.solve(problem, None, seed, time_limit)
    if not ref.solved:
        return fail(ref.status, f"base planner {options.base_planner} failed: {ref.message}")
    xy = ref.solution["path"][:, :2]
    try:
        traj = smooth_path(problem.world, xy, problem.start, problem.goal, robot_radius=problem.robot_radius,
                           margin=problem.clearance_margin, v_max=options.v_max, kappa_max=options.kappa_max,
                           n_intervals=options.n_intervals)
    except RuntimeError as e:
        return fail(Status.FAILED, str(e))
    # search: the base plan (with its own validation) and the smoothing, everything before the final check
    return finish(problem, se2=traj.dense, drive=(traj.t, traj.states, traj.controls), duration_s=float(traj.t[-1]),
                  max_speed=traj.max_speed, max_curvature=traj.max_curvature, ipopt_status=traj.solver_status,
                  search_time_s=time.perf_counter() - t0)
