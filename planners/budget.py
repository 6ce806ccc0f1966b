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
