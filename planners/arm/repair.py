"""The validate/repair stage: the final FCL validation, and what a failed validation re-plans.

A path the validator rejects is never reported. The search's edge step is halved (a new checker,
``MotionChecker.with_step``) and the segment the validator names is re-planned between the
nearest valid waypoints around it and spliced in, the rest of the path kept; a failure that
names no segment, or lies inside the part a repair just planned, calls for a fresh search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..result import Validation
from .motion_check import MotionChecker
from .problem import ArmPlanProblem


@dataclass(frozen=True)
class Candidate:
    """A path to validate: ``path`` (M, dof); ``raw`` the search path it came from (before
    shortcutting and splicing); ``spliced`` the segments [first, last) of ``path`` a repair
    just replaced, None for a fresh search's path."""

    path: np.ndarray
    raw: np.ndarray
    spliced: tuple[int, int] | None = None


@dataclass(frozen=True)
class SegmentRepair:
    """Re-plan ``path``'s waypoints ``lo`` … ``hi`` (the failing segment widened to valid ends);
    ``raw`` is carried over from the candidate it repairs."""

    path: np.ndarray
    lo: int
    hi: int
    raw: np.ndarray

    def splice(self, sub: np.ndarray) -> Candidate:
        """The path with waypoints lo … hi replaced by ``sub`` (its ends equal theirs)."""
        path = np.vstack([self.path[: self.lo], sub, self.path[self.hi + 1:]])
        return Candidate(path, self.raw, (self.lo, self.lo + len(sub) - 1))


def validate(problem: ArmPlanProblem, path: np.ndarray, eps_m: float, deadline: float | None = None) -> Validation:
    """The final check: limits, FCL discrete at ``eps_m`` (m) and continuous per segment.

    ``deadline`` (``time.perf_counter`` value): past it ``budget.ValidationTimeout`` is raised
    instead of a verdict."""
    from ..validate import validate_path

    return validate_path(problem.scene, path, eps_m=eps_m, continuous=True, deadline=deadline)


def failed_segment(validation: Validation) -> int | None:
    """Index of the path segment the validator found colliding, None when it names none."""
    seg = (validation.details or {}).get("collision", {}).get("segment")
    return None if seg is None else int(seg)


def plan_repair(problem: ArmPlanProblem, candidate: Candidate, validation: Validation,
                checker: MotionChecker) -> SegmentRepair | None:
    """The repair of ``candidate``'s failing segment, or None for a fresh search instead.

    The segment's ends may collide themselves (waypoints the search checked only at its edge's
    samples): the repair widens to the nearest waypoints ``checker`` accepts (the start and the
    goal are valid).
    """
    seg = failed_segment(validation)
    if seg is None or not problem.robot.limits.within(candidate.path).all():
        return None
    if candidate.spliced is not None and candidate.spliced[0] <= seg < candidate.spliced[1]:
        return None  # inside the part a repair just planned
    old = candidate.path
    lo, hi = seg, seg + 1
    while lo > 0 and not checker.valid(old[lo]):
        lo -= 1
    while hi < len(old) - 1 and not checker.valid(old[hi]):
        hi += 1
    return SegmentRepair(old, lo, hi, candidate.raw)
