"""Closed-form Dubins shortest-path length (Dubins 1957; Shkel & Lumelsky 2001), for checking OMPL.

Poses (x, y, yaw) in m and rad; ``radius`` is the minimum turning radius (m). The six words LSL, RSR,
LSR, RSL, RLR, LRL are evaluated in the normalized frame and the shortest is returned.
"""

from __future__ import annotations

import math

import numpy as np


def _mod2pi(a: float) -> float:
    return a % (2 * math.pi)


def dubins_words(q0: np.ndarray, q1: np.ndarray, radius: float) -> dict[str, float]:
    """Length (m) of each feasible Dubins word from q0 to q1 (infeasible words omitted)."""
    if radius <= 0:
        raise ValueError(f"turning radius must be > 0 m, got {radius}")
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    d = math.hypot(dx, dy) / radius
    th = math.atan2(dy, dx)
    a, b = _mod2pi(q0[2] - th), _mod2pi(q1[2] - th)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out = {}
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        t = _mod2pi(-a + math.atan2(cb - ca, d + sa - sb))
        out["LSL"] = t + math.sqrt(p2) + _mod2pi(b - math.atan2(cb - ca, d + sa - sb))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        t = _mod2pi(a - math.atan2(ca - cb, d - sa + sb))
        out["RSR"] = t + math.sqrt(p2) + _mod2pi(-b + math.atan2(ca - cb, d - sa + sb))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        t = _mod2pi(-a + math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p))
        out["LSR"] = t + p + _mod2pi(-b + math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p))
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        t = _mod2pi(a - math.atan2(ca + cb, d - sa - sb) + math.atan2(2.0, p))
        out["RSL"] = t + p + _mod2pi(b - math.atan2(ca + cb, d - sa - sb) + math.atan2(2.0, p))
    c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
    if abs(c) <= 1:
        p = _mod2pi(2 * math.pi - math.acos(c))
        t = _mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2)
        out["RLR"] = t + p + _mod2pi(a - b - t + p)
    c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
    if abs(c) <= 1:
        p = _mod2pi(2 * math.pi - math.acos(c))
        t = _mod2pi(-a + math.atan2(-ca + cb, d + sa - sb) + p / 2)
        out["LRL"] = t + p + _mod2pi(b - a - t + p)
    return {k: v * radius for k, v in out.items()}


def dubins_length(q0: np.ndarray, q1: np.ndarray, radius: float) -> float:
    """Shortest Dubins path length (m) from pose q0 to pose q1."""
    return min(dubins_words(np.asarray(q0, float), np.asarray(q1, float), radius).values())
