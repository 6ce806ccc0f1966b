"""Reachable and dextrous workspace of planar 2R / 3R arms (the course notes' two kinds).

Reachable: points the end-effector reaches with at least one configuration within the limits.
Dextrous: points reached with every end-effector heading φ (3R; sampled at ``n_headings``
values). For a 2R arm the heading is not free, so its dextrous workspace is empty. Computed on
a grid with the vectorized closed form (N grid points × headings in one batch); a joint value
counts as within limits when some 2π copy of it is.
Without limits the answer is known in closed form (annuli), which the tests use as the truth:
2R reachable |l1 − l2| ≤ r ≤ l1 + l2; 3R reachable max(0, 2·max lᵢ − Σ lᵢ) ≤ r ≤ Σ lᵢ; 3R dextrous
(the circle of wrist points of radius l3 about the target inside the 2R annulus)
|r − l3| ≥ |l1 − l2| and r + l3 ≤ l1 + l2.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .analytic import closed_form_for


@dataclass
class PlanarWorkspace:
    """Grid workspace: ``xs`` (nx,), ``ys`` (ny,) in m (base frame); ``reachable`` and
    ``dextrous`` (ny, nx) bool; ``headings`` (K,) rad sampled for the 3R test."""

    xs: np.ndarray
    ys: np.ndarray
    reachable: np.ndarray
    dextrous: np.ndarray
    headings: np.ndarray
    robot: str = ""

    @property
    def cell_area(self) -> float:
        return float((self.xs[1] - self.xs[0]) * (self.ys[1] - self.ys[0]))

    def areas(self) -> tuple[float, float]:
        """(reachable area, dextrous area) in m²."""
        return float(self.reachable.sum() * self.cell_area), float(self.dextrous.sum() * self.cell_area)


def _within_some_copy(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(…,) True when every joint of Q (…, dof) has a 2π copy in [lo, hi] (NaN = no solution)."""
    span = hi - lo
    full = ~np.isfinite(span) | (span >= 2 * np.pi)
    rel = np.mod(Q - np.where(np.isfinite(lo), lo, 0.0), 2 * np.pi)
    ok = full | (rel <= np.where(np.isfinite(span), span, np.inf) + 1e-12)
    return np.all(ok, axis=-1) & np.all(np.isfinite(Q), axis=-1)


def planar_workspace(robot, resolution: int = 201, n_headings: int = 36, extent: float | None = None,
                     ) -> PlanarWorkspace:
    """Grid workspace of a planar 2R/3R ``robot`` over [−extent, extent]² (default: total reach × 1.05)."""
    solver = closed_form_for(robot)
    if solver.kind not in ("planar2r", "planar3r"):
        raise ValueError(f"{robot.name}: planar_workspace needs a planar 2R or 3R arm, got a {solver.kind} chain")
    reach = float(sum(solver.params.values()))
    L = 1.05 * reach if extent is None else float(extent)
    xs = np.linspace(-L, L, resolution)
    ys = np.linspace(-L, L, resolution)
    X, Y = np.meshgrid(xs, ys)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    G = pts.shape[0]
    headings = np.linspace(-np.pi, np.pi, n_headings, endpoint=False) if solver.kind == "planar3r" else np.zeros(1)
    K = headings.shape[0]
    T = np.zeros((G, K, 4, 4))
    c, s = np.cos(headings), np.sin(headings)
    T[:, :, 0, 0] = c
    T[:, :, 0, 1] = -s
    T[:, :, 1, 0] = s
    T[:, :, 1, 1] = c
    T[:, :, 2, 2] = 1.0
    T[:, :, 3, 3] = 1.0
    T[:, :, 0, 3] = pts[:, None, 0]
    T[:, :, 1, 3] = pts[:, None, 1]
    # Targets in the base frame: apply the robot's base (planar arms have it in the plane).
    T = robot.base @ T
    out = solver.solve_batch(T.reshape(-1, 4, 4), robot.home)
    ok = _within_some_copy(out.q, robot.limits.lower, robot.limits.upper) & out.valid
    per_heading = ok.any(axis=1).reshape(G, K)
    reachable = per_heading.any(axis=1).reshape(resolution, resolution)
    if solver.kind == "planar3r":
        dextrous = per_heading.all(axis=1).reshape(resolution, resolution)
    else:
        dextrous = np.zeros_like(reachable)
    return PlanarWorkspace(xs=xs, ys=ys, reachable=reachable, dextrous=dextrous, headings=headings, robot=robot.name)


def plot_planar_workspace(ws: PlanarWorkspace, path: str | Path, title: str | None = None) -> Path:
    """Write a figure of the reachable (light) and dextrous (dark) workspace to ``path`` (PNG/PDF/SVG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    path = Path(path)
    img = ws.reachable.astype(int) + ws.dextrous.astype(int)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.imshow(img, origin="lower", extent=(ws.xs[0], ws.xs[-1], ws.ys[0], ws.ys[-1]),
              cmap=ListedColormap(["white", "#9ecae1", "#08519c"]), vmin=0, vmax=2, interpolation="nearest")
    ax.plot(0, 0, "k+", markersize=10)
    a_r, a_d = ws.areas()
    ax.set_title(title or f"{ws.robot}: reachable {a_r:.3f} m², dextrous {a_d:.3f} m²")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
