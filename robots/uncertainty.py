"""First-order error propagation: ``C_Y = F_X C_X F_Xᵀ`` (Siegwart & Nourbakhsh §4.1.3, eq. 4.20).

For ``Y = f(X)`` with X of covariance ``C_X`` (n, n), the linearised output covariance is
``C_Y = F_X C_X F_Xᵀ`` with ``F_X = ∂f/∂X`` (m, n) at the mean. The Jacobian is supplied by the caller or
computed exactly (automatic differentiation, not finite differences) by casadi from a function written
with operations casadi can trace. Odometry covariance (``mobile.propagate_odometry``) is one use;
``polar_to_cartesian`` (a range sensor's (r, θ) return to a point) is another.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


class PropagationInputError(ValueError):
    """Shapes that do not fit, or a covariance that is not symmetric positive semi-definite."""


@dataclass(frozen=True)
class Propagated:
    """``mean`` (m,) = f(x), ``cov`` (m, m) = F C_X Fᵀ, ``jacobian`` F (m, n) at x."""

    mean: np.ndarray
    cov: np.ndarray
    jacobian: np.ndarray


def _check_cov(cov: np.ndarray, n: int, label: str = "cov_x") -> np.ndarray:
    c = np.asarray(cov, dtype=float)
    if c.shape != (n, n):
        raise PropagationInputError(f"{label}: expected an ({n}, {n}) covariance, got shape {c.shape}")
    if not np.allclose(c, c.T, rtol=1e-9, atol=1e-12):
        raise PropagationInputError(f"{label}: a covariance must be symmetric")
    if n and float(np.linalg.eigvalsh(0.5 * (c + c.T))[0]) < -1e-12 * max(1.0, float(np.abs(c).max())):
        raise PropagationInputError(f"{label}: a covariance must be positive semi-definite")
    return c


def propagate_covariance(jacobian: np.ndarray, cov_x: np.ndarray) -> np.ndarray:
    """``F C_X Fᵀ`` (m, m) for a Jacobian F (m, n) and an input covariance C_X (n, n)."""
    F = np.atleast_2d(np.asarray(jacobian, dtype=float))
    c = _check_cov(cov_x, F.shape[1])
    out = F @ c @ F.T
    return 0.5 * (out + out.T)  # exactly symmetric despite round-off


def casadi_jacobian(fn: Callable, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(f(x) (m,), ∂f/∂x (m, n)) by casadi's automatic differentiation.

    ``fn`` takes a casadi ``SX`` column of n symbols and returns an expression (or a list of
    expressions) built with casadi operations (``casadi.cos``, arithmetic, ...).
    """
    import casadi as ca

    x = np.asarray(x, dtype=float).reshape(-1)
    sym = ca.SX.sym("x", x.size)
    out = fn(sym)
    expr = ca.vertcat(*out) if isinstance(out, list | tuple) else out
    f = ca.Function("f", [sym], [expr, ca.jacobian(expr, sym)])
    y, J = f(x)
    return np.asarray(y, dtype=float).reshape(-1), np.asarray(J, dtype=float).reshape(expr.numel(), x.size)


def propagate(fn: Callable, x: np.ndarray, cov_x: np.ndarray, jacobian: np.ndarray | None = None
              ) -> Propagated:
    """Mean and covariance of ``fn(X)`` to first order about ``x`` (n,) with covariance ``cov_x`` (n, n).

    Without ``jacobian`` (m, n), ``fn`` must be casadi-traceable (see ``casadi_jacobian``); with it,
    ``fn`` is evaluated on the numpy vector ``x`` and may use anything.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    if jacobian is None:
        y, F = casadi_jacobian(fn, x)
    else:
        F = np.atleast_2d(np.asarray(jacobian, dtype=float))
        y = np.asarray(fn(x), dtype=float).reshape(-1)
        if F.shape != (y.size, x.size):
            raise PropagationInputError(f"jacobian: expected shape ({y.size}, {x.size}) for f: R^{x.size} -> "
                                        f"R^{y.size}, got {F.shape}")
    return Propagated(mean=y, cov=propagate_covariance(F, cov_x), jacobian=F)


def polar_to_cartesian(z):
    """A range sensor's return z = (r m, θ rad) in the sensor frame as a point (x, y) = r (cos θ, sin θ) m.

    Works on numpy arrays (..., 2) and on casadi symbols (then returns a casadi column).
    """
    if isinstance(z, np.ndarray) or isinstance(z, list | tuple):
        z = np.asarray(z, dtype=float)
        return np.stack([z[..., 0] * np.cos(z[..., 1]), z[..., 0] * np.sin(z[..., 1])], axis=-1)
    import casadi as ca

    return ca.vertcat(z[0] * ca.cos(z[1]), z[0] * ca.sin(z[1]))


__all__ = [
    "Propagated",
    "PropagationInputError",
    "casadi_jacobian",
    "polar_to_cartesian",
    "propagate",
    "propagate_covariance",
]
