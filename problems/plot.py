"""Draw a loaded problem: the robot at its start (or home) configuration and the scene.

Arms get a 3-D view (link frames joined by lines, obstacles as wireframes); planar arms
and problems without an arm get a top (x-y) view with obstacle footprints. Lengths in m.
matplotlib is imported here only, with the Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

_START_ATTRS = ("start", "q_start", "q0", "start_q")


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
    ``configurations`` (G, dof)), or None."""
    robot = loaded.robot
    goal = getattr(loaded.problem, "goal", None)
    goal = getattr(goal, "configurations", goal)
    if goal is None or robot is None or not hasattr(robot, "dof"):
        return None
    try:
        G = np.asarray(goal, dtype=float)
    except (TypeError, ValueError):
        return None
    if G.ndim == 2 and G.shape[1] == robot.dof and len(G):
        return G[0]
    return G if G.shape == (robot.dof,) else None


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
    """Wireframe polylines (each (k, 3), world frame) of a shape at pose ``T``."""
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


def _draw_planar_world(ax, problem: Any, start: np.ndarray) -> list[np.ndarray]:
    """A mobile problem in the plane: map bounds and polygon obstacles (``problem.world``, if any),
    start and goal poses (x, y[, yaw]). Returns the points drawn, for the axis limits."""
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
            ax.fill(
                xy[:, 0], xy[:, 1], color="tab:gray", alpha=0.5, label="map obstacles" if k == 0 else None
            )
    goal = getattr(problem, "goal", None)
    poses = [("start", start, "tab:blue")]
    if goal is not None and np.ndim(goal) == 1 and len(goal) in (2, 3):
        poses.append(("goal", np.asarray(goal, dtype=float), "tab:green"))
    for label, pose, color in poses:
        ax.plot(pose[0], pose[1], "o", color=color, label=label)
        if pose.shape[0] == 3:
            ax.arrow(pose[0], pose[1], 0.3 * np.cos(pose[2]), 0.3 * np.sin(pose[2]), color=color, width=0.01)
        points.append(np.array([[pose[0], pose[1], 0.0]]))
    return points


def _is_planar(robot: Any) -> bool:
    return bool(getattr(robot, "planar", False))


def plot_problem(loaded: Any, out: str | Path) -> Path:
    """Write a PNG of the problem to ``out`` (the caller's path); returns it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    robot = loaded.robot
    q = problem_configuration(loaded)
    arm = robot is not None and hasattr(robot, "link_poses") and q is not None
    three_d = arm and not _is_planar(robot)
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d") if three_d else fig.add_subplot()
    points = [np.zeros((1, 3))]
    for ob in loaded.obstacles:
        for k, line in enumerate(_shape_lines(ob.shape, ob.pose)):
            xyz = line if three_d else line[:, :2]
            ax.plot(
                *xyz.T, color="tab:gray", lw=0.8, label="obstacles" if not points[1:] and k == 0 else None
            )
        points.append(ob.pose[:3, 3][None])
    if arm:
        frames = robot.link_poses(q)
        joints = frames[:, :3, 3]
        ee = robot.fk(q)[:3, 3]
        chain = np.vstack([joints, ee[None]])
        xyz = chain if three_d else chain[:, :2]
        ax.plot(*xyz.T, "-o", color="tab:blue", lw=2.5, ms=4, label=f"{robot.name} at start")
        q_goal = problem_goal(loaded)
        if q_goal is not None:
            g = np.vstack([robot.link_poses(q_goal)[:, :3, 3], robot.fk(q_goal)[None, :3, 3]])
            ax.plot(
                *(g if three_d else g[:, :2]).T,
                "--o",
                color="tab:green",
                lw=1.5,
                ms=3,
                alpha=0.8,
                label="goal",
            )
            points.append(g)
        for axis, color in zip(range(3), ("r", "g", "b"), strict=True):
            tip = ee + 0.1 * max(1e-3, np.ptp(chain, axis=0).max()) * robot.fk(q)[:3, axis]
            seg = np.array([ee, tip])
            ax.plot(*(seg if three_d else seg[:, :2]).T, color=color, lw=1.5)
        points.append(chain)
    elif q is not None and q.shape[0] in (2, 3):
        points += _draw_planar_world(ax, loaded.problem, q)
    allp = np.vstack(points)
    lo, hi = allp.min(axis=0) - 0.2, allp.max(axis=0) + 0.2
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
    if three_d:
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
            setter(c - half, c + half)
        ax.set_zlabel("z [m]")
    else:
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{loaded.name} ({loaded.kind})")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
