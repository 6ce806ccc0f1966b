"""Joint-space differences and 2π copies of revolute angles.

A revolute joint without finite limits turns freely, so its displacement is the wrapped
difference in (-π, π]. A limited joint cannot pass through its stop, so its displacement is the
plain difference of the two values, and every angle that is a 2π copy of a solution and lies
inside the limits is a distinct configuration.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def wrap_to_pi(a):
    """Angles wrapped into (-π, π]; any array shape."""
    w = np.mod(np.asarray(a, dtype=float) + np.pi, TWO_PI) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def unlimited_mask(robot) -> np.ndarray:
    """(dof,) True for revolute joints whose limits are not finite (free-turning joints)."""
    lim = robot.limits
    revolute = np.asarray(getattr(robot, "revolute", np.ones(robot.dof, bool)), dtype=bool)
    return revolute & ~(np.isfinite(lim.lower) & np.isfinite(lim.upper))


def joint_difference(robot, q_to, q_from) -> np.ndarray:
    """Displacement q_to - q_from, shape broadcast of the inputs (..., dof).

    Wrapped for free-turning revolute joints, real for limited ones.
    """
    d = np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float)
    free = unlimited_mask(robot)
    return np.where(free, wrap_to_pi(d), d)


def _copy_range(q: np.ndarray, lower, upper, revolute, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(kmin, kmax), each shaped like ``q`` (…, dof), of the turns k with q + 2πk inside
    [lower − tol, upper + tol]; kmax < kmin where a joint has no copy inside.

    Prismatic joints and free-turning ones get k ∈ {0} when inside (always, for free ones).
    """
    q = np.asarray(q, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    rev = np.asarray(revolute, dtype=bool)
    finite = np.isfinite(lo) & np.isfinite(hi)
    with np.errstate(invalid="ignore"):
        kmin = np.where(rev & finite, np.ceil((lo - tol - q) / TWO_PI), 0.0)
        kmax = np.where(rev & finite, np.floor((hi + tol - q) / TWO_PI), 0.0)
    inside = (q >= lo - tol) & (q <= hi + tol)
    # Prismatic: only the value itself; free revolute: the wrapped value, always allowed.
    kmax = np.where(~rev & ~inside, -1.0, kmax)
    return kmin.astype(int), kmax.astype(int)


def copies_within_limits(q, lower, upper, revolute, tol: float = 1e-9) -> np.ndarray:
    """Every 2π copy of configuration ``q`` (dof,) inside [lower, upper] (inclusive, ``tol``).

    Returns (m, dof), m ≥ 0 (0 when some joint has no copy inside its limits). Prismatic joints
    keep their value; free-turning revolute joints (infinite limits) are wrapped to (-π, π].
    A copy within ``tol`` outside a limit is clamped onto it.
    """
    q = np.asarray(q, dtype=float)
    kmin, kmax = _copy_range(q, lower, upper, revolute, tol)
    if np.any(kmax < kmin):
        return np.zeros((0, q.shape[0]))
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    free = np.asarray(revolute, dtype=bool) & ~(np.isfinite(lo) & np.isfinite(hi))
    base = np.where(free, wrap_to_pi(q), q)
    if np.all(kmin == kmax):
        return np.clip(base + TWO_PI * kmin, lo, hi)[None]
    options = [np.clip(base[i] + TWO_PI * np.arange(kmin[i], kmax[i] + 1), lo[i], hi[i]) for i in range(q.shape[0])]
    grids = np.meshgrid(*options, indexing="ij")
    return np.stack([g.reshape(-1) for g in grids], axis=1)
