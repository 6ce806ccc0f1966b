"""Planners: the collision scene, validation, the Result contract, the registry and every solver."""

from .registry import PlannerOptions, PlannerSpec, UnknownPlannerError, get_planner, list_planners, register_planner
from .result import Result, Status, Validation

__all__ = [
    "PlannerOptions",
    "PlannerSpec",
    "Result",
    "Status",
    "UnknownPlannerError",
    "Validation",
    "get_planner",
    "list_planners",
    "register_planner",
]
