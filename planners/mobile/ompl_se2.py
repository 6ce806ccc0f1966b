"""Car-like and differential-drive bases through OMPL 2.0.1: SE2 with Dubins / Reeds–Shepp (geometric)
and a control-based unicycle planner. States are checked with the exact footprint in FCL.

OMPL's seed is process-global (``ou.RNG.setSeed``); it is set before every solve, which gave identical
results for identical seeds in our checks. Yaw is kept in [-pi, pi) (OMPL's SO2 bounds).
"""

from __future__ import annotations

import math

import numpy as np

from .paths import wrap_angle
from .problem import MobilePlanProblem
from .validate import FootprintChecker

GEOMETRIC_PLANNERS = ("RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BKPIECE1", "LBKPIECE1")


def _seed(seed: int) -> None:
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) + 1)  # OMPL treats seed 0 as "pick one at random"
    ou.setLogLevel(ou.LOG_WARN)


def _set(state, q: np.ndarray) -> None:
    state.setX(float(q[0]))
    state.setY(float(q[1]))
    state.setYaw(float(wrap_angle(float(q[2]))))


def _bounds(problem: MobilePlanProblem):
    from ompl import base as ob

    x0, y0, x1, y1 = problem.world.bounds
    b = ob.RealVectorBounds(2)
    b.setLow(0, x0)
    b.setLow(1, y0)
    b.setHigh(0, x1)
    b.setHigh(1, y1)
    return b


def make_space(kind: str, turning_radius: float):
    """An OMPL SE2-family state space: ``'dubins'``, ``'reeds_shepp'`` or ``'se2'``."""
    from ompl import base as ob

    if kind == "dubins":
        return ob.DubinsStateSpace(turning_radius)
    if kind == "reeds_shepp":
        return ob.ReedsSheppStateSpace(turning_radius)
    if kind == "se2":
        return ob.SE2StateSpace()
    raise ValueError(f"unknown SE2 space {kind!r}; use 'dubins', 'reeds_shepp' or 'se2'")


def plan_geometric(problem: MobilePlanProblem, space_kind: str, planner: str, time_limit: float, seed: int,
                   resolution: float, simplify: bool, step_m: float) -> tuple[np.ndarray | None, dict]:
    """SE2 path (M, 3) from an OMPL geometric planner, densely interpolated (every ≤ step_m along xy)."""
    from ompl import base as ob
    from ompl import geometric as og

    if planner not in GEOMETRIC_PLANNERS:
        raise ValueError(f"unknown OMPL planner {planner!r}; choose from {', '.join(GEOMETRIC_PLANNERS)}")
    _seed(seed)
    sp = make_space(space_kind, problem.turning_radius)
    sp.setBounds(_bounds(problem))
    # states keep the problem's margin, so the swept final check (footprint + eps/2) passes between them
    chk = FootprintChecker(problem.world, problem.footprint, grow_m=problem.clearance_margin)
    ss = og.SimpleSetup(sp)
    ss.setStateValidityChecker(lambda s: chk.collision(np.array([s.getX(), s.getY(), s.getYaw()])) is None)
    si = ss.getSpaceInformation()
    if space_kind == "dubins":
        mv = ob.DubinsMotionValidator(si)
    elif space_kind == "reeds_shepp":
        mv = ob.ReedsSheppMotionValidator(si)
    else:
        mv = None
    if mv is not None:
        si.setMotionValidator(mv)
    si.setStateValidityCheckingResolution(resolution)
    a, g = sp.allocState(), sp.allocState()
    _set(a, problem.start)
    _set(g, problem.goal)
    ss.setStartAndGoalStates(a, g)
    ss.setPlanner(getattr(og, planner)(si))
    status = ss.solve(time_limit)
    stats = {"ompl_status": status.asString(), "space": space_kind, "ompl_planner": planner}
    if not ss.haveExactSolutionPath():
        return None, {**stats, "reason": f"OMPL: {status.asString()}"}
    if simplify:
        # no time bound (0 = run to convergence): a time-bounded simplification differs with machine load
        ss.simplifySolution(0.0)
    path = ss.getSolutionPath()
    states = path.getStates()
    stats["ompl_length_m"] = float(path.length())
    stats["state_space_length_m"] = float(sum(sp.distance(states[i], states[i + 1])
                                              for i in range(len(states) - 1)))
    n = max(2, int(math.ceil(path.length() / step_m)) + 1)
    path.interpolate(n)
    out = np.array([[s.getX(), s.getY(), s.getYaw()] for s in path.getStates()])
    return out, stats


def plan_control(problem: MobilePlanProblem, time_limit: float, seed: int, v_max: float, v_min: float,
                 w_max: float, step_s: float, goal_tolerance: float) -> tuple[np.ndarray | None, dict]:
    """Unicycle ``x' = v cos θ, y' = v sin θ, θ' = ω`` with oc.RRT; returns the propagated SE2 states."""
    from ompl import base as ob
    from ompl import control as oc

    _seed(seed)
    sp = ob.SE2StateSpace()
    sp.setBounds(_bounds(problem))
    cs = oc.RealVectorControlSpace(sp, 2)
    cb = ob.RealVectorBounds(2)
    cb.setLow(0, v_min)
    cb.setHigh(0, v_max)
    cb.setLow(1, -w_max)
    cb.setHigh(1, w_max)
    cs.setBounds(cb)
    chk = FootprintChecker(problem.world, problem.footprint, grow_m=problem.clearance_margin)
    ss = oc.SimpleSetup(cs)
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(lambda s: si.satisfiesBounds(s) and chk.collision(
        np.array([s.getX(), s.getY(), s.getYaw()])) is None)

    def propagate(start, control, duration, result):
        x, y, th = start.getX(), start.getY(), start.getYaw()
        v, w = control[0], control[1]
        # exact integration of the unicycle over the step (arc), not Euler
        if abs(w) > 1e-9:
            result.setX(x + v / w * (math.sin(th + w * duration) - math.sin(th)))
            result.setY(y - v / w * (math.cos(th + w * duration) - math.cos(th)))
        else:
            result.setX(x + v * duration * math.cos(th))
            result.setY(y + v * duration * math.sin(th))
        result.setYaw(th + w * duration)
        sp.enforceBounds(result)

    ss.setStatePropagator(propagate)
    si.setPropagationStepSize(step_s)
    si.setMinMaxControlDuration(1, 20)
    a, g = sp.allocState(), sp.allocState()
    _set(a, problem.start)
    _set(g, problem.goal)
    ss.setStartAndGoalStates(a, g, goal_tolerance)
    ss.setPlanner(oc.RRT(si))
    status = ss.solve(time_limit)
    stats = {"ompl_status": status.asString()}
    if not ss.haveExactSolutionPath():
        return None, {**stats, "reason": f"OMPL: {status.asString()}"}
    path = ss.getSolutionPath()
    path.interpolate()
    out = np.array([[s.getX(), s.getY(), s.getYaw()] for s in path.getStates()])
    stats["goal_error_m"] = float(np.linalg.norm(out[-1, :2] - problem.goal[:2]))
    stats["controls"] = path.getControlCount()
    return out, stats
