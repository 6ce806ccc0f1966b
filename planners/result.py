"""The Result every planner returns, and its JSON form (documented in docs/FORMATS.md)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from enum import Enum, StrEnum
from typing import Any

import numpy as np

from .payloads import RESULT_FORMAT, Figures, upgrade_v1


class Status(StrEnum):
    """How a run ended. Only ``SOLVED`` carries a solution that passed validation."""

    SOLVED = "solved"
    FAILED = "failed"
    INFEASIBLE = "infeasible"
    TIMEOUT = "timeout"
    ERROR = "error"


@dataclass
class Validation:
    """The final check of a solution.

    ``valid`` is True only when every configuration is within limits and the motion is
    collision-free. ``min_clearance_m`` is the smallest robot–obstacle/self signed distance
    over the validated motion (m; for a path, along every segment, not only at its waypoints;
    for a colliding one, the deepest penetration found, negative; ``None`` when not computed).
    Where it occurs: ``min_clearance_segment`` (waypoint i → i + 1), ``min_clearance_fraction``
    along that segment in [0, 1], ``min_clearance_time_s`` (trajectories: the time of that
    instant), ``min_clearance_pair`` (the two geometry/obstacle names), and
    ``min_clearance_bound_m``: no instant of the motion is closer than this (m; the search's
    certificate, at most the tolerance below ``min_clearance_m``; ``None`` when not certified).
    Fields that do not apply (a set of configurations, a mobile base) stay ``None``.
    ``checked_at`` says how: e.g. ``"fcl:discrete(eps=0.005 m)+continuous(...)"`` or ``"limits-only"``.
    """

    valid: bool
    collision_free: bool | None = None
    min_clearance_m: float | None = None
    within_limits: bool | None = None
    checked_at: str = ""
    details: dict[str, Any] = field(default_factory=dict)
    min_clearance_segment: int | None = None
    min_clearance_fraction: float | None = None
    min_clearance_time_s: float | None = None
    min_clearance_pair: list[str] | None = None
    min_clearance_bound_m: float | None = None


def to_jsonable(value: Any) -> Any:
    """Turn numpy arrays/scalars, enums, tuples and dataclasses into plain JSON values.

    Non-finite floats become the strings "inf", "-inf", "nan" so the JSON stays standard.
    """
    if isinstance(value, np.ndarray):
        # Numbers straight from tolist() when none needs a string (a trajectory's arrays hold
        # ~10^5 of them: element by element took ~0.1 s a Result); the same JSON either way.
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()
        return to_jsonable(value.tolist())
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return value
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return to_jsonable(asdict(value))
    return value


@dataclass
class Result:
    """The contract between every planner and its caller.

    ``solution`` is the dict a typed payload made (``planners.payloads``: ``JointPath``,
    ``PolynomialTrajectory``, ``MobilePath``, …; one key set across kinds, docs/FORMATS.md §2):
    joint solutions for ``ik``, a ``path`` (waypoints (M, dof)) for ``arm_plan``/``mobile_plan``,
    a trajectory sampled at ``times`` for ``trajectory``/``time_parameterization``, a grid for
    ``cspace``. Arrays stay numpy in memory and become lists in JSON. ``figures`` are the
    standard figures read from it (``payloads.figures_of``, filled in by the registry);
    ``stats`` holds planner-specific figures (iterations, stage times, …).
    """

    status: Status
    planner: str
    message: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    solve_time_s: float = 0.0
    solution: dict[str, Any] = field(default_factory=dict)
    validation: Validation | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    problem: str = ""
    figures: Figures = field(default_factory=Figures)

    @property
    def solved(self) -> bool:
        return self.status == Status.SOLVED

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (format ``RESULT_FORMAT``, docs/FORMATS.md §2)."""
        return to_jsonable(
            {
                "format": RESULT_FORMAT,
                "status": self.status,
                "message": self.message,
                "problem": self.problem,
                "planner": self.planner,
                "params": self.params,
                "seed": self.seed,
                "solve_time_s": self.solve_time_s,
                "solution": self.solution,
                "validation": self.validation,
                "stats": self.stats,
                "figures": self.figures.to_dict(),
            }
        )

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, sort_keys=False)

    @staticmethod
    def from_dict(d: dict[str, Any], kind: str = "") -> Result:
        """A Result from its JSON form; a format-1 record is upgraded first (``payloads.upgrade_v1``,
        ``kind`` giving its path-length unit), an unknown format is a ``ValueError``."""
        d = upgrade_v1(d, kind)
        v = d.get("validation")
        return Result(
            status=Status(d["status"]),
            planner=d["planner"],
            message=d.get("message", ""),
            params=d.get("params", {}),
            seed=d.get("seed"),
            solve_time_s=float(d.get("solve_time_s", 0.0)),
            solution=d.get("solution", {}),
            validation=Validation(**v) if v else None,
            stats=d.get("stats", {}),
            problem=d.get("problem", ""),
            figures=Figures.from_dict(d.get("figures")),
        )

    @staticmethod
    def from_json(text: str) -> Result:
        return Result.from_dict(json.loads(text))
