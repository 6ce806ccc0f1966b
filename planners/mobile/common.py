"""What every mobile planner shares: grown free space, start/goal checks, and the validated Result."""

from __future__ import annotations

import time

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..payloads import MobilePath
from ..result import Result, Status
from .paths import path_length, with_headings
from .problem import MobilePlanProblem
from .validate import validate_se2_path


def free_region(problem: MobilePlanProblem) -> Polygon | MultiPolygon:
    """Free space of the reference point: obstacles grown by the footprint's radius + margin.

    Computed once per world and growth (shapely geometries are immutable): the planners of one
    problem share it."""
    cache = problem.world.__dict__.setdefault("_free", {})
    r = problem.inflation
    if r not in cache:
        if len(cache) > 8:
            cache.clear()
        cache[r] = problem.world.free_space(r)
    return cache[r]


def endpoint_problem(problem: MobilePlanProblem, free: Polygon | MultiPolygon) -> str | None:
    """A message when the start or goal lies outside ``free`` (then no planner can succeed)."""
    for label, p in (("start", problem.start), ("goal", problem.goal)):
        if not shapely.intersects_xy(free, p[0], p[1]):
            return (f"{label} ({p[0]:.3f}, {p[1]:.3f}) is within {problem.inflation:.3f} m of an obstacle "
                    f"or the map edge (footprint radius + margin)")
    return None


def fail(status: Status, message: str, **stats) -> Result:
    return Result(status=status, planner="", message=message, stats=stats, problem="")


def finish(problem: MobilePlanProblem, *, xy: np.ndarray | None = None, se2: np.ndarray | None = None,
           eps_m: float = 0.01, drive: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
           **stats) -> Result:
    """Turn a planner's path into a validated Result (its solution a ``payloads.MobilePath``).

    ``xy`` (M, 2) point-robot paths get headings along the segments (turn in place at vertices, the
    start/goal yaw at the ends); ``se2`` (M, 3) paths are used as they are. Either way the footprint is
    checked along the whole motion by FCL; a path that fails is returned with status ``failed``.
    ``drive``: for planners that drive the base in time, (times (K+1,) s, poses (K+1, 3) x, y, θ at
    those instants, controls (K, 2) of v m/s, ω rad/s), kept in the solution beside the path.
    """
    if se2 is None:
        if xy is None:
            raise ValueError("finish() needs xy or se2")
        se2 = with_headings(np.asarray(xy, dtype=float), float(problem.start[2]), float(problem.goal[2]))
    se2 = np.asarray(se2, dtype=float)
    t0 = time.perf_counter()
    v = validate_se2_path(problem.world, problem.footprint, se2, eps_m=eps_m)
    stats = {"path_length_m": path_length(se2), "waypoints": len(se2), **stats,
             "validation_time_s": time.perf_counter() - t0}
    status = Status.SOLVED if v.valid else Status.FAILED
    msg = "" if v.valid else f"path failed FCL validation at segment {v.details.get('segment')}"
    times, poses, controls = drive if drive is not None else (None, None, None)
    solution = MobilePath(se2, times=times, positions=poses, controls=controls)
    return Result(status=status, planner="", message=msg, solution=solution.to_dict(), validation=v, stats=stats,
                  problem=problem.name)
