"""Small path utilities: lengths, headings along a polyline, angle wrapping, SE2 interpolation."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) wrapped into [-pi, pi) (OMPL's SO2 convention); a float for a scalar input."""
    w = (np.asarray(a, dtype=float) + math.pi) % (2 * math.pi) - math.pi
    return w if w.ndim else float(w)


def path_length(xy: np.ndarray) -> float:
    """Euclidean length (m) of a polyline (M, >=2); only the first two columns are used."""
    xy = np.asarray(xy, dtype=float)
    if len(xy) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(xy[:, :2], axis=0), axis=1)))


def dedupe(xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Drop consecutive points closer than ``tol`` (m)."""
    xy = np.asarray(xy, dtype=float)
    if len(xy) < 2:
        return xy
    keep = np.concatenate([[True], np.linalg.norm(np.diff(xy[:, :2], axis=0), axis=1) > tol])
    return xy[keep]


def with_headings(xy: np.ndarray, start_yaw: float, goal_yaw: float) -> np.ndarray:
    """SE2 path (K, 3) that drives each polyline segment heading along it and turns in place at vertices.

    This is the motion a differential-drive base makes along a point-robot path: translations and
    in-place rotations only, each of which the FCL validator checks exactly.
    """
    pts = dedupe(np.asarray(xy, dtype=float)[:, :2])
    out = [(pts[0, 0], pts[0, 1], wrap_angle(start_yaw))]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        h = math.atan2(b[1] - a[1], b[0] - a[0])
        out.append((a[0], a[1], h))
        out.append((b[0], b[1], h))
    out.append((pts[-1, 0], pts[-1, 1], wrap_angle(goal_yaw)))
    path = np.array(out)
    keep = np.concatenate([[True], np.any(np.abs(np.diff(path, axis=0)) > 1e-12, axis=1)])
    return path[keep]


def interpolate_se2(path: np.ndarray, step_m: float, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Dense SE2 samples (S, 3) and the index of the segment each came from (S,).

    Between waypoints x, y and yaw (shortest way) are interpolated linearly, with enough samples that no
    point within ``radius_m`` of the reference point moves more than ``step_m`` between samples.
    """
    path = np.asarray(path, dtype=float)
    if len(path) == 1:
        return path.copy(), np.zeros(1, int)
    d = np.diff(path, axis=0)
    d[:, 2] = wrap_angle(d[:, 2])
    move = np.linalg.norm(d[:, :2], axis=1) + radius_m * np.abs(d[:, 2])
    n = np.maximum(1, np.ceil(move / step_m).astype(int))
    seg = np.repeat(np.arange(len(d)), n)
    t = np.concatenate([np.arange(k) / k for k in n])
    dense = path[seg] + t[:, None] * d[seg]
    dense = np.vstack([dense, path[-1]])
    dense[:, 2] = wrap_angle(dense[:, 2])
    return dense, np.append(seg, len(d) - 1)
