"""Joint-space differences and 2π copies of revolute angles.

A revolute joint without finite limits turns freely, so its displacement is the wrapped
difference in (-π, π]. A limited joint cannot pass through its stop, so its displacement is the
plain difference of the two values, and every angle that is a 2π copy of a solution and lies
inside the limits is a distinct configuration.
"""

from __future__ import annotations

from itertools import product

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


def copies_within_limits(q, lower, upper, revolute, tol: float = 1e-9) -> np.ndarray:
    """Every 2π copy of configuration ``q`` (dof,) inside [lower, upper] (inclusive, ``tol``).

    Returns (m, dof), m ≥ 0 (0 when some joint has no copy inside its limits). Prismatic joints
    and joints with infinite limits keep their value (wrapped to (-π, π] when revolute).
    """
    q = np.asarray(q, dtype=float)
    options = []
    for i, v in enumerate(q):
        lo, hi = lower[i], upper[i]
        if not revolute[i]:
            options.append([v] if lo - tol <= v <= hi + tol else [])
            continue
        if not (np.isfinite(lo) and np.isfinite(hi)):
            options.append([float(wrap_to_pi(v))])
            continue
        kmin = int(np.ceil((lo - tol - v) / TWO_PI))
        kmax = int(np.floor((hi + tol - v) / TWO_PI))
        vals = [min(max(v + k * TWO_PI, lo), hi) for k in range(kmin, kmax + 1)]
        options.append(vals)
    if any(len(o) == 0 for o in options):
        return np.zeros((0, q.shape[0]))
    return np.array(list(product(*options)), dtype=float).reshape(-1, q.shape[0])
