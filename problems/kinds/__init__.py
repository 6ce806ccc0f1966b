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

from pydantic import BaseModel, ConfigDict

from ..errors import ProblemValidationError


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


def register_kind(name: str, section: type[Section], build: Callable[[Section, BuildContext], Any],
                  summary: str = "") -> None:
    _KINDS[name] = KindSpec(name=name, section=section, build=build, summary=summary)


def get_kind(name: str) -> KindSpec:
    if name not in KIND_MODULES:
        raise ProblemValidationError(f"unknown problem kind {name!r}", field="kind",
                                     expected="one of " + ", ".join(sorted(KIND_MODULES)), got=name)
    if name not in _KINDS:
        import_module(f"{__name__}.{KIND_MODULES[name]}")
    return _KINDS[name]
