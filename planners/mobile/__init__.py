"""Mobile-base planning: worlds, FCL validation, the classical planners, control, the Come Here scenario.

Importing this package registers the ``mobile_plan`` planners (``mobile.visibility``, ``mobile.voronoi``,
``mobile.potential``, ``mobile.trapezoidal``, ``mobile.grid_cells``, ``mobile.quadtree``,
``mobile.wavefront``, ``mobile.bug1``, ``mobile.bug2``, ``mobile.vfh``, ``mobile.ompl.dubins``,
``mobile.ompl.reeds_shepp``, ``mobile.ompl.se2``, ``mobile.ompl.control``, ``mobile.casadi_smooth``,
``mobile.dwa``).
OMPL and casadi are imported only when their planners run.
"""

from . import registered  # noqa: F401  (registers the planners)
from .control import (
    ControllerGainError,
    PoseController,
    Simulation,
    TurnMoveTurn,
    WheelDisturbance,
    simulate_pose_control,
    simulate_turn_move_turn,
    track_path,
)
from .dwa import DWAParams, DWATrajectory, plan_dwa
from .problem import MobilePlanProblem
from .validate import FootprintChecker, validate_se2_path
from .world import (
    OccupancyGrid,
    PolygonWorld,
    WorldError,
    box_obstacle,
    disc_obstacle,
    grid_from_world,
    world_from_grid,
)

__all__ = [
    "ControllerGainError",
    "DWAParams",
    "DWATrajectory",
    "FootprintChecker",
    "MobilePlanProblem",
    "OccupancyGrid",
    "PolygonWorld",
    "PoseController",
    "Simulation",
    "TurnMoveTurn",
    "WheelDisturbance",
    "WorldError",
    "box_obstacle",
    "disc_obstacle",
    "grid_from_world",
    "plan_dwa",
    "simulate_pose_control",
    "simulate_turn_move_turn",
    "track_path",
    "validate_se2_path",
    "world_from_grid",
]
