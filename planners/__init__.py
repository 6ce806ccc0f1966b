"""Planners: the collision scene, validation, the Result contract, the registry and every solver."""

from .registry import PlannerOptions, PlannerSpec, UnknownPlannerError, get_planner, list_planners, register_planner
from .result import Result, Status, Validation
from .scene import Obstacle, Scene, SceneError, load_stl
from .spheres import SphereChecker, SphereModel
from .validate import (
    ValidationInputError,
    clearance_profile,
    joint_step_for,
    motion_bound,
    validate_configurations,
    validate_path,
    validate_trajectory,
)
from .warmup import warm_up

__all__ = [
    "Obstacle",
    "Scene",
    "SceneError",
    "SphereChecker",
    "SphereModel",
    "ValidationInputError",
    "clearance_profile",
    "joint_step_for",
    "load_stl",
    "motion_bound",
    "validate_configurations",
    "validate_path",
    "validate_trajectory",
    "warm_up",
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
