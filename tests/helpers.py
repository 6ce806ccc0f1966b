"""Shared test helpers (imported by test modules; pytest puts tests/ on sys.path)."""

from __future__ import annotations

import numpy as np


def numeric_jacobian(arm, q, h=1e-6) -> np.ndarray:
    """Central differences: position rows from p, angular rows from skew(ω) = dR/dq · Rᵀ."""
    J = np.zeros((6, arm.dof))
    R = arm.fk(q)[:3, :3]
    for i in range(arm.dof):
        dq = np.zeros(arm.dof)
        dq[i] = h
        Tp, Tm = arm.fk(q + dq), arm.fk(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T
        J[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return J
