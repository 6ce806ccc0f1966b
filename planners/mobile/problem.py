"""The planner-layer ``mobile_plan`` problem: a planar world, a base footprint, start and goal poses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...robots.mobile import MobileBase, circumscribed_radius
from .world import OccupancyGrid, PolygonWorld, WorldError


@dataclass
class MobilePlanProblem:
    """Plan a base from ``start`` to ``goal`` (each (x m, y m, yaw rad)) in ``world``.

    ``footprint``: (N, 2) polygon in the robot frame (m). ``base``: its wheels (optional; used by the
    controller and to pick a motion model). ``grid``: set when the map came as an occupancy grid; grid
    planners then use it as is. ``clearance_margin`` (m) is added to the footprint's circumscribed radius
    when point-robot planners grow the obstacles. ``turning_radius`` (m) is the car's minimum radius.
    """

    world: PolygonWorld
    start: np.ndarray
    goal: np.ndarray
    footprint: np.ndarray
    base: MobileBase | None = None
    grid: OccupancyGrid | None = None
    turning_radius: float = 0.5
    clearance_margin: float = 0.02
    name: str = ""

    def __post_init__(self) -> None:
        self.start = np.asarray(self.start, dtype=float).reshape(-1)
        self.goal = np.asarray(self.goal, dtype=float).reshape(-1)
        for label, v in (("start", self.start), ("goal", self.goal)):
            if v.shape == (2,):
                v = np.append(v, 0.0)
                setattr(self, label, v)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise WorldError(f"{label} must be (x, y, yaw) finite numbers, got {v.tolist()}")
        self.footprint = np.asarray(self.footprint, dtype=float)
        if self.footprint.ndim != 2 or self.footprint.shape[1] != 2 or len(self.footprint) < 3:
            raise WorldError(f"footprint must be an (N>=3, 2) polygon, got shape {self.footprint.shape}")
        if self.turning_radius <= 0:
            raise WorldError(f"turning_radius must be > 0 m, got {self.turning_radius}")

    @property
    def robot_radius(self) -> float:
        """Circumscribed radius of the footprint about the reference point (m)."""
        return circumscribed_radius(self.footprint)

    @property
    def inflation(self) -> float:
        """Radius (m) by which point-robot planners grow the obstacles: any heading is then safe."""
        return self.robot_radius + self.clearance_margin
