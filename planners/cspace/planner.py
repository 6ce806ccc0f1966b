"""The ``cspace`` problem kind: compute an arm's C-space map and, optionally, a grid path on it."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from motionkit.robots.model import ArmModel
from pydantic import Field

from ..budget import Deadline, check_memory
from ..payloads import CSpaceGrid
from ..registry import OptionMismatchError, PlannerOptions, register_planner
from ..result import Result, Status, Validation
from .arm_map import CSpaceMap, cell_margin_for, compute_cspace_map


@dataclass
class CSpaceProblem:
    """An arm, its obstacles and the joints to map.

    ``start``/``goal`` give values of the mapped ``joints`` only (rad); the other joints
    stay at ``fixed`` (dof,), default the robot's home.
    """

    robot: ArmModel
    obstacles: list = field(default_factory=list)
    joints: tuple[int, ...] = (0, 1)
    fixed: np.ndarray | None = None
    start: np.ndarray | None = None
    goal: np.ndarray | None = None
    scene: object = None
    name: str = ""


class CSpaceGridOptions(PlannerOptions):
    """Options of ``cspace.grid``.

    ``resolution``: cells per joint; ``conservative``: grow every shape by the cell margin
    so a path through free cells is free between cell centres too; ``connectivity``: 8
    (or 26 in 3-D; the default, None, is every neighbour) for diagonal moves, 4 (6) for axis
    moves only; ``spot_checks``: cells re-checked with FCL to validate the map.
    """

    resolution: int = Field(180, ge=2, description="cells per mapped joint; memory-checked (cells = resolution^joints)")
    conservative: bool = Field(True, description="grow every shape by the cell margin")
    connectivity: Literal[2, 4, 6, 8, 26] | None = Field(  # which of them fit the joints: check_cspace_size
        None, description="grid moves: 2 (1 joint); 4 or 8 (2 joints); 6 or 26 (3 joints); None: every "
        "neighbour (2, 8 or 26)")
    spot_checks: int = Field(200, ge=0, le=100_000, description="random cells re-checked with FCL")


MAP_BYTES_PER_CELL = 40
"""A map cell: its joint values (8 B per joint), the collision flag, the chunk's configurations."""
PATH_BYTES_PER_CELL_MOVE = 60
"""The grid path's sparse graph: per cell and move, neighbour indices, flags, CSR entry and weight."""

_CONNECTIVITY = {1: (2,), 2: (4, 8), 3: (6, 26)}


def check_cspace_size(problem: CSpaceProblem, options: CSpaceGridOptions) -> None:
    """Refuse a grid the run cannot hold (``budget.MemoryEstimateError`` on ``resolution``) and a
    ``connectivity`` that does not fit the number of mapped joints (``ValueError``)."""
    n = len(problem.joints)
    if options.connectivity is not None and options.connectivity not in _CONNECTIVITY[n]:
        raise OptionMismatchError("connectivity", f"connectivity {options.connectivity} does not fit {n} mapped "
                                  f"joint(s): expected {' or '.join(map(str, _CONNECTIVITY[n]))}")
    cells = float(options.resolution) ** n
    per_cell = MAP_BYTES_PER_CELL + 8 * n
    if problem.start is not None and problem.goal is not None:
        per_cell += PATH_BYTES_PER_CELL_MOVE * (options.connectivity or _CONNECTIVITY[n][-1])
    check_memory("resolution", cells * per_cell, f"a C-space grid of {options.resolution}^{n} = {cells:.3g} cells")


def _pack(mask: np.ndarray) -> dict:
    import base64

    return {"shape": list(mask.shape), "packed_bits_b64": base64.b64encode(np.packbits(mask.reshape(-1))).decode()}


def unpack_map_bits(d: dict) -> np.ndarray:
    """The boolean grid stored by ``cspace.grid`` in ``solution['colliding']``."""
    import base64

    shape = tuple(d["shape"])
    bits = np.unpackbits(np.frombuffer(base64.b64decode(d["packed_bits_b64"]), np.uint8))
    return bits[: int(np.prod(shape))].astype(bool).reshape(shape)


def _spot_check(problem: CSpaceProblem, cmap: CSpaceMap, scene, n: int, seed: int) -> dict:
    """Compare ``n`` random cells of a margin-free map with FCL."""
    rng = np.random.default_rng(seed)
    idx = np.column_stack([rng.integers(0, s, n) for s in cmap.shape])
    Q = cmap.configurations(idx)
    fcl_hit = np.asarray(scene.in_collision_batch(Q))
    map_hit = cmap.colliding[tuple(idx.T)]
    return {"cells": int(n), "agree": int((fcl_hit == map_hit).sum()),
            "map_free_fcl_colliding": int((~map_hit & fcl_hit).sum())}


@register_planner("cspace.grid", kinds=("cspace",), options=CSpaceGridOptions, precheck=check_cspace_size)
def solve_cspace_grid(problem: CSpaceProblem, options: CSpaceGridOptions, seed: int, time_limit: float) -> Result:
    """C-space map on a grid, checked against FCL, plus a shortest grid path when start/goal are given."""
    from ..scene import Scene
    from ..validate import validate_path

    robot = problem.robot
    scene = problem.scene if problem.scene is not None else Scene(problem.obstacles, robot=robot)
    obstacles = list(problem.obstacles) or list(scene.obstacles)
    n = len(problem.joints)
    fixed = robot.home.copy() if problem.fixed is None else np.asarray(problem.fixed, float)
    deadline = Deadline(time_limit)
    exact = compute_cspace_map(robot, obstacles, problem.joints, options.resolution, fixed, scene=scene,
                               deadline=deadline)
    cmap = exact
    if options.conservative and exact.stats["method"] == "exact":
        margin = cell_margin_for(robot, exact.axes, problem.joints)
        cmap = compute_cspace_map(robot, obstacles, problem.joints, options.resolution, fixed, margin_m=margin,
                                  deadline=deadline)
    checks = _spot_check(problem, exact, scene, options.spot_checks, seed)
    grid = CSpaceGrid(joints=list(problem.joints), axes=[[float(a[0]), float(a[-1]), len(a)] for a in cmap.axes],
                      colliding=_pack(cmap.colliding), free_fraction=cmap.free_fraction,
                      exact_free_fraction=exact.free_fraction, margin_m=cmap.margin_m)
    solution = grid.to_dict()
    stats = {"compute_s": exact.stats["compute_s"], "method": exact.stats["method"], "cells": exact.stats["cells"],
             "free_fraction": cmap.free_fraction, "spot_check": checks}
    map_ok = checks["agree"] == checks["cells"]
    if problem.start is None or problem.goal is None:
        validation = Validation(valid=map_ok, collision_free=None, within_limits=True,
                                checked_at=f"fcl spot check of {checks['cells']} cells", details=checks)
        status = Status.SOLVED if map_ok else Status.FAILED
        msg = "map computed" if map_ok else "map disagrees with FCL on spot-checked cells"
        return Result(status=status, planner="cspace.grid", message=msg, solution=solution, validation=validation,
                      stats=stats)
    start = np.asarray(problem.start, float).reshape(n)
    goal = np.asarray(problem.goal, float).reshape(n)
    deadline.check("the C-space map, before its grid path")
    path_values = cmap.plan(start, goal, options.connectivity or _CONNECTIVITY[n][-1])
    if path_values is None:
        blocked = [name for name, v in (("start", start), ("goal", goal)) if cmap.colliding[cmap.index_of(v)]]
        status = Status.INFEASIBLE if blocked else Status.FAILED
        msg = (f"{' and '.join(blocked)} in a C-obstacle cell" if blocked
               else "no free grid path between start and goal")
        return Result(status=status, planner="cspace.grid", message=msg, solution=solution, stats=stats)
    path = np.tile(fixed, (len(path_values), 1))
    path[:, list(problem.joints)] = path_values
    validation = validate_path(scene, path)
    solution = replace(grid, path=path).to_dict()
    stats["path_length_rad"] = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    stats["waypoints"] = len(path)
    status = Status.SOLVED if validation.valid and map_ok else Status.FAILED
    msg = "grid path found" if status == Status.SOLVED else "grid path failed validation"
    return Result(status=status, planner="cspace.grid", message=msg, solution=solution, validation=validation,
                  stats=stats)
