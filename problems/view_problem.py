"""A loaded problem (and its results) as a ``ViewScene``: the scene the 3-D replay draws.

Arms: each link that carries collision geometry is a body (its shapes, primitives and meshes,
as the validator sees them), posed by the robot's own forward kinematics at every frame; the
end effector leaves a trace. Mobile bases: the footprint extruded to a thin slab with a ridge
pointing forward (+x of the base), posed by (x, y, yaw); the map's polygons extruded likewise.

Motions by kind (``Result.solution``, docs/FORMATS.md): ``arm_plan`` the timed samples
(``times``, ``positions``) or the waypoint path; ``trajectory`` / ``time_parameterization``
``times`` + ``positions``; ``ik`` the solution set (one frame per solution) or, for a path of poses, one
configuration per pose; ``cspace`` the grid path (the mapped joints; the others at ``fixed``);
``mobile_plan`` the SE(2) path. An untimed path is spread over ``UNTIMED_REPLAY_S`` seconds by
arc length. Long motions are thinned to at most ``MAX_FRAMES`` frames (the page interpolates).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from motionkit.planners.result import Result
from motionkit.robots.geometry import Box

from .plot import problem_configuration, problem_goal
from .view import Prism, ViewBody, ViewMarker, ViewMotion, ViewObstacle, ViewPart, ViewRobot, ViewScene

MAX_FRAMES = 160
"""Frames kept per motion (poses are float32 3x4 per body: a Panda motion is ~45 KB)."""
UNTIMED_REPLAY_S = 4.0
"""Replay length of an untimed path (s of page time, not a duration of the motion)."""
ROBOT_COLOR = "#e07b39"
"""The robot at its start when no motion is shown (``motionkit show``)."""
GOAL_COLOR = "#39424e"
"""Dark grey, drawn translucent: distinct from every planner colour and from the obstacles."""
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
           "#bcbd22", "#17becf")
"""matplotlib's tab10, by result index (the order of the file's planners, as in the figures)."""


def run_labels(results: Sequence[Result]) -> list[str]:
    """A legend label per result: the planner id, numbered when the id runs more than once
    (a file may list one planner with two option sets)."""
    ids = [r.planner for r in results]
    seen: dict[str, int] = {}
    out = []
    for pid in ids:
        seen[pid] = seen.get(pid, 0) + 1
        out.append(f"{pid} #{seen[pid]}" if ids.count(pid) > 1 else pid)
    return out


class ViewError(ValueError):
    """The problem has nothing a 3-D view can show (e.g. a trajectory with no robot)."""


# ---- sampling ---------------------------------------------------------------------------------


def thin_indices(n: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """At most ``max_frames`` indices of 0..n-1, evenly spread, first and last kept."""
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_frames)).astype(int))


def resample_by_arc_length(points: np.ndarray, weights: np.ndarray | None = None,
                           max_frames: int = MAX_FRAMES) -> tuple[np.ndarray, np.ndarray]:
    """A polyline (M, d) resampled at even arc length, its vertices kept: ``(s, samples)``, s in
    [0, 1] (M'≤ max_frames + M). ``weights`` (d,) scale each coordinate's share of the length.
    Between vertices the samples are on the straight segments (what the validators check)."""
    P = np.asarray(points, dtype=float)
    w = np.ones(P.shape[1]) if weights is None else np.asarray(weights, dtype=float)
    seg = np.linalg.norm(np.diff(P, axis=0) * w, axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if len(P) < 2 or s[-1] <= 0:
        return np.zeros(1), P[:1]
    grid = np.union1d(s, np.linspace(0.0, s[-1], max(2, max_frames - len(P))))
    samples = np.column_stack([np.interp(grid, s, P[:, j]) for j in range(P.shape[1])])
    return grid / s[-1], samples


def _no_motion(r: Result, label: str) -> str:
    why = f" ({r.message})" if r.message and not r.solution else ""
    return f"{label}: {r.status.value}, no motion to replay{why}"


# ---- arms -------------------------------------------------------------------------------------


def arm_robot(robot: Any) -> tuple[ViewRobot, list[int]]:
    """The arm's links that carry collision geometry, as bodies, and their link indices."""
    links: dict[int, list[ViewPart]] = {}
    for g in robot.geometries:
        links.setdefault(int(g.link), []).append(ViewPart(g.shape, np.asarray(g.offset, dtype=float)))
    ids = sorted(links)
    names = list(getattr(robot, "link_names", ()))
    bodies = tuple(ViewBody(names[i] if i < len(names) else f"link{i}", tuple(links[i])) for i in ids)
    return ViewRobot(robot.name, bodies), ids


def arm_motion(robot: Any, link_ids: list[int], Q: np.ndarray, times: np.ndarray, label: str, *,
               color: str = ROBOT_COLOR, time_unit: str = "s", ghost: bool = False, group: str = "",
               note: str = "") -> ViewMotion:
    """Configurations ``Q`` (F, dof) at ``times`` (F,) posed by the robot's FK (robot index 0)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    poses = np.asarray(robot.link_poses_batch(Q))[:, link_ids]
    trace = np.asarray(robot.fk_batch(Q))[:, :3, 3]
    return ViewMotion(label=label, robot=0, times=times, poses=poses, color=color, time_unit=time_unit,
                      trace=trace if len(Q) > 1 else None, ghost=ghost, group=group, note=note)


def _as_matrix(value: Any, dof: int) -> np.ndarray | None:
    if value is None:
        return None
    try:
        A = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if A.ndim == 1 and A.size == dof:
        A = A[None]
    if A.ndim != 2 or A.shape[1] != dof or not len(A) or not np.all(np.isfinite(A)):
        return None
    return A


def _timed(times: Any, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(times, Q)`` thinned to ``MAX_FRAMES`` when ``times`` is one increasing time per row of Q."""
    if times is None:
        return None
    try:
        t = np.asarray(times, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    if t.shape != (len(Q),) or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        return None
    keep = thin_indices(len(t))
    return t[keep], Q[keep]


def arm_solution_frames(loaded: Any, solution: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, str] | None:
    """``(times, Q, time_unit)`` of one solution of an arm problem, or None if it holds no motion."""
    robot, kind, dof = loaded.robot, loaded.kind, loaded.robot.dof
    if kind == "ik":
        Q = _as_matrix(solution.get("configurations"), dof)
        if Q is None:
            return None
        if getattr(loaded.problem, "is_path", False):
            return np.linspace(0.0, UNTIMED_REPLAY_S, len(Q)), Q, "path"
        return np.arange(len(Q), dtype=float), Q, "solution"
    if kind in ("trajectory", "time_parameterization"):
        Q = _as_matrix(solution.get("positions"), dof)
        timed = None if Q is None else _timed(solution.get("times"), Q)
        return None if timed is None else (*timed, "s")
    path = solution.get("path")
    if kind == "cspace":
        sub = _as_matrix(path, len(getattr(loaded.problem, "joints", ())))
        if sub is None:
            return None
        fixed = getattr(loaded.problem, "fixed", None)
        Q = np.tile(np.asarray(robot.home if fixed is None else fixed, dtype=float), (len(sub), 1))
        Q[:, list(loaded.problem.joints)] = sub
        path = Q
    # timed: arm_plan's samples (times, positions), or a path with its waypoint_times (trajopt)
    for Q, t in ((_as_matrix(solution.get("positions"), dof), solution.get("times")),
                 (_as_matrix(path, dof), solution.get("waypoint_times"))):
        timed = None if Q is None else _timed(t, Q)
        if timed is not None:
            return (*timed, "s")
    Q = _as_matrix(path, dof)
    if Q is None:
        return None
    s, samples = resample_by_arc_length(Q)
    return s * UNTIMED_REPLAY_S, samples, "path"


def _arm_markers(loaded: Any, reach: float) -> list[ViewMarker]:
    problem = loaded.problem
    targets = getattr(problem, "targets", None)
    goal = getattr(problem, "goal", None)
    if targets is None and getattr(goal, "pose", None) is not None:
        targets = np.asarray(goal.pose)[None]
    if targets is None:
        return []
    targets = np.asarray(targets, dtype=float).reshape(-1, 4, 4)
    keep = thin_indices(len(targets), 12)
    return [ViewMarker(f"target {k}", targets[k], 0.15 * reach) for k in keep]


def _arm_scene(loaded: Any, results: Sequence[Result], labels: list[str], title: str) -> ViewScene:
    robot = loaded.robot
    body, ids = arm_robot(robot)
    motions, notes = [], []
    for i, (r, label) in enumerate(zip(results, labels, strict=True)):
        frames = arm_solution_frames(loaded, r.solution) if r.solution else None
        if frames is None:
            notes.append(_no_motion(r, label))
            continue
        times, Q, unit = frames
        color = PALETTE[i % len(PALETTE)]
        status = "" if r.solved else f"{r.status.value}"
        count = f"{len(Q)} solution{'' if len(Q) == 1 else 's'}" if unit == "solution" else ""
        motions.append(arm_motion(robot, ids, Q, times, label, color=color, time_unit=unit, group=label,
                                  note=", ".join(x for x in (count, status) if x)))
    if not motions:
        q0 = problem_configuration(loaded)
        if q0 is not None:
            motions.append(arm_motion(robot, ids, q0, np.zeros(1), "start", group="start"))
    q_goal = problem_goal(loaded)
    if q_goal is not None:
        motions.append(arm_motion(robot, ids, q_goal, np.zeros(1), "goal", color=GOAL_COLOR, ghost=True,
                                  group="goal"))
    # a length scale for the target axes: how far the arm's frames and tool reach at home (m)
    points = np.vstack([np.asarray(robot.link_poses(robot.home))[:, :3, 3], robot.fk(robot.home)[None, :3, 3]])
    reach = max(float(np.linalg.norm(points, axis=1).max()), 0.2)
    obstacles = tuple(ViewObstacle(o.name, o.shape, np.asarray(o.pose, dtype=float)) for o in loaded.obstacles)
    planar = bool(getattr(robot, "planar", False))
    return ViewScene(title=title, robots=(body,), motions=tuple(motions), obstacles=obstacles,
                     markers=tuple(_arm_markers(loaded, reach)), camera="top" if planar else "perspective",
                     floor_z=0.0, notes=tuple(notes))


# ---- mobile bases -----------------------------------------------------------------------------


def _polygon_prisms(polygon: Any, z1: float) -> list[Prism]:
    parts = getattr(polygon, "geoms", [polygon])
    return [Prism(np.asarray(p.exterior.coords)[:-1], 0.0, z1,
                  tuple(np.asarray(h.coords)[:-1] for h in p.interiors)) for p in parts if not p.is_empty]


def mobile_robot(footprint: np.ndarray, height: float) -> ViewRobot:
    """The base: its footprint extruded to ``height`` (m) and a ridge along its +x axis."""
    fp = np.asarray(footprint, dtype=float)
    reach = float(np.abs(fp).max())
    ridge = np.eye(4)
    ridge[:3, 3] = (0.3 * reach, 0.0, 1.15 * height)
    parts = (ViewPart(Prism(fp, 0.0, height)),
             ViewPart(Box((0.6 * reach, 0.12 * reach, 0.3 * height)), ridge))
    return ViewRobot("base", (ViewBody("base", parts),))


def se2_poses(xyyaw: np.ndarray) -> np.ndarray:
    """(F, 1, 4, 4) world poses of a base at (x m, y m, yaw rad) rows."""
    P = np.atleast_2d(np.asarray(xyyaw, dtype=float))
    T = np.tile(np.eye(4), (len(P), 1, 1))
    c, s = np.cos(P[:, 2]), np.sin(P[:, 2])
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, 0, 3], T[:, 1, 3] = P[:, 0], P[:, 1]
    return T[:, None]


def mobile_path_frames(path: Any, footprint_radius: float) -> tuple[np.ndarray, np.ndarray] | None:
    """``(times, poses (F, 3))`` of an SE(2) path: resampled by arc length, a turn on the spot
    counting as the distance the footprint's rim moves (``footprint_radius`` × angle)."""
    P = _as_matrix(path, 3)
    if P is None:
        return None
    P = P.copy()
    P[:, 2] = np.unwrap(P[:, 2])  # interpolate yaw the short way round
    s, samples = resample_by_arc_length(P, np.array([1.0, 1.0, max(footprint_radius, 1e-3)]))
    return s * UNTIMED_REPLAY_S, samples


def _mobile_scene(loaded: Any, results: Sequence[Result], labels: list[str], title: str) -> ViewScene:
    problem = loaded.problem
    world = problem.world
    xmin, ymin, xmax, ymax = world.bounds
    height = 0.03 * float(np.hypot(xmax - xmin, ymax - ymin))
    obstacles = [ViewObstacle(f"obstacle {i}/{k}", prism)
                 for i, poly in enumerate(world.obstacles) for k, prism in enumerate(_polygon_prisms(poly, height))]
    radius = float(np.linalg.norm(problem.footprint, axis=1).max())
    motions, notes = [], []
    for i, (r, label) in enumerate(zip(results, labels, strict=True)):
        frames = mobile_path_frames(r.solution.get("path"), radius) if r.solution else None
        if frames is None:
            notes.append(_no_motion(r, label))
            continue
        times, P = frames
        color = PALETTE[i % len(PALETTE)]
        trace = np.column_stack([P[:, :2], np.full(len(P), 0.02 * height)])
        motions.append(ViewMotion(label, 0, times, se2_poses(P), color=color, time_unit="path", trace=trace,
                                  group=label, note="" if r.solved else r.status.value))
    if not motions:
        motions.append(ViewMotion("start", 0, np.zeros(1), se2_poses(problem.start), group="start"))
    motions.append(ViewMotion("goal", 0, np.zeros(1), se2_poses(problem.goal), color=GOAL_COLOR, ghost=True,
                              group="goal"))
    return ViewScene(title=title, robots=(mobile_robot(problem.footprint, 0.5 * height),), motions=tuple(motions),
                     obstacles=tuple(obstacles), camera="top", floor_z=0.0, region=(xmin, ymin, xmax, ymax),
                     notes=tuple(notes))


# ---- entry point ------------------------------------------------------------------------------


def problem_view(loaded: Any, results: Sequence[Result] = (), title: str | None = None,
                 labels: Sequence[str] | None = None) -> ViewScene:
    """The 3-D replay scene of a loaded problem: its obstacles, and one motion per result that
    holds a solution (none: the start, as ``motionkit show`` draws it), the goal translucent.
    ``labels`` name the results in the legend (default: ``run_labels``).

    ``ViewError`` when the problem has neither an arm nor a mobile map (a trajectory without a
    robot has only joint values to show: see ``--plot``)."""
    title = title or f"{loaded.name} ({loaded.kind})"
    results = list(results)
    labels = run_labels(results) if labels is None else list(labels)
    if len(labels) != len(results):
        raise ValueError(f"{len(labels)} labels for {len(results)} results")
    if loaded.kind == "mobile_plan" and hasattr(loaded.problem, "world"):
        return _mobile_scene(loaded, results, labels, title)
    robot = loaded.robot
    if robot is None or not hasattr(robot, "link_poses_batch"):
        where = f" ({loaded.path})" if loaded.path is not None else ""
        raise ViewError(f"{loaded.name}{where}: no robot to show in 3-D (a {loaded.kind} problem without "
                        "'robot:'); use --plot for its joint values")
    return _arm_scene(loaded, results, labels, title)
