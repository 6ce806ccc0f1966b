"""Sampling-based arm planners registered for kind ``arm_plan``.

- ``arm.rrt_connect``: our RRT-Connect (``rrt_connect.py``): compiled on the sphere model alone, then
  batched numpy with FCL confirming what the spheres flag.
- ``arm.ompl.<planner>``: OMPL geometric planners with the batched motion validator
  (``ompl_planners.py``): rrt_connect, rrt_star, informed_rrt_star, bit_star, prm_star, kpiece1,
  fmt, aorrtc.
- ``arm.ompl.rrt_connect_naive``: the baseline, OMPL RRTConnect with a plain per-state FCL
  validity callback and OMPL's own discrete edge checks.

All share ``pipeline.solve_with``: exact start/goal checks, shortcutting, final FCL validation,
re-planning on a failed validation.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from pydantic import Field

from ..registry import register_planner
from ..result import Result
from .ompl_planners import plan_ompl, plan_ompl_naive
from .pipeline import ArmPlannerOptions, SearchContext, solve_with
from .problem import ArmPlanProblem
from .rrt_connect import plan_rrt_connect

KIND = ("arm_plan",)


class RRTConnectOptions(ArmPlannerOptions):
    """``range``: extend step (rad, L2 in joint space). ``try_direct``: test the straight
    start–goal edges first. ``batch``: extensions (and greedy connects) per iteration, all
    checked in one call (1 = classic RRT-Connect). On the sphere model alone the search is one
    compiled loop of classic RRT-Connect, ``batch`` samples per iteration of its budget."""

    range: float = 1.0
    try_direct: bool = True
    batch: int = Field(default=16, ge=1, le=1024)


@register_planner("arm.rrt_connect", kinds=KIND, options=RRTConnectOptions,
                  summary="RRT-Connect: compiled on spheres, then batched with FCL confirming; shortcut, FCL-validated")
def solve_rrt_connect(problem: ArmPlanProblem, options: RRTConnectOptions, seed: int, time_limit: float) -> Result:
    def search(ctx: SearchContext) -> np.ndarray | None:
        path, st = plan_rrt_connect(ctx.start, ctx.goals, ctx.checker, np.random.default_rng(ctx.seed),
                                    ctx.deadline, step_range=options.range,
                                    try_direct=options.try_direct and not ctx.repair,
                                    batch=options.batch,
                                    max_iterations=ctx.max_iterations or 1_000_000)
        ctx.stats["iterations"] = ctx.stats.get("iterations", 0) + st.iterations
        ctx.stats["tree_nodes"] = st.nodes_start_tree + st.nodes_goal_tree
        ctx.stats["direct"] = st.direct
        return path

    return solve_with(search, problem, options, seed, time_limit, "arm.rrt_connect", iteration_budgets=True)


# ---- OMPL -------------------------------------------------------------------------------------


class OMPLOptions(ArmPlannerOptions):
    """``range``: OMPL's maximum motion length (rad); 0 lets OMPL choose (20 % of the extent).
    ``repair_time_s``: time cap (s) of OMPL re-planning one segment the final validation
    rejected; a repair that does not finish in time hands over to a fresh search."""

    range: float = 0.0
    repair_time_s: float = 0.5


class OMPLOptimizingOptions(OMPLOptions):
    """Optimizing planners search until their first exact solution, then improve it for at most
    ``improve_time_s`` (s), stopping early at a path no longer than ``cost_threshold`` (rad) or,
    when that is None, ``cost_threshold_factor`` times the straight start–goal distance; the
    run's time limit bounds everything."""

    cost_threshold: float | None = None
    cost_threshold_factor: float = 1.5
    improve_time_s: float = 0.5


class OMPLRRTStarOptions(OMPLOptimizingOptions):
    goal_bias: float = 0.05
    rewire_factor: float = 1.1


class OMPLBITStarOptions(OMPLOptimizingOptions):
    samples_per_batch: int = 100
    rewire_factor: float = 1.1
    stop_on_first_solution: bool = False


class OMPLKPIECEOptions(OMPLOptions):
    goal_bias: float = 0.05
    border_fraction: float = 0.9


class OMPLFMTOptions(OMPLOptions):
    """``num_samples``: FMT*'s batch of samples (FMT* checks its time limit only between phases,
    so large batches overrun it); ``radius_multiplier``: connection radius factor."""

    num_samples: int = 300
    radius_multiplier: float = 1.1


def _ompl_solver(ompl_name: str, planner_id: str):
    def solve(problem: ArmPlanProblem, options, seed: int, time_limit: float) -> Result:
        def search(ctx: SearchContext) -> np.ndarray | None:
            deadline = ctx.deadline
            if ctx.repair:
                deadline = min(deadline, time.perf_counter() + options.repair_time_s)
            path, st = plan_ompl(ompl_name, ctx.start, ctx.goals, ctx.checker, ctx.seed, deadline, options)
            ctx.stats["edges_checked"] = ctx.stats.get("edges_checked", 0) + st["edges_checked"]
            ctx.stats["ompl_status"] = st["ompl_status"]
            if "best_cost" in st:
                ctx.stats["ompl_cost"] = st["best_cost"]
            if "first_cost" in st:
                ctx.stats["ompl_first_cost"] = st["first_cost"]
            if st.get("progress"):  # (s since the search stage started, best cost) over all searches
                offset = ctx.stats.get("search_time_s", 0.0)
                ctx.stats.setdefault("progress", []).extend([t + offset, c] for t, c in st["progress"])
            return path

        return solve_with(search, problem, options, seed, time_limit, planner_id)

    solve.__doc__ = f"OMPL {ompl_name} on the joint space with the batched motion validator."
    return solve


_OMPL_REGISTRY = (
    ("RRTConnect", "arm.ompl.rrt_connect", OMPLOptions),
    ("RRTstar", "arm.ompl.rrt_star", OMPLRRTStarOptions),
    ("InformedRRTstar", "arm.ompl.informed_rrt_star", OMPLRRTStarOptions),
    ("BITstar", "arm.ompl.bit_star", OMPLBITStarOptions),
    ("PRMstar", "arm.ompl.prm_star", OMPLOptimizingOptions),
    ("KPIECE1", "arm.ompl.kpiece1", OMPLKPIECEOptions),
    ("FMT", "arm.ompl.fmt", OMPLFMTOptions),
    ("AORRTC", "arm.ompl.aorrtc", OMPLOptimizingOptions),
)

for _name, _id, _opts in _OMPL_REGISTRY:
    register_planner(_id, kinds=KIND, options=_opts,
                     summary=f"OMPL {_name}, batched motion validator, shortcut, FCL-validated")(
        _ompl_solver(_name, _id))


class NaiveOptions(ArmPlannerOptions):
    """The baseline: ``resolution`` is OMPL's state validity checking resolution (fraction of the
    joint space's maximum extent); ``range`` as for OMPL (0 = OMPL's default)."""

    checker: Literal["spheres", "fcl"] = "fcl"
    simplify: Literal["shortcut", "none"] = "none"
    resolution: float = 0.005
    range: float = 0.0


@register_planner("arm.ompl.rrt_connect_naive", kinds=KIND, options=NaiveOptions,
                  summary="baseline: OMPL RRTConnect with a per-state FCL Python callback")
def solve_naive(problem: ArmPlanProblem, options: NaiveOptions, seed: int, time_limit: float) -> Result:
    scene = problem.scene
    lim = problem.robot.limits

    def search(ctx: SearchContext) -> np.ndarray | None:
        if len(ctx.goals) > 1:
            # The baseline is single-goal: it takes the goal nearest the start.
            goal = ctx.goals[int(np.argmin(np.linalg.norm(ctx.goals - ctx.start, axis=1)))]
        else:
            goal = ctx.goals[0]
        path, st = plan_ompl_naive(ctx.start, goal, scene.in_collision, lim.lower, lim.upper, ctx.seed,
                                   max(0.0, ctx.deadline - time.perf_counter()), resolution=options.resolution,
                                   range_=options.range)
        ctx.stats["state_checks"] = ctx.stats.get("state_checks", 0) + st["state_checks"]
        return path

    return solve_with(search, problem, options, seed, time_limit, "arm.ompl.rrt_connect_naive")
