"""Problem files, the problem library, the motionkit CLI, comparisons and regression baselines."""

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
