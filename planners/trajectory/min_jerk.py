"""Minimum-jerk (or minimum-snap) motion through via points: exact feasibility, a QP for the shape.

Each segment k is a degree-``degree`` polynomial in normalized time s = (t - t_k)/T_k,
with segment durations T_k = λ τ_k (τ from the per-segment rest-to-rest time-optimal
durations, normalised to Σ τ = 1, so λ is the total time in s). In these coordinates every
matrix is independent of λ and of the joint; the variables are Bernstein control points
(unit-size, well conditioned on [0, 1]):

- cost Σ_k τ_k^(1-2r) ∫₀¹ (d^r q_k/ds^r)² ds (r = 3 jerk, 4 snap; λ only scales it),
- equalities: positions at both ends of every segment, rest (q̇ = q̈ = 0) at both ends,
  continuity of q̇, q̈, q⃛ at the vias (scaled by τ),
- inequalities on a ``grid`` of points per segment (rows scaled to unit norm):
  |q'| <= vmax λ τ_k, |q''| <= amax (λτ_k)², |q'''| <= jmax (λτ_k)³, and the position limits.

**Time search.** A point feasible at λ stays feasible at every λ' > λ (the position bounds do
not move and the others only grow), so grid feasibility is monotone in λ and the shortest
time is a bisection on it. Feasibility is decided by an exact LP (scipy's HiGHS simplex, no
objective, primal feasibility tolerance 1e-9 on unit-norm rows), not by a QP solver's
iteration count: a first-order QP solver's "infeasible" near the boundary depends on
rounding, and that once moved the answer by 6 % between BLAS kernels. Joints are independent
at a given λ, so λ* = max over joints of each joint's own shortest λ; joints whose own λ is
below the current one are checked with one LP. The bisection is geometric and stops when
hi/lo - 1 <= ``time_tolerance``: the returned λ lies in [λ*, λ*(1 + time_tolerance)], where
λ* is the shortest total time at which the grid constraints are feasible (default
tolerance 1e-4, relative).

**Shape.** At the chosen λ each joint's QP (HiGHS's active-set QP through casadi, built
once, only the bounds change) gives the minimum-cost coefficients; the equality constraints are then
enforced exactly (least-norm correction) and the trajectory is slowed uniformly just enough
that no limit is broken between the grid points (``repair_scale`` >= 1). Near λ* the feasible
set is thin, so the shape (and with it ``repair_scale`` and the cost) is pinned by the
constraints; across BLAS kernels the duration agrees to well within 1e-3 relative
(``tests/test_min_jerk_blas.py`` runs four OpenBLAS core types).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb, factorial

import numpy as np

from ...robots.limits import JointLimits
from .piecewise import PiecewisePolynomial, TrajectoryError

TIME_TOLERANCE = 1e-4  # default relative tolerance of the minimal time scale λ
LP_FEASIBILITY_TOL = 1e-9  # HiGHS primal feasibility tolerance (unit-norm rows)
QP_DUAL_TOL = 1e-9  # HiGHS dual feasibility tolerance of the shape QP (unit-size cost)


@dataclass
class MinJerkResult:
    """Trajectory and via times (s), the time scale λ (s), the repair factor, the cost and the solver effort.

    ``time_scale`` is the total time before repair; ``trajectory.duration`` = time_scale ×
    repair_scale. ``cost``: Σ over joints of ½ xᵀPx (the module's cost in s-coordinates).
    ``qp_solves`` / ``lp_solves``: shape QPs / feasibility LPs.
    """

    trajectory: PiecewisePolynomial
    via_times: np.ndarray
    time_scale: float
    repair_scale: float
    qp_solves: int
    cost: float
    lp_solves: int = 0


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
    n = degree
    M = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for m in range(i, n + 1):
            M[m, i] = comb(n, i) * comb(n - i, m - i) * (-1.0) ** (m - i)
    return M


@dataclass(frozen=True)
class JointBounds:
    """One joint's limits for the QP: vmax (rad/s), amax (rad/s²), jmax (rad/s³, inf allowed), qlo, qhi (rad)."""

    vmax: float
    amax: float
    jmax: float = np.inf
    qlo: float = -np.inf
    qhi: float = np.inf


class MinJerkQP:
    """The QP for fixed waypoint count, relative durations τ (K,) and grid; bounds updated per solve.

    Variables are the Bernstein control points of every segment (K·(D+1),), in s ∈ [0, 1].
    """

    def __init__(
        self,
        tau: np.ndarray,
        *,
        degree: int = 7,
        cost_order: int = 3,
        grid: int = 20,
        with_position_rows: bool = False,
    ) -> None:
        import casadi as ca

        if degree < 5:
            raise TrajectoryError("degree must be >= 5 (rest at both ends plus C3 continuity)")
        self.tau = np.asarray(tau, dtype=float)
        K = self.tau.shape[0]
        D = degree
        self.K, self.D, self.grid = K, D, grid
        self.nv = nv = K * (D + 1)
        self.B = np.kron(np.eye(K), _bernstein_to_monomial(D))
        H = _cost_block(D, cost_order)
        P_mono = np.zeros((nv, nv))
        for k in range(K):
            sl = slice(k * (D + 1), (k + 1) * (D + 1))
            P_mono[sl, sl] = H * self.tau[k] ** (1 - 2 * cost_order)
        self.P = self.B.T @ P_mono @ self.B + 1e-12 * np.eye(nv)  # the ridge keeps the KKT system regular
        self.A_eq, self.eq_kinds = self._equality_rows()
        A_in = self._grid_rows(orders=(0, 1, 2, 3) if with_position_rows else (1, 2, 3))
        # Unit-norm rows (bounds divided alike): tolerances mean the same on every row.
        self.row_scale = 1.0 / np.linalg.norm(A_in, axis=1)
        self.A_in = A_in * self.row_scale[:, None]
        self.n_eq = self.A_eq.shape[0]
        # HiGHS's active-set QP (through casadi's conic interface): an exact optimum, found by
        # pivoting, also on the thin feasible sets just above the shortest time, where a
        # first-order solver (OSQP) stalls at its iteration cap. The cost is scaled to unit
        # size (τ^(1-2r) makes snap costs ~1e8): same minimizer, same tolerances for jerk and snap.
        self._H = self.P / np.abs(self.P).max()
        self._A = np.vstack([self.A_eq, self.A_in])
        self._solver = ca.conic("min_jerk_qp", "highs", {"h": ca.DM(self._H).sparsity(),
                                                          "a": ca.DM(self._A).sparsity()},
                                {"error_on_fail": False, "highs": {
                                    "primal_feasibility_tolerance": LP_FEASIBILITY_TOL,
                                    "dual_feasibility_tolerance": QP_DUAL_TOL, "output_flag": False}})
        self._eq_pinv = np.linalg.pinv(self.A_eq)  # least-norm projection onto the equalities
        self.solves = 0
        self.lp_solves = 0

    def _row(self, k: int, vec: np.ndarray) -> np.ndarray:
        r = np.zeros(self.nv)
        r[k * (self.D + 1) : (k + 1) * (self.D + 1)] = vec
        return r

    def _equality_rows(self) -> tuple[np.ndarray, list[tuple[str, int]]]:
        """Rows on Bernstein points and their kinds: ("pos", waypoint index) or ("zero", 0)."""
        K, D = self.K, self.D
        rows, kinds = [], []
        for k in range(K):
            rows += [self._row(k, _deriv_row(D, 0, 0.0)), self._row(k, _deriv_row(D, 0, 1.0))]
            kinds += [("pos", k), ("pos", k + 1)]
        for order in (1, 2):  # rest at both ends
            rows += [self._row(0, _deriv_row(D, order, 0.0)), self._row(K - 1, _deriv_row(D, order, 1.0))]
            kinds += [("zero", 0), ("zero", 0)]
        for k in range(K - 1):  # C3 at the vias, derivatives in t up to the common factor λ
            for order in (1, 2, 3):
                rows.append(self._row(k, _deriv_row(D, order, 1.0) / self.tau[k] ** order)
                            - self._row(k + 1, _deriv_row(D, order, 0.0) / self.tau[k + 1] ** order))
                kinds.append(("zero", 0))
        return np.array(rows) @ self.B, kinds

    def _grid_rows(self, orders: tuple[int, ...]) -> np.ndarray:
        s = np.linspace(0.0, 1.0, self.grid)
        rows, meta = [], []
        for k in range(self.K):
            for order in orders:
                for sg in s:
                    rows.append(self._row(k, _deriv_row(self.D, order, sg)))
                    meta.append((k, order))
        self.meta_k = np.array([m[0] for m in meta])
        self.meta_order = np.array([m[1] for m in meta])
        return np.array(rows) @ self.B

    def _bounds(self, w: np.ndarray, lam: float, b: JointBounds) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Equality right-hand side (n_eq,) and the scaled grid bounds lo, hi (may be ±inf)."""
        beq = np.array([w[idx] if kind == "pos" else 0.0 for kind, idx in self.eq_kinds])
        Tk = lam * self.tau[self.meta_k]
        order = self.meta_order
        with np.errstate(invalid="ignore"):  # inf jerk times a zero-order row is not used
            ub = np.select([order == 0, order == 1, order == 2, order == 3],
                           [np.full_like(Tk, b.qhi), b.vmax * Tk, b.amax * Tk**2, b.jmax * Tk**3])
        lb = np.where(order == 0, b.qlo, -ub)
        return beq, lb * self.row_scale, ub * self.row_scale

    def feasible_point(self, w: np.ndarray, lam: float, b: JointBounds) -> np.ndarray | None:
        """A point (Bernstein, (nv,)) meeting every constraint at λ (s) for waypoints ``w`` (K+1,), or None.

        An LP with no objective, HiGHS dual simplex, primal feasibility tolerance
        ``LP_FEASIBILITY_TOL``: the decision the time search bisects on.
        """
        from scipy.optimize import linprog

        beq, lb, ub = self._bounds(w, lam, b)
        up, lo = np.isfinite(ub), np.isfinite(lb)
        A_ub = np.vstack([self.A_in[up], -self.A_in[lo]])
        b_ub = np.concatenate([ub[up], -lb[lo]])
        self.lp_solves += 1
        res = linprog(np.zeros(self.nv), A_ub=A_ub, b_ub=b_ub, A_eq=self.A_eq, b_eq=beq,
                      bounds=(None, None), method="highs-ds",
                      options={"primal_feasibility_tolerance": LP_FEASIBILITY_TOL, "presolve": True})
        return res.x if res.status == 0 else None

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
        """Coefficients (K, D+1) in s and the cost for one joint's waypoints ``w`` (K+1,) at total time
        λ (s), or (None, inf) when the LP proves the grid constraints infeasible."""
        b = JointBounds(vmax, amax, jmax, qlo, qhi)
        start = self.feasible_point(w, lam, b)
        if start is None:
            return None, np.inf
        beq, lb, ub = self._bounds(w, lam, b)
        sol = self._solver(h=self._H, a=self._A, g=np.zeros(self.nv), x0=start,
                           lba=np.concatenate([beq, lb]), uba=np.concatenate([beq, ub]))
        self.solves += 1
        # Should HiGHS not reach its optimum, the LP's point is still feasible: the shape is then
        # not the cheapest, but the timing (decided by the LP) is the same.
        x = np.array(sol["x"]).ravel() if self._solver.stats().get("success") else start
        x = x + self._eq_pinv @ (beq - self.A_eq @ x)
        return (self.B @ x).reshape(self.K, self.D + 1), float(0.5 * x @ self.P @ x)

    def unconstrained(self, W: np.ndarray) -> list[np.ndarray]:
        """The equality-constrained minimum of the cost per joint of ``W`` (K+1, dof): one KKT solve
        (scipy LU), coefficients (K, D+1) in s each. Its shape does not depend on λ."""
        from scipy.linalg import lu_factor, lu_solve

        n_eq = self.n_eq
        kkt = np.block([[self.P, self.A_eq.T], [self.A_eq, np.zeros((n_eq, n_eq))]])
        lu = lu_factor(kkt)
        out = []
        for j in range(W.shape[1]):
            beq = np.array([W[idx, j] if kind == "pos" else 0.0 for kind, idx in self.eq_kinds])
            x = lu_solve(lu, np.concatenate([np.zeros(self.nv), beq]))[: self.nv]
            out.append((self.B @ x).reshape(self.K, self.D + 1))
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


def _slowdown_to_limits(traj: PiecewisePolynomial, limits: JointLimits) -> float:
    """The uniform time stretch at which the tightest velocity, acceleration or jerk limit is met
    exactly (exact polynomial extrema); above 1 the trajectory must be slowed by that factor."""
    need = [0.0]
    for order, lim in ((1, limits.velocity), (2, limits.acceleration), (3, limits.jerk)):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(lim), traj.max_abs(order)[0] / lim, 0.0)
        need.append(float(np.max(r)) ** (1.0 / order))
    return max(need)


def _shortest_joint_scale(qp: MinJerkQP, w: np.ndarray, b: JointBounds, lo: float, hi: float,
                          rel_tol: float) -> float:
    """Geometric bisection for one joint: given λ* >= lo, returns a feasible λ <= λ*(1 + rel_tol).

    ``hi`` is grown (x1.5) until the LP finds it feasible. Each step halves log(hi/lo), so
    about log2(log(hi/lo) / rel_tol) LPs are solved (14 for a bracket of 3 at 1e-4).
    """
    grow = 0
    while qp.feasible_point(w, hi, b) is None:
        lo, hi = hi, hi * 1.5
        grow += 1
        if grow > 12:
            raise TrajectoryError("minimum-jerk constraints infeasible even when slowed 100x "
                                  "(a waypoint outside the position limits?)")
    lo = max(lo, hi * 1e-6)
    while hi > lo * (1.0 + rel_tol):
        mid = float(np.sqrt(lo * hi))
        if qp.feasible_point(w, mid, b) is None:
            lo = mid
        else:
            hi = mid
    return hi


def shortest_time_scale(qp: MinJerkQP, W: np.ndarray, bounds: list[JointBounds],
                        rel_tol: float = TIME_TOLERANCE) -> float:
    """λ (s) in [λ*, λ*(1 + rel_tol)], λ* the shortest total time at which every joint's grid
    constraints are feasible (see the module docstring)."""
    free = _assemble(qp.unconstrained(W), qp.tau)  # the shape at λ = 1
    # Per joint: the unconstrained optimum slowed to meet its limits is feasible (up to the
    # position rows) — an upper bound; the mean speed of a segment cannot beat vmax — a lower one.
    his, los = [], []
    for j, b in enumerate(bounds):
        r = [1e-9]
        for order, lim in ((1, b.vmax), (2, b.amax), (3, b.jmax)):
            if np.isfinite(lim):
                r.append(float(free.max_abs(order)[0][j] / lim) ** (1.0 / order))
        his.append(max(r) * 1.001)
        los.append(float(np.max(np.abs(np.diff(W[:, j])) / (b.vmax * qp.tau))))
    lam = 0.0
    for j in sorted(range(len(bounds)), key=lambda i: -his[i]):
        if los[j] == 0.0 and np.all(W[:, j] == W[0, j]):
            continue  # a joint that never moves is feasible at every λ
        if lam > 0.0 and qp.feasible_point(W[:, j], lam, bounds[j]) is not None:
            continue  # this joint's own shortest time is below the current one
        lam = _shortest_joint_scale(qp, W[:, j], bounds[j], max(los[j], lam), max(his[j], lam), rel_tol)
    return lam if lam > 0.0 else max(his)


def min_jerk_through_vias(
    waypoints,
    limits: JointLimits,
    *,
    duration: float | None = None,
    degree: int = 7,
    cost_order: int = 3,
    grid: int = 20,
    time_tolerance: float = TIME_TOLERANCE,
    durations=None,
) -> MinJerkResult:
    """Minimum-jerk (``cost_order`` 3) or minimum-snap (4) motion through ``waypoints`` (M, dof), rad.

    ``duration`` (s): the total time; ``None`` searches the shortest one (λ within
    ``time_tolerance``, relative, above the shortest grid-feasible total time; see the module
    docstring). ``durations`` (M-1,) sets the relative segment times (default: per-segment
    time-optimal trapezoid times). Velocity and acceleration limits must be finite; jerk may
    be infinite. The returned duration is λ × ``repair_scale``.
    """
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[0] < 2 or W.shape[1] != limits.dof:
        raise TrajectoryError(f"waypoints must be (M>=2, {limits.dof}), got shape {W.shape}")
    if not (np.all(np.isfinite(limits.velocity)) and np.all(np.isfinite(limits.acceleration))):
        raise TrajectoryError("minimum-jerk timing needs finite velocity and acceleration limits")
    if not 0.0 < time_tolerance < 1.0:
        raise TrajectoryError(f"time_tolerance must be in (0, 1), got {time_tolerance}")
    tau = _base_durations(W, limits) if durations is None else np.asarray(durations, dtype=float)
    if tau.shape != (W.shape[0] - 1,) or np.any(~(tau > 0)):
        raise TrajectoryError("durations must be M-1 positive numbers")
    tau = tau / tau.sum()
    pos_rows = bool(np.any(np.isfinite(limits.lower)) or np.any(np.isfinite(limits.upper)))
    qp = MinJerkQP(tau, degree=degree, cost_order=cost_order, grid=grid, with_position_rows=pos_rows)
    bounds = [JointBounds(float(limits.velocity[j]), float(limits.acceleration[j]), float(limits.jerk[j]),
                          float(limits.lower[j]), float(limits.upper[j])) for j in range(W.shape[1])]
    if duration is not None:
        if not duration > 0:
            raise TrajectoryError(f"duration must be > 0 s, got {duration}")
        lam = float(duration)
    else:
        lam = shortest_time_scale(qp, W, bounds, time_tolerance)
    coeffs, cost = [], 0.0
    for j, b in enumerate(bounds):
        c, obj = qp.solve_joint(W[:, j], lam, b.vmax, b.amax, b.jmax, b.qlo, b.qhi)
        if c is None:
            raise TrajectoryError(f"no minimum-jerk trajectory within the limits in {lam:.6g} s "
                                  f"(joint {j}: grid constraints infeasible); allow more time")
        coeffs.append(c)
        cost += obj
    T = lam * tau
    traj = _assemble(coeffs, T)
    # The grid bounds hold at grid points only: slow down uniformly so they hold everywhere.
    repair = max(1.0, _slowdown_to_limits(traj, limits) * (1.0 + 1e-9))
    if repair > 1.0:
        traj = traj.time_scaled(repair)
        T = T * repair
    return MinJerkResult(trajectory=traj, via_times=np.concatenate([[0.0], np.cumsum(T)]), time_scale=lam,
                         repair_scale=repair, qp_solves=qp.solves, cost=cost, lp_solves=qp.lp_solves)
