"""Minimum-jerk (or minimum-snap) motion through via points as an OSQP quadratic programme.

Each segment k is a degree-``degree`` polynomial in normalized time s = (t - t_k)/T_k,
with segment durations T_k = λ τ_k (τ from the per-segment rest-to-rest time-optimal
durations). In these coordinates every matrix is independent of λ and of the joint:

- cost Σ_k τ_k^(1-2r) ∫₀¹ (d^r q_k/ds^r)² ds (r = 3 jerk, 4 snap; λ only scales it),
- equalities: positions at both ends of every segment, rest (q̇ = q̈ = 0) at both ends,
  continuity of q̇, q̈, q⃛ at the vias (scaled by τ),
- inequalities on a dense grid of each segment: |q'| <= vmax λ τ_k, |q''| <= amax (λτ_k)²,
  |q'''| <= jmax (λτ_k)³, and the position limits,

so one OSQP problem is built once and only its bounds are updated, per joint and per λ.
The outer search bisects on λ for the shortest feasible timing. The equality constraints
are then enforced exactly (least-norm correction of the OSQP solution) and the trajectory is
slowed uniformly just enough that no limit is broken between the grid points.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np

from ...robots.limits import JointLimits
from .piecewise import PiecewisePolynomial, TrajectoryError


@dataclass
class MinJerkResult:
    """Trajectory and via times (s), the time scale λ, the repair factor and the QP effort."""

    trajectory: PiecewisePolynomial
    via_times: np.ndarray
    time_scale: float
    repair_scale: float
    qp_solves: int
    cost: float


def _deriv_row(degree: int, order: int, s: float) -> np.ndarray:
    """Row vector r with r @ c = d^order/ds^order Σ c_m s^m at s."""
    row = np.zeros(degree + 1)
    for m in range(order, degree + 1):
        row[m] = factorial(m) / factorial(m - order) * s ** (m - order)
    return row


def _cost_block(degree: int, r: int) -> np.ndarray:
    """H with c^T H c = ∫₀¹ (d^r/ds^r Σ c_m s^m)² ds."""
    H = np.zeros((degree + 1, degree + 1))
    for i in range(r, degree + 1):
        for j in range(r, degree + 1):
            fi = factorial(i) / factorial(i - r)
            fj = factorial(j) / factorial(j - r)
            H[i, j] = fi * fj / (i + j - 2 * r + 1)
    return H


def _bernstein_to_monomial(degree: int) -> np.ndarray:
    """M with monomial coefficients c = M b for Bernstein control points b on [0, 1]."""
    from math import comb

    n = degree
    M = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for m in range(i, n + 1):
            M[m, i] = comb(n, i) * comb(n - i, m - i) * (-1.0) ** (m - i)
    return M


class MinJerkQP:
    """The QP for fixed waypoint count, relative durations τ (K,) and grid; bounds updated per solve."""

    def __init__(
        self,
        tau: np.ndarray,
        *,
        degree: int = 7,
        cost_order: int = 3,
        grid: int = 20,
        with_position_rows: bool = False,
    ) -> None:
        import osqp
        import scipy.sparse as sp

        if degree < 5:
            raise TrajectoryError("degree must be >= 5 (rest at both ends plus C3 continuity)")
        self.tau = np.asarray(tau, dtype=float)
        K = self.tau.shape[0]
        D = degree
        self.K, self.D, self.grid = K, D, grid
        nv = K * (D + 1)
        self.nv = nv
        # Cost.
        H = _cost_block(D, cost_order)
        P = sp.block_diag([H * self.tau[k] ** (1 - 2 * cost_order) for k in range(K)], format="csc")
        P = P + sp.identity(nv, format="csc") * 1e-12  # keeps the KKT system regular
        self._P = P
        # Equalities.
        rows, kinds = [], []

        def block(k: int, vec: np.ndarray) -> np.ndarray:
            r = np.zeros(nv)
            r[k * (D + 1) : (k + 1) * (D + 1)] = vec
            return r

        for k in range(K):
            rows.append(block(k, _deriv_row(D, 0, 0.0)))
            kinds.append(("pos", k))
            rows.append(block(k, _deriv_row(D, 0, 1.0)))
            kinds.append(("pos", k + 1))
        for order in (1, 2):
            rows.append(block(0, _deriv_row(D, order, 0.0)))
            kinds.append(("zero", 0))
            rows.append(block(K - 1, _deriv_row(D, order, 1.0)))
            kinds.append(("zero", 0))
        for k in range(K - 1):
            for order in (1, 2, 3):
                rows.append(
                    block(k, _deriv_row(D, order, 1.0) / self.tau[k] ** order)
                    - block(k + 1, _deriv_row(D, order, 0.0) / self.tau[k + 1] ** order)
                )
                kinds.append(("zero", 0))
        self.A_eq = np.array(rows)
        self.eq_kinds = kinds
        # Inequalities on the grid (interior points of every segment plus the ends).
        s = np.linspace(0.0, 1.0, grid)
        ineq, self.ineq_meta = [], []
        orders = (0, 1, 2, 3) if with_position_rows else (1, 2, 3)
        for k in range(K):
            for order in orders:
                for sg in s:
                    ineq.append(block(k, _deriv_row(D, order, sg)))
                    self.ineq_meta.append((k, order))
        self.A_in = np.array(ineq)
        self.meta_k = np.array([m[0] for m in self.ineq_meta])
        self.meta_order = np.array([m[1] for m in self.ineq_meta])
        # Variables are Bernstein control points (well conditioned on [0, 1]); c = B x.
        Bm = _bernstein_to_monomial(D)
        self.B = np.kron(np.eye(K), Bm)
        P = sp.csc_matrix(self.B.T @ P.toarray() @ self.B)
        self._P = P
        self.A_eq = self.A_eq @ self.B
        A_in = self.A_in @ self.B
        # Unit-norm rows (bounds divided alike) keep OSQP's iterations few.
        self.row_scale = 1.0 / np.linalg.norm(A_in, axis=1)
        self.A_in = A_in * self.row_scale[:, None]
        A = sp.csc_matrix(np.vstack([self.A_eq, self.A_in]))
        self.n_eq = self.A_eq.shape[0]
        self._solver = osqp.OSQP()
        l0 = np.full(A.shape[0], -1.0)
        u0 = np.full(A.shape[0], 1.0)
        self._solver.setup(
            P,
            np.zeros(nv),
            A,
            l0,
            u0,
            verbose=False,
            eps_abs=1e-6,
            eps_rel=1e-6,
            max_iter=4000,
            polishing=True,
            eps_prim_inf=1e-5,
        )
        # Least-norm projection onto the equality constraints (applied after OSQP).
        self._eq_pinv = np.linalg.pinv(self.A_eq)
        self.solves = 0

    def _bounds(
        self, w: np.ndarray, lam: float, vmax: float, amax: float, jmax: float, qlo: float, qhi: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        beq = np.zeros(self.n_eq)
        for i, (kind, idx) in enumerate(self.eq_kinds):
            if kind == "pos":
                beq[i] = w[idx]
        Tk = lam * self.tau[self.meta_k]
        big = 1e20
        ub = np.select(
            [self.meta_order == 0, self.meta_order == 1, self.meta_order == 2, self.meta_order == 3],
            [np.full_like(Tk, qhi if np.isfinite(qhi) else big), vmax * Tk, amax * Tk**2, jmax * Tk**3],
        )
        lb = np.select([self.meta_order == 0], [np.full_like(Tk, qlo if np.isfinite(qlo) else -big)], -ub)
        ub = np.minimum(ub * self.row_scale, big)
        lb = np.maximum(lb * self.row_scale, -big)
        return beq, np.concatenate([beq, lb]), np.concatenate([beq, ub])

    def solve_joint(
        self,
        w: np.ndarray,
        lam: float,
        vmax: float,
        amax: float,
        jmax: float,
        qlo: float = -np.inf,
        qhi: float = np.inf,
    ) -> tuple[np.ndarray | None, float]:
        """Coefficients (K, D+1) in s for one joint's waypoints ``w`` (K+1,), or None if infeasible."""
        beq, lo, hi = self._bounds(w, lam, vmax, amax, jmax, qlo, qhi)
        self._solver.update(l=lo, u=hi)
        res = self._solver.solve(raise_error=False)
        self.solves += 1
        if res.info.status not in ("solved", "solved inaccurate"):
            return None, np.inf
        x = res.x
        x = x + self._eq_pinv @ (beq - self.A_eq @ x)
        return (self.B @ x).reshape(self.K, self.D + 1), float(res.info.obj_val)


def _unconstrained(qp: MinJerkQP, W: np.ndarray) -> list[np.ndarray]:
    """Equality-constrained minimum of the cost per joint (KKT solve), coefficients (K, D+1) each."""
    P = qp._P.toarray()
    A = qp.A_eq
    n_eq = A.shape[0]
    kkt = np.block([[P, A.T], [A, np.zeros((n_eq, n_eq))]])
    out = []
    for j in range(W.shape[1]):
        beq = np.array([W[idx, j] if kind == "pos" else 0.0 for kind, idx in qp.eq_kinds])
        x = np.linalg.lstsq(kkt, np.concatenate([np.zeros(qp.nv), beq]), rcond=None)[0][: qp.nv]
        x = x + qp._eq_pinv @ (beq - A @ x)
        out.append((qp.B @ x).reshape(qp.K, qp.D + 1))
    return out


def _base_durations(W: np.ndarray, limits: JointLimits) -> np.ndarray:
    from .lspb import trapezoid_min_time

    d = np.abs(np.diff(W, axis=0))
    T = np.max(trapezoid_min_time(d, limits.velocity[None, :], limits.acceleration[None, :]), axis=1)
    return np.maximum(T, 1e-3)


def _assemble(coeffs: list[np.ndarray], T: np.ndarray) -> PiecewisePolynomial:
    K, D1 = coeffs[0].shape
    m = np.arange(D1)
    C = np.stack(coeffs, axis=2) / T[:, None, None] ** m[None, :, None]  # (K, D+1, dof) in t
    return PiecewisePolynomial(np.concatenate([[0.0], np.cumsum(T)]), C)


def min_jerk_through_vias(
    waypoints,
    limits: JointLimits,
    *,
    duration: float | None = None,
    degree: int = 7,
    cost_order: int = 3,
    grid: int = 20,
    bisection_steps: int = 8,
    durations=None,
) -> MinJerkResult:
    """Minimum-jerk (``cost_order`` 3) or minimum-snap (4) motion through ``waypoints`` (M, dof).

    ``duration`` (s): the total time; ``None`` searches the shortest λ at which every joint's
    QP is feasible (bisection, ``bisection_steps``). ``durations`` (M-1,) sets the relative
    segment times (default: per-segment time-optimal trapezoid times). Velocity and
    acceleration limits must be finite; jerk may be infinite.
    """
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[0] < 2 or W.shape[1] != limits.dof:
        raise TrajectoryError(f"waypoints must be (M>=2, {limits.dof}), got shape {W.shape}")
    if not (np.all(np.isfinite(limits.velocity)) and np.all(np.isfinite(limits.acceleration))):
        raise TrajectoryError("minimum-jerk timing needs finite velocity and acceleration limits")
    tau = _base_durations(W, limits) if durations is None else np.asarray(durations, dtype=float)
    if tau.shape != (W.shape[0] - 1,) or np.any(~(tau > 0)):
        raise TrajectoryError("durations must be M-1 positive numbers")
    tau = tau / tau.sum()
    pos_rows = bool(np.any(np.isfinite(limits.lower)) or np.any(np.isfinite(limits.upper)))
    qp = MinJerkQP(tau, degree=degree, cost_order=cost_order, grid=grid, with_position_rows=pos_rows)
    n = W.shape[1]
    jerk = np.where(np.isfinite(limits.jerk), limits.jerk, 1e12)

    joint_order = list(range(n))

    def solve_all(lam: float) -> tuple[list[np.ndarray] | None, float]:
        out: dict[int, np.ndarray] = {}
        cost = 0.0
        for j in list(joint_order):
            c, obj = qp.solve_joint(
                W[:, j],
                lam,
                limits.velocity[j],
                limits.acceleration[j],
                jerk[j],
                limits.lower[j],
                limits.upper[j],
            )
            if c is None:
                # Try the joint that failed first next time: infeasible solves are the slow ones.
                joint_order.remove(j)
                joint_order.insert(0, j)
                return None, np.inf
            out[j] = c
            cost += obj
        return [out[j] for j in range(n)], cost

    if duration is not None:
        if not duration > 0:
            raise TrajectoryError(f"duration must be > 0 s, got {duration}")
        lam = float(duration)
        sol, cost = solve_all(lam)
        if sol is None:
            raise TrajectoryError(
                f"no minimum-jerk trajectory within the limits in {duration} s "
                f"(QP infeasible); allow more time"
            )
    else:
        # Without the grid inequalities the optimal shape does not depend on λ (the cost only
        # scales), so the unconstrained optimum slowed to meet the limits exactly is feasible:
        # that λ bounds the search from above. Bisect below it for the shortest feasible λ.
        free = _unconstrained(qp, W)
        probe = _assemble(free, tau)
        ratios = [1e-9]
        for order, lim in ((1, limits.velocity), (2, limits.acceleration), (3, limits.jerk)):
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.where(np.isfinite(lim), probe.max_abs(order)[0] / lim, 0.0)
            ratios.append(float(np.max(r)) ** (1.0 / order))
        hi_lam = max(ratios) * 1.001
        sol, cost = solve_all(hi_lam)
        grow = 0
        while sol is None:
            hi_lam *= 1.2
            grow += 1
            if grow > 20:
                raise TrajectoryError("minimum-jerk QP infeasible even when slowed 40x")
            sol, cost = solve_all(hi_lam)
        lo_lam = 0.5 * hi_lam
        best = (hi_lam, sol, cost)
        for _ in range(bisection_steps):
            mid = 0.5 * (lo_lam + hi_lam)
            s_mid, c_mid = solve_all(mid)
            if s_mid is None:
                lo_lam = mid
            else:
                hi_lam = mid
                best = (mid, s_mid, c_mid)
        lam, sol, cost = best
    T = lam * tau
    traj = _assemble(sol, T)
    # The grid bounds hold at grid points only: slow down uniformly so they hold everywhere.
    need = [1.0]
    for order, lim, root in ((1, limits.velocity, 1), (2, limits.acceleration, 2), (3, limits.jerk, 3)):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(lim), traj.max_abs(order)[0] / lim, 0.0)
        need.append(float(np.max(r)) ** (1.0 / root) * (1.0 + 1e-9))
    repair = max(need)
    if repair > 1.0:
        traj = traj.time_scaled(repair)
        T = T * repair
    return MinJerkResult(
        trajectory=traj,
        via_times=np.concatenate([[0.0], np.cumsum(T)]),
        time_scale=lam,
        repair_scale=repair,
        qp_solves=qp.solves,
        cost=cost,
    )
