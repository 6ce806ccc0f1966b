"""Planners: the collision scene, validation, the Result contract, the registry and every solver.

The names below are imported on first use (PEP 562): ``import motionkit.planners.registry``
(``motionkit list planners``) does not import FCL, the scene or the validator.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from motionkit.robots._lazy import lazy_exports

if TYPE_CHECKING:  # the names, for type checkers and readers; imported on first use below
    from .registry import (
        PlannerOptions,
        PlannerSpec,
        UnknownPlannerError,
        get_planner,
        list_planners,
        register_planner,
    )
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

# Each public name and the submodule that defines it: importing the package imports none of them.
_EXPORTS = {
    "PlannerOptions": "registry",
    "PlannerSpec": "registry",
    "UnknownPlannerError": "registry",
    "get_planner": "registry",
    "list_planners": "registry",
    "register_planner": "registry",
    "Result": "result",
    "Status": "result",
    "Validation": "result",
    "Obstacle": "scene",
    "Scene": "scene",
    "SceneError": "scene",
    "load_stl": "scene",
    "SphereChecker": "spheres",
    "SphereModel": "spheres",
    "ValidationInputError": "validate",
    "clearance_profile": "validate",
    "joint_step_for": "validate",
    "motion_bound": "validate",
    "validate_configurations": "validate",
    "validate_path": "validate",
    "validate_trajectory": "validate",
    "warm_up": "warmup",
}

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


# Each public name is imported from its submodule on first use (PEP 562), then kept here.
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
