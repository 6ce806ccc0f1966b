"""Shared pieces of the closed-form IK solvers: the batch answer type, flags and DH helpers.

Every closed-form solver works on a stack of N poses at once and returns S branches per pose
(S fixed per arm: 2 for planar 2R/3R, 8 for PUMA 560 and UR5), with a validity mask, a
singularity bitmask and a reason code per branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Singularity bits (per branch).
SHOULDER = 1  # wrist centre over the base axis / shoulder double root
ELBOW = 2  # fully stretched or folded: elbow branches coincide
WRIST = 4  # wrist axes aligned: only a sum of two wrist joints is determined
FOLDED = 8  # with ELBOW: folded (elbow cosine -1, shortest reach) rather than stretched (+1)

SINGULAR_NAMES = {SHOULDER: "shoulder over base", ELBOW: "fully stretched", WRIST: "wrist aligned"}


def elbow_bits(edge, c):
    """Singularity bits (ELBOW, plus FOLDED when the elbow cosine ``c`` is -1) where ``edge``, else 0."""
    return np.where(edge, np.where(np.asarray(c) < 0, ELBOW | FOLDED, ELBOW), 0)


def elbow_bits1(edge: bool, c: float) -> int:
    """``elbow_bits`` for one scalar cosine (the scalar solvers avoid numpy per call)."""
    return (ELBOW | FOLDED if c < 0 else ELBOW) if edge else 0


def singular_names(bits: int) -> list[str]:
    """Names of the singular conditions in ``bits``: "shoulder over base", "fully stretched" or
    "folded" (the elbow at cosine +1 or -1), "wrist aligned"."""
    names = []
    if bits & SHOULDER:
        names.append(SINGULAR_NAMES[SHOULDER])
    if bits & ELBOW:
        names.append("folded" if bits & FOLDED else SINGULAR_NAMES[ELBOW])
    if bits & WRIST:
        names.append(SINGULAR_NAMES[WRIST])
    return names

# Reason codes (per branch); 0 = solved.
OK = 0
OUT_OF_REACH = 1
ORIENTATION = 2
OUT_OF_PLANE = 3

REASON_TEXT = {
    OUT_OF_REACH: "out of reach",
    ORIENTATION: "orientation not attainable",
    OUT_OF_PLANE: "out of reach: target is not in the arm's plane",
}

# How close to a double root counts as singular: a sine below SINGULAR_TOL, or a cosine
# within COS_EDGE_TOL of ±1 (an angle within ~1.4e-6 rad of the double root).
SINGULAR_TOL = 1e-9
COS_EDGE_TOL = 1e-12
# How far past the reach boundary (in cosine units) still counts as on it (rounding of FK).
REACH_TOL = 1e-10


class NoClosedFormError(ValueError):
    """The robot has no closed-form solver here (its structure matches none of them)."""


@dataclass
class BatchSolutions:
    """Closed-form solutions of N poses, S branches each.

    ``q``: (N, S, dof) joint values, revolute ones wrapped to (-π, π] (NaN where invalid);
    ``valid``: (N, S) bool; ``singular``: (N, S) int bitmask (SHOULDER | ELBOW | WRIST | FOLDED);
    ``reason``: (N, S) int codes (OK, OUT_OF_REACH, ORIENTATION, OUT_OF_PLANE);
    ``branches``: S labels.
    """

    q: np.ndarray
    valid: np.ndarray
    singular: np.ndarray
    reason: np.ndarray
    branches: tuple[str, ...]

    @property
    def count(self) -> np.ndarray:
        """(N,) number of valid branches per pose (coincident branches counted twice)."""
        return self.valid.sum(axis=1)


def inv_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms (..., 4, 4)."""
    R = T[..., :3, :3]
    Rt = np.swapaxes(R, -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ T[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def translation_z(d: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = d
    return T


def wrap(a):
    """Angles wrapped into (-π, π]."""
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def wrap_near(a: np.ndarray) -> np.ndarray:
    """Angles known to lie in (-3π, 3π] wrapped into (-π, π] with one conditional turn each way.

    Cheaper than ``wrap`` (no modulo) for the closed-form intermediates, which are sums of at
    most two atan2/asin/acos results.
    """
    a = np.where(a > np.pi, a - 2 * np.pi, a)
    return np.where(a <= -np.pi, a + 2 * np.pi, a)


def wrap_near1(a: float) -> float:
    """One angle wrapped into (-π, π]: one conditional turn when it lies in (-3π, 3π], else ``wrap1``."""
    if a > math.pi:
        a -= 2.0 * math.pi
    elif a <= -math.pi:
        a += 2.0 * math.pi
    return a if -math.pi < a <= math.pi else wrap1(a)


def wrap1(a: float) -> float:
    """One angle (float) wrapped into (-π, π]."""
    w = math.fmod(a + math.pi, 2.0 * math.pi)
    if w < 0:
        w += 2.0 * math.pi
    w -= math.pi
    return math.pi if w == -math.pi else w


def clamp_cos(c):
    """(clipped cosine, out-of-reach mask, on-the-boundary mask) for a computed cosine array.

    On the boundary the cosine is snapped to ±1 so that the two branches coincide exactly (the
    pose error this adds is second order in the ≤ 1.4e-6 rad angle change, below 1e-11 m).
    """
    c = np.asarray(c, dtype=float)
    out = np.abs(c) > 1.0 + REACH_TOL
    cc = np.clip(c, -1.0, 1.0)
    edge = ~out & (1.0 - np.abs(cc) < COS_EDGE_TOL)
    cc = np.where(edge, np.sign(cc), cc)
    return cc, out, edge


def one_pose_answer(q: list, reason: list, singular: list, branches: tuple[str, ...]) -> BatchSolutions:
    """``BatchSolutions`` of one pose from the scalar solvers' flat lists (q: S·dof floats; S codes each).

    The common all-solved, non-singular case skips converting the code lists (zeros directly).
    """
    S = len(reason)
    Q = np.array(q).reshape(1, S, -1)
    reason_a = np.array([reason]) if any(reason) else np.zeros((1, S), dtype=np.int64)
    singular_a = np.array([singular]) if any(singular) else np.zeros((1, S), dtype=np.int64)
    return BatchSolutions(q=Q, valid=reason_a == OK, singular=singular_a, reason=reason_a, branches=branches)
