"""Arm motion planning: sampling planners (ours and OMPL's), shortcutting, FCL-validated paths.

Importing this package registers the ``arm_plan`` planners (``arm.rrt_connect``,
``arm.ompl.*``, ``arm.trajopt``); OMPL and casadi are imported only when a planner runs.
"""

from . import sampling, trajopt
from .motion_check import MotionChecker
from .problem import ArmPlanProblem, ArmProblemError, JointGoal, PoseGoal
from .search import Search, SearchOutcome, SearchRequest
from .shortcut import path_length, shortcut_path

__all__ = [
    "ArmPlanProblem",
    "ArmProblemError",
    "JointGoal",
    "MotionChecker",
    "PoseGoal",
    "Search",
    "SearchOutcome",
    "SearchRequest",
    "path_length",
    "sampling",
    "shortcut_path",
    "trajopt",
]
