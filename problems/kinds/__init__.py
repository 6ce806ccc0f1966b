"""Kind-specific sections of problem files, one module per kind.

Each module defines a pydantic ``Section`` (extra keys forbidden) for the part of the file
named after its kind (``ik:``, ``trajectory:``, …) and a ``build(section, ctx)`` that turns
it into the planner-layer problem object, raising ``ProblemValidationError`` with the field
path for anything pydantic cannot check alone (array lengths against the robot's dof, limits).
Modules register themselves with ``register_kind`` and are imported lazily.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..errors import (
    ArrayLengthError,
    FieldTypeError,
    JointLimitError,
    ProblemValidationError,
    UnknownKindError,
)


class Section(BaseModel):
    """Base of every kind section: unknown keys are errors, never ignored."""

    model_config = ConfigDict(extra="forbid")


@dataclass
class BuildContext:
    """What a kind's ``build`` gets besides its section.

    ``robot``: the loaded model (``ArmModel``, a mobile base, or None); ``scene``: the
    planner-layer ``Scene`` or None; ``base_dir``: folder of the problem file, for relative
    paths; ``file``: the file name for error messages; ``name``: the problem's name.
    """

    name: str
    kind: str
    robot: Any = None
    scene: Any = None
    base_dir: Path = field(default_factory=Path.cwd)
    file: str | None = None
    robot_spec: Any = None


@dataclass(frozen=True)
class KindSpec:
    name: str
    section: type[Section]
    build: Callable[[Section, BuildContext], Any]
    summary: str = ""
    # raw section, base dir -> RobotHints or None: what the section says about the robot before it is
    # loaded (a MoveIt request's planning group and start state); None when the kind says nothing
    robot_hints: Callable[[Any, Path], Any] | None = None


_KINDS: dict[str, KindSpec] = {}

# kind name -> module that registers it
KIND_MODULES: dict[str, str] = {
    "ik": "ik",
    "trajectory": "trajectory",
    "time_parameterization": "trajectory",
    "arm_plan": "arm_plan",
    "cspace": "cspace",
    "mobile_plan": "mobile_plan",
}


def register_kind(
    name: str, section: type[Section], build: Callable[[Section, BuildContext], Any], summary: str = "",
    robot_hints: Callable[[Any, Path], Any] | None = None,
) -> None:
    _KINDS[name] = KindSpec(name=name, section=section, build=build, summary=summary, robot_hints=robot_hints)


def get_kind(name: str) -> KindSpec:
    """The registered kind ``name``, importing its module on first use.

    ``UnknownKindError`` for a name that is neither planned (``KIND_MODULES``) nor registered;
    ``ProblemValidationError`` for a planned kind whose module is not installed yet.
    """
    if name in _KINDS:
        return _KINDS[name]
    if name not in KIND_MODULES:
        known = sorted(set(KIND_MODULES) | set(_KINDS))
        raise UnknownKindError(
            f"unknown problem kind {name!r}", field="kind", expected="one of " + ", ".join(known), got=name
        )
    module = f"{__name__}.{KIND_MODULES[name]}"
    try:
        import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise
        raise ProblemValidationError(
            f"problem kind {name!r} is not available in this installation (no module {module})",
            field="kind",
            got=name,
        ) from None
    if name not in _KINDS:
        raise ProblemValidationError(
            f"module {module} does not register kind {name!r}", field="kind", got=name
        )
    return _KINDS[name]


def list_kinds() -> list[str]:
    """Every planned or registered kind name, sorted."""
    return sorted(set(KIND_MODULES) | set(_KINDS))


def check_vector(values: Any, n: int, field: str) -> np.ndarray:
    """``values`` as a float (n,) array; ``ArrayLengthError`` / ``FieldTypeError`` naming ``field`` otherwise.

    Use it in ``build`` for anything whose length depends on the robot (joint vectors: n = dof).
    """
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FieldTypeError(
            "not a list of numbers", field=field, expected=f"{n} numbers", got=values
        ) from None
    if arr.ndim != 1:
        raise FieldTypeError(
            "not a flat list of numbers", field=field, expected=f"{n} numbers", got=values
        ) from None
    if arr.shape[0] != n:
        raise ArrayLengthError(
            "wrong number of entries", field=field, expected=f"{n} numbers", got=int(arr.shape[0])
        )
    if not np.all(np.isfinite(arr)):
        raise FieldTypeError("non-finite value", field=field, expected=f"{n} finite numbers", got=values)
    return arr


def check_in_limits(robot: Any, q: Any, field: str) -> np.ndarray:
    """``q`` checked against ``robot.limits`` (inclusive, the limits' own tolerance); returns (dof,) array.

    Raises ``ArrayLengthError`` for a wrong length and ``JointLimitError`` naming the first
    joint outside its position limits (``field[i]``, the joint's name, value and range).
    """
    q = check_vector(q, robot.dof, field)
    bad = robot.limits.violations(q)
    if bad:
        i, value, lo, hi = bad[0]
        names = getattr(robot, "joint_names", ())
        joint = f" ({names[i]})" if i < len(names) else ""
        more = f"; {len(bad) - 1} more joint(s) outside their limits" if len(bad) > 1 else ""
        raise JointLimitError(
            f"joint {i}{joint} outside its position limits{more}",
            field=f"{field}[{i}]",
            expected=f"a value in [{lo:.6g}, {hi:.6g}]",
            got=value,
        )
    return q


def require_robot(ctx: BuildContext) -> Any:
    """The context's robot, or ``ProblemValidationError`` on ``robot`` when the file names none."""
    if ctx.robot is None:
        raise ProblemValidationError(
            f"problem kind {ctx.kind!r} needs a robot",
            field="robot",
            expected="a robot name (see `motionkit list robots`)",
            file=ctx.file,
        )
    return ctx.robot
