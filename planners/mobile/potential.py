"""Potential-field planner on a grid with local-minimum detection and escape.

Attractive ``U_att = ½ k ρ_g²`` (ρ_g: distance to the goal, m) and repulsive
``U_rep = ½ k' (1/ρ − 1/ρ0)²`` for ρ < ρ0 (ρ: distance to the nearest grown obstacle from a Euclidean
distance transform, m). The robot follows the force ``F = −∇U`` in steps of ``step`` m. The
*rotational* variant replaces the repulsive force by its component turned 90° toward the goal side
(a vortex field that slides along obstacles instead of pushing straight back), plus a fraction of the
repulsion. A local minimum is declared when the robot has moved less than a step over a window of
steps while still away from the goal; it is reported, then escaped by a seeded random walk or by
switching to the wavefront navigation function (which has no local minima).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..budget import Deadline
from .wavefront import descend, wavefront_distances
from .world import OccupancyGrid


@dataclass(frozen=True)
class FieldParams:
    k_att: float = 1.0
    k_rep: float = 1.0
    rho0: float = 1.0
    rotational: bool = False
    rotational_mix: float = 0.2
    step: float = 0.05
    window: int = 40
    max_steps: int = 5000
    escape: str = "wavefront"
    walk_steps: int = 60
    max_escapes: int = 5


def _fields(grid: OccupancyGrid, rho0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from scipy import ndimage

    rho = ndimage.distance_transform_edt(~grid.occ) * grid.resolution
    gy, gx = np.gradient(rho, grid.resolution)
    return rho, gx, gy


def field_force(p: np.ndarray, goal: np.ndarray, grid: OccupancyGrid, rho: np.ndarray, gx: np.ndarray,
                gy: np.ndarray, prm: FieldParams) -> np.ndarray:
    """(2,) force at point p: attraction plus (rotational) repulsion."""
    r, c = grid.cell_of(p)
    f = -prm.k_att * (p - goal)
    d = max(rho[r, c], 1e-6)
    if d < prm.rho0:
        mag = prm.k_rep * (1.0 / d - 1.0 / prm.rho0) / d**2
        n = np.array([gx[r, c], gy[r, c]])
        nn = np.linalg.norm(n)
        if nn > 1e-12:
            n /= nn
            if prm.rotational:
                t = np.array([-n[1], n[0]])
                if t @ (goal - p) < 0:
                    t = -t
                f = f + mag * (t + prm.rotational_mix * n)
            else:
                f = f + mag * n
    return f


def plan_potential(grid: OccupancyGrid, start: np.ndarray, goal: np.ndarray, prm: FieldParams, seed: int,
                   deadline: Deadline | None = None) -> tuple[np.ndarray | None, dict]:
    """Point path (K, 2) from start to goal following the field, or None; stats list the local minima.

    ``deadline``: checked every 256 steps (``budget.PlannerTimeout`` once it has passed), so a huge
    ``max_steps`` ends at the time limit."""
    rng = np.random.default_rng(seed)
    rho, gx, gy = _fields(grid, prm.rho0)
    start, goal = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    p = start.copy()
    path = [p.copy()]
    minima: list[list[float]] = []
    escapes = 0
    tol = max(prm.step, grid.resolution)
    for k in range(prm.max_steps):
        if deadline is not None and k % 256 == 0:
            deadline.check("the potential-field descent")
        if np.linalg.norm(p - goal) <= tol:
            path.append(goal.copy())
            return np.array(path), {"local_minima": minima, "escapes": escapes, "steps": len(path)}
        f = field_force(p, goal, grid, rho, gx, gy, prm)
        nf = np.linalg.norm(f)
        q = p + (prm.step * f / nf if nf > 1e-12 else 0.0)
        blocked = _occupied(grid, q)
        if not blocked:
            p = q
            path.append(p.copy())
        stuck = len(path) > prm.window and np.linalg.norm(path[-1] - path[-prm.window]) < 2 * prm.step
        if stuck or nf <= 1e-12 or blocked:
            minima.append(p.round(4).tolist())
            if escapes >= prm.max_escapes:
                break
            escapes += 1
            if prm.escape == "wavefront":
                rest = _wavefront_tail(grid, p, goal)
                if rest is None:
                    break
                path.extend(rest)
                return np.array(path), {"local_minima": minima, "escapes": escapes, "steps": len(path),
                                        "escaped_by": "wavefront"}
            p = _random_walk(grid, p, prm, rng, path)
    return None, {"local_minima": minima, "escapes": escapes, "steps": len(path)}


def _occupied(grid: OccupancyGrid, q: np.ndarray) -> bool:
    """True for a point in an occupied cell or outside the grid."""
    try:
        r, c = grid.cell_of(q)
    except ValueError:
        return True
    return bool(grid.occ[r, c])


def _random_walk(grid: OccupancyGrid, p: np.ndarray, prm: FieldParams, rng: np.random.Generator,
                 path: list) -> np.ndarray:
    for _ in range(prm.walk_steps):
        a = rng.uniform(-np.pi, np.pi)
        q = p + prm.step * 2 * np.array([np.cos(a), np.sin(a)])
        if not _occupied(grid, q):
            p = q
            path.append(p.copy())
    return p


def _wavefront_tail(grid: OccupancyGrid, p: np.ndarray, goal: np.ndarray) -> list[np.ndarray] | None:
    g = grid.cell_of(goal)
    dist = wavefront_distances(grid.occ, (int(g[0]), int(g[1])), connectivity=8)
    cells = descend(dist, tuple(grid.cell_of(p)), connectivity=8)
    if cells is None:
        return None
    pts = list(grid.center_of(cells))
    return pts + [goal.copy()]
