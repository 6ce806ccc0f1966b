"""The per-run resource budget: a wall-clock deadline that long loops check, and a memory estimate
that a planner checks before it allocates.

Every planner run gets ``time_limit`` seconds (the problem file's ``time_limit``) and at most
``MEMORY_BUDGET_BYTES`` (1 GiB) of working arrays. A planner whose size options (grid cells,
beams, grid points) would need more refuses the run before allocating anything: its
``precheck`` (see ``planners.registry.register_planner``) raises ``MemoryEstimateError`` naming
the option and the estimate, which the problem loader turns into a load-time error (exit 2).
Loops whose length an option sets (steps, levels, chunks) call ``Deadline.check`` and end with
a ``timeout`` Result when the time is up (``PlannerTimeout``, caught by ``PlannerSpec.solve``).
"""

from __future__ import annotations

import time

MEMORY_BUDGET_BYTES = 1 << 30
"""Working memory one planner run may plan to allocate (bytes): 1 GiB."""


class MemoryEstimateError(ValueError):
    """A run would need more memory than the per-run budget.

    ``option``: the planner option whose value sets the size, or None when the problem alone
    does (then ``problem_field``, e.g. ``mobile_plan.world``, names what does);
    ``estimate_bytes``: the estimate; ``budget_bytes``: the budget it exceeds.
    """

    def __init__(self, option: str | None, estimate_bytes: float, what: str,
                 budget_bytes: int = MEMORY_BUDGET_BYTES, problem_field: str | None = None) -> None:
        self.option = option
        self.problem_field = problem_field
        self.estimate_bytes = float(estimate_bytes)
        self.budget_bytes = int(budget_bytes)
        super().__init__(
            f"{what} would need about {format_bytes(estimate_bytes)}, above the per-run memory budget of "
            f"{format_bytes(budget_bytes)}"
        )


class PlannerTimeout(Exception):
    """Raised by ``Deadline.check`` inside a planner when the run's time limit has passed."""


def format_bytes(n: float) -> str:
    """``n`` bytes as a short text in KiB / MiB / GiB / TiB (``1.5 GiB``)."""
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if abs(n) < 1024.0:
            return f"{n:.3g} {unit}"
        n /= 1024.0
    return f"{n:.3g} TiB"


def check_memory(option: str | None, estimate_bytes: float, what: str,
                 budget_bytes: int = MEMORY_BUDGET_BYTES, problem_field: str | None = None) -> None:
    """``MemoryEstimateError`` when ``estimate_bytes`` exceeds ``budget_bytes``; ``what`` names the
    allocation (e.g. ``"a grid of 4e8 cells"``)."""
    if not estimate_bytes <= budget_bytes:  # also refuses a NaN estimate
        raise MemoryEstimateError(option, estimate_bytes, what, budget_bytes, problem_field)


class Deadline:
    """The end of a run's time budget on the ``time.perf_counter`` clock (s)."""

    def __init__(self, time_limit_s: float, start: float | None = None) -> None:
        self.time_limit_s = float(time_limit_s)
        self.end = (time.perf_counter() if start is None else start) + self.time_limit_s

    def remaining(self) -> float:
        """Seconds left (negative once expired)."""
        return self.end - time.perf_counter()

    def expired(self) -> bool:
        return time.perf_counter() > self.end

    def check(self, where: str) -> None:
        """``PlannerTimeout`` naming ``where`` (the loop) once the deadline has passed."""
        if time.perf_counter() > self.end:
            raise PlannerTimeout(f"time limit of {self.time_limit_s:g} s reached in {where}")


class ValidationTimeout(PlannerTimeout):
    """The final validation could not finish before the run's deadline.

    Nothing is called solved on an unfinished check: a planner turns this into a ``timeout``
    Result (``PlannerSpec.solve`` does so too, as for any ``PlannerTimeout``). ``checked``
    says how far the validation got (e.g. ``"discrete: 512 of 2210 samples"``).
    """

    def __init__(self, checked: str) -> None:
        self.checked = checked
        super().__init__(f"the time limit was reached during the final FCL validation ({checked})")


# The share of a run's time limit the search leaves for what follows it (shortcutting, the final
# validation, time parameterization), within these bounds (s). Measured warm on the MBM robots:
# shortcutting 0-0.4 s, validation 0.01-0.6 s, timing 0.01-0.05 s.
POST_SEARCH_SHARE = 0.1
POST_SEARCH_MIN_S = 0.02
POST_SEARCH_MAX_S = 1.0
# A run's stages after set-up end within the time limit plus this (s): the longest step that
# cannot be interrupted (one compiled search call, one FCL query batch, one TOPP-RA solve).
TIME_LIMIT_MARGIN_S = 0.25


class RunClock(Deadline):
    """The time budget of one planner run after its set-up, on the ``time.perf_counter`` clock (s):
    a ``Deadline`` that also splits the time between the search and what follows it.

    ``end``: the run's deadline (``start + time_limit_s``; ``inf`` for an infinite limit). The
    search stops ``reserve_s()`` before it, so that a path it finds can still be shortcut,
    validated and timed; shortcutting stops at half the reserve before it; validation runs to
    ``end`` and raises ``ValidationTimeout`` past it. ``observe_validation`` widens the reserve to
    twice the longest validation seen in the run (at most half the limit), so repairs of a path
    whose validation is slow leave room for it.
    """

    def __init__(self, time_limit_s: float, start: float | None = None) -> None:
        limit = float(time_limit_s)
        if limit != limit:
            raise ValueError("time limit is NaN")
        self.start = time.perf_counter() if start is None else float(start)
        super().__init__(max(limit, 0.0), self.start)
        share = min(POST_SEARCH_SHARE * self.time_limit_s, POST_SEARCH_MAX_S)
        self._base = min(max(share, POST_SEARCH_MIN_S), 0.5 * self.time_limit_s)
        self._longest_validation_s = 0.0

    def reserve_s(self) -> float:
        """Seconds the search leaves before ``end`` (see the class docstring)."""
        seen = min(2.0 * self._longest_validation_s, 0.5 * self.time_limit_s)
        return max(self._base, seen)

    def search_end(self) -> float:
        """When a search must stop (``perf_counter`` value)."""
        return self.end - self.reserve_s()

    def simplify_end(self) -> float:
        """When shortcutting must stop (``perf_counter`` value)."""
        return self.end - 0.5 * self.reserve_s()

    def observe_validation(self, seconds: float) -> None:
        """Record one validation's duration (s)."""
        self._longest_validation_s = max(self._longest_validation_s, float(seconds))

