"""Closed-form IK of PUMA-560-type arms (standard DH, spherical wrist), all 8 branches.

Chain (after folding d1 into the base and the last row's constant part into the tool):
A1 = Rz(q1)Rx(π/2), A2 = Rz(q2)Tz(d2)Tx(a2), A3 = Rz(q3)Tz(d3)Tx(a3)Rx(−π/2),
A4 = Rz(q4)Tz(d4)Rx(π/2), A5 = Rz(q5)Rx(−π/2), A6 = Rz(q6).

Derivation (frame 1 = after A1): the wrist centre in frame 1 is (x1, y1, d2 + d3) with
(x1, y1) = Rz(q2)·(a2 + a3 c3 − d4 s3, a3 s3 + d4 c3); in the base frame
p = Rz(q1)·(x1, −(d2 + d3), y1). Hence
- shoulder: px s1 − py c1 = d23 → q1 = ψ + asin(d23 / r) or ψ + π − asin(d23 / r), ψ = atan2(py, px);
- elbow: a3 c3 − d4 s3 = (x1² + y1² − a2² − a3² − d4²) / (2 a2) = L cos(q3 + β), L = √(a3² + d4²),
  β = atan2(d4, a3), two signs; q2 = atan2(y1, x1) − atan2(a3 s3 + d4 c3, a2 + a3 c3 − d4 s3);
- wrist: R36 = R03ᵀ R06 = Rz(q4) Ry(−q5) Rz(q6), so c5 = R36[2,2],
  q4 = atan2(−R36[1,2], −R36[0,2]), q6 = atan2(−R36[2,1], R36[2,0]) for s5 > 0, and the flip
  (q4 + π, −q5, q6 + π). When s5 = 0 only q4 ± q6 is fixed; q4 is set to the nominal value.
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
    wrap,
)

PUMA_BRANCHES = tuple(
    f"shoulder {s}, elbow {e}, wrist {w}"
    for s in ("right", "left") for e in ("up", "down") for w in ("no flip", "flip")
)


def solve_puma_batch(T06: np.ndarray, a2: float, a3: float, d23: float, d4: float,
                     nominal: np.ndarray) -> BatchSolutions:
    """All 8 branches for chain-frame poses T06 (N, 4, 4); see the module docstring.

    Branch order: shoulder (right: wrist centre in front of the shoulder in the arm plane,
    x1 > 0; left: x1 < 0) × elbow (up/down by the sign of the elbow angle q3 + β) × wrist
    (no flip: q5 ≥ 0; flip: q5 < 0).
    """
    N = T06.shape[0]
    p = T06[:, :3, 3]
    R06 = T06[:, :3, :3]
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    r = np.hypot(px, py)
    psi = np.arctan2(py, px)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(r > 0, d23 / r, np.inf)
    su, sh_out, sh_edge = clamp_cos(u)
    alpha = np.arcsin(su)
    q = np.full((N, 8, 6), np.nan)
    reason = np.full((N, 8), OK, dtype=int)
    singular = np.zeros((N, 8), dtype=int)
    L = np.hypot(a3, d4)
    beta = np.arctan2(d4, a3)
    for s, q1 in enumerate((psi + alpha, psi + np.pi - alpha)):
        c1, s1 = np.cos(q1), np.sin(q1)
        x1 = c1 * px + s1 * py
        y1 = pz
        k = (x1**2 + y1**2 - a2**2 - a3**2 - d4**2) / (2.0 * a2 * L)
        ck, el_out, el_edge = clamp_cos(k)
        gam = np.arccos(ck)
        for e, sign in enumerate((1.0, -1.0)):
            q3 = sign * gam - beta
            c3, s3 = np.cos(q3), np.sin(q3)
            q2 = np.arctan2(y1, x1) - np.arctan2(a3 * s3 + d4 * c3, a2 + a3 * c3 - d4 * s3)
            # R03 = Rz(q1) Rx(π/2) Rz(q23) Rx(−π/2) = Rz(q1) Ry(−q23), written out.
            q23 = q2 + q3
            c23, s23 = np.cos(q23), np.sin(q23)
            R03 = np.empty((N, 3, 3))
            R03[:, 0, 0] = c1 * c23
            R03[:, 0, 1] = -s1
            R03[:, 0, 2] = -c1 * s23
            R03[:, 1, 0] = s1 * c23
            R03[:, 1, 1] = c1
            R03[:, 1, 2] = -s1 * s23
            R03[:, 2, 0] = s23
            R03[:, 2, 1] = 0.0
            R03[:, 2, 2] = c23
            R36 = np.swapaxes(R03, 1, 2) @ R06
            s5 = np.hypot(R36[:, 0, 2], R36[:, 1, 2])
            c5 = R36[:, 2, 2]
            wrist_sing = s5 < SINGULAR_TOL
            for w, wsign in enumerate((1.0, -1.0)):
                b = 4 * s + 2 * e + w
                q5 = np.arctan2(wsign * s5, c5)
                q4 = np.arctan2(-wsign * R36[:, 1, 2], -wsign * R36[:, 0, 2])
                q6 = np.arctan2(-wsign * R36[:, 2, 1], wsign * R36[:, 2, 0])
                # Singular wrist: R36 = Rz(q4 ∓ q6) (∓ by c5's sign) up to the flip, so fix q4.
                q4s = np.full(N, float(nominal[3]))
                ang = np.arctan2(R36[:, 1, 0], R36[:, 1, 1])
                q6s = np.where(c5 > 0, ang - q4s, ang + q4s)
                q5s = np.where(c5 > 0, 0.0, np.pi * wsign)
                q4 = np.where(wrist_sing, q4s, q4)
                q5 = np.where(wrist_sing, q5s, q5)
                q6 = np.where(wrist_sing, q6s, q6)
                qb = np.stack([q1, q2, q3, q4, q5, q6], axis=1)
                q[:, b] = wrap(qb)
                reason[:, b] = np.where(sh_out | el_out, OUT_OF_REACH, OK)
                singular[:, b] = (np.where(sh_edge, SHOULDER, 0) | np.where(el_edge, ELBOW, 0)
                                  | np.where(wrist_sing, WRIST, 0))
    valid = reason == OK
    q = np.where(valid[..., None], q, np.nan)
    return BatchSolutions(q=q, valid=valid, singular=singular, reason=reason, branches=PUMA_BRANCHES)
