"""Figures of mobile problems: the map, paths, trajectories and odometry uncertainty ellipses."""

from __future__ import annotations

import math

import numpy as np

from .world import PolygonWorld


def covariance_ellipse(cov_xy: np.ndarray, n_sigma: float = 2.0) -> tuple[float, float, float]:
    """(width m, height m, angle deg) of the n-sigma ellipse of a (2, 2) position covariance."""
    vals, vecs = np.linalg.eigh(np.asarray(cov_xy, float))
    vals = np.maximum(vals, 0.0)
    angle = math.degrees(math.atan2(vecs[1, 1], vecs[0, 1]))
    return 2 * n_sigma * math.sqrt(vals[1]), 2 * n_sigma * math.sqrt(vals[0]), angle


def draw_world(ax, world: PolygonWorld, grown=None) -> None:
    """Obstacles in grey, optionally the grown obstacles (C-obstacles of the reference point) hatched."""
    x0, y0, x1, y1 = world.bounds
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "k-", lw=1.5)
    if grown is not None:
        for p in getattr(grown, "geoms", [grown]):
            if not p.is_empty:
                ax.fill(*p.exterior.xy, fc="#f4d6d6", ec="#d9a0a0", lw=0.5)
    for ob in world.obstacles:
        ax.fill(*ob.exterior.xy, fc="0.45", ec="0.2", lw=0.8)
        for hole in ob.interiors:
            ax.fill(*hole.xy, fc="white", ec="0.2", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.2, x1 + 0.2)
    ax.set_ylim(y0 - 0.2, y1 + 0.2)


def draw_ellipse(ax, mean_xy: np.ndarray, cov_xy: np.ndarray, n_sigma: float = 2.0, **kw) -> None:
    from matplotlib.patches import Ellipse

    w, h, a = covariance_ellipse(cov_xy, n_sigma)
    ax.add_patch(Ellipse(tuple(mean_xy), w, h, angle=a, fill=False, **kw))


def draw_footprint(ax, footprint: np.ndarray, pose: np.ndarray, **kw) -> None:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    pts = footprint @ np.array([[c, s], [-s, c]]) + pose[:2]
    pts = np.vstack([pts, pts[:1]])
    ax.plot(pts[:, 0], pts[:, 1], **kw)


def odometry_figure(sim, path: str, world: PolygonWorld | None = None, planned_xy: np.ndarray | None = None,
                    n_ellipses: int = 15, n_sigma: float = 2.0):
    """PNG of a simulated run (``control.Simulation``): true and estimated tracks, n-sigma ellipses along
    the way. Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6))
    if world is not None:
        draw_world(ax, world)
    if planned_xy is not None:
        ax.plot(planned_xy[:, 0], planned_xy[:, 1], "-", color="0.6", lw=1, label="plan")
    ax.plot(sim.true[:, 0], sim.true[:, 1], "k-", lw=1.5, label="true")
    ax.plot(sim.estimate[:, 0], sim.estimate[:, 1], "b--", lw=1, label="odometry")
    for i in np.linspace(0, len(sim.t) - 1, n_ellipses + 1).astype(int)[1:]:
        draw_ellipse(ax, sim.estimate[i, :2], sim.cov[i][:2, :2], n_sigma, color="tab:red", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=8)
    ax.set_title(f"odometry with {n_sigma:g}-sigma position ellipses")
    out = Path(path)
    fig.savefig(out, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return out
