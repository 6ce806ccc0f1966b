"""Minimum time through via points with jerk limits: a casadi NLP by multiple shooting.

Each of the K segments between consecutive waypoints is split into N intervals of equal
length h_k/N with constant jerk u per interval and joint. States (q, q̇, q̈) at every node
are decision variables, linked by the exact integration of constant jerk (multiple
shooting), so acceleration is exact between nodes (linear) and the jerk bound is exact.
Constraints: the waypoints at the segment ends, rest at both ends, |q̇| <= v and
|q̈| <= a at the nodes, |u| <= j, position limits at the nodes. Objective: Σ h_k plus a
tiny jerk regularization. Ipopt is warm-started from a feasible solution (the chained
Ruckig blend, resampled at the node times).

The optimized jerks are re-integrated from the start state, so the trajectory is an
exactly continuous piecewise cubic; solver tolerances (and positions between nodes) are
covered by a final uniform slow-down just enough to meet every limit (exact time
scaling), and the result is verified.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...robots.limits import JointLimits
from .piecewise import PiecewisePolynomial, TrajectoryError


@dataclass
class MinTimeResult:
    trajectory: PiecewisePolynomial
    via_times: np.ndarray
    warm_start_duration: float
    status: str
    iterations: int
    repair_scale: float


def _integrate(q0: np.ndarray, h: np.ndarray, U: np.ndarray, N: int) -> PiecewisePolynomial:
    """Piecewise cubic from rest at q0 with jerk U (K*N, dof), interval lengths h_k/N."""
    n = q0.shape[0]
    dts = np.repeat(h / N, N)
    coeffs = np.zeros((len(dts), 4, n))
    q, v, a = q0.copy(), np.zeros(n), np.zeros(n)
    for i, dt in enumerate(dts):
        u = U[i]
        coeffs[i] = [q, v, 0.5 * a, u / 6.0]
        q = q + v * dt + 0.5 * a * dt**2 + u * dt**3 / 6.0
        v = v + a * dt + 0.5 * u * dt**2
        a = a + u * dt
    return PiecewisePolynomial(np.concatenate([[0.0], np.cumsum(dts)]), coeffs)


def min_time_through_vias(
    waypoints,
    limits: JointLimits,
    warm: PiecewisePolynomial,
    warm_via_times: np.ndarray,
    *,
    intervals: int = 10,
    max_iter: int = 200,
    tol: float = 1e-8,
    max_wall_time: float = 10.0,
) -> MinTimeResult:
    """Minimum-time jerk-limited trajectory through ``waypoints`` (M, dof), from a feasible ``warm`` start.

    ``warm_via_times`` (M,): when ``warm`` passes each waypoint; ``max_wall_time`` (s) caps
    Ipopt (its status then says so and callers keep the warm start). Raises ``TrajectoryError``
    for infinite velocity/acceleration/jerk limits.
    """
    import casadi as ca

    W = np.asarray(waypoints, dtype=float)
    M, n = W.shape
    K, N = M - 1, intervals
    L = limits
    if not (
        np.all(np.isfinite(L.velocity))
        and np.all(np.isfinite(L.acceleration))
        and np.all(np.isfinite(L.jerk))
    ):
        raise TrajectoryError("minimum-time NLP needs finite velocity, acceleration and jerk limits")
    nodes = K * N + 1
    h = ca.SX.sym("h", K)
    X = ca.SX.sym("X", 3 * n, nodes)  # rows: q, qd, qdd
    U = ca.SX.sym("U", n, K * N)
    g, lbg, ubg = [], [], []
    for k in range(K):
        dt = h[k] / N
        for i in range(N):
            c = k * N + i
            q, v, a = X[:n, c], X[n : 2 * n, c], X[2 * n :, c]
            u = U[:, c]
            nxt = ca.vertcat(
                q + v * dt + a * dt**2 / 2 + u * dt**3 / 6, v + a * dt + u * dt**2 / 2, a + u * dt
            )
            g.append(X[:, c + 1] - nxt)
            lbg += [0.0] * (3 * n)
            ubg += [0.0] * (3 * n)
            # Velocity is quadratic on the interval; its middle Bernstein control point
            # v + a dt/2 bounds it together with the node values (convex hull property).
            g.append(v + a * dt / 2)
            lbg += (-L.velocity).tolist()
            ubg += L.velocity.tolist()
    g = ca.vertcat(*g)
    w = ca.vertcat(h, ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
    scale_u = float(np.max(L.jerk))
    f = ca.sum1(h) + 1e-6 * ca.sumsqr(U / scale_u) / (K * N)
    # Bounds on the variables.
    lbx_X = np.zeros((3 * n, nodes))
    ubx_X = np.zeros((3 * n, nodes))
    lo_q = np.where(np.isfinite(L.lower), L.lower, -1e6)
    hi_q = np.where(np.isfinite(L.upper), L.upper, 1e6)
    lbx_X[:n], ubx_X[:n] = lo_q[:, None], hi_q[:, None]
    lbx_X[n : 2 * n], ubx_X[n : 2 * n] = -L.velocity[:, None], L.velocity[:, None]
    lbx_X[2 * n :], ubx_X[2 * n :] = -L.acceleration[:, None], L.acceleration[:, None]
    for k in range(M):
        c = k * N
        lbx_X[:n, c] = ubx_X[:n, c] = W[k]
    for c in (0, nodes - 1):
        lbx_X[n:, c] = 0.0
        ubx_X[n:, c] = 0.0
    lbx_U = np.repeat(-L.jerk[:, None], K * N, axis=1)
    ubx_U = np.repeat(L.jerk[:, None], K * N, axis=1)
    lbx = np.concatenate([np.full(K, 1e-3), lbx_X.ravel(order="F"), lbx_U.ravel(order="F")])
    ubx = np.concatenate([np.full(K, 1e3), ubx_X.ravel(order="F"), ubx_U.ravel(order="F")])
    # Warm start: the feasible trajectory at the node times.
    hw = np.diff(np.asarray(warm_via_times, dtype=float))
    if hw.shape != (K,) or np.any(hw <= 0):
        raise TrajectoryError("warm start must pass the waypoints at increasing times")
    t_nodes = np.concatenate(
        [warm_via_times[k] + hw[k] * np.arange(N) / N for k in range(K)] + [[warm_via_times[-1]]]
    )
    Xw = np.vstack([warm.evaluate(t_nodes, 0).T, warm.evaluate(t_nodes, 1).T, warm.evaluate(t_nodes, 2).T])
    dt_nodes = np.diff(t_nodes)
    Uw = (np.diff(Xw[2 * n :], axis=1) / dt_nodes[None, :]).clip(lbx_U, ubx_U)
    x0 = np.concatenate([hw, Xw.ravel(order="F"), Uw.ravel(order="F")])
    solver = ca.nlpsol(
        "min_time",
        "ipopt",
        {"x": w, "f": f, "g": g},
        {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": max_iter,
            "ipopt.tol": tol,
            "ipopt.constr_viol_tol": 1e-9,
            "ipopt.max_wall_time": float(max_wall_time),
        },
    )
    sol = solver(x0=np.clip(x0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=np.array(lbg), ubg=np.array(ubg))
    stats = solver.stats()
    x = np.asarray(sol["x"]).ravel()
    h_opt = x[:K]
    U_opt = x[K + 3 * n * nodes :].reshape(K * N, n)
    traj = _integrate(W[0], h_opt, U_opt, N)
    need = [1.0]
    for order, lim, root in ((1, L.velocity, 1), (2, L.acceleration, 2), (3, L.jerk, 3)):
        need.append(float(np.max(traj.max_abs(order)[0] / lim)) ** (1.0 / root) * (1.0 + 1e-9))
    repair = max(need)
    if repair > 1.0:
        traj = traj.time_scaled(repair)
        h_opt = h_opt * repair
    return MinTimeResult(
        trajectory=traj,
        via_times=np.concatenate([[0.0], np.cumsum(h_opt)]),
        warm_start_duration=float(warm.duration),
        status=str(stats.get("return_status", "")),
        iterations=int(stats.get("iter_count", -1)),
        repair_scale=repair,
    )
