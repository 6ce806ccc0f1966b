"""Joint limits of a serial arm: position, velocity, acceleration and jerk bounds."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _as_vector(values, n: int, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected {n} values, got {arr.shape[0]}")
    return arr


@dataclass(frozen=True)
class JointLimits:
    """Bounds for an n-joint arm. All arrays have shape (n,).

    Units: rad (revolute) or m (prismatic) for ``lower``/``upper``, and per second,
    per second squared, per second cubed for ``velocity``, ``acceleration``, ``jerk``.
    A missing bound is ``inf``. ``source`` cites where the numbers come from.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    source: str = ""
    # The tolerance of the inclusive position check: MBM goals sit exactly on a limit.
    tol: float = field(default=1e-9)

    @staticmethod
    def make(lower, upper, velocity=None, acceleration=None, jerk=None, source: str = "") -> JointLimits:
        lo = np.asarray(lower, dtype=float).reshape(-1)
        n = lo.shape[0]
        inf = np.full(n, np.inf)
        return JointLimits(
            lower=lo,
            upper=_as_vector(upper, n, "upper"),
            velocity=inf.copy() if velocity is None else _as_vector(velocity, n, "velocity"),
            acceleration=inf.copy() if acceleration is None else _as_vector(acceleration, n, "acceleration"),
            jerk=inf.copy() if jerk is None else _as_vector(jerk, n, "jerk"),
            source=source,
        )

    @property
    def dof(self) -> int:
        return int(self.lower.shape[0])

    @property
    def middle(self) -> np.ndarray:
        """Mid-range configuration, shape (n,); 0 where a bound is infinite."""
        mid = 0.5 * (self.lower + self.upper)
        return np.where(np.isfinite(mid), mid, 0.0)

    def within(self, q) -> np.ndarray | bool:
        """Inclusive position check. ``q`` is (n,) -> bool, or (N, n) -> (N,) bool array."""
        q = np.asarray(q, dtype=float)
        ok = (q >= self.lower - self.tol) & (q <= self.upper + self.tol)
        return bool(ok.all()) if q.ndim == 1 else ok.all(axis=-1)

    def violations(self, q) -> list[tuple[int, float, float, float]]:
        """(joint index, value, lower, upper) for every joint of ``q`` (n,) outside its limits."""
        q = np.asarray(q, dtype=float).reshape(-1)
        out = []
        for i, v in enumerate(q):
            if v < self.lower[i] - self.tol or v > self.upper[i] + self.tol:
                out.append((i, float(v), float(self.lower[i]), float(self.upper[i])))
        return out

    def sample(self, rng: np.random.Generator, n: int, fallback_span: float = np.pi) -> np.ndarray:
        """``n`` uniform samples (n, dof) inside the position limits (±fallback_span where unbounded)."""
        lo = np.where(np.isfinite(self.lower), self.lower, -fallback_span)
        hi = np.where(np.isfinite(self.upper), self.upper, fallback_span)
        return rng.uniform(lo, hi, size=(n, self.dof))
