"""The solve flow every sampling-based arm planner shares, as a sequence of named stages.

======================  =========================================  ==============================
stage                   function                                   passes on
======================  =========================================  ==============================
set-up (before clock)   ``checkers.motion_checker``                ``MotionChecker``
goals                   ``goals.goal_configurations``              goals (G, dof)
endpoint checks         ``endpoints.check_endpoints``              ``UsableEnds`` (or infeasible)
checker choice          ``_choose_checker``                        ``MotionChecker`` + its label
sphere-first ends       ``endpoints.sphere_free_ends``             ``SphereFreeEnds`` or None
search                  ``Search(SearchRequest)``                  ``SearchOutcome``
simplify                ``shortcut.shortcut_path``                 path (M', dof)
validate / repair       ``repair.validate``, ``repair.plan_repair`` ``Validation``, ``SegmentRepair``
time parameterization   ``timing.time_parameterize``               ``TimedPath`` or ``Untimed``
======================  =========================================  ==============================

1. Goals become configurations; start and goals are checked exactly (limits + FCL): a colliding
   or out-of-limit start, or no usable goal, returns ``infeasible`` at once, naming the contact
   pair or the joint.
2. The search runs on a ``MotionChecker`` over the fast sphere checker (or exact FCL). A search
   with iteration budgets (``Search.budgets``) first runs on the sphere model alone, compiled,
   between ends the spheres clear (``sphere_free_ends``), then with FCL confirming (the first
   such attempt continues the sphere-only search's trees when the search hands them back in
   ``SearchOutcome.resume``), restarting with doubling budgets; the last attempt runs to the deadline.
3. The raw path is shortcut, then checked by the FCL validator (discrete at the robot-derived
   resolution plus continuous). A path that fails is never reported: the edge step is halved and
   the segment the validator names is re-planned (fresh random stream) and spliced in, while time
   and attempts remain; the last failure's segment and contact pair are reported otherwise. A
   candidate on which FCL contradicts itself (``CollisionUndecidedError``) is not valid either and
   calls for a fresh search (``undecided``).
   The clock (``budget.RunClock``, from the end of set-up) holds for every stage: the search
   stops early enough to leave a reserve for shortcutting, validation and timing; a validation
   the deadline interrupts makes the run a ``timeout`` (no unfinished check is called solved).
4. The validated path is time-parameterized (``timing``); the geometric path is the solution
   either way, the trajectory is added only when it passed (the reason is in
   ``stats["trajectory"]`` otherwise).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..budget import RunClock, ValidationTimeout
from ..payloads import JointPath
from ..result import Result, Status, Validation
from ..scene import CollisionUndecidedError
from .checkers import motion_checker
from .endpoints import SphereFreeEnds, check_endpoints, infeasible, sphere_free_ends
from .goals import goal_configurations
from .motion_check import MotionChecker
from .problem import ArmPlanProblem
from .repair import Candidate, SegmentRepair, plan_repair, validate
from .search import Search, SearchOutcome, SearchRequest, SearchStats
from .settings import ArmPlannerOptions
from .shortcut import path_length, shortcut_path
from .timing import TimedPath, Untimed, time_parameterize


def undecided(exc: CollisionUndecidedError) -> Validation:
    """A candidate on which FCL contradicted itself (``scene.CollisionUndecidedError``): not valid,
    never "free"; it names no segment, so the attempts go on with a fresh search."""
    return Validation(valid=False, collision_free=False, checked_at="fcl: undecided",
                      details={"stage": "undecided", "collision": {"stage": "undecided", "pairs": [list(exc.pair)],
                                                                  "message": str(exc)}})


@dataclass
class RunLog:
    """What a run reports in ``Result.stats``: stage times (s), attempts and what they did.

    Owned by the pipeline's driver alone (searches return their own typed stats)."""

    setup_time_s: float
    checker: str
    goals_time_s: float = 0.0
    endpoints_time_s: float = 0.0
    attempts: int = 0
    search_time_s: float = 0.0
    simplify_time_s: float = 0.0
    validation_time_s: float = 0.0
    restarts: int = 0
    segment_repairs: int = 0
    sphere_first: str | None = None
    sphere_first_escapes: int | None = None
    edge_resolution_m: float | None = None
    search: SearchStats | None = None
    checkers: list[MotionChecker] = field(default_factory=list)

    def add_search(self, stats: SearchStats) -> None:
        self.search = stats if self.search is None else self.search.then(stats)

    def as_dict(self) -> dict:
        """The stats entries (keys as in docs/FORMATS.md); counters that stayed zero are left out."""
        out = {"attempts": self.attempts, "setup_time_s": self.setup_time_s, "goals_time_s": self.goals_time_s,
               "endpoints_time_s": self.endpoints_time_s, "search_time_s": self.search_time_s,
               "simplify_time_s": self.simplify_time_s, "validation_time_s": self.validation_time_s,
               "checker": self.checker}
        optional = {"sphere_first_escapes": self.sphere_first_escapes, "sphere_first": self.sphere_first,
                    "restarts": self.restarts or None, "segment_repairs": self.segment_repairs or None,
                    "edge_resolution_m": self.edge_resolution_m}
        out.update({k: v for k, v in optional.items() if v is not None})
        if self.search is not None:
            out.update(self.search.as_dict())
        out.update(checker_calls=sum(c.calls for c in self.checkers),
                   checker_states=sum(c.states for c in self.checkers),
                   checker_time_s=sum(c.time_s for c in self.checkers),
                   checker_confirmed_states=sum(c.confirmed_states for c in self.checkers))
        return out


@dataclass(frozen=True)
class SphereFirst:
    """The first search's set-up on the sphere model alone: its checker and its ends."""

    checker: MotionChecker
    ends: SphereFreeEnds


def _prepared_checker(problem: ArmPlanProblem, options: ArmPlannerOptions) -> tuple[MotionChecker, float]:
    """The checker, built and exercised once before the clock starts (as OMPL's ``setup()``): the
    sphere tree, and numba's start-up or, on a fresh install, its one-time compilation; the
    validator's motion bound and FCL hulls; and the seconds that took."""
    ts = time.perf_counter()
    checker = motion_checker(problem, options.checker)
    checker.edges_valid(problem.start[None], problem.start[None])
    problem.scene.in_collision(problem.start)
    from ..validate import prepare_validation

    prepare_validation(problem.scene)
    if options.timing.enabled:
        from ..warmup import warm_timing

        warm_timing(problem.robot)
    return checker, time.perf_counter() - ts


def _choose_checker(problem: ArmPlanProblem, options: ArmPlannerOptions, checker: MotionChecker,
                    goals: np.ndarray) -> tuple[MotionChecker, str]:
    """The checker the search runs on, and its label for the stats.

    The sphere model is conservative: an FCL-free start or goal can still touch its spheres
    (grasps do). Kind "spheres" then plans with the spheres as a filter and FCL confirming what
    they flag, whose answers are FCL's, rather than fail.
    """
    kind = options.checker.kind
    if kind == "spheres" and (not checker.valid(problem.start) or not checker.valid_batch(goals).any()):
        confirmed = options.checker.model_copy(update={"kind": "spheres_fcl", "inflate_m": 0.0})
        return motion_checker(problem, confirmed), "spheres_fcl (start or goal touches the sphere model)"
    return checker, kind


def _sphere_first(problem: ArmPlanProblem, search: Search, options: ArmPlannerOptions, checker: MotionChecker,
                  label: str, goals: np.ndarray, seed: int) -> SphereFirst | None:
    """The first search's set-up on the sphere model alone, when the search counts iterations and the
    checker confirms with FCL. The sphere model alone is several times faster than spheres + FCL;
    where it leaves a way through (most problems), a short budget on it finds the path."""
    if search.budgets is None or search.budgets.sphere_first <= 0 or label != "spheres_fcl":
        return None
    alone = options.checker.model_copy(update={"kind": "spheres", "inflate_m": 0.0})
    quick = motion_checker(problem, alone)
    ends = sphere_free_ends(problem.start, goals, quick, checker, np.random.default_rng(seed))
    return None if ends is None else SphereFirst(quick, ends)


def solve_with(search: Search, problem: ArmPlanProblem, options: ArmPlannerOptions, seed: int,
               time_limit: float, name: str) -> Result:
    """Run the shared flow with ``search`` as the path finder; ``name`` goes into messages."""
    checker, setup_s = _prepared_checker(problem, options)
    t0 = time.perf_counter()
    clock = RunClock(time_limit, start=t0)
    goals = goal_configurations(problem, seed=seed, deadline=clock.end)
    t_goals = time.perf_counter()
    if len(goals) == 0:
        return infeasible("no goal configuration: IK found no solution for the pose goal", "goal", problem.name)
    usable = check_endpoints(problem, goals)
    if usable.infeasible is not None:
        return usable.infeasible
    checker, label = _choose_checker(problem, options, checker, usable.goals)
    goals = usable.goals[checker.valid_batch(usable.goals)]
    log = RunLog(setup_time_s=setup_s, checker=label, goals_time_s=t_goals - t0,
                 endpoints_time_s=time.perf_counter() - t_goals)
    first = _sphere_first(problem, search, options, checker, label, goals, seed)
    if first is not None:
        log.sphere_first_escapes = first.ends.escapes
    attempts = _Attempts(search, problem, options, goals, first, seed, clock, log)
    solved = attempts.run(checker)
    log.checkers.append(attempts.checker)  # the checker in use at the end (the halved ones are in already)
    if attempts.timed_out is not None:
        return _timed_out(problem, name, time_limit, t0, log, attempts.timed_out)
    if solved is None:
        return _failed(problem, name, clock, log, attempts.last_failure)
    return _solved(problem, options, name, clock, log, first, goals, *solved)


class _Attempts:
    """The attempt loop of one run: fresh searches, and repairs of the segment a validation rejected.

    Attempt k draws its search seed and its shortcutting stream from the k-th child of the run's
    ``SeedSequence``, so a run's answer depends on the seed alone (and on where the clock stops it).
    Searches stop at ``clock.search_end()``, shortcutting at ``clock.simplify_end()``, validation at
    ``clock.end``; a validation the deadline interrupts ends the loop (``timed_out``).
    """

    def __init__(self, search: Search, problem: ArmPlanProblem, options: ArmPlannerOptions, goals: np.ndarray,
                 first: SphereFirst | None, seed: int, clock: RunClock, log: RunLog) -> None:
        self.search, self.problem, self.options, self.goals = search, problem, options, goals
        self.first, self.clock, self.log = first, clock, log
        self.streams = np.random.SeedSequence(seed).spawn(options.validation.max_attempts)
        self.last_failure: Validation | None = None
        self.timed_out: ValidationTimeout | None = None
        self.checker: MotionChecker | None = None
        # The sphere-only search's trees when it found no path: the first search with FCL
        # confirming continues them (sphere-free nodes and edges are FCL-free too).
        self.resume: object | None = None

    def run(self, checker: MotionChecker) -> tuple[Candidate, Validation] | None:
        """The first candidate that passes the final validation, with its validation; None when
        the attempts or the time run out."""
        self.checker = checker
        pending: SegmentRepair | None = None
        for attempt in range(self.options.validation.max_attempts):
            if time.perf_counter() >= self.clock.search_end():
                break
            self.log.attempts = attempt + 1
            candidate = self._repair(pending, attempt) if pending is not None else self._fresh(attempt)
            pending = None
            if candidate is None:
                continue
            validation = self._validate(candidate)
            if validation is None:
                return None
            if validation.valid:
                return candidate, validation
            self.last_failure = validation
            # The search's edge resolution let a motion through that the validator's finer one
            # rejects: halve the step for what follows.
            self.log.checkers.append(self.checker)
            self.checker = self.checker.with_step(max(self.checker.step * 0.5, self.options.validation.eps_m))
            self.log.edge_resolution_m = self.checker.step
            pending = plan_repair(self.problem, candidate, validation, self.checker)
        return None

    def _validate(self, candidate: Candidate) -> Validation | None:
        """The final validation of ``candidate``, to the run's deadline; None (and ``timed_out``
        set) when the deadline interrupted it."""
        ts = time.perf_counter()
        try:
            validation = validate(self.problem, candidate.path, self.options.validation.eps_m, self.clock.end)
        except ValidationTimeout as exc:
            self.timed_out = exc
            return None
        except CollisionUndecidedError as exc:
            validation = undecided(exc)
        finally:
            spent = time.perf_counter() - ts
            self.log.validation_time_s += spent
            self.clock.observe_validation(spent)
        return validation

    def _seed(self, attempt: int) -> int:
        return int(self.streams[attempt].generate_state(1)[0])

    def _search(self, request: SearchRequest) -> SearchOutcome:
        ts = time.perf_counter()
        outcome = self.search(request)
        self.log.search_time_s += time.perf_counter() - ts
        self.log.add_search(outcome.stats)
        return outcome

    def _simplify(self, path: np.ndarray, checker: MotionChecker, attempt: int, deadline: float) -> np.ndarray:
        ts = time.perf_counter()
        s = self.options.simplify
        # Past its share of the clock the raw path goes on as it is: validation needs the rest.
        if s.method == "shortcut" and ts < deadline:
            path = shortcut_path(path, checker, np.random.default_rng(self.streams[attempt]), rounds=s.rounds,
                                 candidates=s.candidates, deadline=deadline)
        self.log.simplify_time_s += time.perf_counter() - ts
        return path

    def _budget(self, attempt: int, sphere_first: bool) -> int | None:
        """Iterations of a fresh search; None (to the deadline) without budgets and at the last attempt."""
        budgets = self.search.budgets
        if budgets is None or attempt == self.options.validation.max_attempts - 1:
            return None
        if sphere_first:
            return budgets.sphere_first
        # Doubling with every restart (200, 400, 800, ...): easy problems restart soon, hard ones
        # still get long searches.
        return budgets.restart * 2 ** self.log.restarts if budgets.restart else None

    def _fresh(self, attempt: int) -> Candidate | None:
        """A new search from the start to the goals (the first one on the sphere model alone, when
        set up; the next one, with FCL confirming, continues its trees between the same ends)."""
        first = self.first if attempt == 0 else None
        resume, self.resume = self.resume, None
        ends = self.first.ends if first or resume is not None else None
        checker = first.checker if first else self.checker
        start, goals = (ends.start, ends.goals) if ends else (self.problem.start, self.goals)
        outcome = self._search(SearchRequest(start, goals, checker, self._seed(attempt), self.clock.search_end(),
                                             self._budget(attempt, first is not None), resume=resume))
        raw = outcome.path
        if first:
            self.log.sphere_first = "found" if raw is not None else "not found"
            self.resume = outcome.resume
        if resume is not None:
            found = "found" if raw is not None else "not found"
            self.log.sphere_first = f"not found; its trees continued with FCL: {found}"
        if raw is None:
            self.log.restarts += 1
            return None
        raw = _snap_endpoints(raw, start, goals)
        cap, end = self.options.simplify.time_s, self.clock.simplify_end()
        path = self._simplify(raw, checker, attempt, end if cap is None else min(end, time.perf_counter() + cap))
        if ends:
            # Back to the real ends along the escape edges (FCL accepted them).
            head, tail = _escape_edges(ends, self.problem.start, self.goals, path[-1])
            path, raw = np.vstack(head + [path] + tail), np.vstack(head + [raw] + tail)
        return Candidate(path, raw)

    def _repair(self, pending: SegmentRepair, attempt: int) -> Candidate | None:
        """Re-plan the segment ``pending`` names (at the halved edge step) and splice it in."""
        budgets = self.search.budgets
        a, b = pending.path[pending.lo], pending.path[pending.hi][None]
        sub = self._search(SearchRequest(a, b, self.checker, self._seed(attempt), self.clock.search_end(),
                                         (budgets.restart or None) if budgets else None, segment_repair=True)).path
        if sub is None:
            return None
        sub = self._simplify(_snap_endpoints(sub, a, b), self.checker, attempt, self.clock.simplify_end())
        self.log.segment_repairs += 1
        return pending.splice(sub)


def _snap_endpoints(path: np.ndarray, start: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The path with its first and last waypoints set exactly to the start and the nearest goal.

    Planners return copies of the states they were given, equal to round-off; snapping makes
    "starts and ends at the requested configuration" exact.
    """
    path = np.array(path, dtype=float)
    path[0] = start
    path[-1] = goals[int(np.argmin(np.linalg.norm(goals - path[-1], axis=1)))]
    return path


def _escape_edges(ends: SphereFreeEnds, start: np.ndarray, goals: np.ndarray,
                  last: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The waypoints (as (1, dof) rows) that lead from the real start to ``ends.start`` and from the
    escape nearest ``last`` to its real goal: empty where the end was used as it is."""
    g = ends.goal_of[int(np.argmin(np.linalg.norm(ends.goals - last, axis=1)))]
    head = [start[None]] if ends.start_escaped else []
    tail = [goals[g][None]] if g >= 0 else []
    return head, tail


def _solved(problem: ArmPlanProblem, options: ArmPlannerOptions, name: str, clock: RunClock, log: RunLog,
            first: SphereFirst | None, goals: np.ndarray, candidate: Candidate, validation: Validation) -> Result:
    """The solved Result: the validated path, and its timed trajectory when that validates too
    before the run's deadline."""
    path = candidate.path
    stats = log.as_dict()
    stats.update(planning_time_s=time.perf_counter() - clock.start, path_length_rad=path_length(path),
                 raw_path_length_rad=path_length(candidate.raw), waypoints=len(path),
                 sphere_first_states=first.checker.states if first is not None else 0)
    goal = goals[int(np.argmin(np.linalg.norm(goals - path[-1], axis=1)))]
    solution = JointPath(path, list(problem.robot.joint_names), goal)
    if options.timing.enabled:
        ts = time.perf_counter()
        timed = _timing(problem, options, path, clock)
        if isinstance(timed, TimedPath):
            solution = replace(solution, trajectory=timed.sampled(), waypoint_times=timed.waypoint_times)
            stats.update(trajectory_attempts=timed.attempts, trajectory=f"{timed.method}, validated",
                         duration_s=timed.duration_s)
        else:
            stats["trajectory"] = timed.reason
        stats["trajectory_time_s"] = time.perf_counter() - ts
    return Result(status=Status.SOLVED, planner=name, message="path found and validated",
                  solution=solution.to_dict(),
                  validation=validation, stats=stats, problem=problem.name)


def _timing(problem: ArmPlanProblem, options: ArmPlannerOptions, path: np.ndarray,
            clock: RunClock) -> TimedPath | Untimed:
    """The timed trajectory, its validation bounded by the run's deadline (the geometric path is
    the solution either way: a trajectory the clock cut short is left out, with the reason)."""
    from ..validate import validation_deadline

    if clock.remaining() <= 0:
        return Untimed("skipped: the time limit was reached before time parameterization")
    try:
        with validation_deadline(clock.end):
            return time_parameterize(problem, path, options.timing, options.validation.eps_m)
    except ValidationTimeout as exc:
        return Untimed(f"left out: {exc}")


def _timed_out(problem: ArmPlanProblem, name: str, time_limit: float, t0: float, log: RunLog,
               exc: ValidationTimeout) -> Result:
    """The timeout Result of a run whose final validation the deadline interrupted."""
    stats = log.as_dict()
    stats["planning_time_s"] = time.perf_counter() - t0
    message = (f"{name}: a path was found but not validated within the time limit of {time_limit:.3g} s "
               f"({exc.checked}); it is not reported")
    return Result(status=Status.TIMEOUT, planner=name, message=message, stats=stats, problem=problem.name)


def _failed(problem: ArmPlanProblem, name: str, clock: RunClock, log: RunLog,
            last_failure: Validation | None) -> Result:
    """The failed Result: the last validation failure, or the time limit."""
    stats = log.as_dict()
    stats["planning_time_s"] = time.perf_counter() - clock.start
    if last_failure is not None:
        message = f"{name}: every path found failed final FCL validation: {last_failure.details}"
    else:
        message = (f"{name}: no path found within the time limit of {clock.time_limit_s:.3g} s (the search "
                   f"stops {clock.reserve_s():.3g} s before it, kept for shortcutting and validation)")
    return Result(status=Status.FAILED, planner=name, message=message, validation=last_failure, stats=stats,
                  problem=problem.name)
