"""Typed solution payloads: what each problem kind returns, and one JSON key set across kinds.

Every planner builds its ``Result.solution`` through one of these types (``payload.to_dict()``;
arrays stay numpy in memory and become lists in JSON). The key set is shared by every kind
(docs/FORMATS.md §2, Result format 2):

- a **timed output** is always ``times`` (N,) s with ``positions``, ``velocities``,
  ``accelerations`` (N, dof) at those times (a mobile base's ``positions`` are (x, y, θ) rows
  in m, m, rad, with ``controls`` beside them);
- a **geometric path** is always ``path`` (M, dof) (rad or m per joint; a mobile base's rows
  are (x, y, θ));
- times at a path's waypoints are ``waypoint_times`` (M,) s; durations are ``duration_s``.

``figures_of`` reads the standard figures (``Figures``) of a solution in that key set: the one
place ``compare``, ``report`` and ``regress`` take path length, cost, duration and solution
counts from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

RESULT_FORMAT = 2
"""The Result JSON format written by ``Result.to_dict`` (its ``"format"`` field; records without
one are format 1, read through ``upgrade_v1``)."""


@dataclass(frozen=True)
class Figures:
    """The standard figures of one run, the same for every kind (``None`` where they do not apply).

    ``path_length``: sum of the step norms of ``solution["path"]`` in ``path_length_unit``
    (``"rad"`` joint space for arms and C-space paths; ``"m"`` over x-y only for a mobile base;
    ``""`` without a path); ``cost``: the planner's own objective (``stats["cost"]``, else the
    cost of an IK path or of the selected IK solution); ``duration_s``: the time span of
    ``times``, else of ``waypoint_times`` (s); ``n_solutions``: the number of
    ``configurations`` (IK).
    """

    path_length: float | None = None
    path_length_unit: str = ""
    cost: float | None = None
    duration_s: float | None = None
    n_solutions: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"path_length": self.path_length, "path_length_unit": self.path_length_unit, "cost": self.cost,
                "duration_s": self.duration_s, "n_solutions": self.n_solutions}

    @staticmethod
    def from_dict(d: dict[str, Any] | None) -> Figures:
        """The figures of a Result JSON ``"figures"`` object (non-numbers read as ``None``)."""
        d = d or {}
        return Figures(path_length=_number(d.get("path_length")), path_length_unit=str(d.get("path_length_unit") or ""),
                       cost=_number(d.get("cost")), duration_s=_number(d.get("duration_s")),
                       n_solutions=_number(d.get("n_solutions")))


def _number(value: Any) -> float | None:
    """A finite or non-finite float from a JSON number or its string form ("inf"), else None."""
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value)
    return None


@dataclass(frozen=True)
class SampledTrajectory:
    """A trajectory sampled at ``times`` (N,) s from its start: ``positions``, ``velocities``,
    ``accelerations`` (N, dof) in rad, rad/s, rad/s² (m, m/s, m/s² for prismatic joints);
    ``jerks`` (N, dof) rad/s³ when the planner gives them."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    jerks: np.ndarray | None = None

    @property
    def duration_s(self) -> float:
        """Time span of the samples (s)."""
        return float(self.times[-1] - self.times[0]) if len(self.times) else 0.0

    def to_dict(self) -> dict[str, Any]:
        out = {"times": self.times, "positions": self.positions, "velocities": self.velocities,
               "accelerations": self.accelerations}
        if self.jerks is not None:
            out["jerks"] = self.jerks
        return out


@dataclass(frozen=True)
class JointPath:
    """An ``arm_plan`` solution: ``path`` (M, dof) waypoints in rad (m for prismatic joints) in the
    order of ``joint_names``, ``goal`` (dof,) the goal configuration reached, and when it was time
    parameterized its ``trajectory`` with ``waypoint_times`` (M,) s; ``waypoint_times`` alone for a
    path the planner timed without sampling it (``arm.trajopt``)."""

    path: np.ndarray
    joint_names: list[str]
    goal: np.ndarray
    trajectory: SampledTrajectory | None = None
    waypoint_times: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"path": self.path, "joint_names": list(self.joint_names), "goal": self.goal,
                               "time_parameterized": self.trajectory is not None}
        if self.trajectory is not None:
            out.update(self.trajectory.to_dict())
        if self.waypoint_times is not None:
            out["waypoint_times"] = self.waypoint_times
        return out


@dataclass(frozen=True)
class PolynomialTrajectory:
    """A ``trajectory`` / ``time_parameterization`` solution: a piecewise polynomial through the
    ``via_points`` (V, dof) (rad) at ``via_times`` (V,) s (``None`` when the planner chose them),
    ``breaks`` (K+1,) s and ``coefficients`` (K, D+1, dof) in ascending local powers per piece,
    lasting ``duration_s``; ``samples`` every ``period_s`` s, end time included."""

    samples: SampledTrajectory
    period_s: float
    duration_s: float
    via_points: np.ndarray
    via_times: np.ndarray | None
    breaks: np.ndarray
    coefficients: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        return {"period_s": self.period_s, **self.samples.to_dict(), "duration_s": self.duration_s,
                "via_points": self.via_points, "via_times": self.via_times, "breaks": self.breaks,
                "coefficients": self.coefficients}


@dataclass(frozen=True)
class MobilePath:
    """A ``mobile_plan`` solution: ``path`` (M, 3) of x, y (m) and yaw (rad) in the map frame.

    A planner that drives the base in time adds ``times`` (K+1,) s, ``positions`` (K+1, 3) the
    (x, y, θ) poses at those instants and ``controls`` (K, 2) of (v m/s, ω rad/s), each held from
    one instant to the next (``path`` then samples that motion densely)."""

    path: np.ndarray
    times: np.ndarray | None = None
    positions: np.ndarray | None = None
    controls: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"path": self.path}
        if self.times is not None:
            out.update(times=self.times, positions=self.positions, controls=self.controls)
        return out


@dataclass(frozen=True)
class IKSolutions:
    """An ``ik`` solution for one pose: ``configurations`` (k, dof) rad, the accepted solutions
    (within limits, collision-free); ``selected`` the index of the chosen one (None when none);
    ``ranking`` accepted solutions best first, each {"index", "cost", "F", "linf"} (``cost`` the
    selection rule's value, F = Σ wᵢ|Δθᵢ|, ``linf`` = max |Δθᵢ| rad); ``rejected`` one
    {"configuration", "reason", "contacts", "branch"} per candidate the filters removed;
    ``notes`` free text; ``rule`` the selection rule, ``branches`` and ``singular`` (closed form:
    per accepted configuration) where known."""

    configurations: np.ndarray
    selected: int | None
    ranking: list[dict[str, Any]]
    rejected: list[dict[str, Any]]
    notes: list[str]
    rule: str | None = None
    branches: list[Any] | None = None
    singular: list[Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"configurations": self.configurations, "selected": self.selected,
                               "ranking": self.ranking, "rejected": self.rejected}
        # fields that do not apply are left out, not null (format 1 had them the same way)
        for name in ("rule", "notes", "branches", "singular"):
            value = getattr(self, name)
            if value is not None and (name in ("rule", "notes") or value):
                out[name] = value
        return out


@dataclass(frozen=True)
class IKPathSolutions:
    """An ``ik`` solution for a path of M poses: ``configurations`` (M, dof) rad, one per pose;
    ``counts`` (M,) candidates per pose; ``max_step`` (M-1,) the largest joint step between poses
    (rad); ``cost`` the path's total F; ``breaks`` poses without a consistent branch and ``jumps``
    (``ik.analytic`` pose by pose: steps above the limit; None for consistent paths), each a dict
    with its ``pose`` and ``reason``; ``notes``; ``source`` the candidates' solver."""

    configurations: np.ndarray
    counts: list[int]
    max_step: np.ndarray
    cost: float
    breaks: list[dict[str, Any]]
    notes: list[str]
    source: str
    jumps: list[dict[str, Any]] | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"configurations": self.configurations, "selected": None, "ranking": [],
                               "rejected": [], "counts": self.counts, "max_step": self.max_step, "cost": self.cost,
                               "notes": self.notes, "source": self.source, "breaks": self.breaks}
        if self.jumps is not None:
            out["jumps"] = self.jumps
        return out


@dataclass(frozen=True)
class CSpaceGrid:
    """A ``cspace`` solution: the C-space map of ``joints`` (indices) on a grid, ``axes`` per joint
    [first, last, cells] (rad or m), ``colliding`` {"shape", "packed_bits_b64"} (numpy ``packbits``
    of the C-order boolean grid), ``free_fraction`` of the map as used (with ``margin_m``, m, of
    conservative growth) and ``exact_free_fraction`` without it; with a start and goal, the grid
    ``path`` (M, dof) in rad, every joint (the unmapped ones at their fixed values)."""

    joints: list[int]
    axes: list[list[float]]
    colliding: dict[str, Any]
    free_fraction: float
    exact_free_fraction: float
    margin_m: float
    path: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"joints": self.joints, "axes": self.axes, "colliding": self.colliding,
                               "free_fraction": self.free_fraction, "exact_free_fraction": self.exact_free_fraction,
                               "margin_m": self.margin_m}
        if self.path is not None:
            out["path"] = self.path
        return out


@dataclass(frozen=True)
class ValidationFailure:
    """Where a joint-space motion first collides (``Validation.details["collision"]`` of
    ``validate_path`` / ``validate_trajectory``): ``stage`` ``"discrete"`` (a sample of the path
    densified at the validation's resolution) or ``"continuous"`` (the exact-distance check along
    the segment); ``segment`` i (waypoint i → i + 1) and ``fraction`` along it in [0, 1];
    ``configuration`` (dof,) rad there; ``pairs`` the colliding (robot geometry, obstacle or robot
    geometry) name pairs there; ``pair`` the continuous check's pair (None for ``"discrete"``).
    The penetration depth is ``Validation.min_clearance_m`` when clearance was computed."""

    stage: str
    segment: int
    fraction: float
    configuration: list[float]
    pairs: list[Any]
    pair: list[str] | tuple[str, str] | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"stage": self.stage, "segment": self.segment, "fraction": self.fraction,
                               "configuration": self.configuration}
        if self.pair is not None:
            out["pair"] = self.pair
        out["pairs"] = self.pairs
        return out


def _span(values: Any) -> float | None:
    """Last minus first of a sequence of numbers, or None when it has fewer than two."""
    if values is None or len(values) < 2:
        return None
    first, last = _number(values[0]), _number(values[-1])
    return None if first is None or last is None else last - first


def _path_length(path: Any, unit: str) -> float | None:
    """Sum of step norms of ``path`` (M, d): x-y only when ``unit`` is ``"m"`` (a mobile base)."""
    if path is None or len(path) < 2:
        return None
    try:
        p = np.asarray(path, dtype=float)
    except (TypeError, ValueError):
        return None
    if p.ndim != 2:
        return None
    if unit == "m":
        p = p[:, :2]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _cost(solution: dict[str, Any], stats: dict[str, Any]) -> float | None:
    """The planner's objective, else an IK path's cost, else the selected IK solution's cost."""
    for value in (stats.get("cost"), solution.get("cost")):
        if _number(value) is not None:
            return _number(value)
    ranking = solution.get("ranking")
    if isinstance(ranking, list) and ranking and isinstance(ranking[0], dict):
        chosen = next((r for r in ranking if r.get("index") == solution.get("selected")), ranking[0])
        return _number(chosen.get("cost"))
    return None


def figures_of(solution: dict[str, Any], stats: dict[str, Any], unit: str) -> Figures:
    """The standard figures (``Figures``) of a solution in the format-2 key set.

    ``solution`` in memory (numpy) or JSON (lists) form; ``stats`` the run's stats (its ``cost``);
    ``unit`` the path-length unit of the problem kind (``path_length_unit``).
    """
    solution = solution or {}
    duration = _span(solution.get("times"))
    if duration is None:
        duration = _span(solution.get("waypoint_times"))
    configurations = solution.get("configurations")
    length = _path_length(solution.get("path"), unit)
    return Figures(path_length=length, path_length_unit=unit if length is not None else "",
                   cost=_cost(solution, stats or {}), duration_s=duration,
                   n_solutions=float(len(configurations)) if configurations is not None else None)


PATH_LENGTH_UNITS = {"arm_plan": "rad", "cspace": "rad", "trajectory": "rad", "time_parameterization": "rad",
                     "mobile_plan": "m"}
"""The unit of ``path_length`` per problem kind: joint space (rad) for arms, x-y (m) for mobile bases."""


def path_length_unit(kinds: str | tuple[str, ...] | list[str]) -> str:
    """The path-length unit of a kind (or of a planner's kinds: ``"m"`` for mobile ones); "" for kinds
    without paths (``ik``), unknown kinds, or kinds of both units."""
    if isinstance(kinds, str):
        kinds = (kinds,)
    units = {PATH_LENGTH_UNITS[k] for k in kinds if k in PATH_LENGTH_UNITS}
    return units.pop() if len(units) == 1 else ""


V1_KEY_MAP: dict[str, dict[str, str]] = {
    "trajectory": {"q": "positions", "qd": "velocities", "qdd": "accelerations", "duration": "duration_s",
                   "period": "period_s"},
    "mobile_plan": {"t": "times", "states": "positions"},
}
"""Format 1 → 2 renames of ``solution`` keys, by payload family (``time_parameterization`` uses
the ``trajectory`` entry). Every other key keeps its name; one more rule: an ``arm_plan``
solution with ``times`` but no ``positions`` (``arm.trajopt``: times at the waypoints) renames
``times`` → ``waypoint_times``."""


def upgrade_solution_v1(solution: dict[str, Any]) -> dict[str, Any]:
    """A format-1 ``solution`` renamed to the format-2 keys (``V1_KEY_MAP``), values untouched.

    The family is told from the keys themselves (``q`` only in trajectory solutions, ``states``
    and ``controls`` only in mobile ones), so no kind is needed.
    """
    solution = dict(solution or {})
    if "q" in solution and "qd" in solution:
        renames = V1_KEY_MAP["trajectory"]
    elif "states" in solution or "controls" in solution:
        renames = V1_KEY_MAP["mobile_plan"]
    elif "times" in solution and "positions" not in solution and "path" in solution:
        renames = {"times": "waypoint_times"}
    else:
        renames = {}
    return {renames.get(k, k): v for k, v in solution.items()}


def upgrade_signature_v1(signature: dict[str, Any]) -> dict[str, Any]:
    """A format-1 solution signature (``regress.solution_signature``: dotted field paths → summary)
    with its fields renamed as ``upgrade_solution_v1`` renames the solution's keys."""
    tops = {key.split(".", 1)[0]: None for key in signature}
    renames = dict(zip(tops, upgrade_solution_v1(tops), strict=True))
    out = {}
    for key, value in signature.items():
        top, dot, rest = key.partition(".")
        out[renames[top] + dot + rest] = value
    return out


def upgrade_v1(record: dict[str, Any], kind: str = "") -> dict[str, Any]:
    """A Result JSON record of format 1 (no ``"format"`` field) as format 2: its solution keys
    renamed (``upgrade_solution_v1``) and its ``figures`` computed (``kind`` sets the path-length
    unit; without it, m when the record's stats have format 1's ``path_length_m`` or its solution
    ``controls`` (a mobile base), else rad). A record of a format this code does not know is a
    ``ValueError``; a format-2 record is returned as it is (the input is never modified)."""
    fmt = record.get("format", 1)
    if fmt == RESULT_FORMAT:
        return record
    if fmt != 1:
        raise ValueError(f"Result format {fmt!r} is not readable by this motionkit (reads 1 and {RESULT_FORMAT})")
    out = dict(record)
    out["solution"] = upgrade_solution_v1(record.get("solution") or {})
    stats = record.get("stats") or {}
    # Without the kind, format 1's stats name the unit: mobile planners wrote path_length_m.
    unit = path_length_unit(kind) if kind else ("m" if "path_length_m" in stats or "controls" in out["solution"]
                                                else "rad")
    out["figures"] = figures_of(out["solution"], stats, unit).to_dict()
    out["format"] = RESULT_FORMAT
    return out
