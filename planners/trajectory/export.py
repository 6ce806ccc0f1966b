"""Plots and CSV/JSON/ROS export of trajectories at a fixed sample period."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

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


NS_PER_S = 1_000_000_000


def duration_msg(t: float) -> dict[str, int]:
    """``builtin_interfaces/Duration`` of ``t`` s: ``{sec, nanosec}``, ``0 <= nanosec < 1e9``.

    The float is split exactly (as a rational number, rounded to the nearest nanosecond), so
    ``sec + nanosec / 1e9`` is within 0.5 ns of ``t``; negative times have a negative ``sec``,
    as ROS 2 stores them.
    """
    if not np.isfinite(t):
        raise ValueError(f"time_from_start must be finite, got {t}")
    ns = round(Fraction(float(t)) * NS_PER_S)
    return {"sec": ns // NS_PER_S, "nanosec": ns % NS_PER_S}


def duration_seconds(msg: dict[str, int]) -> float:
    """Seconds of a ``{sec, nanosec}`` mapping (the inverse of ``duration_msg`` to 0.5 ns)."""
    return float(Fraction(int(msg["sec"])) + Fraction(int(msg["nanosec"]), NS_PER_S))


@dataclass(frozen=True)
class JointTrajectoryMsg:
    """A ``trajectory_msgs/JointTrajectory`` (ROS 2) as numpy arrays.

    ``joint_names`` (dof,); ``times`` (N,) time from start, s, non-decreasing and whole
    nanoseconds (as the message stores them); ``positions``, ``velocities``, ``accelerations``
    (N, dof) in rad, rad/s, rad/s² (m, m/s, m/s² for prismatic joints). ``to_msg`` gives the
    message as plain data (``header``, ``joint_names``, ``points`` with ``positions``,
    ``velocities``, ``accelerations``, ``effort`` (empty) and ``time_from_start``
    ``{sec, nanosec}``), the shape ``ros2 topic pub`` and MoveIt's tools read as YAML.
    """

    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.joint_names)
        t = np.asarray(self.times, dtype=float).reshape(-1)
        arrays = [np.asarray(a, dtype=float) for a in (self.positions, self.velocities, self.accelerations)]
        for label, a in zip(("positions", "velocities", "accelerations"), arrays, strict=True):
            if a.shape != (t.shape[0], len(names)):
                raise ValueError(
                    f"JointTrajectoryMsg: {label} must be (N, dof) = ({t.shape[0]}, {len(names)}), got {a.shape}"
                )
            if not np.all(np.isfinite(a)):
                raise ValueError(f"JointTrajectoryMsg: {label} must be finite")
        if t.shape[0] == 0:
            raise ValueError("JointTrajectoryMsg: at least one point is required")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise ValueError("JointTrajectoryMsg: times must be finite and non-decreasing")
        # the message keeps whole nanoseconds: store the times as they will be read back
        t = np.array([duration_seconds(duration_msg(x)) for x in t])
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "times", t)
        for label, a in zip(("positions", "velocities", "accelerations"), arrays, strict=True):
            object.__setattr__(self, label, a)

    @classmethod
    def from_polynomial(
        cls, traj: PiecewisePolynomial, joint_names: tuple[str, ...] | list[str], period: float = 0.01
    ) -> JointTrajectoryMsg:
        """``traj`` sampled every ``period`` s (end time included) at whole nanoseconds from its start."""
        if len(joint_names) != traj.dof:
            raise ValueError(f"{len(joint_names)} joint names for a {traj.dof}-joint trajectory")
        t = traj.sample(period)[0] - traj.t_start
        t = np.array([duration_seconds(duration_msg(x)) for x in t])  # exact nanoseconds first
        q, qd, qdd = traj.evaluate_many(t + traj.t_start, orders=(0, 1, 2))
        return cls(tuple(joint_names), t, q, qd, qdd)

    def to_msg(self) -> dict[str, Any]:
        """The message as plain data (lists, ints, floats), ready for ``yaml.safe_dump``."""
        points = [
            {
                "positions": [float(x) for x in q],
                "velocities": [float(x) for x in qd],
                "accelerations": [float(x) for x in qdd],
                "effort": [],
                "time_from_start": duration_msg(t),
            }
            for t, q, qd, qdd in zip(self.times, self.positions, self.velocities, self.accelerations, strict=True)
        ]
        return {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(self.joint_names),
            "points": points,
        }

    @classmethod
    def from_msg(cls, msg: dict[str, Any]) -> JointTrajectoryMsg:
        """The inverse of ``to_msg`` (a point without velocities or accelerations reads them as zeros)."""
        names = tuple(msg["joint_names"])
        points = msg["points"]
        zeros = [0.0] * len(names)
        return cls(
            names,
            np.array([duration_seconds(p["time_from_start"]) for p in points]),
            np.array([p["positions"] for p in points], dtype=float).reshape(len(points), len(names)),
            np.array([p.get("velocities") or zeros for p in points], dtype=float).reshape(len(points), len(names)),
            np.array([p.get("accelerations") or zeros for p in points], dtype=float).reshape(
                len(points), len(names)
            ),
        )

    def write_yaml(self, path: str | Path) -> Path:
        """Write the message as one YAML mapping (numbers as Python's shortest round-trip repr)."""
        import yaml

        path = Path(path)
        path.write_text(yaml.safe_dump(self.to_msg(), sort_keys=False, default_flow_style=None), encoding="utf-8")
        return path


def joint_trajectory_of(
    solution: dict[str, Any], joint_names: tuple[str, ...] | list[str]
) -> JointTrajectoryMsg | None:
    """The timed trajectory in a Result's ``solution``, or None when it has none.

    A ``trajectory`` / ``time_parameterization`` solution (``breaks``, ``coefficients``,
    ``period``) is re-sampled from its polynomial at whole nanoseconds; an ``arm_plan`` one
    with ``time_parameterized`` uses its samples (``times``, ``positions``, ``velocities``,
    ``accelerations``). Times start at 0 (time from the trajectory's start).
    """
    if solution.get("coefficients") is not None and solution.get("breaks") is not None:
        traj = PiecewisePolynomial(np.asarray(solution["breaks"]), np.asarray(solution["coefficients"]))
        return JointTrajectoryMsg.from_polynomial(traj, joint_names, float(solution.get("period_s") or 0.01))
    if solution.get("time_parameterized") and solution.get("times") is not None:
        t = np.asarray(solution["times"], dtype=float)
        return JointTrajectoryMsg(
            tuple(joint_names),
            t - t[0],
            solution["positions"],
            solution["velocities"],
            solution["accelerations"],
        )
    return None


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
