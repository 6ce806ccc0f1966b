"""Figures of problems and results, one convention for all of them.

The convention: joint axes are labelled ``q<i> <name from the robot> (rad)``; the first joint of
a joint-space figure is on x (q1 on x, q2 on y); lengths in m, times in s; every axis label
carries its unit; scene limits come from the obstacles' extents, not their centres; every
planner's solution is drawn in one colour with one legend entry.

- ``plot_problem(loaded, out)`` / ``problem_figure(loaded)``: the problem (``show --plot``).
  Arms: a 3-D view (planar arms: top view) with the start, the goal, the waypoints of
  trajectory requests and the IK targets as frames; mobile bases: the map, the footprint at
  start and goal; trajectory requests without a robot: the waypoints against time.
- ``plot_result(loaded, results, out)`` / ``result_figure(loaded, results)``: the solutions
  of a ``solve`` (``solve --plot``), drawn by ``draw_solutions`` (which the comparison report
  uses too) or, for trajectories, as position/velocity/acceleration against time.

matplotlib is imported inside the functions, with the Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

_START_ATTRS = ("start", "q_start", "q0", "start_q")
COLORS = tuple(f"C{i}" for i in range(10))


def joint_label(robot: Any, j: int, unit: str = "rad") -> str:
    """``q<j+1> <robot's joint name> (<unit>)`` (the name is left out when the robot has none)."""
    names = list(getattr(robot, "joint_names", None) or ())
    name = f" {names[j]}" if j < len(names) else ""
    return f"q{j + 1}{name} ({unit})"


def problem_configuration(loaded: Any) -> np.ndarray | None:
    """The configuration to draw: the problem's start (or first waypoint) if it has the robot's
    length, else the robot's home."""
    robot = loaded.robot
    problem = loaded.problem
    for attr in _START_ATTRS:
        value = getattr(problem, attr, None)
        if value is None:
            continue
        q = np.asarray(value, dtype=float)
        if robot is not None and hasattr(robot, "dof") and q.shape == (robot.dof,):
            return q
        if robot is None and q.ndim == 1:
            return q
    waypoints = getattr(problem, "waypoints", None)
    if waypoints is not None and robot is not None and hasattr(robot, "dof"):
        W = np.asarray(waypoints, dtype=float)
        if W.ndim == 2 and W.shape[1] == robot.dof and len(W):
            return W[0]
    home = getattr(robot, "home", None)
    return None if home is None else np.asarray(home, dtype=float)


def problem_goal(loaded: Any) -> np.ndarray | None:
    """The first goal configuration of an arm problem (``goal`` as (dof,) or a goal object with
    ``configurations`` (G, dof)), else the last waypoint of a trajectory request, or None."""
    robot = loaded.robot
    if robot is None or not hasattr(robot, "dof"):
        return None
    goal = getattr(loaded.problem, "goal", None)
    goal = getattr(goal, "configurations", goal)
    if goal is None:
        W = problem_waypoints(loaded)
        return None if W is None else W[-1]
    try:
        G = np.asarray(goal, dtype=float)
    except (TypeError, ValueError):
        return None
    if G.ndim == 2 and G.shape[1] == robot.dof and len(G):
        return G[0]
    return G if G.shape == (robot.dof,) else None


def problem_waypoints(loaded: Any) -> np.ndarray | None:
    """The (M, dof) waypoints of a trajectory request with the robot's joint count, or None."""
    robot = loaded.robot
    W = getattr(loaded.problem, "waypoints", None)
    if W is None:
        return None
    W = np.asarray(W, dtype=float)
    dof = getattr(robot, "dof", None)
    return W if W.ndim == 2 and len(W) and (dof is None or W.shape[1] == dof) else None


def _box_edges(size, T) -> list[np.ndarray]:
    h = 0.5 * np.asarray(size, dtype=float)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    world = corners @ T[:3, :3].T + T[:3, 3]
    edges = []
    for i in range(8):
        for j in range(i + 1, 8):
            if np.sum(np.abs(corners[i] - corners[j]) > 1e-12) == 1:  # differ in one coordinate
                edges.append(world[[i, j]])
    return edges


def _circle(radius: float, T: np.ndarray, z: float = 0.0, axis: int = 2, n: int = 40) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n)
    pts = np.zeros((n, 3))
    a, b = [k for k in range(3) if k != axis]
    pts[:, a], pts[:, b] = radius * np.cos(t), radius * np.sin(t)
    pts[:, axis] = z
    return pts @ T[:3, :3].T + T[:3, 3]


def _shape_lines(shape: Any, T: np.ndarray) -> list[np.ndarray]:
    """Wireframe polylines (each (k, 3), world frame, m) of a shape at pose ``T``."""
    from motionkit.robots.geometry import Box, Capsule, Cylinder, Mesh, Sphere

    if isinstance(shape, Box):
        return _box_edges(shape.size, T)
    if isinstance(shape, Sphere):
        return [_circle(shape.radius, T, axis=k) for k in range(3)]
    if isinstance(shape, Cylinder | Capsule):
        h = 0.5 * shape.length
        lines = [_circle(shape.radius, T, z) for z in (-h, h)]
        for ang in np.linspace(0, 2 * np.pi, 4, endpoint=False):
            p = np.array([[shape.radius * np.cos(ang), shape.radius * np.sin(ang), z] for z in (-h, h)])
            lines.append(p @ T[:3, :3].T + T[:3, 3])
        if isinstance(shape, Capsule):
            lines += [_circle(shape.radius, T @ _shift(0, 0, z), axis=k) for z in (-h, h) for k in (0, 1)]
        return lines
    if isinstance(shape, Mesh):
        V = np.asarray(shape.vertices) @ T[:3, :3].T + T[:3, 3]
        F = np.asarray(shape.faces)[:3000]
        return [V[np.append(f, f[0])] for f in F]
    return []


def _shift(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _footprint_xy(footprint: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """The closed footprint polygon (N+1, 2) in the world at pose (x, y, yaw)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    pts = np.asarray(footprint, float) @ np.array([[c, s], [-s, c]]) + pose[:2]
    return np.vstack([pts, pts[:1]])


def _draw_planar_world(ax, problem: Any, start: np.ndarray) -> list[np.ndarray]:
    """A mobile problem in the plane: map bounds and polygon obstacles (``problem.world``), the
    footprint (``problem.footprint``) at the start and goal poses (x, y[, yaw]). Returns the
    points drawn, for the axis limits."""
    points = []
    world = getattr(problem, "world", None)
    bounds = getattr(world, "bounds", None)
    if bounds is not None and len(bounds) == 4:
        x0, y0, x1, y1 = bounds
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="k", lw=0.8)
        points.append(np.array([[x0, y0, 0.0], [x1, y1, 0.0]]))
    for k, poly in enumerate(getattr(world, "obstacles", ()) or ()):
        exterior = getattr(poly, "exterior", None)
        if exterior is not None:
            xy = np.asarray(exterior.coords)
            ax.fill(xy[:, 0], xy[:, 1], color="tab:gray", alpha=0.5, label="obstacles" if k == 0 else None)
            points.append(np.column_stack([xy, np.zeros(len(xy))]))
    goal = getattr(problem, "goal", None)
    footprint = getattr(problem, "footprint", None)
    poses = [("start", start, "tab:blue")]
    if goal is not None and np.ndim(goal) == 1 and len(goal) in (2, 3):
        poses.append(("goal", np.asarray(goal, dtype=float), "tab:green"))
    for label, pose, color in poses:
        ax.plot(pose[0], pose[1], "o", color=color, label=label)
        if pose.shape[0] == 3:
            ax.arrow(pose[0], pose[1], 0.3 * np.cos(pose[2]), 0.3 * np.sin(pose[2]), color=color, width=0.01)
            if footprint is not None:
                poly = _footprint_xy(footprint, pose)
                ax.plot(poly[:, 0], poly[:, 1], "-", color=color, lw=1.2)
        points.append(np.array([[pose[0], pose[1], 0.0]]))
    return points


def _is_planar(robot: Any) -> bool:
    return bool(getattr(robot, "planar", False))


def _arm_points(robot: Any, q: np.ndarray) -> np.ndarray:
    """Link origins and the end effector (L+1, 3) at ``q``, m."""
    return np.vstack([robot.link_poses(q)[:, :3, 3], robot.fk(q)[None, :3, 3]])


def _draw_frame(ax, T: np.ndarray, size: float, three_d: bool, label: str | None = None,
                marker: bool = False) -> None:
    """A pose as x (red), y (green), z (blue) axes of length ``size`` (m), with a cross when
    ``label`` or ``marker`` is given."""
    for axis, color in zip(range(3), ("r", "g", "b"), strict=True):
        seg = np.array([T[:3, 3], T[:3, 3] + size * T[:3, axis]])
        ax.plot(*(seg if three_d else seg[:, :2]).T, color=color, lw=1.5)
    if label is not None or marker:
        ax.plot(*(T[:3, 3] if three_d else T[:2, 3]), "x", color="k", ms=7, label=label)


def _draw_arm_request(ax, loaded: Any, q: np.ndarray, three_d: bool) -> list[np.ndarray]:
    """The arm at the start (solid) and goal (dashed), at every trajectory waypoint (faded) with
    the end-effector curve through them, and the IK targets as frames. Returns points drawn."""
    robot = loaded.robot
    chain = _arm_points(robot, q)
    pick = (lambda p: p) if three_d else (lambda p: p[..., :2])
    ax.plot(*pick(chain).T, "-o", color="tab:blue", lw=2.5, ms=4, label=f"{robot.name} at start")
    points = [chain]
    W = problem_waypoints(loaded)
    if W is not None and len(W) > 2:
        inner = np.unique(np.linspace(1, len(W) - 2, min(len(W) - 2, 6)).round().astype(int))
        for k, w in enumerate(W[inner]):  # at most 6 arms between start and goal
            mid = _arm_points(robot, w)
            ax.plot(*pick(mid).T, "-", color="tab:purple", lw=1.0, alpha=0.4, label="waypoints" if k == 0 else None)
            points.append(mid)
        ee = np.array([robot.fk(w)[:3, 3] for w in W])
        ax.plot(*pick(ee).T, ":", color="tab:purple", lw=1.2, label="end effector through the waypoints")
    q_goal = problem_goal(loaded)
    if q_goal is not None:
        g = _arm_points(robot, q_goal)
        ax.plot(*pick(g).T, "--o", color="tab:green", lw=1.5, ms=3, alpha=0.8, label="goal")
        points.append(g)
    reach = max(1e-3, float(np.ptp(chain, axis=0).max()))
    targets = getattr(loaded.problem, "targets", None)
    if targets is not None:
        T = np.asarray(targets, dtype=float).reshape(-1, 4, 4)
        for k, Tk in enumerate(T[:50]):
            _draw_frame(ax, Tk, 0.1 * reach, three_d, "IK target" if k == 0 else None, marker=True)
        points.append(T[:, :3, 3])
    _draw_frame(ax, robot.fk(q), 0.1 * reach, three_d)
    return points


def _draw_waypoints_in_time(ax, loaded: Any) -> None:
    """A trajectory request without a robot: each joint's waypoints against time (or index)."""
    problem = loaded.problem
    W = np.asarray(problem.waypoints, dtype=float)
    times = getattr(problem, "times", None)
    x = np.asarray(times, float) if times is not None else np.arange(len(W), dtype=float)
    lim = getattr(problem, "limits", None)
    for j in range(W.shape[1]):
        line, = ax.plot(x, W[:, j], "o--", lw=1.0, label=f"q{j + 1} (rad)")
        for b in ((lim.lower[j], lim.upper[j]) if lim is not None else ()):
            if np.isfinite(b):
                ax.axhline(b, color=line.get_color(), ls=":", lw=0.7, alpha=0.6)
    ax.set_xlabel("t (s)" if times is not None else "waypoint index")
    ax.set_ylabel("joint position (rad); limits dotted")
    ax.grid(True, alpha=0.3)


def _set_limits(ax, points: list[np.ndarray], three_d: bool) -> None:
    allp = np.vstack(points)
    lo, hi = allp.min(axis=0) - 0.1, allp.max(axis=0) + 0.1
    if three_d:
        centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
            setter(c - half, c + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_zlabel("z (m)")
    else:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def can_plot_problem(loaded: Any) -> bool:
    """True when ``plot_problem`` has something to draw: a robot, obstacles, a mobile map or
    trajectory waypoints."""
    return (getattr(loaded, "robot", None) is not None or bool(getattr(loaded, "obstacles", None))
            or getattr(getattr(loaded, "problem", None), "world", None) is not None
            or problem_waypoints(loaded) is not None)


def plot_problem(loaded: Any, out: str | Path) -> Path:
    """Write a PNG of the problem (``problem_figure``) to ``out`` (the caller's path); returns it."""
    import matplotlib.pyplot as plt

    out = Path(out)
    fig = problem_figure(loaded)
    try:
        fig.savefig(out, dpi=100)
    finally:
        plt.close(fig)
    return out


def problem_figure(loaded: Any) -> Any:
    """The matplotlib figure of a problem (see the module docstring); the caller closes it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot = loaded.robot
    q = problem_configuration(loaded)
    arm = robot is not None and hasattr(robot, "link_poses") and q is not None
    three_d = arm and not _is_planar(robot)
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d") if three_d else fig.add_subplot()
    if not arm and problem_waypoints(loaded) is not None:
        _draw_waypoints_in_time(ax, loaded)
    else:
        points = [np.zeros((1, 3))]
        for k, ob in enumerate(loaded.obstacles):
            lines = _shape_lines(ob.shape, ob.pose)
            for i, line in enumerate(lines):
                ax.plot(*(line if three_d else line[:, :2]).T, color="tab:gray", lw=0.8,
                        label="obstacles" if k == 0 and i == 0 else None)
            points += lines or [ob.pose[:3, 3][None]]  # extents, not centres
        if arm:
            points += _draw_arm_request(ax, loaded, q, three_d)
        elif q is not None and q.shape[0] in (2, 3):
            points += _draw_planar_world(ax, loaded.problem, q)
        _set_limits(ax, points, three_d)
    ax.set_title(f"{loaded.name} ({loaded.kind})")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------
# Solutions


def _array(value: Any) -> np.ndarray | None:
    """A float array of a non-empty list (JSON) or numpy array (in memory), else None."""
    if not isinstance(value, list | np.ndarray) or len(value) == 0:
        return None
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None


def representatives(results: Sequence[Any], labels: Sequence[str] | None = None) -> list[tuple[str, Any]]:
    """One (label, Result) per planner label, in first-seen order: its first solved run with a
    solution, else its first run with a solution. ``labels`` (one per result) default to
    ``Result.planner``."""
    labels = list(labels) if labels is not None else [r.planner for r in results]
    chosen: dict[str, Any] = {}
    for label, r in zip(labels, results, strict=True):
        if not r.solution:
            continue
        if label not in chosen or (r.solved and not chosen[label].solved):
            chosen[label] = r
    return list(chosen.items())


def _trajectory(solution: dict[str, Any]) -> tuple[np.ndarray, np.ndarray] | None:
    """(t (N,), q (N, dof)) of a timed solution (``times`` with ``positions``, Result format 2)."""
    t = _array(solution.get("times"))
    t = t if t is not None and t.ndim == 1 else None
    q = _array(solution.get("positions"))
    if t is None or q is None or q.size % len(t):
        return None
    return t, q.reshape(len(t), -1)


def _cspace_backdrop(ax, loaded: Any, first: dict[str, Any]) -> bool:
    """Draw the C-obstacle under 2-joint paths: the solution's own grid (``cspace``) or, for a
    2-joint arm, a map computed from the problem's obstacles. Returns False when neither exists."""
    from motionkit.planners.cspace import CSpaceMap, compute_cspace_map

    robot = loaded.robot
    colliding = first.get("colliding")
    axes = _array(first.get("axes"))
    names = list(getattr(robot, "joint_names", None) or ())
    if isinstance(colliding, dict) and axes is not None and axes.shape == (2, 3):
        from motionkit.planners.cspace.planner import unpack_map_bits

        joints = tuple(int(j) for j in first.get("joints", (0, 1)))
        grid_axes = [np.linspace(a[0], a[1], int(a[2])) for a in axes]
        cmap = CSpaceMap(joints=joints, axes=grid_axes, colliding=unpack_map_bits(colliding),
                         fixed=np.zeros(getattr(robot, "dof", 2)), wraps=(False, False))
        cmap.draw(ax, [names[j] if j < len(names) else "" for j in joints])
        return True
    if robot is not None and getattr(robot, "dof", 0) == 2 and loaded.obstacles:
        cmap = compute_cspace_map(robot, loaded.obstacles, joints=(0, 1), resolution=120)
        cmap.draw(ax, names[:2])
        return True
    return False


def draw_solutions(fig: Any, loaded: Any, results: Sequence[Any], labels: Sequence[str] | None = None) -> str | None:
    """Draw every planner's solution (one colour and one legend entry per planner, its first
    solved run) into ``fig``. Returns the figure's title, or None when no result has a solution.

    What is drawn follows the solutions: 2-joint paths over the C-obstacle (q1 on x); mobile
    paths (x, y, m) on the map with the footprint at the ends; longer joint paths as joint value
    against the normalised waypoint index; timed solutions as joint position against time (s);
    IK solution sets as joint value against the joint.
    """
    chosen = representatives(results, labels)
    if not chosen:
        return None
    first = chosen[0][1].solution
    kind = getattr(loaded, "kind", "") if loaded is not None else ""
    robot = getattr(loaded, "robot", None) if loaded is not None else None
    ax = fig.add_subplot(1, 1, 1)
    paths = [(lab, _array(r.solution.get("path"))) for lab, r in chosen]
    paths = [(lab, p) for lab, p in paths if p is not None and p.ndim == 2 and len(p)]
    if kind == "mobile_plan" and paths:
        title = _draw_mobile_solutions(ax, loaded, paths)
    elif paths and all(p.shape[1] == 2 for _, p in paths) and kind != "mobile_plan":
        backdrop = loaded is not None and _cspace_backdrop(ax, loaded, first)
        for i, (lab, p) in enumerate(paths):
            ax.plot(p[:, 0], p[:, 1], color=COLORS[i % 10], lw=1.8, label=lab)
            ax.plot(p[[0, -1], 0], p[[0, -1], 1], "o", color=COLORS[i % 10], ms=4)
        if not backdrop:
            ax.set_xlabel(joint_label(robot, 0))
            ax.set_ylabel(joint_label(robot, 1))
        title = "joint-space paths" + (" over the C-obstacle (grey)" if backdrop else "")
    elif paths and kind != "mobile_plan":
        for i, (lab, p) in enumerate(paths):
            s = np.linspace(0.0, 1.0, len(p))
            for j in range(p.shape[1]):
                ax.plot(s, p[:, j], color=COLORS[i % 10], lw=1.0, alpha=0.8, label=lab if j == 0 else None)
        ax.set_xlabel("waypoint (normalised index)")
        ax.set_ylabel("joint position (rad), every joint")
        title = "joint paths"
    elif any(_trajectory(r.solution) for _, r in chosen):
        for i, (lab, r) in enumerate(chosen):
            tq = _trajectory(r.solution)
            if tq is None:
                continue
            for j in range(tq[1].shape[1]):
                ax.plot(tq[0], tq[1][:, j], color=COLORS[i % 10], lw=1.0, label=lab if j == 0 else None)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("joint position (rad), every joint")
        title = "trajectories"
    else:
        drawn = False
        for i, (lab, r) in enumerate(chosen):
            sols = _array(r.solution.get("configurations"))
            if sols is None or sols.ndim != 2:
                continue
            drawn = True
            for k, q in enumerate(sols):
                ax.plot(np.arange(1, q.size + 1), q, "-o", ms=3, color=COLORS[i % 10], alpha=0.7,
                        label=f"{lab} ({len(sols)})" if k == 0 else None)
        if not drawn:
            fig.delaxes(ax)
            return None
        ax.set_xlabel("joint index")
        ax.set_ylabel("joint position (rad)")
        ax.xaxis.get_major_locator().set_params(integer=True)
        title = "IK solutions (count in the legend)"
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    return title


def _draw_mobile_solutions(ax, loaded: Any, paths: list[tuple[str, np.ndarray]]) -> str:
    from motionkit.planners.mobile.plotting import draw_world

    problem = loaded.problem
    world = getattr(problem, "world", None)
    if world is not None:
        draw_world(ax, world)
    footprint = getattr(problem, "footprint", None)
    for i, (lab, p) in enumerate(paths):
        ax.plot(p[:, 0], p[:, 1], color=COLORS[i % 10], lw=1.6, label=lab)
        if footprint is not None and p.shape[1] >= 3:
            for pose in p[np.linspace(0, len(p) - 1, min(len(p), 6)).astype(int)]:
                poly = _footprint_xy(footprint, pose)
                ax.plot(poly[:, 0], poly[:, 1], color=COLORS[i % 10], lw=0.6, alpha=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return "mobile paths on the map (footprint along each)"


def plot_result(loaded: Any, results: Sequence[Any], out: str | Path, labels: Sequence[str] | None = None) -> Path:
    """Write a PNG of the solutions of ``results`` (``motionkit solve --plot``, figure by
    ``result_figure``) to ``out``; returns it. Raises ``ValueError`` when no result has a
    solution to draw."""
    import matplotlib.pyplot as plt

    out = Path(out)
    fig = result_figure(loaded, results, labels)
    try:
        fig.savefig(out, dpi=100)
    finally:
        plt.close(fig)
    return out


def result_figure(loaded: Any, results: Sequence[Any], labels: Sequence[str] | None = None) -> Any:
    """The matplotlib figure of the solutions of ``results``; the caller closes it.

    Trajectory solutions get position, velocity and acceleration against time, one column per
    joint; everything else is ``draw_solutions``. ``labels``: one legend label per result
    (default the planner ids, numbered where an id repeats: one result per planner entry of a
    problem file). Raises ``ValueError`` when no result has a solution to draw.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if labels is None:
        ids = [r.planner for r in results]
        labels = [f"{i}#{ids[:k + 1].count(i)}" if ids.count(i) > 1 else i for k, i in enumerate(ids)]
    chosen = representatives(results, labels)
    timed = [(lab, r) for lab, r in chosen if _trajectory(r.solution) is not None
             and getattr(loaded, "kind", "") in ("trajectory", "time_parameterization")]
    if timed:
        fig = _trajectory_figure(loaded, timed)
    else:
        fig = plt.figure(figsize=(7, 5.5))
        if draw_solutions(fig, loaded, results, labels) is None:
            plt.close(fig)
            raise ValueError("no result has a solution to draw")
    fig.suptitle(f"{loaded.name} ({loaded.kind})", fontsize=10)
    fig.tight_layout()
    return fig


def _trajectory_figure(loaded: Any, timed: list[tuple[str, Any]]) -> Any:
    """Position, velocity, acceleration (rows) against time, one column per joint, one colour
    per planner; the limits dashed."""
    import matplotlib.pyplot as plt

    dof = _trajectory(timed[0][1].solution)[1].shape[1]
    robot = loaded.robot
    limits = getattr(loaded.problem, "limits", None)
    fig, axes = plt.subplots(3, dof, figsize=(2.6 * dof + 1, 6.5), sharex=True, squeeze=False)
    rows = (("positions", "rad"), ("velocities", "rad/s"), ("accelerations", "rad/s²"))
    bounds = None if limits is None else ((limits.lower, limits.upper), (-limits.velocity, limits.velocity),
                                           (-limits.acceleration, limits.acceleration))
    for i, (lab, r) in enumerate(timed):
        t, _ = _trajectory(r.solution)
        for k, (key, _) in enumerate(rows):
            v = _array(r.solution.get(key))
            if v is None or v.size != len(t) * dof:
                continue
            v = v.reshape(len(t), dof)
            for j in range(dof):
                axes[k, j].plot(t, v[:, j], color=COLORS[i % 10], lw=1.1, label=lab if j == 0 and k == 0 else None)
    for k, (_, unit) in enumerate(rows):
        for j in range(dof):
            ax = axes[k, j]
            if bounds is not None:
                for b in (bounds[k][0][j], bounds[k][1][j]):
                    if np.isfinite(b):
                        ax.axhline(b, color="0.4", ls="--", lw=0.7)
            name = ("q", "dq/dt", "d²q/dt²")[k]
            ax.set_ylabel(f"{name} ({unit})" if j == 0 else "", fontsize=8)
            ax.set_title(joint_label(robot, j).rsplit(" (", 1)[0] if k == 0 else "", fontsize=8)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
        axes[-1, 0].set_xlabel("t (s)")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    return fig
