"""Plots and CSV/JSON export of trajectories at a fixed sample period."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ...robots.limits import JointLimits
from .piecewise import PiecewisePolynomial

_NAMES = ("position", "velocity", "acceleration", "jerk")
_UNITS = ("rad", "rad/s", "rad/s²", "rad/s³")


def _samples(traj: PiecewisePolynomial, period: float) -> tuple[np.ndarray, list[np.ndarray]]:
    t = traj.sample(period)[0]
    return t, [traj.evaluate(t, k) for k in range(4)]


def export_csv(traj: PiecewisePolynomial, path: str | Path, period: float = 0.01) -> Path:
    """Write t, q_i, qd_i, qdd_i, qddd_i (one row per sample every ``period`` s) to ``path``."""
    path = Path(path)
    t, d = _samples(traj, period)
    n = traj.dof
    header = ["t"] + [f"{p}{i}" for p in ("q", "qd", "qdd", "qddd") for i in range(n)]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in np.column_stack([t] + d):
            w.writerow([repr(float(x)) for x in row])
    return path


def export_json(traj: PiecewisePolynomial, path: str | Path, period: float = 0.01) -> Path:
    """Write {"period", "t", "q", "qd", "qdd", "qddd", "breaks", "coefficients"} to ``path``."""
    path = Path(path)
    t, d = _samples(traj, period)
    data = {
        "period": period,
        "t": t.tolist(),
        "q": d[0].tolist(),
        "qd": d[1].tolist(),
        "qdd": d[2].tolist(),
        "qddd": d[3].tolist(),
        "breaks": traj.breaks.tolist(),
        "coefficients": traj.coeffs.tolist(),
    }
    path.write_text(json.dumps(data))
    return path


def plot_trajectory(
    traj: PiecewisePolynomial,
    path: str | Path,
    limits: JointLimits | None = None,
    via_times: np.ndarray | None = None,
    period: float = 0.001,
    title: str = "",
    joint_names: tuple[str, ...] | list[str] | None = None,
) -> Path:
    """Position (rad), velocity (rad/s), acceleration (rad/s²), jerk (rad/s³) against time (s);
    limits dashed, vias dotted; format by suffix. The legend names joint j ``q<j+1>`` plus its
    name from ``joint_names`` (the robot's) when given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    t, d = _samples(traj, period)
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    bounds = None
    if limits is not None:
        bounds = [
            (limits.lower, limits.upper),
            (-limits.velocity, limits.velocity),
            (-limits.acceleration, limits.acceleration),
            (-limits.jerk, limits.jerk),
        ]
    for k, ax in enumerate(axes):
        lines = ax.plot(t, d[k], lw=1.2)
        if bounds is not None:
            lo, hi = bounds[k]
            for j, ln in enumerate(lines):
                for b in (lo[j], hi[j]):
                    if np.isfinite(b):
                        ax.axhline(b, color=ln.get_color(), ls="--", lw=0.7, alpha=0.7)
        if via_times is not None:
            for tv in np.asarray(via_times).reshape(-1):
                ax.axvline(tv, color="0.5", ls=":", lw=0.7)
        ax.set_ylabel(f"{_NAMES[k]} ({_UNITS[k]})")
        ax.grid(alpha=0.3)
    names = list(joint_names or ())
    labels = [f"q{j + 1}" + (f" {names[j]}" if j < len(names) else "") for j in range(traj.dof)]
    axes[0].legend(labels, fontsize=7, ncol=min(traj.dof, 4), loc="best")
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
