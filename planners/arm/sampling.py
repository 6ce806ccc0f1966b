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

from typing import Literal

from pydantic import Field

from ..registry import register_planner
from ..result import Result
from .ompl_planners import NaiveOMPLSearch, OMPLSearch
from .pipeline import solve_with
from .problem import ArmPlanProblem
from .rrt_connect import RRTConnectSearch, RRTConnectSearchSettings
from .settings import ArmPlannerOptions, CheckerSettings, Settings, SimplifySettings

KIND = ("arm_plan",)


class RRTConnectOptions(ArmPlannerOptions):
    """``arm.rrt_connect``: every concern of the pipeline, and RRT-Connect's search settings."""

    search: RRTConnectSearchSettings = Field(default_factory=RRTConnectSearchSettings,
                                             description="RRT-Connect's search settings")


@register_planner("arm.rrt_connect", kinds=KIND, options=RRTConnectOptions,
                  summary="RRT-Connect: compiled on spheres, then batched with FCL confirming; shortcut, FCL-validated")
def solve_rrt_connect(problem: ArmPlanProblem, options: RRTConnectOptions, seed: int, time_limit: float) -> Result:
    return solve_with(RRTConnectSearch(options.search), problem, options, seed, time_limit, "arm.rrt_connect")


# ---- OMPL -------------------------------------------------------------------------------------


class OMPLSearchSettings(Settings):
    """Search settings every OMPL planner reads."""

    range: float = Field(0.0, ge=0.0, description="OMPL's maximum motion length (rad); 0: OMPL's choice")
    repair_time_s: float = Field(0.5, gt=0.0, description="time cap (s) of re-planning one rejected segment")


class OMPLOptimizingSettings(OMPLSearchSettings):
    """Optimizing planners search until their first exact solution, then improve it for at most
    ``improve_time_s``, stopping early at a path no longer than ``cost_threshold`` (rad) or, when
    that is None, ``cost_threshold_factor`` times the straight start-goal distance."""

    cost_threshold: float | None = Field(None, gt=0.0, description="path length (rad) that ends the improvement")
    cost_threshold_factor: float = Field(
        1.5, gt=0.0, description="without cost_threshold: this times the straight start-goal distance")
    improve_time_s: float = Field(0.5, ge=0.0, description="improvement time after the first solution (s)")


class OMPLRRTStarSettings(OMPLOptimizingSettings):
    goal_bias: float = Field(0.05, ge=0.0, le=1.0, description="probability of sampling the goal")
    rewire_factor: float = Field(1.1, gt=0.0, description="rewiring radius factor")


class OMPLBITStarSettings(OMPLOptimizingSettings):
    samples_per_batch: int = Field(100, ge=1, description="samples per batch")
    rewire_factor: float = Field(1.1, gt=0.0, description="rewiring radius factor")
    stop_on_first_solution: bool = Field(False, description="stop at the first solution improvement")


class OMPLKPIECESettings(OMPLSearchSettings):
    goal_bias: float = Field(0.05, ge=0.0, le=1.0, description="probability of sampling the goal")
    border_fraction: float = Field(0.9, gt=0.0, le=1.0, description="share of expansions from border cells")


class OMPLFMTSettings(OMPLSearchSettings):
    """FMT* checks its time limit only between phases, so large batches overrun it."""

    num_samples: int = Field(300, ge=1, description="FMT*'s batch of samples")
    radius_multiplier: float = Field(1.1, gt=0.0, description="connection radius factor")


def _ompl_solver(ompl_name: str, planner_id: str):
    def solve(problem: ArmPlanProblem, options, seed: int, time_limit: float) -> Result:
        return solve_with(OMPLSearch(ompl_name, options.search), problem, options, seed, time_limit, planner_id)

    solve.__doc__ = f"OMPL {ompl_name} on the joint space with the batched motion validator."
    return solve


class OMPLOptions(ArmPlannerOptions):
    """OMPL RRTConnect: every concern of the pipeline, and ``OMPLSearchSettings``."""

    search: OMPLSearchSettings = Field(default_factory=OMPLSearchSettings, description="OMPL's search settings")


class OMPLOptimizingOptions(ArmPlannerOptions):
    """OMPL PRM* and AORRTC: every concern of the pipeline, and ``OMPLOptimizingSettings``."""

    search: OMPLOptimizingSettings = Field(default_factory=OMPLOptimizingSettings, description="OMPL's search settings")


class OMPLRRTStarOptions(ArmPlannerOptions):
    """OMPL RRT* and Informed RRT*: every concern of the pipeline, and ``OMPLRRTStarSettings``."""

    search: OMPLRRTStarSettings = Field(default_factory=OMPLRRTStarSettings, description="OMPL's search settings")


class OMPLBITStarOptions(ArmPlannerOptions):
    """OMPL BIT*: every concern of the pipeline, and ``OMPLBITStarSettings``."""

    search: OMPLBITStarSettings = Field(default_factory=OMPLBITStarSettings, description="OMPL's search settings")


class OMPLKPIECEOptions(ArmPlannerOptions):
    """OMPL KPIECE1: every concern of the pipeline, and ``OMPLKPIECESettings``."""

    search: OMPLKPIECESettings = Field(default_factory=OMPLKPIECESettings, description="OMPL's search settings")


class OMPLFMTOptions(ArmPlannerOptions):
    """OMPL FMT*: every concern of the pipeline, and ``OMPLFMTSettings``."""

    search: OMPLFMTSettings = Field(default_factory=OMPLFMTSettings, description="OMPL's search settings")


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


class NaiveSearchSettings(Settings):
    """The baseline's settings."""

    resolution: float = Field(0.005, gt=0.0, le=1.0,
                              description="OMPL's state validity checking resolution (share of the space's extent)")
    range: float = Field(0.0, ge=0.0, description="OMPL's maximum motion length (rad); 0: OMPL's choice")


class NaiveCheckerSettings(CheckerSettings):
    kind: Literal["spheres", "fcl"] = Field("fcl", description="the checker of the shortcutting and the repairs")


class NaiveSimplifySettings(SimplifySettings):
    method: Literal["shortcut", "none"] = Field("none", description="our batched shortcutter, or none")


class NaiveOptions(ArmPlannerOptions):
    """The baseline: its search checks states with FCL itself; ``checker`` serves the shortcutting
    (off by default) and the choice of usable goals."""

    search: NaiveSearchSettings = Field(default_factory=NaiveSearchSettings, description="the baseline's settings")
    checker: NaiveCheckerSettings = Field(default_factory=NaiveCheckerSettings, description="the pipeline's checker")
    simplify: NaiveSimplifySettings = Field(default_factory=NaiveSimplifySettings, description="shortcutting")


@register_planner("arm.ompl.rrt_connect_naive", kinds=KIND, options=NaiveOptions,
                  summary="baseline: OMPL RRTConnect with a per-state FCL Python callback")
def solve_naive(problem: ArmPlanProblem, options: NaiveOptions, seed: int, time_limit: float) -> Result:
    lim = problem.robot.limits
    search = NaiveOMPLSearch(problem.scene, lim.lower, lim.upper, options.search)
    return solve_with(search, problem, options, seed, time_limit, "arm.ompl.rrt_connect_naive")
