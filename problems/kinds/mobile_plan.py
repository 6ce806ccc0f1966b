"""The ``mobile_plan:`` section: a planar map, a wheeled base (preset or footprint), start and goal.

```yaml
kind: mobile_plan
planners: [{id: mobile.visibility}, {id: mobile.wavefront, options: {connectivity: 8}}]
mobile_plan:
  base: {preset: differential_drive, params: {half_axle: 0.2}}   # robots/mobile.py PRESETS
  footprint: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]  # optional override (m, robot frame)
  world:
    bounds: [0, 0, 10, 8]                                          # xmin, ymin, xmax, ymax (m)
    obstacles:
      - {polygon: [[1, 1], [2, 1], [2, 3]]}
      - {box: {center: [5, 4], size: [1, 2], yaw: 0.3}}
      - {disc: {center: [8, 2], radius: 0.5}}
    grid: {rows: ["..#", "...", "#.."], resolution: 1.0, origin: [0, 0]}   # instead of obstacles
  start: [1, 1, 0]            # x m, y m, yaw rad
  goal: [9, 7, 1.57]
  turning_radius: 0.5         # m, for Dubins / Reeds-Shepp
  clearance_margin: 0.02      # m, added to the footprint radius when obstacles are grown
```
Grid ``rows`` are strings, ``#`` occupied and ``.`` free; the first string is the top row (largest y).
Box, cylinder and sphere obstacles of the shared ``scene:`` are added by their outline in the plane
(boxes must be upright: rotated about z only).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from motionkit.planners.cspace.minkowski import PolygonError
from motionkit.planners.mobile.problem import MobilePlanProblem
from motionkit.planners.mobile.world import (
    OccupancyGrid,
    PolygonWorld,
    WorldError,
    box_obstacle,
    disc_obstacle,
    world_from_grid,
)
from pydantic import Field, model_validator

from ..errors import ProblemValidationError
from ..types import NonNegativeNumber, Number, PositiveNumber, Vector
from . import BuildContext, Section, check_vector, register_kind

Point2 = Vector


class BoxSpec(Section):
    center: Point2
    size: Point2
    yaw: Number = 0.0


class DiscSpec(Section):
    center: Point2
    radius: PositiveNumber


class ObstacleSpec(Section):
    polygon: list[Point2] | None = None
    box: BoxSpec | None = None
    disc: DiscSpec | None = None

    @model_validator(mode="after")
    def _one_shape(self) -> ObstacleSpec:
        if sum(v is not None for v in (self.polygon, self.box, self.disc)) != 1:
            raise ValueError("give exactly one of polygon, box, disc")
        return self


class GridSpec(Section):
    rows: list[str] = Field(min_length=1)
    resolution: PositiveNumber = 1.0
    origin: Point2 = Field(default_factory=lambda: [0.0, 0.0])


class WorldSpec(Section):
    bounds: Vector | None = None
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    grid: GridSpec | None = None


class BaseSpec(Section):
    preset: Literal["differential_drive", "tricycle", "car", "omni_three_swedish", "mecanum", "two_steer",
                    "omni_steer", "four_wheel_steered"] = "differential_drive"
    params: dict[str, Number] = Field(default_factory=dict)


class MobilePlanSection(Section):
    base: BaseSpec = Field(default_factory=BaseSpec)
    footprint: list[Point2] | None = None
    world: WorldSpec
    start: Vector
    goal: Vector
    turning_radius: PositiveNumber = 0.5
    clearance_margin: NonNegativeNumber = 0.02


def _grid(spec: GridSpec, file: str | None) -> OccupancyGrid:
    """The occupancy grid of ``rows`` (first string = top row), read as one byte string: a
    1000 x 1000 map costs about a millisecond instead of a per-character Python loop's ~40 ms."""
    rows = spec.rows
    widths = {len(r) for r in rows}
    if len(widths) != 1:
        raise ProblemValidationError("grid rows differ in length", field="mobile_plan.world.grid.rows",
                                     expected="strings of equal length", got=sorted(widths), file=file)
    text = "".join(rows)
    if text.count("#") + text.count(".") != len(text):
        raise ProblemValidationError("unknown grid characters", field="mobile_plan.world.grid.rows",
                                     expected="'#' (occupied) and '.' (free)", got=sorted(set(text) - {"#", "."}),
                                     file=file)
    # Only '#' and '.' are left, so the text is ASCII: one byte per cell.
    occ = (np.frombuffer(text.encode("ascii"), np.uint8) == ord("#")).reshape(len(rows), len(rows[0]))[::-1]
    origin = check_vector(spec.origin, 2, "mobile_plan.world.grid.origin")
    return OccupancyGrid(occ, spec.resolution, (float(origin[0]), float(origin[1])))


def _scene_outlines(ctx: BuildContext) -> list:
    from motionkit.robots.geometry import Box, Cylinder, Sphere

    out = []
    for ob in getattr(ctx.scene, "obstacles", ()) or ():
        T = np.asarray(ob.pose)
        c = (float(T[0, 3]), float(T[1, 3]))
        if isinstance(ob.shape, Box):
            if abs(T[2, 2] - 1.0) > 1e-9:
                raise ProblemValidationError("a box used by a mobile problem must be upright (yaw only)",
                                             field=f"scene.obstacles[{ob.name}].pose", file=ctx.file)
            out.append(box_obstacle(c, ob.shape.size[:2], math.atan2(T[1, 0], T[0, 0])))
        elif isinstance(ob.shape, Sphere | Cylinder):
            out.append(disc_obstacle(c, ob.shape.radius, 32))
        else:
            raise ProblemValidationError(f"{type(ob.shape).__name__} obstacles have no planar outline here",
                                         field=f"scene.obstacles[{ob.name}]", expected="box, sphere or cylinder",
                                         file=ctx.file)
    return out


def build(section: MobilePlanSection, ctx: BuildContext) -> MobilePlanProblem:
    from motionkit.robots.mobile import load_base

    f = ctx.file
    try:
        base = load_base(section.base.preset, **section.base.params)
    except (TypeError, ValueError) as e:
        raise ProblemValidationError(f"bad base parameters: {e}", field="mobile_plan.base.params", file=f) from None
    footprint = base.footprint
    if section.footprint is not None:
        footprint = np.asarray([check_vector(p, 2, f"mobile_plan.footprint[{i}]")
                                for i, p in enumerate(section.footprint)])
    ws = section.world
    grid = None
    obstacles = []
    for i, o in enumerate(ws.obstacles):
        field = f"mobile_plan.world.obstacles[{i}]"
        if o.polygon is not None:
            obstacles.append(np.asarray([check_vector(p, 2, f"{field}.polygon") for p in o.polygon]))
        elif o.box is not None:
            c = check_vector(o.box.center, 2, f"{field}.box.center")
            s = check_vector(o.box.size, 2, f"{field}.box.size")
            if np.any(s <= 0):
                raise ProblemValidationError("box sizes must be > 0", field=f"{field}.box.size", got=s.tolist())
            obstacles.append(box_obstacle(tuple(c), tuple(s), o.box.yaw))
        else:
            c = check_vector(o.disc.center, 2, f"{field}.disc.center")
            obstacles.append(disc_obstacle(tuple(c), o.disc.radius, 32))
    obstacles += _scene_outlines(ctx)
    try:
        if ws.grid is not None:
            if ws.obstacles:
                raise ProblemValidationError("give a grid or obstacles, not both", field="mobile_plan.world", file=f)
            grid = _grid(ws.grid, f)
            world = world_from_grid(grid)
            if obstacles:
                world = PolygonWorld(world.bounds, world.obstacles + tuple(obstacles))
        else:
            if ws.bounds is None:
                raise ProblemValidationError("a polygon world needs bounds", field="mobile_plan.world.bounds",
                                             expected="[xmin, ymin, xmax, ymax]", file=f)
            b = check_vector(ws.bounds, 4, "mobile_plan.world.bounds")
            world = PolygonWorld(tuple(b), tuple(obstacles))
        start = check_vector(section.start, 3, "mobile_plan.start")
        goal = check_vector(section.goal, 3, "mobile_plan.goal")
        return MobilePlanProblem(world=world, start=start, goal=goal, footprint=footprint, base=base, grid=grid,
                                 turning_radius=section.turning_radius, clearance_margin=section.clearance_margin,
                                 name=ctx.name)
    except (WorldError, PolygonError) as e:
        raise ProblemValidationError(str(e), field="mobile_plan.world", file=f) from None


register_kind("mobile_plan", MobilePlanSection, build,
              "plan a wheeled base through a planar polygon or grid map (start/goal poses)")
