"""Pose errors for checking IK answers, vectorized over stacks of poses."""

from __future__ import annotations

import numpy as np


def rotation_angle(R) -> np.ndarray:
    """Rotation angle (rad) of rotation matrices R (..., 3, 3), accurate near 0 and π.

    atan2(sin, cos) with sin from the skew part keeps full precision for small angles, where
    arccos((tr - 1) / 2) loses half the digits.
    """
    R = np.asarray(R, dtype=float)
    s = 0.5 * np.sqrt((R[..., 2, 1] - R[..., 1, 2]) ** 2 + (R[..., 0, 2] - R[..., 2, 0]) ** 2
                      + (R[..., 1, 0] - R[..., 0, 1]) ** 2)
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    return np.arctan2(s, c)


def pose_errors(T, T_target) -> tuple[np.ndarray, np.ndarray]:
    """(position error (…,) in m, orientation error (…,) in rad) between pose stacks (…, 4, 4).

    The orientation error is the angle of R_targetᵀ R (frame independent).
    """
    T = np.asarray(T, dtype=float)
    Tt = np.asarray(T_target, dtype=float)
    dp = np.linalg.norm(T[..., :3, 3] - Tt[..., :3, 3], axis=-1)
    Rerr = np.swapaxes(Tt[..., :3, :3], -1, -2) @ T[..., :3, :3]
    return dp, rotation_angle(Rerr)
