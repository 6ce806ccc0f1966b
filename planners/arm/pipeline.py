"""The solve flow every arm planner shares.

1. Goals become configurations (``goals.goal_configurations``).
2. Start and goals are checked exactly (limits + FCL): a colliding or out-of-limit start, or no
   usable goal, returns ``infeasible`` at once, naming the contact pair or the joint.
3. The planner's search runs on a ``MotionChecker`` over the fast sphere checker (or exact FCL).
4. The raw path is shortcut (batched), then checked by the FCL validator (discrete at the
   robot-derived resolution plus continuous). A path that fails is never reported: the edge step
   is halved and the segment the validator names is re-planned (fresh random stream) and spliced
   in, the rest of the path kept, then the whole path is validated again, while time and
   attempts remain; the last failure's segment and contact pair are reported otherwise.
5. The validated path is time-parameterized (TOPP-RA through the trajectory layer's
   ``toppra_parameterize``: a cubic spline through the waypoints, rest to rest, under the robot's
   velocity and acceleration limits). The spline leaves the straight segments, so the sampled
   trajectory is validated again (FCL, continuous, plus the rate limits); when it fails, each
   straight segment is timed rest to rest instead (it then stays on the validated path). The geometric path is
   the solution either way; the trajectory is added only when it passed, otherwise the reason is
   in ``stats["trajectory"]``.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..registry import PlannerOptions
from ..result import Result, Status, Validation
from .goals import goal_configurations
from .motion_check import MotionChecker
from .problem import ArmPlanProblem
from .shortcut import path_length, shortcut_path


class ArmPlannerOptions(PlannerOptions):
    """Options shared by every arm planner.

    ``checker``: the collision test the search and the shortcutting use: "spheres_fcl" (the
    default: the sphere model screens, FCL decides the samples it flags, in order along each
    edge, so the answers are FCL's), "spheres" (the conservative ``SphereChecker`` alone; when
    the start or every goal touches the sphere model the run switches to "spheres_fcl") or
    "fcl" (exact, the FCL ``Scene`` on every sample). ``sphere_cover``: the sphere model's mesh
    cover (``spheres.MESH_COVERS``; "fine": 874 spheres on the Panda, fewer false contacts, so
    narrow passages stay open). ``inflate_m``: grow the robot's spheres by
    this much (m; "spheres" only) to plan with a clearance. ``edge_resolution_m``: edges are
    sampled so that no point of the robot moves more than this between checked samples (m; the
    validator's motion bound; halved after a path fails final validation). ``swept_edges``: the
    sphere model's whole-edge screen grows the spheres by half the motion between samples, so
    the edges it clears are free for the continuous motion (fewer paths fail final validation).
    ``simplify``:
    "shortcut" (our batched shortcutter) or "none". ``shortcut_rounds``: rounds of
    ``shortcut_candidates`` random shortcuts; ``simplify_time_s``: optional time cap of the
    shortcutting (s; None = only the run's time limit; a cap makes the result depend on the
    machine's speed, so it is off by default). ``validation_eps_m``: resolution of the final FCL
    validation (m). ``max_attempts``: searches and segment repairs tried in all (each failed
    final validation leads to one more). ``time_parameterize``: add a TOPP-RA trajectory (validated, sampled every
    ``trajectory_period_s`` s) to the solution.

    Searches with iteration budgets (``arm.rrt_connect``): with the default checker the first
    search runs ``sphere_first_iterations`` iterations on the sphere model alone (compiled, no
    FCL; where the conservative model leaves a way through, most problems, it finds the path in
    milliseconds), then searches with FCL confirming restart after ``restart_iterations``
    iterations, the budget doubling at each restart; the last attempt runs to the deadline.
    """

    checker: Literal["spheres", "spheres_fcl", "fcl"] = "spheres_fcl"
    sphere_cover: Literal["standard", "fine"] = "fine"
    inflate_m: float = 0.0
    edge_resolution_m: float = 0.05
    swept_edges: bool = True
    simplify: Literal["shortcut", "none"] = "shortcut"
    shortcut_rounds: int = 12
    shortcut_candidates: int = 8
    simplify_time_s: float | None = None
    validation_eps_m: float = 0.005
    sphere_first_iterations: int = 256
    restart_iterations: int = 200
    max_attempts: int = 16
    time_parameterize: bool = True
    trajectory_period_s: float = 0.01


@dataclass
class SearchContext:
    """What a search function gets: the problem, its valid start and goals, and the checker."""

    problem: ArmPlanProblem
    start: np.ndarray
    goals: np.ndarray
    checker: MotionChecker
    seed: int
    attempt: int
    deadline: float
    stats: dict = field(default_factory=dict)
    repair: bool = False  # re-planning a segment whose straight edge the validator rejected
    max_iterations: int | None = None  # a search budget in iterations (searches that have one honour it)


SearchFn = Callable[[SearchContext], np.ndarray | None]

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


def make_motion_checker(problem: ArmPlanProblem, kind: str, resolution_m: float, inflate_m: float = 0.0,
                        swept: bool = True, cover: str = "fine") -> MotionChecker:
    """The search's checker of kind "spheres", "spheres_fcl" or "fcl" (see ``ArmPlannerOptions``).

    Edges are sampled so that no point of the robot moves more than ``resolution_m`` (m) between
    samples, by the validator's per-joint motion bound (``validate.motion_bound``), the same one
    the final FCL validation densifies with. With the sphere model, whole edges are screened
    first by the compiled ``SphereChecker.edges_free`` (``swept``: spheres grown by half the
    motion between samples, so an edge it clears is free for the continuous motion too);
    "spheres_fcl" then lets FCL decide only the states the spheres flag, along an edge in order
    (see ``MotionChecker``).
    """
    from ..validate import motion_bound

    lim = problem.robot.limits
    weights = motion_bound(problem.robot).weights
    if kind == "fcl":
        if inflate_m:
            raise ValueError("inflate_m needs checker='spheres' (the FCL scene cannot inflate the robot)")
        return MotionChecker(problem.scene.in_collision_batch, lim.lower, lim.upper, resolution_m, weights=weights)
    if kind == "spheres_fcl" and inflate_m:
        raise ValueError("inflate_m needs checker='spheres' (FCL confirms contacts of the uninflated robot)")
    spheres = sphere_checker(problem, inflate_m, cover)

    def edges_free(A: np.ndarray, B: np.ndarray, counts: np.ndarray) -> np.ndarray:
        return spheres.edges_free(A, B, counts=counts, swept=swept)

    confirm = problem.scene.in_collision_batch if kind == "spheres_fcl" else None
    checker = MotionChecker(spheres.in_collision_batch, lim.lower, lim.upper, resolution_m, weights=weights,
                            confirm=confirm, edges_free=edges_free, first_hit=spheres.edges_first_hit)
    if confirm is None:
        checker.sphere_search = (spheres, swept)
    return checker


def _limit_problems(robot, q: np.ndarray) -> str:
    bad = robot.limits.violations(q)
    return "; ".join(f"{robot.joint_names[i]} = {v:.4f} outside [{lo:.4f}, {hi:.4f}]" for i, v, lo, hi in bad)


def _check_endpoints(problem: ArmPlanProblem, goals: np.ndarray) -> tuple[Result | None, np.ndarray]:
    """An ``infeasible`` Result when the start or every goal is unusable; else the usable goals."""
    robot, scene = problem.robot, problem.scene
    why = _limit_problems(robot, problem.start)
    if why:
        return _infeasible(f"start configuration outside the joint limits: {why}", where="start"), goals
    contacts = scene.contacts(problem.start)
    if contacts:
        return _infeasible(f"start configuration in collision: {_pairs_text(contacts)}", where="start",
                           contacts=contacts), goals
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
        return _infeasible("; ".join(reasons), where="goal", contacts=all_contacts), goals
    return None, goals[usable]


def _sphere_free_ends(start: np.ndarray, goals: np.ndarray, spheres: MotionChecker, exact: MotionChecker,
                      rng: np.random.Generator, per_end: int = 2, tries: int = 24,
                      radii: tuple[float, ...] = (0.1, 0.2, 0.4)) -> tuple | None:
    """Start and goals for a search on the sphere model alone, or None when there are none.

    An end the sphere model ``spheres`` clears is kept. One it flags (FCL-free, the caller
    checked) is replaced by up to ``per_end`` escape states q + r·u (u random unit directions,
    r from ``radii`` rad, ``tries`` per radius) that the spheres clear and whose straight edge
    from q the ``exact`` checker (spheres screening, FCL deciding) accepts. Returns (start (dof,),
    goals (G', dof), goal_of (G',): -1 for a goal used as it is, else the index in ``goals``
    of the goal the escape leaves).
    """

    def escapes(q: np.ndarray, count: int) -> np.ndarray:
        found = []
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

    if not spheres.valid(start):
        esc = escapes(start, 1)
        if not len(esc):
            return None
        start = esc[0]
    free = spheres.valid_batch(goals)
    out, goal_of = [goals[free]], [np.full(int(free.sum()), -1)]
    if not free.any():
        for i in np.flatnonzero(~free):
            esc = escapes(goals[i], per_end)
            out.append(esc)
            goal_of.append(np.full(len(esc), i))
    quick_goals, goal_of = np.vstack(out), np.concatenate(goal_of)
    return (start, quick_goals, goal_of) if len(quick_goals) else None


def _pairs_text(pairs) -> str:
    return ", ".join(f"{a} <-> {b}" for a, b in pairs)


def _infeasible(message: str, where: str, contacts=()) -> Result:
    return Result(status=Status.INFEASIBLE, planner="", message=message,
                  stats={"infeasible_at": where, "contacts": [list(p) for p in contacts]})


def solve_with(search: SearchFn, problem: ArmPlanProblem, options: ArmPlannerOptions, seed: int,
               time_limit: float, name: str, iteration_budgets: bool = False) -> Result:
    """Run the shared flow with ``search`` as the path finder; ``name`` goes into messages.

    ``iteration_budgets``: ``search`` honours ``SearchContext.max_iterations`` (then the first
    search may run on the sphere model alone, see ``sphere_first_iterations``).
    """
    from ..validate import validate_path

    # Set-up before the clock starts, as OMPL's setup() is: the checker is built once per scene
    # (the sphere tree, and numba's start-up or, on a fresh install, its one-time compilation).
    ts = time.perf_counter()
    checker = make_motion_checker(problem, options.checker, options.edge_resolution_m, options.inflate_m,
                                  options.swept_edges, options.sphere_cover)
    checker.edges_valid(problem.start[None], problem.start[None])
    problem.scene.in_collision(problem.start)
    setup_s = time.perf_counter() - ts
    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)
    goals = goal_configurations(problem, seed=seed, deadline=deadline)
    if goals is None or len(goals) == 0:
        return _infeasible("no goal configuration: IK found no solution for the pose goal", where="goal")
    early, goals = _check_endpoints(problem, goals)
    if early is not None:
        early.problem = problem.name
        return early
    stats: dict = {"attempts": 0, "setup_time_s": setup_s, "search_time_s": 0.0, "simplify_time_s": 0.0,
                   "validation_time_s": 0.0}
    if options.checker == "spheres" and (not checker.valid(problem.start) or not checker.valid_batch(goals).any()):
        # The sphere model is conservative: an FCL-free start or goal can still touch its spheres
        # (grasps do). Plan then with the spheres as a filter and FCL confirming what they flag,
        # whose answers are FCL's, rather than fail.
        checker = make_motion_checker(problem, "spheres_fcl", options.edge_resolution_m, swept=options.swept_edges,
                                      cover=options.sphere_cover)
        stats["checker"] = "spheres_fcl (start or goal touches the sphere model)"
    else:
        stats["checker"] = options.checker
    goals = goals[checker.valid_batch(goals)]
    # The sphere model alone is several times faster than spheres + FCL; where it leaves a way
    # through (most problems), a short budget on it finds the path. Iterations, not seconds,
    # so the answer does not depend on the machine's speed.
    quick = None
    if (iteration_budgets and options.sphere_first_iterations > 0 and stats["checker"] == "spheres_fcl"):
        quick = make_motion_checker(problem, "spheres", options.edge_resolution_m, swept=options.swept_edges,
                                    cover=options.sphere_cover)
        # Ends the conservative model flags (grasps do) are left along a short edge FCL accepts,
        # to a state the spheres clear: the search runs between those.
        ends = _sphere_free_ends(problem.start, goals, quick, checker, np.random.default_rng(seed))
        if ends is None:
            quick = None
        else:
            quick_start, quick_goals, quick_goal_of = ends
            stats["sphere_first_escapes"] = int((quick_goal_of >= 0).sum()
                                                + (not np.array_equal(quick_start, problem.start)))
    last_failure: Validation | None = None
    rng_root = np.random.SeedSequence(seed)
    streams = rng_root.spawn(options.max_attempts)
    repair: tuple[np.ndarray, int] | None = None  # (path, index of its segment that failed validation)
    spliced: tuple[int, int] | None = None  # segments [first, last) of the path that the last repair replaced
    for attempt in range(options.max_attempts):
        if time.perf_counter() >= deadline:
            break
        stats["attempts"] = attempt + 1
        seed_k = int(streams[attempt].generate_state(1)[0])
        if repair is not None:
            # Re-plan only the segment the validator rejected (at the halved edge step) and
            # splice it in; the rest of the path is kept as it was.
            old, s = repair
            repair = None
            # The segment's ends may themselves collide (a waypoint the search only checked at
            # its edge's samples): widen the repair to the nearest valid waypoints (the start and
            # the goal are valid).
            lo, hi = s, s + 1
            while lo > 0 and not checker.valid(old[lo]):
                lo -= 1
            while hi < len(old) - 1 and not checker.valid(old[hi]):
                hi += 1
            # A repair that does not come quickly is abandoned for a fresh search (next attempt).
            ctx = SearchContext(problem, old[lo], old[hi][None], checker, seed_k, attempt, deadline, stats,
                                repair=True, max_iterations=options.restart_iterations or None)
            ts = time.perf_counter()
            sub = search(ctx)
            stats["search_time_s"] += time.perf_counter() - ts
            if sub is None:
                continue
            sub = _snap_endpoints(sub, old[lo], old[hi][None])
            if options.simplify == "shortcut":
                ts = time.perf_counter()
                sub = shortcut_path(sub, checker, np.random.default_rng(streams[attempt]),
                                    rounds=options.shortcut_rounds, candidates=options.shortcut_candidates,
                                    deadline=deadline)
                stats["simplify_time_s"] += time.perf_counter() - ts
            path = np.vstack([old[:lo], sub, old[hi + 1:]])
            spliced = (lo, lo + len(sub) - 1)
            stats["segment_repairs"] = stats.get("segment_repairs", 0) + 1
        else:
            spliced = None
            first = quick is not None and attempt == 0
            use = quick if first else checker
            budget = None  # searches without iteration budgets, and the last attempt: until the deadline
            if iteration_budgets and attempt < options.max_attempts - 1:
                if first:
                    budget = options.sphere_first_iterations
                elif options.restart_iterations:
                    # Doubling with every restart (200, 400, 800, ...): easy problems restart
                    # soon, hard ones still get long searches.
                    budget = options.restart_iterations * 2 ** stats.get("restarts", 0)
            ctx = SearchContext(problem, quick_start if first else problem.start, quick_goals if first else goals,
                                use, seed_k, attempt, deadline, stats, max_iterations=budget)
            ts = time.perf_counter()
            raw = search(ctx)
            stats["search_time_s"] += time.perf_counter() - ts
            if first:
                stats["sphere_first"] = "found" if raw is not None else "not found"
            if raw is None:
                stats["restarts"] = stats.get("restarts", 0) + 1
                continue
            raw = _snap_endpoints(raw, ctx.start, ctx.goals)
            ts = time.perf_counter()
            path = raw
            if options.simplify == "shortcut":
                path = shortcut_path(raw, use, np.random.default_rng(streams[attempt]),
                                     rounds=options.shortcut_rounds, candidates=options.shortcut_candidates,
                                     deadline=deadline if options.simplify_time_s is None
                                     else min(deadline, time.perf_counter() + options.simplify_time_s))
            stats["simplify_time_s"] += time.perf_counter() - ts
            if first:
                # Back to the real ends along the escape edges (already accepted by FCL).
                g = quick_goal_of[int(np.argmin(np.linalg.norm(quick_goals - path[-1], axis=1)))]
                head = [problem.start[None]] if not np.array_equal(ctx.start, problem.start) else []
                tail = [goals[g][None]] if g >= 0 else []
                path, raw = np.vstack(head + [path] + tail), np.vstack(head + [raw] + tail)
        ts = time.perf_counter()
        validation = validate_path(problem.scene, path, eps_m=options.validation_eps_m, continuous=True)
        stats["validation_time_s"] += time.perf_counter() - ts
        if not validation.valid:
            # The search's edge resolution let a motion through that the validator's finer one
            # rejects: halve the step, and re-plan the failing segment (or, for a failure that
            # names no segment, everything).
            checker.step = max(checker.step * 0.5, options.validation_eps_m)
            stats["edge_resolution_m"] = checker.step
            seg = (validation.details or {}).get("collision", {}).get("segment")
            # A failure inside the part a repair just planned calls for a whole new search.
            fresh = spliced is not None and spliced[0] <= (seg if seg is not None else -1) < spliced[1]
            if seg is not None and not fresh and problem.robot.limits.within(path).all():
                repair = (path, int(seg))
        if validation.valid:
            stats.update(
                planning_time_s=time.perf_counter() - t0,
                path_length_rad=path_length(path),
                raw_path_length_rad=path_length(raw),
                waypoints=len(path),
                checker_calls=checker.calls,
                checker_states=checker.states,
                checker_time_s=checker.time_s,
                checker_confirmed_states=checker.confirmed_states,
                sphere_first_states=quick.states if quick is not None else 0,
            )
            goal_index = int(np.argmin(np.linalg.norm(goals - path[-1], axis=1)))
            solution = {"path": path, "joint_names": list(problem.robot.joint_names), "goal": goals[goal_index],
                        "time_parameterized": False}
            if options.time_parameterize:
                ts = time.perf_counter()
                solution.update(time_parameterize(problem, path, options, stats))
                stats["trajectory_time_s"] = time.perf_counter() - ts
            return Result(status=Status.SOLVED, planner=name, message="path found and validated",
                          solution=solution, validation=validation, stats=stats, problem=problem.name)
        last_failure = validation
    stats.update(planning_time_s=time.perf_counter() - t0, checker_calls=checker.calls,
                 checker_states=checker.states, checker_time_s=checker.time_s)
    if last_failure is not None:
        message = f"{name}: every path found failed final FCL validation: {last_failure.details}"
    else:
        message = f"{name}: no path found within the time limit of {time_limit:.3g} s"
    return Result(status=Status.FAILED, planner=name, message=message, validation=last_failure, stats=stats,
                  problem=problem.name)


def time_parameterize(problem: ArmPlanProblem, path: np.ndarray, options: ArmPlannerOptions,
                      stats: dict) -> dict:
    """Solution entries of a validated TOPP-RA trajectory along ``path``, or {} (reason in stats)."""
    from ..trajectory.piecewise import TrajectoryError
    from ..trajectory.toppra_param import toppra_parameterize
    from ..validate import validate_trajectory

    lim = problem.robot.limits
    if not (np.all(np.isfinite(lim.velocity)) and np.all(np.isfinite(lim.acceleration))):
        stats["trajectory"] = "skipped: the robot has no finite velocity and acceleration limits"
        return {}
    # First a spline through the waypoints (smooth, but it may bulge off the validated segments at
    # the corners); then rest-to-rest along every straight segment, which stays on the path (the
    # time-optimal trapezoid along a segment, in closed form).
    from ..trajectory.lspb import lspb_straight_line
    from ..trajectory.piecewise import concatenate

    check = None
    for attempt in range(2):
        try:
            if attempt == 0:
                res = toppra_parameterize(path, lim.velocity, lim.acceleration)
                traj, waypoint_times = res.trajectory, res.waypoint_times
            else:
                parts, waypoint_times, t_end = [], [0.0], 0.0
                for a, b in zip(path[:-1], path[1:], strict=True):
                    piece = lspb_straight_line(a, b, lim.velocity, lim.acceleration)
                    parts.append(piece.shifted(t_end - piece.t_start))
                    t_end += piece.duration
                    waypoint_times.append(t_end)
                traj, waypoint_times = concatenate(parts), np.array(waypoint_times)
        except TrajectoryError as exc:
            stats["trajectory"] = f"TOPP-RA failed: {exc}"
            return {}
        t, q, qd, qdd = traj.sample(options.trajectory_period_s)
        check = validate_trajectory(problem.scene, t, q, qd, qdd, eps_m=options.validation_eps_m,
                                    continuous=True, clearance=False)
        if check.valid:
            stats["trajectory_attempts"] = attempt + 1
            break
    if not check.valid:
        stats["trajectory"] = f"the timed trajectory failed validation: {check.details.get('stage')}"
        return {}
    stats["trajectory"] = "toppra spline, validated" if attempt == 0 else "trapezoid per segment, validated"
    stats["duration_s"] = float(traj.duration)
    return {"time_parameterized": True, "times": t, "positions": q, "velocities": qd, "accelerations": qdd,
            "waypoint_times": waypoint_times}


def _snap_endpoints(path: np.ndarray, start: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The path with its first and last waypoints set exactly to the start and the nearest goal.

    Planners return copies of the states they were given, equal to round-off; snapping makes
    "starts and ends at the requested configuration" exact.
    """
    path = np.array(path, dtype=float)
    path[0] = start
    path[-1] = goals[int(np.argmin(np.linalg.norm(goals - path[-1], axis=1)))]
    return path
