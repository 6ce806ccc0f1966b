"""OMPL geometric planners on the arm's joint space (OMPL 2.0.1 nanobind bindings).

The joint space is a ``RealVectorStateSpace`` bounded by the joint limits. Edges go through
``BatchMotionValidator``, an ``ob.MotionValidator`` subclass that checks a whole edge in ONE
batched call of our ``MotionChecker`` (so Python runs once per edge, not once per sample);
single states (samplers, goal checks) use the same checker. OMPL's random generator is seeded
per run with ``ou.RNG.setSeed`` before any planner object is built, which makes a run
deterministic (checked by the tests).

Optimizing planners (RRT*, Informed RRT*, BIT*, PRM*, AORRTC) would use the whole time limit;
they run in two phases: until the first exact solution, then at most ``improve_time_s`` more,
stopping early once the path-length objective meets its cost threshold
(``cost_threshold_factor`` times the straight start–goal distance, or an absolute
``cost_threshold``); the best path so far is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .motion_check import MotionChecker
from .search import SearchOutcome, SearchRequest

OMPL_PLANNERS = ("RRTConnect", "RRTstar", "InformedRRTstar", "BITstar", "PRMstar", "KPIECE1", "FMT", "AORRTC")
OPTIMIZING = frozenset({"RRTstar", "InformedRRTstar", "BITstar", "PRMstar", "AORRTC"})


def _ompl():
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    return ob, og, ou


def seed_ompl(seed: int) -> None:
    """Seed OMPL's global seed generator (0 is not a valid OMPL seed, so seeds are shifted by one).

    OMPL logs an error when seeding after the first RNG was created, but it does re-seed the
    generator; planners and samplers built afterwards draw deterministic seeds from it.
    """
    ob, og, ou = _ompl()
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) % (2**31 - 2) + 1)
    finally:
        ou.setLogLevel(level)


def _state_to_array(s, dof: int) -> np.ndarray:
    return np.array(s[0:dof], dtype=float)


PROGRESS_INTERVAL_S = 0.05  # OMPL's Benchmark::Request::timeBetweenUpdates default


def make_motion_validator(si, checker: MotionChecker, dof: int):
    """A ``ob.MotionValidator`` that checks each whole edge in one batched ``checker`` call.

    With ``progress_of`` set to a planner that has ``bestCost()`` (RRT*, BIT*, AORRTC, ...), it
    also samples ``(time since progress_t0, best cost)`` into ``progress`` at most every
    ``PROGRESS_INTERVAL_S``: OMPL's planner progress properties are not bound in Python, and
    the validator runs in the planner's thread throughout its search.
    """
    ob, _, _ = _ompl()

    class BatchMotionValidator(ob.MotionValidator):
        def __init__(self, si_) -> None:
            super().__init__(si_)
            self.edges = 0
            self.progress_of = None
            self.progress_t0 = 0.0
            self.progress: list[list[float]] = []

        def sample_progress(self) -> None:
            t = time.perf_counter() - self.progress_t0
            self.progress.append([t, float(self.progress_of.bestCost().value())])

        def checkMotion(self, s1, s2, *rest) -> bool:
            self.edges += 1
            if self.progress_of is not None and (
                    not self.progress or time.perf_counter() - self.progress_t0 - self.progress[-1][0]
                    >= PROGRESS_INTERVAL_S):
                self.sample_progress()
            return checker.edge_valid(_state_to_array(s1, dof), _state_to_array(s2, dof))

    return BatchMotionValidator(si)


def _configure(planner, name: str, opts: Any) -> None:
    """Apply the typed options of ``opts`` through the planner's setters."""
    if getattr(opts, "range", 0.0) and hasattr(planner, "setRange"):
        planner.setRange(float(opts.range))
    if hasattr(opts, "goal_bias") and hasattr(planner, "setGoalBias"):
        planner.setGoalBias(float(opts.goal_bias))
    if getattr(opts, "rewire_factor", None) is not None and hasattr(planner, "setRewireFactor"):
        planner.setRewireFactor(float(opts.rewire_factor))
    if name == "BITstar":
        planner.setSamplesPerBatch(int(opts.samples_per_batch))
        planner.setStopOnSolnImprovement(bool(opts.stop_on_first_solution))
    if name == "KPIECE1":
        planner.setBorderFraction(float(opts.border_fraction))
    if name == "FMT":
        planner.setNumSamples(int(opts.num_samples))
        planner.setRadiusMultiplier(float(opts.radius_multiplier))


def _simple_setup(start: np.ndarray, goals: np.ndarray, checker: MotionChecker):
    """OMPL's ``SimpleSetup`` on the joint box of ``checker`` with its state test and the batched
    motion validator, from ``start`` (dof,) to any of ``goals`` (G, dof); returns (setup, space
    information, motion validator, the allocated states, kept alive by the caller)."""
    ob, og, _ = _ompl()
    dof = len(start)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(checker.lower[i]))
        bounds.setHigh(i, float(checker.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(lambda s: checker.valid(_state_to_array(s, dof)))
    mv = make_motion_validator(si, checker, dof)
    si.setMotionValidator(mv)
    s0 = space.allocState()
    s0[0:dof] = [float(v) for v in start]
    goal_states = []
    for g in goals:
        gs = space.allocState()
        gs[0:dof] = [float(v) for v in g]
        goal_states.append(gs)
    if len(goal_states) == 1:
        ss.setStartAndGoalStates(s0, goal_states[0], 1e-9)
    else:
        ss.addStartState(s0)
        goal = ob.GoalStates(si)
        for gs in goal_states:
            goal.addState(gs)
        goal.setThreshold(1e-9)
        ss.setGoal(goal)
    return ss, si, mv, (space, s0, goal_states)


def plan_ompl(name: str, start: np.ndarray, goals: np.ndarray, checker: MotionChecker, seed: int,
              deadline: float, opts: Any) -> tuple[np.ndarray | None, dict]:
    """Run OMPL planner ``name`` from ``start`` (dof,) to any of ``goals`` (G, dof) until ``deadline``.

    Returns the raw (unsimplified) exact solution path (M, dof) or None, and stats
    (``edges_checked``, ``ompl_status``, ``best_cost``; for planners with ``bestCost()``,
    ``progress``: [[s since solve started, best cost (rad, inf before a solution)], ...]).
    """
    if name not in OMPL_PLANNERS:
        raise ValueError(f"unknown OMPL planner {name!r}; known: {', '.join(OMPL_PLANNERS)}")
    ob, og, ou = _ompl()
    ou.setLogLevel(ou.LOG_ERROR)
    seed_ompl(seed)
    dof = len(start)
    ss, si, mv, _states = _simple_setup(start, goals, checker)
    objective = ob.PathLengthOptimizationObjective(si)
    threshold = np.inf
    if name in OPTIMIZING:
        straight = float(np.min(np.linalg.norm(goals - start, axis=1)))
        threshold = opts.cost_threshold if opts.cost_threshold is not None else opts.cost_threshold_factor * straight
        # Phase 1 accepts any exact solution: OMPL's anytime planners stop once the best cost
        # meets the objective's threshold (they do not post intermediate solutions to the
        # problem definition, so an exact-solution termination condition would never fire).
        objective.setCostThreshold(ob.Cost(float("inf")))
    ss.setOptimizationObjective(objective)
    planner = getattr(og, name)(si)
    _configure(planner, name, opts)
    ss.setPlanner(planner)
    ss.setup()
    remaining = deadline - time.perf_counter()
    stats: dict = {"ompl_status": "not run", "edges_checked": 0}
    if remaining <= 0:
        return None, stats
    if hasattr(planner, "bestCost"):
        mv.progress_of, mv.progress_t0 = planner, time.perf_counter()
    status = ss.solve(float(remaining))
    if name in OPTIMIZING and ss.haveExactSolutionPath():
        # Phase 2: improve for at most improve_time_s, stopping early at the real threshold.
        stats["first_cost"] = float(ss.getSolutionPath().length())
        objective.setCostThreshold(ob.Cost(float(threshold)))
        improve = min(float(opts.improve_time_s), deadline - time.perf_counter())
        if improve > 0 and not objective.isSatisfied(ob.Cost(stats["first_cost"])):
            status = ss.solve(improve)
    stats["ompl_status"] = status.asString()
    stats["edges_checked"] = mv.edges
    if mv.progress_of is not None:
        mv.sample_progress()
        stats["progress"] = mv.progress
    if not ss.haveExactSolutionPath():
        return None, stats
    path = ss.getSolutionPath()
    stats["best_cost"] = float(path.length())
    out = np.array([_state_to_array(s, dof) for s in path.getStates()])
    # Keep the validator object alive until OMPL is done with it.
    del mv
    return out, stats


def plan_ompl_naive(start: np.ndarray, goal: np.ndarray, in_collision, lower: np.ndarray, upper: np.ndarray,
                    seed: int, time_limit: float, resolution: float = 0.01,
                    range_: float = 0.0) -> tuple[np.ndarray | None, dict]:
    """Baseline: OMPL RRTConnect with a plain per-state Python validity callback.

    ``in_collision(q (dof,)) -> bool`` is called once per state (e.g. FCL ``Scene.in_collision``);
    OMPL's own discrete motion validator samples edges at ``resolution`` (fraction of the space's
    maximum extent). Returns the raw path (M, dof) or None, and stats.
    """
    ob, og, ou = _ompl()
    ou.setLogLevel(ou.LOG_ERROR)
    seed_ompl(seed)
    dof = len(start)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    calls = [0]

    def valid(s) -> bool:
        calls[0] += 1
        q = _state_to_array(s, dof)
        return bool(np.all(q >= lower - 1e-12) and np.all(q <= upper + 1e-12) and not in_collision(q))

    ss.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(resolution)
    s0 = space.allocState()
    s0[0:dof] = [float(v) for v in start]
    g0 = space.allocState()
    g0[0:dof] = [float(v) for v in goal]
    ss.setStartAndGoalStates(s0, g0, 1e-9)
    planner = og.RRTConnect(si)
    if range_:
        planner.setRange(float(range_))
    ss.setPlanner(planner)
    ss.setup()
    status = ss.solve(float(time_limit))
    stats = {"ompl_status": status.asString(), "state_checks": calls[0]}
    if not ss.haveExactSolutionPath():
        return None, stats
    path = ss.getSolutionPath()
    return np.array([_state_to_array(s, dof) for s in path.getStates()]), stats


@dataclass(frozen=True)
class OMPLStats:
    """An OMPL search's counts: edges its motion validator checked, OMPL's status, and for the
    optimizing planners the cost (rad) of the first and of the returned solution."""

    edges_checked: int = 0
    ompl_status: str = "not run"
    ompl_cost: float | None = None
    ompl_first_cost: float | None = None
    progress: tuple[tuple[float, float], ...] = ()  # (s since the search started, best cost rad)

    def then(self, later: OMPLStats) -> OMPLStats:
        """Over two attempts: edges add up, the rest is the later search's where it has them."""
        return replace(later, edges_checked=self.edges_checked + later.edges_checked,
                       ompl_cost=later.ompl_cost if later.ompl_cost is not None else self.ompl_cost,
                       ompl_first_cost=later.ompl_first_cost if later.ompl_first_cost is not None
                       else self.ompl_first_cost,
                       progress=later.progress or self.progress)

    def as_dict(self) -> dict:
        out = {"edges_checked": self.edges_checked, "ompl_status": self.ompl_status}
        if self.ompl_cost is not None:
            out["ompl_cost"] = self.ompl_cost
        if self.ompl_first_cost is not None:
            out["ompl_first_cost"] = self.ompl_first_cost
        if self.progress:
            out["progress"] = [list(p) for p in self.progress]
        return out


class OMPLSearch:
    """OMPL planner ``name`` as the pipeline's ``Search`` (no iteration budgets: OMPL runs to the
    deadline; a segment repair at most ``settings.repair_time_s``)."""

    budgets = None

    def __init__(self, name: str, settings: Any) -> None:
        self.name, self.settings = name, settings

    def __call__(self, request: SearchRequest) -> SearchOutcome:
        deadline = request.deadline
        if request.segment_repair:
            deadline = min(deadline, time.perf_counter() + self.settings.repair_time_s)
        path, st = plan_ompl(self.name, request.start, request.goals, request.checker, request.seed, deadline,
                             self.settings)
        return SearchOutcome(path, OMPLStats(st["edges_checked"], st["ompl_status"], st.get("best_cost"),
                                             st.get("first_cost"),
                                             tuple((float(t), float(c)) for t, c in st.get("progress", ()))))


@dataclass(frozen=True)
class NaiveStats:
    """The baseline's count of per-state validity callbacks."""

    state_checks: int = 0

    def then(self, later: NaiveStats) -> NaiveStats:
        return NaiveStats(self.state_checks + later.state_checks)

    def as_dict(self) -> dict:
        return {"state_checks": self.state_checks}


class NaiveOMPLSearch:
    """The baseline as a ``Search``: OMPL RRTConnect with FCL called per state on ``scene``,
    single-goal (the goal nearest the start); the request's checker is not used."""

    budgets = None

    def __init__(self, scene, lower: np.ndarray, upper: np.ndarray, settings: Any) -> None:
        self.scene, self.lower, self.upper, self.settings = scene, lower, upper, settings

    def __call__(self, request: SearchRequest) -> SearchOutcome:
        goals = request.goals
        goal = goals[int(np.argmin(np.linalg.norm(goals - request.start, axis=1)))] if len(goals) > 1 else goals[0]
        path, st = plan_ompl_naive(request.start, goal, self.scene.in_collision, self.lower, self.upper, request.seed,
                                   max(0.0, request.deadline - time.perf_counter()),
                                   resolution=self.settings.resolution, range_=self.settings.range)
        return SearchOutcome(path, NaiveStats(st["state_checks"]))
