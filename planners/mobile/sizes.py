"""Memory estimates of the mobile planners' working arrays, checked before anything is allocated.

Each ``*_bytes`` function returns an upper-end estimate (bytes) from the problem and one size
option; ``check_*`` raises ``budget.MemoryEstimateError`` naming that option when the estimate
is above ``budget.MEMORY_BUDGET_BYTES``. The per-item costs were read off the code that
allocates (numpy arrays per cell, a shapely box per cell, the sparse graph's edges), rounded up.
"""

from __future__ import annotations

import math

import shapely

from ..budget import check_memory
from .problem import MobilePlanProblem

RASTER_BYTES_PER_CELL = 200
"""``grid_from_world`` (cell indices, centres, edge distances) plus the wavefront's queue and
distances or the potential field's distance transform and gradients: about 200 B a cell."""

SHAPELY_BYTES_PER_CELL = 1000
"""``grid_cells``: one shapely box per cell (~0.5 kB) plus its 8-connected sparse graph."""

QUADTREE_BYTES_PER_BOUNDARY_CELL = 8000
"""``quadtree``: the leaves along the free boundary at the smallest size, with their parents
and their unit edge pieces (a few shapely boxes and ~20 index arrays' entries each)."""

VORONOI_BYTES_PER_SAMPLE = 1000
"""``voronoi``: a boundary sample, its Voronoi vertices and ridges (scipy/qhull)."""

VISIBILITY_BYTES_PER_PAIR = 200
"""``visibility``: per vertex pair, the pair's indices, tangency tests and gathered coordinates."""

VFH_BYTES_PER_BEAM_ITEM = 64
"""``vfh``: per (beam, segment) and per (beam, sector) pair, the ray-cast and histogram temporaries."""


def free_boundary_m(problem: MobilePlanProblem) -> float:
    """Length (m) of the free region's boundary, estimated without growing the obstacles: the map's
    perimeter plus the obstacles' outline, plus 2π·r per obstacle for the growth by r."""
    x0, y0, x1, y1 = problem.world.bounds
    grow = 2 * math.pi * problem.inflation * len(problem.world.obstacles)
    return 2 * ((x1 - x0) + (y1 - y0)) + problem.world.obstacle_union.length + grow


def free_vertices(problem: MobilePlanProblem) -> int:
    """Vertices of the free region plus start and goal, estimated from the obstacles' outline: a
    mitred growth at most doubles a corner (a bevel), the map adds 4."""
    union = problem.world.obstacle_union
    return 2 + 4 + 2 * (len(shapely.get_coordinates(union)) if not union.is_empty else 0)


def grid_cells(problem: MobilePlanProblem, cell_m: float) -> float:
    """Number of square cells of side ``cell_m`` covering the map's bounds."""
    x0, y0, x1, y1 = problem.world.bounds
    return math.ceil((x1 - x0) / cell_m) * math.ceil((y1 - y0) / cell_m)


def check_raster(problem: MobilePlanProblem, resolution_m: float, option: str) -> None:
    """The occupancy raster of the wavefront and potential planners at ``resolution_m``."""
    n = grid_cells(problem, resolution_m)
    check_memory(option, n * RASTER_BYTES_PER_CELL, f"a grid of {n:.3g} cells of {resolution_m:g} m")


def check_shapely_cells(problem: MobilePlanProblem, cell_m: float, option: str) -> None:
    n = grid_cells(problem, cell_m)
    check_memory(option, n * SHAPELY_BYTES_PER_CELL, f"{n:.3g} shapely cells of {cell_m:g} m")


def check_quadtree(problem: MobilePlanProblem, boundary_m: float, min_cell_m: float, option: str) -> None:
    """``boundary_m``: length of the free region's boundary (m); the leaves at ``min_cell_m`` line it."""
    n = boundary_m / min_cell_m
    check_memory(option, n * QUADTREE_BYTES_PER_BOUNDARY_CELL,
                 f"a quadtree with about {n:.3g} smallest cells along {boundary_m:.3g} m of boundary")


def check_voronoi(boundary_m: float, spacing_m: float, option: str) -> None:
    n = boundary_m / spacing_m
    check_memory(option, n * VORONOI_BYTES_PER_SAMPLE, f"a Voronoi diagram of {n:.3g} boundary samples")


def check_visibility(n_vertices: int) -> None:
    """The visibility graph tests every pair of the free region's vertices (no option sets their
    number: the map does, so the error names ``mobile_plan.world``)."""
    pairs = n_vertices * (n_vertices - 1) / 2
    check_memory(None, pairs * VISIBILITY_BYTES_PER_PAIR,
                 f"a visibility graph over {n_vertices} vertices ({pairs:.3g} pairs)",
                 problem_field="mobile_plan.world")


def check_vfh(n_beams: int, n_segments: int, n_sectors: int, option: str) -> None:
    items = float(n_beams) * (n_segments + n_sectors)
    check_memory(option, items * VFH_BYTES_PER_BEAM_ITEM,
                 f"{n_beams} beams against {n_segments} segments and {n_sectors} sectors")
