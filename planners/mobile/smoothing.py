"""Smooth a geometric path into a unicycle trajectory with casadi (direct multiple shooting, Ipopt).

States (x, y, θ), controls (v, ω) piecewise constant over N intervals of a free duration T. The
unicycle model ``x' = v cos θ, y' = v sin θ`` (RK4 per interval) makes the nonholonomic constraint
``ẋ sin θ − ẏ cos θ = 0`` hold by construction; ``0 ≤ v ≤ v_max`` and ``|ω| ≤ κ_max v`` bound the speed
and the curvature. Clearance: knot k must stay within ``c_k`` of the reference point r_k, where
``c_k = clearance(r_k) − robot radius − margin``, so every knot keeps the robot's disc off the obstacles.
Objective: ``T + w_ω Σ Δω² + w_ref Σ |p_k − r_k|²``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .paths import path_length, wrap_angle
from .world import PolygonWorld


@dataclass
class SmoothTrajectory:
    """Knot times (N+1,) s, states (N+1, 3), controls (N, 2) (v m/s, ω rad/s), and a dense SE2 path."""

    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    dense: np.ndarray
    solver_status: str

    @property
    def max_speed(self) -> float:
        return float(np.max(np.abs(self.controls[:, 0])))

    @property
    def max_curvature(self) -> float:
        v, w = self.controls[:, 0], self.controls[:, 1]
        return float(np.max(np.abs(w) / np.maximum(np.abs(v), 1e-9)))


def resample(xy: np.ndarray, n: int) -> np.ndarray:
    """(n, 2) points equally spaced by arc length along a polyline."""
    xy = np.asarray(xy, float)[:, :2]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    u = np.linspace(0, s[-1], n)
    return np.column_stack([np.interp(u, s, xy[:, 0]), np.interp(u, s, xy[:, 1])])


def _rk4_step(x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    def f(s):
        return np.array([u[0] * math.cos(s[2]), u[0] * math.sin(s[2]), u[1]])

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def smooth_path(world: PolygonWorld, ref_xy: np.ndarray, start: np.ndarray, goal: np.ndarray, *,
                robot_radius: float, margin: float = 0.02, v_max: float = 0.5, kappa_max: float = 2.0,
                n_intervals: int = 60, w_omega: float = 0.1, w_ref: float = 0.1, dense_substeps: int = 10
                ) -> SmoothTrajectory:
    """Solve the smoothing NLP; raises ``RuntimeError`` with Ipopt's status when it fails."""
    import casadi as ca

    N = int(n_intervals)
    ref = resample(ref_xy, N + 1)
    corridor = np.maximum(world.clearance(ref) - robot_radius - margin, 0.0)
    L = max(path_length(ref), 1e-3)
    opti = ca.Opti()
    X = opti.variable(3, N + 1)
    U = opti.variable(2, N)
    T = opti.variable()
    h = T / N

    def f(x, u):
        return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])

    for k in range(N):
        x, u = X[:, k], U[:, k]
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        opti.subject_to(X[:, k + 1] == x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
        opti.subject_to(opti.bounded(0.0, U[0, k], v_max))
        opti.subject_to(opti.bounded(-kappa_max * U[0, k], U[1, k], kappa_max * U[0, k]))
        opti.subject_to(ca.sumsqr(X[:2, k] - ref[k]) <= corridor[k] ** 2)
    s, g = np.asarray(start, float), np.asarray(goal, float)
    opti.subject_to(X[:, 0] == s)
    opti.subject_to(X[:2, N] == g[:2])
    # the final heading is free to wind; only its angle modulo 2π matters
    opti.subject_to(ca.cos(X[2, N]) == math.cos(g[2]))
    opti.subject_to(ca.sin(X[2, N]) == math.sin(g[2]))
    opti.subject_to(opti.bounded(1e-2, T, 1e3))
    dw = U[1, 1:] - U[1, :-1]
    opti.minimize(T + w_omega * ca.sumsqr(dw) + w_ref * ca.sumsqr(X[:2, :] - ref.T))
    # initial guess: the reference with unwrapped tangent headings, driven at 70 % of v_max
    tang = np.arctan2(np.gradient(ref[:, 1]), np.gradient(ref[:, 0]))
    tang[0] = s[2]
    tang = np.unwrap(tang)
    T0 = L / (0.7 * v_max)
    opti.set_initial(X, np.vstack([ref.T, tang]))
    opti.set_initial(U, np.vstack([np.full(N, 0.7 * v_max), np.diff(tang) / (T0 / N)]))
    opti.set_initial(T, T0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_iter": 500})
    try:
        sol = opti.solve()
    except RuntimeError as e:
        raise RuntimeError(f"casadi/Ipopt smoothing failed: {opti.stats().get('return_status', e)}") from None
    Xv, Uv, Tv = np.asarray(sol.value(X)), np.asarray(sol.value(U)).reshape(2, N), float(sol.value(T))
    hk = Tv / N
    dense = [Xv[:, 0]]
    for k in range(N):
        x = dense[-1] if k == 0 else Xv[:, k]
        for _ in range(dense_substeps):
            x = _rk4_step(x, Uv[:, k], hk / dense_substeps)
            dense.append(x)
    dense = np.array(dense)
    dense[:, 2] = wrap_angle(dense[:, 2])
    return SmoothTrajectory(np.linspace(0, Tv, N + 1), Xv.T, Uv.T, dense, opti.stats()["return_status"])
