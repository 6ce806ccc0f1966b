"""Piecewise polynomial joint trajectories: evaluation, derivatives and analytic extrema.

Every trajectory motionkit produces (cubic, quintic, spline, LSPB, QP, Ruckig, TOPP-RA) is
converted to this one type, so that one verifier can bound it exactly from its pieces.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import factorial

import numpy as np


class TrajectoryError(ValueError):
    """Bad trajectory input (shapes, times, limits) or an impossible request."""


def _derivative_coeffs(coeffs: np.ndarray, order: int) -> np.ndarray:
    """Coefficients (K, D+1-order, dof) of the ``order``-th derivative (ascending powers)."""
    d1 = coeffs.shape[1]
    if order == 0:
        return coeffs
    if order >= d1:
        return np.zeros((coeffs.shape[0], 1, coeffs.shape[2]))
    m = np.arange(d1 - order)
    factor = np.array([factorial(k + order) / factorial(k) for k in m])
    return coeffs[:, order:, :] * factor[None, :, None]


def _horner(c: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Evaluate ascending coefficients ``c`` (N, m, dof) at ``tau`` (N,) -> (N, dof)."""
    out = np.zeros((c.shape[0], c.shape[2]))
    for k in range(c.shape[1] - 1, -1, -1):
        out = out * tau[:, None] + c[:, k, :]
    return out


def _cubic_roots(c: np.ndarray) -> np.ndarray:
    """Real roots (M, 3) (NaN where complex) of c0 + c1 x + c2 x² + c3 x³, vectorized.

    Closed form (Cardano / trigonometric) on the depressed cubic, then two Newton steps on
    the original polynomial to remove the cancellation error of the closed form.
    """
    a = c[:, 2] / c[:, 3]
    b = c[:, 1] / c[:, 3]
    d = c[:, 0] / c[:, 3]
    p = b - a * a / 3.0
    q = 2.0 * a**3 / 27.0 - a * b / 3.0 + d
    disc = (q / 2.0) ** 2 + (p / 3.0) ** 3
    shift = -a / 3.0
    roots = np.full((c.shape[0], 3), np.nan)
    one = disc > 0
    if one.any():
        sq = np.sqrt(disc[one])
        u = np.cbrt(-q[one] / 2.0 + sq)
        v = np.cbrt(-q[one] / 2.0 - sq)
        roots[one, 0] = u + v + shift[one]
    three = ~one
    if three.any():
        pp = np.minimum(p[three], 0.0)
        r = np.sqrt(-pp / 3.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            arg = np.where(
                r > 0, (3.0 * q[three] / (2.0 * pp)) * np.sqrt(-3.0 / np.where(pp < 0, pp, -1.0)), 0.0
            )
        phi = np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0
        for k in range(3):
            roots[three, k] = 2.0 * r * np.cos(phi - 2.0 * np.pi * k / 3.0) + shift[three]
    for _ in range(2):
        x = roots
        f = ((c[:, 3:4] * x + c[:, 2:3]) * x + c[:, 1:2]) * x + c[:, 0:1]
        df = (3.0 * c[:, 3:4] * x + 2.0 * c[:, 2:3]) * x + c[:, 1:2]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(np.abs(df) > 0, f / df, 0.0)
        roots = np.where(np.isfinite(step), x - step, x)
    return roots


def _polyval(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Ascending coefficients ``c`` (M, d+1) at ``x`` (M, k) -> (M, k)."""
    out = np.zeros_like(x)
    for k in range(c.shape[1] - 1, -1, -1):
        out = out * x + c[:, k : k + 1]
    return out


def _bracketed_roots(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Real roots (M, d) in (lo, hi) of polynomials of degree d >= 4, NaN-padded.

    Between consecutive real roots of the derivative (found recursively) a polynomial is
    monotonic, so each such bracket holds at most one root; a sign change locates it and a
    bracket-safeguarded Newton iteration (bisection whenever Newton leaves the bracket)
    refines it to machine precision. The bracket ends are returned too when the polynomial
    vanishes there: extra candidates never change an extremum, a missed one would.
    """
    M, d1 = c.shape
    d = d1 - 1
    dc = c[:, 1:] * np.arange(1, d1)[None, :]
    crit = real_roots_in(dc, lo, hi)  # (M, d-1)
    pts = np.concatenate([lo[:, None], np.where(np.isnan(crit), hi[:, None], crit), hi[:, None]], axis=1)
    pts.sort(axis=1)
    fpts = _polyval(c, pts)
    fa_all, fb_all = fpts[:, :-1], fpts[:, 1:]
    roots = np.full((M, d), np.nan)
    exact = (fa_all == 0) & (pts[:, :-1] > lo[:, None])
    roots[exact] = pts[:, :-1][exact]
    has = (fa_all * fb_all < 0) & (pts[:, 1:] > pts[:, :-1])
    r, k = np.nonzero(has)
    if r.size == 0:
        return roots
    cc = c[r]
    dd = dc[r]
    a = pts[r, k]
    b = pts[r, k + 1]
    fa = fa_all[r, k]
    x = 0.5 * (a + b)
    for _ in range(60):
        fx = np.zeros_like(x)
        for j in range(d, -1, -1):
            fx = fx * x + cc[:, j]
        left = fa * fx <= 0
        b = np.where(left, x, b)
        a = np.where(left, a, x)
        fa = np.where(left, fa, fx)
        dfx = np.zeros_like(x)
        for j in range(d - 1, -1, -1):
            dfx = dfx * x + dd[:, j]
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = x - fx / dfx
        ok = np.isfinite(newton) & (newton > a) & (newton < b)
        x_new = np.where(ok, newton, 0.5 * (a + b))
        done = np.abs(x_new - x) <= 4e-16 * np.maximum(np.abs(x), 1e-300) + 1e-300
        x = x_new
        if np.all(done | (fx == 0)):
            break
    roots[r, k] = x
    return roots


def real_roots_in(poly: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Real roots of many polynomials inside their intervals.

    ``poly`` (M, m+1) ascending coefficients; ``lo``, ``hi`` (M,). Returns (M, m) with the
    roots strictly inside (lo, hi) and NaN elsewhere. Polynomials are grouped by effective
    degree: closed forms up to degree 3, bracketing by the derivative's roots above.
    """
    M, m1 = poly.shape
    m = m1 - 1
    out = np.full((M, max(m, 1)), np.nan)
    if m == 0:
        return out
    scale = np.max(np.abs(poly), axis=1)
    # Effective degree: highest coefficient that is not negligible relative to the others,
    # where "negligible" is measured on the interval (|c_k| h^k), not on the raw numbers.
    h = np.maximum(hi - lo, 1e-300)
    weighted = np.abs(poly) * (h[:, None] ** np.arange(m1)[None, :])
    wscale = np.max(weighted, axis=1)
    significant = weighted > 1e-13 * np.maximum(wscale, 1e-300)[:, None]
    significant[scale == 0] = False
    eff = np.where(significant.any(axis=1), m - np.argmax(significant[:, ::-1], axis=1), 0)
    for d in range(1, m + 1):
        rows = np.nonzero(eff == d)[0]
        if rows.size == 0:
            continue
        c = poly[rows, : d + 1]
        if d == 1:
            roots = (-c[:, 0] / c[:, 1])[:, None]
        elif d == 3:
            roots = _cubic_roots(c)
        elif d == 2:
            a, b, c0 = c[:, 2], c[:, 1], c[:, 0]
            disc = b * b - 4 * a * c0
            sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
            # Stable form: q = -(b + sign(b) sqrt(disc)) / 2, roots q/a and c0/q.
            qv = -0.5 * (b + np.where(b >= 0, 1.0, -1.0) * sq)
            with np.errstate(divide="ignore", invalid="ignore"):
                r1 = qv / a
                r2 = np.where(qv != 0, c0 / qv, r1)
            roots = np.stack([r1, r2], axis=1)
        else:
            roots = _bracketed_roots(c, lo[rows], hi[rows])
        inside = (roots > lo[rows, None]) & (roots < hi[rows, None])
        roots = np.where(inside, roots, np.nan)
        out[rows, : roots.shape[1]] = roots
    return out


@dataclass(frozen=True)
class PiecewisePolynomial:
    """A joint trajectory made of polynomial pieces in time.

    ``breaks``: (K+1,) strictly increasing times (s). ``coeffs``: (K, D+1, dof); piece k is
    ``q(t) = sum_m coeffs[k, m] * (t - breaks[k])**m`` on ``[breaks[k], breaks[k+1]]``
    (rad, or m for prismatic joints). Evaluation outside ``[breaks[0], breaks[-1]]`` is
    clamped to the ends (the trajectory holds its end states; derivatives are those of
    the end pieces at the ends).
    """

    breaks: np.ndarray
    coeffs: np.ndarray
    _extrema: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        b = np.asarray(self.breaks, dtype=float).reshape(-1)
        c = np.asarray(self.coeffs, dtype=float)
        if c.ndim != 3 or b.shape[0] != c.shape[0] + 1 or c.shape[0] == 0:
            raise TrajectoryError(
                "PiecewisePolynomial: breaks (K+1,) and coeffs (K, D+1, dof) required, "
                f"got {b.shape} and {c.shape}"
            )
        if not np.all(np.diff(b) > 0):
            raise TrajectoryError("PiecewisePolynomial: breaks must be strictly increasing")
        if not np.all(np.isfinite(c)):
            raise TrajectoryError("PiecewisePolynomial: coefficients must be finite")
        object.__setattr__(self, "breaks", b)
        object.__setattr__(self, "coeffs", c)

    @property
    def dof(self) -> int:
        return int(self.coeffs.shape[2])

    @property
    def degree(self) -> int:
        return int(self.coeffs.shape[1] - 1)

    @property
    def n_pieces(self) -> int:
        return int(self.coeffs.shape[0])

    @property
    def t_start(self) -> float:
        return float(self.breaks[0])

    @property
    def t_end(self) -> float:
        return float(self.breaks[-1])

    @property
    def duration(self) -> float:
        return float(self.breaks[-1] - self.breaks[0])

    def evaluate(self, t, order: int = 0) -> np.ndarray:
        """Derivative ``order`` (0 position … 3 jerk) at times ``t`` (N,) -> (N, dof); scalar t -> (dof,)."""
        scalar = np.ndim(t) == 0
        tt = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.breaks[0], self.breaks[-1])
        idx = np.clip(np.searchsorted(self.breaks, tt, side="right") - 1, 0, self.n_pieces - 1)
        c = _derivative_coeffs(self.coeffs, order)[idx]
        out = _horner(c, tt - self.breaks[idx])
        return out[0] if scalar else out

    def evaluate_many(self, t, orders=(0, 1, 2, 3)) -> list[np.ndarray]:
        """Several derivatives at times ``t`` (N,) with one piece lookup: list of (N, dof)."""
        tt = np.clip(np.asarray(t, dtype=float).reshape(-1), self.breaks[0], self.breaks[-1])
        idx = np.clip(np.searchsorted(self.breaks, tt, side="right") - 1, 0, self.n_pieces - 1)
        tau = (tt - self.breaks[idx])[None, :]
        d1 = self.coeffs.shape[1]
        # Work in (dof, N) layout: contiguous rows make the Horner steps and the callers'
        # reductions over time fast; the results are returned as (N, dof) views.
        ct = np.ascontiguousarray(np.transpose(self.coeffs, (1, 2, 0)))  # (D+1, dof, K)
        if idx.size > 1 and np.all(idx[1:] >= idx[:-1]):
            # Sorted times (the usual case): repeating each piece is much cheaper than a gather.
            counts = np.bincount(idx, minlength=self.n_pieces)
            slabs = [np.repeat(ct[k], counts, axis=1) for k in range(d1)]
        else:
            slabs = [ct[k][:, idx] for k in range(d1)]
        out = []
        for order in orders:
            if order >= d1:
                out.append(np.zeros((tt.shape[0], self.dof)))
                continue
            val = slabs[d1 - 1] * (factorial(d1 - 1) / factorial(d1 - 1 - order))
            for k in range(d1 - 2, order - 1, -1):
                val *= tau
                val += slabs[k] * (factorial(k) / factorial(k - order))
            out.append(val.T)
        return out

    def position(self, t) -> np.ndarray:
        return self.evaluate(t, 0)

    def velocity(self, t) -> np.ndarray:
        return self.evaluate(t, 1)

    def acceleration(self, t) -> np.ndarray:
        return self.evaluate(t, 2)

    def jerk(self, t) -> np.ndarray:
        return self.evaluate(t, 3)

    def sample(self, period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sample at a fixed ``period`` (s), end time included: (times (N,), q, qd, qdd each (N, dof))."""
        if not period > 0:
            raise TrajectoryError(f"sample period must be > 0, got {period}")
        n = int(np.floor(self.duration / period + 1e-9))
        t = self.t_start + period * np.arange(n + 1)
        if self.t_end - t[-1] > 1e-9 * max(1.0, self.duration):
            t = np.append(t, self.t_end)
        return t, self.evaluate(t, 0), self.evaluate(t, 1), self.evaluate(t, 2)

    def extrema(self, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Exact min and max of derivative ``order`` over the whole trajectory, per joint.

        Returns (min (dof,), max (dof,), t_min (dof,), t_max (dof,)). Candidates are the piece
        ends and the real roots of the next derivative inside each piece. Cached per order.
        """
        if order not in self._extrema:
            self._extrema[order] = self._compute_extrema(order)
        return self._extrema[order]

    def _compute_extrema(self, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        K, _, n = self.coeffs.shape
        h = np.diff(self.breaks)
        p = _derivative_coeffs(self.coeffs, order)  # (K, m, n)
        dp = _derivative_coeffs(self.coeffs, order + 1)  # (K, m-1, n)
        flat_dp = np.transpose(dp, (0, 2, 1)).reshape(K * n, -1)  # row = (piece, joint)
        hh = np.repeat(h, n)
        roots = real_roots_in(flat_dp, np.zeros(K * n), hh)  # (K*n, r)
        cand = np.concatenate([np.zeros((K * n, 1)), hh[:, None], roots], axis=1)
        pflat = np.transpose(p, (0, 2, 1)).reshape(K * n, -1)  # (K*n, m)
        tau = np.nan_to_num(cand, nan=0.0)
        val = np.zeros_like(tau)
        for k in range(pflat.shape[1] - 1, -1, -1):
            val = val * tau + pflat[:, k : k + 1]
        valid = ~np.isnan(cand)
        vmax = np.where(valid, val, -np.inf).reshape(K, n, -1)
        vmin = np.where(valid, val, np.inf).reshape(K, n, -1)
        tabs = self.breaks[:-1, None, None] + tau.reshape(K, n, -1)
        # Reduce over pieces and candidates per joint.
        vmax2 = np.transpose(vmax, (1, 0, 2)).reshape(n, -1)
        vmin2 = np.transpose(vmin, (1, 0, 2)).reshape(n, -1)
        t2 = np.transpose(tabs, (1, 0, 2)).reshape(n, -1)
        imax = np.argmax(vmax2, axis=1)
        imin = np.argmin(vmin2, axis=1)
        rows = np.arange(n)
        return vmin2[rows, imin], vmax2[rows, imax], t2[rows, imin], t2[rows, imax]

    def max_abs(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact max |derivative ``order``| per joint and the time where it occurs: ((dof,), (dof,))."""
        lo, hi, tlo, thi = self.extrema(order)
        use_hi = np.abs(hi) >= np.abs(lo)
        return np.where(use_hi, np.abs(hi), np.abs(lo)), np.where(use_hi, thi, tlo)

    def jumps(self, order: int) -> np.ndarray:
        """|jump| of derivative ``order`` at each interior break: (K-1, dof) (empty for one piece)."""
        if self.n_pieces == 1:
            return np.zeros((0, self.dof))
        p = _derivative_coeffs(self.coeffs, order)
        h = np.diff(self.breaks)
        left = _horner(p[:-1], h[:-1])
        right = p[1:, 0, :]
        return np.abs(left - right)

    def shifted(self, dt: float) -> PiecewisePolynomial:
        """The same trajectory delayed by ``dt`` seconds."""
        return PiecewisePolynomial(self.breaks + dt, self.coeffs)

    def time_scaled(self, factor: float) -> PiecewisePolynomial:
        """The same path ``factor`` times slower: q_new(t) = q(t0 + (t - t0)/factor).

        Velocities scale by 1/factor, accelerations by 1/factor², jerks by 1/factor³.
        """
        if not factor > 0:
            raise TrajectoryError(f"time scaling factor must be > 0, got {factor}")
        m = np.arange(self.degree + 1)
        b = self.t_start + (self.breaks - self.t_start) * factor
        out = PiecewisePolynomial(b, self.coeffs / factor ** m[None, :, None])
        for order, (lo, hi, tlo, thi) in self._extrema.items():
            s = factor**-order
            out._extrema[order] = (
                lo * s,
                hi * s,
                self.t_start + (tlo - self.t_start) * factor,
                self.t_start + (thi - self.t_start) * factor,
            )
        return out

    def with_degree(self, degree: int) -> PiecewisePolynomial:
        """The same trajectory with coefficients zero-padded to ``degree`` (never truncated)."""
        if degree < self.degree:
            raise TrajectoryError(f"cannot lower degree {self.degree} to {degree}")
        pad = degree - self.degree
        if pad == 0:
            return self
        c = np.concatenate([self.coeffs, np.zeros((self.n_pieces, pad, self.dof))], axis=1)
        return PiecewisePolynomial(self.breaks, c)


def concatenate(parts: list[PiecewisePolynomial]) -> PiecewisePolynomial:
    """Join trajectories end to start in time order; each part is shifted to start where the previous ends."""
    if not parts:
        raise TrajectoryError("concatenate: no parts")
    deg = max(p.degree for p in parts)
    breaks = [parts[0].breaks - parts[0].t_start]
    coeffs = [parts[0].with_degree(deg).coeffs]
    t = breaks[0][-1]
    for p in parts[1:]:
        if p.dof != parts[0].dof:
            raise TrajectoryError("concatenate: parts have different dof")
        breaks.append(p.breaks[1:] - p.t_start + t)
        coeffs.append(p.with_degree(deg).coeffs)
        t = breaks[-1][-1]
    return PiecewisePolynomial(np.concatenate(breaks), np.concatenate(coeffs, axis=0))


def compose_polynomials(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Coefficients of p(s(τ)) for many polynomials at once.

    ``p`` (M, a+1, dof) ascending in s, ``s`` (M, b+1) ascending in τ. Returns (M, a*b+1, dof).
    """
    M, a1, n = p.shape
    b = s.shape[1] - 1
    out = np.zeros((M, (a1 - 1) * b + 1, n))
    power = np.zeros((M, (a1 - 1) * b + 1))
    power[:, 0] = 1.0
    deg = 0
    for k in range(a1):
        out[:, : deg + 1, :] += power[:, : deg + 1, None] * p[:, k : k + 1, :]
        if k < a1 - 1:
            new = np.zeros_like(power)
            for j in range(b + 1):
                new[:, j : j + deg + 1] += power[:, : deg + 1] * s[:, j : j + 1]
            power = new
            deg += b
    return out


def _taylor_shift(c: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Coefficients of p(τ + δ) from those of p: ``c`` (M, D+1) ascending, ``delta`` (M,)."""
    d1 = c.shape[1]
    out = np.zeros_like(c)
    for m in range(d1):
        # m-th derivative at δ divided by m!
        dm = (
            c[:, m:]
            * np.array([factorial(k) / (factorial(k - m) * factorial(m)) for k in range(m, d1)])[None, :]
        )
        val = np.zeros(c.shape[0])
        for k in range(dm.shape[1] - 1, -1, -1):
            val = val * delta + dm[:, k]
        out[:, m] = val
    return out


def merge_joint_pieces(
    per_joint: list[tuple[np.ndarray, np.ndarray]], tol: float = 1e-12
) -> PiecewisePolynomial:
    """One multi-joint trajectory from per-joint piecewise polynomials with their own breaks.

    ``per_joint[j] = (breaks_j (K_j+1,), coeffs_j (K_j, D_j+1))``; all joints must span the
    same interval. The result uses the union of all breaks (breaks closer than ``tol`` s merged).
    """
    t0 = per_joint[0][0][0]
    t1 = per_joint[0][0][-1]
    for b, _ in per_joint:
        if abs(b[0] - t0) > 1e-9 or abs(b[-1] - t1) > 1e-9 * max(1.0, abs(t1)):
            raise TrajectoryError("merge_joint_pieces: joints span different time intervals")
    allb = np.sort(np.concatenate([b for b, _ in per_joint]))
    keep = [allb[0]]
    for x in allb[1:]:
        if x - keep[-1] > tol:
            keep.append(x)
    breaks = np.array(keep)
    breaks[-1] = max(breaks[-1], t1)
    if len(breaks) < 2:
        raise TrajectoryError("merge_joint_pieces: zero-length trajectory")
    deg = max(c.shape[1] for _, c in per_joint) - 1
    K = len(breaks) - 1
    mids = 0.5 * (breaks[:-1] + breaks[1:])
    coeffs = np.zeros((K, deg + 1, len(per_joint)))
    for j, (b, c) in enumerate(per_joint):
        cc = np.zeros((c.shape[0], deg + 1))
        cc[:, : c.shape[1]] = c
        idx = np.clip(np.searchsorted(b, mids, side="right") - 1, 0, c.shape[0] - 1)
        coeffs[:, :, j] = _taylor_shift(cc[idx], breaks[:-1] - b[idx])
    return PiecewisePolynomial(breaks, coeffs)


def integrate_jerk(traj: PiecewisePolynomial) -> PiecewisePolynomial:
    """``traj`` with each piece's position and velocity re-integrated from the previous piece's end.

    Position and velocity are then continuous at every break to rounding (pieces computed
    independently, e.g. from a solver's phase table, can disagree at the 1e-9 level); each
    piece keeps its own acceleration and jerk, so an acceleration step (infinite jerk
    limit) stays a step. Only for degree <= 3.
    """
    if traj.degree > 3:
        raise TrajectoryError("integrate_jerk needs pieces of degree <= 3")
    c = traj.with_degree(3).coeffs.copy()
    h = np.diff(traj.breaks)
    for k in range(1, traj.n_pieces):
        p, v, a2, j6 = c[k - 1]
        dt = h[k - 1]
        c[k, 0] = ((j6 * dt + a2) * dt + v) * dt + p
        c[k, 1] = (3.0 * j6 * dt + 2.0 * a2) * dt + v
    return PiecewisePolynomial(traj.breaks, c)
