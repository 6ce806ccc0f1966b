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
from typing import Any

import numpy as np

from .motion_check import MotionChecker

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
