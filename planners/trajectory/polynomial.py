"""Joint-space polynomial trajectories (Craig, Introduction to Robotics, ch. 7).

Cubic and quintic segments with boundary conditions, cubic segments through via points with
via velocities given or chosen by Craig's heuristic, and the C2 cubic spline (continuous
acceleration at the vias). Positions in rad (or m), times in s; ``points`` are (M, dof),
``times`` are absolute and strictly increasing, (M,).
"""

from __future__ import annotations

import numpy as np

from .piecewise import PiecewisePolynomial, TrajectoryError


def _rows(x, name: str, dof: int | None = None) -> np.ndarray:
    a = np.atleast_1d(np.asarray(x, dtype=float))
    if a.ndim != 1 or (dof is not None and a.shape[0] != dof):
        raise TrajectoryError(f"{name}: expected {dof if dof else 'a vector of'} values, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise TrajectoryError(f"{name}: values must be finite")
    return a


def _boundary(q0, qf, tf: float, **ends) -> tuple[np.ndarray, np.ndarray, float, dict[str, np.ndarray]]:
    q0 = _rows(q0, "q0")
    qf = _rows(qf, "qf", q0.shape[0])
    if not (np.isfinite(tf) and tf > 0):
        raise TrajectoryError(f"tf must be a positive duration in s, got {tf}")
    out = {k: np.zeros_like(q0) if v is None else _rows(v, k, q0.shape[0]) for k, v in ends.items()}
    return q0, qf, float(tf), out


def cubic_coefficients(q0, qf, tf: float, v0=None, vf=None) -> np.ndarray:
    """Cubic a0 + a1 t + a2 t² + a3 t³ meeting q and q̇ at both ends (Craig eq. 7.11): (4, dof).

    ``v0``/``vf`` default to rest.
    """
    q0, qf, tf, e = _boundary(q0, qf, tf, v0=v0, vf=vf)
    d = qf - q0
    a2 = 3.0 * d / tf**2 - 2.0 * e["v0"] / tf - e["vf"] / tf
    a3 = -2.0 * d / tf**3 + (e["v0"] + e["vf"]) / tf**2
    return np.stack([q0, e["v0"], a2, a3])


def cubic(q0, qf, tf: float, v0=None, vf=None) -> PiecewisePolynomial:
    """One cubic segment from ``q0`` to ``qf`` in ``tf`` s with end velocities (default rest)."""
    c = cubic_coefficients(q0, qf, tf, v0, vf)
    return PiecewisePolynomial(np.array([0.0, tf]), c[None])


def quintic_coefficients(q0, qf, tf: float, v0=None, vf=None, a0=None, af=None) -> np.ndarray:
    """Quintic meeting q, q̇, q̈ at both ends (Craig eq. 7.19): (6, dof); ends default to rest."""
    q0, qf, tf, e = _boundary(q0, qf, tf, v0=v0, vf=vf, a0=a0, af=af)
    v0, vf, a0, af = e["v0"], e["vf"], e["a0"], e["af"]
    d = qf - q0
    c3 = (20 * d - (8 * vf + 12 * v0) * tf - (3 * a0 - af) * tf**2) / (2 * tf**3)
    c4 = (-30 * d + (14 * vf + 16 * v0) * tf + (3 * a0 - 2 * af) * tf**2) / (2 * tf**4)
    c5 = (12 * d - 6 * (vf + v0) * tf - (a0 - af) * tf**2) / (2 * tf**5)
    return np.stack([q0, v0, 0.5 * a0, c3, c4, c5])


def quintic(q0, qf, tf: float, v0=None, vf=None, a0=None, af=None) -> PiecewisePolynomial:
    """One quintic segment with position, velocity and acceleration given at both ends."""
    c = quintic_coefficients(q0, qf, tf, v0, vf, a0, af)
    return PiecewisePolynomial(np.array([0.0, tf]), c[None])


def _points_times(points, times) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(points, dtype=float)
    if P.ndim == 1:
        P = P[:, None]
    T = np.asarray(times, dtype=float).reshape(-1)
    if P.ndim != 2 or P.shape[0] < 2:
        raise TrajectoryError(f"points must be (M>=2, dof), got shape {P.shape}")
    if T.shape[0] != P.shape[0]:
        raise TrajectoryError(
            f"times must have one entry per point: {T.shape[0]} times for {P.shape[0]} points"
        )
    if not np.all(np.diff(T) > 0) or not np.all(np.isfinite(T)):
        raise TrajectoryError("times must be finite and strictly increasing")
    if not np.all(np.isfinite(P)):
        raise TrajectoryError("points must be finite")
    return P, T


def heuristic_via_velocities(points, times, v_start=None, v_end=None) -> np.ndarray:
    """Craig's via velocity rule: 0 where the neighbouring slopes change sign, else their mean.

    Returns (M, dof), with the first and last rows ``v_start``/``v_end`` (default rest).
    """
    P, T = _points_times(points, times)
    slopes = np.diff(P, axis=0) / np.diff(T)[:, None]
    V = np.zeros_like(P)
    s1, s2 = slopes[:-1], slopes[1:]
    V[1:-1] = np.where(np.sign(s1) * np.sign(s2) > 0, 0.5 * (s1 + s2), 0.0)
    V[0] = 0.0 if v_start is None else _rows(v_start, "v_start", P.shape[1])
    V[-1] = 0.0 if v_end is None else _rows(v_end, "v_end", P.shape[1])
    return V


def cubic_through_vias(points, times, velocities=None, v_start=None, v_end=None) -> PiecewisePolynomial:
    """Cubic segments through every point, C1 at the vias.

    ``velocities`` (M, dof) gives the velocity at every point; ``None`` uses Craig's heuristic
    (``heuristic_via_velocities`` with ``v_start``/``v_end``).
    """
    P, T = _points_times(points, times)
    if velocities is None:
        V = heuristic_via_velocities(P, T, v_start, v_end)
    else:
        V = np.asarray(velocities, dtype=float)
        if V.shape != P.shape:
            raise TrajectoryError(f"velocities must have the shape of points {P.shape}, got {V.shape}")
    h = np.diff(T)
    coeffs = np.zeros((len(h), 4, P.shape[1]))
    for k, hk in enumerate(h):
        coeffs[k] = cubic_coefficients(P[k], P[k + 1], hk, V[k], V[k + 1])
    return PiecewisePolynomial(T.copy(), coeffs)


def cubic_spline(points, times, v_start=None, v_end=None) -> PiecewisePolynomial:
    """The clamped cubic spline through every point: C2 (continuous acceleration) at the vias.

    End velocities ``v_start``/``v_end`` default to rest. Solved per joint with scipy's
    ``CubicSpline`` (tridiagonal system), re-expressed in this module's ascending local form.
    """
    from scipy.interpolate import CubicSpline

    P, T = _points_times(points, times)
    n = P.shape[1]
    v0 = np.zeros(n) if v_start is None else _rows(v_start, "v_start", n)
    v1 = np.zeros(n) if v_end is None else _rows(v_end, "v_end", n)
    sp = CubicSpline(T, P, axis=0, bc_type=((1, v0), (1, v1)))
    c = sp.c  # (4, K, dof) descending powers of (t - T[k])
    coeffs = np.transpose(c[::-1], (1, 0, 2))
    return PiecewisePolynomial(T.copy(), coeffs)


def quintic_through_vias(points, times, velocities=None, accelerations=None) -> PiecewisePolynomial:
    """Quintic segments through every point with velocities and accelerations at each (C2).

    ``velocities`` default to Craig's heuristic; ``accelerations`` (M, dof) default to the
    finite-difference estimate of the slope change at each via (rest at the ends).
    """
    P, T = _points_times(points, times)
    V = heuristic_via_velocities(P, T) if velocities is None else np.asarray(velocities, dtype=float)
    if accelerations is None:
        A = np.zeros_like(P)
        if P.shape[0] > 2:
            slopes = np.diff(P, axis=0) / np.diff(T)[:, None]
            A[1:-1] = 2.0 * (slopes[1:] - slopes[:-1]) / (T[2:] - T[:-2])[:, None]
    else:
        A = np.asarray(accelerations, dtype=float)
    if V.shape != P.shape or A.shape != P.shape:
        raise TrajectoryError("velocities and accelerations must have the shape of points")
    h = np.diff(T)
    coeffs = np.zeros((len(h), 6, P.shape[1]))
    for k, hk in enumerate(h):
        coeffs[k] = quintic_coefficients(P[k], P[k + 1], hk, V[k], V[k + 1], A[k], A[k + 1])
    return PiecewisePolynomial(T.copy(), coeffs)
