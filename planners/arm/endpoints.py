"""The endpoint stage: exact checks of the start and the goals, and escapes for a sphere-only search.

``check_endpoints`` tests the start and every goal against the joint limits and FCL: an unusable
start, or no usable goal, is an ``infeasible`` Result naming the joint or the contact pair.
``sphere_free_ends`` prepares the first search on the sphere model alone: the conservative
spheres may flag an end FCL calls free (a grasp does), and such an end is left along a short
FCL-checked edge to a state the spheres clear.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..result import Result, Status
from .motion_check import MotionChecker
from .problem import ArmPlanProblem


@dataclass(frozen=True)
class UsableEnds:
    """The goals (G', dof) that passed, or ``infeasible``, the Result to return when none did (or the
    start failed)."""

    goals: np.ndarray
    infeasible: Result | None = None


@dataclass(frozen=True)
class SphereFreeEnds:
    """Start (dof,) and goals (G', dof) that the sphere model clears; ``goal_of`` (G',): -1 for a goal
    used as it is, else the index (in the goals given) of the goal an escape state leaves;
    ``start_escaped``: the start is an escape state of the real start."""

    start: np.ndarray
    goals: np.ndarray
    goal_of: np.ndarray
    start_escaped: bool

    @property
    def escapes(self) -> int:
        """Escape states used in all."""
        return int((self.goal_of >= 0).sum() + self.start_escaped)


def infeasible(message: str, where: str, problem: str = "", contacts=()) -> Result:
    """An ``infeasible`` Result; ``where`` ("start" or "goal") and the contact pairs go into its stats."""
    return Result(status=Status.INFEASIBLE, planner="", message=message, problem=problem,
                  stats={"infeasible_at": where, "contacts": [list(p) for p in contacts]})


def _limit_problems(robot, q: np.ndarray) -> str:
    bad = robot.limits.violations(q)
    return "; ".join(f"{robot.joint_names[i]} = {v:.4f} outside [{lo:.4f}, {hi:.4f}]" for i, v, lo, hi in bad)


def _pairs_text(pairs) -> str:
    return ", ".join(f"{a} <-> {b}" for a, b in pairs)


def check_endpoints(problem: ArmPlanProblem, goals: np.ndarray) -> UsableEnds:
    """The usable goals of ``goals`` (G, dof), or an ``infeasible`` Result (limits and FCL, exact)."""
    robot, scene, name = problem.robot, problem.scene, problem.name
    why = _limit_problems(robot, problem.start)
    if why:
        return UsableEnds(goals, infeasible(f"start configuration outside the joint limits: {why}", "start", name))
    contacts = scene.contacts(problem.start)
    if contacts:
        return UsableEnds(goals, infeasible(f"start configuration in collision: {_pairs_text(contacts)}", "start",
                                            name, contacts))
    usable, reasons, all_contacts = [], [], []
    for i, g in enumerate(goals):
        why = _limit_problems(robot, g)
        if why:
            reasons.append(f"goal {i} outside the joint limits: {why}")
            continue
        contacts = scene.contacts(g)
        if contacts:
            reasons.append(f"goal {i} in collision: {_pairs_text(contacts)}")
            all_contacts.extend(contacts)
            continue
        usable.append(i)
    if not usable:
        return UsableEnds(goals, infeasible("; ".join(reasons), "goal", name, all_contacts))
    return UsableEnds(goals[usable])


def escape_states(q: np.ndarray, count: int, spheres: MotionChecker, exact: MotionChecker,
                  rng: np.random.Generator, tries: int = 24, radii: tuple[float, ...] = (0.1, 0.2, 0.4)) -> np.ndarray:
    """Up to ``count`` states q + r·u (u random unit directions, r from ``radii`` rad, ``tries`` per
    radius, clipped to the bounds) that ``spheres`` clears and whose straight edge from q the
    ``exact`` checker accepts; (k, dof), k ≤ count."""
    found: list[np.ndarray] = []
    for r in radii:
        u = rng.normal(size=(tries, len(q)))
        C = np.clip(q + r * u / np.linalg.norm(u, axis=1)[:, None], spheres.lower, spheres.upper)
        C = C[spheres.valid_batch(C)]
        if len(C):
            C = C[exact.edges_valid(np.broadcast_to(q, C.shape), C)]
        found.extend(C[: count - len(found)])
        if len(found) >= count:
            break
    return np.array(found).reshape(-1, len(q))


def sphere_free_ends(start: np.ndarray, goals: np.ndarray, spheres: MotionChecker, exact: MotionChecker,
                     rng: np.random.Generator, per_end: int = 2) -> SphereFreeEnds | None:
    """Ends for a search on the sphere model alone (``spheres``), or None when there are none.

    An end the spheres clear is kept. A start they flag (FCL-free: the caller checked) is
    replaced by one escape state; when they flag every goal, each is replaced by up to
    ``per_end`` escape states (see ``escape_states``; ``exact`` screens with the spheres and lets
    FCL decide).
    """
    escaped = not spheres.valid(start)
    if escaped:
        esc = escape_states(start, 1, spheres, exact, rng)
        if not len(esc):
            return None
        start = esc[0]
    free = spheres.valid_batch(goals)
    out, goal_of = [goals[free]], [np.full(int(free.sum()), -1)]
    if not free.any():
        for i in np.flatnonzero(~free):
            esc = escape_states(goals[i], per_end, spheres, exact, rng)
            out.append(esc)
            goal_of.append(np.full(len(esc), i))
    quick_goals, goal_of = np.vstack(out), np.concatenate(goal_of)
    return SphereFreeEnds(start, quick_goals, goal_of, escaped) if len(quick_goals) else None
