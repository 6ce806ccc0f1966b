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

import math

import numpy as np

from .closed_form_common import (
    COS_EDGE_TOL,
    OK,
    OUT_OF_REACH,
    REACH_TOL,
    SHOULDER,
    SINGULAR_TOL,
    WRIST,
    BatchSolutions,
    clamp_cos,
    elbow_bits,
    elbow_bits1,
    one_pose_answer,
    wrap,
    wrap_near,
)
from .closed_form_common import wrap1 as _wrap1
from .closed_form_common import wrap_near1 as _wrap_near1

_SIGNS = np.array([1.0, -1.0])
_PI = math.pi

PUMA_BRANCHES = tuple(
    f"shoulder {s}, elbow {e}, wrist {w}"
    for s in ("right", "left") for e in ("up", "down") for w in ("no flip", "flip")
)


def solve_puma_batch(T06: np.ndarray, a2: float, a3: float, d23: float, d4: float,
                     nominal: np.ndarray) -> BatchSolutions:
    """All 8 branches for chain-frame poses T06 (N, 4, 4); see the module docstring.

    Branch order: shoulder (right: wrist centre in front of the shoulder in the arm plane,
    x1 > 0; left: x1 < 0) × elbow (up/down by the sign of the elbow angle q3 + β) × wrist
    (no flip: q5 ≥ 0; flip: q5 < 0). The branches are array axes (N, 2, 2, 2), so one pose
    costs about as many numpy calls as one branch.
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
    q1 = np.stack([psi + alpha, psi + np.pi - alpha], axis=1)  # (N, 2)
    c1, s1 = np.cos(q1), np.sin(q1)
    x1 = c1 * px[:, None] + s1 * py[:, None]
    y1 = np.broadcast_to(pz[:, None], x1.shape)
    L = np.hypot(a3, d4)
    beta = np.arctan2(d4, a3)
    ck, el_out, el_edge = clamp_cos((x1**2 + y1**2 - a2**2 - a3**2 - d4**2) / (2.0 * a2 * L))
    gam = np.arccos(ck)
    q3 = gam[..., None] * _SIGNS - beta  # (N, 2, 2)
    c3, s3 = np.cos(q3), np.sin(q3)
    q2 = np.arctan2(y1, x1)[..., None] - np.arctan2(a3 * s3 + d4 * c3, a2 + a3 * c3 - d4 * s3)
    q23 = q2 + q3
    c23, s23 = np.cos(q23), np.sin(q23)
    C1, S1 = c1[..., None], s1[..., None]
    # R03 = Rz(q1) Rx(π/2) Rz(q23) Rx(−π/2) = Rz(q1) Ry(−q23), columns (C1 c23, S1 c23, s23),
    # (−S1, C1, 0), (−C1 s23, −S1 s23, c23); only the seven entries of R36 = R03ᵀ R06 that the
    # wrist needs are formed, each (N, 2, 2) (no 3x3 stacks, no batched matmul).
    rr = [[R06[:, None, None, i, j] for j in range(3)] for i in range(3)]
    a0, a1, a2_ = C1 * c23, S1 * c23, s23
    g0, g1, g2 = -C1 * s23, -S1 * s23, c23
    m02 = a0 * rr[0][2] + a1 * rr[1][2] + a2_ * rr[2][2]
    m12 = C1 * rr[1][2] - S1 * rr[0][2]
    m22 = g0 * rr[0][2] + g1 * rr[1][2] + g2 * rr[2][2]
    m20 = g0 * rr[0][0] + g1 * rr[1][0] + g2 * rr[2][0]
    m21 = g0 * rr[0][1] + g1 * rr[1][1] + g2 * rr[2][1]
    m10 = C1 * rr[1][0] - S1 * rr[0][0]
    m11 = C1 * rr[1][1] - S1 * rr[0][1]
    s5 = np.hypot(m02, m12)[..., None]  # (N, 2, 2, 1)
    c5 = m22[..., None]
    wrist_sing = s5 < SINGULAR_TOL
    w = _SIGNS  # (2,): no flip, flip
    q5 = np.arctan2(w * s5, c5)
    q4 = np.arctan2(-w * m12[..., None], -w * m02[..., None])
    q6 = np.arctan2(-w * m21[..., None], w * m20[..., None])
    # Singular wrist: R36 = Rz(q4 ± q6) (sign by c5) up to the flip, so q4 is fixed at nominal.
    q4s = float(nominal[3])
    ang = np.arctan2(m10, m11)[..., None]
    q4 = np.where(wrist_sing, q4s, q4)
    q6 = np.where(wrist_sing, np.where(c5 > 0, ang - q4s, ang + q4s), q6)
    q5 = np.where(wrist_sing, np.where(c5 > 0, 0.0, np.pi * w), q5)
    # Wrap on the small per-level arrays (q1: (N, 2), q2, q3: (N, 2, 2)) rather than on (N, 8, 6):
    # q1, q2, q3 are sums of two inverse-trig values, q4…q6 plain atan2 except on a singular wrist.
    q1, q2, q3 = wrap_near(q1), wrap_near(q2), wrap_near(q3)
    q4 = np.where(q4 == -np.pi, np.pi, q4)
    q5 = np.where(q5 == -np.pi, np.pi, q5)
    q6 = np.where(wrist_sing, wrap(q6), np.where(q6 == -np.pi, np.pi, q6))
    if wrist_sing.any():
        q4 = wrap(q4)  # the nominal q4 may lie anywhere
    shape = (N, 2, 2, 2)
    q = np.stack([np.broadcast_to(q1[:, :, None, None], shape), np.broadcast_to(q2[..., None], shape),
                  np.broadcast_to(q3[..., None], shape), q4, q5, q6], axis=-1).reshape(N, 8, 6)
    out = (sh_out[:, None] | el_out).reshape(N, 2, 1, 1)
    bits = (np.where(sh_edge, SHOULDER, 0)[:, None, None, None] | elbow_bits(el_edge, ck)[:, :, None, None]
            | np.where(wrist_sing, WRIST, 0))
    reason = np.broadcast_to(np.where(out, OUT_OF_REACH, OK), shape).reshape(N, 8).copy()
    singular = np.broadcast_to(bits, shape).reshape(N, 8).copy()
    valid = reason == OK
    q = np.where(valid[..., None], q, np.nan)
    return BatchSolutions(q=q, valid=valid, singular=singular, reason=reason, branches=PUMA_BRANCHES)


def solve_puma_one(T06, a2: float, a3: float, d23: float, d4: float, nominal_q4: float) -> BatchSolutions:
    """``solve_puma_batch`` for one chain-frame pose, in scalar ``math`` (no numpy per-call overhead).

    ``T06``: (4, 4) array or nested list. Same branches, order, flags and formulas.
    """
    (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz) = (list(row) for row in T06[:3])
    r = math.hypot(px, py)
    u = d23 / r if r > 0 else math.inf
    sh_out = abs(u) > 1.0 + REACH_TOL
    sh_edge = not sh_out and 1.0 - min(abs(u), 1.0) < COS_EDGE_TOL
    u = math.copysign(1.0, u) if sh_edge or abs(u) > 1.0 else u
    psi = math.atan2(py, px)
    alpha = math.asin(u) if not sh_out else 0.0
    L = math.hypot(a3, d4)
    beta = math.atan2(d4, a3)
    q = [math.nan] * 48  # flat (8 branches × 6 joints): one cheap np.array call at the end
    reason = [OK] * 8
    singular = [0] * 8
    for s, q1 in enumerate((psi + alpha, psi + math.pi - alpha)):
        c1, s1 = math.cos(q1), math.sin(q1)
        # Wrap only what can leave (-π, π]: a sum of angles; a bare atan2 can only give -π.
        q1w = q1 if -_PI < q1 <= _PI else _wrap_near1(q1)
        x1 = c1 * px + s1 * py
        k = (x1 * x1 + pz * pz - a2 * a2 - a3 * a3 - d4 * d4) / (2.0 * a2 * L)
        el_out = abs(k) > 1.0 + REACH_TOL
        el_edge = not el_out and 1.0 - min(abs(k), 1.0) < COS_EDGE_TOL
        if sh_out or el_out:
            for b in range(4 * s, 4 * s + 4):
                reason[b] = OUT_OF_REACH
            continue
        k = math.copysign(1.0, k) if el_edge or abs(k) > 1.0 else k
        gam = math.acos(k)
        base_bits = (SHOULDER if sh_edge else 0) | elbow_bits1(el_edge, k)
        for e, sign in enumerate((1.0, -1.0)):
            q3 = sign * gam - beta
            c3, s3 = math.cos(q3), math.sin(q3)
            q2 = math.atan2(pz, x1) - math.atan2(a3 * s3 + d4 * c3, a2 + a3 * c3 - d4 * s3)
            q23 = q2 + q3
            c23, s23 = math.cos(q23), math.sin(q23)
            q2w = q2 if -_PI < q2 <= _PI else _wrap_near1(q2)
            q3w = q3 if -_PI < q3 <= _PI else _wrap_near1(q3)
            # R03 = Rz(q1) Ry(−q23): columns (c1c23, s1c23, s23), (−s1, c1, 0), (−c1s23, −s1s23, c23).
            a0, a1, a2_ = c1 * c23, s1 * c23, s23
            b0, b1 = -s1, c1
            g0, g1, g2 = -c1 * s23, -s1 * s23, c23
            # R36 = R03ᵀ R06, only the entries the wrist needs.
            m02 = a0 * r02 + a1 * r12 + a2_ * r22
            m12 = b0 * r02 + b1 * r12
            m22 = g0 * r02 + g1 * r12 + g2 * r22
            m20 = g0 * r00 + g1 * r10 + g2 * r20
            m21 = g0 * r01 + g1 * r11 + g2 * r21
            m10 = b0 * r00 + b1 * r10
            m11 = b0 * r01 + b1 * r11
            s5 = math.hypot(m02, m12)
            for w, ws in enumerate((1.0, -1.0)):
                b = 4 * s + 2 * e + w
                if s5 < SINGULAR_TOL:
                    ang = math.atan2(m10, m11)
                    q4, q5 = nominal_q4, (0.0 if m22 > 0 else math.pi * ws)
                    q6 = ang - nominal_q4 if m22 > 0 else ang + nominal_q4
                    q4, q5, q6 = _wrap1(q4), _wrap1(q5), _wrap1(q6)
                    singular[b] = base_bits | WRIST
                else:
                    q4 = math.atan2(-ws * m12, -ws * m02)
                    q5 = math.atan2(ws * s5, m22)
                    q6 = math.atan2(-ws * m21, ws * m20)
                    q4 = _PI if q4 == -_PI else q4
                    q5 = _PI if q5 == -_PI else q5
                    q6 = _PI if q6 == -_PI else q6
                    singular[b] = base_bits
                q[6 * b:6 * b + 6] = [q1w, q2w, q3w, q4, q5, q6]
    return one_pose_answer(q, reason, singular, PUMA_BRANCHES)

