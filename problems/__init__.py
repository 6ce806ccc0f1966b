"""Problem files, the problem library, the motionkit CLI, comparisons and regression baselines.

The names below are imported on first use (PEP 562), so importing one submodule (the CLI's
``errors``, say) does not import the loader, pydantic's models or the planners.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from motionkit.robots._lazy import lazy_exports

if TYPE_CHECKING:  # the names, for type checkers and readers; imported on first use below
    from .errors import (
        ArrayLengthError,
        FieldTypeError,
        FormatVersionError,
        JointLimitError,
        MissingFieldError,
        PlannerOptionsError,
        ProblemError,
        ProblemFileNotFoundError,
        ProblemSyntaxError,
        ProblemValidationError,
        QuaternionNormError,
        UnknownKeyError,
        UnknownKindError,
        UnknownOptionError,
        UnknownPlannerIdError,
        UnknownRobotError,
    )
    from .loader import LoadedProblem, load_problem, load_problem_text
    from .moveit import (
        MoveItRequest,
        extract_mbm,
        load_moveit_problem,
        load_moveit_request,
        load_moveit_scene,
        mbm_problems,
    )
    from .run import solve_problem
    from .schema import ProblemFile
    from .types import PoseSpec

# Each public name and the submodule that defines it: importing the package imports none of them.
_EXPORTS = {
    "ArrayLengthError": "errors",
    "FieldTypeError": "errors",
    "FormatVersionError": "errors",
    "JointLimitError": "errors",
    "MissingFieldError": "errors",
    "PlannerOptionsError": "errors",
    "ProblemError": "errors",
    "ProblemFileNotFoundError": "errors",
    "ProblemSyntaxError": "errors",
    "ProblemValidationError": "errors",
    "QuaternionNormError": "errors",
    "UnknownKeyError": "errors",
    "UnknownKindError": "errors",
    "UnknownOptionError": "errors",
    "UnknownPlannerIdError": "errors",
    "UnknownRobotError": "errors",
    "LoadedProblem": "loader",
    "load_problem": "loader",
    "load_problem_text": "loader",
    "MoveItRequest": "moveit",
    "extract_mbm": "moveit",
    "load_moveit_problem": "moveit",
    "load_moveit_request": "moveit",
    "load_moveit_scene": "moveit",
    "mbm_problems": "moveit",
    "solve_problem": "run",
    "ProblemFile": "schema",
    "PoseSpec": "types",
}

__all__ = [
    "ArrayLengthError",
    "FieldTypeError",
    "FormatVersionError",
    "JointLimitError",
    "LoadedProblem",
    "MissingFieldError",
    "MoveItRequest",
    "PlannerOptionsError",
    "PoseSpec",
    "ProblemError",
    "ProblemFile",
    "ProblemFileNotFoundError",
    "ProblemSyntaxError",
    "ProblemValidationError",
    "QuaternionNormError",
    "UnknownKeyError",
    "UnknownKindError",
    "UnknownOptionError",
    "UnknownPlannerIdError",
    "UnknownRobotError",
    "extract_mbm",
    "load_moveit_problem",
    "load_moveit_request",
    "load_moveit_scene",
    "load_problem",
    "load_problem_text",
    "mbm_problems",
    "solve_problem",
]


# Each public name is imported from its submodule on first use (PEP 562), then kept here.
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
