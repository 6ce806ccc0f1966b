"""The search stage: one protocol that every arm path finder implements.

A ``Search`` takes a ``SearchRequest`` (valid start and goals, the checker to use, a seed, a
deadline and an optional iteration budget) and returns a ``SearchOutcome``: a raw path or None,
and typed statistics that the pipeline combines over its attempts (``SearchStats.then``).
RRT-Connect (``rrt_connect.RRTConnectSearch``), the OMPL planners (``ompl_planners.OMPLSearch``,
``ompl_planners.NaiveOMPLSearch``) and trajectory optimization (``trajopt.TrajOptSearch``) are
the implementations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .motion_check import MotionChecker


@dataclass(frozen=True)
class SearchRequest:
    """What a search gets.

    ``start`` (dof,) and ``goals`` (G, dof), rad, both valid for ``checker`` (None for a search that
    checks with a model of its own: trajectory optimization); ``seed`` of the
    search's own random stream; ``deadline`` a ``time.perf_counter()`` value; ``max_iterations``
    an iteration budget (searches that have one honour it; None: until the deadline);
    ``segment_repair``: the search re-plans one segment whose straight edge the final validation
    rejected (a direct edge is then not worth trying, and a repair that does not come quickly is
    abandoned for a fresh search); ``resume``: the ``SearchOutcome.resume`` of an earlier search
    between the same ``start`` and ``goals`` whose work this one continues (a search that cannot
    continue one starts afresh).
    """

    start: np.ndarray
    goals: np.ndarray
    checker: MotionChecker | None
    seed: int
    deadline: float
    max_iterations: int | None = None
    segment_repair: bool = False
    resume: object | None = None


class SearchStats(Protocol):
    """A search's statistics: ``then(later)`` combines them with a later attempt's (counters add,
    last-seen values are the later one's); ``as_dict()`` is their JSON form for ``Result.stats``."""

    def then(self, later: SearchStats) -> SearchStats: ...

    def as_dict(self) -> dict: ...


@dataclass(frozen=True)
class SearchOutcome:
    """A search's answer: ``path`` (M, dof) from the request's start to one of its goals, or None;
    ``resume``: when no path was found, what a later request between the same ends may continue
    from (RRT-Connect's two trees), or None."""

    path: np.ndarray | None
    stats: SearchStats
    resume: object | None = None


@dataclass(frozen=True)
class IterationBudgets:
    """Iteration budgets of a search that counts iterations (the answer then does not depend on the
    machine's speed): ``sphere_first`` iterations on the sphere model alone first (0: none), then
    ``restart`` iterations, doubling at each restart (0: no restarts, one search to the deadline)."""

    sphere_first: int
    restart: int


class Search(Protocol):
    """A path finder of the arm pipeline. ``budgets`` is None for a search without iteration
    budgets (it runs to the request's deadline)."""

    budgets: IterationBudgets | None

    def __call__(self, request: SearchRequest) -> SearchOutcome: ...
