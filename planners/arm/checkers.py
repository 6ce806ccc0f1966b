"""The search's collision checkers: a ``MotionChecker`` of kind "spheres", "spheres_fcl" or "fcl".

Edges are sampled so that no point of the robot moves more than ``edge_resolution_m`` (m) between
samples, by the validator's per-joint motion bound (``validate.motion_bound``), the one the final
FCL validation densifies with. With the sphere model, whole edges are screened first by the
compiled ``SphereChecker.edges_free`` (``swept_edges``: spheres grown by half the motion between
samples, so an edge it clears is free for the continuous motion too); "spheres_fcl" then lets FCL
decide only the states the spheres flag, along an edge in order (see ``MotionChecker``).
"""

from __future__ import annotations

import weakref

import numpy as np

from .motion_check import MotionChecker, SphereSearch
from .problem import ArmPlanProblem
from .settings import CheckerSettings

_SPHERE_CHECKERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def sphere_checker(problem: ArmPlanProblem, inflate_m: float = 0.0, cover: str = "fine"):
    """The problem scene's ``SphereChecker`` (built once per scene, inflation and cover, then reused)."""
    per_scene = _SPHERE_CHECKERS.setdefault(problem.scene, {})
    checker = per_scene.get((inflate_m, cover))
    if checker is None:
        from ..spheres import SphereChecker

        checker = SphereChecker(problem.scene, inflate_m=inflate_m, cover=cover)
        per_scene[(inflate_m, cover)] = checker
    return checker


def motion_checker(problem: ArmPlanProblem, settings: CheckerSettings) -> MotionChecker:
    """The search's checker for ``settings`` (see ``CheckerSettings``).

    Raises ``ValueError`` for an inflation with a kind that confirms with FCL (FCL cannot inflate
    the robot, and its answers are of the uninflated robot).
    """
    from ..validate import motion_bound

    lim = problem.robot.limits
    weights = motion_bound(problem.robot).weights
    if settings.kind != "spheres" and settings.inflate_m:
        raise ValueError(f"checker.inflate_m needs checker.kind 'spheres' (got {settings.kind!r}: FCL decides "
                         "contacts of the uninflated robot)")
    if settings.kind == "fcl":
        return MotionChecker(problem.scene.in_collision_batch, lim.lower, lim.upper, settings.edge_resolution_m,
                             weights=weights)
    spheres = sphere_checker(problem, settings.inflate_m, settings.sphere_cover)
    swept = settings.swept_edges

    def edges_free(A: np.ndarray, B: np.ndarray, counts: np.ndarray) -> np.ndarray:
        return spheres.edges_free(A, B, counts=counts, swept=swept)

    alone = settings.kind == "spheres"
    return MotionChecker(spheres.in_collision_batch, lim.lower, lim.upper, settings.edge_resolution_m,
                         weights=weights, confirm=None if alone else problem.scene.in_collision_batch,
                         edges_free=edges_free, first_hit=spheres.edges_first_hit,
                         sphere_search=SphereSearch(spheres, swept) if alone else None)
