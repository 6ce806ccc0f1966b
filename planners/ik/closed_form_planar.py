"""Closed-form IK of planar 2R and 3R arms (joints about the base z axis, links along x).

Chain frame: the arm moves in the x-y plane of its base. For 2R the target is a position
(x, y); both elbow branches are returned. For 3R the target is (x, y, φ), φ the end-effector
heading: the wrist point w = p − l3 (cos φ, sin φ) is solved as a 2R problem and
θ3 = φ − θ1 − θ2 (the notes' algebraic form).
"""

from __future__ import annotations

import numpy as np

from .closed_form_common import (
    OK,
    ORIENTATION,
    OUT_OF_PLANE,
    OUT_OF_REACH,
    SHOULDER,
    SINGULAR_TOL,
    BatchSolutions,
    clamp_cos,
    elbow_bits,
    wrap,
)

PLANAR_BRANCHES = ("elbow down", "elbow up")


def planar2r_geometric(x, y, a1: float, a2: float) -> np.ndarray:
    """The course notes' geometric form for a planar 2R arm: (…, 2 branches, 2 joints).

    θ2 = ±2·atan(√(((a1 + a2)² − r²) / (r² − (a1 − a2)²))) (law of cosines in half-angle form),
    θ1 = atan2(y, x) − atan2(a2 sin θ2, a1 + a2 cos θ2). Branch 0 has θ2 ≥ 0 (elbow down).
    NaN where the point is out of reach. Kept as an independent check of the algebraic solver.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r2 = x**2 + y**2
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = ((a1 + a2) ** 2 - r2) / (r2 - (a1 - a2) ** 2)
        half = np.arctan(np.sqrt(ratio))
    out = np.empty(x.shape + (2, 2))
    for b, sign in enumerate((1.0, -1.0)):
        t2 = sign * 2.0 * half
        t1 = np.arctan2(y, x) - np.arctan2(a2 * np.sin(t2), a1 + a2 * np.cos(t2))
        out[..., b, 0] = wrap(t1)
        out[..., b, 1] = t2
    return out


def solve_planar_2r(x, y, a1: float, a2: float, nominal_q1: float = 0.0):
    """Algebraic 2R solution of N points -> (q (N, 2, 2), reason (N, 2), singular (N, 2)).

    cos θ2 = (r² − a1² − a2²) / (2 a1 a2), θ2 = atan2(±√(1 − c²), c),
    θ1 = atan2(y, x) − atan2(a2 s2, a1 + a2 c2). When r = 0 (only if a1 = a2) θ1 is free and is
    set to ``nominal_q1``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    N = x.shape[0]
    r2 = x**2 + y**2
    c2, out, edge = clamp_cos((r2 - a1**2 - a2**2) / (2.0 * a1 * a2))
    s2 = np.sqrt(1.0 - c2**2)
    q = np.empty((N, 2, 2))
    singular = np.zeros((N, 2), dtype=int)
    singular |= elbow_bits(edge, c2)[:, None]
    at_base = r2 < (SINGULAR_TOL * (a1 + a2)) ** 2
    singular[at_base] |= SHOULDER
    for b, sign in enumerate((1.0, -1.0)):
        t2 = np.arctan2(sign * s2, c2)
        t1 = np.arctan2(y, x) - np.arctan2(a2 * np.sin(t2), a1 + a2 * np.cos(t2))
        t1 = np.where(at_base, nominal_q1, t1)
        q[:, b, 0] = wrap(t1)
        q[:, b, 1] = t2
    reason = np.where(out, OUT_OF_REACH, OK)[:, None].repeat(2, axis=1)
    return q, reason, singular


def _planarity(Tc: np.ndarray, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """(in_plane (N,), rotation_about_z (N,)) for chain-frame target poses (N, 4, 4)."""
    in_plane = np.abs(Tc[:, 2, 3]) <= tol
    about_z = (np.abs(Tc[:, 2, 2] - 1.0) <= tol) & (np.abs(Tc[:, 0, 2]) <= tol) & (np.abs(Tc[:, 1, 2]) <= tol)
    return in_plane, about_z


def solve_2r_batch(Tc: np.ndarray, a: tuple[float, float], nominal: np.ndarray) -> BatchSolutions:
    """Planar 2R on chain-frame poses (N, 4, 4); only the position is used (orientation is free)."""
    q, reason, singular = solve_planar_2r(Tc[:, 0, 3], Tc[:, 1, 3], a[0], a[1], float(nominal[0]))
    in_plane, _ = _planarity(Tc)
    reason = np.where(in_plane[:, None], reason, OUT_OF_PLANE)
    valid = reason == OK
    q = np.where(valid[..., None], q, np.nan)
    return BatchSolutions(q=q, valid=valid, singular=singular, reason=reason, branches=PLANAR_BRANCHES)


def solve_3r_batch(Tc: np.ndarray, a: tuple[float, float, float], nominal: np.ndarray) -> BatchSolutions:
    """Planar 3R on chain-frame poses (N, 4, 4): position and heading φ = atan2(R10, R00)."""
    phi = np.arctan2(Tc[:, 1, 0], Tc[:, 0, 0])
    wx = Tc[:, 0, 3] - a[2] * np.cos(phi)
    wy = Tc[:, 1, 3] - a[2] * np.sin(phi)
    q2r, reason, singular = solve_planar_2r(wx, wy, a[0], a[1], float(nominal[0]))
    N = Tc.shape[0]
    q = np.empty((N, 2, 3))
    q[:, :, :2] = q2r
    q[:, :, 2] = wrap(phi[:, None] - q2r[:, :, 0] - q2r[:, :, 1])
    in_plane, about_z = _planarity(Tc)
    reason = np.where(about_z[:, None], reason, ORIENTATION)
    reason = np.where(in_plane[:, None], reason, OUT_OF_PLANE)
    valid = reason == OK
    q = np.where(valid[..., None], q, np.nan)
    return BatchSolutions(q=q, valid=valid, singular=singular, reason=reason, branches=PLANAR_BRANCHES)
