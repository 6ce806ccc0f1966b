"""Closed-form IK of Universal-Robots-type arms (UR3/UR5/UR10 standard DH), all 8 branches.

Chain (d1 folded into the base): A1 = Rz(q1)Rx(π/2), A2 = Rz(q2)Tx(a2), A3 = Rz(q3)Tx(a3),
A4 = Rz(q4)Tz(d4)Rx(π/2), A5 = Rz(q5)Tz(d5)Rx(−π/2), A6 = Rz(q6)Tz(d6).

Derivation: joints 2–4 turn about axes parallel to n1 = z1 = (s1, −c1, 0), and every frame
origin up to frame 5 lies at height d4 along n1, so with p5 = p6 − d6 z6 (the origin of frame
5): p5 · n1 = d4 → q1 = ψ + asin(d4 / r) or ψ + π − asin(d4 / r) (ψ = atan2(p5y, p5x),
r = |p5xy|). z6 · n1 = cos q5 → q5 = ±acos(z6 · n1). n1 seen from frame 6 is
(s5 c6, −s5 s6, c5) → q6 = atan2(−v_y / s5, v_x / s5), v = R06ᵀ n1 (q6 free when s5 = 0:
the nominal q6 is used). Then T14 = A1⁻¹ T06 A6⁻¹ A5⁻¹ leaves a planar 2R problem for q2, q3
in the x-y plane of frame 1 and q4 = atan2(R14[1,0], R14[0,0]) − q2 − q3. (Same result as
Hawkins, "Analytic inverse kinematics for the Universal Robots UR-5/UR-10 arms", 2013.)
"""

from __future__ import annotations

import numpy as np

from .closed_form_common import (
    ELBOW,
    OK,
    OUT_OF_REACH,
    SHOULDER,
    SINGULAR_TOL,
    WRIST,
    BatchSolutions,
    clamp_cos,
    dh_matrix,
    inv_transform,
    wrap,
)

UR_BRANCHES = tuple(
    f"shoulder {s}, wrist {w}, elbow {e}"
    for s in ("left", "right") for w in ("up", "down") for e in ("up", "down")
)


def solve_ur_batch(T06: np.ndarray, a2: float, a3: float, d4: float, d5: float, d6: float,
                   nominal: np.ndarray) -> BatchSolutions:
    """All 8 branches for chain-frame poses T06 (N, 4, 4) (d1 already removed).

    Branch order: shoulder (q1 = ψ + asin: left; ψ + π − asin: right) × wrist (q5 ≥ 0: up;
    q5 < 0: down) × elbow (q3 ≥ 0: up; q3 < 0: down).
    """
    N = T06.shape[0]
    R = T06[:, :3, :3]
    p6 = T06[:, :3, 3]
    z6 = R[:, :, 2]
    p5 = p6 - d6 * z6
    r = np.hypot(p5[:, 0], p5[:, 1])
    psi = np.arctan2(p5[:, 1], p5[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(r > 0, d4 / r, np.inf)
    su, sh_out, sh_edge = clamp_cos(u)
    alpha = np.arcsin(su)
    q = np.full((N, 8, 6), np.nan)
    reason = np.full((N, 8), OK, dtype=int)
    singular = np.zeros((N, 8), dtype=int)
    for s, q1 in enumerate((psi + alpha, psi + np.pi - alpha)):
        c1, s1 = np.cos(q1), np.sin(q1)
        n1 = np.stack([s1, -c1, np.zeros(N)], axis=1)
        c5 = np.clip(np.einsum("ni,ni->n", z6, n1), -1.0, 1.0)
        v = np.einsum("nji,nj->ni", R, n1)  # R06ᵀ n1
        A1inv = inv_transform(dh_matrix(q1, 0.0, 0.0, np.pi / 2))
        for w, wsign in enumerate((1.0, -1.0)):
            s5 = wsign * np.sqrt(1.0 - c5**2)
            q5 = np.arctan2(s5, c5)
            wrist_sing = np.abs(s5) < SINGULAR_TOL
            with np.errstate(divide="ignore", invalid="ignore"):
                q6 = np.arctan2(-v[:, 1] / s5, v[:, 0] / s5)
            q6 = np.where(wrist_sing, float(nominal[5]), q6)
            A5inv = inv_transform(dh_matrix(q5, d5, 0.0, -np.pi / 2))
            A6inv = inv_transform(dh_matrix(q6, d6, 0.0, 0.0))
            T14 = A1inv @ T06 @ A6inv @ A5inv
            # Frame 4's origin is d4 along z1 from the 2R tip, so the tip is T14's (x, y).
            px, py = T14[:, 0, 3], T14[:, 1, 3]
            c3, el_out, el_edge = clamp_cos((px**2 + py**2 - a2**2 - a3**2) / (2.0 * a2 * a3))
            for e, esign in enumerate((1.0, -1.0)):
                b = 4 * s + 2 * w + e
                q3 = esign * np.arccos(c3)
                q2 = np.arctan2(py, px) - np.arctan2(a3 * np.sin(q3), a2 + a3 * np.cos(q3))
                q4 = np.arctan2(T14[:, 1, 0], T14[:, 0, 0]) - q2 - q3
                q[:, b] = wrap(np.stack([q1, q2, q3, q4, q5, q6], axis=1))
                reason[:, b] = np.where(sh_out | el_out, OUT_OF_REACH, OK)
                singular[:, b] = (np.where(sh_edge, SHOULDER, 0) | np.where(el_edge, ELBOW, 0)
                                  | np.where(wrist_sing, WRIST, 0))
    valid = reason == OK
    q = np.where(valid[..., None], q, np.nan)
    return BatchSolutions(q=q, valid=valid, singular=singular, reason=reason, branches=UR_BRANCHES)
