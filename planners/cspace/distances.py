"""Vectorized exact distances between line segments and primitive shapes (numpy).

Every function broadcasts over leading dimensions: points and segment ends are (..., 3)
arrays in one common frame (m). These are the kernels of the arm C-space maps, where a
capsule link is a segment plus a radius.
"""

from __future__ import annotations

import numpy as np

_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance (...) from points ``p`` to segments ``a``–``b``."""
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.einsum("...i,...i->...", p - a, ab) / np.where(denom > 0, denom, 1.0)
    t = np.clip(np.where(denom > 0, t, 0.0), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1)


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance (...) between segments p1–q1 and p2–q2 (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    eps = 1e-15
    denom = a * e - b * b
    safe_a = np.where(a > eps, a, 1.0)
    safe_e = np.where(e > eps, e, 1.0)
    # General case; parallel segments (denom = 0) start from s = 0.
    s = np.where(denom > eps, np.clip((b * f - c * e) / np.where(denom > eps, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / safe_e
    s = np.where(t < 0.0, np.clip(-c / safe_a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / safe_a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # Degenerate cases: the second segment is a point, then the first one.
    s = np.where(e <= eps, np.clip(-c / safe_a, 0.0, 1.0), s)
    t = np.where(e <= eps, 0.0, t)
    t = np.where(a <= eps, np.clip(f / safe_e, 0.0, 1.0), t)
    s = np.where(a <= eps, 0.0, s)
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1)


def point_box_distance(p_local: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Distance (...) from points given in the box frame to an axis-aligned box of half-sizes ``half``.

    Zero inside the box (this is the unsigned distance, enough for overlap tests).
    """
    excess = np.maximum(np.abs(p_local) - half, 0.0)
    return np.linalg.norm(excess, axis=-1)


def segment_box_distance(a_local: np.ndarray, b_local: np.ndarray, half: np.ndarray,
                         iterations: int = 60) -> np.ndarray:
    """Distance (...) from segments (ends in the box frame) to an axis-aligned box.

    The distance from a point moving linearly to a convex set is convex in the segment
    parameter, so a golden-section search finds its minimum; 60 iterations shrink the
    bracket by 0.618^60 ≈ 3e-13 of the segment length.
    """
    ab = b_local - a_local
    lo = np.zeros(a_local.shape[:-1])
    hi = np.ones(a_local.shape[:-1])

    def f(t: np.ndarray) -> np.ndarray:
        return point_box_distance(a_local + t[..., None] * ab, half)

    x1 = hi - _GOLDEN * (hi - lo)
    x2 = lo + _GOLDEN * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(iterations):
        left = f1 <= f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x1n = np.where(left, hi - _GOLDEN * (hi - lo), x2)
        x2n = np.where(left, x1, lo + _GOLDEN * (hi - lo))
        f1n = np.where(left, f(x1n), f2)
        f2n = np.where(left, f1, f(x2n))
        x1, x2, f1, f2 = x1n, x2n, f1n, f2n
    return np.minimum.reduce([f(lo), f(hi), f1, f2, f(np.zeros_like(lo)), f(np.ones_like(lo))])
