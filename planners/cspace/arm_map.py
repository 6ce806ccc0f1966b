"""Configuration-space maps of arms: a grid over two or three joints, marked free or colliding.

The map is computed in vectorized batches. Capsule and sphere links against sphere, box and
capsule obstacles use exact distances (``distances.py``); any other shape falls back to the
FCL ``Scene``. Cell values are the collision state of the cell *centre*. With ``margin_m > 0``
every shape is grown by that margin, which makes a free cell's whole neighbourhood free when
the margin bounds how far the robot moves within a cell (``cell_margin_for``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from motionkit.robots.geometry import Box, Capsule, Sphere
from motionkit.robots.model import ArmModel

from .distances import segment_box_distance, segment_point_distance, segment_segment_distance

_CHUNK = 1 << 16


@dataclass
class CSpaceMap:
    """A grid of joint values over ``joints`` with a boolean ``colliding`` array.

    ``axes[k]`` holds the cell-centre values (rad or m) of joint ``joints[k]``;
    ``colliding`` has shape ``tuple(len(a) for a in axes)`` and is indexed
    ``[i_0, i_1(, i_2)]`` in the order of ``joints``. ``fixed`` (dof,) gives the other joints.
    ``wraps[k]`` is True when axis k spans a full turn, so its first and last cells touch.
    """

    joints: tuple[int, ...]
    axes: list[np.ndarray]
    colliding: np.ndarray
    fixed: np.ndarray
    wraps: tuple[bool, ...]
    margin_m: float = 0.0
    stats: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.colliding.shape

    @property
    def free_fraction(self) -> float:
        return float(1.0 - self.colliding.mean())

    def configurations(self, indices: np.ndarray) -> np.ndarray:
        """Full configurations (M, dof) for grid indices (M, len(joints))."""
        indices = np.atleast_2d(indices)
        Q = np.tile(self.fixed, (indices.shape[0], 1))
        for k, j in enumerate(self.joints):
            Q[:, j] = self.axes[k][indices[:, k]]
        return Q

    def index_of(self, values) -> tuple[int, ...]:
        """Grid index of the cell containing the joint values ``values`` (len(joints),)."""
        idx = []
        for k, v in enumerate(np.asarray(values, dtype=float).reshape(-1)):
            ax = self.axes[k]
            step = ax[1] - ax[0]
            i = int(np.floor((v - (ax[0] - 0.5 * step)) / step))
            idx.append(i % len(ax) if self.wraps[k] else int(np.clip(i, 0, len(ax) - 1)))
        return tuple(idx)

    def boundaries(self) -> list[np.ndarray]:
        """C-obstacle boundary polylines (K, 2) in joint values, for a 2-joint map."""
        if self.colliding.ndim != 2:
            raise ValueError("boundaries are extracted for 2-joint maps only")
        import contourpy

        gen = contourpy.contour_generator(x=self.axes[1], y=self.axes[0], z=self.colliding.astype(float))
        # contourpy returns (x, y) = (joint 1, joint 0); give (joint 0, joint 1) back.
        return [line[:, ::-1].copy() for line in gen.lines(0.5)]

    def plan(self, start, goal, connectivity: int = 8) -> np.ndarray | None:
        """Shortest grid path between the cells of ``start`` and ``goal`` (values of ``joints``).

        Returns joint values (M, len(joints)) of the visited cell centres (start and goal
        values included at the ends), or None when no free path exists on the grid. Edge
        cost is the Euclidean joint-space step.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        shape = self.shape
        free = ~self.colliding
        s, g = self.index_of(start), self.index_of(goal)
        if not free[s] or not free[g]:
            return None
        ndim = len(shape)
        steps = [np.array(d) for d in np.ndindex(*(3,) * ndim) if any(x != 1 for x in d)]
        steps = [d - 1 for d in steps]
        if connectivity == 2 * ndim:
            steps = [d for d in steps if np.abs(d).sum() == 1]
        grid = np.indices(shape).reshape(ndim, -1).T
        flat = np.ravel_multi_index(grid.T, shape)
        spacing = np.array([a[1] - a[0] for a in self.axes])
        rows, cols, w = [], [], []
        for d in steps:
            nb = grid + d
            ok = np.ones(len(grid), bool)
            for k in range(ndim):
                if self.wraps[k]:
                    nb[:, k] %= shape[k]
                else:
                    ok &= (nb[:, k] >= 0) & (nb[:, k] < shape[k])
            nb_flat = np.zeros(len(grid), dtype=np.int64)
            nb_flat[ok] = np.ravel_multi_index(nb[ok].T, shape)
            ok &= free.reshape(-1) & free.reshape(-1)[nb_flat]
            rows.append(flat[ok])
            cols.append(nb_flat[ok])
            w.append(np.full(ok.sum(), float(np.linalg.norm(d * spacing))))
        n = free.size
        graph = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
        s_flat = int(np.ravel_multi_index(s, shape))
        g_flat = int(np.ravel_multi_index(g, shape))
        dist, pred = dijkstra(graph, indices=s_flat, return_predecessors=True)
        if not np.isfinite(dist[g_flat]):
            return None
        chain = [g_flat]
        while chain[-1] != s_flat:
            chain.append(int(pred[chain[-1]]))
        cells = np.array(np.unravel_index(np.array(chain[::-1]), shape)).T
        values = np.column_stack([self.axes[k][cells[:, k]] for k in range(ndim)])
        values = _unwrap_path(values, self.wraps, [a[-1] - a[0] + (a[1] - a[0]) for a in self.axes])
        values[0] = _nearest_copy(np.asarray(start, float), values[0], self.wraps, self.axes)
        values[-1] = _nearest_copy(np.asarray(goal, float), values[-1], self.wraps, self.axes)
        return values

    def save_image(self, path, path_values: np.ndarray | None = None, title: str = "",
                   joint_names: tuple[str, ...] | list[str] | None = None) -> None:
        """Write the map to a PNG: colliding cells dark, boundaries outlined, optional path.

        The first mapped joint is on x, the second on y (values in rad); ``joint_names``: the
        robot's names of the two mapped joints, added to the axis labels.
        """
        if self.colliding.ndim != 2:
            raise ValueError("images are drawn for 2-joint maps")
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 5))
        self.draw(ax, joint_names)
        if path_values is not None:
            self.draw_path(ax, path_values)
        ax.set_title(title or f"C-space, free {100 * self.free_fraction:.1f} %")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    def draw(self, ax, joint_names: tuple[str, ...] | list[str] | None = None) -> None:
        """Draw a 2-joint map on a matplotlib axes: joint ``joints[0]`` on x, ``joints[1]`` on y
        (rad), colliding cells grey, C-obstacle boundaries red, axis labels with units."""
        a0, a1 = self.axes
        h0, h1 = 0.5 * (a0[1] - a0[0]), 0.5 * (a1[1] - a1[0])
        # colliding[i0, i1]: transposed, rows are joint 1 (y) and columns joint 0 (x)
        ax.imshow(self.colliding.T, origin="lower", cmap="Greys", interpolation="nearest",
                  extent=(a0[0] - h0, a0[-1] + h0, a1[0] - h1, a1[-1] + h1), aspect="auto", vmin=0, vmax=1.6)
        for k, line in enumerate(self.boundaries()):
            ax.plot(line[:, 0], line[:, 1], color="tab:red", lw=0.8, label="C-obstacle boundary" if k == 0 else None)
        names = list(joint_names) if joint_names is not None else [""] * 2
        for setter, j, name in zip((ax.set_xlabel, ax.set_ylabel), self.joints, names, strict=True):
            setter(f"q{j + 1}{' ' + name if name else ''} (rad)")

    def draw_path(self, ax, path_values: np.ndarray, color: str = "tab:blue", label: str | None = None) -> None:
        """A joint-space path (M, 2) on a map drawn by ``draw``, split where it wraps around."""
        pv = np.asarray(path_values, dtype=float)
        steps = [a[1] - a[0] for a in self.axes]
        period = [a[-1] - a[0] + st for a, st in zip(self.axes, steps, strict=True)]
        wrapped = np.column_stack([
            (pv[:, k] - self.axes[k][0] + steps[k] / 2) % period[k] + self.axes[k][0] - steps[k] / 2
            if self.wraps[k] else pv[:, k] for k in range(2)])
        jumps = np.where(np.abs(np.diff(wrapped, axis=0)).max(axis=1) > 0.5 * min(period))[0]
        for i, seg in enumerate(np.split(wrapped, jumps + 1)):
            ax.plot(seg[:, 0], seg[:, 1], color=color, lw=2, label=label if i == 0 else None)
        ax.plot(wrapped[0, 0], wrapped[0, 1], "o", color="tab:green", ms=6)
        ax.plot(wrapped[-1, 0], wrapped[-1, 1], "*", color="tab:red", ms=9)


def _unwrap_path(values: np.ndarray, wraps, periods) -> np.ndarray:
    out = values.copy()
    for k, w in enumerate(wraps):
        if w:
            d = np.diff(values[:, k])
            d -= periods[k] * np.round(d / periods[k])
            out[:, k] = values[0, k] + np.concatenate([[0.0], np.cumsum(d)])
    return out


def _nearest_copy(target: np.ndarray, near: np.ndarray, wraps, axes) -> np.ndarray:
    """``target`` shifted by whole periods on wrapping axes to lie closest to ``near``."""
    out = target.copy()
    for k, w in enumerate(wraps):
        if w:
            period = axes[k][-1] - axes[k][0] + (axes[k][1] - axes[k][0])
            out[k] = target[k] + period * np.round((near[k] - target[k]) / period)
    return out


def cell_margin_for(robot: ArmModel, axes: list[np.ndarray], joints: tuple[int, ...]) -> float:
    """A margin (m) bounding how far any robot point moves between neighbouring cell centres, halved.

    Uses the bound Σ_k reach_k·|Δq_k| where reach_k is the largest distance from joint k's
    axis to any point of the geometry beyond it, estimated at the home pose from the link
    origins plus each shape's extent (the planar arms' reach does not depend on q).
    """
    poses = robot.link_poses(robot.home)
    ends = []
    for g in robot.geometries:
        T = poses[g.link] @ g.offset
        ext = _shape_extent(g.shape)
        ends.append((g.link, T[:3, 3], ext))
    total = 0.0
    for k, j in enumerate(joints):
        origin = poses[j][:3, 3]
        reach = max((np.linalg.norm(c - origin) + ext for link, c, ext in ends if link > j), default=0.0)
        total += reach * abs(axes[k][1] - axes[k][0])
    return 0.5 * total


def _shape_extent(shape) -> float:
    if isinstance(shape, Sphere):
        return shape.radius
    if isinstance(shape, Capsule):
        return shape.radius + 0.5 * shape.length
    if isinstance(shape, Box):
        return 0.5 * float(np.linalg.norm(shape.size))
    return float(getattr(shape, "radius", 0.0) + 0.5 * getattr(shape, "length", 0.0))


def _link_primitives(robot: ArmModel):
    """(name, link, kind, radius, p0, p1 in link frame) for capsule/sphere geometries, else None."""
    prims = []
    for g in robot.geometries:
        if isinstance(g.shape, Capsule):
            h = 0.5 * g.shape.length
            p0 = g.offset @ np.array([0.0, 0.0, -h, 1.0])
            p1 = g.offset @ np.array([0.0, 0.0, h, 1.0])
            prims.append((g.name, g.link, g.shape.radius, p0, p1))
        elif isinstance(g.shape, Sphere):
            c = g.offset @ np.array([0.0, 0.0, 0.0, 1.0])
            prims.append((g.name, g.link, g.shape.radius, c, c))
        else:
            return None
    return prims


def _exact_supported(robot: ArmModel, obstacles) -> bool:
    return _link_primitives(robot) is not None and all(
        isinstance(o.shape, Sphere | Box | Capsule) for o in obstacles
    )


def _colliding_exact(robot: ArmModel, obstacles, Q: np.ndarray, margin: float) -> np.ndarray:
    """(N,) bool for configurations Q (N, dof): capsule/sphere links vs sphere/box/capsule obstacles."""
    prims = _link_primitives(robot)
    poses = robot.link_poses_batch(Q)
    ends = []
    for _name, link, radius, p0, p1 in prims:
        T = poses[:, link]
        ends.append(((T @ p0)[:, :3], (T @ p1)[:, :3], radius))
    hit = np.zeros(len(Q), bool)
    for a, b, r in ends:
        for o in obstacles:
            R, t = o.pose[:3, :3], o.pose[:3, 3]
            todo = ~hit
            if not todo.any():
                break
            aa, bb = a[todo], b[todo]
            if isinstance(o.shape, Sphere):
                d = segment_point_distance(aa, bb, t)
                rr = r + o.shape.radius
            elif isinstance(o.shape, Capsule):
                h = R[:, 2] * 0.5 * o.shape.length
                d = segment_segment_distance(aa, bb, t - h, t + h)
                rr = r + o.shape.radius
            else:
                half = 0.5 * np.asarray(o.shape.size, float)
                al, bl = (aa - t) @ R, (bb - t) @ R
                # Cheap rejection with the bounding sphere before the exact search.
                near = segment_point_distance(al, bl, np.zeros(3)) <= r + margin + np.linalg.norm(half)
                d = np.full(len(aa), np.inf)
                if near.any():
                    d[near] = segment_box_distance(al[near], bl[near], half)
                rr = r
            idx = np.flatnonzero(todo)
            hit[idx[d <= rr + margin]] = True
    names = [p[0] for p in prims]
    for i in range(len(ends)):
        for k in range(i + 1, len(ends)):
            if robot.allowed(names[i], names[k]):
                continue
            todo = ~hit
            a1, b1, r1 = ends[i]
            a2, b2, r2 = ends[k]
            d = segment_segment_distance(a1[todo], b1[todo], a2[todo], b2[todo])
            hit[np.flatnonzero(todo)[d <= r1 + r2 + margin]] = True
    return hit


def _axis_values(lo: float, hi: float, n: int) -> tuple[np.ndarray, bool]:
    if not (np.isfinite(lo) and np.isfinite(hi)):
        lo, hi = -np.pi, np.pi
    step = (hi - lo) / n
    wraps = bool(abs((hi - lo) - 2 * np.pi) < 1e-9)
    return lo + (np.arange(n) + 0.5) * step, wraps


def compute_cspace_map(robot: ArmModel, obstacles=(), joints: tuple[int, ...] = (0, 1),
                       resolution: int | tuple[int, ...] = 360, fixed=None, margin_m: float = 0.0,
                       method: str = "auto", scene=None, deadline=None) -> CSpaceMap:
    """The C-space map of ``robot`` over ``joints`` among ``obstacles`` (planners.scene.Obstacle).

    ``resolution``: cells per axis (an int or one per joint) spanning each joint's limits
    (a full turn for unlimited joints). ``fixed`` (dof,): values of the other joints
    (default ``robot.home``). ``method``: "exact" (vectorized primitives; capsule/sphere
    links and sphere/box/capsule obstacles only), "fcl" (the FCL ``Scene``, any shapes),
    or "auto" (exact when supported). ``scene``: an existing Scene to reuse for "fcl".
    ``deadline``: a ``planners.budget.Deadline`` checked before each chunk of cells
    (``PlannerTimeout`` once it has passed).
    """
    import time

    joints = tuple(int(j) for j in joints)
    if not 1 <= len(joints) <= 3 or len(set(joints)) != len(joints) or not all(0 <= j < robot.dof for j in joints):
        raise ValueError(f"joints must be 1 to 3 distinct indices in [0, {robot.dof}), got {joints}")
    res = (resolution,) * len(joints) if np.isscalar(resolution) else tuple(resolution)
    if len(res) != len(joints) or min(res) < 2:
        raise ValueError(f"resolution must give at least 2 cells for each of {len(joints)} joints, got {res}")
    fixed = robot.home.copy() if fixed is None else np.asarray(fixed, float).reshape(robot.dof)
    axes, wraps = [], []
    for j, n in zip(joints, res, strict=True):
        values, w = _axis_values(robot.limits.lower[j], robot.limits.upper[j], int(n))
        axes.append(values)
        wraps.append(w)
    obstacles = list(scene.obstacles) if scene is not None and not obstacles else list(obstacles)
    if method == "auto":
        method = "exact" if _exact_supported(robot, obstacles) else "fcl"
    if method == "exact" and not _exact_supported(robot, obstacles):
        raise ValueError("exact C-space maps need capsule/sphere links and sphere/box/capsule obstacles")
    if method == "fcl":
        if margin_m:
            raise ValueError("margin_m is only supported by the exact method")
        if scene is None:
            from motionkit.planners.scene import Scene

            scene = Scene(obstacles, robot=robot)
        check = scene.in_collision_batch
    elif method == "exact":
        def check(Q):
            return _colliding_exact(robot, obstacles, Q, margin_m)
    else:
        raise ValueError(f"unknown method {method!r}; expected 'auto', 'exact' or 'fcl'")
    t0 = time.perf_counter()
    grids = np.meshgrid(*axes, indexing="ij")
    n_cells = grids[0].size
    colliding = np.empty(n_cells, bool)
    for start in range(0, n_cells, _CHUNK):
        if deadline is not None:
            deadline.check("the C-space map")
        stop = min(start + _CHUNK, n_cells)
        Q = np.tile(fixed, (stop - start, 1))
        for k, j in enumerate(joints):
            Q[:, j] = grids[k].reshape(-1)[start:stop]
        colliding[start:stop] = check(Q)
    elapsed = time.perf_counter() - t0
    return CSpaceMap(joints=joints, axes=axes, colliding=colliding.reshape(grids[0].shape), fixed=fixed,
                     wraps=tuple(wraps), margin_m=margin_m,
                     stats={"method": method, "cells": n_cells, "compute_s": elapsed})
