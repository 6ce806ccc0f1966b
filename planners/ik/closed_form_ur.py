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

UR_BRANCHES = tuple(
    f"shoulder {s}, wrist {w}, elbow {e}"
    for s in ("left", "right") for w in ("up", "down") for e in ("up", "down")
)


def solve_ur_batch(T06: np.ndarray, a2: float, a3: float, d4: float, d5: float, d6: float,
                   nominal: np.ndarray) -> BatchSolutions:
    """All 8 branches for chain-frame poses T06 (N, 4, 4) (d1 already removed).

    Branch order: shoulder (q1 = ψ + asin: left; ψ + π − asin: right) × wrist (q5 ≥ 0: up;
    q5 < 0: down) × elbow (q3 ≥ 0: up; q3 < 0: down). The branches are array axes (N, 2, 2, 2).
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
    q1 = np.stack([psi + alpha, psi + np.pi - alpha], axis=1)  # (N, 2)
    c1, s1 = np.cos(q1), np.sin(q1)
    # n1 = (s1, −c1, 0): z6 · n1 = cos q5; v = R06ᵀ n1.
    c5 = z6[:, None, 0] * s1 - z6[:, None, 1] * c1  # (N, 2)
    vx = R[:, None, 0, 0] * s1 - R[:, None, 1, 0] * c1
    vy = R[:, None, 0, 1] * s1 - R[:, None, 1, 1] * c1
    # |sin q5| = |n1 × z6|, accurate near the singularity (√(1 − c5²) is not).
    s5abs = np.hypot(z6[:, None, 2], s1 * z6[:, None, 1] + c1 * z6[:, None, 0])
    wrist_sing = np.broadcast_to((s5abs < SINGULAR_TOL)[..., None], c5.shape + (2,))
    s5 = np.where(wrist_sing, 0.0, s5abs[..., None] * _SIGNS)  # (N, 2, 2)
    q5 = np.arctan2(s5, c5[..., None])
    q5 = np.where(wrist_sing & (_SIGNS < 0) & (c5[..., None] < 0), -np.pi, q5)
    with np.errstate(divide="ignore", invalid="ignore"):
        q6 = np.arctan2(-vy[..., None] / s5, vx[..., None] / s5)
    q6 = np.where(wrist_sing, float(nominal[5]), q6)
    # Frame 4 in the base (T04 = T06 A6⁻¹ A5⁻¹): origin p4 = p6 + R06 (d5 s6, d5 c6, −d6),
    # x axis x4 = R06 (c5 c6, −c5 s6, −s5); seen from frame 1 (A1⁻¹ = Rx(−π/2) Rz(−q1)) a vector v is
    # (c1 vx + s1 vy, vz, ·). Frame 4's origin is d4 along z1 from the 2R tip, so the tip is (px, py).
    c6, s6 = np.cos(q6), np.sin(q6)
    C5 = c5[..., None]
    C1, S1 = c1[..., None], s1[..., None]
    # Columns of R06 seen from frame 1: horizontal part h_j = c1 R0j + s1 R1j and vertical R2j,
    # so only the two needed coordinates of p4 and x4 are formed (no 3-vectors, no einsum).
    h0, h1, h2 = (C1 * R[:, None, None, 0, j] + S1 * R[:, None, None, 1, j] for j in range(3))
    v0, v1, v2 = (R[:, None, None, 2, j] for j in range(3))
    px = (C1 * p6[:, None, None, 0] + S1 * p6[:, None, None, 1]) + d5 * (s6 * h0 + c6 * h1) - d6 * h2
    py = p6[:, None, None, 2] + d5 * (s6 * v0 + c6 * v1) - d6 * v2
    a6, b6 = C5 * c6, -C5 * s6  # x4 = R06 (c5 c6, −c5 s6, −s5)
    x4h = a6 * h0 + b6 * h1 - s5 * h2
    x4v = a6 * v0 + b6 * v1 - s5 * v2
    c3, el_out, el_edge = clamp_cos((px**2 + py**2 - a2**2 - a3**2) / (2.0 * a2 * a3))
    q3 = np.arccos(c3)[..., None] * _SIGNS  # (N, 2, 2, 2)
    q2 = np.arctan2(py, px)[..., None] - np.arctan2(a3 * np.sin(q3), a2 + a3 * np.cos(q3))
    q4 = np.arctan2(x4v, x4h)[..., None] - q2 - q3
    # Wrap on the per-level arrays, not on (N, 8, 6): q1, q2 are sums of two inverse-trig values,
    # q3 = ±acos and q5 = atan2 can only hit -π, q4 a sum of three, q6 may be the nominal value.
    q1, q2 = wrap_near(q1), wrap_near(q2)
    q3 = np.where(q3 == -np.pi, np.pi, q3)
    q5 = np.where(q5 == -np.pi, np.pi, q5)
    q4, q6 = wrap(q4), wrap(q6)
    shape = (N, 2, 2, 2)
    q = np.stack([np.broadcast_to(q1[:, :, None, None], shape), q2, q3, q4,
                  np.broadcast_to(q5[..., None], shape), np.broadcast_to(q6[..., None], shape)],
                 axis=-1).reshape(N, 8, 6)
    out = sh_out[:, None, None, None] | el_out[..., None]
    bits = (np.where(sh_edge, SHOULDER, 0)[:, None, None, None] | elbow_bits(el_edge, c3)[..., None]
            | np.where(wrist_sing, WRIST, 0)[..., None])
    reason = np.broadcast_to(np.where(out, OUT_OF_REACH, OK), shape).reshape(N, 8).copy()
    singular = np.broadcast_to(bits, shape).reshape(N, 8).copy()
    valid = reason == OK
    q = np.where(valid[..., None], q, np.nan)
    return BatchSolutions(q=q, valid=valid, singular=singular, reason=reason, branches=UR_BRANCHES)


def solve_ur_one(T06, a2: float, a3: float, d4: float, d5: float, d6: float, nominal_q6: float) -> BatchSolutions:
    """``solve_ur_batch`` for one chain-frame pose, in scalar ``math``; same branches and formulas."""
    (r00, r01, r02, x6), (r10, r11, r12, y6), (r20, r21, r22, z6_) = (list(row) for row in T06[:3])
    p5x, p5y = x6 - d6 * r02, y6 - d6 * r12
    r = math.hypot(p5x, p5y)
    u = d4 / r if r > 0 else math.inf
    sh_out = abs(u) > 1.0 + REACH_TOL
    sh_edge = not sh_out and 1.0 - min(abs(u), 1.0) < COS_EDGE_TOL
    u = math.copysign(1.0, u) if sh_edge or abs(u) > 1.0 else u
    psi = math.atan2(p5y, p5x)
    alpha = math.asin(u) if not sh_out else 0.0
    q = [math.nan] * 48  # flat (8 branches × 6 joints): one cheap np.array call at the end
    reason = [OK] * 8
    singular = [0] * 8
    if sh_out:
        reason = [OUT_OF_REACH] * 8
    aa, a23 = a2 * a2 + a3 * a3, 2.0 * a2 * a3
    for s, q1 in enumerate((psi + alpha, psi + math.pi - alpha)):
        if sh_out:
            break
        c1, s1 = math.cos(q1), math.sin(q1)
        # Wrap only what can leave (-π, π]: sums of angles; a bare atan2 or ±acos can only give -π.
        q1w = q1 if -_PI < q1 <= _PI else _wrap_near1(q1)
        c5 = r02 * s1 - r12 * c1
        vx = r00 * s1 - r10 * c1
        vy = r01 * s1 - r11 * c1
        sq = math.hypot(r22, s1 * r12 + c1 * r02)
        wrist = sq < SINGULAR_TOL
        for w, ws in enumerate((1.0, -1.0)):
            s5 = 0.0 if wrist else ws * sq
            q5 = math.atan2(s5, c5)
            if wrist and ws < 0 and c5 < 0:
                q5 = -math.pi
            # atan2(−vy / s5, vx / s5) without the divisions: only the sign of s5 matters.
            q6 = nominal_q6 if wrist else (math.atan2(-vy, vx) if ws > 0 else math.atan2(vy, -vx))
            q5w = _PI if q5 == -_PI else q5
            q6w = q6 if -_PI < q6 <= _PI else _wrap1(q6)
            c6, s6 = math.cos(q6), math.sin(q6)
            lx, ly, lz = d5 * s6, d5 * c6, -d6
            p4x = x6 + r00 * lx + r01 * ly + r02 * lz
            p4y = y6 + r10 * lx + r11 * ly + r12 * lz
            p4z = z6_ + r20 * lx + r21 * ly + r22 * lz
            ax, ay, az = c5 * c6, -c5 * s6, -s5
            x4x = r00 * ax + r01 * ay + r02 * az
            x4y = r10 * ax + r11 * ay + r12 * az
            x4z = r20 * ax + r21 * ay + r22 * az
            px, py = c1 * p4x + s1 * p4y, p4z
            c3 = (px * px + py * py - aa) / a23
            el_out = abs(c3) > 1.0 + REACH_TOL
            el_edge = not el_out and 1.0 - min(abs(c3), 1.0) < COS_EDGE_TOL
            bits = (SHOULDER if sh_edge else 0) | elbow_bits1(el_edge, c3) | (WRIST if wrist else 0)
            if el_out:
                for e in range(2):
                    reason[4 * s + 2 * w + e] = OUT_OF_REACH
                    singular[4 * s + 2 * w + e] = bits
                continue
            c3 = math.copysign(1.0, c3) if el_edge or abs(c3) > 1.0 else c3
            g3 = math.acos(c3)
            a234 = math.atan2(x4z, c1 * x4x + s1 * x4y)
            tip = math.atan2(py, px)
            # q3 = ±g3: sin q3 = ±sin g3, cos q3 = cos g3, so two trig calls serve both elbows.
            as3, ac3 = a3 * math.sin(g3), a2 + a3 * math.cos(g3)
            for e, es in enumerate((1.0, -1.0)):
                b = 4 * s + 2 * w + e
                q3 = es * g3
                q2 = tip - math.atan2(es * as3, ac3)
                q4 = a234 - q2 - q3
                q2 = q2 if -_PI < q2 <= _PI else _wrap_near1(q2)
                q4 = q4 if -_PI < q4 <= _PI else _wrap_near1(q4)
                q[6 * b:6 * b + 6] = [q1w, q2, _PI if q3 == -_PI else q3, q4, q5w, q6w]
                singular[b] = bits
    return one_pose_answer(q, reason, singular, UR_BRANCHES)
