"""The registered IK planners: ``ik.analytic``, ``ik.numeric``, ``ik.nlp``, ``ik.path``.

Every planner returns a ``Result`` whose ``solution`` is built by ``payloads.IKSolutions`` (one
pose) or ``payloads.IKPathSolutions`` (a path of poses):

- ``configurations`` (k, dof): the accepted solutions (within limits, collision-free), for a
  single pose; for a path of M poses, one configuration per pose (M, dof);
- ``selected``: index into ``configurations`` of the chosen solution (single pose; None for
  a path);
- ``ranking``: accepted solutions best first, each {"index", "cost", "F", "linf"}
  (``cost`` is the value of the selection rule; F = Σ wᵢ|Δθᵢ|; ``linf`` = max |Δθᵢ|, rad);
- ``rejected``: {"configuration", "reason", "contacts", "branch"} for every candidate the
  filters removed (``contacts``: the colliding pairs, e.g. ["link3_a", "box"]);
- ``branches``, ``singular`` (per configuration, closed form only), ``notes``;
- for paths also ``counts`` (candidates per pose), ``max_step`` (M-1,), ``breaks``
  (poses with no consistent branch) and ``jumps`` (``ik.analytic``: steps above the limit).

``status`` is ``solved`` only when the configurations pass ``validation.validate_ik``
(FK re-check against the target, limits, FCL collision).
"""

from __future__ import annotations

import weakref
from typing import Literal

import numpy as np
from pydantic import Field

from ..budget import Deadline
from ..payloads import IKPathSolutions, IKSolutions
from ..registry import PlannerOptions, register_planner
from ..result import Result, Status
from .analytic import closed_form_for, has_closed_form, solve_ik_analytic
from .closed_form_common import NoClosedFormError
from .numeric import solve_ik_numeric
from .path import consistent_path, greedy_path
from .problem import IKProblem
from .select import select_solution
from .validation import validate_ik


class AnalyticIKOptions(PlannerOptions):
    """``within_limits``: return every 2π copy inside the limits (else one per branch, wrapped)."""

    within_limits: bool = Field(True, description="every 2π copy inside the limits, else one per branch")


class NumericIKOptions(PlannerOptions):
    """Damped least squares with restarts; ``num_solutions`` distinct solutions are sought to choose from."""

    num_solutions: int = Field(4, ge=1, le=1000, description="distinct solutions sought")
    max_restarts: int = Field(1000, ge=0, le=10_000_000, description="random restarts (the time limit also ends them)")
    max_iterations: int = Field(60, ge=1, le=100_000, description="damped least-squares iterations per start")
    damping: float = Field(0.1, gt=0, description="damping λ of the least-squares step")
    max_step: float = Field(1.0, gt=0, description="largest joint step per iteration (rad)")
    distinct_tol: float = Field(1e-3, gt=0, description="joint distance (rad) below which solutions are one")


class NLPIKOptions(PlannerOptions):
    """casadi/Ipopt IK: ``cost`` and ``pose_constraint`` form, collision ``margin`` (m) for link spheres."""

    cost: Literal["weighted", "nominal", "manipulability"] = Field("weighted", description="the NLP's objective")
    pose_constraint: Literal["equality", "tolerance"] = Field("equality", description="pose as equality or box")
    collision: bool = Field(True, description="link-sphere clearance constraints")
    margin: float = Field(0.01, ge=0, le=1.0, description="collision margin (m)")
    restarts: int = Field(4, ge=0, le=10_000, description="random starts besides the current configuration")
    numeric_starts: int = Field(2, ge=0, le=1000, description="starts taken from the numeric IK's solutions")
    max_iter: int = Field(200, ge=1, le=100_000, description="solver iterations per start")
    warm_start: bool = Field(False, description="warm-start Ipopt from the previous solve")
    # sqpmethod first: on the bench's 150 Panda poses it returns Ipopt's answer (cost F equal to
    # 1e-6 on 147, one better, one worse) at 0.8 ms instead of 3.7 ms; Ipopt catches its failures.
    solver: Literal["ipopt", "sqpmethod"] = Field("sqpmethod", description="casadi NLP solver")
    fallback_solver: Literal["ipopt", "sqpmethod"] | None = Field(
        "ipopt", description="tried from the same starts when every start fails; null: none")


class PathIKOptions(PlannerOptions):
    """Path-consistent IK: ``max_joint_step`` (rad, None = the problem's); ``numeric_solutions`` per pose."""

    max_joint_step: float | None = Field(None, gt=0, description="rad between poses; None: the problem's")
    numeric_solutions: int = Field(8, ge=1, le=1000, description="numeric IK solutions per pose")


def _rejected_entries(candidates: np.ndarray, selection_rejected: list[dict], branches=None) -> list[dict]:
    out = []
    for r in selection_rejected:
        i = r["index"]
        out.append({"configuration": candidates[i], "reason": r["reason"], "contacts": r["contacts"],
                    "branch": branches[i] if branches else ""})
    return out


def _single_result(problem: IKProblem, candidates: np.ndarray, *, branches=None, singular=None, notes=None,
                   extra_rejected=None, exhaustive: bool, stats=None) -> Result:
    """Filter, rank and validate the candidates of one pose."""
    robot = problem.robot
    notes = list(notes or [])
    stats = dict(stats or {})
    stats["candidates"] = int(candidates.shape[0])
    rejected = list(extra_rejected or [])
    if candidates.shape[0] == 0:
        return Result(status=Status.INFEASIBLE if exhaustive else Status.FAILED, planner="",
                      message="no IK candidates",
                      solution=IKSolutions(np.zeros((0, robot.dof)), None, [], rejected, notes).to_dict(), stats=stats)
    scene = _scene_for(problem)
    sel = select_solution(problem.current, candidates, problem.weights, robot=robot, rule=problem.selection,
                          scene=scene, min_clearance=problem.min_clearance)
    rejected += _rejected_entries(candidates, sel.rejected, branches)
    accepted = sorted(r["index"] for r in sel.ranking)
    pos = {i: k for k, i in enumerate(accepted)}
    configs = candidates[accepted].reshape(-1, robot.dof)
    ranking = [dict(r, index=pos[r["index"]]) for r in sel.ranking]
    solution = IKSolutions(configs, pos[sel.selected] if sel.selected is not None else None, ranking, rejected,
                           notes, rule=sel.rule, branches=[branches[i] for i in accepted] if branches else None,
                           singular=[singular[i] for i in accepted] if singular else None).to_dict()
    if sel.selected is None:
        why = "; ".join(sorted({r["reason"].split(":")[0] for r in rejected})) or "no candidate"
        return Result(status=Status.INFEASIBLE if exhaustive else Status.FAILED, planner="",
                      message=f"every candidate was rejected ({why})", solution=solution, stats=stats)
    validation = validate_ik(robot, problem.scene, configs, problem.target, problem.position_tol,
                             problem.orientation_tol, problem.position_only)
    stats["accepted"] = len(accepted)
    best = sel.ranking[0]
    msg = f"{len(accepted)} solution(s); selected by {sel.rule}: F = {best['F']:.4g}, max |Δθ| = {best['linf']:.4g} rad"
    return Result(status=Status.SOLVED, planner="", message=msg, solution=solution, validation=validation,
                  stats=stats)


_robot_scenes: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _scene_for(problem: IKProblem):
    """The problem's scene with the robot attached; without a scene, a robot-only Scene (built
    once per robot) so that self-collision is filtered the same way validation checks it."""
    from ..scene import Scene

    scene = problem.scene
    if scene is None:
        if problem.robot not in _robot_scenes:
            _robot_scenes[problem.robot] = Scene((), problem.robot)
        return _robot_scenes[problem.robot]
    if getattr(scene, "robot", None) is None:
        return scene.with_robot(problem.robot)
    return scene


def _candidates_per_pose(problem: IKProblem, numeric_solutions: int, seed: int, time_limit: float):
    """Per pose: (candidates (k, dof), notes) from the closed form when the arm has one, else numeric."""
    robot = problem.robot
    M = problem.targets.shape[0]
    out = []
    if has_closed_form(robot):
        deadline = Deadline(time_limit)
        for m in range(M):
            deadline.check("the closed-form IK of the path's poses")
            s = solve_ik_analytic(robot, problem.targets[m], nominal=problem.current)
            out.append((s.configurations, s.notes + ([s.reason] if s.reason else [])))
        return out, "analytic"
    return _numeric_per_pose(problem, numeric_solutions, seed, time_limit), "numeric"


def _filter(problem: IKProblem, Q: np.ndarray) -> np.ndarray:
    if Q.shape[0] == 0:
        return Q
    sel = select_solution(problem.current, Q, problem.weights, robot=problem.robot, rule="weighted",
                          scene=_scene_for(problem), min_clearance=problem.min_clearance)
    return Q[sorted(r["index"] for r in sel.ranking)]


def _path_result(problem: IKProblem, per_pose, source: str, *, consistent: bool, max_step: float | None,
                 message_prefix: str, deadline: Deadline | None = None) -> Result:
    """The path Result from per-pose candidates; ``deadline`` is checked between the poses' filters."""
    robot = problem.robot
    sols = []
    for Q, _ in per_pose:
        if deadline is not None:
            deadline.check("the filtering of the path's IK candidates")
        sols.append(_filter(problem, Q))
    counts = [int(S.shape[0]) for S in sols]
    if consistent:
        choice = consistent_path(robot, sols, max_joint_step=max_step, weights=problem.weights,
                                 current=problem.current)
    else:
        choice = greedy_path(robot, sols, weights=problem.weights, current=problem.current, max_joint_step=max_step)
    missing = [m for m, c in enumerate(counts) if c == 0]
    notes = sorted({n for _, ns in per_pose for n in ns})
    if consistent:
        breaks, jumps = choice.breaks, None
    else:
        jumps = [b for b in choice.breaks if "jump" in b["reason"]]
        breaks = [b for b in choice.breaks if "jump" not in b["reason"]]
    solution = IKPathSolutions(choice.path, counts, choice.max_step, choice.cost, breaks, notes, source,
                               jumps=jumps).to_dict()
    stats = {"poses": len(sols), "total_F": choice.cost,
             "largest_step_rad": float(np.nanmax(choice.max_step)) if choice.max_step.size else 0.0}
    if missing:
        return Result(status=Status.INFEASIBLE if source == "analytic" else Status.FAILED, planner="",
                      message=f"{message_prefix}: no valid IK solution at pose(s) {missing}", solution=solution,
                      stats=stats)
    validation = validate_ik(robot, problem.scene, choice.path, problem.targets, problem.position_tol,
                             problem.orientation_tol, problem.position_only)
    if consistent and choice.breaks:
        where = ", ".join(str(b["pose"]) for b in choice.breaks)
        return Result(status=Status.FAILED, planner="", validation=validation, solution=solution, stats=stats,
                      message=f"{message_prefix}: no consistent branch at pose(s) {where}")
    jumps = jumps or []
    msg = (f"{message_prefix}: {len(sols)} poses, total F = {choice.cost:.4g}, "
           f"largest step {stats['largest_step_rad']:.4g} rad")
    if jumps:
        msg += f"; {len(jumps)} branch jump(s) above {max_step:.4g} rad"
    return Result(status=Status.SOLVED, planner="", message=msg, solution=solution, validation=validation,
                  stats=stats)


def _need_problem(problem) -> IKProblem:
    if not isinstance(problem, IKProblem):
        raise TypeError(f"IK planners take an IKProblem, got {type(problem).__name__}")
    return problem


@register_planner("ik.analytic", kinds=("ik",), options=AnalyticIKOptions,
                  summary="every closed-form IK solution (planar 2R/3R, PUMA 560, UR5), ranked by F = Σ wᵢ|Δθᵢ|")
def solve_analytic(problem: IKProblem, options: AnalyticIKOptions, seed: int, time_limit: float) -> Result:
    """Every closed-form IK solution, filtered and ranked; a path is solved pose by pose (nearest rule)."""
    problem = _need_problem(problem)
    try:
        closed_form_for(problem.robot)
    except NoClosedFormError as exc:
        return Result(status=Status.ERROR, planner="", message=str(exc))
    if problem.is_path:
        deadline = Deadline(time_limit)
        per_pose = []
        for T in problem.targets:
            deadline.check("the closed-form IK of the path's poses")
            per_pose.append((solve_ik_analytic(problem.robot, T, within_limits=options.within_limits,
                                               nominal=problem.current).configurations, []))
        return _path_result(problem, per_pose, "analytic", consistent=False, max_step=problem.max_joint_step,
                            message_prefix="nearest solution pose by pose", deadline=deadline)
    sols = solve_ik_analytic(problem.robot, problem.target, within_limits=options.within_limits,
                             nominal=problem.current)
    if not sols.solved:
        return Result(status=Status.INFEASIBLE, planner="", message=sols.reason,
                      solution=IKSolutions(np.zeros((0, problem.robot.dof)), None, [], sols.rejected,
                                           sols.notes).to_dict())
    return _single_result(problem, sols.configurations, branches=sols.branches, singular=sols.singular,
                          notes=sols.notes, extra_rejected=sols.rejected, exhaustive=True)


@register_planner("ik.numeric", kinds=("ik",), options=NumericIKOptions,
                  summary="damped least squares / Levenberg–Marquardt with joint limits and random restarts")
def solve_numeric(problem: IKProblem, options: NumericIKOptions, seed: int, time_limit: float) -> Result:
    """Numeric IK (any chain): distinct solutions from restarts, then filtered and ranked."""
    problem = _need_problem(problem)
    robot = problem.robot
    if problem.is_path:
        deadline = Deadline(time_limit)
        per_pose = _numeric_per_pose(problem, options.num_solutions, seed, time_limit)
        return _path_result(problem, per_pose, "numeric", consistent=False, max_step=problem.max_joint_step,
                            message_prefix="numeric, nearest solution pose by pose", deadline=deadline)
    s = solve_ik_numeric(robot, problem.target, q0=problem.current, seed=seed, time_limit=time_limit,
                         num_solutions=options.num_solutions, max_restarts=options.max_restarts,
                         max_iterations=options.max_iterations, position_tol=problem.position_tol,
                         orientation_tol=problem.orientation_tol, position_only=problem.position_only,
                         damping=options.damping, max_step=options.max_step, distinct_tol=options.distinct_tol)
    stats = {"iterations": s.iterations, "restarts": s.restarts, "best_position_error_m": s.best_error[0],
             "best_orientation_error_rad": s.best_error[1]}
    if not s.success:
        status = Status.TIMEOUT if s.timed_out else Status.FAILED
        return Result(status=status, planner="", stats=stats,
                      message=f"no configuration reached the tolerance (best error {s.best_error[0]:.3g} m, "
                              f"{s.best_error[1]:.3g} rad after {s.restarts} restarts)")
    return _single_result(problem, s.configurations, exhaustive=False, stats=stats)


def _numeric_per_pose(problem: IKProblem, num_solutions: int, seed: int, time_limit: float):
    """Per pose: (distinct numeric solutions (k, dof), notes); each pose starts from the previous answer."""
    robot = problem.robot
    M = problem.targets.shape[0]
    per_pose = []
    q0 = problem.current
    deadline = Deadline(time_limit)
    for m in range(M):
        deadline.check("the numeric IK of the path's poses")
        s = solve_ik_numeric(robot, problem.targets[m], q0=q0, seed=seed + m, time_limit=time_limit / M,
                             num_solutions=num_solutions, position_tol=problem.position_tol,
                             orientation_tol=problem.orientation_tol, position_only=problem.position_only)
        per_pose.append((s.configurations, []))
        if s.success:
            q0 = s.configurations[0]
    return per_pose


@register_planner("ik.nlp", kinds=("ik",), options=NLPIKOptions,
                  summary="casadi NLP IK (sqpmethod, Ipopt fallback): weighted-displacement cost, "
                           "smooth link-sphere collision constraints")
def solve_nlp(problem: IKProblem, options: NLPIKOptions, seed: int, time_limit: float) -> Result:
    """NLP IK: starts from the current configuration and a few numeric solutions; FCL-validated."""
    from .nlp import numeric_starts, solve_ik_nlp

    problem = _need_problem(problem)
    robot = problem.robot
    if problem.is_path:
        return Result(status=Status.ERROR, planner="", message="ik.nlp solves one pose; use ik.path for a path")
    starts = starts_free = None
    if options.numeric_starts:
        # Collision-free numeric solutions first (an NLP started inside an obstacle often stays stuck).
        starts, starts_free = numeric_starts(robot, problem.target, q0=problem.current,
                                scene=problem.scene if options.collision else None, seed=seed,
                                time_limit=min(0.05, 0.2 * time_limit), count=options.numeric_starts,
                                position_tol=problem.position_tol, orientation_tol=problem.orientation_tol)
    s = solve_ik_nlp(robot, problem.target, current=problem.current, scene=problem.scene, weights=problem.weights,
                     nominal=problem.nominal, cost=options.cost, pose_constraint=options.pose_constraint,
                     position_tol=problem.position_tol, orientation_tol=problem.orientation_tol,
                     collision=options.collision, margin=options.margin, starts=starts, restarts=options.restarts,
                     seed=seed, time_limit=time_limit, max_iter=options.max_iter, warm_start=options.warm_start,
                     solver=options.solver, starts_free=starts_free, fallback_solver=options.fallback_solver)
    stats = {"runs": len(s.runs), "solver_status": [r.status for r in s.runs],
             "iterations": [r.iterations for r in s.runs], "build_time_s": s.build_time_s,
             "solve_times_s": [r.time_s for r in s.runs]}
    if not s.success:
        return Result(status=Status.FAILED, planner="", stats=stats,
                      message=f"the NLP found no solution in {len(s.runs)} run(s): {stats['solver_status']}")
    return _single_result(problem, s.configurations, notes=s.notes, exhaustive=False, stats=stats)


@register_planner("ik.path", kinds=("ik",), options=PathIKOptions,
                  summary="path-consistent IK: least total F over all solutions per pose with a maximum joint step")
def solve_path(problem: IKProblem, options: PathIKOptions, seed: int, time_limit: float) -> Result:
    """Layered graph over every solution of every pose; shortest path with no step above the limit."""
    problem = _need_problem(problem)
    max_step = options.max_joint_step or problem.max_joint_step
    if max_step is None:
        return Result(status=Status.ERROR, planner="",
                      message="ik.path needs a maximum joint step (ik.max_joint_step or the option max_joint_step)")
    deadline = Deadline(time_limit)
    per_pose, source = _candidates_per_pose(problem, options.numeric_solutions, seed, time_limit)
    return _path_result(problem, per_pose, source, consistent=True, max_step=max_step,
                        message_prefix="path-consistent", deadline=deadline)
