"""The planner registry: every planner's id, the problem kinds it accepts, its options type.

A planner is a function ``solve(problem, options, seed, time_limit) -> Result`` registered
with ``@register_planner(id, kinds, Options)``. ``problem`` is the kind's planner-layer
problem object (e.g. ``IKProblem``); planners never see problem files.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from typing import Any

from pydantic import BaseModel, ConfigDict

from .budget import PlannerTimeout
from .payloads import figures_of, path_length_unit
from .result import Result, Status

TIME_LIMIT_GRACE_S = 0.5
TIME_LIMIT_GRACE_FRACTION = 0.1
"""A run that returns later than ``time_limit · (1 + fraction) + grace_s`` is ``timeout``, whatever
it found: the grace covers the validation and bookkeeping after an anytime planner's deadline."""


class PlannerOptions(BaseModel):
    """Base of every planner's typed options: immutable, unknown keys rejected, numbers strict.

    Strict: ``"200"`` is no integer and ``true`` no number (an int is accepted for a float);
    ``.nan`` and ``.inf`` are refused for every float option unless a field allows them.
    Each field states its bounds with ``Field(gt=/ge=/le=...)``, so a bad value is an error
    when the problem file is loaded, never a run that fails.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True, strict=True,
                              allow_inf_nan=False)


class OptionMismatchError(ValueError):
    """An option value that is valid alone but does not fit the problem (raised by a ``precheck``);
    ``option`` names it."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(message)
        self.option = option


class UnknownPlannerError(KeyError):
    """No planner with that id; the message lists the known ids."""


SolveFn = Callable[[Any, PlannerOptions, int, float], Result]
PrecheckFn = Callable[[Any, PlannerOptions], None]
"""``precheck(problem, options)``: raises ``budget.MemoryEstimateError`` (or ``ValueError``) for a
problem/option pair the planner cannot run (sizes past the memory budget, an option that does not
fit the problem); called by the loader at load time and by ``PlannerSpec.solve``."""


@dataclass(frozen=True)
class PlannerSpec:
    id: str
    kinds: tuple[str, ...]
    options: type[PlannerOptions]
    fn: SolveFn
    summary: str = ""
    precheck: PrecheckFn | None = None

    def solve(self, problem: Any, options: PlannerOptions | dict | None = None, seed: int = 0,
              time_limit: float = 10.0) -> Result:
        """Run the planner; fills in planner id, params, seed, wall time and standard figures of the Result.

        A ``PlannerTimeout`` raised inside becomes a ``timeout`` Result, and so does any result
        returned past the time limit (plus ``TIME_LIMIT_GRACE_*``): a late answer is not an answer.
        """
        if options is None:
            options = self.options()
        elif isinstance(options, dict):
            options = self.options(**options)
        if self.precheck is not None:
            self.precheck(problem, options)
        t0 = time.perf_counter()
        try:
            result = self.fn(problem, options, seed, time_limit)
        except PlannerTimeout as exc:
            result = Result(status=Status.TIMEOUT, planner=self.id, message=str(exc))
        elapsed = time.perf_counter() - t0
        result.planner = self.id
        result.params = options.model_dump(mode="json")
        result.seed = seed
        if not result.solve_time_s:
            result.solve_time_s = elapsed
        # The standard figures come from here for every planner: read from the payload's key set.
        result.figures = figures_of(result.solution, result.stats, path_length_unit(self.kinds))
        if result.status == Status.SOLVED and (result.validation is None or not result.validation.valid):
            # The contract: nothing unvalidated is ever called solved.
            result.status = Status.FAILED
            result.message = "solution did not pass validation: " + (result.message or "")
        late = max(elapsed, result.solve_time_s or 0.0)
        allowed = time_limit * (1 + TIME_LIMIT_GRACE_FRACTION) + TIME_LIMIT_GRACE_S
        if result.status not in (Status.TIMEOUT, Status.ERROR) and late > allowed:
            result.message = (f"{result.status.value} after {late:.3g} s, past the time limit of {time_limit:g} s"
                              + (f": {result.message}" if result.message else ""))
            result.status = Status.TIMEOUT
        return result


_REGISTRY: dict[str, PlannerSpec] = {}

# Modules that register planners on import; loaded lazily so `import motionkit.planners`
# stays fast (casadi, OMPL and toppra are heavy).
_PLANNER_MODULES = (
    "motionkit.planners.ik",
    "motionkit.planners.trajectory",
    "motionkit.planners.cspace",
    "motionkit.planners.mobile",
    "motionkit.planners.arm",
)
_loaded = False
# The package that registers the planners of an id's first component: ``get_planner`` imports only
# that one (a solve of an arm problem need not import shapely, casadi or the mobile planners).
_PREFIX_MODULES = {"ik": "motionkit.planners.ik", "traj": "motionkit.planners.trajectory",
                   "cspace": "motionkit.planners.cspace", "mobile": "motionkit.planners.mobile",
                   "arm": "motionkit.planners.arm"}


def register_planner(id: str, kinds: tuple[str, ...] | list[str], options: type[PlannerOptions],
                     summary: str = "", precheck: PrecheckFn | None = None) -> Callable[[SolveFn], SolveFn]:
    """Decorator registering ``fn`` under ``id`` for the given problem ``kinds`` (``precheck``: see
    ``PrecheckFn``)."""

    def deco(fn: SolveFn) -> SolveFn:
        if id in _REGISTRY and _REGISTRY[id].fn is not fn:
            raise ValueError(f"planner id {id!r} registered twice")
        doc_lines = (fn.__doc__ or "").strip().splitlines()
        doc = summary or (doc_lines[0] if doc_lines else "")
        _REGISTRY[id] = PlannerSpec(id=id, kinds=tuple(kinds), options=options, fn=fn, summary=doc,
                                    precheck=precheck)
        return fn

    return deco


def _load_all() -> None:
    global _loaded
    if _loaded:
        return
    for mod in _PLANNER_MODULES:
        import_module(mod)
    _loaded = True


def get_planner(id: str) -> PlannerSpec:
    """The planner registered as ``id``; ``UnknownPlannerError`` (listing every id) otherwise.

    Imports only the package of the id's prefix (``_PREFIX_MODULES``) when that registers it,
    every planner package otherwise."""
    if id not in _REGISTRY:
        prefix = id.split(".", 1)[0] if isinstance(id, str) else None
        if prefix in _PREFIX_MODULES:
            import_module(_PREFIX_MODULES[prefix])
    if id not in _REGISTRY:
        _load_all()
    try:
        return _REGISTRY[id]
    except KeyError:
        known = ", ".join(sorted(_REGISTRY))
        raise UnknownPlannerError(f"unknown planner {id!r}; known planners: {known}") from None


def list_planners(kind: str | None = None) -> list[PlannerSpec]:
    _load_all()
    specs = sorted(_REGISTRY.values(), key=lambda s: s.id)
    return [s for s in specs if kind is None or kind in s.kinds]
