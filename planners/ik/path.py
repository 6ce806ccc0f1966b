"""IK along a path of poses: one solution per pose, consistent from pose to pose.

``consistent_path`` builds a layered graph — layer m holds every IK solution of pose m, an edge
joins two solutions of consecutive poses when no joint moves more than ``max_joint_step`` —
and finds the least total F = Σ wᵢ|Δθᵢ| through it by dynamic programming (a shortest path in
a DAG). Where a layer cannot be reached (no solution, or every transition too large, e.g. when
crossing a singularity), that pose is reported and the search starts again from it.
``greedy_path`` is the point-by-point nearest-solution rule, kept as the baseline.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .angles import joint_difference
from .problem import default_weights


@dataclass
class PathChoice:
    """One configuration per pose.

    ``indices``: (M,) index into each pose's solutions (-1 where a pose has none);
    ``path``: (M, dof) (NaN rows where a pose has none); ``cost``: total F (from ``current``
    when given); ``max_step``: (M-1,) largest joint move between consecutive picks (rad);
    ``breaks``: poses where no consistent branch exists, {"pose", "reason"}.
    """

    indices: np.ndarray
    path: np.ndarray
    cost: float
    max_step: np.ndarray
    breaks: list[dict] = field(default_factory=list)

    @property
    def consistent(self) -> bool:
        return not self.breaks


def cartesian_line(T0, T1, n: int) -> np.ndarray:
    """``n`` poses (n, 4, 4) from T0 to T1: straight-line position, constant-rate rotation (slerp)."""
    T0 = np.asarray(T0, dtype=float)
    T1 = np.asarray(T1, dtype=float)
    if n < 2:
        raise ValueError(f"a Cartesian line needs at least 2 poses, got {n}")
    Rrel = T0[:3, :3].T @ T1[:3, :3]
    c = np.clip(0.5 * (np.trace(Rrel) - 1.0), -1.0, 1.0)
    w = 0.5 * np.array([Rrel[2, 1] - Rrel[1, 2], Rrel[0, 2] - Rrel[2, 0], Rrel[1, 0] - Rrel[0, 1]])
    angle = np.arctan2(np.linalg.norm(w), c)
    if angle > np.pi - 1e-6:
        # Half-turn: the axis from the symmetric part.
        M = 0.5 * (Rrel + np.eye(3))
        axis = M[:, int(np.argmax(np.diag(M)))]
        axis = axis / np.linalg.norm(axis)
    else:
        axis = w / np.linalg.norm(w) if np.linalg.norm(w) > 1e-15 else np.array([0.0, 0.0, 1.0])
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    out = np.empty((n, 4, 4))
    for k, s in enumerate(np.linspace(0.0, 1.0, n)):
        a = s * angle
        R = np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * (K @ K)
        out[k] = np.eye(4)
        out[k, :3, :3] = T0[:3, :3] @ R
        out[k, :3, 3] = (1 - s) * T0[:3, 3] + s * T1[:3, 3]
    return out


def _steps(robot, A, B) -> tuple[np.ndarray, np.ndarray]:
    """(max |Δ| (a, b), F without weights → |Δ| (a, b, dof)) between solution sets A (a, dof), B (b, dof)."""
    D = np.abs(joint_difference(robot, B[None, :, :], A[:, None, :]))
    return D.max(axis=2), D


def consistent_path(robot, solutions: list[np.ndarray], *, max_joint_step: float, weights=None,
                    current=None) -> PathChoice:
    """Least-F choice of one solution per pose with no joint step above ``max_joint_step`` (rad).

    ``solutions``: per pose an array (k_m, dof) of candidate configurations (k_m may be 0).
    ``current`` (dof,): where the path starts from (its move to the first pose is costed but not
    step-limited). Returns a ``PathChoice``.
    """
    M = len(solutions)
    n = robot.dof
    w = default_weights(n) if weights is None else np.asarray(weights, dtype=float)
    sols = [np.asarray(S, dtype=float).reshape(-1, n) for S in solutions]
    cost: list[np.ndarray] = [np.zeros(0)] * M
    back: list[np.ndarray] = [np.zeros(0, dtype=int)] * M
    breaks: list[dict] = []
    for m in range(M):
        S = sols[m]
        if S.shape[0] == 0:
            breaks.append({"pose": m, "reason": "no IK solution at this pose"})
            cost[m] = np.zeros(0)
            back[m] = np.zeros(0, dtype=int)
            continue
        prev_ok = m > 0 and cost[m - 1].size and np.isfinite(cost[m - 1]).any()
        if not prev_ok:
            base = (np.abs(joint_difference(robot, S, current)) @ w) if (m == 0 and current is not None) \
                else np.zeros(S.shape[0])
            cost[m] = base
            back[m] = np.full(S.shape[0], -1)
            continue
        step, D = _steps(robot, sols[m - 1], S)
        edge = D @ w
        edge = np.where(step <= max_joint_step, edge, np.inf)
        total = cost[m - 1][:, None] + edge
        back[m] = np.argmin(total, axis=0)
        cost[m] = total[back[m], np.arange(S.shape[0])]
        if not np.isfinite(cost[m]).any():
            smallest = float(step.min())
            breaks.append({"pose": m, "reason": f"no consistent branch: every transition from pose {m - 1} moves "
                           f"a joint by at least {smallest:.4f} rad > {max_joint_step:.4f} rad"})
            cost[m] = np.zeros(S.shape[0])
            back[m] = np.full(S.shape[0], -1)
    # Trace back each segment from its end.
    idx = np.full(M, -1)
    m = M - 1
    while m >= 0:
        if cost[m].size == 0:
            m -= 1
            continue
        finite = np.isfinite(cost[m])
        k = int(np.argmin(np.where(finite, cost[m], np.inf)))
        while m >= 0:
            idx[m] = k
            prev = int(back[m][k])
            m -= 1
            if prev < 0:
                break
            k = prev
    path = np.full((M, n), np.nan)
    for m in range(M):
        if idx[m] >= 0:
            path[m] = sols[m][idx[m]]
    return _finish(robot, idx, path, w, current, breaks)


def greedy_path(robot, solutions: list[np.ndarray], *, weights=None, current=None,
                max_joint_step: float | None = None) -> PathChoice:
    """Point-by-point nearest solution by F from the previous pick (from ``current`` at pose 0).

    Steps above ``max_joint_step`` are reported in ``breaks`` as branch jumps.
    """
    n = robot.dof
    w = default_weights(n) if weights is None else np.asarray(weights, dtype=float)
    M = len(solutions)
    idx = np.full(M, -1)
    path = np.full((M, n), np.nan)
    prev = None if current is None else np.asarray(current, dtype=float)
    breaks: list[dict] = []
    for m, S in enumerate(solutions):
        S = np.asarray(S, dtype=float).reshape(-1, n)
        if S.shape[0] == 0:
            breaks.append({"pose": m, "reason": "no IK solution at this pose"})
            continue
        F = np.zeros(S.shape[0]) if prev is None else np.abs(joint_difference(robot, S, prev)) @ w
        k = int(np.argmin(F))
        idx[m] = k
        path[m] = S[k]
        prev = S[k]
    choice = _finish(robot, idx, path, w, current, breaks)
    if max_joint_step is not None:
        for m, s in enumerate(choice.max_step):
            if np.isfinite(s) and s > max_joint_step:
                choice.breaks.append({"pose": m + 1, "reason": f"branch jump: a joint moves {s:.4f} rad > "
                                      f"{max_joint_step:.4f} rad"})
    return choice


def _finish(robot, idx, path, w, current, breaks) -> PathChoice:
    M = path.shape[0]
    steps = np.full(max(M - 1, 0), np.nan)
    total = 0.0
    for m in range(1, M):
        if idx[m] >= 0 and idx[m - 1] >= 0:
            d = np.abs(joint_difference(robot, path[m], path[m - 1]))
            steps[m - 1] = d.max()
            total += float(d @ w)
    if current is not None and idx[0] >= 0:
        total += float(np.abs(joint_difference(robot, path[0], current)) @ w)
    return PathChoice(indices=idx, path=path, cost=total, max_step=steps, breaks=breaks)
