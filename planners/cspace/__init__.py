"""Configuration-space obstacles: arm C-space maps (and Minkowski sums for translating polygons)."""

from .arm_map import CSpaceMap, cell_margin_for, compute_cspace_map
from .minkowski import (
    PolygonError,
    c_obstacle,
    convex_decomposition,
    inflate,
    minkowski_sum,
    minkowski_sum_convex,
    stack_slices,
    theta_slices,
)
from .planner import CSpaceGridOptions, CSpaceProblem, solve_cspace_grid, unpack_map_bits

__all__ = [
    "PolygonError",
    "c_obstacle",
    "convex_decomposition",
    "inflate",
    "minkowski_sum",
    "minkowski_sum_convex",
    "stack_slices",
    "theta_slices",
    "CSpaceGridOptions",
    "CSpaceMap",
    "CSpaceProblem",
    "cell_margin_for",
    "compute_cspace_map",
    "solve_cspace_grid",
    "unpack_map_bits",
]
