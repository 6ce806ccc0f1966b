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


def shape_points(shape) -> np.ndarray:
    """Points of a shape in its own frame whose motion bounds the shape's (with its radius): mesh
    vertices, box corners, a sphere's centre, the ends and rim of a cylinder's or capsule's axis."""
    from motionkit.robots.geometry import Box, Mesh, Sphere

    if isinstance(shape, Mesh):
        return np.asarray(shape.vertices)
    if isinstance(shape, Box):
        return np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.5 * np.array(shape.size)
    if isinstance(shape, Sphere):
        return np.zeros((1, 3))
    h = 0.5 * shape.length
    rim = [[shape.radius * np.cos(a), shape.radius * np.sin(a), z]
           for a in np.linspace(0, 2 * np.pi, 8, endpoint=False) for z in (-h, h)]
    return np.array([[0.0, 0.0, -h], [0.0, 0.0, h], *rim])


def random_steps(rng, Q, step: float = 0.02):
    """(q, dq) for each configuration of Q (N, n): a random small step, every other one a single
    joint's (where a motion bound is tightest)."""
    n = Q.shape[1]
    for k, q in enumerate(Q):
        dq = rng.normal(size=n) * step
        if k % 2:
            dq = np.zeros(n)
            dq[k % n] = step
        yield q, dq
